"""Networks shared by the agents: observation layout, 1D-CNN laser encoder, stacked MLP.

Every network in the thesis has two hidden layers of equal width (thesis §3.3.1, Fig. 3.6); the
attending agent reads the 662 laser beams with a 1D CNN whose features are concatenated with the
remaining state values (thesis §4.2.1.5, Fig. 4.3).

Speed (see docs/agents.md): one :class:`MLP` holds ``members`` independent networks with their
weights stacked on a leading axis, so SAC's twin Q functions (and their targets) are evaluated by
one wide matmul on the shared observation followed by batched matmuls (``torch.baddbmm``), not by
two separate networks. The first layer is split into an observation part and an action part, so a
caller that needs Q(s, a) for a new action on the same s (the policy loss) can reuse the
observation part and differentiate only through the small action part.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import nn
from torch.nn import functional as F

__all__ = ["ObsLayout", "LaserEncoder", "MLP"]

# Smallest beam count the two stride-2, kernel-5 convolutions accept (output length >= 1).
_MIN_BEAMS = 13


@dataclass(frozen=True)
class ObsLayout:
    """How a flat observation vector is split: ``laser`` beams first, then ``extra`` values.

    ``laser = 0`` means a plain MLP reads the whole vector. Navigation: ``ObsLayout(extra=14)``
    (10 sector means, goal (x, y), previous (v, ω)); attending with the CNN:
    ``ObsLayout(laser=662, extra=5)`` (beams, person (x, y), previous (v, ω), α); attending with
    a plain MLP: ``ObsLayout(extra=667)``.
    """

    extra: int
    """Number of non-laser values after the beams (read by the MLP directly)."""
    laser: int = 0
    """Number of laser beams at the start of the vector, read by the 1D CNN (0: no CNN)."""

    def __post_init__(self) -> None:
        if not isinstance(self.extra, int) or self.extra < 0:
            raise ValueError(f"ObsLayout.extra must be an int >= 0, got {self.extra!r}")
        if not isinstance(self.laser, int) or self.laser < 0:
            raise ValueError(f"ObsLayout.laser must be an int >= 0, got {self.laser!r}")
        if 0 < self.laser < _MIN_BEAMS:
            raise ValueError(
                f"ObsLayout.laser={self.laser} is too short for the 1D CNN: pass laser=0 "
                f"(plain MLP) or at least {_MIN_BEAMS} beams"
            )
        if self.obs_dim == 0:
            raise ValueError("ObsLayout is empty: set extra (and/or laser) > 0")

    @property
    def obs_dim(self) -> int:
        """Length of the flat observation vector."""
        return self.laser + self.extra


def _uniform_(t: torch.Tensor, fan_in: int, generator: torch.Generator) -> None:
    """PyTorch's default Linear/Conv init, U(−1/√fan_in, 1/√fan_in), drawn from ``generator``."""
    bound = 1.0 / math.sqrt(fan_in)
    with torch.no_grad():
        nn.init.uniform_(t, -bound, bound, generator=generator)


class _LowPrecisionMatmul(torch.autograd.Function):
    """``x @ w`` (2-D, or batched 3-D) with both operands rounded to ``dtype`` (bfloat16);
    result and gradients in float32.

    Used for the wide first-layer matmul (e.g. 128 × 667 × 512) and the hidden 256 × 256
    layers: on CPUs with AMX/AVX512-BF16 these run 2.7–4× faster than in float32 (measured in
    docs/agents.md), while weights, biases, activations between layers, the output layer,
    the losses and the optimizer state stay float32 (mixed precision with fp32 master weights).
    Products accumulate in float32 inside oneDNN; the result is rounded to bf16 (relative
    error ≤ 2⁻⁹) before it is widened back to float32.
    """

    @staticmethod
    def forward(ctx, x: torch.Tensor, w: torch.Tensor, dtype: torch.dtype) -> torch.Tensor:
        x_lp, w_lp = x.to(dtype), w.to(dtype)
        ctx.save_for_backward(x_lp, w_lp)
        ctx.dtype = dtype
        return torch.matmul(x_lp, w_lp).float()

    @staticmethod
    def backward(ctx, grad: torch.Tensor):
        x_lp, w_lp = ctx.saved_tensors
        g_lp = grad.to(ctx.dtype)
        grad_x = grad_w = None
        if ctx.needs_input_grad[0]:
            grad_x = torch.matmul(g_lp, w_lp.transpose(-1, -2)).float()
        if ctx.needs_input_grad[1]:
            grad_w = torch.matmul(x_lp.transpose(-1, -2), g_lp).float()
        return grad_x, grad_w, None


def _matmul(x: torch.Tensor, w: torch.Tensor, dtype: torch.dtype | None) -> torch.Tensor:
    """x @ w in float32, or through :class:`_LowPrecisionMatmul` when ``dtype`` is given."""
    if dtype is None or dtype == w.dtype:
        return torch.matmul(x, w)
    return _LowPrecisionMatmul.apply(x, w, dtype)


class LaserEncoder(nn.Module):
    """1D CNN over the laser beams (thesis Fig. 4.3), for ``members`` networks at once.

    conv(1→16, k=5, s=2) → ReLU → conv(16→32, k=5, s=2) → ReLU → adaptive average pool to 16
    positions → flatten (512) → linear(512→``features``) → ReLU. The members' filters are kept
    apart with grouped convolutions (``groups=members``), so twin critics cost one conv call.

    Input: laser (B, n_beams) in m. Output: (members, B, features).
    """

    def __init__(
        self, n_beams: int, members: int = 1, features: int = 64, *, generator: torch.Generator
    ) -> None:
        super().__init__()
        if n_beams < _MIN_BEAMS:
            raise ValueError(f"LaserEncoder needs n_beams >= {_MIN_BEAMS}, got {n_beams}")
        self.n_beams, self.members, self.features = n_beams, members, features
        m = members
        # Parameters made by hand (not nn.Conv1d) so that no init touches the global torch RNG.
        self.conv1_w = nn.Parameter(torch.empty(16 * m, 1, 5))
        self.conv1_b = nn.Parameter(torch.empty(16 * m))
        self.conv2_w = nn.Parameter(torch.empty(32 * m, 16, 5))
        self.conv2_b = nn.Parameter(torch.empty(32 * m))
        self.w = nn.Parameter(torch.empty(m, 32 * 16, features))
        self.b = nn.Parameter(torch.empty(m, 1, features))
        for p, fan_in in (
            (self.conv1_w, 1 * 5), (self.conv1_b, 1 * 5),
            (self.conv2_w, 16 * 5), (self.conv2_b, 16 * 5),
            (self.w, 32 * 16), (self.b, 32 * 16),
        ):  # fmt: skip
            _uniform_(p, fan_in, generator)

    def forward(self, laser: torch.Tensor) -> torch.Tensor:
        """laser (B, n_beams) → features (members, B, features)."""
        b = laser.shape[0]
        x = laser.unsqueeze(1).expand(b, self.members, self.n_beams)
        m = self.members
        x = torch.relu(F.conv1d(x, self.conv1_w, self.conv1_b, stride=2, groups=m))
        x = torch.relu(F.conv1d(x, self.conv2_w, self.conv2_b, stride=2, groups=m))
        x = F.adaptive_avg_pool1d(x, 16).reshape(b, m, 32 * 16).transpose(0, 1)
        return torch.relu(torch.baddbmm(self.b, x, self.w))


class MLP(nn.Module):
    """``members`` independent MLPs  [obs (, act)] → hidden → hidden → ``out_dim``, stacked.

    Each member is Linear → ReLU → Linear → ReLU → Linear with two hidden layers of width
    ``hidden`` (thesis Fig. 3.6). With ``layout.laser > 0`` each member first encodes the beams
    with its own :class:`LaserEncoder` and reads [features, extras] (thesis Fig. 4.3).

    Shapes: obs (B, layout.obs_dim), act (B, act_dim) → (members, B, out_dim).

    The first layer is ``obs_part(obs) + act @ w_act + b1``; :meth:`obs_part` is exposed so that
    callers can evaluate it once and reuse it (see :meth:`from_obs_part`).
    """

    def __init__(
        self,
        layout: ObsLayout,
        out_dim: int,
        *,
        act_dim: int = 0,
        hidden: int = 256,
        members: int = 1,
        laser_features: int = 64,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        self.layout, self.out_dim, self.act_dim = layout, out_dim, act_dim
        self.hidden, self.members = hidden, members
        n, h = members, hidden
        if layout.laser > 0:
            self.encoder: LaserEncoder | None = LaserEncoder(
                layout.laser, members, laser_features, generator=generator
            )
            obs_in = laser_features + layout.extra
            # Member-specific input (each member has its own CNN features): (n, in, H).
            self.w_obs = nn.Parameter(torch.empty(n, obs_in, h))
        else:
            self.encoder = None
            obs_in = layout.obs_dim
            # Shared input: all members' first layers as one (in, n·H) matrix, one wide matmul.
            self.w_obs = nn.Parameter(torch.empty(obs_in, n * h))
        fan_in = obs_in + act_dim
        self.w_act = nn.Parameter(torch.empty(act_dim, n * h)) if act_dim else None
        self.b1 = nn.Parameter(torch.empty(n, 1, h))
        self.w2 = nn.Parameter(torch.empty(n, h, h))
        self.b2 = nn.Parameter(torch.empty(n, 1, h))
        self.w3 = nn.Parameter(torch.empty(n, h, out_dim))
        self.b3 = nn.Parameter(torch.empty(n, 1, out_dim))
        for p in (self.w_obs, self.w_act, self.b1):
            if p is not None:
                _uniform_(p, fan_in, generator)
        for p in (self.w2, self.b2, self.w3, self.b3):
            _uniform_(p, h, generator)

    def obs_part(self, obs: torch.Tensor, matmul_dtype: torch.dtype | None = None) -> torch.Tensor:
        """Observation contribution to the first pre-activation: (B, obs_dim) → (members, B, H).

        ``matmul_dtype=torch.bfloat16`` runs the (B × obs_dim × members·H) matmul in bfloat16
        (float32 result); None keeps float32. The CNN layout's convolutions stay float32.
        """
        n, h = self.members, self.hidden
        if self.encoder is None:
            return _matmul(obs, self.w_obs, matmul_dtype).view(-1, n, h).transpose(0, 1)
        feats = self.encoder(obs[:, : self.layout.laser])  # (n, B, F)
        extra = obs[:, self.layout.laser :]
        z = torch.cat([feats, extra.unsqueeze(0).expand(n, *extra.shape)], dim=-1)
        return _matmul(z, self.w_obs, matmul_dtype)

    def from_obs_part(
        self,
        pre_obs: torch.Tensor,
        act: torch.Tensor | None = None,
        *,
        frozen: bool = False,
        matmul_dtype: torch.dtype | None = None,
    ) -> torch.Tensor:
        """Finish the forward pass from :meth:`obs_part`'s output: → (members, B, out_dim).

        ``frozen=True`` uses detached weights: gradients flow to ``act`` (and ``pre_obs``) only,
        which is what the policy loss needs from the critics (no wasted weight gradients).
        ``matmul_dtype`` applies to the hidden H × H layer; the output layer stays float32.
        """

        def p(t: torch.Tensor) -> torch.Tensor:
            return t.detach() if frozen else t

        x = pre_obs + p(self.b1)
        if act is not None:
            n, h = self.members, self.hidden
            x = x + (act @ p(self.w_act)).view(-1, n, h).transpose(0, 1)
        x = torch.relu(x)
        x = torch.relu(_matmul(x, p(self.w2), matmul_dtype) + p(self.b2))
        return torch.baddbmm(p(self.b3), x, p(self.w3))

    def forward(
        self,
        obs: torch.Tensor,
        act: torch.Tensor | None = None,
        matmul_dtype: torch.dtype | None = None,
    ) -> torch.Tensor:
        """obs (B, obs_dim), act (B, act_dim) or None → (members, B, out_dim)."""
        pre_obs = self.obs_part(obs, matmul_dtype)
        return self.from_obs_part(pre_obs, act, matmul_dtype=matmul_dtype)
