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

__all__ = ["Batch", "ReplayBuffer", "NStepWriter"]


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
    steps: torch.Tensor | None = None
    """(B,) float32 ≥ 1: the env steps a transition spans (n-step returns, :class:`NStepWriter`):
    ``rew`` is the discounted sum of their rewards, ``next_obs`` the state after the last, and
    the target bootstraps with γ^steps. None: one step each."""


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
        self.steps = np.ones(n, np.float32)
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
        steps: np.ndarray | None = None,
    ) -> None:
        """Store N transitions, one per env (leading axis N).

        Shapes: obs, next_obs (N, obs_dim); act (N, act_dim) or (N,) for Discrete;
        rew, terminated, truncated (N,). ``next_obs`` must be the true s_{t+1}. ``steps`` (N,):
        the env steps each transition spans (n-step returns; None: one each).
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
            "steps": (np.ones(max(n, 0)) if steps is None else np.asarray(steps), (n,)),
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
        self.steps[idx] = expected["steps"][0]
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
            t(self.terminated), t(self.truncated), t(self.steps),
        )  # fmt: skip

    _ARRAYS = ("obs", "act", "rew", "next_obs", "terminated", "truncated", "steps")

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
            if k == "steps" and k not in sd:  # saved before n-step returns: one step each
                self.steps[:size] = 1.0
                continue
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


class NStepWriter:
    """n-step returns (Sutton & Barto §7.1; Rainbow, DrQ-v2) in front of a :class:`ReplayBuffer`.

    Takes the one-step transitions of ``num_envs`` worlds, step by step, and stores for each step t
    the transition (s_t, a_t, Σ_{i<k} γ^i r_{t+i}, s_{t+k}, terminated, truncated, k) with k = n,
    or fewer where the episode ended first (then s_{t+k} is its last state; a terminated episode's
    transitions do not bootstrap, a truncated one's do from its true final observation). So each
    transition reaches the buffer n − 1 steps after it happened, or when its episode ends. ``n =
    1`` stores every transition as it comes. The targets discount the bootstrap by γ^k
    (``Batch.steps``); the transitions are off-policy for k > 1 (no correction), the usual
    trade of a little bias for values that propagate n times faster.

    :meth:`state_dict` holds the transitions waiting for their n steps; a resumed run restores
    them and, since its episodes restart, :meth:`flush` stores them as cut where they stopped.
    """

    def __init__(self, buffer: ReplayBuffer, n: int, gamma: float, num_envs: int) -> None:
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"NStepWriter n must be an int >= 1, got {n!r}")
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"NStepWriter gamma must lie in [0, 1], got {gamma!r}")
        self.buffer, self.n, self.gamma, self.num_envs = buffer, int(n), float(gamma), int(num_envs)
        # per world: the obs, act and reward of each step still waiting, oldest first
        self.pending: list[list[tuple[np.ndarray, np.ndarray, float]]] = [[] for _ in range(self.num_envs)]
        self.last_next: list[np.ndarray | None] = [None] * self.num_envs  # s_{t+1} of each world's last step

    def __len__(self) -> int:
        return len(self.buffer)

    def add(self, obs, act, rew, next_obs, terminated, truncated) -> None:
        """One step of every world (leading axis ``num_envs``); arguments as :meth:`ReplayBuffer.add`."""
        if self.n == 1:
            self.buffer.add(obs, act, rew, next_obs, terminated, truncated)
            return
        obs, act, next_obs = np.asarray(obs, np.float32), np.asarray(act), np.asarray(next_obs, np.float32)
        rew, terminated, truncated = np.asarray(rew), np.asarray(terminated, bool), np.asarray(truncated, bool)
        if obs.shape[0] != self.num_envs:
            raise ValueError(f"NStepWriter.add: got {obs.shape[0]} worlds, built for {self.num_envs}")
        out: list[tuple] = []
        for e in range(self.num_envs):
            p = self.pending[e]
            p.append((obs[e], act[e], float(rew[e])))
            self.last_next[e] = next_obs[e]
            if terminated[e] or truncated[e]:
                out += self._emit(e, range(len(p)), bool(terminated[e]), bool(truncated[e]))
                p.clear()
            elif len(p) == self.n:
                out += self._emit(e, [0], False, False)
                p.pop(0)
        self._store(out)

    def flush(self) -> None:
        """Store every waiting transition as if its episode were cut now (truncated: the target
        bootstraps from the world's last state)."""
        out: list[tuple] = []
        for e, p in enumerate(self.pending):
            if p:
                out += self._emit(e, range(len(p)), False, True)
                p.clear()
        self._store(out)

    def _emit(self, e: int, starts, terminated: bool, truncated: bool) -> list[tuple]:
        p, rows = self.pending[e], []
        for j in starts:
            k = len(p) - j
            ret = sum(self.gamma ** i * p[j + i][2] for i in range(k))
            rows.append((p[j][0], p[j][1], ret, self.last_next[e], float(terminated),
                         float(truncated and j == len(p) - 1), float(k)))
        return rows

    def _store(self, rows: list[tuple]) -> None:
        if rows:
            o, a, r, o2, term, trunc, k = zip(*rows)
            self.buffer.add(np.stack(o), np.stack(a), np.asarray(r, np.float32), np.stack(o2),
                            np.asarray(term, np.float32), np.asarray(trunc, np.float32), np.asarray(k, np.float32))

    def state_dict(self) -> dict[str, Any]:
        """The waiting transitions: per world, stacked obs / act / rew and the last next_obs."""
        sd: dict[str, Any] = {"n": self.n, "worlds": []}
        for p, nxt in zip(self.pending, self.last_next):
            sd["worlds"].append({} if not p else {"obs": np.stack([q[0] for q in p]), "act": np.stack([q[1] for q in p]),
                                                  "rew": np.asarray([q[2] for q in p], np.float64), "next": nxt})
        return sd

    def load_state_dict(self, sd: dict[str, Any]) -> None:
        if int(sd["n"]) != self.n or len(sd["worlds"]) != self.num_envs:
            raise ValueError(f"NStepWriter.load_state_dict: saved n={int(sd['n'])} over {len(sd['worlds'])} worlds, "
                             f"this writer n={self.n} over {self.num_envs}; resume with the saved settings")
        for e, w in enumerate(sd["worlds"]):
            self.pending[e] = [] if not w else [(np.asarray(o), np.asarray(a), float(r))
                                                for o, a, r in zip(w["obs"], w["act"], w["rew"])]
            self.last_next[e] = None if not w else np.asarray(w["next"])
