"""A run's robot: the simulator's parameters and the field's scenes for its profile
(``alongside.sim.robots``; config field ``robot``, docs/training.md, "Another robot").

The env parameters take a profile through their ``for_robot`` constructors (``NavParams``,
``AttendParams``, ``FollowParams``); what the simulator drives (acceleration limits, the contact
disc) comes from ``RobotProfile.robot_params()`` here, under the run's realism models; and the
field's scenes draw their target's speed up to the profile's cap (``FieldParams.for_robot``);
procedural rooms keep starts, goals and spots clear of bodies by the disc that holds the
footprint (``rooms_for``).
The default, ``fetch``, gives every parameter the value it had before profiles existed.
"""

from __future__ import annotations

import dataclasses

from alongside.sim import SimParams
from alongside.sim.field import FieldParams, FieldScene, generate_scene
from alongside.sim.maps import ROBOT_RADIUS
from alongside.sim.procgen import RoomParams, eval_rooms, room_map
from alongside.sim.realism import realism_sim_params
from alongside.sim.robots import RobotProfile, load_robot

__all__ = ["robot_sim_params", "robot_map", "robot_eval_rooms", "field_params_for", "rooms_for"]


def robot_sim_params(robot: str | RobotProfile = "fetch", realism: str | None = None) -> SimParams:
    """The simulator's parameters for a robot profile (a name, a file or a loaded profile) under
    a realism profile (None: ideal): the profile's acceleration limits and contact disc, then
    the realism models' fields on top."""
    profile = robot if isinstance(robot, RobotProfile) else load_robot(robot)
    return realism_sim_params(realism, SimParams(robot=profile.robot_params()))


def field_params_for(params: FieldParams, robot: RobotProfile) -> FieldParams:
    """``params`` (a field distribution) for ``robot``: its target speed cap and start clearance
    (``FieldParams.for_robot``), every other field as it was."""
    keep = {f.name: getattr(params, f.name) for f in dataclasses.fields(params)
            if f.name not in ("robot_top_speed", "robot_radius")}
    return FieldParams.for_robot(robot, **keep)


def robot_map(name, task: str, robot: str = "fetch", clutter_episodes: int = 0):
    """A run's training map (``alongside.sim.procgen.room_map``), the field's scenes
    (``random:field…``) drawn for ``robot``."""
    rooms = room_map(name, task, clutter_episodes)
    if isinstance(rooms, FieldParams):
        return field_params_for(rooms, load_robot(robot))
    return rooms_for(rooms, load_robot(robot)) if isinstance(rooms, RoomParams) else rooms


def rooms_for(params: RoomParams, robot: RobotProfile) -> RoomParams:
    """A procedural room distribution for ``robot``: starts, goals and spots kept clear of every
    body by the disc that holds its footprint (at least fetch's 0.30 m; fetch: unchanged)."""
    radius = max(ROBOT_RADIUS, robot.footprint.circumscribed)
    return params if radius == params.robot_radius else dataclasses.replace(params, robot_radius=radius)


def robot_eval_rooms(name, task: str, n: int, robot: str = "fetch"):
    """An evaluation map (``alongside.sim.procgen.eval_rooms``); a field suite's scenes drawn
    for ``robot``: the same layouts and seeds, the target's speed under the profile's cap."""
    rooms = eval_rooms(name, task, n)
    if not (isinstance(rooms, list) and rooms and isinstance(rooms[0], FieldScene)):
        return rooms
    params = FieldParams.for_robot(load_robot(robot))
    if params == FieldParams():  # the suite was drawn for these already
        return rooms
    return [generate_scene(s.family, s.seed, params, name=s.name) for s in rooms]
