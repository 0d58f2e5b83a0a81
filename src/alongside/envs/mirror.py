"""Mirroring an attending policy (thesis ch. 6.1, Fig. 6.1): a left policy made into a right one,
and back, by inverting its input and output.

The attending world is symmetric about the person's heading axis. Reflecting a scene in that
axis maps the robot's laser beam at angle θ to −θ (the beam order reversed: the beams are evenly
spaced from −110° to +110°), the person's position (x, y) in the robot frame to (x, −y), his
relative heading α to −α, and a turn ω to −ω. So a policy π for one side acts for the other as

    π_mirror(o) = M_a(π(M_o(o))),   M_o: reverse the beams, negate y, α and the previous ω,
                                    M_a: negate the output ω.

``variant="pose"`` is the thesis' insufficient modification (Fig. 6.2 b): it inverts only the
person's pose (y, α) and the output ω, and leaves the laser and the previous ω as they were.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

__all__ = ["MIRROR_VARIANTS", "mirror_observation", "mirror_action", "MirroredPolicy", "mirrored_side"]

MIRROR_VARIANTS = ("full", "pose")
_EXTRA = 5  # the attending observation after the beams: person x, y, previous v, ω, α


class Policy(Protocol):
    def act(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray: ...


def _check_variant(variant: str) -> None:
    if variant not in MIRROR_VARIANTS:
        raise ValueError(f"mirror variant {variant!r}: unknown. Fix: use one of {list(MIRROR_VARIANTS)}.")


def mirror_observation(obs: np.ndarray, variant: str = "full", vectors: int = 0) -> np.ndarray:
    """Attending observations (..., n_beams + 5 + 2·vectors) of a scene → those of its mirror image
    (a copy). ``vectors``: (x, y) values in the robot frame after α (the planner's waypoint, the
    person's velocity: ``AttendParams.obs_waypoint``, ``obs_person_velocity``), each y negated.

    ``full``: beams reversed, person y, previous ω and α negated. ``pose``: y and α only."""
    _check_variant(variant)
    if not (isinstance(vectors, int) and vectors >= 0):
        raise ValueError(f"mirror_observation: vectors={vectors!r}: need a count ≥ 0 of (x, y) values after α.")
    o = np.array(obs, dtype=np.float32, copy=True)
    extra = _EXTRA + 2 * vectors
    n = o.shape[-1] - extra
    if n < 2:
        raise ValueError(f"mirror_observation: observations of width {o.shape[-1]} hold no laser beams; "
                         f"need n_beams + {extra} values (the attending observation, {662 + extra}).")
    o[..., n + 1] *= -1.0  # person y in the robot frame
    o[..., n + 4] *= -1.0  # α
    o[..., n + 6::2] *= -1.0  # the y of each vector after α
    if variant == "full":
        o[..., :n] = o[..., n - 1::-1]  # beam θ ↔ beam −θ
        o[..., n + 3] *= -1.0  # previous ω
    return o


def mirror_action(action: np.ndarray) -> np.ndarray:
    """Normalised actions (..., 2) = (v, ω) with ω negated (a copy). Exact for the attending
    task's symmetric ω range [−1.2, 1.2]."""
    a = np.array(action, dtype=np.float32, copy=True)
    a[..., 1] *= -1.0
    return a


def mirrored_side(side: str) -> str:
    """The side a mirrored policy attends: left ↔ right, both stays both."""
    return {"left": "right", "right": "left"}.get(side, side)


class MirroredPolicy:
    """A policy acting in the mirror image of its scene: ``act(o) = M_a(policy.act(M_o(o)))``.
    ``variants`` apply innermost first, so ``["full", "full"]`` is the original policy."""

    def __init__(self, policy: Policy, variants: str | list[str] | tuple[str, ...] = "full", vectors: int = 0) -> None:
        variants = [variants] if isinstance(variants, str) else list(variants)
        for v in variants:
            _check_variant(v)
        self.policy, self.variants, self.vectors = policy, variants, vectors

    def act(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray:
        return self._act(np.asarray(obs), deterministic, len(self.variants))

    def _act(self, obs: np.ndarray, deterministic: bool, depth: int) -> np.ndarray:
        if depth == 0:
            return self.policy.act(obs, deterministic=deterministic)
        v = self.variants[depth - 1]  # outermost
        return mirror_action(self._act(mirror_observation(obs, v, self.vectors), deterministic, depth - 1))
