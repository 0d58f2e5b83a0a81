"""The simulator as a robot, whatever the middleware: one world of a following map stepped tick
by tick under a (v, ω) command (:class:`SimRobot`), the loop that runs it in lockstep with a
follower or in real time (:func:`drive`), and the fields of the messages it sends. The ROS 1
bridge (:mod:`alongside.deploy.ros_bridge`) and the ROS 2 one (:mod:`alongside.deploy.ros2_bridge`)
only publish and subscribe around them.

The robot is a profile (``BridgeParams.robot``: ``fetch``, ``fast`` or a profile file;
:mod:`alongside.sim.robots`), driven as training drives it: its accelerations and footprint in
the simulator (``robot_sim_params``), its circle in the ground truth's gaps
(``FollowParams.for_robot``). The base takes any command (v, ω) as it comes; the follower bounds
them to the profile's range.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from alongside import sim
from alongside.deploy.measure import Recording, run_metrics
from alongside.deploy.relay import quaternion
from alongside.integration.following import FollowingTask, FollowParams
from alongside.sim.robots import load_robot
from alongside.tasks.robot import robot_sim_params

__all__ = ["BridgeParams", "SimRobot", "CommandInbox", "drive", "fill_odom", "fill_target", "fill_scan"]


@dataclass(frozen=True)
class BridgeParams:
    """Rates and frames of the simulated robot."""

    map: str = "follow"  # map name or YAML path with a person
    seed: int = 0  # seed of the start pose (world seeded as in `alongside follow --seed`)
    robot: str = "fetch"  # robot profile (name or file): the base's accelerations and footprint
    speed: float = 1.0  # simulated seconds per wall-clock second
    duration: float | None = None  # simulated s before the bridge exits (None: until shut down)
    scan_rate: float = 12.5  # Hz, laser scans and target poses (multiple of the tick: every 4 ticks of 0.02 s)
    odom_rate: float = 25.0  # Hz, odometry and /tf
    cmd_timeout: float = 0.5  # s: a cmd_vel older than this reads as zero (the base's own watchdog)
    odom_frame: str = "odom"
    base_frame: str = "base_link"
    laser_frame: str = "laser"

    def __post_init__(self) -> None:
        for name in ("speed", "scan_rate", "odom_rate", "cmd_timeout"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"BridgeParams.{name}={v}: must be > 0. Fix: e.g. {BridgeParams.__dict__[name]}.")
        if self.duration is not None and not self.duration > 0:
            raise ValueError(f"--duration {self.duration}: must be > 0 s. Fix: leave it out to run until stopped.")


class SimRobot:
    """One world of the following task stepped tick by tick under a (v, ω) command, with the
    task's own geometry for the ground-truth metrics. ``truth``: keep every tick's pose and
    command, measured at the end as a recording is (``summary()["metrics"]``; about 80 MB an
    hour, so the bridges keep it for runs with a duration). ``robot``: the profile (name or
    file) of the base; a bad one is refused with the loader's one line."""

    def __init__(self, map_name: str = "follow", seed: int = 0, truth: bool = True, robot: str = "fetch") -> None:
        self.profile = load_robot(robot)
        self.params = FollowParams.for_robot(self.profile, interface="continuous")
        self.task = FollowingTask(num_worlds=1, map=map_name, params=self.params,
                                  sim_params=robot_sim_params(self.profile))
        self.task.seed([seed])
        self.task.reset(np.array([0]))
        self.dt = self.task.sim_params.dt
        self.t = 0.0
        self.first_at: float | None = None
        self.t_at = 0.0
        self.start_d = self.min_d = float(self.task.d_person()[0])
        self.contacts = 0
        self.truth = Recording() if truth else None  # every tick's ground truth
        self._log_pose()

    def _log_pose(self) -> None:
        if self.truth is None:
            return
        pose, person = self.task.state.robot.pose[0], self.task.person_pose[0]
        self.truth.odom.append((self.t, *map(float, pose)))
        self.truth.target.append((self.t, *map(float, person)))

    def tick(self, v: float, w: float) -> None:
        s = self.task.state
        s.robot.cmd[0] = (v, w)
        if self.truth is not None:
            self.truth.cmd.append((self.t, float(v), float(w)))
        sim.tick(s, self.task.sim_params)
        self.t += self.dt
        at = bool(self.task.at_spots()[0].any())
        if at and self.first_at is None:
            self.first_at = self.t
        self.t_at += self.dt * at
        self.min_d = min(self.min_d, float(self.task.d_person()[0]))
        self.contacts += bool(s.robot.contact[0])
        self._log_pose()

    def scan(self) -> np.ndarray:
        sim.scan(self.task.state, self.task.sim_params, self.task.scan)
        ranges = self.task.scan[0]
        if self.truth is not None:
            self.truth.scan_min.append((self.t, float(ranges.min())))
        return ranges

    def summary(self) -> dict[str, Any]:
        out = {"sim_s": round(self.t, 3), "time_to_spot_s": self.first_at, "time_at_spot_s": round(self.t_at, 3),
               "start_d_person_m": round(self.start_d, 4), "min_d_person_m": round(self.min_d, 4),
               "contact_ticks": self.contacts}
        if self.truth is not None and self.truth.cmd:
            out["metrics"] = run_metrics(self.truth, "the simulated robot", self.params)[0]
        return out


class CommandInbox:
    """The latest cmd_vel, when it came (simulated s), and an event set by every reply."""

    def __init__(self) -> None:
        self.v, self.w, self.t = 0.0, 0.0, -math.inf
        self.replied = threading.Event()

    def put(self, v: float, w: float, t: float) -> bool:
        """Take (v, ω) at simulated time t; False (and the last one kept) where it is not finite."""
        ok = math.isfinite(v) and math.isfinite(w)
        if ok:
            self.v, self.w, self.t = float(v), float(w), t
        self.replied.set()
        return ok

    def fresh(self, now: float, timeout: float) -> tuple[float, float]:
        """(v, ω), zero where the last command is older than ``timeout`` s (the base's watchdog)."""
        return (self.v, self.w) if now - self.t <= timeout else (0.0, 0.0)


def drive(robot: SimRobot, p: BridgeParams, lockstep: bool, inbox: CommandInbox,
          publish: Callable[[float, bool, bool, float], None], alive: Callable[[], bool],
          log_error: Callable[[str], None], node: str) -> dict[str, Any]:
    """Run ``robot`` until ``alive()`` turns false or ``p.duration`` simulated s passed; returns
    its ground-truth summary with the wall time and the count of lag resets.

    ``publish(t, odom, scan, period)`` sends what goes out at simulated time t: the clock always,
    odometry where ``odom``, scan and target pose where ``scan`` (``period`` s apart). In
    ``lockstep`` every tick sends everything and the next tick waits for the follower's reply
    (``node`` names its command in the error when none comes). Otherwise simulated time runs at
    ``p.speed`` × wall time, the topics at their rates, and a command older than
    ``p.cmd_timeout`` reads as zero."""
    scan_every = max(1, round(1.0 / (p.scan_rate * robot.dt)))
    odom_every = max(1, round(1.0 / (p.odom_rate * robot.dt)))
    base_sim, k, resets = 0.0, 0, 0

    def running() -> bool:
        return alive() and (p.duration is None or robot.t < p.duration - 1e-9)

    start = base_wall = time.monotonic()
    if lockstep:
        wait = 300.0  # s of wall time for the first reply (the follower loading its policies)
        while running():
            inbox.replied.clear()
            publish(robot.t, True, True, robot.dt)
            asked = time.monotonic()
            while not inbox.replied.wait(0.1) and alive() and time.monotonic() - asked < wait:
                pass
            if not inbox.replied.is_set():
                if alive():
                    log_error(f"no cmd_vel within {wait} s of the inputs at t = {robot.t:.2f} s: is `{node}` running?")
                break
            wait = 10.0
            robot.tick(inbox.v, inbox.w)
    else:
        while running():
            robot.tick(*inbox.fresh(robot.t, p.cmd_timeout))
            k += 1
            publish(robot.t, k % odom_every == 0, k % scan_every == 0, scan_every * robot.dt)
            # keep simulated time at `speed` × wall time; after a stall, carry on from now (no burst)
            lag = base_wall + (robot.t - base_sim) / p.speed - time.monotonic()
            if lag > 0:
                time.sleep(lag)
            elif lag < -0.1:
                base_wall, base_sim, resets = time.monotonic(), robot.t, resets + 1
    return {**robot.summary(), "wall_s": round(time.monotonic() - start, 3), "lag_resets": resets}


# ---- message fields (ROS 1 and ROS 2 messages have the same ones; the stamp is the transport's) ----
def _pose_into(pose_msg, x: float, y: float, yaw: float) -> None:
    pose_msg.position.x, pose_msg.position.y = x, y
    o = pose_msg.orientation
    o.x, o.y, o.z, o.w = quaternion(yaw)


def fill_odom(od, robot: SimRobot, p: BridgeParams, stamp):
    """nav_msgs/Odometry: the ground-truth pose and measured (v, ω) in the odometry frame."""
    pose, vel = robot.task.state.robot.pose[0], robot.task.state.robot.odom[0]
    od.header.stamp, od.header.frame_id, od.child_frame_id = stamp, p.odom_frame, p.base_frame
    _pose_into(od.pose.pose, *map(float, pose))
    od.twist.twist.linear.x, od.twist.twist.angular.z = float(vel[0]), float(vel[1])
    return od


def fill_target(ps, robot: SimRobot, p: BridgeParams, stamp):
    """geometry_msgs/PoseStamped: the person's pose in the odometry frame."""
    ps.header.stamp, ps.header.frame_id = stamp, p.odom_frame
    _pose_into(ps.pose, *map(float, robot.task.person_pose[0]))
    return ps


def fill_scan(sc, robot: SimRobot, p: BridgeParams, stamp, period: float, ranges: Callable[[np.ndarray], Any]):
    """sensor_msgs/LaserScan: a scan taken now, ``ranges`` converting the (n_beams,) float32 m
    into the transport's sequence type."""
    laser = robot.task.sim_params.laser
    sc.header.stamp, sc.header.frame_id = stamp, p.laser_frame
    sc.angle_min, sc.angle_max = -laser.fov / 2, laser.fov / 2
    sc.angle_increment = laser.fov / (laser.n_beams - 1)
    sc.scan_time = period
    sc.range_min, sc.range_max = laser.range_min, laser.range_max
    sc.ranges = ranges(robot.scan())
    return sc
