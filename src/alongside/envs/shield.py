"""A safety shield round the policy's commands (ours, not the thesis'; docs/attending.md).

Each step the commanded (v, ω) is rolled out over a horizon T from the robot's current
velocity (acceleration-limited, as the velocity tracker follows it) against the laser's returns
— the current scan's and those of the last ``memory`` scans, carried in the odometry frame the
robot estimates, for what the laser no longer sees (it sees nothing behind the robot) — and
against the target person where his tracked velocity carries him. A command whose roll-out stays
clear is kept as it is. Otherwise the shield takes, from a grid of commands over the action
bounds (and the command itself scaled down), the one nearest the policy's among those that stay
clear for the whole horizon, or, where none does, the one that stays clear longest (a dynamic
window's search with the policy's command as the objective). "Clear" is: no pose of the roll-out
nearer than ``radius`` to a return, or than ``person_radius`` to the person, unless it is no
nearer than the robot is now (moving along a wall it already is close to is allowed). The
target person's returns are left out of the memory (he moves; the current scan and his tracked
position still hold him).

With a ``footprint`` (a robot profile's rectangle, or a disc not the thesis'), the distances are
measured from the footprint itself at each predicted pose, not from the turning point: the
returns and the person are carried into that pose's frame and their signed distance to the
footprint is tested against ``radius`` and ``person_radius`` (then gaps to the footprint's edge:
a box passes a wall 0.3 m beside it and stops short of one ahead). A roll-out then also holds the
command until the velocity reaches it (an stc step holds it that long, over 1 s for a fast
base's turns) and brakes to a stand at the acceleration limits, all of it clear (``brake``): at
1.8 m/s a command clear for 1 s can leave no room to stop (0.81 m at 2 m/s²). The thesis' disc
keeps the roll-out as it was.

With a ``person_horizon`` longer than ``horizon``, a roll-out clear of the returns goes on to
that horizon with the target person alone checked: a person walking at the robot is given way
to while a clear command is left (met within the short horizon, none may be, and the command
clear longest can cross his path), and the crowd and the walls keep the short one.

With a ``person_spread`` > 0 the person's margin grows along the roll-out: t s ahead it is
``person_radius`` + spread × his speed × t, the straight line at his velocity being only his
likeliest path (a person who turns leaves it by about that share of the way he walks).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from alongside.sim.robots import Footprint

FAR = 1e6  # m, where an empty memory slot's points and beams that hit nothing lie


@dataclass(frozen=True)
class ShieldParams:
    horizon: float = 1.0  # s, T
    radius: float = 0.45  # m, robot centre to a return counting as a hit (eps_obs + a margin)
    person_radius: float = 0.70  # m, robot centre to the person's centre (his 0.25 + eps_obs + a margin)
    samples: int = 10  # roll-out poses over the horizon
    grid: int = 7  # candidate commands per axis (grid × grid over the bounds)
    memory: int = 8  # past scans kept
    stride: int = 4  # every stride-th beam of a past scan is kept
    scan_stride: int = 2  # every scan_stride-th beam of the current scan is read
    # None: the robot is a point whose reach is ``radius`` (the thesis' disc); a footprint: radius
    # and person_radius are distances from its edge (signed, negative inside) at each predicted pose
    footprint: Footprint | None = None
    # with a footprint: the command held until the velocity reaches it, then braking to a stand,
    # must stay clear too (``_clear_time_foot``)
    brake: bool = True
    # m: each step, a remembered point (past scans, the start's look round) that the current scan
    # sees more than this far past is forgotten (a person who walked on; None: kept until its scan
    # leaves the memory, the start's all episode)
    clear: float | None = None
    # s: the target person alone is checked over this longer horizon (the returns over ``horizon``),
    # so a person walking at the robot is met with room to give way; None: ``horizon`` for both
    person_horizon: float | None = None
    # m per m walked: the person's margin grows by this share of the way he walks over the roll-out
    # (he may turn off the straight line it predicts him on); 0: the same margin all of it
    person_spread: float = 0.0

    def __post_init__(self) -> None:
        if not (self.horizon > 0 and self.radius > 0 and self.person_radius > 0):
            raise ValueError(f"ShieldParams: need horizon, radius and person_radius > 0, got {self.horizon}, "
                             f"{self.radius}, {self.person_radius}. Fix: pass positive values.")
        if self.samples < 1 or self.grid < 2 or self.memory < 0 or self.stride < 1 or self.scan_stride < 1:
            raise ValueError("ShieldParams: need samples ≥ 1, grid ≥ 2, memory ≥ 0 and strides ≥ 1. "
                             "Fix: pass such integers.")
        if self.clear is not None and not (np.isfinite(self.clear) and self.clear > 0):
            raise ValueError(f"ShieldParams.clear={self.clear}: must be > 0 m or None. Fix: use e.g. 0.3.")
        if self.person_horizon is not None and not (np.isfinite(self.person_horizon)
                                                    and self.person_horizon >= self.horizon):
            raise ValueError(f"ShieldParams.person_horizon={self.person_horizon}: must be ≥ horizon ({self.horizon} s) "
                             "or None. Fix: use e.g. 2.5.")
        if not (np.isfinite(self.person_spread) and 0.0 <= self.person_spread <= 1.0):
            raise ValueError(f"ShieldParams.person_spread={self.person_spread}: must be in [0, 1]. Fix: use e.g. 0.25, "
                             "or 0 for none.")
        if self.footprint is not None and not isinstance(self.footprint, Footprint):
            raise ValueError(f"ShieldParams.footprint={self.footprint!r}: need an alongside.sim.robots.Footprint "
                             "or None. Fix: e.g. load_robot('fast').footprint.")

    def packed(self) -> np.ndarray:
        """The kernels' footprint: (kind, a, b, c, reach, brake), kind 0 none, 1 a disc of radius a
        about the turning point, 2 a rectangle of centre a m ahead of it, half length b and half
        width c; reach the farthest point of the footprint from the turning point (m); brake 1.0
        where the roll-out ends in a stop (``brake``)."""
        fp = self.footprint
        if fp is None:
            return np.zeros(6)
        brake = float(self.brake)
        if fp.shape == "disc":
            return np.array([1.0, fp.radius, 0.0, 0.0, fp.radius, brake])
        return np.array([2.0, 0.5 * (fp.front - fp.rear), 0.5 * fp.length, 0.5 * fp.width, fp.circumscribed, brake])


def scan_points(scan: np.ndarray, cos: np.ndarray, sin: np.ndarray, range_max: float) -> np.ndarray:
    """(B, beams) ranges → (B, beams, 2) returns in the robot frame; beams that hit nothing
    (≥ range_max) lie at FAR."""
    r = np.where(scan >= range_max - 1e-6, FAR, scan.astype(np.float64))
    return np.stack([r * cos, r * sin], -1)


def frame_to_world(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """(B, P, 2) points in the frames of poses (B, 3) → the world (odometry) frame."""
    c, s = np.cos(pose[:, 2])[:, None], np.sin(pose[:, 2])[:, None]
    x, y = points[..., 0], points[..., 1]
    return np.stack([pose[:, 0:1] + c * x - s * y, pose[:, 1:2] + s * x + c * y], -1)


def world_to_frame(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """(B, P, 2) world points → the frames of poses (B, 3)."""
    c, s = np.cos(pose[:, 2])[:, None], np.sin(pose[:, 2])[:, None]
    dx, dy = points[..., 0] - pose[:, 0:1], points[..., 1] - pose[:, 1:2]
    return np.stack([c * dx + s * dy, c * dy - s * dx], -1)


@njit(cache=True)
def _clear_time(v_c, w_c, v0, w0, pts, n_pts, now_s, person, pvel, now_p, horizon, samples, radius, p_radius,
                acc_v, acc_w, grow):
    """Seconds the roll-out of command (v_c, ω_c) from velocity (v0, ω0) stays clear (horizon: all of it);
    the person's margin grows by ``grow`` m per s ahead."""
    dt = horizon / samples
    x = y = th = 0.0
    v, w = v0, w0
    r2 = radius * radius
    for k in range(1, samples + 1):
        v += min(max(v_c - v, -acc_v * dt), acc_v * dt)
        w += min(max(w_c - w, -acc_w * dt), acc_w * dt)
        x += v * dt * np.cos(th + 0.5 * w * dt)
        y += v * dt * np.sin(th + 0.5 * w * dt)
        th += w * dt
        t = k * dt
        px, py = person[0] + pvel[0] * t - x, person[1] + pvel[1] * t - y
        dp = np.sqrt(px * px + py * py)
        if dp < p_radius + grow * t and dp < now_p - 1e-3:
            return (k - 1) * dt
        best = FAR * FAR
        for i in range(n_pts):
            dx, dy = pts[i, 0] - x, pts[i, 1] - y
            d2 = dx * dx + dy * dy
            if d2 < best:
                best = d2
        if best < r2 and np.sqrt(best) < now_s - 1e-3:
            return (k - 1) * dt
    return horizon


@njit(cache=True)
def _foot_distance(foot, u, v):
    """Signed distance (m) of the point (u, v), in a pose's frame, to the footprint ``foot``
    (``ShieldParams.packed``): positive outside, negative inside."""
    if foot[0] == 1.0:
        return np.sqrt(u * u + v * v) - foot[1]
    qx, qy = abs(u - foot[1]) - foot[2], abs(v) - foot[3]
    if qx <= 0.0 and qy <= 0.0:
        return max(qx, qy)
    mx, my = max(qx, 0.0), max(qy, 0.0)
    return np.sqrt(mx * mx + my * my)


@njit(cache=True)
def _blocked(foot, x, y, th, t, pts, n_pts, thr, person, pvel, p_radius, now_p, grow):
    """Whether the footprint at pose (x, y, θ), t s ahead, meets a return nearer than ``thr`` or
    the person nearer than ``p_radius`` + ``grow`` · t and than now."""
    c, s = np.cos(th), np.sin(th)
    px, py = person[0] + pvel[0] * t - x, person[1] + pvel[1] * t - y
    dp = _foot_distance(foot, c * px + s * py, c * py - s * px)
    if dp < p_radius + grow * t and dp < now_p - 1e-3:
        return True
    far2 = (foot[4] + max(thr, 0.0)) ** 2  # a return beyond this from the turning point is clear of it
    for i in range(n_pts):
        dx, dy = pts[i, 0] - x, pts[i, 1] - y
        if dx * dx + dy * dy < far2 and _foot_distance(foot, c * dx + s * dy, c * dy - s * dx) < thr:
            return True
    return False


@njit(cache=True)
def _clear_time_foot(v_c, w_c, v0, w0, pts, n_pts, now_s, person, pvel, now_p, horizon, samples, radius, p_radius,
                     acc_v, acc_w, foot, grow):
    """``_clear_time`` measured from the footprint ``foot`` at each pose: a return within ``radius``
    of its edge, or the person's centre within ``p_radius``, and nearer than now. With ``brake``
    (foot[5]) the command is held at least until the velocity reaches it (an stc step holds it
    that long), then the robot brakes to a stand at the acceleration limits, and all of that must
    stay clear too: a command clear for the horizon may leave a fast base no room to stop. One
    blocked only past the horizon ranks just below the wholly clear ones."""
    dt = horizon / samples
    x = y = th = 0.0
    v, w = v0, w0
    thr = min(radius, now_s - 1e-3)  # a pose is blocked by any return nearer than this
    n_cmd = samples
    if foot[5] > 0.0:
        n_cmd = max(samples, int(np.ceil(max(abs(v_c - v0) / acc_v, abs(w_c - w0) / acc_w) / dt)))
    k, braking = 0, False
    while True:
        k += 1
        if k > n_cmd and not braking:
            if foot[5] == 0.0 or (v == 0.0 and w == 0.0):
                return horizon
            braking, v_c, w_c = True, 0.0, 0.0
        v += min(max(v_c - v, -acc_v * dt), acc_v * dt)
        w += min(max(w_c - w, -acc_w * dt), acc_w * dt)
        x += v * dt * np.cos(th + 0.5 * w * dt)
        y += v * dt * np.sin(th + 0.5 * w * dt)
        th += w * dt
        if _blocked(foot, x, y, th, k * dt, pts, n_pts, thr, person, pvel, p_radius, now_p, grow):
            return (k - 1) * dt if k <= samples else horizon - 0.5 * dt
        if braking and v == 0.0 and w == 0.0:
            return horizon


@njit(cache=True)
def _clear(v_c, w_c, v0, w0, pts, n_pts, now_s, person, pvel, now_p, horizon, samples, radius, p_radius, acc_v, acc_w,
           foot, grow):
    if foot[0] == 0.0:
        return _clear_time(v_c, w_c, v0, w0, pts, n_pts, now_s, person, pvel, now_p, horizon, samples, radius, p_radius,
                           acc_v, acc_w, grow)
    return _clear_time_foot(v_c, w_c, v0, w0, pts, n_pts, now_s, person, pvel, now_p, horizon, samples, radius,
                            p_radius, acc_v, acc_w, foot, grow)


@njit(cache=True)
def _clear_long(v_c, w_c, v0, w0, pts, n_pts, now_s, person, pvel, now_p, horizon, samples, radius, p_radius, acc_v,
                acc_w, foot, grow, p_horizon, p_samples):
    """Seconds the roll-out stays clear of the returns over ``horizon`` and of the person over
    ``p_horizon`` (≥ horizon): ``_clear``'s time where a return blocks it, else the person's alone
    over the longer roll-out (the same step); ``p_horizon``: wholly clear."""
    t = _clear(v_c, w_c, v0, w0, pts, n_pts, now_s, person, pvel, now_p, horizon, samples, radius, p_radius, acc_v,
               acc_w, foot, grow)
    if t < horizon or p_samples <= samples:  # blocked; or his horizon within the short one's last step: clear
        return t if t < horizon else p_horizon
    return _clear(v_c, w_c, v0, w0, pts, 0, FAR, person, pvel, now_p, p_horizon, p_samples, radius, p_radius, acc_v,
                  acc_w, foot, grow)


@njit(cache=True)
def _shield(cmd, vel, pts, person, pvel, bounds, horizon, samples, radius, p_radius, grid, acc_v, acc_w, foot,
            p_horizon, p_samples, spread, out):
    b_n, n_pts = pts.shape[0], pts.shape[1]
    span_v, span_w = bounds[1] - bounds[0], bounds[3] - bounds[2]
    for b in range(b_n):
        near = np.empty((n_pts, 2))
        m = 0
        now_s = FAR
        # no roll-out's pose hits beyond this (a footprint: its farthest point from the turning point
        # further; braking: a roll-out held until the velocity matches, then the stop)
        top = max(abs(bounds[0]), abs(bounds[1]), abs(vel[b, 0]))
        travel = horizon
        if foot[5] > 0.0:
            match = max((top + max(abs(bounds[0]), abs(bounds[1]))) / acc_v,
                        (max(abs(bounds[2]), abs(bounds[3])) + abs(vel[b, 1])) / acc_w)
            travel = max(horizon, match + horizon / samples) + top / (2.0 * acc_v)
        reach = top * travel + radius + foot[4]
        for i in range(n_pts):
            d = np.sqrt(pts[b, i, 0] ** 2 + pts[b, i, 1] ** 2)
            now_s = min(now_s, d if foot[0] == 0.0 else _foot_distance(foot, pts[b, i, 0], pts[b, i, 1]))
            if d < reach:
                near[m, 0], near[m, 1] = pts[b, i, 0], pts[b, i, 1]
                m += 1
        now_p = np.sqrt(person[b, 0] ** 2 + person[b, 1] ** 2) if foot[0] == 0.0 else \
            _foot_distance(foot, person[b, 0], person[b, 1])
        grow = spread * np.sqrt(pvel[b, 0] ** 2 + pvel[b, 1] ** 2)  # m/s: his margin's growth, once per world
        args = (vel[b, 0], vel[b, 1], near, m, now_s, person[b], pvel[b], now_p, horizon, samples, radius, p_radius,
                acc_v, acc_w, foot, grow, p_horizon, p_samples)
        out[b, 0], out[b, 1] = cmd[b, 0], cmd[b, 1]
        if _clear_long(cmd[b, 0], cmd[b, 1], *args) >= p_horizon:
            continue
        best_t, best_cost = -1.0, np.inf
        n_c = grid * grid + 4
        for c in range(n_c):
            if c < 4:  # the command scaled down, its turn kept
                v_c, w_c = cmd[b, 0] * (3 - c) / 4.0, cmd[b, 1]
            else:
                i, j = (c - 4) // grid, (c - 4) % grid
                v_c = bounds[0] + span_v * i / (grid - 1)
                w_c = bounds[2] + span_w * j / (grid - 1)
            t = _clear_long(v_c, w_c, *args)
            cost = abs(v_c - cmd[b, 0]) / span_v + abs(w_c - cmd[b, 1]) / span_w
            if t > best_t + 1e-9 or (abs(t - best_t) <= 1e-9 and cost < best_cost):
                best_t, best_cost = t, cost
                out[b, 0], out[b, 1] = v_c, w_c
    return out


def shield_commands(cmd: np.ndarray, vel: np.ndarray, points: np.ndarray, person: np.ndarray, person_vel: np.ndarray,
                    bounds: np.ndarray, p: ShieldParams, max_accel_v: float, max_accel_w: float) -> np.ndarray:
    """The shielded commands (B, 2). cmd, vel (B, 2) (v, ω); points (B, P, 2) returns and person,
    person_vel (B, 2) his position and velocity, all in the robot frame; bounds (v_min, v_max,
    ω_min, ω_max)."""
    out = np.empty_like(cmd, dtype=np.float64)
    p_horizon = float(p.horizon if p.person_horizon is None else p.person_horizon)
    p_samples = int(np.ceil(p.samples * p_horizon / p.horizon - 1e-9))  # the short roll-out's step; samples if none
    return _shield(np.ascontiguousarray(cmd, np.float64), np.ascontiguousarray(vel, np.float64),
                   np.ascontiguousarray(points, np.float64), np.ascontiguousarray(person, np.float64),
                   np.ascontiguousarray(person_vel, np.float64), np.asarray(bounds, np.float64), float(p.horizon),
                   int(p.samples), float(p.radius), float(p.person_radius), int(p.grid), float(max_accel_v),
                   float(max_accel_w), p.packed(), p_horizon, p_samples, float(p.person_spread), out)


class ScanMemory:
    """The last ``memory`` scans of each world, every ``stride``-th beam, as world-frame points,
    and the room round the episode's start (a scan ahead and one behind, kept all episode: what
    a robot's map tells it lies where its laser does not look)."""

    def __init__(self, batch: int, beams: int, p: ShieldParams) -> None:
        self.p = p
        self.keep = np.arange(0, beams, p.stride)
        self.points = np.full((batch, p.memory, self.keep.size, 2), FAR)
        self.base = np.full((batch, 2 * self.keep.size, 2), FAR)
        self.slot = np.zeros(batch, np.int64)

    def clear(self, worlds: np.ndarray) -> None:
        self.points[worlds] = FAR
        self.base[worlds] = FAR
        self.slot[worlds] = 0

    def set_base(self, worlds: np.ndarray, ahead: np.ndarray, behind: np.ndarray, pose: np.ndarray) -> None:
        """The start's surroundings: robot-frame points (B, beams, 2) of a scan at ``pose`` (B, 3)
        and of one with the heading turned by π (in that turned frame)."""
        turned = pose.copy()
        turned[:, 2] += np.pi
        self.base[worlds] = np.concatenate([frame_to_world(ahead[worlds][:, self.keep], pose[worlds]),
                                            frame_to_world(behind[worlds][:, self.keep], turned[worlds])], 1)

    def add(self, worlds: np.ndarray, robot_points: np.ndarray, pose: np.ndarray) -> None:
        """Store robot-frame points (B, beams, 2) of ``worlds`` taken at ``pose`` (B, 3)."""
        if self.p.memory == 0 or len(worlds) == 0:
            return
        pts = frame_to_world(robot_points[worlds][:, self.keep], pose[worlds])
        self.points[worlds, self.slot[worlds]] = pts
        self.slot[worlds] = (self.slot[worlds] + 1) % self.p.memory

    def forget_seen(self, scan: np.ndarray, pose: np.ndarray, angles: np.ndarray, laser_x: float) -> None:
        """Forget every remembered point that the current scan (B, beams) ranges, taken at the
        odometry poses (B, 3) by a laser ``laser_x`` m ahead of the turning point whose beams lie
        at the evenly spaced ``angles``, sees more than ``clear`` m past: the beam nearest its
        bearing reaches beyond it. Points behind the laser's view, or hidden behind a nearer
        return, are kept."""
        if self.p.clear is None:
            return
        b = self.points.shape[0]
        da = (angles[-1] - angles[0]) / (len(angles) - 1)
        pose, scan = np.ascontiguousarray(pose, np.float64), np.ascontiguousarray(scan, np.float64)  # once per tick
        for held in (self.points.reshape(b, -1, 2), self.base):
            _forget_seen(held, pose, scan, float(angles[0]), float(da), float(laser_x), float(self.p.clear), FAR)

    def in_frame(self, pose: np.ndarray) -> np.ndarray:
        """(B, (memory + 2)·kept beams, 2): every remembered point in the frames of poses (B, 3)."""
        b = self.points.shape[0]
        return world_to_frame(np.concatenate([self.base, self.points.reshape(b, -1, 2)], 1), pose)


@njit(cache=True)
def _forget_seen(held, pose, scan, a0, da, laser_x, tol, far):  # pragma: no cover - numba
    """ScanMemory.forget_seen's loop, in place on ``held`` (B, P, 2) world points."""
    n = scan.shape[1]
    for b in range(held.shape[0]):
        c, s = np.cos(pose[b, 2]), np.sin(pose[b, 2])
        for i in range(held.shape[1]):
            dx, dy = held[b, i, 0] - pose[b, 0], held[b, i, 1] - pose[b, 1]
            x, y = c * dx + s * dy - laser_x, c * dy - s * dx
            r = np.sqrt(x * x + y * y)
            if r > 0.5 * far:
                continue
            j = int(np.rint((np.arctan2(y, x) - a0) / da))
            if 0 <= j < n and scan[b, j] > r + tol:
                held[b, i, 0] = far
                held[b, i, 1] = far
