"""Follow-Bench's metrics (Ye et al. 2025, ``ir-sim/irsim/env/env_eval.py``), for every
following episode, and a side-following counterpart of its TinT (docs/following.md, "Field
metrics").

Follow-Bench records one line per 0.1 s step and scores an episode of at most N = 2·m steps
(m: the scene's budget) as:

- SR: no collision, and never more than ⌊N/4⌋ steps in a row with the target not visible;
- TVR: steps with the target visible ÷ N (the maximum, not the episode's length);
- TinT: time with the robot–target gap in (0.45, 1.2) m ÷ N·0.1 s, the gap being the centre
  distance less both radii;
- TinP: time with the nearest non-target person's gap below 0.45 m ÷ N·0.1 s (that gap also
  subtracts the *target's* radius, Follow-Bench's own choice, kept);
- jerk: the mean over the recorded steps of ‖Δ²v‖ / dt², v the robot's world-frame velocity,
  the second difference taken with the first two samples prepended (so its first two terms are
  2‖v₀ − v₁‖/dt² each, Follow-Bench's numbers include them).

Here steps last 0.1 s or longer (the stc step), so the times are each step's simulated duration
and the shares of time are scaled by the share of the budget the episode ran:
TinT = (time in the zone ÷ the episode's time) × (steps ÷ N) — with 0.1 s steps exactly
Follow-Bench's — and the jerk's second difference divides each velocity change by its own step
(equal to Follow-Bench's on equal steps). :func:`reference_metrics` is Follow-Bench's
computation written out for one episode of equal steps; the tests hold the two equal.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FIELD_KEYS", "FieldMetrics", "bench_circle", "lost_limit", "record_step", "episode_result",
           "reference_metrics"]

# info["episode"] keys of the field metrics (docs/following.md)
FIELD_KEYS = ("sr", "tvr", "tint", "tint_side", "tinp", "tinp_spot", "jerk", "max_lost_steps", "max_lost_s")


def bench_circle(footprint, robot_radius: float) -> tuple[float, float]:
    """(centre m ahead of the turning point, radius m): the robot's circle in TinT's and TinP's
    gaps, as Follow-Bench draws its robot: a circle about its state point. The thesis' disc
    (``footprint`` None): the circle of ``robot_radius`` about the turning point; a rectangle: the
    circle about its centre that holds it (0.445 m about a point 0.25 m ahead of the turning
    point for ``fast``, Follow-Bench's own robot); a disc: itself."""
    if footprint is None:
        return 0.0, float(robot_radius)
    if footprint.shape == "disc":
        return 0.0, float(footprint.radius)
    return 0.5 * (footprint.front - footprint.rear), float(np.hypot(0.5 * footprint.length, 0.5 * footprint.width))


def lost_limit(max_steps: int) -> int:
    """Steps in a row the target may be out of sight before an episode fails SR: ⌊N/4⌋
    (Follow-Bench: ``max_search_steps = int(0.5·m)`` of ``max_steps = 2·m``)."""
    return int(max_steps) // 4


def record_step(task, dt: np.ndarray, visible: np.ndarray, d_tgt: np.ndarray, d_spots: np.ndarray,
                spots: np.ndarray) -> None:
    """One step of a following task's (``integration.following.FollowingTask``) Follow-Bench metrics
    into ``task.field``: centre distances less the robot's and the *target's* radius, to him and
    the nearest other from its circle (``bench_circle``), to another from his side spot nearer
    the robot (``tinp_spot``'s reference)."""
    fp, r = task.follow, task.state.robot
    heading = np.stack([np.cos(r.pose[:, 2]), np.sin(r.pose[:, 2])], -1)
    ahead, radius = task._bench
    radii = radius + task.state.humans.radius[:, 0]
    if ahead == 0.0:
        gap, other = d_tgt - radii, task.nearest_other() - radii
    else:
        centre = r.pose[:, :2] + ahead * heading
        gap = np.hypot(*(task.person_pose[:, :2] - centre).T) - radii
        other = task.nearest_other(centre) - radii
    spot = spots[np.arange(task.batch), np.argmin(d_spots, -1)]
    task.field.record(dt > 0, dt, visible, (gap > fp.gap_range[0]) & (gap < fp.gap_range[1]),
                      d_spots.min(-1) < fp.hold_radius, other < fp.other_close, r.vel[:, :1] * heading,
                      task.nearest_other(spot) - radii < fp.other_close)


def episode_result(task, crash: np.ndarray) -> dict[str, np.ndarray]:
    """Follow-Bench's metrics of every world of a following task (``FieldMetrics.result``) over
    its own step limit N (``task.max_steps``), SR's lost rule at its own ``task.lost_steps``."""
    out: dict[str, np.ndarray] = {}
    for n in np.unique(task.max_steps):
        res, mine = task.field.result(task.time, int(n), crash), task.max_steps == n
        out = {k: np.where(mine, v, out[k]) if out else v for k, v in res.items()}
    out["sr"] = ~np.asarray(crash, bool) & (task.field.max_lost <= task.lost_steps)
    return out


class FieldMetrics:
    """Running sums of B worlds' episodes; :meth:`record` after every step, :meth:`result` at
    an episode's end."""

    def __init__(self, batch: int) -> None:
        b = batch
        self.n = np.zeros(b, np.int64)  # steps recorded
        self.n_visible = np.zeros(b, np.int64)
        self.lost = np.zeros(b, np.int64)  # steps in a row out of sight, now
        self.max_lost = np.zeros(b, np.int64)
        self.lost_s = np.zeros(b)
        self.max_lost_s = np.zeros(b)
        self.t_zone = np.zeros(b)  # s, gap to the target in the zone
        self.t_side = np.zeros(b)  # s, beside him at a spot
        self.t_other = np.zeros(b)  # s, another person within other_close
        self.t_spot = np.zeros(b)  # s, another person within other_close of the side spot (TinP's reference)
        self.jerk_sum = np.zeros(b)
        self.v_last = np.zeros((b, 2))  # m/s, the last recorded world velocity
        self.a_last = np.zeros((b, 2))  # m/s², the last velocity change ÷ its step

    def reset(self, worlds: np.ndarray) -> None:
        for a in vars(self).values():
            a[worlds] = 0

    def record(self, stepped: np.ndarray, dt: np.ndarray, visible: np.ndarray, in_zone: np.ndarray,
               beside: np.ndarray, other_close: np.ndarray, v_xy: np.ndarray,
               spot_close: np.ndarray | None = None) -> None:
        """One step of the worlds that ``stepped`` (B,): its duration ``dt`` (B,) s, whether the
        target was visible, the gap to him in the zone, the robot beside him at a spot, another
        person within other_close (B,) bool each, and the robot's world velocity ``v_xy`` (B, 2);
        ``spot_close`` (B,) bool: another person within other_close of the robot's circle were it
        at his side spot (none: never)."""
        s = np.asarray(stepped, bool)
        k = self.n
        dt_safe = np.where(s, np.maximum(dt, 1e-9), 1.0)
        self.n_visible += s & visible
        self.lost = np.where(s, np.where(visible, 0, self.lost + 1), self.lost)
        self.max_lost = np.maximum(self.max_lost, self.lost)
        self.lost_s = np.where(s, np.where(visible, 0.0, self.lost_s + dt), self.lost_s)
        self.max_lost_s = np.maximum(self.max_lost_s, self.lost_s)
        self.t_zone += np.where(s & in_zone, dt, 0.0)
        self.t_side += np.where(s & beside, dt, 0.0)
        self.t_other += np.where(s & other_close, dt, 0.0)
        if spot_close is not None:
            self.t_spot += np.where(s & spot_close, dt, 0.0)
        a = (v_xy - self.v_last) / dt_safe[:, None]
        # Follow-Bench's prepend: the second step adds two terms of 2‖v₀ − v₁‖/dt² each
        first = 2.0 * 2.0 * np.hypot(*(v_xy - self.v_last).T) / dt_safe**2
        later = np.hypot(*(a - self.a_last).T) / dt_safe
        self.jerk_sum += np.where(s & (k == 1), first, 0.0) + np.where(s & (k >= 2), later, 0.0)
        self.a_last = np.where(s[:, None], a, self.a_last)
        self.v_last = np.where(s[:, None], v_xy, self.v_last)
        self.n = k + s

    def result(self, time: np.ndarray, max_steps: int, crash: np.ndarray) -> dict[str, np.ndarray]:
        """The metrics of every world's episode so far (episodes that end now: the final ones);
        ``time`` (B,) s elapsed, ``crash`` (B,) bool: it ended in a collision of any kind."""
        budget = self.n / float(max_steps)  # share of the budget run
        per_s = budget / np.maximum(time, 1e-9)
        return {
            "sr": ~np.asarray(crash, bool) & (self.max_lost <= lost_limit(max_steps)),
            "tvr": self.n_visible / float(max_steps),
            "tint": self.t_zone * per_s,
            "tint_side": self.t_side * per_s,
            "tinp": self.t_other * per_s,
            "tinp_spot": self.t_spot * per_s,
            "jerk": np.where(self.n >= 2, self.jerk_sum / np.maximum(self.n, 1), 0.0),
            "max_lost_steps": self.max_lost.astype(np.float64),
            "max_lost_s": self.max_lost_s.copy(),
        }


def reference_metrics(robot_xy: np.ndarray, robot_v_xy: np.ndarray, target_xy: np.ndarray, others_xy: np.ndarray,
                      visible: np.ndarray, collided: bool, max_steps: int, r_robot: float, r_target: float,
                      step_time: float = 0.1, zone: tuple[float, float] = (0.45, 1.2)) -> dict[str, float]:
    """Follow-Bench's ``EnvEval.eval`` for one episode of equal steps, written out plainly:
    per recorded step (T,) the robot's position and world velocity (T, 2), the target's (T, 2),
    the other people's (T, H, 2; H may be 0) and whether the target was visible (T,) bool."""
    limit = lost_limit(max_steps)
    lost, search_ok, t_zone, t_other = 0, True, 0.0, 0.0
    for k in range(len(visible)):
        lost = 0 if visible[k] else lost + 1
        search_ok &= lost <= limit
        gap = np.linalg.norm(robot_xy[k] - target_xy[k]) - (r_robot + r_target)
        t_zone += step_time if zone[0] < gap < zone[1] else 0.0
        d_h = np.linalg.norm(others_xy[k] - robot_xy[k], axis=-1).min() if others_xy.shape[1] else 100.0
        t_other += step_time if d_h - (r_robot + r_target) < zone[0] else 0.0
    v = np.asarray(robot_v_xy, np.float64)
    jerk = np.linalg.norm(np.diff(v, n=2, axis=0, prepend=v[:2]) / step_time**2, axis=1)
    return {"sr": float(search_ok and not collided), "tvr": float(np.sum(visible)) / max_steps,
            "tint": t_zone / (max_steps * step_time), "tinp": t_other / (max_steps * step_time),
            "jerk": float(jerk.mean())}
