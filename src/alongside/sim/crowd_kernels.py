"""Compiled decisions of the social-force and ORCA pedestrians (numba, float64).

Every ``period`` (0.1 s) each social-force (``sfm``, Helbing & Molnár 1995) or ORCA (``orca``,
van den Berg et al. 2011) pedestrian of a world chooses a new velocity from one snapshot of the
world (a Jacobi update: the order of the pedestrians changes nothing); ``kernels`` then moves
it along that velocity every physics tick, stopping short of any body (time of impact), so no
model can make bodies overlap. The models give the intent, the contact test the guarantee.

Shared by both models: the goals in turn (``hpath``), a speed taper at the last goal, a small
random jitter of the preferred velocity from the world's own generator (it breaks the exact
symmetries in which two walkers would stop face to face), and a stall rule (a walker that wants
to move but has been slower than ``stall_speed`` for ``stall_time`` turns its preferred
direction ``detour_angle`` to its right for ``detour_time``). A pedestrian with ``yields``
false does not treat the robot as an obstacle (a walker on a phone); the contact test still
stops him at the robot. docs/simulator.md gives the equations, constants and units;
``reference.py`` holds numpy float64 twins of both decisions.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from alongside.sim.kernel_base import KW, uniform01
from alongside.sim.world import HUMAN_ORCA, HUMAN_SFM, WALKER_FIELDS

__all__ = ["decide_world", "lp_solve", "BERTH"]

_EPS = 1e-5  # RVO2's epsilon: lines this close to parallel are parallel

# indices into the packed ``world.WalkerParams.array()`` (``WALKER_FIELDS`` order)
(_PERIOD, _K, _REACH, _REACH_S, _GOAL_TOL, _ARRIVE, _SLOW, _SPEED_F, _JITTER, _STALL_V, _STALL_T, _DETOUR_A, _DETOUR_T,
 _TURN, _S_TAU, _S_V0, _S_SIGMA, _S_DT, _S_U0, _S_RW, _S_PHI, _S_C, _S_ACC, _O_TAU, _O_TAU_S, _O_SAFETY,
 _O_BIAS, BERTH) = range(len(WALKER_FIELDS))


@njit(inline="always", **KW)
def _norm(x, y):
    """|(x, y)|: a square root, not libm's hypot (several times slower; no overflow at metres)."""
    return math.sqrt(x * x + y * y)


# --------------------------------------------------------------------------------------------
# Static bodies seen from a point: the gap to the surface and the outward normal.
# --------------------------------------------------------------------------------------------
@njit(inline="always", **KW)
def _static_gap(j, px, py, circles, n_c, boxes, n_b, segs, b):
    """Body j of world b (circles, then boxes, then segments): (distance from (px, py) to its
    surface (m), unit normal pointing from the surface to the point)."""
    if j < n_c:
        dx = px - circles[b, j, 0]
        dy = py - circles[b, j, 1]
        d = _norm(dx, dy)
        if d == 0.0:
            return -circles[b, j, 2], 1.0, 0.0
        return d - circles[b, j, 2], dx / d, dy / d
    if j < n_c + n_b:
        bx = boxes[b, j - n_c]
        c = bx[4]
        s = bx[5]
        lx = px - bx[0]
        ly = py - bx[1]
        qx = c * lx + s * ly
        qy = c * ly - s * lx
        cx = min(max(qx, -bx[2]), bx[2])
        cy = min(max(qy, -bx[3]), bx[3])
        if cx == qx and cy == qy:  # inside: the nearest face
            if bx[2] - abs(qx) < bx[3] - abs(qy):
                cx = math.copysign(bx[2], qx)
            else:
                cy = math.copysign(bx[3], qy)
        ox = qx - cx
        oy = qy - cy
        d = _norm(ox, oy)
        if d == 0.0:
            return 0.0, c, s
        inside = abs(qx) <= bx[2] and abs(qy) <= bx[3]
        sign = -1.0 if inside else 1.0
        return sign * d, sign * (c * ox - s * oy) / d, sign * (s * ox + c * oy) / d
    sg = segs[b, j - n_c - n_b]
    ex = sg[2] - sg[0]
    ey = sg[3] - sg[1]
    ll = ex * ex + ey * ey
    u = 0.0 if ll == 0.0 else ((px - sg[0]) * ex + (py - sg[1]) * ey) / ll
    u = min(max(u, 0.0), 1.0)
    dx = px - sg[0] - u * ex
    dy = py - sg[1] - u * ey
    d = _norm(dx, dy)
    if d == 0.0:  # on the wall: either side
        norm = max(math.sqrt(ll), 1e-12)
        return 0.0, -ey / norm, ex / norm
    return d, dx / d, dy / d


# --------------------------------------------------------------------------------------------
# The 2-D linear programs of ORCA (the RVO2 formulation). A line is (px, py, dx, dy): the
# permitted velocities lie to its left, det(d, v − p) ≥ 0.
# --------------------------------------------------------------------------------------------
@njit(inline="always", **KW)
def _det(ax, ay, bx, by):
    return ax * by - ay * bx


@njit(**KW)
def _lp1(lines, i, radius, ox, oy, direction):
    """Best point on line i within the disc and the lines before it: (ok, x, y)."""
    px, py, dx, dy = lines[i, 0], lines[i, 1], lines[i, 2], lines[i, 3]
    dot = px * dx + py * dy
    disc = dot * dot + radius * radius - (px * px + py * py)
    if disc < 0.0:  # the speed disc lies wholly outside line i's half-plane
        return False, 0.0, 0.0
    sq = math.sqrt(disc)
    t_left = -dot - sq
    t_right = -dot + sq
    for j in range(i):
        denom = _det(dx, dy, lines[j, 2], lines[j, 3])
        numer = _det(lines[j, 2], lines[j, 3], px - lines[j, 0], py - lines[j, 1])
        if abs(denom) <= _EPS:  # parallel
            if numer < 0.0:
                return False, 0.0, 0.0
            continue
        t = numer / denom
        if denom >= 0.0:
            t_right = min(t_right, t)
        else:
            t_left = max(t_left, t)
        if t_left > t_right:
            return False, 0.0, 0.0
    if direction:  # optimise along the direction (ox, oy)
        t = t_right if ox * dx + oy * dy > 0.0 else t_left
    else:  # the point nearest (ox, oy)
        t = min(max(dx * (ox - px) + dy * (oy - py), t_left), t_right)
    return True, px + t * dx, py + t * dy


@njit(**KW)
def _lp2(lines, n, radius, ox, oy, direction):
    """Velocity nearest (ox, oy) (or furthest along it, ``direction``) within the disc and all
    n lines: (index of the first line that could not be met, or n; x, y)."""
    if direction:
        rx, ry = ox * radius, oy * radius
    elif ox * ox + oy * oy > radius * radius:
        norm = _norm(ox, oy)
        rx, ry = ox / norm * radius, oy / norm * radius
    else:
        rx, ry = ox, oy
    for i in range(n):
        if _det(lines[i, 2], lines[i, 3], lines[i, 0] - rx, lines[i, 1] - ry) > 0.0:
            ok, x, y = _lp1(lines, i, radius, ox, oy, direction)
            if not ok:
                return i, rx, ry
            rx, ry = x, y
    return n, rx, ry


@njit(**KW)
def _lp3(lines, n, n_hard, begin, radius, rx, ry, proj):
    """Infeasible agent lines: the velocity that keeps the first n_hard (static) lines and
    minimises the largest violation of the others. proj: scratch (≥ n, 4)."""
    distance = 0.0
    for i in range(begin, n):
        if _det(lines[i, 2], lines[i, 3], lines[i, 0] - rx, lines[i, 1] - ry) <= distance:
            continue
        for j in range(n_hard):
            for c in range(4):
                proj[j, c] = lines[j, c]
        m = n_hard
        for j in range(n_hard, i):
            det = _det(lines[i, 2], lines[i, 3], lines[j, 2], lines[j, 3])
            if abs(det) <= _EPS:
                if lines[i, 2] * lines[j, 2] + lines[i, 3] * lines[j, 3] > 0.0:
                    continue  # same direction: line j adds nothing
                qx = 0.5 * (lines[i, 0] + lines[j, 0])
                qy = 0.5 * (lines[i, 1] + lines[j, 1])
            else:
                t = _det(lines[j, 2], lines[j, 3], lines[i, 0] - lines[j, 0], lines[i, 1] - lines[j, 1]) / det
                qx = lines[i, 0] + t * lines[i, 2]
                qy = lines[i, 1] + t * lines[i, 3]
            ex = lines[j, 2] - lines[i, 2]
            ey = lines[j, 3] - lines[i, 3]
            norm = _norm(ex, ey)
            proj[m, 0] = qx
            proj[m, 1] = qy
            proj[m, 2] = ex / norm
            proj[m, 3] = ey / norm
            m += 1
        fail, x, y = _lp2(proj, m, radius, -lines[i, 3], lines[i, 2], True)
        if fail >= m:  # (fails only by rounding: then keep the previous point)
            rx, ry = x, y
        distance = _det(lines[i, 2], lines[i, 3], lines[i, 0] - rx, lines[i, 1] - ry)
    return rx, ry


@njit(**KW)
def lp_solve(lines, n, n_hard, radius, ox, oy, proj):
    """ORCA's velocity: nearest (ox, oy) within the disc of ``radius`` and the n lines; where
    they leave no room, the first n_hard kept and the others' largest violation minimised."""
    fail, x, y = _lp2(lines, n, radius, ox, oy, False)
    if fail < n:
        x, y = _lp3(lines, n, n_hard, fail, radius, x, y, proj)
    return x, y


@njit(inline="always", **KW)
def _orca_line(lines, m, relx, rely, rvx, rvy, big_r, inv_tau, inv_step, vx, vy, share):
    """Line m: the half-plane of velocities that avoid, for the horizon 1/inv_tau, a disc of
    radius big_r at relative position rel with relative velocity rv (own minus other); ``share``
    of the needed change is taken (½: the other does the rest; 1: it does not avoid)."""
    dist_sq = relx * relx + rely * rely
    r_sq = big_r * big_r
    if dist_sq > r_sq:
        wx = rvx - inv_tau * relx
        wy = rvy - inv_tau * rely
        w_sq = wx * wx + wy * wy
        dot = wx * relx + wy * rely
        if dot < 0.0 and dot * dot > r_sq * w_sq:  # project on the cut-off circle
            wl = math.sqrt(w_sq)
            nx, ny = wx / wl, wy / wl
            dx, dy = ny, -nx
            ux, uy = (big_r * inv_tau - wl) * nx, (big_r * inv_tau - wl) * ny
        else:  # project on a leg of the cone
            leg = math.sqrt(dist_sq - r_sq)
            if _det(relx, rely, wx, wy) > 0.0:
                dx = (relx * leg - rely * big_r) / dist_sq
                dy = (relx * big_r + rely * leg) / dist_sq
            else:
                dx = -(relx * leg + rely * big_r) / dist_sq
                dy = -(-relx * big_r + rely * leg) / dist_sq
            dot2 = rvx * dx + rvy * dy
            ux, uy = dot2 * dx - rvx, dot2 * dy - rvy
    else:  # already overlapping: separate within one decision period
        wx = rvx - inv_step * relx
        wy = rvy - inv_step * rely
        wl = _norm(wx, wy)
        if wl == 0.0:
            wx, wy, wl = 1.0, 0.0, 1.0
        nx, ny = wx / wl, wy / wl
        dx, dy = ny, -nx
        ux, uy = (big_r * inv_step - wl) * nx, (big_r * inv_step - wl) * ny
    lines[m, 0] = vx + share * ux
    lines[m, 1] = vy + share * uy
    lines[m, 2] = dx
    lines[m, 3] = dy


# --------------------------------------------------------------------------------------------
# One decision of every social-force and ORCA pedestrian of world b.
# --------------------------------------------------------------------------------------------
@njit(**KW)
def decide_world(b, rx, ry, rvx, rvy, robot_radius, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind,
                 hspeed, hpath, hplen, hpidx, hloop, hvel, hyield, hmem, n_h, walk, rng):
    """New velocities hvel[b] of world b's sfm and orca pedestrians, all from the same snapshot;
    also their goals (hpidx), stall memory and static clearance (hmem[b, k] = slow time s,
    detour time left s, gap to the nearest static body m, stalls in a row). The robot: centre (rx, ry), world
    velocity (rvx, rvy), radius m."""
    nh = n_h[b]
    walkers = 0
    for k in range(nh):
        if hkind[b, k] == HUMAN_SFM or hkind[b, k] == HUMAN_ORCA:
            walkers += 1
    if walkers == 0:
        return
    nc, nb, ns = n_c[b], n_b[b], n_s[b]
    n_static = nc + nb + ns
    kmax = int(walk[_K])
    new = np.empty((nh, 2))
    nbr = np.empty(kmax, np.int64)
    nbr_d = np.empty(kmax)
    stat = np.empty((n_static, 3))
    lines = np.empty((kmax + 1 + n_static, 4))
    proj = np.empty((kmax + 1 + n_static, 4))
    period = walk[_PERIOD]
    for k in range(nh):
        kind = hkind[b, k]
        if kind != HUMAN_SFM and kind != HUMAN_ORCA:
            continue
        px, py = hpose[b, k, 0], hpose[b, k, 1]
        vx, vy = hvel[b, k, 0], hvel[b, k, 1]
        r = hrad[b, k]
        v0 = hspeed[b, k]
        # ---- goal: the next in turn; the speed tapers within slow_radius of the last
        ex = 0.0
        ey = 0.0
        v0e = 0.0
        ng = hplen[b, k]
        if ng > 0:
            gi = min(hpidx[b, k], ng - 1)
            final = gi == ng - 1 and not hloop[b, k]
            d_goal = _norm(hpath[b, k, gi, 0] - px, hpath[b, k, gi, 1] - py)
            if d_goal < walk[_GOAL_TOL] and not final:
                gi = (gi + 1) % ng
                hpidx[b, k] = gi
                final = gi == ng - 1 and not hloop[b, k]
                d_goal = _norm(hpath[b, k, gi, 0] - px, hpath[b, k, gi, 1] - py)
            if final:  # slow down toward the last goal (not below a stroll) and stand on it
                v0e = 0.0 if d_goal < walk[_ARRIVE] else v0 * min(1.0, max(d_goal / walk[_SLOW], 0.25))
            else:
                v0e = v0
            if d_goal > 1e-9:
                ex = (hpath[b, k, gi, 0] - px) / d_goal
                ey = (hpath[b, k, gi, 1] - py) / d_goal
        # ---- stall rule: wanting to move but making (almost) no way for stall_time → a detour to the
        # right, turning further at each stall in a row (up to 3×) until it walks freely again
        speed = _norm(vx, vy)
        if v0e > 0.2 * v0 and vx * ex + vy * ey < walk[_STALL_V]:  # (progress toward the goal)
            hmem[b, k, 0] += period
        else:
            hmem[b, k, 0] = 0.0
        if speed >= 0.5 * v0:
            hmem[b, k, 3] = 0.0
        if hmem[b, k, 0] >= walk[_STALL_T] - 1e-9:
            hmem[b, k, 0] = 0.0
            hmem[b, k, 1] = walk[_DETOUR_T]
            hmem[b, k, 3] = min(hmem[b, k, 3] + 1.0, 3.0)
        if hmem[b, k, 1] > 1e-9:
            hmem[b, k, 1] -= period
            turn = walk[_DETOUR_A] * max(hmem[b, k, 3], 1.0)
            ca = math.cos(turn)
            sa = math.sin(turn)
            ex, ey = ca * ex + sa * ey, -sa * ex + ca * ey
        # the preferred velocity, jittered in proportion to the wish to move (the world's own
        # generator: same seed, same walk; someone standing at his last goal stands still)
        jit = walk[_JITTER] * (v0e / v0 if v0 > 0.0 else 0.0)
        pvx = v0e * ex + jit * (2.0 * uniform01(rng, b) - 1.0)
        pvy = v0e * ey + jit * (2.0 * uniform01(rng, b) - 1.0)
        v_max = walk[_SPEED_F] * v0
        # ---- static bodies near enough to matter, and the clearance to the nearest
        clear = math.inf
        m_stat = 0
        for j in range(n_static):
            gap, nx, ny = _static_gap(j, px, py, circles, nc, boxes, nb, segs, b)
            gap -= r
            clear = min(clear, gap)
            if gap < walk[_REACH_S]:
                stat[m_stat, 0] = gap
                stat[m_stat, 1] = nx
                stat[m_stat, 2] = ny
                m_stat += 1
        hmem[b, k, 2] = clear
        # ---- the K nearest humans within reach, by (distance, index)
        n_nbr = 0
        reach_sq = walk[_REACH] * walk[_REACH]
        for j in range(nh):
            if j == k:
                continue
            ox = hpose[b, j, 0] - px
            oy = hpose[b, j, 1] - py
            d = ox * ox + oy * oy  # (squared: the order is the same)
            if d >= reach_sq or (n_nbr == kmax and d >= nbr_d[n_nbr - 1]):
                continue
            pos = n_nbr if n_nbr < kmax else kmax - 1
            while pos > 0 and nbr_d[pos - 1] > d:
                if pos < kmax:
                    nbr_d[pos] = nbr_d[pos - 1]
                    nbr[pos] = nbr[pos - 1]
                pos -= 1
            nbr_d[pos] = d
            nbr[pos] = j
            n_nbr = min(n_nbr + 1, kmax)
        sees_robot = hyield[b, k] and _norm(rx - px, ry - py) < walk[_REACH]
        if kind == HUMAN_SFM:  # (standing at its last goal it only makes way: no wall potential to drift on)
            nvx, nvy = _sfm(b, px, py, vx, vy, r, v_max, ex, ey, pvx, pvy, hpose, hrad, hvel, nbr, n_nbr, stat,
                            m_stat if v0e > 0.0 else 0, sees_robot, rx, ry, rvx, rvy, robot_radius, walk)
        else:
            nvx, nvy = _orca(b, px, py, vx, vy, r, v0, ex, ey, pvx, pvy, v_max, hpose, hrad, hkind, hvel, nbr, n_nbr,
                             stat, m_stat, sees_robot, rx, ry, rvx, rvy, robot_radius, walk, lines, proj)
        new[k, 0] = nvx
        new[k, 1] = nvy
    for k in range(nh):
        if hkind[b, k] == HUMAN_SFM or hkind[b, k] == HUMAN_ORCA:
            hvel[b, k, 0] = new[k, 0]
            hvel[b, k, 1] = new[k, 1]


@njit(inline="always", **KW)
def _sfm_pair(px, py, ox, oy, ovx, ovy, big_r, ex, ey, cos_phi, walk):
    """Helbing & Molnár's repulsion of a body at (ox, oy) moving at (ovx, ovy): −∇ of
    V0·exp(−(b − R)/σ), b the semi-minor axis of the ellipse through the walker with foci at the
    body and one step Δt ahead of it; weighted c_behind when the body is outside the view."""
    relx = px - ox
    rely = py - oy
    sx = walk[_S_DT] * ovx
    sy = walk[_S_DT] * ovy
    a = _norm(relx, rely)
    if a < 1e-9:
        return 0.0, 0.0
    cx = relx - sx
    cy = rely - sy
    c = max(_norm(cx, cy), 1e-9)
    half = 0.5 * math.sqrt(max((a + c) * (a + c) - (sx * sx + sy * sy), 1e-12))
    sigma = walk[_S_SIGMA]
    mag = walk[_S_V0] / sigma * math.exp(-(half - big_r) / sigma) * (a + c) / (4.0 * max(half, 1e-3))
    fx = mag * (relx / a + cx / c)
    fy = mag * (rely / a + cy / c)
    if -(ex * fx + ey * fy) < _norm(fx, fy) * cos_phi:
        fx *= walk[_S_C]
        fy *= walk[_S_C]
    return fx, fy


@njit(**KW)
def _sfm(b, px, py, vx, vy, r, v_max, ex, ey, pvx, pvy, hpose, hrad, hvel, nbr, n_nbr, stat, m_stat, sees_robot,
         rx, ry, rvx, rvy, robot_radius, walk):
    """A social-force walker's new velocity: v + period · (goal + people + static forces)."""
    ax = (pvx - vx) / walk[_S_TAU]
    ay = (pvy - vy) / walk[_S_TAU]
    cos_phi = math.cos(walk[_S_PHI])
    for q in range(n_nbr):
        j = nbr[q]
        fx, fy = _sfm_pair(px, py, hpose[b, j, 0], hpose[b, j, 1], hvel[b, j, 0], hvel[b, j, 1], r + hrad[b, j],
                           ex, ey, cos_phi, walk)
        ax += fx
        ay += fy
    if sees_robot:
        fx, fy = _sfm_pair(px, py, rx, ry, rvx, rvy, r + robot_radius, ex, ey, cos_phi, walk)
        ax += fx
        ay += fy
    for q in range(m_stat):  # U0/R · exp(−d/R) along the normal, d from the walker's centre (HM's own b)
        f = walk[_S_U0] / walk[_S_RW] * math.exp(-(max(stat[q, 0], 0.0) + r) / walk[_S_RW])
        ax += f * stat[q, 1]
        ay += f * stat[q, 2]
    acc = _norm(ax, ay)
    if acc > walk[_S_ACC]:
        ax *= walk[_S_ACC] / acc
        ay *= walk[_S_ACC] / acc
    nvx = vx + walk[_PERIOD] * ax
    nvy = vy + walk[_PERIOD] * ay
    sp = _norm(nvx, nvy)
    if sp > v_max:
        nvx *= v_max / sp
        nvy *= v_max / sp
    return nvx, nvy


@njit(**KW)
def _orca(b, px, py, vx, vy, r, v0, ex, ey, pvx, pvy, v_max, hpose, hrad, hkind, hvel, nbr, n_nbr, stat, m_stat,
          sees_robot, rx, ry, rvx, rvy, robot_radius, walk, lines, proj):
    """An ORCA walker's new velocity: static bodies as hard half-planes (approach speed at most
    gap/τ_static), people and the robot as reciprocal velocity obstacles over τ."""
    safety = walk[_O_SAFETY]
    inv_ts = 1.0 / walk[_O_TAU_S]
    m = 0
    for q in range(m_stat):
        if stat[q, 0] > v_max * walk[_O_TAU_S] + safety:
            continue  # unreachable within the horizon: the speed disc already respects it
        nx, ny = stat[q, 1], stat[q, 2]
        c = -max(stat[q, 0] - safety, 0.0) * inv_ts  # n·v ≥ c
        lines[m, 0] = c * nx
        lines[m, 1] = c * ny
        lines[m, 2] = ny
        lines[m, 3] = -nx
        m += 1
    n_hard = m
    inv_tau = 1.0 / walk[_O_TAU]
    inv_step = 1.0 / walk[_PERIOD]
    bias = False
    for q in range(n_nbr):
        j = nbr[q]
        relx = hpose[b, j, 0] - px
        rely = hpose[b, j, 1] - py
        ovx, ovy = hvel[b, j, 0], hvel[b, j, 1]
        # the other takes half the avoidance only if it is a walker that chooses velocities too
        share = 0.5 if hkind[b, j] == HUMAN_SFM or hkind[b, j] == HUMAN_ORCA else 1.0
        _orca_line(lines, m, relx, rely, vx - ovx, vy - ovy, r + hrad[b, j] + safety, inv_tau, inv_step, vx, vy, share)
        m += 1
        # someone ahead within 2 m walking toward this walker: keep right (lanes form)
        if relx * ex + rely * ey > 0.0 and relx * relx + rely * rely < 4.0 and ovx * relx + ovy * rely < 0.0:
            bias = True
    if sees_robot:
        _orca_line(lines, m, rx - px, ry - py, vx - rvx, vy - rvy, r + robot_radius + safety, inv_tau, inv_step,
                   vx, vy, 1.0)
        m += 1
    if bias:
        pvx += walk[_O_BIAS] * v0 * ey
        pvy -= walk[_O_BIAS] * v0 * ex
    return lp_solve(lines, m, n_hard, v_max, pvx, pvy, proj)
