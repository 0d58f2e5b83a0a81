"""The safety shield on a deployed robot (:class:`DeployShield`), with the shield options a policy
set trained behind (:func:`shield_options`, an exported follower's ``alongside.shield_options``)."""

from __future__ import annotations

import numpy as np

from alongside.envs.attending import AttendParams, mask_person, shield_params
from alongside.envs.shield import ScanMemory, scan_points, shield_commands
from alongside.sim.robots import RobotProfile, load_robot
from alongside.sim.world import LaserParams, beam_angles

__all__ = ["DeployShield", "SHIELD_OPTIONS", "shield_options", "shield_fields"]


class DeployShield:
    """The safety shield a policy set trained behind (``alongside.envs.shield``), on a deployed
    robot: each decided command rolled out over the set's horizon from the measured velocity
    against the current scan, the scans of the last ``memory`` decisions carried in the odometry
    frame (the person's returns left out) and the person where his tracked velocity carries him.
    Unlike the simulator's it has no look round at the start: what lies behind the ±110° laser
    is known only once the robot has seen it. ``profile``: the robot (None: ``fetch``), whose
    circle sets what counts as a hit (``AttendParams.for_robot``, ``shield_params``) and whose
    accelerations the roll-outs obey, as in the simulator's shield. ``options``: the set's shield
    options as :func:`shield_options` gives them (None: none, the shield's own margins), so the
    memory forgets what the current scan sees past (``clear_m``), the person has his own horizon
    (``person_horizon_s``) and his margin grows along the roll-out (``person_spread``) as they
    do in the simulator."""

    def __init__(self, horizon: float, laser: LaserParams = LaserParams(), profile: RobotProfile | None = None,
                 options: dict[str, float] | None = None) -> None:
        profile = profile if profile is not None else load_robot("fetch")
        self.attend = AttendParams.for_robot(profile, shield=horizon, **shield_fields(options))
        self.params = shield_params(self.attend)
        self.laser, self.robot = laser, profile.robot_params()
        self.angles = beam_angles(laser)
        self.dirs = np.stack([np.cos(self.angles), np.sin(self.angles)], -1)
        self.memory = ScanMemory(1, laser.n_beams, self.params)

    def __call__(self, cmd: np.ndarray, vel: np.ndarray, beams: np.ndarray, pose: np.ndarray, person: np.ndarray,
                 person_vel: np.ndarray, bounds: np.ndarray) -> np.ndarray:
        """The shielded (v, ω) of ``cmd``: ``vel`` the measured (v, ω), ``beams`` the policy's
        scan, ``pose`` the odometry pose, ``person`` and ``person_vel`` in the robot frame."""
        sp, rmax = self.params, self.laser.range_max
        pose, scan = np.asarray(pose, np.float64), np.asarray(beams, np.float64)[None]
        self.memory.forget_seen(scan, pose[None], self.angles, self.attend.laser_x)
        k = slice(None, None, sp.scan_stride)
        now = scan_points(scan[:, k], self.dirs[k, 0], self.dirs[k, 1], rmax)
        points = np.concatenate([now, self.memory.in_frame(pose[None])], 1)
        out = shield_commands(np.asarray(cmd, np.float64)[None], np.asarray(vel, np.float64)[None], points,
                              np.asarray(person, np.float64)[None], np.asarray(person_vel, np.float64)[None], bounds,
                              sp, self.robot.max_accel_v, self.robot.max_accel_w)[0]
        masked = mask_person(scan, np.asarray(person, np.float64)[None], self.dirs, 0.25, rmax)
        self.memory.add(np.zeros(1, np.int64), scan_points(masked, self.dirs[:, 0], self.dirs[:, 1], rmax), pose[None])
        return out


# a deployed file's names for a set's shield options (``alongside.shield_options``) → AttendParams' fields
SHIELD_OPTIONS = {"clear_m": "shield_clear", "person_horizon_s": "shield_person", "person_spread": "shield_spread"}


def shield_options(p: AttendParams) -> dict[str, float]:
    """The shield options of attending parameters ``p`` that are set, by their deployed names
    (``SHIELD_OPTIONS``): what :class:`DeployShield` takes and an exported follower records."""
    return {key: float(getattr(p, field)) for key, field in SHIELD_OPTIONS.items() if getattr(p, field) is not None}


def shield_fields(options: dict[str, float] | None) -> dict[str, float]:
    """``options`` (deployed names) as AttendParams' keyword arguments; an unknown name is refused."""
    if options is None:
        return {}
    if not isinstance(options, dict) or set(options) - set(SHIELD_OPTIONS):
        bad = sorted(set(options) - set(SHIELD_OPTIONS)) if isinstance(options, dict) else type(options).__name__
        raise ValueError(f"shield options {bad}: unknown. Fix: give a dict of {', '.join(SHIELD_OPTIONS)} "
                         "(or none), as shield_options() writes it.")
    return {SHIELD_OPTIONS[key]: float(value) for key, value in options.items()}
