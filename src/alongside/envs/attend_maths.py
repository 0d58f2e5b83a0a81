"""The attending task's maths, pure and vectorized: angles and frames, the attending spots, the
person masked out of a scan, and the U-shaped position reward and the orientation reward
(thesis Fig. 4.2; the formulas are ours, written out with plots in docs/rewards.md).

Person frame: x along the person's heading, y to his left; the robot's position there in polar
form is (ρ, φ), φ = 0 in front of him, φ = +π/2 at his left, φ = ±π directly behind.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SIDES", "wrap_angle", "to_frame", "straight_carrot", "spot_positions", "mask_person", "angular_profile",
           "radial_profile", "position_reward", "orientation_reward", "point_clearance"]

SIDES = ("left", "right", "both")


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to (−π, π] rad."""
    return np.pi - np.mod(np.pi - np.asarray(a, np.float64), 2 * np.pi)


def to_frame(xy: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """World points (..., 2) m → the frame of a pose (x, y, heading) (..., 3): x along the
    heading, y to its left (the person frame for the person's pose, the robot frame for the
    robot's)."""
    d = np.asarray(xy, np.float64) - pose[..., :2]
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    return np.stack([c * d[..., 0] + s * d[..., 1], c * d[..., 1] - s * d[..., 0]], -1)


def straight_carrot(robot: np.ndarray, target: np.ndarray, ahead: float) -> np.ndarray:
    """(..., 2) m: the point ``ahead`` m along the straight line from ``robot`` (..., 2) to
    ``target`` (..., 2), or ``target`` where it is nearer (a planner's waypoint where no map is
    known: a walking person, a deployed robot)."""
    to_target = target - robot
    d = np.linalg.norm(to_target, axis=-1, keepdims=True)
    return np.where(d > ahead, robot + to_target * (ahead / np.maximum(d, 1e-9)), target)


def spot_positions(person: np.ndarray, heading: np.ndarray, offset: float | np.ndarray) -> np.ndarray:
    """(B, 2, 2) the left [:, 0] and the right [:, 1] attending spot of persons at ``person``
    (B, 2) facing ``heading`` (B,), ``offset`` m (or (B,) m) to each side, in the frame those are given in."""
    lat = np.asarray(offset)[..., None] * np.stack([-np.sin(heading), np.cos(heading)], -1)  # to his left
    return np.stack([person + lat, person - lat], 1)


def mask_person(scan: np.ndarray, person: np.ndarray, beam_dirs: np.ndarray, radius: np.ndarray | float,
                range_max: float) -> np.ndarray:
    """(B, beams) ``scan`` with the beams that meet the person's disc (centre ``person`` (B, 2) in
    the scan's frame, ``radius`` m; ``beam_dirs`` (beams, 2) unit vectors) set to ``range_max``."""
    along = person @ beam_dirs.T  # (B, beams): the person's centre along each beam
    across2 = (person**2).sum(-1, keepdims=True) - along**2
    r = np.asarray(radius) + 0.02
    hit = (along > 0) & (across2 < r**2) & (scan >= along - r - 0.05)  # his disc is what the beam meets
    return np.where(hit, range_max, scan)


def angular_profile(phi: np.ndarray, side: str = "both", behind: float = -0.5, other: float = -0.75,
                    front_band: float = np.pi / 4) -> np.ndarray:
    """h(φ) ∈ [−1, 1]: piecewise linear in the robot's bearing φ (rad) around the person.

    1 at a rewarded spot (φ = +π/2 left, −π/2 right), ``behind`` directly behind (φ = ±π),
    ``other`` at the unrewarded spot (side "left"/"right"), −1 from ``front_band`` ahead of a
    spot to straight ahead (φ = 0). Linear between these knots, so h rises monotonically along
    the half-ring behind the person toward the rewarded spot(s), and its peak is a kink: being
    exactly at the spot pays noticeably more than being near it.
    """
    if side not in SIDES:
        raise ValueError(f"side={side!r}: unknown. Fix: use one of {list(SIDES)}.")
    left = 1.0 if side in ("left", "both") else other
    right = 1.0 if side in ("right", "both") else other
    xp = [-np.pi, -np.pi / 2, -np.pi / 2 + front_band, np.pi / 2 - front_band, np.pi / 2, np.pi]
    fp = [behind, right, -1.0, -1.0, left, behind]
    return np.interp(wrap_angle(phi), xp, fp)


def radial_profile(rho: np.ndarray, d_spot: float = 1.0, ring_out: float = 4.0, ring_in: float = 0.35,
                   ring_near: float = 0.5) -> np.ndarray:
    """k(ρ) ∈ [−1, 1]: 1 on the ring of the spots (ρ = d_spot, m). Outward it falls steeply to 0
    at ``ring_near`` m beyond the ring (being a little off the spot costs), then gently to −1 at
    ``ring_out`` m beyond it (a gradient over the whole start region); inward linearly to −1 at
    ``ring_in`` m inside it (where the laser would read a collision with the person); −1 past
    those."""
    rho = np.asarray(rho, np.float64)
    out = rho - d_spot
    k_out = np.where(out <= ring_near, 1.0 - out / ring_near, -(out - ring_near) / (ring_out - ring_near))
    k_in = 1.0 - 2.0 * (d_spot - rho) / ring_in
    return np.maximum(np.where(rho >= d_spot, k_out, k_in), -1.0)


def position_reward(xy_person: np.ndarray, params) -> np.ndarray:
    """U-shaped position reward r_pos ∈ [−1, 1] of robots at person-frame points (..., 2) m:
    r_pos = w_angle·h(φ) + (1 − w_angle)·k(ρ), (ρ, φ) the points in polar form (docs/rewards.md);
    ``params``: an :class:`~alongside.envs.attending.AttendParams`.
    1 exactly at a rewarded spot, less everywhere else."""
    p = params
    x, y = xy_person[..., 0], xy_person[..., 1]
    h = angular_profile(np.arctan2(y, x), p.side, p.behind_reward, p.other_side_reward, p.front_band)
    k = radial_profile(np.hypot(x, y), p.spot_offset, p.ring_out, p.ring_in, p.ring_near)
    return p.w_angle * h + (1.0 - p.w_angle) * k


def orientation_reward(alpha: np.ndarray, eps: float = float(np.deg2rad(10.0))) -> np.ndarray:
    """r_ori ∈ [−1, 1] from α, the person's heading relative to the robot's (rad): 1 while
    |α| ≤ ε, then linear down to −1 at |α| = π (the robot faces the opposite way)."""
    a = np.abs(wrap_angle(alpha))
    return np.where(a <= eps, 1.0, 1.0 - 2.0 * (a - eps) / (np.pi - eps))


def point_clearance(state, b: int, xy: np.ndarray) -> float:
    """Distance (m) from the point xy to the nearest surface of world b of a ``SimState``: cylinders, boxes,
    walls and humans (humans at their current poses)."""
    g, h = state.geometry, state.humans
    x, y = float(xy[0]), float(xy[1])
    d = [np.inf]
    c = g.circles[b, : g.n_circles[b]]
    d.append(np.min(np.hypot(c[:, 0] - x, c[:, 1] - y) - c[:, 2], initial=np.inf))
    hp, hr = h.pose[b, : h.n[b]], h.radius[b, : h.n[b]]
    d.append(np.min(np.hypot(hp[:, 0] - x, hp[:, 1] - y) - hr, initial=np.inf))
    bx = g.boxes[b, : g.n_boxes[b]]  # centre, half extents, cos, sin
    if len(bx):
        dx, dy = x - bx[:, 0], y - bx[:, 1]
        u, v = bx[:, 4] * dx + bx[:, 5] * dy, bx[:, 4] * dy - bx[:, 5] * dx
        qx, qy = np.abs(u) - bx[:, 2], np.abs(v) - bx[:, 3]
        out = np.hypot(np.maximum(qx, 0), np.maximum(qy, 0)) + np.minimum(np.maximum(qx, qy), 0)
        d.append(out.min())
    sg = g.segments[b, : g.n_segments[b]]
    if len(sg):
        e = sg[:, 2:] - sg[:, :2]
        t = np.clip(((x - sg[:, 0]) * e[:, 0] + (y - sg[:, 1]) * e[:, 1]) / np.maximum((e**2).sum(-1), 1e-12), 0, 1)
        d.append(np.min(np.hypot(sg[:, 0] + t * e[:, 0] - x, sg[:, 1] + t * e[:, 1] - y)))
    return float(min(d))
