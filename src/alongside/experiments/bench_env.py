"""``alongside bench env``: env-steps/s of the batch-native vector envs (autoreset included)
under random actions, per step procedure and batch size."""

from __future__ import annotations

import time

import numba
import numpy as np

from alongside.envs.navigation import NavigationVectorEnv

__all__ = ["run"]


def _rate(env: NavigationVectorEnv, actions: np.ndarray, min_time: float, repeats: int = 3) -> float:
    env.reset(seed=0)
    env.step(actions[0])  # warm-up
    best = 0.0
    for _ in range(repeats):
        steps, i, start = 0, 0, time.perf_counter()
        while True:
            env.step(actions[i % len(actions)])
            steps += env.num_envs
            i += 1
            elapsed = time.perf_counter() - start
            if elapsed >= min_time:
                break
        best = max(best, steps / elapsed)
    return best


def run(quick: bool = False, threads: int | None = None) -> dict:
    """Navigation env (nav-train, speed C) with stc, odometry and fixed at B = 1, 64 (and 1024)."""
    min_time = 0.3 if quick else 1.5
    max_threads = numba.config.NUMBA_NUM_THREADS
    thread_counts = sorted({1, min(threads or max_threads, max_threads)})
    rows = []
    rng = np.random.default_rng(0)
    for step in ("stc", "odometry", "fixed"):
        for batch in (1, 64) if quick else (1, 64, 1024):
            env = NavigationVectorEnv(num_envs=batch, map="nav-train", speed="C", step=step)
            actions = rng.uniform(-1, 1, (64, batch, 2)).astype(np.float32)
            for t in thread_counts:
                numba.set_num_threads(t)
                rows.append({"env": "navigation", "step": step, "batch": batch, "threads": t,
                             "env_steps_per_s": _rate(env, actions, min_time)})
    numba.set_num_threads(max_threads)
    return {"benchmark": "env", "rows": rows}
