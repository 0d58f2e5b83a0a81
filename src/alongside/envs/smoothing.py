"""Action smoothing for the attending task: weight-scheduled action smoothing (WSAS, thesis
§4.2.2, Eq. 4.1) and its two baselines (no smoothing; fixed smoothing, Cai et al. [74]).

Eq. 4.1 blends the policy's action with the previous executed one, per component:

    a_t = (1 − Δ) ⊙ a_t^π + Δ ⊙ a_{t−1},   Δ = (Δ_v, Δ_ω)

WSAS grows the weights of the previous action linearly with the episode index ``eps``:
Δ_v = eps·C_v/N and Δ_ω = eps·C_ω/N (C_v = 0.7, C_ω = 0.9, N = episodes of the schedule), held
at (C_v, C_ω) from episode N on. Early episodes are unsmoothed, so the agent explores freely and
finds the attending spots; late episodes are smooth. ``"fixed"`` uses (C_v, C_ω) from the first
episode (the baseline that, in the thesis' Fig. 4.5 (c), never finds the spots); ``"none"`` uses
Δ = 0.

Everything here is a pure function of its arguments: the schedule reads the episode index it is
given (a task takes it from its checkpointed episode counter, so a resumed run continues the
schedule), and ``smooth`` works on any leading batch shape.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SMOOTHING_KINDS", "SmoothingParams", "smoothing_weights", "smooth"]

SMOOTHING_KINDS = ("wsas", "none", "fixed")


@dataclass(frozen=True)
class SmoothingParams:
    """Which smoothing the task applies to its commands, and its constants (thesis Eq. 4.1)."""

    kind: str = "wsas"  # "wsas" (scheduled, ours) | "none" | "fixed" (Cai et al. [74])
    c_v: float = 0.7  # C_v, final weight of the previous linear velocity (Cai et al. [74])
    c_w: float = 0.9  # C_ω, final weight of the previous angular velocity
    episodes: int = 5_000  # N, episodes over which WSAS grows the weights (thesis: 5,000)

    def __post_init__(self) -> None:
        if self.kind not in SMOOTHING_KINDS:
            raise ValueError(f"SmoothingParams.kind={self.kind!r}: unknown. Fix: use one of {list(SMOOTHING_KINDS)}.")
        for name in ("c_v", "c_w"):
            value = getattr(self, name)
            if not 0.0 <= value < 1.0:
                raise ValueError(f"SmoothingParams.{name}={value}: must be in [0, 1) (1 would ignore the policy "
                                 "for ever). Fix: use the thesis' 0.7 (c_v) and 0.9 (c_w).")
        if not (isinstance(self.episodes, (int, np.integer)) and self.episodes >= 1):
            raise ValueError(f"SmoothingParams.episodes={self.episodes!r}: must be an int ≥ 1. "
                             "Fix: use the number of training episodes (thesis: 5000).")


def smoothing_weights(params: SmoothingParams, episode: int | np.ndarray) -> np.ndarray:
    """(Δ_v, Δ_ω) for an episode index (0 = first episode), thesis Eq. 4.1.

    ``episode`` may be an int (→ shape (2,)) or an array of indices (→ shape (..., 2)).
    WSAS: Δ = min(eps, N)·(C_v, C_ω)/N; negative indices count as 0.
    """
    eps = np.asarray(episode, np.float64)
    c = np.array([params.c_v, params.c_w])
    if params.kind == "none":
        frac = np.zeros_like(eps)
    elif params.kind == "fixed":
        frac = np.ones_like(eps)
    else:
        frac = np.clip(eps, 0.0, params.episodes) / params.episodes
    return frac[..., None] * c


def smooth(a_pi: np.ndarray, a_prev: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Eq. 4.1: a_t = (1 − Δ)·a_t^π + Δ·a_{t−1}, per component.

    a_pi, a_prev: (..., 2) the policy's and the previous executed (v, ω); weights: (2,) or
    (..., 2) the (Δ_v, Δ_ω) of each row. Returns (..., 2) float64. A convex combination, so an
    action inside the velocity bounds stays inside them.
    """
    w = np.asarray(weights, np.float64)
    return (1.0 - w) * np.asarray(a_pi, np.float64) + w * np.asarray(a_prev, np.float64)
