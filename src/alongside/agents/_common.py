"""Machinery shared by the agents: seeding, space checks, precision choice, optimizers."""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

from .networks import ObsLayout

Seed = int | np.random.Generator


def field(default: Any, help: str) -> Any:  # noqa: A002 - "help" is what argparse calls it
    """A dataclass field whose one-line ``help`` the CLI can show (``metadata["help"]``)."""
    return dataclasses.field(default=default, metadata={"help": help})


def spawn_torch_generators(
    seed: Seed, n: int, device: torch.device
) -> list[torch.Generator]:
    """``n`` independent torch generators split from one seed (numpy SeedSequence.spawn).

    ``seed`` may be an int or a numpy Generator (one int is drawn from it). Separate streams
    for init, acting and updating keep e.g. an evaluation call from shifting the update noise.
    """
    if isinstance(seed, np.random.Generator):
        seed = int(seed.integers(0, 2**63))
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(
            f"seed must be an int or a numpy.random.Generator, got {type(seed).__name__}"
        )
    gens = []
    for child in np.random.SeedSequence(int(seed)).spawn(n):
        g = torch.Generator(device=device)
        g.manual_seed(int(child.generate_state(1, np.uint64)[0]))
        gens.append(g)
    return gens


def numpy_generator(seed: Seed, key: int) -> np.random.Generator:
    """A numpy generator for stream ``key`` split from ``seed`` (for ε-greedy draws)."""
    if isinstance(seed, np.random.Generator):
        return np.random.default_rng(seed.integers(0, 2**63))
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(key,)))


def check_obs_space(obs_space: Any, layout: ObsLayout | None, who: str) -> ObsLayout:
    if not isinstance(obs_space, spaces.Box) or len(obs_space.shape) != 1:
        raise ValueError(f"{who}: obs_space must be a 1-D gymnasium.spaces.Box, got {obs_space!r}")
    obs_dim = obs_space.shape[0]
    if layout is None:
        return ObsLayout(extra=obs_dim)
    if layout.obs_dim != obs_dim:
        raise ValueError(
            f"{who}: layout {layout} describes {layout.obs_dim} values but obs_space has "
            f"{obs_dim}; fix ObsLayout(laser=..., extra=...) so that laser + extra = {obs_dim}"
        )
    return layout


@functools.cache
def _cpu_has_fast_bf16() -> bool:
    """True when the CPU multiplies bfloat16 natively (AMX or AVX512-BF16, Linux flags)."""
    try:
        with open("/proc/cpuinfo") as f:
            flags = f.read()
    except OSError:
        return False
    return "amx_bf16" in flags or "avx512_bf16" in flags


def resolve_matmul_dtype(name: str, device: torch.device) -> torch.dtype | None:
    """Config string → dtype of the wide first-layer matmul (None: plain float32)."""
    if name == "float32":
        return None
    if name == "bfloat16":
        return torch.bfloat16
    # "auto": bfloat16 only where it is measured faster (CPU with native bf16, docs/agents.md).
    return torch.bfloat16 if device.type == "cpu" and _cpu_has_fast_bf16() else None


def adam(params: list[torch.Tensor], lr: float, device: torch.device) -> torch.optim.Adam:
    """Adam (thesis Table 3.1) with the fused kernel: one call updates every tensor."""
    return torch.optim.Adam(params, lr=lr, fused=device.type in ("cpu", "cuda"))


def soft_update_(target: list[torch.Tensor], online: list[torch.Tensor], tau: float) -> None:
    """Polyak averaging θ̄ ← τ θ + (1 − τ) θ̄ on every tensor in one foreach call."""
    with torch.no_grad():
        torch._foreach_lerp_(target, online, tau)


def as_obs_tensor(obs: Any, obs_dim: int, device: torch.device, who: str) -> torch.Tensor:
    a = np.asarray(obs, dtype=np.float32)
    if a.ndim != 2 or a.shape[1] != obs_dim:
        raise ValueError(
            f"{who}.act: obs must have shape (B, {obs_dim}), got {a.shape}; "
            "pass obs[None] for a single observation"
        )
    return torch.from_numpy(a).to(device)


def check_config_fields(cfg: Any, rules: dict[str, tuple[Any, str]]) -> None:
    """Raise ValueError naming the first field whose value breaks its rule, and the fix."""
    name = type(cfg).__name__
    for fname, (ok, fix) in rules.items():
        value = getattr(cfg, fname)
        if not ok(value):
            raise ValueError(f"{name}.{fname}={value!r} is invalid: {fix}")


def is_pos(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0


def is_pos_int(x: Any) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, bool) and x >= 1
