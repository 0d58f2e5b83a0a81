"""Learner throughput benchmark: SAC gradient updates per second, ours against SB3.

Every case draws minibatches of 128 from a replay buffer filled with 2,000 random transitions
and runs full SAC updates (sampling included, as SB3's ``train`` includes it). The cases run
interleaved in short chunks, round after round, in one process, and each row reports the
median over rounds, so that a neighbour's burst of CPU use on a shared machine hits every case
alike. Warm-up updates are excluded. On a shared 2-core machine pass ``threads=1``: two OpenMP
threads stall whenever a neighbour holds the other core (docs/agents.md).

Rows: ``sac-v1`` and ``sac-v2`` (default :class:`~alongside.agents.SACConfig`) on
``nav-mlp`` (obs 14), ``nav-mlp-64`` (the same with two hidden layers of 64, ``bench train``'s
navigation learner), ``attend-mlp`` (obs 667) and ``attend-cnn`` (662 beams through the
1D CNN + 5 extras); ``sb3-sac`` (Stable-Baselines3 ``SAC("MlpPolicy")``, net_arch [256, 256])
on ``attend-mlp`` and ``nav-mlp``. ``ratio_vs_sb3_attend_mlp`` = sac-v2 ÷ sb3-sac on
attend-mlp: the median over rounds of the ratio of the two, run back to back in each round.

Stacked rows (``runs`` > 1): ``STACK_RUNS`` runs of sac-v1 as one :class:`~alongside.agents.SACStack`
(each with its own buffer), ``updates_per_s`` summed over the runs; ``stack_ratio`` = that ÷ the
same network's one-run row (``runs`` 1), per net.

Run: ``python -m alongside.bench.learn [--quick] [--threads T]`` (prints JSON).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

from alongside.agents import SAC, ObsLayout, ReplayBuffer, SACConfig, SACStack

__all__ = ["run"]

BATCH = 128
ACT_DIM = 2
BUFFER = 2_000
# net → (obs dim, layout, hidden width)
NETS: dict[str, tuple[int, ObsLayout | None, int]] = {
    "nav-mlp": (14, None, 256),
    "nav-mlp-64": (14, None, 64),  # the navigation learner of `bench train` (two hidden layers of 64)
    "attend-mlp": (667, None, 256),
    "attend-cnn": (667, ObsLayout(laser=662, extra=5), 256),
}


def _random_transitions(obs_dim: int, n: int, seed: int) -> tuple[np.ndarray, ...]:
    g = np.random.default_rng(seed)
    obs = g.uniform(0.0, 5.0, (n, obs_dim)).astype(np.float32)  # laser-like ranges
    next_obs = g.uniform(0.0, 5.0, (n, obs_dim)).astype(np.float32)
    act = g.uniform(-1.0, 1.0, (n, ACT_DIM)).astype(np.float32)
    rew = g.normal(size=n).astype(np.float32)
    terminated = (g.random(n) < 0.01).astype(np.float32)
    return obs, act, rew, next_obs, terminated, np.zeros(n, np.float32)


def _filled_buffer(obs_space, act_space, seed: int) -> ReplayBuffer:
    """A replay buffer of BUFFER random transitions (sampler seeded ``seed``, data ``seed`` + 1)."""
    buf = ReplayBuffer(obs_space, act_space, BUFFER, rng=np.random.default_rng(seed))
    buf.add(*_random_transitions(obs_space.shape[0], BUFFER, seed=1 + seed))
    return buf


def _ours(variant: str, net: str, matmul_dtype: str = "auto") -> Callable[[int], None]:
    obs_dim, layout, hidden = NETS[net]
    obs_space = spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
    act_space = spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)
    cfg = SACConfig(variant=variant, hidden=hidden, matmul_dtype=matmul_dtype)
    agent = SAC(obs_space, act_space, cfg, layout=layout, seed=0)
    buf = _filled_buffer(obs_space, act_space, 0)

    def updates(n: int) -> None:
        for _ in range(n):
            agent.update(buf.sample(BATCH))

    return updates


STACK_RUNS = 8


def _stacked(variant: str, net: str, runs: int, matmul_dtype: str = "auto") -> Callable[[int], None]:
    obs_dim, layout, hidden = NETS[net]
    obs_space = spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
    act_space = spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)
    cfg = SACConfig(variant=variant, hidden=hidden, matmul_dtype=matmul_dtype)
    stack = SACStack([SAC(obs_space, act_space, cfg, layout=layout, seed=s) for s in range(runs)])
    bufs = [_filled_buffer(obs_space, act_space, s) for s in range(runs)]

    def updates(n: int) -> None:  # n stacked updates = n · runs run-updates
        for _ in range(n):
            stack.update([b.sample(BATCH) for b in bufs])

    return updates


def _sb3(net: str) -> Callable[[int], None]:
    import gymnasium as gym
    from stable_baselines3 import SAC as SB3SAC
    from stable_baselines3.common.logger import Logger

    obs_dim = NETS[net][0]

    class _Dummy(gym.Env):
        observation_space = spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
        action_space = spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)

        def reset(self, *, seed=None, options=None):
            return np.zeros(obs_dim, np.float32), {}

        def step(self, action):
            return np.zeros(obs_dim, np.float32), 0.0, False, False, {}

    model = SB3SAC(
        "MlpPolicy", _Dummy(), batch_size=BATCH, policy_kwargs=dict(net_arch=[256, 256]),
        learning_starts=0, buffer_size=BUFFER, device="cpu", seed=0,
    )  # fmt: skip
    model.set_logger(Logger(None, []))  # no output: configure(None, ...) would make a folder in /tmp
    obs, act, rew, next_obs, term, _ = _random_transitions(obs_dim, BUFFER, seed=1)
    for i in range(BUFFER):
        model.replay_buffer.add(obs[i : i + 1], next_obs[i : i + 1], act[i : i + 1],
                                rew[i : i + 1], term[i : i + 1], [{}])  # fmt: skip

    def updates(n: int) -> None:
        model.train(gradient_steps=n, batch_size=BATCH)

    return updates


def run(quick: bool = False, threads: int | None = None) -> dict[str, Any]:
    """Measure updates/s for every case; returns the JSON-able result (see module docstring).

    ``threads``: torch intra-op threads for the run (restored afterwards); None keeps the
    current setting. ``quick`` keeps the whole run under a minute on 2 cores.
    """
    previous = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(threads)
    try:
        t = torch.get_num_threads()
        cases: dict[tuple[str, str], Callable[[int], None]] = {}
        for net in NETS:
            for variant in ("v1", "v2"):
                cases[(f"sac-{variant}", net)] = _ours(variant, net)
        for net in ("nav-mlp", "nav-mlp-64", "attend-cnn"):
            cases[(f"sac-v1-stack{STACK_RUNS}", net)] = _stacked("v1", net, STACK_RUNS)
        try:
            for net in ("attend-mlp", "nav-mlp"):
                cases[("sb3-sac", net)] = _sb3(net)
        except ImportError:  # stable-baselines3 is a dev extra; its rows are then missing
            pass
        warmup, chunk, rounds = (5, 6, 8) if quick else (20, 20, 15)
        for fn in cases.values():
            fn(warmup)
        ours_key, sb3_key = ("sac-v2", "attend-mlp"), ("sb3-sac", "attend-mlp")
        rates: dict[tuple[str, str], list[float]] = {k: [] for k in cases}
        paired: list[float] = []
        for i in range(rounds):
            order = [k for k in cases if k not in (ours_key, sb3_key)]
            pair = [ours_key, sb3_key] if sb3_key in cases else [ours_key]
            order += pair if i % 2 == 0 else pair[::-1]  # the compared pair runs back to back
            for key in order:
                runs = STACK_RUNS if "-stack" in key[0] else 1
                n = max(1, chunk // runs)  # stacked updates: chunk run-updates, as the other rows
                start = time.perf_counter()
                cases[key](n)
                rates[key].append(n * runs / (time.perf_counter() - start))
            if sb3_key in cases:
                paired.append(rates[ours_key][-1] / rates[sb3_key][-1])
    finally:
        torch.set_num_threads(previous)

    rows = [
        {"impl": impl.split("-stack")[0], "net": net, "hidden": NETS[net][2], "batch": BATCH, "threads": t,
         "runs": STACK_RUNS if "-stack" in impl else 1, "updates_per_s": round(statistics.median(r), 1)}
        for (impl, net), r in rates.items()
    ]  # fmt: skip
    one = {(r["impl"], r["net"]): r["updates_per_s"] for r in rows if r["runs"] == 1}
    stack_ratio = {r["net"]: round(r["updates_per_s"] / one[(r["impl"], r["net"])], 2)
                   for r in rows if r["runs"] > 1 and (r["impl"], r["net"]) in one}
    # Median of the per-round ratios of the back-to-back pair: a neighbour's burst of CPU use
    # hits both members of a pair alike, so this is steadier than a ratio of medians.
    ratio = round(statistics.median(paired), 2) if paired else None
    return {"benchmark": "learn", "rows": rows, "ratio_vs_sb3_attend_mlp": ratio, "stack_runs": STACK_RUNS,
            "stack_ratio": stack_ratio}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short run (< 1 min)")
    parser.add_argument("--threads", type=int, default=None, help="torch threads")
    args = parser.parse_args()
    print(json.dumps(run(quick=args.quick, threads=args.threads), indent=2))
