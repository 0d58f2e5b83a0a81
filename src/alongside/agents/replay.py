"""Preallocated ring replay buffer shared by SAC and Double DQN.

``terminated`` and ``truncated`` are stored apart (STYLE #4): the critic target stops bootstrapping
only on termination (a true terminal state, e.g. a collision); an episode cut by the step limit
(truncation) still bootstraps from ``next_obs``, which must be the real s_{t+1} (the final
observation, not the reset observation of a vector env's autoreset).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch
from gymnasium import spaces

__all__ = ["Batch", "ReplayBuffer"]


class Batch(NamedTuple):
    """A sampled minibatch of B transitions (torch tensors on the buffer's device)."""

    obs: torch.Tensor
    """(B, obs_dim) float32, s_t."""
    act: torch.Tensor
    """(B, act_dim) float32 for a Box action space, (B,) int64 for a Discrete one."""
    rew: torch.Tensor
    """(B,) float32, r_t."""
    next_obs: torch.Tensor
    """(B, obs_dim) float32, s_{t+1} (the true final observation on truncation)."""
    terminated: torch.Tensor
    """(B,) float32 in {0, 1}: s_{t+1} is terminal, the target does not bootstrap."""
    truncated: torch.Tensor
    """(B,) float32 in {0, 1}: the episode was cut by a time limit; the target bootstraps."""


class ReplayBuffer:
    """Ring buffer of ``capacity`` transitions in preallocated numpy arrays.

    Args:
        obs_space: ``Box`` of shape (obs_dim,).
        act_space: ``Box`` of shape (act_dim,) or ``Discrete``.
        capacity: number of transitions kept (thesis Table 3.1: 100,000); the oldest are
            overwritten first.
        rng: seeded ``numpy.random.Generator`` that draws the sample indices (never the global
            RNG); its state is part of :meth:`state_dict`.
        device: torch device of the sampled tensors.
    """

    def __init__(
        self,
        obs_space: spaces.Box,
        act_space: spaces.Box | spaces.Discrete,
        capacity: int = 100_000,
        *,
        rng: np.random.Generator,
        device: str | torch.device = "cpu",
    ) -> None:
        if not isinstance(obs_space, spaces.Box) or len(obs_space.shape) != 1:
            raise ValueError(
                f"ReplayBuffer obs_space must be a 1-D gymnasium.spaces.Box, got {obs_space!r}"
            )
        if isinstance(act_space, spaces.Box) and len(act_space.shape) == 1:
            act_shape: tuple[int, ...] = act_space.shape
            act_dtype: type = np.float32
        elif isinstance(act_space, spaces.Discrete):
            act_shape, act_dtype = (), np.int64
        else:
            raise ValueError(
                "ReplayBuffer act_space must be a 1-D gymnasium.spaces.Box or a Discrete, "
                f"got {act_space!r}"
            )
        if not isinstance(capacity, (int, np.integer)) or capacity < 1:
            raise ValueError(f"ReplayBuffer capacity must be an int >= 1, got {capacity!r}")
        if not isinstance(rng, np.random.Generator):
            raise ValueError(
                "ReplayBuffer rng must be a numpy.random.Generator, e.g. "
                f"np.random.default_rng(seed); got {type(rng).__name__}"
            )
        self.capacity = int(capacity)
        self.rng = rng
        self.device = torch.device(device)
        n, d = self.capacity, obs_space.shape[0]
        # np.zeros reserves virtual memory only; pages are committed as the buffer fills.
        self.obs = np.zeros((n, d), np.float32)
        self.next_obs = np.zeros((n, d), np.float32)
        self.act = np.zeros((n, *act_shape), act_dtype)
        self.rew = np.zeros(n, np.float32)
        self.terminated = np.zeros(n, np.float32)
        self.truncated = np.zeros(n, np.float32)
        self.pos = 0  # next slot to write
        self.size = 0  # number of valid transitions

    def __len__(self) -> int:
        return self.size

    def add(
        self,
        obs: np.ndarray,
        act: np.ndarray,
        rew: np.ndarray,
        next_obs: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
    ) -> None:
        """Store N transitions, one per env (leading axis N).

        Shapes: obs, next_obs (N, obs_dim); act (N, act_dim) or (N,) for Discrete;
        rew, terminated, truncated (N,). ``next_obs`` must be the true s_{t+1}.
        """
        obs = np.asarray(obs, np.float32)
        n = obs.shape[0] if obs.ndim == 2 else -1
        expected = {
            "obs": (obs, (n, *self.obs.shape[1:])),
            "act": (np.asarray(act), (n, *self.act.shape[1:])),
            "rew": (np.asarray(rew), (n,)),
            "next_obs": (np.asarray(next_obs), (n, *self.obs.shape[1:])),
            "terminated": (np.asarray(terminated), (n,)),
            "truncated": (np.asarray(truncated), (n,)),
        }
        for name, (arr, shape) in expected.items():
            if n < 0 or arr.shape != shape:
                raise ValueError(
                    f"ReplayBuffer.add: {name} has shape {arr.shape}, expected {shape} with a "
                    "leading axis of N envs (pass x[None] for a single env)"
                )
        if n > self.capacity:
            raise ValueError(
                f"ReplayBuffer.add: {n} transitions exceed capacity {self.capacity}; "
                "raise the capacity or add fewer at once"
            )
        idx = (self.pos + np.arange(n)) % self.capacity
        self.obs[idx] = obs
        self.act[idx] = expected["act"][0]
        self.rew[idx] = expected["rew"][0]
        self.next_obs[idx] = expected["next_obs"][0]
        self.terminated[idx] = expected["terminated"][0]
        self.truncated[idx] = expected["truncated"][0]
        self.pos = (self.pos + n) % self.capacity
        self.size = min(self.size + n, self.capacity)

    def sample(self, batch_size: int) -> Batch:
        """Draw ``batch_size`` transitions uniformly with replacement (from ``self.rng``)."""
        if self.size == 0:
            raise ValueError("ReplayBuffer.sample: the buffer is empty; add transitions first")
        if batch_size < 1:
            raise ValueError(f"ReplayBuffer.sample: batch_size must be >= 1, got {batch_size}")
        idx = self.rng.integers(0, self.size, size=batch_size)

        on_cpu = self.device.type == "cpu"

        def t(a: np.ndarray) -> torch.Tensor:
            x = torch.from_numpy(a[idx])
            return x if on_cpu else x.to(self.device)

        return Batch(
            t(self.obs), t(self.act), t(self.rew), t(self.next_obs),
            t(self.terminated), t(self.truncated),
        )  # fmt: skip

    _ARRAYS = ("obs", "act", "rew", "next_obs", "terminated", "truncated")

    def state_dict(self) -> dict[str, Any]:
        """The filled part of the arrays (numpy views, not copies), the write position and the
        sampling RNG state: everything needed to resume a run with its buffer.

        Save with ``np.savez`` or, wrapped with ``torch.from_numpy``, inside a torch checkpoint
        (loadable with ``torch.load(..., weights_only=True)``).
        """
        sd: dict[str, Any] = {k: getattr(self, k)[: self.size] for k in self._ARRAYS}
        sd.update(pos=self.pos, size=self.size, capacity=self.capacity)
        sd["rng_state"] = self.rng.bit_generator.state
        return sd

    def load_state_dict(self, sd: dict[str, Any]) -> None:
        """Restore :meth:`state_dict` (arrays may be numpy arrays or CPU torch tensors)."""
        if int(sd["capacity"]) != self.capacity:
            raise ValueError(
                f"ReplayBuffer.load_state_dict: saved capacity {int(sd['capacity'])} != "
                f"{self.capacity}; build the buffer with the saved capacity"
            )
        size = int(sd["size"])
        for k in self._ARRAYS:
            a = np.asarray(sd[k])
            dst = getattr(self, k)
            if a.shape != (size, *dst.shape[1:]):
                raise ValueError(
                    f"ReplayBuffer.load_state_dict: {k} has shape {a.shape}, expected "
                    f"{(size, *dst.shape[1:])}; the buffer's spaces differ from the saved ones"
                )
            dst[:size] = a
        self.size, self.pos = size, int(sd["pos"])
        self.rng.bit_generator.state = sd["rng_state"]
