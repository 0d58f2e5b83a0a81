"""Compiled per-tick work of the simulator (numba).

Physics (float64: positions at 50 m keep sub-micrometre resolution): APF pedestrians, the
motion of social-force and ORCA walkers, a tick of every world and the step procedures' tick
loops. Contact by time of impact is in ``contact_kernels``, the walkers' decisions in
``crowd_kernels``, the laser and the distance queries in ``laser_kernels``, the shared compile
options and random numbers in ``kernel_base``.

Every kernel takes plain arrays with a leading world axis and loops over worlds with ``prange``;
nothing here keeps state between calls. ``reference.py`` holds the numpy float64 twins used by
the tests.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from alongside.sim.contact_kernels import box_move, toi_circle, toi_world
from alongside.sim.crowd_kernels import BERTH, decide_world
from alongside.sim.kernel_base import INF, KW, SKIN, normal01, uniform01
from alongside.sim.laser_kernels import near_min_range, near_min_world, point_box_distance, point_segment_distance, scan
from alongside.sim.world import HUMAN_ORCA, HUMAN_SFM, WALKER_FIELDS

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
_TURN_RATE = WALKER_FIELDS.index("turn_rate")


# APF pedestrians (thesis Eq. 6.1–6.3, SPEC §6). apf = (k_p, η, ρ0, lookahead, ω_max, goal_tol).
APF_FIELDS = ("k_p", "eta", "rho0", "lookahead", "w_max", "goal_tol")
_APF_WALL = 1e12  # U_rep of a candidate that overlaps a body: never chosen over a free one


@njit(inline="always", **KW)
def _u_rep(rho, eta, rho0):
    """Eq. 6.2 of one body at edge-to-edge distance rho (m)."""
    if rho <= 0.0:
        return _APF_WALL
    if rho > rho0:
        return 0.0
    d = 1.0 / rho - 1.0 / rho0
    return 0.5 * eta * d * d


@njit(**KW)
def _apf_walk(b, k, dt, rx, ry, robot_radius, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hspeed, hpath,
              hplen, hpidx, n_h, apf, u, yields):
    """One tick of APF pedestrian k of world b: score the 9 candidates (8 directions every 45°
    from the goal's at the lookahead distance, or the goal's if nearer, and staying) by
    U_attr + U_rep over static bodies, the other humans and the robot; head for the lowest move
    (stand only if every move would touch a body), turning at most ω_max; walk at its speed
    times cos(heading error), never into a body; on reaching its goal take the next one (round
    again after the last). A pedestrian that does not ``yields`` leaves the robot out of U_rep
    (but still stops short of it). u (27,) scratch."""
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
    nearest = INF  # m, edge-to-edge gap to the nearest body now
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
        if j == n_c[b] + n_h[b] and not yields:
            continue
        for c in range(9):
            u[c] += _u_rep(math.hypot(ox - u[9 + c], oy - u[18 + c]) - orad - r, eta, rho0)
    for j in range(n_b[b] + n_s[b]):
        if j < n_b[b]:
            gap = point_box_distance(hx, hy, boxes[b, j])
        else:
            gap = point_segment_distance(hx, hy, segs[b, j - n_b[b]])
        if gap > reach:
            continue
        nearest = min(nearest, gap - r)
        for c in range(9):
            if j < n_b[b]:
                rho = point_box_distance(u[9 + c], u[18 + c], boxes[b, j]) - r
            else:
                rho = point_segment_distance(u[9 + c], u[18 + c], segs[b, j - n_b[b]]) - r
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
    if nearest <= step + SKIN:  # a body within this tick's walk: stop short of it
        t_hit = min(toi_world(b, hx, hy, dx, dy, r, k, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h),
                    toi_circle(hx, hy, dx, dy, rx, ry, robot_radius + r))
        if t_hit < step + SKIN:
            moved = max(t_hit - SKIN, 0.0)
    hpose[b, k, 0] = hx + dx * moved
    hpose[b, k, 1] = hy + dy * moved


@njit(**KW)
def _walker_move(b, k, dt, rx, ry, robot_radius, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hvel, hmem, n_h,
                 turn_rate):
    """One tick of social-force or ORCA walker k of world b along its chosen velocity, stopping
    short of any body (then its velocity drops to what it achieved); its heading turns toward
    the walking direction at most turn_rate. Static bodies are tested only once the clearance
    left from the last decision (hmem[b, k, 2]) is used up."""
    vx = hvel[b, k, 0]
    vy = hvel[b, k, 1]
    speed = math.sqrt(vx * vx + vy * vy)
    if speed == 0.0:
        return
    hx = hpose[b, k, 0]
    hy = hpose[b, k, 1]
    r = hrad[b, k]
    step = speed * dt
    dx = vx / speed
    dy = vy / speed
    t_hit = INF
    near = robot_radius + r + step + SKIN
    if (rx - hx) * (rx - hx) + (ry - hy) * (ry - hy) <= near * near:
        t_hit = toi_circle(hx, hy, dx, dy, rx, ry, robot_radius + r)
    if hmem[b, k, 2] <= step + SKIN:  # near a static body: every body
        t_hit = min(t_hit, toi_world(b, hx, hy, dx, dy, r, k, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h))
    else:  # only the humans within this tick's step (squared distances: no square root per pair)
        for j in range(n_h[b]):
            ox = hpose[b, j, 0] - hx
            oy = hpose[b, j, 1] - hy
            near = hrad[b, j] + r + step + SKIN
            if j != k and ox * ox + oy * oy <= near * near:
                t_hit = min(t_hit, toi_circle(hx, hy, dx, dy, hpose[b, j, 0], hpose[b, j, 1], hrad[b, j] + r))
    moved = step
    if t_hit < step + SKIN:
        moved = max(t_hit - SKIN, 0.0)
        hvel[b, k, 0] = dx * moved / dt
        hvel[b, k, 1] = dy * moved / dt
    hmem[b, k, 2] -= moved
    hpose[b, k, 0] = hx + dx * moved
    hpose[b, k, 1] = hy + dy * moved
    if speed > 0.05:  # the heading follows the walking direction (held while almost standing)
        th = hpose[b, k, 2]
        err = math.atan2(dy, dx) - th  # both in (−π, π]: one wrap is enough
        if err > math.pi:
            err -= 2.0 * math.pi
        elif err < -math.pi:
            err += 2.0 * math.pi
        th += min(max(err, -turn_rate * dt), turn_rate * dt)
        if th > math.pi:
            th -= 2.0 * math.pi
        elif th < -math.pi:
            th += 2.0 * math.pi
        hpose[b, k, 2] = th


@njit(inline="always", **KW)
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


@njit(**KW)
def _tick_world(b, dt, radius, foot, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
                circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, hdwell, hwait,
                n_h, apf, hvel, hyield, hmem, hclock, walk, u, tv, tw, slip, slip_std, odom_scale, est_on, est):
    """One physics tick of world b: velocity tracking toward (tv, tw), unicycle motion with
    contact (and wheel slip: mean ``slip``, std ``slip_std``), odometry (× ``odom_scale``) and,
    with ``est_on``, its pose estimate ``est``, humans (APF, scripted, social-force and ORCA
    walkers; ``walk`` the packed ``WalkerParams``). u (27,): scratch for the APF pedestrians."""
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
        vb = v * (1.0 - min(max(slip + slip_std * normal01(rng, b), 0.0), 0.95))
        wb = w * (1.0 - min(max(slip + slip_std * normal01(rng, b), 0.0), 0.95))
    x1, y1, th1 = _unicycle(x, y, th, vb, wb, dt)
    blocked = False
    length = 0.0
    if foot[2] > 0.0:  # a rectangle footprint: swept as one, its turn tested too (contact_kernels)
        x1, y1, th1, v, w, blocked = box_move(b, dt, x, y, th, x1, y1, th1, v, w, foot, circles, n_c, boxes, n_b, segs,
                                              n_s, hpose, hrad, n_h)
    else:  # a disc about the turning point: its chord (a turn moves nothing)
        length = math.hypot(x1 - x, y1 - y)
    if length > 0.0:
        mx = x1 - x
        my = y1 - y
        dx = mx / length
        dy = my / length
        t_hit = toi_world(b, x, y, dx, dy, radius, -1, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h)
        if t_hit < length + SKIN:
            moved = max(t_hit - SKIN, 0.0)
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
        ov += noise_v * normal01(rng, b)
    if noise_w > 0.0:
        ow += noise_w * normal01(rng, b)
    odom[b, 0] = ov
    odom[b, 1] = ow
    # The robot's own pose estimate, the odometry integrated (drifts with slip, scale and noise):
    # only where something reads it (odom_pose), so the ideal tick pays nothing
    if est_on:
        ex, ey, eth = _unicycle(est[b, 0], est[b, 1], est[b, 2], ov, ow, dt)
        est[b, 0] = ex
        est[b, 1] = ey
        est[b, 2] = eth
    # People see the robot as the disc of ``radius`` about its footprint's centre (foot[3] ahead
    # of the turning point; a rectangle's holding disc, as Follow-Bench's people do), where it is
    # after this tick. Social-force and ORCA walkers choose their velocities every walk[0] s, all
    # from one snapshot (crowd_kernels), seeing that centre's velocity.
    rx = x1
    ry = y1
    rvx = v * math.cos(th1)
    rvy = v * math.sin(th1)
    if foot[3] != 0.0:
        rx += foot[3] * math.cos(th1)
        ry += foot[3] * math.sin(th1)
        rvx -= w * foot[3] * math.sin(th1)
        rvy += w * foot[3] * math.cos(th1)
    if hclock[b] < 0.5 * dt:
        # (people who yield keep walk[BERTH] clear of the robot's disc: outside its collision skin)
        decide_world(b, rx, ry, rvx, rvy, radius + walk[BERTH], circles, n_c, boxes, n_b, segs, n_s,
                     hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, hvel, hyield, hmem, n_h, walk, rng)
        hclock[b] += walk[0]
    hclock[b] -= dt
    for k in range(n_h[b]):
        kind = hkind[b, k]
        if kind == HUMAN_SFM or kind == HUMAN_ORCA:
            _walker_move(b, k, dt, rx, ry, radius, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hvel, hmem, n_h,
                         walk[_TURN_RATE])
            continue
        if kind != 1 and kind != 2:
            continue
        x0 = hpose[b, k, 0]
        y0 = hpose[b, k, 1]
        if kind == 2:
            _apf_walk(b, k, dt, rx, ry, radius, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hspeed, hpath,
                      hplen, hpidx, n_h, apf, u, hyield[b, k])
        else:
            _path_walk(b, k, dt, rx, ry, radius, hpose, hrad, hspeed, hpath, hplen, hpidx, hloop, hdwell, hwait)
        hvel[b, k, 0] = (hpose[b, k, 0] - x0) / dt  # what the walkers see of them
        hvel[b, k, 1] = (hpose[b, k, 1] - y0) / dt


@njit(**KW)
def _path_walk(b, k, dt, x1, y1, radius, hpose, hrad, hspeed, hpath, hplen, hpidx, hloop, hdwell, hwait):
    """One tick of scripted walker k of world b toward its next waypoint; it waits rather than
    walk into the robot at (x1, y1) (paths are assumed clear of static obstacles). On reaching
    waypoint j it stands hdwell[b, k, j] s (whole ticks: until 1 ns or less is left), counted
    down in hwait[b, k]."""
    if hwait[b, k] > 0.0:  # standing at the waypoint he reached
        left = hwait[b, k] - dt
        hwait[b, k] = left if left > 1e-9 else 0.0
        return
    if hpidx[b, k] >= hplen[b, k]:
        return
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
    if math.hypot(nx - x1, ny - y1) < gap + SKIN and math.hypot(nx - x1, ny - y1) < math.hypot(hx - x1, hy - y1):
        return
    if dist > 0.0:
        hpose[b, k, 2] = math.atan2(wy - hy, wx - hx)
    hpose[b, k, 0] = nx
    hpose[b, k, 1] = ny
    if dist <= step:
        hwait[b, k] = hdwell[b, k, hpidx[b, k]]  # looping, he stands there every lap
        hpidx[b, k] += 1
        if hpidx[b, k] >= hplen[b, k] and hloop[b, k]:
            hpidx[b, k] = 0


# realism parameters packed for the kernels (``alongside.sim.world.RealismParams.array``)
REALISM_FIELDS = ("latency", "latency_std", "rtf", "rtf_std", "scan_lag", "slip", "slip_std", "odom_scale",
                  "odom_pose")


@njit(parallel=True, **KW)
def tick(dt, radius, foot, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
         circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, hdwell, hwait,
         n_h, apf, hvel, hyield, hmem, hclock, walk,
         real, applied, est):
    """One physics tick of every world under its command (no latency: the command applies now)."""
    for b in prange(pose.shape[0]):
        u = np.empty(27)
        applied[b, 0] = cmd[b, 0]
        applied[b, 1] = cmd[b, 1]
        _tick_world(b, dt, radius, foot, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
                    circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, hdwell, hwait,
                    n_h, apf, hvel, hyield, hmem, hclock, walk, u,
                    cmd[b, 0], cmd[b, 1], real[5], real[6], real[7], real[8] != 0.0, est)


@njit(parallel=True, **KW)
def coast(ticks_max, active, dt, radius, foot, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
          circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, hdwell, hwait,
          n_h, apf, hvel, hyield, hmem, hclock, walk,
          real, applied, est, out_time):
    """The scan-lag model: every active world goes on under its applied command for a uniform
    whole number of ticks in [0, ticks_max] (drawn from its generator); out_time (B,) += s."""
    for b in prange(pose.shape[0]):
        if not active[b]:
            continue
        u = np.empty(27)
        k = int(uniform01(rng, b) * (ticks_max + 1))
        for _ in range(k):
            _tick_world(b, dt, radius, foot, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
                        circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, hdwell, hwait,
                        n_h, apf, hvel, hyield, hmem, hclock, walk, u, applied[b, 0], applied[b, 1], real[5], real[6], real[7],
                        real[8] != 0.0, est)
        out_time[b] += k * dt


@njit(parallel=True, **KW)
def advance(mode, active, last, goal, eps_goal, eps_obs, xi, min_time, max_time, fixed_ticks,
            dt, radius, foot, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
            circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, hdwell, hwait,
            n_h, apf, hvel, hyield, hmem, hclock, walk,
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
            delay = int(round(max(real[0] + real[1] * normal01(rng, b), 0.0) / dt))
        f_ticks = fixed_ticks
        m_time = min_time
        if real[2] != 1.0 or real[3] > 0.0:
            f = real[2] * max(1.0 + real[3] * normal01(rng, b), 0.05)
            f_ticks = max(1, int(round(fixed_ticks * f)))
            m_time = min_time * f
        while True:
            if n >= delay:
                applied[b, 0] = cmd[b, 0]
                applied[b, 1] = cmd[b, 1]
            _tick_world(b, dt, radius, foot, acc_v, acc_w, noise_v, noise_w, pose, vel, cmd, odom, contact, rng,
                        circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, hkind, hspeed, hpath, hplen, hpidx, hloop, hdwell, hwait,
                        n_h, apf, hvel, hyield, hmem, hclock, walk, u, applied[b, 0], applied[b, 1], real[5], real[6], real[7], real[8] != 0.0, est)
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
                d_obs = near_min_world(b, pose, circles, n_c, boxes, n_b, segs, n_s, hpose, hrad, n_h, ca, sa, rmin, rmax, eps_obs, tmp)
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
