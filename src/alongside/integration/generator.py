"""The action generator of the policy integration (thesis §5.2.2.2, Fig. 5.2–5.3).

The person-following state (Eq. 5.6) is the union of the sub-tasks' states. The generator turns
it into each frozen sub-policy's own state (σ_nav, σ_att), runs the three sub-policies batched
over all worlds (one forward pass per policy per step), scales each output from [−1, 1] into
that policy's own velocity range, and hands back the action of the policy the meta-agent chose,
smoothed with the previous executed action when the rule of Fig. 5.3 says so:

    a_adj = K1 a_t + K2 a_{t−1},   K1 = diag(0.3, 0.1), K2 = diag(0.7, 0.9)   (Eq. 5.10–5.11)

Smoothing rule (``variant``): ``"proposed"`` (Fig. 5.3) when an attending policy is chosen
(idx 0 left, 2 right) or the person is nearer than ξ = 2 m; ``"full"`` always; ``"half"`` only
when an attending policy is chosen (the thesis' two baselines of Table 5.2).

Layout of the union state, the attending observation's (so σ_att is the identity):
``[662 laser ranges (m), person x, y in the robot frame (m), previous v (m/s), ω (rad/s), α (rad)]``.
σ_nav: the 10 sector means of the laser clipped at 2 m (Eq. 3.2–3.3), the person as the goal
(x, y), the previous (v, ω): the navigation observation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from alongside.envs.core import scale_action
from alongside.envs.navigation import SectorView

__all__ = ["LEFT", "NAV", "RIGHT", "POLICY_NAMES", "SMOOTHING_VARIANTS", "UNION_EXTRA", "Policy", "SubPolicies",
           "GeneratorParams", "ActionGenerator", "clip_person", "sigma_nav", "sigma_att", "smoothing_mask", "adjust_action",
           "executed_choice", "admissible", "robot_side", "half_is_proposed", "side_widening", "widened_person",
           "WIDEN_FROM"]

LEFT, NAV, RIGHT = 0, 1, 2  # the meta-agent's actions (thesis Fig. 5.6: policy 0, 1, 2)
POLICY_NAMES = ("left", "nav", "right")
SMOOTHING_VARIANTS = ("proposed", "full", "half")
UNION_EXTRA = 5  # after the beams: person x, y, previous v, ω, α


class Policy(Protocol):
    def act(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray: ...


@dataclass
class SubPolicies:
    """The three frozen sub-policies and the velocity range each was trained in.

    ``left`` and ``right`` read the attending observation (667 values), ``nav`` the navigation
    one (``nav_view.n`` sectors + 4 values). Each ``act(obs (B, d), deterministic=True)`` returns
    normalised actions (B, 2) in [−1, 1]; ``*_bounds`` are (v_min, v_max, ω_min, ω_max) in m/s
    and rad/s, the range its −1…1 was mapped to in training.
    """

    left: Policy
    nav: Policy
    right: Policy
    nav_bounds: np.ndarray
    att_bounds: np.ndarray
    nav_view: SectorView = SectorView()  # the laser sectors of the navigation observation (thesis: Eq. 3.2–3.3)
    # m: σ_nav shows the person at most this far (same direction): navigation policies were trained
    # on goals a few metres off, and a person 20 m down a corridor is outside what they saw
    nav_goal_clip: float | None = 8.0
    sources: dict[str, str] = field(default_factory=dict)  # where each policy came from (reports)
    # what the attending policies read after the union state's 667 values, as they were trained
    # (AttendParams.obs_waypoint, obs_person_velocity): the planner's waypoint toward their own
    # spot this far (m) on, then the person's velocity; the task hands these in (``extras``)
    att_waypoint: float | None = None
    att_person_velocity: bool = False
    # m: the navigation policy also reads where a planner's path to the person leads this far on
    # (NavParams.obs_waypoint; None: not), handed in by the task as ``extras["nav"]``
    nav_waypoint: float | None = None

    @property
    def att_extras(self) -> bool:
        """Whether the attending policies read more than the union state."""
        return self.att_waypoint is not None or self.att_person_velocity

    @property
    def extras(self) -> bool:
        """Whether any sub-policy reads more than the union state (the task hands it in)."""
        return self.att_extras or self.nav_waypoint is not None

    def __post_init__(self) -> None:
        for name in ("nav_bounds", "att_bounds"):
            b = np.asarray(getattr(self, name), np.float64)
            if b.shape != (4,) or not np.all(np.isfinite(b)) or not (b[0] < b[1] and b[2] < b[3]):
                raise ValueError(f"SubPolicies.{name}={b.tolist()}: need finite (v_min, v_max, ω_min, ω_max) with "
                                 "v_min < v_max and ω_min < ω_max. Fix: e.g. (0, 0.75, -1.2, 1.2).")
            setattr(self, name, b)


@dataclass(frozen=True)
class GeneratorParams:
    """The action adjustment of Fig. 5.3 (Eq. 5.10–5.11)."""

    variant: str = "proposed"  # "proposed" | "full" | "half" (Table 5.2)
    k1: tuple[float, float] = (0.3, 0.1)  # diag(K1): weight of the chosen action (v, ω)
    k2: tuple[float, float] = (0.7, 0.9)  # diag(K2): weight of the previous executed action (v, ω)
    xi: float = 2.0  # m, ξ: smooth whenever the person is nearer than this ("proposed")
    # The sub-policies' domains (their initiation sets, Sutton et al. 1999); None: any policy
    # anywhere (the thesis). attend_within (m): an attending policy applies only this near the
    # person — they learned from starts a few metres behind him, and chosen 20 m away in a
    # corridor they drive into the walls. nav_beyond (m): navigation applies only this far — its
    # goal is the person's centre, and run beside him it drives past his shoulder. A choice
    # outside its domain is not run (:func:`executed_choice`); a masked meta-agent never makes one
    # (:func:`admissible`).
    attend_within: float | None = None
    nav_beyond: float | None = None
    # own_side_within (m): this near the person only the attending policy of the side the robot
    # is on applies (:func:`robot_side`). Straight behind him the two sides' values are nearly
    # equal, a greedy choice flips between them from step to step, and the smoothing averages
    # their opposite turns to standing still; the robot's own side cannot flip that way (each
    # side's policy takes it further onto its side). None: either side anywhere.
    own_side_within: float | None = None
    # side_widen (m): beside a walking person the attending policies are shown him further out —
    # by his speed less WIDEN_FROM (1 m per m/s), at most side_widen — so each holds its spot that
    # much wider (:func:`widened_person`; a base 1.0 m beside a person at 1.3 m/s is met by his
    # turn toward it before it can stop). It needs attending policies that read his velocity.
    # None: the thesis' spots.
    side_widen: float | None = None

    def __post_init__(self) -> None:
        if self.variant not in SMOOTHING_VARIANTS:
            raise ValueError(f"GeneratorParams.variant={self.variant!r}: unknown. Fix: use one of "
                             f"{list(SMOOTHING_VARIANTS)}.")
        for name in ("k1", "k2"):
            k = getattr(self, name)
            if len(k) != 2 or not all(np.isfinite(x) and 0.0 <= x <= 1.0 for x in k):
                raise ValueError(f"GeneratorParams.{name}={k}: need two weights in [0, 1]. "
                                 "Fix: use the thesis' k1=(0.3, 0.1), k2=(0.7, 0.9).")
        if not (np.isfinite(self.xi) and self.xi > 0):
            raise ValueError(f"GeneratorParams.xi={self.xi}: must be a distance > 0 m. Fix: use 2.0.")
        if self.attend_within is not None and not (np.isfinite(self.attend_within) and self.attend_within > 0):
            raise ValueError(f"GeneratorParams.attend_within={self.attend_within}: must be a distance > 0 m or None. "
                             "Fix: use e.g. 4.0, or None (any policy anywhere).")
        if self.nav_beyond is not None and not (np.isfinite(self.nav_beyond) and self.nav_beyond > 0):
            raise ValueError(f"GeneratorParams.nav_beyond={self.nav_beyond}: must be a distance > 0 m or None. "
                             "Fix: use e.g. 2.0, or None (any policy anywhere).")
        if self.own_side_within is not None and not (np.isfinite(self.own_side_within) and self.own_side_within > 0):
            raise ValueError(f"GeneratorParams.own_side_within={self.own_side_within}: must be a distance > 0 m or "
                             "None. Fix: use e.g. 2.0 (ξ), or None (either side anywhere).")
        if self.side_widen is not None and not (np.isfinite(self.side_widen) and self.side_widen > 0):
            raise ValueError(f"GeneratorParams.side_widen={self.side_widen}: must be a distance > 0 m or None. "
                             "Fix: use e.g. 0.8, or None (the thesis' spots).")
        if None not in (self.attend_within, self.nav_beyond) and self.nav_beyond > self.attend_within:
            raise ValueError(f"GeneratorParams: nav_beyond={self.nav_beyond} > attend_within={self.attend_within} "
                             "leaves the distances between them with no policy. Fix: nav_beyond ≤ attend_within.")


# ---- the maths: pure, vectorized --------------------------------------------------------------
def _check_union(union: np.ndarray) -> int:
    if union.ndim != 2 or union.shape[1] <= UNION_EXTRA:
        raise ValueError(f"union state of shape {union.shape}: need (B, n_beams + {UNION_EXTRA}) "
                         "(laser, person x, y, previous v, ω, α).")
    return union.shape[1] - UNION_EXTRA


def clip_person(union: np.ndarray, clip: float | None) -> np.ndarray:
    """The union state with the person (x, y) scaled to at most ``clip`` m away, same direction
    (a copy; ``None``: the state itself). What a learner sees (``FollowParams.person_clip``)."""
    if clip is None:
        return union
    n = _check_union(union)
    out = union.copy()
    out[:, n:n + 2] = _clip_xy(union[:, n:n + 2], clip)
    return out


def _clip_xy(xy: np.ndarray, clip: float | None) -> np.ndarray:
    """(B, 2) points scaled to at most ``clip`` from the origin, same direction."""
    if clip is None:
        return xy
    d = np.hypot(xy[:, 0], xy[:, 1])
    return xy * np.minimum(1.0, clip / np.maximum(d, 1e-9))[:, None]


def sigma_nav(union: np.ndarray, view: SectorView = SectorView(), goal_clip: float | None = None,
              waypoint: np.ndarray | None = None) -> np.ndarray:
    """σ_nav: union states (B, n + 5) → navigation observations (B, view.n + 4) float32: the
    laser sectors the navigation policy reads (default: the means of Eq. 3.2–3.3), the person
    (x, y) as the goal — scaled to at most ``goal_clip`` m away, in the same direction — and the
    previous (v, ω); with ``waypoint`` (B, 2) (robot frame, m), that after the goal, as
    ``NavigationTask.observe`` lays out a planner's waypoint (B, view.n + 6)."""
    n = _check_union(union)
    goal = _clip_xy(np.asarray(union[:, n:n + 2], np.float64), goal_clip)
    parts = [view(union[:, :n]), goal] + ([] if waypoint is None else [np.asarray(waypoint, np.float64)])
    return np.concatenate([*parts, union[:, n + 2:n + 4]], -1).astype(np.float32)


WIDEN_FROM = 0.5  # m/s: side_widen moves the spots out beyond this walking speed, 1 m per m/s


def side_widening(person_vel: np.ndarray, cap: float | None) -> np.ndarray | float:
    """(B,) m the attending spots move out beside a person walking at ``person_vel`` (B, 2) m/s:
    his speed less ``WIDEN_FROM``, within [0, ``cap``] (``cap`` None: 0.0, the thesis' spots)."""
    if cap is None:
        return 0.0
    return np.clip(np.hypot(person_vel[:, 0], person_vel[:, 1]) - WIDEN_FROM, 0.0, cap)


def widened_person(union: np.ndarray, widen: np.ndarray, side: int) -> np.ndarray:
    """The union state (a float32 copy) with the person moved ``widen`` (B,) m sideways, away
    from the spot of ``side`` (LEFT: to his right, RIGHT: to his left; α gives his heading): what
    that side's attending policy is shown, so that it holds its spot that much further out."""
    n = _check_union(union)
    out = np.array(union, np.float32)
    a, sgn = union[:, n + 4], 1.0 if side == LEFT else -1.0
    out[:, n] += sgn * widen * np.sin(a)
    out[:, n + 1] -= sgn * widen * np.cos(a)
    return out


def sigma_att(union: np.ndarray) -> np.ndarray:
    """σ_att: the union state is laid out as the attending observation, so this is the identity
    (a float32 view, checked for width)."""
    _check_union(union)
    return np.asarray(union, np.float32)


def smoothing_mask(idx: np.ndarray, d_tgt: np.ndarray, params: GeneratorParams) -> np.ndarray:
    """(B,) bool: smooth the chosen action (Fig. 5.3). ``idx`` (B,) chosen policy, ``d_tgt``
    (B,) m distance to the person (Eq. 5.9)."""
    attending = (idx == LEFT) | (idx == RIGHT)
    if params.variant == "full":
        return np.ones(idx.shape, bool)
    if params.variant == "half":
        return attending
    return attending | (d_tgt < params.xi)


def half_is_proposed(nav_beyond: float | None, xi: float = GeneratorParams.xi) -> bool:
    """Half smoothing differs from the proposed one only where navigation acts within ξ
    (Fig. 5.3, :func:`smoothing_mask`); with navigation admissible only at ξ or beyond
    (``nav_beyond``, m) it never does, and the two are one method."""
    return nav_beyond is not None and nav_beyond >= xi


def admissible(d_tgt, params: GeneratorParams, side=None):
    """(B, 3) bool: the policies whose domain holds at distances ``d_tgt`` (B,) m from the
    person (left, nav, right), the robot on ``side`` (B,) of him (LEFT or RIGHT, see
    :func:`robot_side`; needed where ``params.own_side_within`` is set). numpy or torch in, the
    same out (a meta-agent's action mask)."""
    att = d_tgt <= params.attend_within if params.attend_within is not None else d_tgt == d_tgt
    nav = d_tgt >= params.nav_beyond if params.nav_beyond is not None else d_tgt == d_tgt
    left = right = att
    if params.own_side_within is not None:
        if side is None:
            raise ValueError("admissible: own_side_within needs the robot's side. Fix: pass side=robot_side(union).")
        near = d_tgt < params.own_side_within
        left, right = att & ~(near & (side == RIGHT)), att & ~(near & (side == LEFT))
    if isinstance(d_tgt, np.ndarray):
        return np.stack([left, nav, right], -1)
    import torch

    return torch.stack([left, nav, right], -1)


def robot_side(union):
    """(B,) LEFT or RIGHT: the person's side the robot is on (its y > 0 in the person's frame is
    his left), from union states (B, n + 5), numpy or torch."""
    n = _check_union(union)
    x, y, alpha = (union[:, n + k] for k in (0, 1, 4))
    # the robot in the person frame: R(−α)·(−x, −y)
    if isinstance(union, np.ndarray):
        x, y, alpha = (np.asarray(v, np.float64) for v in (x, y, alpha))
        return np.where(x * np.sin(alpha) - y * np.cos(alpha) >= 0, LEFT, RIGHT)
    import torch

    return torch.where(x * alpha.sin() - y * alpha.cos() >= 0, LEFT, RIGHT)


def executed_choice(idx: np.ndarray, d_tgt: np.ndarray, params: GeneratorParams,
                    union: np.ndarray | None = None) -> np.ndarray:
    """(B,) int64: the policy that acts for the meta-agent's choices ``idx`` (B,), the person
    ``d_tgt`` (B,) m away: the choice itself where it is admissible; navigation for an attending
    choice beyond ``attend_within``; the attending policy of the side the robot is on for
    navigation within ``nav_beyond`` and for the other side's within ``own_side_within``
    (``union`` (B, n + 5) needed then)."""
    idx = np.asarray(idx, np.int64)
    d_tgt = np.asarray(d_tgt, np.float64)
    if params.attend_within is not None:
        idx = np.where((idx != NAV) & (d_tgt > params.attend_within), NAV, idx)
    near = np.zeros(idx.shape, bool)
    if params.nav_beyond is not None:
        near |= (idx == NAV) & (d_tgt < params.nav_beyond)
    if params.own_side_within is not None:
        near |= (idx != NAV) & (d_tgt < params.own_side_within)
    if near.any():
        if union is None:
            raise ValueError("executed_choice: a choice outside its domain near the person needs the union state "
                             "(the robot's side). Fix: pass union=.")
        idx = np.where(near, robot_side(union), idx)
    return idx


def adjust_action(candidates: np.ndarray, idx: np.ndarray, prev: np.ndarray, d_tgt: np.ndarray,
                  params: GeneratorParams) -> np.ndarray:
    """The action adjustment function of Fig. 5.3.

    candidates (B, 3, 2): every sub-policy's (v, ω) in its own range (m/s, rad/s); idx (B,) the
    meta-agent's choice; prev (B, 2) the previous executed action a_{t−1}; d_tgt (B,) m.
    Returns a_t (B, 2) float64: the chosen action, or K1 a_t + K2 a_{t−1} (Eq. 5.10) where
    :func:`smoothing_mask` holds.
    """
    idx = np.asarray(idx, np.int64)
    a_t = candidates[np.arange(len(idx)), idx]
    smoothed = np.asarray(params.k1) * a_t + np.asarray(params.k2) * np.asarray(prev, np.float64)
    return np.where(smoothing_mask(idx, np.asarray(d_tgt), params)[:, None], smoothed, a_t)


# ---- the generator ----------------------------------------------------------------------------
class ActionGenerator:
    """σ_nav/σ_att, the three sub-policies and the adjustment of Fig. 5.3, for B worlds at once."""

    def __init__(self, policies: SubPolicies, params: GeneratorParams | None = None) -> None:
        if not isinstance(policies, SubPolicies):
            raise ValueError(f"ActionGenerator: policies must be a SubPolicies, got {type(policies).__name__}. "
                             "Fix: load them with alongside.tasks.policy_sets.load_subpolicies(nav, left, right).")
        self.policies = policies
        self.params = params or GeneratorParams()
        if self.params.side_widen is not None and not policies.att_person_velocity:
            raise ValueError(f"ActionGenerator: side_widen={self.params.side_widen} widens the spots beside a walking "
                             "person, by his speed; these attending policies do not read his velocity. Fix: use robust "
                             "attending runs (obs_person_velocity), or drop side_widen.")

    def candidates(self, union: np.ndarray, extras: dict[str, np.ndarray] | None = None,
                   nav_union: np.ndarray | None = None) -> np.ndarray:
        """union (B, n + 5) → (B, 3, 2) float64: the (v, ω) each sub-policy would command now
        (left, nav, right; m/s, rad/s), each from its own state and in its own range.
        ``extras``: {"left": (B, k), "right": (B, k), "nav": (B, 2)}, what each sub-policy reads
        beyond the union state (``SubPolicies.extras``); ``nav_union``: the union state
        navigation reads instead (its goal elsewhere than the person: ``integration.hidden_nav``)."""
        p = self.policies
        att = sigma_att(union)
        if p.extras and extras is None:
            raise ValueError("ActionGenerator: the sub-policies read a waypoint or the person's velocity beyond the "
                             "union state; extras= is missing. Fix: pass the task's subpolicy_extras().")
        att_l = att_r = att
        if self.params.side_widen is not None:  # his velocity: the last two values each side reads
            w = side_widening(extras["left"][:, -2:], self.params.side_widen)
            att_l, att_r = widened_person(att, w, LEFT), widened_person(att, w, RIGHT)
        left, right = (att_l, att_r) if not p.att_extras else \
            (np.concatenate([att_l, extras["left"]], -1), np.concatenate([att_r, extras["right"]], -1))
        nav = sigma_nav(union if nav_union is None else nav_union, p.nav_view, p.nav_goal_clip, extras["nav"] if p.nav_waypoint is not None else None)
        out = np.empty((union.shape[0], 3, 2))
        out[:, LEFT] = scale_action(p.left.act(left, deterministic=True), p.att_bounds)
        out[:, NAV] = scale_action(p.nav.act(nav, deterministic=True), p.nav_bounds)
        out[:, RIGHT] = scale_action(p.right.act(right, deterministic=True), p.att_bounds)
        return out

    def __call__(self, union: np.ndarray, idx: np.ndarray, prev: np.ndarray, d_tgt: np.ndarray,
                 extras: dict[str, np.ndarray] | None = None, force_nav: np.ndarray | None = None,
                 nav_union: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(a_t (B, 2), candidates (B, 3, 2), the policy that acted (B,)) for the meta-agent's
        choices ``idx`` (B,): a choice outside its domain runs the policy of
        :func:`executed_choice`; ``force_nav`` (B,) bool: navigation acts there whatever was
        chosen; ``extras``, ``nav_union``: as for :meth:`candidates`."""
        acted = executed_choice(idx, d_tgt, self.params, union)
        if force_nav is not None:
            acted = np.where(force_nav, NAV, acted)
        cands = self.candidates(union, extras, nav_union)
        return adjust_action(cands, acted, prev, d_tgt, self.params), cands, acted
