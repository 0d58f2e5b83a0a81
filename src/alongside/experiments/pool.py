"""Run a reproduction's independent training tasks, in worker processes when ``jobs`` > 1."""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor

__all__ = ["run_tasks"]


def run_tasks(fn: Callable[[tuple], str], tasks: list[tuple], jobs: int) -> None:
    """Call ``fn`` on every task and print the line it returns; ``jobs`` processes at once
    (spawned, so each worker starts with its own torch and numba thread settings). ``fn`` must
    be a module-level function."""
    if jobs == 1 or len(tasks) <= 1:
        for t in tasks:
            print(fn(t), flush=True)
        return
    with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), mp_context=mp.get_context("spawn")) as pool:
        for msg in pool.map(fn, tasks):
            print(msg, flush=True)
