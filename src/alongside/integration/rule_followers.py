"""Rule-based person followers on the following env's continuous interface: a dynamic-window
follower (DWA; Fox, Burgard & Thrun 1997) and a social-force follower (SFM; Helbing & Molnár
1995), of the kind Follow-Bench ships as baselines (docs/following.md, "Field metrics": the rule-based
followers).

Both read only the env's observation (``obs_mode="attending"``) — the laser scan, the person as
``target_obs`` lets the follower know him (his pose, or the belief from the last sighting with
τ and his last seen velocity), and the robot's previous executed command (its odometry) — and
return normalised actions (B, 2) in [−1, 1], mapped by the env to (v, ω) in its bounds. Every
world's action depends on its own row alone (no Python loop over worlds, no random draw).

What they aim for (:func:`follow_goal`): beside the person (the nearer of his left and right
spots, ``spot_offset`` to his side, level with him — this task's spot) or behind him
(Follow-Bench's "back": ``behind`` m short of him on the line from the robot), led by his
velocity; while he is out of sight, Follow-Bench's search goal: where the constant-velocity
prediction from the last sighting stands ``horizon`` s after it, approached to 0.2 m.

Ours where it is cheap, against Follow-Bench's: DWA's roll-out is 1.5 s (theirs one 0.1 s step)
and its clearance is the exact free arc length of the robot's disc along each candidate arc,
the disc being the body plus the env's collision margin (theirs a point check at the roll-out's
end; a robot profile's box is judged as itself: each return's exact distance to the box at every
pose of the arc, against the margin the disc keeps beyond the Fetch's body, ``swept_footprint``),
with a braking bound, a goal-distance term (theirs has none, and it always drives at full speed,
into the person); SFM's walls repel through the nearest return of each
sector (theirs: one centre per laser cluster, so a long wall barely repels, and a normalisation
over the whole stack that weakens every term as obstacles multiply), it slows down at the goal
and it brakes for what is ahead; neither masks the person's returns (the laser shows him; a
follower that ignores them drives into him); ties are broken deterministically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from alongside.envs.attend_maths import wrap_angle
from alongside.integration.generator import UNION_EXTRA
from alongside.integration.swept_footprint import free_arc_time, free_ray_box
from alongside.integration.visibility import SIGHTING_EXTRA
from alongside.sim.kernel_base import KW
from alongside.sim.robots import Footprint

__all__ = ["SPOTS", "RuleParams", "FollowerView", "follow_goal", "DwaFollower", "SfmFollower", "to_action",
           "arc_end", "free_arc_length", "free_arc_length_reference"]

SPOTS = ("side", "behind")


@dataclass(frozen=True)
class RuleParams:
    """What both rule-based followers share: where they follow, and the robot they drive."""

    spot: str = "side"  # "side": beside the person (this task's spots) | "behind": Follow-Bench's "back"
    behind: float = 1.5  # m, centre to centre, the "behind" spot (Follow-Bench's d)
    lead: float = 1.0  # s: aim where the spot will be this much later, at his (last seen) velocity
    search_short: float = 0.2  # m: out of sight, stop this short of the predicted point (Follow-Bench)
    search_speed: float = 0.5  # m/s: after the prediction's horizon the search goal walks on along his heading
    detour: float = 1.5  # m: a goal direction is taken where the robot's disc sweeps this far (or to the goal) free
    clearance: float = 0.45  # m: the disc kept clear of every laser return (the env's collision: 0.4)
    # the robot's own body, about its turning point: None, the disc of ``clearance`` (the Fetch);
    # a footprint (a robot profile's box), kept ``margin`` m clear of every return itself
    footprint: Footprint | None = None
    margin: float = 0.15  # m beyond a footprint's edge (the Fetch's disc keeps 0.45 − 0.30)
    laser_x: float = 0.0  # m, the laser ahead of the turning point (with a footprint)
    # m more that a box keeps from the returns within 0.5 m of the person as known: he walks, and
    # into it (fast's DWA on 8 doorway scenes: 0.0 → 3 of 8 episodes hit him, 0.25 → 2, 0.35 → 0)
    person_margin: float = 0.35
    accel_v: float = 1.0  # m/s², the robot's linear acceleration (sim.RobotParams.max_accel_v)
    accel_w: float = 3.0  # rad/s², its angular acceleration
    period: float = 0.1  # s: one decision (the env's shortest step)

    def __post_init__(self) -> None:
        if self.spot not in SPOTS:
            raise ValueError(f"RuleParams.spot={self.spot!r}: unknown. Fix: use one of {list(SPOTS)}.")
        if self.footprint is not None and not isinstance(self.footprint, Footprint):
            raise ValueError(f"RuleParams.footprint={self.footprint!r}: need an alongside.sim.robots.Footprint or "
                             "None. Fix: use followers.rule_params_for(params).")
        for name in ("behind", "clearance", "margin", "accel_v", "accel_w", "period"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ValueError(f"RuleParams.{name}={getattr(self, name)}: must be finite and > 0.")
        for name in ("lead", "search_short", "search_speed", "detour", "person_margin"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"RuleParams.{name}={getattr(self, name)}: must be finite and ≥ 0.")


@dataclass
class FollowerView:
    """One observation batch taken apart (robot frame, float64): laser ranges (B, n) m, the
    person as known (B, 2) m, the previous command (B, 2) (m/s, rad/s), α (B,) rad, τ (B,) s
    since he was last seen (0: seen now, or an oracle), his velocity (B, 2) m/s (zeros where the
    observation holds none)."""

    scan: np.ndarray
    person: np.ndarray
    prev: np.ndarray
    alpha: np.ndarray
    tau: np.ndarray
    vel: np.ndarray


def _layout(fp) -> tuple[int, int | None, int | None]:
    """(width, column of the person's velocity or None, column of τ or None) of the continuous
    interface's observation under FollowParams ``fp``."""
    if fp.interface != "continuous" or fp.obs_mode != "attending":
        raise ValueError(f"rule-based followers read the continuous interface's attending observation, not "
                         f"interface={fp.interface!r}, obs_mode={fp.obs_mode!r}. Fix: FollowParams(interface="
                         "'continuous', obs_mode='attending').")
    width = 662 + UNION_EXTRA + (2 if fp.attend.obs_waypoint is not None else 0)
    vel = None
    if fp.attend.obs_person_velocity:
        vel, width = width, width + 2
    tau = None
    if fp.target_obs == "visible":
        tau, vel, width = width, width + 1, width + SIGHTING_EXTRA
    return width, vel, tau


def view(obs: np.ndarray, n_beams: int, layout: tuple[int, int | None, int | None]) -> FollowerView:
    width, vel, tau = layout
    o = np.asarray(obs, np.float64)
    if o.ndim != 2 or o.shape[1] != width:
        raise ValueError(f"rule-based follower: observations of shape {o.shape}; this env gives (B, {width}). "
                         "Fix: build the follower with the env's FollowParams.")
    n = n_beams
    b = o.shape[0]
    return FollowerView(scan=o[:, :n], person=o[:, n:n + 2], prev=o[:, n + 2:n + 4], alpha=o[:, n + 4],
                        tau=o[:, tau] if tau is not None else np.zeros(b),
                        vel=o[:, vel:vel + 2] if vel is not None else np.zeros((b, 2)))


def follow_goal(v: FollowerView, rp: RuleParams, spot_offset: float, horizon: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(goal (B, 2) m, the heading to hold there (B,) rad, searching (B,) bool), robot frame.

    In sight: the nearer side spot (or the "behind" spot) now — a follower leads it by his
    velocity — and his heading. Out of sight (τ > 0): Follow-Bench's search goal, the point the
    prediction reaches ``horizon`` s after the sighting; later than that (ours) that point moved
    on along his last seen heading at ``search_speed`` (or his last seen speed, if faster) — a
    person who walked out of view walks on — ``search_short`` m short of it on the line from the
    robot, and the bearing to it."""
    p, a = v.person, v.alpha
    left = np.stack([-np.sin(a), np.cos(a)], -1)  # his left, in the robot frame
    if rp.spot == "side":
        spots = np.stack([p + spot_offset * left, p - spot_offset * left], 1)
        k = np.argmin(np.linalg.norm(spots, axis=-1), axis=1)  # the nearer; ties: his left
        spot = spots[np.arange(len(k)), k]
    else:
        d = np.linalg.norm(p, axis=-1, keepdims=True)
        spot = p * (1.0 - np.minimum(rp.behind / np.maximum(d, 1e-9), 1.0))
    searching = v.tau > 0
    ahead = p + v.vel * np.maximum(horizon - np.minimum(v.tau, horizon), 0.0)[:, None]
    speed = np.maximum(np.linalg.norm(v.vel, axis=-1), rp.search_speed)
    ahead = ahead + np.stack([np.cos(a), np.sin(a)], -1) * (speed * np.maximum(v.tau - horizon, 0.0))[:, None]
    d_ahead = np.linalg.norm(ahead, axis=-1, keepdims=True)
    ahead = ahead * (1.0 - np.minimum(rp.search_short / np.maximum(d_ahead, 1e-9), 1.0))
    goal = np.where(searching[:, None], ahead, spot)
    heading = np.where(searching, np.arctan2(ahead[:, 1], ahead[:, 0]), a if rp.spot == "side" else
                       np.arctan2(p[:, 1], p[:, 0]))
    return goal, heading, searching


def to_action(cmd: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """(v, ω) (B, 2) → the continuous interface's normalised actions (B, 2) float32 in [−1, 1]
    (the inverse of ``envs.core.scale_action`` over ``bounds`` (v_min, v_max, ω_min, ω_max))."""
    lo, hi = bounds[[0, 2]], bounds[[1, 3]]
    return np.clip(2.0 * (cmd - lo) / (hi - lo) - 1.0, -1.0, 1.0).astype(np.float32)


def _points(v: FollowerView, angles: np.ndarray, range_max: float, stride: int) -> tuple[np.ndarray, np.ndarray]:
    """The scan's returns as points (B, m, 2) in the robot frame, the nearest of every ``stride``
    beams (at that beam's angle), and which are real (B, m) (a beam that hit nothing is not)."""
    n = v.scan.shape[1] // stride * stride
    r = v.scan[:, :n].reshape(len(v.scan), -1, stride)
    j = r.argmin(-1)
    rng = np.take_along_axis(r, j[..., None], -1)[..., 0]
    ang = angles[:n].reshape(-1, stride)[np.arange(n // stride)[None, :], j]
    pts = np.stack([rng * np.cos(ang), rng * np.sin(ang)], -1)
    return pts, rng < range_max - 1e-3


class _RuleFollower:
    """Shared set-up: the env's bounds, beam angles, observation layout and spot."""

    def __init__(self, params, rule: RuleParams | None = None, sim_params=None) -> None:
        from alongside import sim

        sp = sim_params or sim.SimParams()
        self.fp, self.rp = params, rule or RuleParams()
        self.bounds = params.bounds
        self.layout = _layout(params)
        self.n_beams = sp.laser.n_beams
        self.angles = sim.beam_angles(sp.laser)
        self.range_max = sp.laser.range_max
        body = self.rp.footprint
        # a disc footprint is a disc of its radius + the margin; a box is judged as itself
        self.box = body if body is not None and body.shape == "rectangle" else None
        # m: the disc of the disc tests (a box: the circle that holds it, which its own tests do not read)
        self.radius = self.rp.clearance if body is None else (body.radius if self.box is None else
                                                              body.circumscribed) + self.rp.margin
        self.body_reach = self.rp.clearance if body is None else body.circumscribed + self.rp.margin  # m

    def view(self, obs: np.ndarray) -> FollowerView:
        return view(obs, self.n_beams, self.layout)

    def points(self, v: FollowerView, stride: int) -> tuple[np.ndarray, np.ndarray]:
        """:func:`_points`, about the turning point (the laser ``laser_x`` m ahead of it)."""
        pts, real = _points(v, self.angles, self.range_max, stride)
        if self.rp.footprint is not None and self.rp.laser_x != 0.0:
            pts[..., 0] += self.rp.laser_x
        return pts, real

    def margins(self, v: FollowerView, pts: np.ndarray) -> np.ndarray | None:
        """(B, m) m: the margin a box keeps from each return, ``person_margin`` more near the person
        (None for the disc, whose test keeps its clearance)."""
        if self.box is None:
            return None
        near = np.linalg.norm(pts - v.person[:, None], axis=-1) < 0.5
        return self.rp.margin + self.rp.person_margin * near

    def free_length(self, cand: np.ndarray, pts: np.ndarray, real: np.ndarray, s_cap: float,
                    margin: np.ndarray | None = None) -> np.ndarray:
        """(B, K) m: the free arc length of each candidate (:func:`free_arc_length` of the disc; a
        box: ``swept_footprint.free_arc_time``, inf beyond ``s_cap`` m). Turning in place (v = 0)
        a box is free (inf) where it can stop its turn short of contact (as the arcs' braking
        test: ω²/(2·accel_w) + |ω|·period + 0.05 rad within the free turn), else blocked (0)."""
        if self.box is None:
            return free_arc_length(cand, pts, real, self.radius)
        rp = self.rp
        t = free_arc_time(cand, pts, real, self.box, rp.margin if margin is None else margin, s_cap)
        v, w = cand[..., 0], np.abs(cand[..., 1])
        free = np.isinf(t)
        t_fin = np.where(free, 0.0, t)
        turn_ok = free | (w * t_fin >= w**2 / (2.0 * rp.accel_w) + w * rp.period + 0.05)
        return np.where(v > 1e-9, np.where(free, np.inf, v * t_fin), np.where(turn_ok, np.inf, 0.0))

    def goal(self, v: FollowerView) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(goal (B, 2), heading there (B,), whether the goal moves with him (B,) bool): the goal
        of :func:`follow_goal`, or a detour toward it where its straight way is blocked
        (:func:`local_carrot`)."""
        goal, heading, searching = follow_goal(v, self.rp, self.fp.attend.spot_offset, self.fp.predict_horizon)
        pts, real = self.points(v, 3)
        carrot, detour = local_carrot(goal, pts, real, self.angles[::6], self.radius, self.rp.detour, self.box,
                                      self.margins(v, pts))
        heading = np.where(detour, np.arctan2(carrot[:, 1], carrot[:, 0]), heading)
        return carrot, heading, ~searching & ~detour

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """obs (B, d) → normalised actions (B, 2) float32 (``deterministic`` is ignored: always)."""
        return to_action(self.command(self.view(obs)), self.bounds)

    def command(self, v: FollowerView) -> np.ndarray:
        raise NotImplementedError


class DwaFollower(_RuleFollower):
    """The dynamic window: (v, ω) pairs reachable within ``window`` s (v ≥ 0: the laser sees
    only ahead), each held for ``horizon`` s along its arc; the admissible ones (the robot can stop
    within the arc's free length) are scored by the distance from the arc's end to the goal (where
    the goal will be then), the heading error there and the clearance; none admissible: turn in
    place toward the goal (a disc turning in place touches nothing; a box turns that way where
    the turn is free, else the other way, else it waits)."""

    def __init__(self, params, rule: RuleParams | None = None, sim_params=None, window: float = 0.3,
                 horizon: float = 1.5, n_v: int = 7, n_w: int = 11, stride: int = 3,
                 weights: tuple[float, float, float] = (1.0, 0.3, 0.3)) -> None:
        super().__init__(params, rule, sim_params)
        self.window, self.horizon, self.n_v, self.n_w, self.stride = window, horizon, n_v, n_w, stride
        self.weights = weights
        grid_v, grid_w = np.meshgrid(np.linspace(0.0, 1.0, n_v), np.linspace(0.0, 1.0, n_w), indexing="ij")
        self._unit = np.stack([grid_v.ravel(), grid_w.ravel()], -1)  # (K, 2) in [0, 1]²

    def candidates(self, prev: np.ndarray) -> np.ndarray:
        """(B, K, 2) the window's (v, ω) grid around the previous command, in the bounds (v ≥ 0)."""
        rp, b = self.rp, self.bounds
        lo = np.stack([np.maximum(np.maximum(b[0], 0.0), prev[:, 0] - rp.accel_v * self.window),
                       np.maximum(b[2], prev[:, 1] - rp.accel_w * self.window)], -1)
        hi = np.stack([np.minimum(b[1], np.maximum(prev[:, 0], 0.0) + rp.accel_v * self.window),
                       np.minimum(b[3], prev[:, 1] + rp.accel_w * self.window)], -1)
        hi = np.maximum(hi, lo)
        return lo[:, None] + self._unit[None] * (hi - lo)[:, None]

    def command(self, v: FollowerView) -> np.ndarray:
        rp = self.rp
        goal, heading, moves = self.goal(v)
        cand = self.candidates(v.prev)
        pts, real = self.points(v, self.stride)
        v_max = self.fp.v_max
        # m: the longest free length the scores read (the arc, the clearance term, the braking test)
        s_cap = max(v_max * self.horizon, 2.0, v_max**2 / (2.0 * rp.accel_v) + v_max * rp.period + 0.05) + 0.05
        reach = v_max * self.horizon + self.body_reach if self.box is None else s_cap + self.body_reach
        real &= np.linalg.norm(pts, axis=-1) < reach + 0.5
        margin = self.margins(v, pts)
        s_free = self.free_length(cand, pts, real, s_cap, margin)  # (B, K) m
        vv, ww = cand[..., 0], cand[..., 1]
        ok = vv**2 <= 2.0 * rp.accel_v * np.maximum(s_free - vv * rp.period - 0.05, 0.0)
        ok |= vv <= 1e-9
        if self.box is not None:
            ok &= s_free > 0.0  # a box's turn in place can be blocked
        t = np.minimum(self.horizon, s_free / np.maximum(vv, 1e-9))  # the arc is driven until its end or contact
        end, theta = arc_end(vv, ww, t)
        # where the goal is when the arc ends: a walking person's spot has moved on by then
        target = goal[:, None] + np.where(moves[:, None, None], v.vel[:, None] * t[..., None], 0.0)
        d_goal = np.linalg.norm(target - end, axis=-1)
        face = np.arctan2(target[..., 1] - end[..., 1], target[..., 0] - end[..., 0])
        near = np.clip(d_goal / 1.0, 0.0, 1.0)
        err = near * np.abs(wrap_angle(theta - face)) + (1.0 - near) * np.abs(wrap_angle(theta - heading[:, None]))
        w_goal, w_head, w_clear = self.weights
        cost = w_goal * d_goal + w_head * err - w_clear * np.minimum(s_free, 2.0) / 2.0
        cost = np.where(ok, cost, np.inf)
        k = np.argmin(cost, axis=1)  # first index on a tie: deterministic
        best = cand[np.arange(len(k)), k]
        stuck = ~np.isfinite(cost).any(-1)
        bearing = np.arctan2(goal[:, 1], goal[:, 0])
        turn = np.where(bearing >= 0, self.bounds[3], self.bounds[2])
        if self.box is not None:  # a box turns toward the goal where it can, else the other way, else it waits
            other = self.bounds[2] + self.bounds[3] - turn
            spins = np.stack([np.zeros((len(turn), 2)), np.stack([turn, other], -1)], -1)  # (B, 2, 2)
            free = self.free_length(spins, pts, real, s_cap, margin) > 0.0
            turn = np.where(free[:, 0], turn, np.where(free[:, 1], other, 0.0))
        return np.where(stuck[:, None], np.stack([np.zeros_like(turn), turn], -1), best)


def local_carrot(goal: np.ndarray, pts: np.ndarray, real: np.ndarray, angles: np.ndarray, clearance: float,
                 need: float, box: Footprint | None = None, margin=0.0) -> tuple[np.ndarray, np.ndarray]:
    """(carrot (B, 2) m, detour (B,) bool), robot frame: the goal itself where the robot's disc
    (radius ``clearance``; a ``box`` footprint: the box turned toward it, ``margin`` m clear (one
    number or one per return),
    ``swept_footprint.free_ray_box``) can drive straight toward it ``need`` m (or all the way) without
    touching a return; else the point up to ``need`` m along the free direction among
    ``angles`` (the laser's view) nearest the goal's bearing — a gap to pass the obstacle by;
    none free: the goal (the follower turns toward it). ``pts``, ``real``: as for
    :func:`free_arc_length`."""
    d_goal = np.linalg.norm(goal, axis=-1)
    bearing = np.arctan2(goal[:, 1], goal[:, 0])
    dirs = np.concatenate([bearing[:, None], np.broadcast_to(angles, (len(goal), len(angles)))], 1)  # (B, 1 + A)
    if box is None:
        free = np.empty(dirs.shape)
        _free_ray_kernel(np.ascontiguousarray(dirs), np.ascontiguousarray(pts, np.float64),
                         np.ascontiguousarray(real, np.bool_), float(clearance), free)
    else:
        free = free_ray_box(dirs, pts, real, box, margin)
    want = np.minimum(d_goal, need)
    direct = free[:, 0] >= want
    ok = free[:, 1:] >= want[:, None]
    off = np.where(ok, np.abs(wrap_angle(dirs[:, 1:] - bearing[:, None])), np.inf)
    j = np.argmin(off, axis=1)  # first on a tie: deterministic
    some = np.isfinite(off[np.arange(len(j)), j])
    a = dirs[np.arange(len(j)), 1 + j]
    reach = np.minimum(want, free[np.arange(len(j)), 1 + j])
    carrot = np.stack([np.cos(a), np.sin(a)], -1) * reach[:, None]
    detour = ~direct & some
    return np.where(detour[:, None], carrot, goal), detour


@njit(**KW)
def _free_ray_kernel(dirs, pts, real, R, out):
    """out[b, k]: how far a disc of radius R at the origin moves straight along the angle
    dirs[b, k] before it touches one of the real points (inf: never)."""
    for b in range(dirs.shape[0]):
        for k in range(dirs.shape[1]):
            c, s = math.cos(dirs[b, k]), math.sin(dirs[b, k])
            best = np.inf
            for j in range(pts.shape[1]):
                if not real[b, j]:
                    continue
                along = c * pts[b, j, 0] + s * pts[b, j, 1]
                across = -s * pts[b, j, 0] + c * pts[b, j, 1]
                if along <= 0.0 or abs(across) >= R:
                    continue
                t = along - math.sqrt(R * R - across * across)
                if t < best:
                    best = max(t, 0.0)
            out[b, k] = best


def arc_end(v: np.ndarray, w: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(position (..., 2) m, heading (...) rad) after driving (v, ω) for t s from the origin
    facing +x (exact unicycle arcs)."""
    th = w * t
    small = np.abs(w) < 1e-6
    ws = np.where(small, 1.0, w)
    x = np.where(small, v * t, v * np.sin(th) / ws)
    y = np.where(small, 0.0, v * (1.0 - np.cos(th)) / ws)
    return np.stack([x, y], -1), th


def free_arc_length(cand: np.ndarray, pts: np.ndarray, real: np.ndarray, clearance: float) -> np.ndarray:
    """(B, K) m: :func:`free_arc_length_reference`, compiled (the same numbers, a loop that skips
    the points an arc cannot touch)."""
    out = np.empty(cand.shape[:2])
    _free_arc_kernel(np.ascontiguousarray(cand, np.float64), np.ascontiguousarray(pts, np.float64),
                     np.ascontiguousarray(real, np.bool_), float(clearance), out)
    return out


@njit(**KW)
def _free_arc_kernel(cand, pts, real, R, out):
    two_pi = 2.0 * math.pi
    for b in range(cand.shape[0]):
        for k in range(cand.shape[1]):
            v, w = cand[b, k, 0], cand[b, k, 1]
            best = np.inf
            if v > 1e-9:
                kappa = w / v
                for j in range(pts.shape[1]):
                    if not real[b, j]:
                        continue
                    qx, qy = pts[b, j, 0], pts[b, j, 1]
                    if qx * qx + qy * qy < R * R:
                        if qx > 0.0:
                            best = 0.0
                            break
                        continue
                    if abs(kappa) < 0.02:
                        across = R * R - qy * qy
                        if across >= 0.0 and qx > 0.0:
                            s = qx - math.sqrt(across)
                            if 0.0 <= s < best:
                                best = s
                        continue
                    cy = 1.0 / kappa
                    rho = abs(cy)
                    dy = qy - cy
                    d = math.sqrt(qx * qx + dy * dy)
                    if abs(d - rho) > R:
                        continue
                    cos_d = min(max((d * d + rho * rho - R * R) / max(2.0 * d * rho, 1e-12), -1.0), 1.0)
                    delta = math.acos(cos_d)
                    psi = math.atan2(dy, qx)
                    if kappa > 0.0:
                        turn = (psi - delta + 0.5 * math.pi) % two_pi
                    else:
                        turn = (0.5 * math.pi - psi - delta) % two_pi
                    s = turn * rho
                    if s < best:
                        best = s
            out[b, k] = best


def free_arc_length_reference(cand: np.ndarray, pts: np.ndarray, real: np.ndarray, clearance: float) -> np.ndarray:
    """(B, K) m: how far the robot, a disc of radius ``clearance`` at the origin facing +x, can
    drive along each candidate's arc (cand (B, K, 2): v ≥ 0, ω) before the disc touches one of
    the points (B, m, 2) that are ``real`` (B, m); inf where it never does (v = 0: turning in place).

    Exact for a disc: on the circle of radius ρ = v/|ω| round C = (0, v/ω) the disc touches point
    q where the centre is R from it, at the angles ψ ± δ about C (ψ: q's angle about C,
    cos δ = (D² + ρ² − R²) / (2Dρ), D = |q − C|); the first one along the motion gives the length.
    A point already inside the disc blocks only motion toward it."""
    R = clearance
    v, w = cand[..., 0][..., None], cand[..., 1][..., None]  # (B, K, 1)
    qx, qy = pts[:, None, :, 0], pts[:, None, :, 1]  # (B, 1, m)
    kappa = w / np.maximum(v, 1e-9)
    straight = np.abs(kappa) < 0.02
    # straight ahead
    across = R**2 - qy**2
    s_line = np.where((across >= 0) & (qx > 0), qx - np.sqrt(np.maximum(across, 0.0)), np.inf)
    s_line = np.where(s_line < 0, np.inf, s_line)
    # on the arc
    k_safe = np.where(straight, 1.0, kappa)
    rho, cy = 1.0 / np.abs(k_safe), 1.0 / k_safe
    dx, dy = qx, qy - cy
    D = np.hypot(dx, dy)
    cos_d = (D**2 + rho**2 - R**2) / np.maximum(2.0 * D * rho, 1e-12)
    touches = cos_d <= 1.0
    delta = np.arccos(np.clip(cos_d, -1.0, 1.0))
    psi = np.arctan2(dy, dx)
    phi0 = np.where(k_safe > 0, -np.pi / 2, np.pi / 2)
    turn = np.where(k_safe > 0, np.mod(psi - delta - phi0, 2 * np.pi), np.mod(phi0 - psi - delta, 2 * np.pi))
    s_arc = np.where(touches, turn * rho, np.inf)
    s = np.where(straight, s_line, s_arc)
    inside = qx**2 + qy**2 < R**2
    s = np.where(inside, np.where(qx > 0, 0.0, np.inf), s)  # already within R: only moving toward it is blocked
    s = np.where(real[:, None, :], s, np.inf).min(-1)
    return np.where(cand[..., 0] <= 1e-9, np.inf, s)


class SfmFollower(_RuleFollower):
    """Social force on a holonomic velocity u (robot frame), read off the previous command:
    u ← u + period·(gain·(u_goal − u) + Σ_sectors a·exp((clearance − d)/b)·n̂), u_goal the goal
    direction at up to v_max, slowing within ``slow`` m and carrying his velocity; then, as
    Follow-Bench's omni-to-diff, ω = clip(Δθ / ``turn_time``) toward u and v = |u| cos Δθ ≥ 0;
    within ``arrive`` m of the spot it turns to the person's heading and closes the distance
    along its own; v capped so that the robot can brake before the nearest return on its arc."""

    def __init__(self, params, rule: RuleParams | None = None, sim_params=None, gain: float = 1.3,
                 a_wall: float = 1.0, b_wall: float = 0.15, anisotropy: float = 0.25, sectors: int = 30,
                 reach: float = 2.5, slow: float = 1.0, arrive: float = 0.25, turn_time: float = 0.4) -> None:
        super().__init__(params, rule, sim_params)
        self.gain, self.a_wall, self.b_wall, self.sectors, self.reach = gain, a_wall, b_wall, sectors, reach
        self.anisotropy = anisotropy
        self.slow, self.arrive, self.turn_time = slow, arrive, turn_time

    def command(self, v: FollowerView) -> np.ndarray:
        rp, fp = self.rp, self.fp
        goal, heading, moves = self.goal(v)
        goal = goal + np.where(moves[:, None], v.vel * rp.lead, 0.0)
        d_goal = np.linalg.norm(goal, axis=-1, keepdims=True)
        u_goal = goal / np.maximum(d_goal, 1e-9) * fp.v_max * np.minimum(d_goal / self.slow, 1.0) + \
            np.where(moves[:, None], v.vel, 0.0)
        n_u = np.linalg.norm(u_goal, axis=-1, keepdims=True)
        u_goal *= np.minimum(1.0, fp.v_max / np.maximum(n_u, 1e-9))
        pts, real = self.points(v, max(1, self.n_beams // self.sectors))
        d = np.linalg.norm(pts, axis=-1)
        if rp.footprint is None:
            mag = np.where(real & (d < self.reach), self.a_wall * np.exp((rp.clearance - d) / self.b_wall), 0.0)
            away = pts / np.maximum(d, 1e-9)[..., None]
        else:  # the return's clearance to the body itself, pushing away from the body's nearest point
            gap = rp.footprint.distance(pts)
            mag = np.where(real & (d < self.reach), self.a_wall * np.exp((rp.margin - gap) / self.b_wall), 0.0)
            away = _away_from(rp.footprint, pts, d)
        # Helbing & Johansson's anisotropy: what lies off the way it wants to go pushes less
        e_goal = u_goal / np.maximum(np.linalg.norm(u_goal, axis=-1, keepdims=True), 1e-9)
        cos_phi = (pts * e_goal[:, None]).sum(-1) / np.maximum(d, 1e-9)
        mag *= self.anisotropy + (1.0 - self.anisotropy) * (1.0 + cos_phi) / 2.0
        force = -mag[..., None] * away if rp.footprint is not None else \
            -(mag / np.maximum(d, 1e-9))[..., None] * pts  # away from each sector's nearest return
        u_prev = np.stack([np.maximum(v.prev[:, 0], 0.0), np.zeros(len(d))], -1)
        u = u_prev + rp.period * (self.gain * (u_goal - u_prev) + force.sum(1))
        dtheta = np.arctan2(u[:, 1], u[:, 0])
        # pushed backwards (the force outweighs the goal): turn toward the goal, not to and fro
        back = np.abs(dtheta) > 0.75 * np.pi
        dtheta = np.where(back, np.arctan2(goal[:, 1], goal[:, 0]), dtheta)
        speed = np.where(back, 0.0, np.linalg.norm(u, axis=-1))
        lin = np.maximum(speed * np.cos(dtheta), 0.0)
        # within ``arrive`` of the spot: face his way, and close the distance along it, walking with him
        near = d_goal[:, 0] < self.arrive
        dtheta = np.where(near, wrap_angle(heading), dtheta)
        lin = np.where(near, np.maximum(goal[:, 0] / self.slow + np.where(moves, v.vel[:, 0], 0.0), 0.0), lin)
        w = np.clip(dtheta / self.turn_time, fp.w_min, fp.w_max)
        fine, fine_real = self.points(v, 3)
        arc = np.stack([np.maximum(lin, 0.05), w], -1)[:, None]  # the arc it is about to drive
        s_cap = fp.v_max**2 / (2.0 * rp.accel_v) + 0.1
        margin = self.margins(v, fine)
        ahead = self.free_length(arc, fine, fine_real, s_cap, margin)[:, 0]
        lin = np.minimum(lin, np.sqrt(2.0 * rp.accel_v * np.maximum(ahead - 0.05, 0.0)))
        if self.box is not None:  # a box's turn sweeps its corners: the capped command's own arc must be
            # clear to brake in, else it drives straight (capped the same way)
            s_cmd = self.free_length(np.stack([lin, w], -1)[:, None], fine, fine_real, s_cap, margin)[:, 0]
            bad = (s_cmd <= 0.0) | (lin**2 > 2.0 * rp.accel_v * np.maximum(s_cmd - 0.05, 0.0))
            line = np.stack([np.maximum(lin, 0.05), np.zeros_like(w)], -1)[:, None]
            straight = self.free_length(line, fine, fine_real, s_cap, margin)[:, 0]
            lin = np.where(bad, np.minimum(lin, np.sqrt(2.0 * rp.accel_v * np.maximum(straight - 0.05, 0.0))), lin)
            w = np.where(bad, 0.0, w)
        return np.stack([np.minimum(lin, fp.v_max), w], -1)


def _away_from(footprint: Footprint, pts: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(B, m, 2) unit vectors from the footprint's nearest point to each return (from the
    turning point where the return is inside the footprint)."""
    if footprint.shape == "disc":
        return pts / np.maximum(d, 1e-9)[..., None]
    near = np.stack([np.clip(pts[..., 0], -footprint.rear, footprint.front),
                     np.clip(pts[..., 1], -0.5 * footprint.width, 0.5 * footprint.width)], -1)
    off = pts - near
    n_off = np.linalg.norm(off, axis=-1)
    return np.where((n_off > 1e-9)[..., None], off / np.maximum(n_off, 1e-9)[..., None],
                    pts / np.maximum(d, 1e-9)[..., None])
