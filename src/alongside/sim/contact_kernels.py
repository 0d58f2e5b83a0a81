"""Compiled contact tests (numba): the time of impact of a moving body, for the robot and the
walkers.

A disc of radius R moving along a straight chord is ray cast from its centre against every
obstacle grown by R (Minkowski sums: circles of r + R, rounded boxes, capsules for walls), so no
body is ever passed through, at any speed. A rectangle footprint (the robot's, ``RobotParams``
with a ``length``) is swept exactly: against a circle or a person by a ray from its centre
against the rectangle grown by its radius; against a box or a wall by the separating axes of
the two (every edge normal of both), whose overlap intervals along the motion give the first
contact. Its rotation in the tick is tested at the rotated pose and, if that overlaps a body,
cut back by bisection to the last free angle.
"""

from __future__ import annotations

import math

from numba import njit

from alongside.sim.kernel_base import INF, KW, SKIN

__all__ = ["toi_circle", "toi_rounded_box", "toi_world", "box_toi_world", "box_overlaps_world", "box_move"]

_BISECT = 14  # halvings of a blocked turn: 2^-14 of it (a corner 0.66 m out stops within 2 µm at 2 rad/s)


# --------------------------------------------------------------------------------------------
# A disc along a chord: a ray from its centre against every body grown by its radius.
# --------------------------------------------------------------------------------------------
@njit(inline="always", **KW)
def toi_circle(ox, oy, dx, dy, cx, cy, r):
    lx = ox - cx
    ly = oy - cy
    b = lx * dx + ly * dy
    cc = lx * lx + ly * ly - r * r
    if cc <= 0.0:  # touching or inside: only motion inward is blocked
        return 0.0 if b < 0.0 else INF
    if b >= 0.0:
        return INF
    disc = b * b - cc
    if disc < 0.0:
        return INF
    return -b - math.sqrt(disc)


@njit(inline="always", **KW)
def _toi_obb(qx, qy, ux, uy, hx, hy):
    """Ray (origin q, unit direction u, both in the box frame) against the box |x|≤hx, |y|≤hy."""
    if abs(qx) <= hx and abs(qy) <= hy:
        if hx - abs(qx) < hy - abs(qy):
            inward = qx * ux < 0.0
        else:
            inward = qy * uy < 0.0
        return 0.0 if inward else INF
    tmin = -INF
    tmax = INF
    if ux == 0.0:
        if abs(qx) > hx:
            return INF
    else:
        t1 = (-hx - qx) / ux
        t2 = (hx - qx) / ux
        tmin = max(tmin, min(t1, t2))
        tmax = min(tmax, max(t1, t2))
    if uy == 0.0:
        if abs(qy) > hy:
            return INF
    else:
        t1 = (-hy - qy) / uy
        t2 = (hy - qy) / uy
        tmin = max(tmin, min(t1, t2))
        tmax = min(tmax, max(t1, t2))
    if tmax < tmin or tmax < 0.0:
        return INF
    return max(tmin, 0.0)


@njit(inline="always", **KW)
def toi_rounded_box(ox, oy, dx, dy, cx, cy, hx, hy, c, s, r):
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
            t = min(t, toi_circle(qx, qy, ux, uy, sx * hx, sy * hy, r))
    return t


@njit(**KW)
def toi_world(b, ox, oy, dx, dy, radius, skip_human, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h):
    """m a disc of ``radius`` at (ox, oy) moves along the unit (dx, dy) in world b before it
    touches a body (human ``skip_human`` left out); INF if none."""
    t = INF
    for k in range(n_c[b]):
        t = min(t, toi_circle(ox, oy, dx, dy, circles[b, k, 0], circles[b, k, 1], circles[b, k, 2] + radius))
    for k in range(n_h[b]):
        if k != skip_human:
            t = min(t, toi_circle(ox, oy, dx, dy, hpose[b, k, 0], hpose[b, k, 1], hrad[b, k] + radius))
    for k in range(n_b[b]):
        bx = boxes[b, k]
        t = min(t, toi_rounded_box(ox, oy, dx, dy, bx[0], bx[1], bx[2], bx[3], bx[4], bx[5], radius))
    for k in range(n_s[b]):
        sg = segs[b, k]
        ex = sg[2] - sg[0]
        ey = sg[3] - sg[1]
        half = 0.5 * math.hypot(ex, ey)
        if half == 0.0:
            t = min(t, toi_circle(ox, oy, dx, dy, sg[0], sg[1], radius))
        else:  # a segment grown by r is a rounded box of zero thickness
            t = min(t, toi_rounded_box(ox, oy, dx, dy, 0.5 * (sg[0] + sg[2]), 0.5 * (sg[1] + sg[3]), half, 0.0, ex / (2 * half), ey / (2 * half), radius))
    return t




# --------------------------------------------------------------------------------------------
# A rectangle (the robot's footprint): centre (ax, ay), its x axis (ac, as_), half extents ha
# along it and hb across it, moving along the unit (dx, dy).
# --------------------------------------------------------------------------------------------
@njit(inline="always", **KW)
def _axis(i, ac, as_, ha, hb, bc, bs, hx, hy):
    """Separating axis i of the rectangle (x axis (ac, as_), half extents ha, hb) and the box
    (x axis (bc, bs), half extents hx, hy): the unit normal (nx, ny) of an edge of either, and
    the two bodies' summed half widths along it."""
    if i == 0:
        nx, ny = ac, as_
    elif i == 1:
        nx, ny = -as_, ac
    elif i == 2:
        nx, ny = bc, bs
    else:
        nx, ny = -bs, bc
    reach = (ha * abs(nx * ac + ny * as_) + hb * abs(ny * ac - nx * as_)
             + hx * abs(nx * bc + ny * bs) + hy * abs(ny * bc - nx * bs))
    return nx, ny, reach


@njit(inline="always", **KW)
def _box_box_toi(ax, ay, ac, as_, ha, hb, dx, dy, bx, by, bc, bs, hx, hy):
    """m the rectangle moves before it touches the box of centre (bx, by), x axis (bc, bs) and
    half extents (hx, hy) (hy = 0: a wall): separating axes, the four edge normals. 0 if they
    overlap and the motion goes deeper along the axis of least overlap, INF if never."""
    ex = bx - ax
    ey = by - ay
    t_in = -INF
    t_out = INF
    least = INF  # the smallest overlap along an axis (> 0 on every axis: they overlap)
    inward = False
    for i in range(4):
        nx, ny, reach = _axis(i, ac, as_, ha, hb, bc, bs, hx, hy)
        dist = nx * ex + ny * ey
        vel = nx * dx + ny * dy
        overlap = reach - abs(dist)
        if overlap < least:
            least = overlap
            inward = dist * vel > 0.0
        if vel == 0.0:
            if overlap <= 0.0:  # apart (or touching) along this axis, and staying so
                return INF
        else:
            t1 = (dist - reach) / vel
            t2 = (dist + reach) / vel
            t_in = max(t_in, min(t1, t2))
            t_out = min(t_out, max(t1, t2))
    if least > 0.0:
        return 0.0 if inward else INF
    if t_in > t_out or t_in < 0.0 or t_out <= 0.0:
        return INF
    return t_in


@njit(inline="always", **KW)
def _box_box_overlap(ax, ay, ac, as_, ha, hb, bx, by, bc, bs, hx, hy):
    """Whether the rectangle and the box (hy = 0: a wall) overlap (touching is apart)."""
    ex = bx - ax
    ey = by - ay
    for i in range(4):
        nx, ny, reach = _axis(i, ac, as_, ha, hb, bc, bs, hx, hy)
        if abs(nx * ex + ny * ey) >= reach:
            return False
    return True


@njit(inline="always", **KW)
def _box_disc_overlap(ax, ay, ac, as_, ha, hb, cx, cy, r):
    lx = cx - ax
    ly = cy - ay
    ox = max(abs(ac * lx + as_ * ly) - ha, 0.0)
    oy = max(abs(ac * ly - as_ * lx) - hb, 0.0)
    return ox * ox + oy * oy < r * r


@njit(inline="always", **KW)
def _segment_frame(sg):
    """A wall as a box of zero thickness: centre, unit direction, half length."""
    ex = sg[2] - sg[0]
    ey = sg[3] - sg[1]
    half = 0.5 * math.hypot(ex, ey)
    if half == 0.0:
        return sg[0], sg[1], 1.0, 0.0, 0.0
    return 0.5 * (sg[0] + sg[2]), 0.5 * (sg[1] + sg[3]), ex / (2 * half), ey / (2 * half), half


@njit(inline="always", **KW)
def _far(ax, ay, bx, by, reach):
    """Whether a body of centre (bx, by) held by a disc of radius ``reach`` − (the rectangle's
    holding radius + its motion) cannot meet the rectangle: the test that skips most bodies."""
    ex = bx - ax
    ey = by - ay
    return ex * ex + ey * ey > reach * reach


@njit(**KW)
def box_toi_world(b, ax, ay, ac, as_, ha, hb, dx, dy, length, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h):
    """m the rectangle moves along the unit (dx, dy) in world b before it touches a body, looking
    ``length`` m ahead (bodies beyond it are skipped); INF if none. A circle or a person: a ray
    from its centre, moving the other way, against the rectangle grown by its radius."""
    reach = math.hypot(ha, hb) + length + SKIN
    t = INF
    for k in range(n_c[b]):
        if not _far(ax, ay, circles[b, k, 0], circles[b, k, 1], reach + circles[b, k, 2]):
            t = min(t, toi_rounded_box(circles[b, k, 0], circles[b, k, 1], -dx, -dy, ax, ay, ha, hb, ac, as_,
                                       circles[b, k, 2]))
    for k in range(n_h[b]):
        if not _far(ax, ay, hpose[b, k, 0], hpose[b, k, 1], reach + hrad[b, k]):
            t = min(t, toi_rounded_box(hpose[b, k, 0], hpose[b, k, 1], -dx, -dy, ax, ay, ha, hb, ac, as_, hrad[b, k]))
    for k in range(n_b[b]):
        bx = boxes[b, k]
        if not _far(ax, ay, bx[0], bx[1], reach + math.hypot(bx[2], bx[3])):
            t = min(t, _box_box_toi(ax, ay, ac, as_, ha, hb, dx, dy, bx[0], bx[1], bx[4], bx[5], bx[2], bx[3]))
    for k in range(n_s[b]):
        mx, my, uc, us, half = _segment_frame(segs[b, k])
        if not _far(ax, ay, mx, my, reach + half):
            t = min(t, _box_box_toi(ax, ay, ac, as_, ha, hb, dx, dy, mx, my, uc, us, half, 0.0))
    return t


@njit(**KW)
def box_overlaps_world(b, ax, ay, ac, as_, ha, hb, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h):
    """Whether the rectangle overlaps any body of world b."""
    reach = math.hypot(ha, hb)
    for k in range(n_c[b]):
        if not _far(ax, ay, circles[b, k, 0], circles[b, k, 1], reach + circles[b, k, 2]) and \
                _box_disc_overlap(ax, ay, ac, as_, ha, hb, circles[b, k, 0], circles[b, k, 1], circles[b, k, 2]):
            return True
    for k in range(n_h[b]):
        if not _far(ax, ay, hpose[b, k, 0], hpose[b, k, 1], reach + hrad[b, k]) and \
                _box_disc_overlap(ax, ay, ac, as_, ha, hb, hpose[b, k, 0], hpose[b, k, 1], hrad[b, k]):
            return True
    for k in range(n_b[b]):
        bx = boxes[b, k]
        if not _far(ax, ay, bx[0], bx[1], reach + math.hypot(bx[2], bx[3])) and \
                _box_box_overlap(ax, ay, ac, as_, ha, hb, bx[0], bx[1], bx[4], bx[5], bx[2], bx[3]):
            return True
    for k in range(n_s[b]):
        mx, my, uc, us, half = _segment_frame(segs[b, k])
        if not _far(ax, ay, mx, my, reach + half) and _box_box_overlap(ax, ay, ac, as_, ha, hb, mx, my, uc, us, half,
                                                                        0.0):
            return True
    return False


@njit(**KW)
def box_move(b, dt, x, y, th, x1, y1, th1, v, w, foot, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h):
    """One tick of a rectangle robot from (x, y, th) toward (x1, y1, th1) (the unicycle's arc):
    first the turn, cut back to the last free angle if the rotated rectangle would overlap a
    body (a corner swinging into a wall; free when it starts overlapping one), then the chord
    swept at that heading, stopping 1 µm short of contact. foot = (front, rear, half width,
    centre ahead of the turning point), m. A blocked motion stalls the wheels: v (and ω, for a
    blocked turn) drop to what was achieved. Returns (x, y, th, v, w, blocked)."""
    ha = 0.5 * (foot[0] + foot[1])
    hb = foot[2]
    off = foot[3]
    blocked = False
    dth = math.atan2(math.sin(th1 - th), math.cos(th1 - th))
    if dth != 0.0:
        c1 = math.cos(th1)
        s1 = math.sin(th1)
        if box_overlaps_world(b, x + off * c1, y + off * s1, c1, s1, ha, hb, circles, n_c, boxes, n_b, segs, n_s,
                              hpose, hrad, n_h):
            c0 = math.cos(th)
            s0 = math.sin(th)
            if not box_overlaps_world(b, x + off * c0, y + off * s0, c0, s0, ha, hb, circles, n_c, boxes, n_b, segs,
                                      n_s, hpose, hrad, n_h):
                lo = 0.0
                hi = 1.0
                for _ in range(_BISECT):
                    mid = 0.5 * (lo + hi)
                    cm = math.cos(th + mid * dth)
                    sm = math.sin(th + mid * dth)
                    if box_overlaps_world(b, x + off * cm, y + off * sm, cm, sm, ha, hb, circles, n_c, boxes, n_b,
                                          segs, n_s, hpose, hrad, n_h):
                        hi = mid
                    else:
                        lo = mid
                th1 = math.atan2(math.sin(th + lo * dth), math.cos(th + lo * dth))
                w = w * lo
                blocked = True
    c = math.cos(th1)
    s = math.sin(th1)
    mx = x1 - x
    my = y1 - y
    length = math.hypot(mx, my)
    if length > 0.0:
        dx = mx / length
        dy = my / length
        t_hit = box_toi_world(b, x + off * c, y + off * s, c, s, ha, hb, dx, dy, length, circles, n_c, boxes, n_b, segs,
                              n_s, hpose, hrad, n_h)
        if t_hit < length + SKIN:
            moved = max(t_hit - SKIN, 0.0)
            x1 = x + dx * moved
            y1 = y + dy * moved
            v = math.copysign(moved / dt, v)
            blocked = True
    return x1, y1, th1, v, w, blocked
