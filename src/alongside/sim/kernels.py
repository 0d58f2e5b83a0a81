"""Compiled per-tick work of the simulator (numba).

Laser: float32, in the robot frame, one obstacle at a time with the beam loop innermost so that
it vectorizes (the beam tables are fixed in the robot frame, obstacles are moved into it).
Physics: float64 (positions at 50 m keep sub-micrometre resolution).

Every kernel takes plain arrays with a leading world axis and loops over worlds with ``prange``;
nothing here keeps state between calls. ``reference.py`` holds the numpy float64 twins used by
the tests.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = [
    "STEP_STC",
    "STEP_ODOMETRY",
    "STEP_FIXED",
    "scan",
    "near_min_range",
    "advance",
    "tick",
    "APF_FIELDS",
    "REALISM_FIELDS",
    "coast",
]

STEP_STC = 0
STEP_ODOMETRY = 1
STEP_FIXED = 2

# No 'nnan'/'ninf': the slab test divides by zero on purpose and relies on IEEE infinities.
_FM = {"nsz", "arcp", "contract", "afn", "reassoc"}
_KW = dict(fastmath=_FM, error_model="numpy", cache=True)
_SKIN = 1e-6  # m: a blocked body stops this far before contact, so the next tick starts outside
_INF = np.inf


# --------------------------------------------------------------------------------------------
# In-kernel random numbers: splitmix64, one uint64 state per world.
# --------------------------------------------------------------------------------------------
@njit(inline="always", **_KW)
def _next_u64(rng, b):
    z = rng[b] + np.uint64(0x9E3779B97F4A7C15)
    rng[b] = z
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(inline="always", **_KW)
def _uniform(rng, b):
    """Uniform in [0, 1), 53 bits."""
    return float(_next_u64(rng, b) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(inline="always", **_KW)
def _normal(rng, b):
    """Standard normal by Box-Muller (one of the pair; simple and exact enough for sensor noise)."""
    u1 = 1.0 - _uniform(rng, b)  # (0, 1]
    u2 = _uniform(rng, b)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


# --------------------------------------------------------------------------------------------
# Laser primitives: ranges along every beam to one obstacle, in the robot frame (origin 0),
# folded into ``row`` by min. ca, sa: float32 beam direction tables.
# --------------------------------------------------------------------------------------------
@njit(inline="always", **_KW)
def _circle_ranges(cx, cy, r, ca, sa, row):
    cc = cx * cx + cy * cy - r * r
    zero = np.float32(0.0)
    for j in range(ca.shape[0]):
        b = cx * ca[j] + cy * sa[j]
        disc = b * b - cc
        t = b - np.sqrt(max(disc, zero))
        if disc >= zero and t > zero and t < row[j]:
            row[j] = t


@njit(inline="always", **_KW)
def _box_ranges(bx, by, hx, hy, c, s, ca, sa, row):
    # Slab test in the box frame; (c, s) is the box's rotation relative to the robot.
    ox = -(c * bx + s * by)
    oy = -(c * by - s * bx)
    one = np.float32(1.0)
    zero = np.float32(0.0)
    for j in range(ca.shape[0]):
        dx = c * ca[j] + s * sa[j]
        dy = c * sa[j] - s * ca[j]
        ix = one / dx
        iy = one / dy
        t1 = (-hx - ox) * ix
        t2 = (hx - ox) * ix
        t3 = (-hy - oy) * iy
        t4 = (hy - oy) * iy
        tmin = max(min(t1, t2), min(t3, t4))
        tmax = min(max(t1, t2), max(t3, t4))
        if tmin <= tmax and tmin > zero and tmin < row[j]:
            row[j] = tmin


@njit(inline="always", **_KW)
def _segment_ranges(x0, y0, x1, y1, ca, sa, row):
    ex = x1 - x0
    ey = y1 - y0
    pe = x0 * ey - y0 * ex
    zero = np.float32(0.0)
    one = np.float32(1.0)
    for j in range(ca.shape[0]):
        den = ca[j] * ey - sa[j] * ex
        inv = one / den
        t = pe * inv
        u = (x0 * sa[j] - y0 * ca[j]) * inv
        if u >= zero and u <= one and t > zero and t < row[j]:
            row[j] = t


# Moving an obstacle into the robot frame (float64 in, float32 out) — shared by the full scan
# and by the proximity check so both see bit-identical inputs.
@njit(inline="always", **_KW)
def _to_robot(px, py, c, s, x, y):
    dx = x - px
    dy = y - py
    return np.float32(c * dx + s * dy), np.float32(c * dy - s * dx)


@njit(**_KW)
def _fill_world(b, pose, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h, ca, sa, rmax, row):
    """Raw ranges (before clipping to range_min) of world b into row."""
    px = pose[b, 0]
    py = pose[b, 1]
    c = math.cos(pose[b, 2])
    s = math.sin(pose[b, 2])
    for j in range(row.shape[0]):
        row[j] = rmax
    for k in range(n_c[b]):
        cx, cy = _to_robot(px, py, c, s, circles[b, k, 0], circles[b, k, 1])
        _circle_ranges(cx, cy, np.float32(circles[b, k, 2]), ca, sa, row)
    for k in range(n_h[b]):
        cx, cy = _to_robot(px, py, c, s, hpose[b, k, 0], hpose[b, k, 1])
        _circle_ranges(cx, cy, np.float32(hrad[b, k]), ca, sa, row)
    for k in range(n_b[b]):
        bx, by = _to_robot(px, py, c, s, boxes[b, k, 0], boxes[b, k, 1])
        bc = np.float32(boxes[b, k, 4] * c + boxes[b, k, 5] * s)
        bs = np.float32(boxes[b, k, 5] * c - boxes[b, k, 4] * s)
        _box_ranges(bx, by, np.float32(boxes[b, k, 2]), np.float32(boxes[b, k, 3]), bc, bs, ca, sa, row)
    for k in range(n_s[b]):
        x0, y0 = _to_robot(px, py, c, s, segs[b, k, 0], segs[b, k, 1])
        x1, y1 = _to_robot(px, py, c, s, segs[b, k, 2], segs[b, k, 3])
        _segment_ranges(x0, y0, x1, y1, ca, sa, row)


@njit(parallel=True, **_KW)
def scan(pose, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h, ca, sa, rmin, rmax, noise_std, dropout,
         spurious, rng, active, out):
    """Laser scans of the active worlds into out (B, n_beams) float32, in metres, clipped to
    [range_min, range_max]. Per beam: a dropout (probability ``dropout``) reads rmax, else a
    spurious short return (probability ``spurious``) reads uniformly between rmin and the true
    range, else the range gets Gaussian noise (std ``noise_std``). The draws come from each
    world's own generator; rows of inactive worlds are left as they are."""
    rmin32 = np.float32(rmin)
    rmax32 = np.float32(rmax)
    for b in prange(pose.shape[0]):
        if not active[b]:
            continue
        row = out[b]
        _fill_world(b, pose, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h, ca, sa, rmax32, row)
        if noise_std > 0.0 or dropout > 0.0 or spurious > 0.0:
            for j in range(row.shape[0]):
                if dropout > 0.0 and _uniform(rng, b) < dropout:
                    row[j] = rmax32
                elif spurious > 0.0 and _uniform(rng, b) < spurious:
                    row[j] = rmin32 + np.float32(_uniform(rng, b)) * (row[j] - rmin32)
                elif noise_std > 0.0 and row[j] < rmax32:
                    row[j] = row[j] + np.float32(noise_std * _normal(rng, b))
        for j in range(row.shape[0]):
            row[j] = min(max(row[j], rmin32), rmax32)


# --------------------------------------------------------------------------------------------
# Exact distance queries (float64, world frame).
# --------------------------------------------------------------------------------------------
@njit(inline="always", **_KW)
def _box_local(x, y, box):
    dx = x - box[0]
    dy = y - box[1]
    return box[4] * dx + box[5] * dy, box[4] * dy - box[5] * dx


@njit(inline="always", **_KW)
def _point_box_distance(x, y, box):
    qx, qy = _box_local(x, y, box)
    ax = abs(qx) - box[2]
    ay = abs(qy) - box[3]
    if ax <= 0.0 and ay <= 0.0:
        return max(ax, ay)
    return math.hypot(max(ax, 0.0), max(ay, 0.0))


@njit(inline="always", **_KW)
def _point_segment_distance(x, y, seg):
    ex = seg[2] - seg[0]
    ey = seg[3] - seg[1]
    ll = ex * ex + ey * ey
    u = 0.0 if ll == 0.0 else ((x - seg[0]) * ex + (y - seg[1]) * ey) / ll
    u = min(max(u, 0.0), 1.0)
    return math.hypot(x - seg[0] - u * ex, y - seg[1] - u * ey)


@njit(**_KW)
def _near_min_world(b, pose, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h, ca, sa, rmin, rmax, eps, tmp):
    """Minimum laser range of world b if it is below eps, else a value ≥ eps.

    The scan's minimum is the minimum over obstacles of each obstacle's own beam ranges
    (occlusion cannot lower a minimum), and an obstacle farther than eps from the laser cannot
    produce a range below eps. So only obstacles within eps are ray cast, with the same
    primitives and the same inputs as ``scan``: the result equals min(scan) whenever
    min(scan) < eps, at a fraction of the cost of a scan per tick.
    """
    px = pose[b, 0]
    py = pose[b, 1]
    c = math.cos(pose[b, 2])
    s = math.sin(pose[b, 2])
    rmax32 = np.float32(rmax)
    best = np.float32(rmax)
    for k in range(n_c[b]):
        if math.hypot(circles[b, k, 0] - px, circles[b, k, 1] - py) - circles[b, k, 2] < eps:
            tmp[:] = rmax32
            cx, cy = _to_robot(px, py, c, s, circles[b, k, 0], circles[b, k, 1])
            _circle_ranges(cx, cy, np.float32(circles[b, k, 2]), ca, sa, tmp)
            best = min(best, tmp.min())
    for k in range(n_h[b]):
        if math.hypot(hpose[b, k, 0] - px, hpose[b, k, 1] - py) - hrad[b, k] < eps:
            tmp[:] = rmax32
            cx, cy = _to_robot(px, py, c, s, hpose[b, k, 0], hpose[b, k, 1])
            _circle_ranges(cx, cy, np.float32(hrad[b, k]), ca, sa, tmp)
            best = min(best, tmp.min())
    for k in range(n_b[b]):
        if _point_box_distance(px, py, boxes[b, k]) < eps:
            tmp[:] = rmax32
            bx, by = _to_robot(px, py, c, s, boxes[b, k, 0], boxes[b, k, 1])
            bc = np.float32(boxes[b, k, 4] * c + boxes[b, k, 5] * s)
            bs = np.float32(boxes[b, k, 5] * c - boxes[b, k, 4] * s)
            _box_ranges(bx, by, np.float32(boxes[b, k, 2]), np.float32(boxes[b, k, 3]), bc, bs, ca, sa, tmp)
            best = min(best, tmp.min())
    for k in range(n_s[b]):
        if _point_segment_distance(px, py, segs[b, k]) < eps:
            tmp[:] = rmax32
            x0, y0 = _to_robot(px, py, c, s, segs[b, k, 0], segs[b, k, 1])
            x1, y1 = _to_robot(px, py, c, s, segs[b, k, 2], segs[b, k, 3])
            _segment_ranges(x0, y0, x1, y1, ca, sa, tmp)
            best = min(best, tmp.min())
    return max(best, np.float32(rmin))


@njit(parallel=True, **_KW)
def near_min_range(pose, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h, ca, sa, rmin, rmax, eps, out):
    """``_near_min_world`` for every world into out (B,) float32."""
    for b in prange(pose.shape[0]):
        tmp = np.empty(ca.shape[0], np.float32)
        out[b] = _near_min_world(b, pose, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h, ca, sa, rmin, rmax, eps, tmp)


# --------------------------------------------------------------------------------------------
# Contact: time of impact of a disc of radius R moving along a straight chord. The swept test is
# a ray cast from the disc centre against every obstacle grown by R (Minkowski sum), so no body
# is ever passed through, at any speed.
# --------------------------------------------------------------------------------------------
@njit(inline="always", **_KW)
def _toi_circle(ox, oy, dx, dy, cx, cy, r):
    lx = ox - cx
    ly = oy - cy
    b = lx * dx + ly * dy
    cc = lx * lx + ly * ly - r * r
    if cc <= 0.0:  # touching or inside: only motion inward is blocked
        return 0.0 if b < 0.0 else _INF
    if b >= 0.0:
        return _INF
    disc = b * b - cc
    if disc < 0.0:
        return _INF
    return -b - math.sqrt(disc)


@njit(inline="always", **_KW)
def _toi_obb(qx, qy, ux, uy, hx, hy):
    """Ray (origin q, unit direction u, both in the box frame) against the box |x|≤hx, |y|≤hy."""
    if abs(qx) <= hx and abs(qy) <= hy:
        if hx - abs(qx) < hy - abs(qy):
            inward = qx * ux < 0.0
        else:
            inward = qy * uy < 0.0
        return 0.0 if inward else _INF
    tmin = -_INF
    tmax = _INF
    if ux == 0.0:
        if abs(qx) > hx:
            return _INF
    else:
        t1 = (-hx - qx) / ux
        t2 = (hx - qx) / ux
        tmin = max(tmin, min(t1, t2))
        tmax = min(tmax, max(t1, t2))
    if uy == 0.0:
        if abs(qy) > hy:
            return _INF
    else:
        t1 = (-hy - qy) / uy
        t2 = (hy - qy) / uy
        tmin = max(tmin, min(t1, t2))
        tmax = min(tmax, max(t1, t2))
    if tmax < tmin or tmax < 0.0:
        return _INF
    return max(tmin, 0.0)


@njit(inline="always", **_KW)
def _toi_rounded_box(ox, oy, dx, dy, cx, cy, hx, hy, c, s, r):
    """Ray against a box of half extents (hx, hy) grown by r: two slabs and four corner discs."""
    lx = ox - cx
    ly = oy - cy
    qx = c * lx + s * ly
    qy = c * ly - s * lx
    ux = c * dx + s * dy
    uy = c * dy - s * dx
    t = min(_toi_obb(qx, qy, ux, uy, hx + r, hy), _toi_obb(qx, qy, ux, uy, hx, hy + r))
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            t = min(t, _toi_circle(qx, qy, ux, uy, sx * hx, sy * hy, r))
    return t


@njit(**_KW)
def _toi_world(b, ox, oy, dx, dy, radius, skip_human, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h):
    t = _INF
    for k in range(n_c[b]):
        t = min(t, _toi_circle(ox, oy, dx, dy, circles[b, k, 0], circles[b, k, 1], circles[b, k, 2] + radius))
    for k in range(n_h[b]):
        if k != skip_human:
            t = min(t, _toi_circle(ox, oy, dx, dy, hpose[b, k, 0], hpose[b, k, 1], hrad[b, k] + radius))
    for k in range(n_b[b]):
        bx = boxes[b, k]
        t = min(t, _toi_rounded_box(ox, oy, dx, dy, bx[0], bx[1], bx[2], bx[3], bx[4], bx[5], radius))
    for k in range(n_s[b]):
        sg = segs[b, k]
        ex = sg[2] - sg[0]
        ey = sg[3] - sg[1]
        half = 0.5 * math.hypot(ex, ey)
        if half == 0.0:
            t = min(t, _toi_circle(ox, oy, dx, dy, sg[0], sg[1], radius))
        else:  # a segment grown by r is a rounded box of zero thickness
            t = min(t, _toi_rounded_box(ox, oy, dx, dy, 0.5 * (sg[0] + sg[2]), 0.5 * (sg[1] + sg[3]), half, 0.0, ex / (2 * half), ey / (2 * half), radius))
    return t


# APF pedestrians (thesis Eq. 6.1–6.3, SPEC §6). apf = (k_p, η, ρ0, lookahead, ω_max, goal_tol).
APF_FIELDS = ("k_p", "eta", "rho0", "lookahead", "w_max", "goal_tol")
_APF_WALL = 1e12  # U_rep of a candidate that overlaps a body: never chosen over a free one


@njit(inline="always", **_KW)
def _u_rep(rho, eta, rho0):
    """Eq. 6.2 of one body at edge-to-edge distance rho (m)."""
    if rho <= 0.0:
        return _APF_WALL
    if rho > rho0:
        return 0.0
    d = 1.0 / rho - 1.0 / rho0
    return 0.5 * eta * d * d


@njit(**_KW)
def _apf_walk(b, k, dt, rx, ry, robot_radius, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hspeed, hpath,
              hplen, hpidx, n_h, apf, u):
    """One tick of APF pedestrian k of world b: score the 9 candidates (8 directions every 45°
    from the goal's at the lookahead distance, or the goal's if nearer, and staying) by
    U_attr + U_rep over static bodies, the other humans and the robot; head for the lowest move
    (stand only if every move would touch a body), turning at most ω_max; walk at its speed
    times cos(heading error), never into a body; on reaching its goal take the next one (round
    again after the last). u (27,) scratch."""
    k_p, eta, rho0, look, w_max, tol = apf[0], apf[1], apf[2], apf[3], apf[4], apf[5]
    n_goals = hplen[b, k]
    if n_goals == 0:
        return
    hx = hpose[b, k, 0]
    hy = hpose[b, k, 1]
    th = hpose[b, k, 2]
    r = hrad[b, k]
    gi = hpidx[b, k] % n_goals
    gx = hpath[b, k, gi, 0]
    gy = hpath[b, k, gi, 1]
    if math.hypot(gx - hx, gy - hy) < tol:
        gi = (gi + 1) % n_goals
        hpidx[b, k] = gi
        gx = hpath[b, k, gi, 0]
        gy = hpath[b, k, gi, 1]
    look = min(look, math.hypot(gx - hx, gy - hy))  # no candidate beyond the goal
    a0 = math.atan2(gy - hy, gx - hx)  # candidate 0 points at the goal, the others every 45°
    ca = look * math.cos(a0)
    sa = look * math.sin(a0)
    h2 = math.sqrt(0.5)
    for c in range(9):  # the candidates (u[9:18], u[18:27]) and Eq. 6.1 at each; candidate 8 is staying
        if c == 8:
            cx, cy = hx, hy
        else:  # rotate (ca, sa) by c·45° without trigonometry
            if c % 2 == 0:
                qx, qy = ca, sa
            else:
                qx, qy = h2 * (ca - sa), h2 * (ca + sa)
            for _ in range(c // 2):
                qx, qy = -qy, qx
            cx, cy = hx + qx, hy + qy
        u[9 + c] = cx
        u[18 + c] = cy
        u[c] = 0.5 * k_p * ((cx - gx) * (cx - gx) + (cy - gy) * (cy - gy))
    reach = rho0 + look + r  # bodies farther than this from the centre add nothing anywhere
    nearest = _INF  # m, edge-to-edge gap to the nearest body now
    for j in range(n_c[b] + n_h[b] + 1):
        if j < n_c[b]:
            ox, oy, orad = circles[b, j, 0], circles[b, j, 1], circles[b, j, 2]
        elif j < n_c[b] + n_h[b]:
            if j - n_c[b] == k:
                continue
            ox, oy, orad = hpose[b, j - n_c[b], 0], hpose[b, j - n_c[b], 1], hrad[b, j - n_c[b]]
        else:
            ox, oy, orad = rx, ry, robot_radius
        gap = math.hypot(ox - hx, oy - hy) - orad
        if gap > reach:
            continue
        nearest = min(nearest, gap - r)
        for c in range(9):
            u[c] += _u_rep(math.hypot(ox - u[9 + c], oy - u[18 + c]) - orad - r, eta, rho0)
    for j in range(n_b[b] + n_s[b]):
        if j < n_b[b]:
            gap = _point_box_distance(hx, hy, boxes[b, j])
        else:
            gap = _point_segment_distance(hx, hy, segs[b, j - n_b[b]])
        if gap > reach:
            continue
        nearest = min(nearest, gap - r)
        for c in range(9):
            if j < n_b[b]:
                rho = _point_box_distance(u[9 + c], u[18 + c], boxes[b, j]) - r
            else:
                rho = _point_segment_distance(u[9 + c], u[18 + c], segs[b, j - n_b[b]]) - r
            u[c] += _u_rep(rho, eta, rho0)
    best = 0
    for c in range(1, 8):
        if u[c] < u[best]:
            best = c
    if u[best] >= _APF_WALL and u[8] < u[best]:
        return  # every move would touch a body: stand
    # Otherwise the best move, even where staying scores lower: in the quadratic field's local
    # minima (four walkers meeting at a crossing) standing pedestrians would block forever.
    err = a0 + best * (math.pi / 4.0) - th
    err = math.atan2(math.sin(err), math.cos(err))
    turn = min(max(err, -w_max * dt), w_max * dt)
    th1 = th + turn
    th1 = math.atan2(math.sin(th1), math.cos(th1))
    step = hspeed[b, k] * max(math.cos(err - turn), 0.0) * dt
    hpose[b, k, 2] = th1
    if step <= 0.0:
        return
    dx = math.cos(th1)
    dy = math.sin(th1)
    moved = step
    if nearest <= step + _SKIN:  # a body within this tick's walk: stop short of it
        t_hit = min(_toi_world(b, hx, hy, dx, dy, r, k, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h),
                    _toi_circle(hx, hy, dx, dy, rx, ry, robot_radius + r))
        if t_hit < step + _SKIN:
            moved = max(t_hit - _SKIN, 0.0)
    hpose[b, k, 0] = hx + dx * moved
    hpose[b, k, 1] = hy + dy * moved


@njit(inline="always", **_KW)
def _unicycle(x, y, th, v, w, dt):
    """Exact unicycle integration over dt: the pose after (x, y, θ) moves at (v, ω)."""
    if abs(w) > 1e-9:
        x1 = x + v / w * (math.sin(th + w * dt) - math.sin(th))
        y1 = y - v / w * (math.cos(th + w * dt) - math.cos(th))
    else:
        x1 = x + v * dt * math.cos(th)
        y1 = y + v * dt * math.sin(th)
    th1 = th + w * dt
    return x1, y1, math.atan2(math.sin(th1), math.cos(th1))


@njit(**_KW)
def _tick_world(b, dt, radius, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
                circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, n_h, apf, u,
                tv, tw, slip, slip_std, odom_scale, est_on, est):
    """One physics tick of world b: velocity tracking toward (tv, tw), unicycle motion with
    contact (and wheel slip: mean ``slip``, std ``slip_std``), odometry (× ``odom_scale``) and,
    with ``est_on``, its pose estimate ``est``, humans. u (27,): scratch for the APF pedestrians."""
    # Acceleration-limited tracking of the command: the wheels' velocity state.
    v = vel[b, 0] + min(max(tv - vel[b, 0], -acc_v * dt), acc_v * dt)
    w = vel[b, 1] + min(max(tw - vel[b, 1], -acc_w * dt), acc_w * dt)
    x = pose[b, 0]
    y = pose[b, 1]
    th = pose[b, 2]
    # Wheel slip: the body moves (1 − s) of what the wheels turn (s drawn per tick, per axis).
    vb = v
    wb = w
    if slip > 0.0 or slip_std > 0.0:
        vb = v * (1.0 - min(max(slip + slip_std * _normal(rng, b), 0.0), 0.95))
        wb = w * (1.0 - min(max(slip + slip_std * _normal(rng, b), 0.0), 0.95))
    x1, y1, th1 = _unicycle(x, y, th, vb, wb, dt)
    mx = x1 - x
    my = y1 - y
    length = math.hypot(mx, my)
    blocked = False
    if length > 0.0:
        dx = mx / length
        dy = my / length
        t_hit = _toi_world(b, x, y, dx, dy, radius, -1, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h)
        if t_hit < length + _SKIN:
            moved = max(t_hit - _SKIN, 0.0)
            x1 = x + dx * moved
            y1 = y + dy * moved
            # The wheels stall against the body: the velocity state drops to what was achieved.
            v = math.copysign(moved / dt, v)
            blocked = True
    pose[b, 0] = x1
    pose[b, 1] = y1
    pose[b, 2] = th1
    vel[b, 0] = v
    vel[b, 1] = w
    contact[b] = blocked
    ov = v
    ow = w
    if odom_scale != 1.0:  # the encoders' calibration error
        ov *= odom_scale
        ow *= odom_scale
    if noise_v > 0.0:
        ov += noise_v * _normal(rng, b)
    if noise_w > 0.0:
        ow += noise_w * _normal(rng, b)
    odom[b, 0] = ov
    odom[b, 1] = ow
    # The robot's own pose estimate, the odometry integrated (drifts with slip, scale and noise):
    # only where something reads it (odom_pose), so the ideal tick pays nothing
    if est_on:
        ex, ey, eth = _unicycle(est[b, 0], est[b, 1], est[b, 2], ov, ow, dt)
        est[b, 0] = ex
        est[b, 1] = ey
        est[b, 2] = eth
    # Humans on scripted paths walk toward their next waypoint; they wait rather than walk into
    # the robot (paths are assumed clear of static obstacles).
    for k in range(n_h[b]):
        if hkind[b, k] == 2:
            _apf_walk(b, k, dt, x1, y1, radius, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hspeed, hpath,
                      hplen, hpidx, n_h, apf, u)
            continue
        if hkind[b, k] != 1 or hpidx[b, k] >= hplen[b, k]:
            continue
        wx = hpath[b, k, hpidx[b, k], 0]
        wy = hpath[b, k, hpidx[b, k], 1]
        hx = hpose[b, k, 0]
        hy = hpose[b, k, 1]
        dist = math.hypot(wx - hx, wy - hy)
        step = hspeed[b, k] * dt
        if dist <= step:
            nx = wx
            ny = wy
        else:
            nx = hx + (wx - hx) / dist * step
            ny = hy + (wy - hy) / dist * step
        gap = hrad[b, k] + radius
        if math.hypot(nx - x1, ny - y1) < gap + _SKIN and math.hypot(nx - x1, ny - y1) < math.hypot(hx - x1, hy - y1):
            continue
        if dist > 0.0:
            hpose[b, k, 2] = math.atan2(wy - hy, wx - hx)
        hpose[b, k, 0] = nx
        hpose[b, k, 1] = ny
        if dist <= step:
            hpidx[b, k] += 1
            if hpidx[b, k] >= hplen[b, k] and hloop[b, k]:
                hpidx[b, k] = 0


# realism parameters packed for the kernels (``alongside.sim.world.RealismParams.array``)
REALISM_FIELDS = ("latency", "latency_std", "rtf", "rtf_std", "scan_lag", "slip", "slip_std", "odom_scale",
                  "odom_pose")


@njit(parallel=True, **_KW)
def tick(dt, radius, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
         circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, n_h, apf,
         real, applied, est):
    """One physics tick of every world under its command (no latency: the command applies now)."""
    for b in prange(pose.shape[0]):
        u = np.empty(27)
        applied[b, 0] = cmd[b, 0]
        applied[b, 1] = cmd[b, 1]
        _tick_world(b, dt, radius, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
                    circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, n_h, apf, u,
                    cmd[b, 0], cmd[b, 1], real[5], real[6], real[7], real[8] != 0.0, est)


@njit(parallel=True, **_KW)
def coast(ticks_max, active, dt, radius, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
          circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, n_h, apf,
          real, applied, est, out_time):
    """The scan-lag model: every active world goes on under its applied command for a uniform
    whole number of ticks in [0, ticks_max] (drawn from its generator); out_time (B,) += s."""
    for b in prange(pose.shape[0]):
        if not active[b]:
            continue
        u = np.empty(27)
        k = int(_uniform(rng, b) * (ticks_max + 1))
        for _ in range(k):
            _tick_world(b, dt, radius, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
                        circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, n_h,
                        apf, u, applied[b, 0], applied[b, 1], real[5], real[6], real[7], real[8] != 0.0, est)
        out_time[b] += k * dt


@njit(parallel=True, **_KW)
def advance(mode, active, last, goal, eps_goal, eps_obs, xi, min_time, max_time, fixed_ticks,
            dt, radius, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
            circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, n_h, apf,
            real, applied, est, ca, sa, rmin, rmax, out_time, out_stalled):
    """Carry out one agent action in every active world: tick until its step procedure says the
    action is over (thesis Algorithm 3.1 and its baselines, SPEC §2).

    mode STEP_STC: stop at once when a terminal condition holds (min laser range < eps_obs,
      distance to goal < eps_goal, body contact) and stop the robot; otherwise when odometry is
      within xi of the command on v and ω, after at least min_time.
    mode STEP_ODOMETRY: only the odometry test, after at least min_time; terminals are not looked at.
    mode STEP_FIXED: exactly fixed_ticks ticks.
    Any mode: an action longer than max_time marks the world stalled. A world with last[b] set
    (t = N) has its robot stopped after the action.
    Realism (``real``, off when latency 0, rtf 1 and rtf_std 0): the command takes effect after a
    delay drawn per action (the previous ``applied`` one runs meanwhile; a delay is at most its
    action), and the wall-timed waits — fixed_ticks and min_time — last ``rtf`` × (1 + rtf_std·N)
    of their nominal sim time.
    out_time (B,) s, out_stalled (B,) bool.
    """
    for b in prange(pose.shape[0]):
        if not active[b]:
            continue
        tmp = np.empty(ca.shape[0], np.float32)
        u = np.empty(27)
        n = 0
        elapsed = 0.0
        stalled = False
        terminal = False
        delay = 0
        if real[0] > 0.0 or real[1] > 0.0:
            delay = int(round(max(real[0] + real[1] * _normal(rng, b), 0.0) / dt))
        f_ticks = fixed_ticks
        m_time = min_time
        if real[2] != 1.0 or real[3] > 0.0:
            f = real[2] * max(1.0 + real[3] * _normal(rng, b), 0.05)
            f_ticks = max(1, int(round(fixed_ticks * f)))
            m_time = min_time * f
        while True:
            if n >= delay:
                applied[b, 0] = cmd[b, 0]
                applied[b, 1] = cmd[b, 1]
            _tick_world(b, dt, radius, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
                        circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, n_h, apf,
                        u, applied[b, 0], applied[b, 1], real[5], real[6], real[7], real[8] != 0.0, est)
            n += 1
            elapsed = n * dt
            if mode == STEP_FIXED:
                if n >= f_ticks:
                    break
                continue
            if mode == STEP_STC:
                if contact[b] or math.hypot(pose[b, 0] - goal[b, 0], pose[b, 1] - goal[b, 1]) < eps_goal[b]:
                    terminal = True
                    break
                d_obs = _near_min_world(b, pose, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h, ca, sa, rmin, rmax, eps_obs, tmp)
                if d_obs < eps_obs:
                    terminal = True
                    break
            if elapsed >= m_time - 1e-9 and abs(odom[b, 0] - cmd[b, 0]) < xi and abs(odom[b, 1] - cmd[b, 1]) < xi:
                break
            if elapsed >= max_time - 1e-9:
                stalled = True
                break
        applied[b, 0] = cmd[b, 0]  # a delay is at most its action
        applied[b, 1] = cmd[b, 1]
        if terminal or last[b]:
            cmd[b, 0] = 0.0
            cmd[b, 1] = 0.0
            applied[b, 0] = 0.0
            applied[b, 1] = 0.0
        out_time[b] = elapsed
        out_stalled[b] = stalled
