"""Networks shared by the agents: observation layout, 1D-CNN laser encoder, stacked MLP.

Every network in the thesis has two hidden layers of equal width (thesis §3.3.1, Fig. 3.6); the
attending agent reads the 662 laser beams with a 1D CNN whose features are concatenated with the
remaining state values (thesis §4.2.1.5, Fig. 4.3).

Speed (see docs/agents.md): one :class:`MLP` holds ``members`` independent networks with their
weights stacked on a leading axis, so SAC's twin Q functions (and their targets) are evaluated by
one wide matmul on the shared [obs, act] input followed by batched matmuls, not by two separate
networks; its forward and backward are one autograd node with a hand-written backward that
computes only the gradients the caller needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import torch
from torch import nn
from torch.nn import functional as F

__all__ = ["ObsLayout", "LaserEncoder", "SectorPool", "sector_bounds", "MLP", "LASER_ENCODERS", "LASER_COVERS"]

# How an MLP reads the beams of its layout: the 1D CNN (thesis Fig. 4.3), the nearest range per
# sector, or not at all.
LASER_ENCODERS = ("cnn", "sectors", "none")
# How the 1D CNN covers the beams (LaserEncoder): "stride" leaves the last few unread, "all" pads
LASER_COVERS = ("stride", "all")

# Smallest beam count the two convolutions accept (output length >= 1).
_MIN_BEAMS = 20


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


def _to(t: torch.Tensor, dtype: torch.dtype | None) -> torch.Tensor:
    return t if dtype is None else t.to(dtype)


def _up(t: torch.Tensor, dtype: torch.dtype | None, like: torch.Tensor) -> torch.Tensor:
    """Undo :func:`_to`: back to the weights' dtype after a low-precision matmul."""
    return t if dtype is None else t.to(like.dtype)


_relu_grad = torch.ops.aten.threshold_backward  # grad · 1[x > 0], one fused kernel


class _StackedMLPFn(torch.autograd.Function):
    """Forward and hand-written backward of ``members`` stacked 2-hidden-layer MLPs.

    One autograd node instead of ~15: the backward computes only the gradients the caller
    needs (``ctx.needs_input_grad``): no weight gradients for frozen critics in the policy loss,
    no observation gradient in the shared-input layout, only the |A| action columns of the
    input gradient. Activations are kept contiguous in (n, B, H) so every batched matmul takes
    the fast path. ``dtype=torch.bfloat16`` runs the first-layer and hidden-layer matmuls in
    bf16 (fp32 accumulation inside oneDNN) and keeps the first hidden activation in bf16 (its
    bias + ReLU epilogue too); the second hidden activation, the output layer, the losses and
    every gradient handed back stay float32 (fp32 master weights, fp32 Adam).

    ``grad_rows=k`` returns two outputs, rows [0, k) (differentiable) and rows [k, B)
    (marked non-differentiable): one pass serves a batch whose second part is only needed
    as a constant (SAC's actor on [s; s']), and the backward touches only the first k rows.

    ``w1_lp``, ``b1_lp``, ``w2_lp``: optional ready-made ``dtype`` copies of w1, b1, w2 (see
    :meth:`MLP.mark_updated`); None casts them here.

    Inputs: x (B, Dx) shared by all members, or (n, B, Dx) one per member (CNN features, stacked
    runs); act (B, A) appended to every member's input, (n, B, A) one per member (only with a
    per-member x), or None; w1 (Dx+A, n·H) shared / (n, Dx+A, H) per member; b1 (n, 1, H); w2 (n, H, H); b2 (n, 1, H); w3 (n, H, O); b3 (n, 1, O).
    Output: (n, B, O), or (n, k, O) and (n, B − k, O).
    """

    @staticmethod
    def forward(  # type: ignore[override]
        ctx, x, act, w1, b1, w2, b2, w3, b3, dtype, grad_rows, w1_lp, b1_lp, w2_lp
    ):
        n, h = w2.shape[0], w2.shape[1]
        shared = x.dim() == 2
        b = x.shape[-2]
        act_member = act is not None and act.dim() == 3
        if act is None:
            xa = _to(x, dtype)
        elif shared:
            xa = torch.cat([_to(x, dtype), _to(act, dtype)], dim=1)
        elif act_member:
            xa = torch.cat([_to(x, dtype), _to(act, dtype)], dim=2)
        else:
            xa = torch.cat([_to(x, dtype), _to(act, dtype).expand(n, *act.shape)], dim=2)
        if w1_lp is None:
            w1_lp, b1_lp, w2_lp = _to(w1, dtype), _to(b1, dtype), _to(w2, dtype)
        z1 = torch.matmul(xa, w1_lp)  # in dtype: the bias + ReLU epilogue stays in it too
        if shared:  # (B, n·H) → (n, B, H), contiguous for the batched matmuls below
            z1 = z1.view(b, n, h).transpose(0, 1)
        h1_lp = torch.relu_(z1 + b1_lp).contiguous()  # h1 itself when dtype is None
        if dtype is None:
            h2 = torch.relu_(torch.baddbmm(b2, h1_lp, w2))
        else:
            h2 = torch.relu_(_up(torch.bmm(h1_lp, w2_lp), dtype, w2) + b2)
        if w3.shape[-1] == 1:  # a mat-vec: multiply-and-sum beats baddbmm here
            out = (h2 * w3.transpose(1, 2)).sum(-1, keepdim=True) + b3
        else:
            out = torch.baddbmm(b3, h2, w3)
        k = b if grad_rows is None else grad_rows
        xa_k = xa[:k] if shared else xa[:, :k]
        ctx.save_for_backward(xa_k, w1, h1_lp[:, :k], w2_lp, h2[:, :k], w3)
        ctx.shared, ctx.dtype, ctx.dx, ctx.b, ctx.act_member = shared, dtype, x.shape[-1], b, act_member
        if grad_rows is None:
            return out
        const = out[:, k:]
        ctx.mark_non_differentiable(const)
        return out[:, :k], const

    @staticmethod
    def backward(ctx, g_out, *_):  # type: ignore[override]
        xa, w1, h1_lp, w2_lp, h2, w3 = ctx.saved_tensors
        need_x, need_act, need_w1, need_b1, need_w2, need_b2, need_w3, need_b3 = (
            ctx.needs_input_grad[:8]
        )
        dtype, dx = ctx.dtype, ctx.dx
        n, k, h = h2.shape
        g_x = g_act = g_w1 = g_b1 = g_w2 = g_b2 = g_w3 = g_b3 = None
        # Output layer: out = h2 w3 + b3.
        if w3.shape[-1] == 1:  # mat-vec / outer products: broadcasts beat bmm here
            if need_w3:
                g_w3 = (h2 * g_out).sum(1).unsqueeze(-1)
            g_h2 = g_out * w3.transpose(1, 2)
        else:
            if need_w3:
                g_w3 = torch.bmm(h2.transpose(1, 2), g_out)
            g_h2 = torch.bmm(g_out, w3.transpose(1, 2))
        if need_b3:
            g_b3 = g_out.sum(1, keepdim=True)
        g_z2 = _relu_grad(g_h2, h2, 0)
        # Hidden layer: z2 = h1 w2 + b2.
        g_z2_lp = _to(g_z2, dtype)
        if need_w2:
            g_w2 = _up(torch.bmm(h1_lp.transpose(1, 2), g_z2_lp), dtype, w3)
        if need_b2:
            g_b2 = g_z2.sum(1, keepdim=True)
        if not (need_x or need_act or need_w1 or need_b1):
            return g_x, g_act, g_w1, g_b1, g_w2, g_b2, g_w3, g_b3, None, None, None, None, None
        g_h1 = torch.bmm(g_z2_lp, w2_lp.transpose(1, 2))
        g_z1 = _relu_grad(_up(g_h1, dtype, w3), h1_lp, 0)  # (n, k, H); h1_lp has h1's signs
        if need_b1:
            g_b1 = g_z1.sum(1, keepdim=True)
        # First layer: z1 = [x, act] w1 + b1.
        if ctx.shared:
            g_z1 = g_z1.transpose(0, 1).reshape(k, n * h)  # back to (k, n·H)
            if need_w1:
                g_w1 = _up(xa.t() @ _to(g_z1, dtype), dtype, w1)
            if need_x:
                g_x = g_z1 @ w1[:dx].t()
            if need_act:  # only the |A| action rows of w1, not the whole input width
                g_act = g_z1 @ w1[dx:].t()
        else:
            if need_w1:
                g_w1 = _up(torch.bmm(xa.transpose(1, 2), _to(g_z1, dtype)), dtype, w1)
            if need_x or need_act:
                g_xa = torch.bmm(g_z1, w1.transpose(1, 2))
                g_x = g_xa[..., :dx] if need_x else None
                if need_act:
                    g_act = g_xa[..., dx:] if ctx.act_member else g_xa[..., dx:].sum(0)
        if k < ctx.b:  # rows [k, B) were constants: zero gradient
            if g_x is not None:
                g_x = _pad_rows(g_x, ctx.b, dim=0 if ctx.shared else 1)
            if g_act is not None:
                g_act = _pad_rows(g_act, ctx.b, dim=1 if ctx.act_member else 0)
        return g_x, g_act, g_w1, g_b1, g_w2, g_b2, g_w3, g_b3, None, None, None, None, None


def _pad_rows(t: torch.Tensor, rows: int, dim: int) -> torch.Tensor:
    shape = list(t.shape)
    shape[dim] = rows - shape[dim]
    return torch.cat([t, t.new_zeros(shape)], dim=dim)


def _conv_len(n: int, kernel: int, stride: int) -> int:
    return (n - kernel) // stride + 1


class LaserEncoder(nn.Module):
    """1D CNN over the laser beams (thesis Fig. 4.3), for ``members`` networks at once.

    conv(1→8, k=8, s=8) → ReLU → conv(8→16, k=4, s=2) → ReLU → flatten → linear(→``features``)
    → ReLU. For 662 beams (0.33° apart): 82 then 40 positions, each first-layer unit reads its
    own 8 beams (2.7°), each second-layer unit 32 beams (10.6°); flatten = 16 × 40 = 640. The
    thesis' figure gives no layer sizes; these
    are chosen for speed (docs/agents.md measures a 16/32-channel, stride-2 variant with
    adaptive pooling at ~10× the cost). The members' filters stay apart through grouped
    convolutions (``groups=members``), so twin critics cost one conv call.

    ``cover="stride"`` (the layout above, kept so that earlier policies load): the last 6 of 662
    beams are never read (82 × 8 = 656), so the network does not see the two sides alike.
    ``cover="all"``: the scan is padded on both sides with ``clip`` (free space) by the fewest
    beams that make both convolutions tile it exactly (5 each side for 662: 84 then 41
    positions, flatten 656), so every beam is read and reversing the beams reverses every
    unit's window (mirror-symmetric).

    Input: laser (B, n_beams) in m, read as min(range, ``clip``)/``clip`` ∈ [0, 1], the same for
    every member, or (members, B, n_beams), one scan per member (stacked runs).
    Output: (members, B, features).
    """

    C1, K1, S1 = 8, 8, 8  # conv1 channels, kernel, stride
    C2, K2, S2 = 16, 4, 2  # conv2

    def __init__(
        self, n_beams: int, members: int = 1, features: int = 64, *, clip: float = 5.0,
        generator: torch.Generator, cover: str = "stride",
    ) -> None:
        super().__init__()
        if n_beams < _MIN_BEAMS:
            raise ValueError(f"LaserEncoder needs n_beams >= {_MIN_BEAMS}, got {n_beams}")
        if not clip > 0:
            raise ValueError(f"LaserEncoder needs clip > 0 (m), got {clip}")
        if cover not in LASER_COVERS:
            raise ValueError(f"LaserEncoder: cover={cover!r}: use one of {list(LASER_COVERS)}")
        self.n_beams, self.members, self.features, self.clip = n_beams, members, features, float(clip)
        self.cover, self.pad = cover, (_full_cover_pad(n_beams, self.K1, self.S1, self.K2, self.S2)
                                       if cover == "all" else 0)
        m, c1, c2 = members, self.C1, self.C2
        self.flat = c2 * _conv_len(_conv_len(n_beams + 2 * self.pad, self.K1, self.S1), self.K2, self.S2)
        # Parameters made by hand (not nn.Conv1d) so that no init touches the global torch RNG.
        self.conv1_w = nn.Parameter(torch.empty(c1 * m, 1, self.K1))
        self.conv1_b = nn.Parameter(torch.empty(c1 * m))
        self.conv2_w = nn.Parameter(torch.empty(c2 * m, c1, self.K2))
        self.conv2_b = nn.Parameter(torch.empty(c2 * m))
        self.w = nn.Parameter(torch.empty(m, self.flat, features))
        self.b = nn.Parameter(torch.empty(m, 1, features))
        for p, fan_in in (
            (self.conv1_w, self.K1), (self.conv1_b, self.K1),
            (self.conv2_w, c1 * self.K2), (self.conv2_b, c1 * self.K2),
            (self.w, self.flat), (self.b, self.flat),
        ):  # fmt: skip
            _uniform_(p, fan_in, generator)

    def forward(self, laser: torch.Tensor) -> torch.Tensor:
        """laser (B, n_beams) or (members, B, n_beams) → features (members, B, features)."""
        b, m = laser.shape[-2], self.members
        # ranges beyond `clip` read as `clip`, scaled to [0, 1]: the near field matters, and raw
        # ranges (up to 25 m) would drown the few other inputs next to the CNN features
        x = laser.clamp(max=self.clip) * (1.0 / self.clip)
        x = x.unsqueeze(1).expand(b, m, self.n_beams) if laser.dim() == 2 else x.transpose(0, 1)
        if self.pad:  # free space beyond both ends (cover="all")
            x = F.pad(x, (self.pad, self.pad), value=1.0)
        x = torch.relu(F.conv1d(x, self.conv1_w, self.conv1_b, stride=self.S1, groups=m))
        x = torch.relu(F.conv1d(x, self.conv2_w, self.conv2_b, stride=self.S2, groups=m))
        x = x.reshape(b, m, self.flat).transpose(0, 1)
        return torch.relu(torch.baddbmm(self.b, x, self.w))


def _full_cover_pad(n: int, k1: int, s1: int, k2: int, s2: int) -> int:
    """The fewest beams p added at each end so that both convolutions tile n + 2p beams exactly."""
    for p in range(0, 4 * s1 * s2 + 1):
        total = n + 2 * p
        if total >= k1 and (total - k1) % s1 == 0:
            length = (total - k1) // s1 + 1
            if length >= k2 and (length - k2) % s2 == 0:
                return p
    raise ValueError(f"LaserEncoder: no symmetric padding makes the convolutions tile {n} beams")


def sector_bounds(n_beams: int, sectors: int) -> list[int]:
    """Beam index where each of ``sectors`` consecutive sectors starts, and ``n_beams`` at the end:
    ⌊i·n/M⌋ for the first half, mirrored (n − b_{M−i}) for the second, so that reversing the
    beams (a mirrored scene, thesis ch. 6.1) reverses the sectors exactly (n even)."""
    b = [(i * n_beams) // sectors for i in range(sectors + 1)]
    for i in range(sectors // 2 + 1, sectors + 1):
        b[i] = n_beams - b[sectors - i]
    return b


class SectorPool(nn.Module):
    """A parameter-free laser encoder: the nearest range in each of ``sectors`` consecutive
    sectors of the beams, clipped at ``clip`` m and scaled to [0, 1]. Sector boundaries are
    mirror-symmetric (:func:`sector_bounds`). Input (B, n_beams) m → (B, sectors)."""

    def __init__(self, n_beams: int, sectors: int = 30, clip: float = 5.0) -> None:
        super().__init__()
        if not 2 <= sectors <= n_beams:
            raise ValueError(f"SectorPool needs 2 <= sectors <= n_beams ({n_beams}), got {sectors}")
        if not clip > 0:
            raise ValueError(f"SectorPool needs clip > 0 (m), got {clip}")
        bounds = sector_bounds(n_beams, sectors)
        width = max(b - a for a, b in zip(bounds, bounds[1:]))
        # (sectors, width) beam indices, each row padded by repeating its first beam (min unchanged)
        idx = torch.tensor([list(range(a, b)) + [a] * (width - (b - a)) for a, b in zip(bounds, bounds[1:])])
        self.register_buffer("index", idx, persistent=False)  # the ONNX export's gather
        self.sizes = [b - a for a, b in zip(bounds, bounds[1:])]
        self.n_beams, self.sectors, self.clip = n_beams, sectors, float(clip)

    def forward(self, laser: torch.Tensor) -> torch.Tensor:
        # each sector's minimum first, then clipped and scaled (both monotone: the same values as
        # clipping every beam and gathering ``index``, with the work on the sectors alone)
        m = torch.stack([part.amin(-1) for part in torch.split(laser, self.sizes, dim=1)], -1)
        return m.clamp(max=self.clip) * (1.0 / self.clip)


class MLP(nn.Module):
    """``members`` independent MLPs  [obs (, act)] → hidden → hidden → ``out_dim``, stacked.

    Each member is Linear → ReLU → Linear → ReLU → Linear with two hidden layers of width
    ``hidden`` (thesis Fig. 3.6). With ``layout.laser > 0`` each member first encodes the beams
    with its own :class:`LaserEncoder` and reads [features, extras, act] (thesis Fig. 4.3).
    Weights are stacked on a leading member axis and evaluated by :class:`_StackedMLPFn`.

    Shapes: obs (B, layout.obs_dim), act (B, act_dim) → (members, B, out_dim). With
    ``member_inputs=True`` every member reads its own input (the networks of several runs
    stacked, :class:`~alongside.agents.stack.SACStack`): obs (members, B, obs_dim), act
    (members, B, act_dim), and every first layer is a (members, in, hidden) weight.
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
        laser_clip: float = 5.0,
        laser_encoder: str = "cnn",
        generator: torch.Generator,
        member_inputs: bool = False,
        laser_cover: str = "stride",
    ) -> None:
        super().__init__()
        self.layout, self.out_dim, self.act_dim = layout, out_dim, act_dim
        self.hidden, self.members, self.member_inputs = hidden, members, member_inputs
        n, h = members, hidden
        if laser_encoder not in LASER_ENCODERS:
            raise ValueError(f"MLP: laser_encoder={laser_encoder!r}: use one of {list(LASER_ENCODERS)}")
        self.pool: SectorPool | None = None
        # 'none': the beams are in the vector but not read (a meta-agent that leaves the
        # obstacles to its sub-policies); the first layer sees the extras only
        self.skip_laser = layout.laser > 0 and laser_encoder == "none"
        if self.skip_laser:
            self.encoder = None
            fan_in = layout.extra + act_dim
            if fan_in == 0:
                raise ValueError("MLP: laser_encoder='none' with no extra values leaves nothing to read")
            self.w1 = nn.Parameter(torch.empty(fan_in, n * h))
        elif layout.laser > 0 and laser_encoder == "sectors":
            # parameter-free features shared by all members: the shared-input first layer
            self.pool = SectorPool(layout.laser, laser_features, laser_clip)
            self.encoder = None
            fan_in = laser_features + layout.extra + act_dim
            self.w1 = nn.Parameter(torch.empty(fan_in, n * h))
        elif layout.laser > 0:
            self.encoder: LaserEncoder | None = LaserEncoder(
                layout.laser, members, laser_features, clip=laser_clip, generator=generator, cover=laser_cover
            )
            fan_in = laser_features + layout.extra + act_dim
            # Member-specific inputs (each member has its own CNN features): (n, in, H).
            self.w1 = nn.Parameter(torch.empty(n, fan_in, h))
        else:
            self.encoder = None
            fan_in = layout.obs_dim + act_dim
            # Shared input: all members' first layers as one (in, n·H) matrix, one wide matmul.
            self.w1 = nn.Parameter(torch.empty(fan_in, n * h))
        if member_inputs:  # one input per member: per-member first layers
            self.w1 = nn.Parameter(torch.empty(n, fan_in, h))
        self.b1 = nn.Parameter(torch.empty(n, 1, h))
        self.w2 = nn.Parameter(torch.empty(n, h, h))
        self.b2 = nn.Parameter(torch.empty(n, 1, h))
        self.w3 = nn.Parameter(torch.empty(n, h, out_dim))
        self.b3 = nn.Parameter(torch.empty(n, 1, out_dim))
        for p in (self.w1, self.b1):
            _uniform_(p, fan_in, generator)
        for p in (self.w2, self.b2, self.w3, self.b3):
            _uniform_(p, h, generator)
        # Plain dict, not module attributes: nn.Module.__setattr__ is slow on a hot path.
        self._lp: dict[str, Any] = {"epoch": 0, "key": None, "weights": None}

    def mark_updated(self) -> None:
        """Tell the network its weights changed (optimizer step, Polyak average, load).

        Low-precision copies of w1, b1 and w2 are cached between such calls: the critic's
        copies made for the policy loss of one update serve the critic loss of the next one.
        (Fused Adam writes in place without bumping ``Tensor._version``, hence this explicit
        call; the version is checked too, for any other in-place edit.)
        """
        self._lp["epoch"] += 1
        self._lp["key"] = self._lp["weights"] = None

    def _low_precision_weights(self, dtype: torch.dtype) -> tuple[torch.Tensor, ...]:
        lp = self._lp
        key = (dtype, lp["epoch"], self.w1._version, self.b1._version, self.w2._version)
        if lp["key"] != key:
            with torch.no_grad():
                lp["weights"] = (self.w1.to(dtype), self.b1.to(dtype), self.w2.to(dtype))
            lp["key"] = key
        return lp["weights"]

    def forward(
        self,
        obs: torch.Tensor,
        act: torch.Tensor | None = None,
        *,
        frozen: bool = False,
        matmul_dtype: torch.dtype | None = None,
        grad_rows: int | None = None,
    ) -> Any:
        """obs (B, obs_dim), act (B, act_dim) or None → (members, B, out_dim).

        ``frozen=True`` treats the weights as constants: gradients flow to ``act`` only, which
        is what the policy loss needs from the critics (no wasted weight gradients).
        ``matmul_dtype=torch.bfloat16`` runs the first and hidden matmuls in bf16 (see
        :class:`_StackedMLPFn`); None keeps float32. The CNN's convolutions stay float32.
        ``grad_rows=k`` returns ``(out[:, :k], out[:, k:])`` where only the first part is
        differentiable (one pass for a batch whose tail is needed as a constant).
        """
        if self.act_dim and (act is None or act.shape[-1] != self.act_dim):
            raise ValueError(f"MLP expects act of shape (B, {self.act_dim})")
        if self.member_inputs:
            return self._forward_members(obs, act, frozen, matmul_dtype, grad_rows)
        if self.skip_laser:
            x = obs[:, self.layout.laser :]
        elif self.pool is not None:
            laser = obs[:, : self.layout.laser].float()
            x = torch.cat([self.pool(laser).to(obs.dtype), obs[:, self.layout.laser :]], dim=-1)
        elif self.encoder is None:
            x = obs
        else:
            feats = self._encode(obs[:, : self.layout.laser], frozen, grad_rows)  # (n, B, F)
            extra = obs[:, self.layout.laser :]
            x = torch.cat([feats, extra.unsqueeze(0).expand(self.members, *extra.shape)], dim=-1)
        return self._layers(x, act, frozen, matmul_dtype, grad_rows)

    def _encode(self, laser: torch.Tensor, frozen: bool, grad_rows: int | None) -> torch.Tensor:
        """The CNN features (n, B, F) of laser (B, beams) or (n, B, beams); with ``grad_rows=k``
        rows [k, B) are encoded without a backward (constants)."""
        grad = torch.is_grad_enabled() and not frozen
        if grad and grad_rows is not None:
            head, tail = (laser[:grad_rows], laser[grad_rows:]) if laser.dim() == 2 else \
                (laser[:, :grad_rows], laser[:, grad_rows:])
            with torch.no_grad():
                const = self.encoder(tail)
            return torch.cat([self.encoder(head), const], dim=1)
        with torch.set_grad_enabled(grad):
            return self.encoder(laser)

    def _layers(self, x, act, frozen: bool, matmul_dtype, grad_rows):
        """The three stacked layers over the first layer's input x (see :class:`_StackedMLPFn`)."""
        weights = (self.w1, self.b1, self.w2, self.b2, self.w3, self.b3)
        if frozen:
            weights = tuple(w.detach() for w in weights)
        act = act if self.act_dim else None
        lp = (None,) * 3 if matmul_dtype is None else self._low_precision_weights(matmul_dtype)
        return _StackedMLPFn.apply(x, act, *weights, matmul_dtype, grad_rows, *lp)

    def _forward_members(self, obs, act, frozen, matmul_dtype, grad_rows):
        """forward() with one input per member: obs (n, B, obs_dim), act (n, B, act_dim)."""
        n, laser_n = self.members, self.layout.laser
        if obs.dim() != 3 or obs.shape[0] != n:
            raise ValueError(f"MLP(member_inputs=True) expects obs of shape ({n}, B, obs_dim), got {tuple(obs.shape)}")
        if self.skip_laser:
            x = obs[..., laser_n:]
        elif self.pool is not None:
            laser = obs[..., :laser_n].float()
            feats = self.pool(laser.reshape(-1, laser_n)).view(n, obs.shape[1], -1)
            x = torch.cat([feats.to(obs.dtype), obs[..., laser_n:]], dim=-1)
        elif self.encoder is None:
            x = obs
        else:
            x = torch.cat([self._encode(obs[..., :laser_n], frozen, grad_rows), obs[..., laser_n:]], dim=-1)
        return self._layers(x, act, frozen, matmul_dtype, grad_rows)
