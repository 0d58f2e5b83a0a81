"""The map schema's objects: what the simulator codes against (``alongside.sim.maps`` reads
them from files). All frozen and hashable; angles in radians, lengths in m."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from alongside.limits import InputError

__all__ = ["SCHEMA_VERSION", "ROBOT_RADIUS", "HUMAN_RADIUS", "HUMAN_KINDS", "PERSON_KINDS", "GOAL_KINDS", "MAX_WORLD_SIZE",
           "MapError", "Cylinder", "Box", "Segment", "Pose", "PoseRegion", "HumanSpec", "MapSpec", "folder_name"]

SCHEMA_VERSION = 1
ROBOT_RADIUS = 0.30  # m, Fetch base disc (SPEC §1); used to check that starts and goals are clear
HUMAN_RADIUS = 0.25  # m, default human disc (SPEC §1)
HUMAN_KINDS = ("static", "path", "apf", "sfm", "orca")
# the target person stands, walks a path, or walks to goals among the crowd as a social-force or
# ORCA walker (SPEC §1, §6, §9); he never yields to the robot
PERSON_KINDS = ("static", "path", "sfm", "orca")
GOAL_KINDS = ("apf", "sfm", "orca")  # pedestrians that walk to goals and may ignore the robot (``yields``)
# m: the longest side a world may have. The simulator keeps grids over a world (distance fields
# at 0.1 m, 8 bytes a cell: 800 MB for a 1 km square), so a 10^7 m world is refused at load
MAX_WORLD_SIZE = 1000.0


class MapError(InputError):
    """A map file is unreadable or invalid.

    ``str(err)`` reads ``"<file>: field '<dotted.path>': <what is wrong> (line L). Fix: <how>"``
    on one line; when the problem is with the whole file (YAML syntax, unknown shipped name) the
    ``field '…': `` part is left out. The parts are kept as attributes for programs: ``source``,
    ``field`` (or None), ``problem``, ``fix``, ``line`` and ``column`` (1-based, or None).
    """


_UNSAFE = re.compile(r"[^A-Za-z0-9_]+")


def folder_name(name: str, limit: int = 64) -> str:
    """``name`` as a folder or file name: runs of anything but ASCII letters, digits and '_'
    become one '-', none at either end, at most ``limit`` characters ("map" if nothing is left):
    no path separator, no '..', no control character can reach the file system."""
    return _UNSAFE.sub("-", name).strip("-")[:limit].strip("-") or "map"



@dataclass(frozen=True)
class Cylinder:
    """Upright cylinder (a circle in 2D)."""

    x: float  # m, centre
    y: float  # m, centre
    r: float  # m, radius


@dataclass(frozen=True)
class Box:
    """Rotated box: centre, full extents along its own axes, yaw of its own x axis."""

    x: float  # m, centre
    y: float  # m, centre
    w: float  # m, full extent along the box's own x axis
    h: float  # m, full extent along the box's own y axis
    yaw: float  # rad, counter-clockwise from world +x

    def corners(self) -> tuple[tuple[float, float], ...]:
        """The four corners (m), counter-clockwise."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hw, hh = 0.5 * self.w, 0.5 * self.h
        return tuple(
            (self.x + c * u - s * v, self.y + s * u + c * v)
            for u, v in ((-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh))
        )


@dataclass(frozen=True)
class Segment:
    """Thin wall from (x0, y0) to (x1, y1), m."""

    x0: float
    y0: float
    x1: float
    y1: float


@dataclass(frozen=True)
class Pose:
    """Planar pose."""

    x: float  # m
    y: float  # m
    yaw: float  # rad


@dataclass(frozen=True)
class PoseRegion:
    """Poses drawn uniformly and independently from the three closed ranges."""

    x: tuple[float, float]  # m, (lo, hi)
    y: tuple[float, float]  # m, (lo, hi)
    yaw: tuple[float, float]  # rad, (lo, hi)


@dataclass(frozen=True)
class HumanSpec:
    """A human disc with a heading: a static model, a waypoint walker or a pedestrian.

    ``kind == "path"``: starts at (x, y) and walks at ``speed`` to ``path[0]``, ``path[1]``, …;
    after the last waypoint it stops there, or with ``loop`` heads back to ``path[0]`` and goes
    round again; ``dwell`` (one value per waypoint, or none) is how long it stands on reaching
    each waypoint before walking on (every lap, when looping). In the file x, y default to ``path[0]`` and the heading to the direction of the
    first leg. ``kind == "apf"``: driven by the artificial potential field toward ``goals`` in
    turn, round again after the last (SPEC §6), ``speed`` is its cruising speed. ``kind ==
    "sfm"`` (social force) or ``"orca"``: walks to ``goals`` in turn at ``speed`` among the
    others and stands at the last, or with ``loop`` goes round again (docs/simulator.md).
    ``yields`` (apf, sfm, orca): avoids the robot; false for someone who ignores it (a walker
    on a phone), who still avoids everybody else. The target person never yields, whatever this
    field holds (the file refuses ``yields: true`` on him; the simulator does not read it).
    """

    x: float  # m, initial position
    y: float  # m
    heading: float  # rad, initial heading
    kind: str = "static"  # "static" | "path" | "apf"
    path: tuple[tuple[float, float], ...] = ()  # m, waypoints (kind "path")
    goals: tuple[tuple[float, float], ...] = ()  # m, goals in turn (kind "apf")
    speed: float = 0.0  # m/s, along the path / APF cruising speed
    loop: bool = False  # path, sfm, orca: go back to the first waypoint / goal after the last
    radius: float = HUMAN_RADIUS  # m
    yields: bool = True  # apf, sfm, orca: treats the robot as an obstacle
    dwell: tuple[float, ...] = ()  # s standing at each waypoint (kind "path"): one per waypoint, or () for none


@dataclass(frozen=True)
class MapSpec:
    """One validated world. Hashable (all tuples), so renderers may cache on it."""

    name: str
    source: str  # file path, or "<string>"
    width: float  # m; the world spans [0, width] × [0, height]
    height: float  # m
    border_walls: bool  # four thin walls along the border
    walls: tuple[Segment, ...]
    cylinders: tuple[Cylinder, ...]
    boxes: tuple[Box, ...]
    humans: tuple[HumanSpec, ...]  # static models and moving humans, NOT the target person
    robot_starts: tuple[Pose, ...]  # fixed starts, one drawn uniformly per episode
    robot_start_region: PoseRegion | None  # or: a uniform region (exactly one of the two is set)
    goals: tuple[tuple[float, float], ...]  # m, navigation goal candidates, may be empty
    person: HumanSpec | None  # the target person, may be None
    description: str = ""  # free text from the file

    @property
    def slug(self) -> str:
        """The name as a folder name (:func:`folder_name`): "../../x" → "x", "my room (2)" →
        "my-room-2"."""
        return folder_name(self.name)

    def border_segments(self) -> tuple[Segment, ...]:
        """``walls`` followed, when ``border_walls``, by the bottom, right, top and left border."""
        if not self.border_walls:
            return self.walls
        w, h = self.width, self.height
        border = (
            Segment(0.0, 0.0, w, 0.0),
            Segment(w, 0.0, w, h),
            Segment(w, h, 0.0, h),
            Segment(0.0, h, 0.0, 0.0),
        )
        return self.walls + border
