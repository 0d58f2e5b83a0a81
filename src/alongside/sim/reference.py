"""Plain numpy float64 twins of the compiled kernels, written for clarity, kept for the tests
and as the baseline of ``alongside bench sim``.

The laser here works in the world frame with world-frame beam directions, a different
formulation from the kernel's robot-frame one, so agreement between the two means something.
"""

from __future__ import annotations

import numpy as np

from alongside.sim.world import SimParams, SimState, beam_angles

__all__ = ["scan_reference", "tick_reference"]


def _ray_circles(o: np.ndarray, d: np.ndarray, c: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Entry distances along rays o + t·d (d: (n, 2) unit) to circles (k, 2), r (k,) → (k, n)."""
    lc = c[:, None, :] - o  # (k, 1, 2)
    b = np.einsum("kij,nj->kn", lc, d)  # projection of the centre on each ray
    cc = (lc[:, 0, :] ** 2).sum(-1) - r**2  # (k,)
    disc = b**2 - cc[:, None]
    with np.errstate(invalid="ignore"):
        t = b - np.sqrt(disc)
    return np.where((disc >= 0) & (t > 0), t, np.inf)


def _ray_segments(o: np.ndarray, d: np.ndarray, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Distances along rays to segments p0→p1 (k, 2) → (k, n); parallel rays miss."""
    e = p1 - p0  # (k, 2)
    q = p0 - o  # (k, 2)
    den = d[None, :, 0] * e[:, None, 1] - d[None, :, 1] * e[:, None, 0]  # d × e
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (q[:, 0, None] * e[:, None, 1] - q[:, 1, None] * e[:, None, 0]) / den
        u = (q[:, 0, None] * d[None, :, 1] - q[:, 1, None] * d[None, :, 0]) / den
    return np.where((den != 0) & (u >= 0) & (u <= 1) & (t > 0), t, np.inf)


def _box_edges(boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The four edges of each box (k, 6: x, y, hx, hy, cos, sin) as segments (4k, 2) each."""
    ctr, h, cs = boxes[:, :2], boxes[:, 2:4], boxes[:, 4:6]
    ax = np.stack([cs[:, 0], cs[:, 1]], -1) * h[:, :1]  # half-extent along the box's x axis
    ay = np.stack([-cs[:, 1], cs[:, 0]], -1) * h[:, 1:]
    corners = np.stack([ctr + ax + ay, ctr - ax + ay, ctr - ax - ay, ctr + ax - ay], 1)  # (k, 4, 2)
    return corners.reshape(-1, 2), np.roll(corners, -1, axis=1).reshape(-1, 2)


def scan_reference(state: SimState, params: SimParams) -> np.ndarray:
    """Noise-free laser ranges of every world, (B, n_beams) float64: the nearest hit among
    circles, humans, box edges and walls along each world-frame beam, clipped to the range."""
    laser = params.laser
    angles = beam_angles(laser)
    g, h = state.geometry, state.humans
    out = np.empty((state.batch, laser.n_beams))
    for b in range(state.batch):
        x, y, yaw = state.robot.pose[b]
        o = np.array([x, y])
        d = np.stack([np.cos(yaw + angles), np.sin(yaw + angles)], -1)
        hits = [np.full((1, laser.n_beams), laser.range_max)]
        c = g.circles[b, : g.n_circles[b]]
        hits.append(_ray_circles(o, d, c[:, :2], c[:, 2]))
        hp = h.pose[b, : h.n[b]]
        hits.append(_ray_circles(o, d, hp[:, :2], h.radius[b, : h.n[b]]))
        p0, p1 = _box_edges(g.boxes[b, : g.n_boxes[b]])
        hits.append(_ray_segments(o, d, p0, p1))
        s = g.segments[b, : g.n_segments[b]]
        hits.append(_ray_segments(o, d, s[:, :2], s[:, 2:]))
        out[b] = np.clip(np.concatenate(hits).min(0), laser.range_min, laser.range_max)
    return out


# --------------------------------------------------------------------------------------------
# Physics tick, vectorized over worlds.
# --------------------------------------------------------------------------------------------
_SKIN = 1e-6


def _toi_circles(o, d, c, r):
    """(B, 2) origins, (B, 2) unit directions, (B, k, 2) centres, (B, k) radii → (B,) first hit."""
    lx = o[:, None, :] - c
    b = (lx * d[:, None, :]).sum(-1)
    cc = (lx**2).sum(-1) - r**2
    disc = b**2 - cc
    with np.errstate(invalid="ignore"):
        t = -b - np.sqrt(disc)
    t = np.where((cc > 0) & (b < 0) & (disc >= 0), t, np.inf)
    t = np.where((cc <= 0) & (b < 0), 0.0, t)
    return t.min(-1, initial=np.inf)


def _toi_obbs(q, u, hx, hy):
    """Box-frame origins q (B, k, 2), directions u (B, k, 2) against |x|≤hx, |y|≤hy (B, k)."""
    inside = (np.abs(q[..., 0]) <= hx) & (np.abs(q[..., 1]) <= hy)
    near_x = (hx - np.abs(q[..., 0])) < (hy - np.abs(q[..., 1]))
    inward = np.where(near_x, q[..., 0] * u[..., 0] < 0, q[..., 1] * u[..., 1] < 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        tx1, tx2 = (-hx - q[..., 0]) / u[..., 0], (hx - q[..., 0]) / u[..., 0]
        ty1, ty2 = (-hy - q[..., 1]) / u[..., 1], (hy - q[..., 1]) / u[..., 1]
    par_x, par_y = u[..., 0] == 0, u[..., 1] == 0
    tminx = np.where(par_x, -np.inf, np.minimum(tx1, tx2))
    tmaxx = np.where(par_x, np.where(np.abs(q[..., 0]) > hx, -np.inf, np.inf), np.maximum(tx1, tx2))
    tminy = np.where(par_y, -np.inf, np.minimum(ty1, ty2))
    tmaxy = np.where(par_y, np.where(np.abs(q[..., 1]) > hy, -np.inf, np.inf), np.maximum(ty1, ty2))
    tmin, tmax = np.maximum(tminx, tminy), np.minimum(tmaxx, tmaxy)
    t = np.where((tmax >= tmin) & (tmax >= 0), np.maximum(tmin, 0.0), np.inf)
    return np.where(inside, np.where(inward, 0.0, np.inf), t)


def _toi_rounded_boxes(o, d, ctr, hx, hy, cos, sin, r):
    lx = o[:, None, :] - ctr
    q = np.stack([cos * lx[..., 0] + sin * lx[..., 1], cos * lx[..., 1] - sin * lx[..., 0]], -1)
    u = np.stack([cos * d[:, None, 0] + sin * d[:, None, 1], cos * d[:, None, 1] - sin * d[:, None, 0]], -1)
    t = np.minimum(_toi_obbs(q, u, hx + r, hy), _toi_obbs(q, u, hx, hy + r)).min(-1, initial=np.inf)
    for sx in (-1, 1):
        for sy in (-1, 1):
            corner = np.stack([sx * hx, sy * hy], -1)  # (B, k, 2) in the box frame
            k = corner.shape[1]
            if k:
                tc = _toi_circles(q.reshape(-1, 2), u.reshape(-1, 2), corner.reshape(-1, 1, 2), np.full((corner.size // 2, 1), r))
                t = np.minimum(t, tc.reshape(-1, k).min(-1))
    return t


def _masked(arr, n):
    """(B, N) bool: which of the N padded entries of each world are real (the first n[b])."""
    mask = np.arange(arr.shape[1])[None, :] < n[:, None]
    return mask


def tick_reference(state: SimState, params: SimParams) -> None:
    """One physics tick of every world, in place (no odometry noise; humans on paths)."""
    r, g, h = state.robot, state.geometry, state.humans
    rp, dt = params.robot, params.dt
    v = r.vel[:, 0] + np.clip(r.cmd[:, 0] - r.vel[:, 0], -rp.max_accel_v * dt, rp.max_accel_v * dt)
    w = r.vel[:, 1] + np.clip(r.cmd[:, 1] - r.vel[:, 1], -rp.max_accel_w * dt, rp.max_accel_w * dt)
    x, y, th = r.pose[:, 0], r.pose[:, 1], r.pose[:, 2]
    turning = np.abs(w) > 1e-9
    safe_w = np.where(turning, w, 1.0)
    x1 = np.where(turning, x + v / safe_w * (np.sin(th + w * dt) - np.sin(th)), x + v * dt * np.cos(th))
    y1 = np.where(turning, y - v / safe_w * (np.cos(th + w * dt) - np.cos(th)), y + v * dt * np.sin(th))
    th1 = np.arctan2(np.sin(th + w * dt), np.cos(th + w * dt))
    m = np.stack([x1 - x, y1 - y], -1)
    length = np.hypot(m[:, 0], m[:, 1])
    d = m / np.where(length > 0, length, 1.0)[:, None]
    o = r.pose[:, :2].copy()
    far = 1e9
    R = rp.radius
    cm = _masked(g.circles, g.n_circles)
    t = _toi_circles(o, d, np.where(cm[..., None], g.circles[..., :2], far), np.where(cm, g.circles[..., 2] + R, 1.0))
    hm = _masked(h.pose, h.n)
    t = np.minimum(t, _toi_circles(o, d, np.where(hm[..., None], h.pose[..., :2], far), np.where(hm, h.radius + R, 1.0)))
    bm = _masked(g.boxes, g.n_boxes)
    bx = g.boxes
    t = np.minimum(t, _toi_rounded_boxes(o, d, np.where(bm[..., None], bx[..., :2], far), bx[..., 2], bx[..., 3], bx[..., 4], bx[..., 5], R))
    sm = _masked(g.segments, g.n_segments)
    s = g.segments
    e = s[..., 2:] - s[..., :2]
    half = 0.5 * np.hypot(e[..., 0], e[..., 1])
    unit = e / np.where(half > 0, 2 * half, 1.0)[..., None]
    mid = np.where(sm[..., None], 0.5 * (s[..., :2] + s[..., 2:]), far)
    t = np.minimum(t, _toi_rounded_boxes(o, d, mid, half, np.zeros_like(half), np.where(half > 0, unit[..., 0], 1.0), unit[..., 1], R))
    blocked = (length > 0) & (t < length + _SKIN)
    moved = np.maximum(t - _SKIN, 0.0)
    x1 = np.where(blocked, x + d[:, 0] * moved, x1)
    y1 = np.where(blocked, y + d[:, 1] * moved, y1)
    v = np.where(blocked, np.copysign(moved / dt, v), v)
    r.pose[:] = np.stack([x1, y1, th1], -1)
    r.vel[:] = np.stack([v, w], -1)
    r.odom[:] = r.vel
    r.contact[:] = blocked
    # Humans on paths (same rule as the kernel: wait rather than walk into the robot).
    for b, k in zip(*np.nonzero((h.kind == 1) & hm & (h.path_idx < h.path_len))):
        wx, wy = h.path[b, k, h.path_idx[b, k]]
        hx, hy = h.pose[b, k, :2]
        dist, step = np.hypot(wx - hx, wy - hy), h.speed[b, k] * dt
        nx, ny = (wx, wy) if dist <= step else (hx + (wx - hx) / dist * step, hy + (wy - hy) / dist * step)
        gap_new, gap_old = np.hypot(nx - x1[b], ny - y1[b]), np.hypot(hx - x1[b], hy - y1[b])
        if gap_new < h.radius[b, k] + R + _SKIN and gap_new < gap_old:
            continue
        if dist > 0:
            h.pose[b, k, 2] = np.arctan2(wy - hy, wx - hx)
        h.pose[b, k, :2] = nx, ny
        if dist <= step:
            h.path_idx[b, k] += 1
            if h.path_idx[b, k] >= h.path_len[b, k] and h.loop[b, k]:
                h.path_idx[b, k] = 0
