"""A recorded following run measured as the simulator measures an episode (``alongside follow``'s
metrics.json and trajectories.json), whatever recorded it: a rosbag of ROS 1
(:func:`alongside.deploy.ros_bridge.bag_metrics`), an MCAP file of ROS 2
(:func:`alongside.deploy.ros2_bag.mcap_metrics`), or the simulated robot's own ticks.

The episode starts at the first non-zero command. At each odometry pose, with the latest target
pose and scan before it: a collision where the scan's nearest range is below ε_obs (the
simulator's crash test, thesis §3.2), at a spot where within ``success_radius`` of the person's
left or right spot with |α| < ``success_alpha`` and no collision, holding a side where within
``hold_radius`` of a spot after first reaching one (``FollowParams``). Each pose counts for the
time until the next one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from alongside.envs.attending import spot_positions, wrap_angle
from alongside.integration.following import FollowParams
from alongside.sim.maps import HUMAN_RADIUS

__all__ = ["Recording", "run_metrics", "TRAJECTORY_COLUMNS"]

TRAJECTORY_COLUMNS = ["t", "x", "y", "yaw", "px", "py", "pheading", "d_person", "choice"]  # as alongside follow's


@dataclass
class Recording:
    """What a recorder saw, each row (time s, ...) in the order recorded:
    ``odom`` (t, x, y, yaw), ``target`` (t, x, y, heading) in the same fixed frame,
    ``cmd`` (t, v, ω), ``choice`` (t, choice), ``scan_min`` (t, nearest range m); ``messages``:
    the count per topic."""

    odom: list[tuple[float, float, float, float]] = field(default_factory=list)
    target: list[tuple[float, float, float, float]] = field(default_factory=list)
    cmd: list[tuple[float, float, float]] = field(default_factory=list)
    choice: list[tuple[float, int]] = field(default_factory=list)
    scan_min: list[tuple[float, float]] = field(default_factory=list)
    messages: dict[str, int] = field(default_factory=dict)


def _latest(rows: list, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(values (N, k) of the latest row at or before each time t (N,), valid (N,))."""
    if not rows:
        return np.zeros((len(t), 1)), np.zeros(len(t), bool)
    a = np.asarray(sorted(rows, key=lambda r: r[0]), np.float64)
    i = np.searchsorted(a[:, 0], t, side="right") - 1
    return a[np.maximum(i, 0), 1:], i >= 0


def run_metrics(rec: Recording, source: str, fp: FollowParams = FollowParams(),
                person_radius: float = HUMAN_RADIUS, robot_radius: float | None = None
                ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """(metrics, trajectories) of one recorded run: the keys of ``alongside follow``'s
    metrics.json that a recording can measure (one episode: rates are 0.0 or 1.0), then what
    only a recording has (message counts, the command rate and range); trajectories.json's one
    episode, its rows (t from the episode's start, robot pose, person pose, centre distance,
    the last choice). ``source`` names the file in errors. ``fp``: the following task's
    parameters (another robot: ``FollowParams.for_robot``); ``robot_radius`` (m) for the gaps,
    None: the robot's circle, ``fp.attend.robot_radius``."""
    robot_radius = fp.attend.robot_radius if robot_radius is None else robot_radius
    if not rec.odom or not rec.target or not rec.cmd:
        raise ValueError(f"{source}: messages per topic {rec.messages}; need odometry, a target pose and commands. "
                         "Fix: record odom, target_pose and cmd_vel while the follower runs.")
    c = np.asarray(rec.cmd, np.float64)
    moving = np.nonzero((c[:, 1] != 0) | (c[:, 2] != 0))[0]
    t0 = float(c[moving[0], 0]) if moving.size else float(c[0, 0])
    o = np.asarray(sorted(rec.odom), np.float64)
    person, known = _latest(rec.target, o[:, 0])
    keep = known & (o[:, 0] >= t0)
    if not keep.any():
        raise ValueError(f"{source}: no odometry after both the first command (t = {t0:.2f} s) and a target pose. "
                         "Fix: record for longer.")
    o, person = o[keep], person[keep]
    t = o[:, 0]
    ap = fp.attend
    d = np.hypot(person[:, 0] - o[:, 1], person[:, 1] - o[:, 2])  # centre distance
    spots = spot_positions(person[:, :2], person[:, 2], ap.spot_offset)  # (N, 2, 2) fixed frame
    d_spots = np.hypot(*(spots - o[:, None, 1:3]).transpose(2, 0, 1))  # (N, 2)
    alpha = wrap_angle(person[:, 2] - o[:, 3])
    scan, seen = _latest(rec.scan_min, t)
    crash = seen & (scan[:, 0] < ap.eps_obs)
    at = (d_spots < ap.success_radius).any(-1) & (np.abs(alpha) < ap.success_alpha) & ~crash
    dt = np.diff(t, append=t[-1])
    duration = float(t[-1] - t0)
    first = float(t[np.argmax(at)]) if at.any() else None
    after = t >= (first if first is not None else math.inf)
    t_after, t_at = float((dt * after).sum()), float((dt * at).sum())
    t_held = float((dt * (after & (d_spots.min(-1) < fp.hold_radius))).sum())
    reached = first is not None
    collision = bool(crash.any()) if rec.scan_min else None
    held = reached and t_held >= fp.hold_share * t_after
    choice, chosen = _latest(rec.choice, t)
    choice = np.where(chosen, choice[:, 0], -1).astype(int)
    decided = choice >= 0
    share = {k: float((dt * (choice == i)).sum() / max((dt * decided).sum(), 1e-9)) if decided.any() else None
             for k, i in (("left", 0), ("nav", 1), ("right", 2))}
    decisions = c[np.r_[True, np.any(np.diff(c[:, 1:], axis=0) != 0, axis=1)]]  # a held command counts once
    da = np.abs(np.diff(decisions[decisions[:, 0] >= t0, 1:], axis=0))
    span = float(c[-1, 0] - c[0, 0])
    metrics = {
        "episodes": 1,
        "collision": None if collision is None else float(collision),  # None: no scan recorded
        "duration_s": duration,
        "reached": float(reached),
        "reached_and_held": float(held and not collision),
        "time_to_spot_s": None if first is None else first - t0,
        "time_at_spot": t_at / max(duration, 1e-9),
        "min_d_person_m": float(d.min()),
        "min_gap_m": float(d.min() - person_radius - robot_radius),
        "choice": share,
        "mean_abs_dv": float(da[:, 0].mean()) if len(da) else 0.0,
        "mean_abs_dw": float(da[:, 1].mean()) if len(da) else 0.0,
        # what only a recording has
        "source": source, "messages": rec.messages, "start_s": t0, "end_s": float(t[-1]),
        "side": None if first is None else ("left" if d_spots[np.argmax(at), 0] < d_spots[np.argmax(at), 1] else "right"),
        "time_at_spot_s": t_at, "share_at_spot_after_reaching": t_at / t_after if t_after > 0 else 0.0,
        "final_d_spot_m": float(d_spots[-1].min()),
        "cmd_rate_hz": (len(c) - 1) / span if span > 0 else 0.0,
        "cmd_finite": bool(np.all(np.isfinite(c[:, 1:]))),
        "cmd_v_range": [float(c[:, 1].min()), float(c[:, 1].max())],
        "cmd_w_range": [float(c[:, 2].min()), float(c[:, 2].max())],
    }
    rows = np.column_stack([t - t0, o[:, 1:4], person, d]).round(4).tolist()
    trajectory = {"columns": TRAJECTORY_COLUMNS, "collision": bool(collision), "reached_and_held": bool(held),
                  "rows": [r + [int(k)] for r, k in zip(rows, choice)]}
    return metrics, [trajectory]
