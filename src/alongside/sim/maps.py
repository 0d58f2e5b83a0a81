"""Map files: the public YAML schema, loading and validation of the simulator's worlds.

A map is a YAML file (schema ``version: 1``, documented in ``docs/maps.md``) that describes one
rectangular world ``[0, width] × [0, height]`` (m): thin walls, cylinders, rotated boxes, humans
(static models, scripted waypoint walkers, APF, social-force and ORCA pedestrians), where the
robot starts, the navigation goal candidates and the target person. :func:`load_map` reads a
shipped map by name (``"nav-train"``) or any file by path and returns a frozen :class:`MapSpec`;
the simulator turns that into batched arrays.

Angles are degrees in the file (``yaw_deg``, ``heading_deg``) and radians in :class:`MapSpec`.
Every problem raises :class:`MapError` naming the file, the dotted field (``cylinders[2].r``,
with its line), what is wrong and how to fix it, on one line.

Bounds: a map file is a regular file of at most 5 MB (``MAX_BYTES``) that expands to at most
100,000 YAML values and 50 levels of nesting (``alongside.limits``); a world measures at most
1,000 m a side (``MAX_WORLD_SIZE``). ``MapSpec.slug`` is the map's name made safe for folder
names. The schema's objects live in :mod:`alongside.sim.map_types`, the field-by-field
validation in :mod:`alongside.sim.map_schema`; their public names are importable from here.
"""

from __future__ import annotations

import difflib
import errno
import math
import os
from importlib import resources
from pathlib import Path

from alongside.limits import load_yaml, read_file, shown
from alongside.sim.map_geometry import Shape as _Shape
from alongside.sim.map_geometry import dist_poly_poly as _dist_poly_poly
from alongside.sim.map_geometry import dist_poly_shape as _dist_poly_shape
from alongside.sim.map_schema import _BOX, _CYLINDER, _HUMAN, _POSE, _REGION, _TOP, _WALL, MapParser
from alongside.sim.map_types import (
    GOAL_KINDS,
    HUMAN_KINDS,
    HUMAN_RADIUS,
    MAX_WORLD_SIZE,
    PERSON_KINDS,
    ROBOT_RADIUS,
    SCHEMA_VERSION,
    Box,
    Cylinder,
    HumanSpec,
    MapError,
    MapSpec,
    Pose,
    PoseRegion,
    Segment,
    folder_name,
)

__all__ = [
    "map_yaml",
    "GOAL_KINDS",
    "HUMAN_KINDS",
    "HUMAN_RADIUS",
    "MAX_BYTES",
    "MAX_WORLD_SIZE",
    "PERSON_KINDS",
    "ROBOT_RADIUS",
    "SCHEMA_VERSION",
    "Box",
    "Cylinder",
    "HumanSpec",
    "MapError",
    "MapSpec",
    "Pose",
    "PoseRegion",
    "Segment",
    "available_maps",
    "folder_name",
    "load_map",
    "parse_map",
]

# the geometry and the field tables under their former names (tests and scripts read them)
_PRIVATE = (_Shape, _dist_poly_poly, _dist_poly_shape, _BOX, _CYLINDER, _HUMAN, _POSE, _REGION, _TOP, _WALL)

MAX_BYTES = 5_000_000  # bytes of a map file (a map of 19,000 humans takes 0.75 MB)


def _maps_dir() -> Path:
    return Path(str(resources.files("alongside") / "maps"))


def available_maps() -> list[str]:
    """Names of the shipped maps (``src/alongside/maps/*.yaml``), sorted."""
    return sorted(p.stem for p in _maps_dir().glob("*.yaml"))


def load_map(name_or_path: str | os.PathLike[str]) -> MapSpec:
    """Load a shipped map by name (``"nav-train"``) or a map file by path (``"my/room.yaml"``).

    A plain string that names a shipped map is the shipped map; anything else is a path.
    """
    shipped = ", ".join(available_maps())
    if not isinstance(name_or_path, (str, os.PathLike)) or (isinstance(name_or_path, str) and not name_or_path.strip()):
        got = "an empty name" if isinstance(name_or_path, str) else shown(name_or_path)
        raise MapError("load_map", None, f"expected a shipped map's name or a map file's path, got {got}",
                       f"pass one of {shipped}, or the path of a .yaml map file")
    if isinstance(name_or_path, str) and name_or_path in available_maps():
        path = _maps_dir() / f"{name_or_path}.yaml"
    else:
        path = Path(name_or_path)
        if path.is_symlink() and not path.exists():
            try:
                path.resolve(strict=True)
            except RuntimeError:  # Python < 3.13 reports a loop this way
                raise MapError(str(name_or_path), None, "a symbolic link that points back to itself (a loop)",
                               "fix the link, or give the map file's own path") from None
            except OSError as err:
                problem = ("a symbolic link that points back to itself (a loop)" if err.errno == errno.ELOOP
                           else f"a symbolic link to {os.readlink(path)}, which does not exist")
                raise MapError(str(name_or_path), None, problem, "fix the link, or give the map file's own path") from None
        if not path.exists():
            text = str(name_or_path)
            looks_like_path = os.sep in text or "/" in text or path.suffix in (".yaml", ".yml")
            if isinstance(name_or_path, str) and not looks_like_path:
                close = difflib.get_close_matches(text, available_maps(), n=1)
                hint = f"did you mean '{close[0]}'? Or " if close else ""
                raise MapError(text, None, f"no shipped map of that name and no such file (shipped maps: {shipped})",
                               f"{hint}use one of the shipped names, or give the path to a .yaml map file")
            raise MapError(
                text, None, "no such file", "check the path (relative paths start at the current directory)"
            )
    text = read_file(path, what="map file", max_bytes=MAX_BYTES, error=MapError)
    return parse_map(text, source=str(path), default_name=path.stem)


def parse_map(text: str, source: str = "<string>", *, default_name: str = "unnamed") -> MapSpec:
    """Parse and validate map YAML text; ``source`` names it in errors and in ``MapSpec.source``.

    ``default_name`` is the map's name when the file has no ``name`` field.
    """
    if not isinstance(text, str):
        raise MapError(source, None, f"expected the map's YAML text, got {shown(text)}",
                       "pass the file's text (or use load_map with its path)")
    if len(text) > MAX_BYTES:
        raise MapError(source, None, f"the file holds {len(text):,} characters, more than a map needs "
                       f"({MAX_BYTES:,} at most)", "check that this is a map file (docs/maps.md)")
    doc, lines = load_yaml(text, source, error=MapError)
    return MapParser(source, lines).map_spec(doc, default_name)

def map_yaml(spec: MapSpec, description: str | None = None) -> str:
    """Any map (a file's, a generated room, a field scene) as a map file of the docs/maps.md schema,
    every kind of human included; ``description`` replaces the spec's own."""
    import yaml

    def r(x: float) -> float:
        return round(float(x), 4)

    def human(h: HumanSpec) -> dict:
        d: dict = {"kind": h.kind}
        if h.kind != "path":
            d.update(x=r(h.x), y=r(h.y))
        d["heading_deg"] = r(math.degrees(h.heading))
        if h.path:
            d.update(path=[[r(a), r(b)] for a, b in h.path], loop=h.loop)
            if getattr(h, "dwell", ()):
                d["dwell"] = [r(t) for t in h.dwell]
        if h.goals:
            d["goals"] = [[r(a), r(b)] for a, b in h.goals]
            if h.loop:
                d["loop"] = True
        if h.kind != "static":
            d["speed"] = r(h.speed)
        if getattr(h, "yields", True) is False:
            d["yields"] = False
        d["radius"] = r(h.radius)
        return d

    doc: dict = {"version": 1, "name": spec.name, "description": description or spec.description or f"written from {spec.source}",
                 "width": r(spec.width), "height": r(spec.height), "border_walls": spec.border_walls}
    if spec.walls:
        doc["walls"] = [{"x0": r(s.x0), "y0": r(s.y0), "x1": r(s.x1), "y1": r(s.y1)} for s in spec.walls]
    if spec.cylinders:
        doc["cylinders"] = [{"x": r(c.x), "y": r(c.y), "r": r(c.r)} for c in spec.cylinders]
    if spec.boxes:
        doc["boxes"] = [{"x": r(b.x), "y": r(b.y), "w": r(b.w), "h": r(b.h), "yaw_deg": r(math.degrees(b.yaw))}
                        for b in spec.boxes]
    if spec.humans:
        doc["humans"] = [human(h) for h in spec.humans]
    doc["robot_starts"] = [{"x": r(s.x), "y": r(s.y), "yaw_deg": r(math.degrees(s.yaw))} for s in spec.robot_starts]
    if spec.goals:
        doc["goals"] = [[r(g[0]), r(g[1])] for g in spec.goals]
    if spec.person is not None:
        doc["person"] = human(spec.person)
    return yaml.safe_dump(doc, sort_keys=False)
