"""What the reproductions share: running their independent training tasks (in worker processes
when ``jobs`` > 1) and adding up their wall time over calls."""

from __future__ import annotations

import json
import multiprocessing as mp
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from alongside.experiments.checkpoint import atomic_write_json

__all__ = ["run_tasks", "add_wall_time", "check_preset", "check_run_folder", "runs_git"]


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


def add_wall_time(path: Path, start: float) -> float:
    """Add the seconds since ``start`` (``time.perf_counter``) to the total kept in ``path``
    (``{"wall_s": ...}``, written atomically) and return the new total: the wall time of all
    calls into one results folder, a resumed run counted once."""
    previous = json.loads(path.read_text())["wall_s"] if path.exists() else 0.0
    wall = previous + time.perf_counter() - start
    atomic_write_json(path, {"wall_s": wall}, indent=None)
    return wall


def check_preset(presets: dict, name: str, seeds: int = 1, jobs: int = 1):
    """The named preset of a reproduction, with its --seeds and --jobs checked."""
    if name not in presets:
        raise ValueError(f"--preset {name!r} is unknown. Fix: use one of {sorted(presets)}.")
    if seeds < 1 or jobs < 1:
        raise ValueError("--seeds and --jobs must be ≥ 1.")
    return presets[name]


def check_run_folder(folder: Path, want, ignore: tuple[str, ...] = ()) -> None:
    """Refuse to reuse a run folder trained with other settings than ``want`` (a config
    dataclass; fields in ``ignore`` may differ): another preset or seed in the same --out."""
    import dataclasses

    path = Path(folder) / "config.json"
    if not path.exists():
        return
    have = json.loads(path.read_text())
    # a field the saved config lacks was added later: the run was made with its default
    defaults = {f.name: f.default for f in dataclasses.fields(want) if f.default is not dataclasses.MISSING}
    diff = {k: (have.get(k, defaults.get(k)), v) for k, v in dataclasses.asdict(want).items()
            if k not in ignore and have.get(k, defaults.get(k)) != v}
    if diff:
        raise ValueError(f"{path}: this run was made with other settings {diff} (another preset?). "
                         "Fix: use a new --out, or remove the folder.")


def runs_git(out: Path) -> list[str]:
    """The revisions the runs under ``out/runs`` were trained at (a report may be redrawn later
    from the same runs)."""
    return sorted({json.loads(m.read_text()).get("git", "unknown") for m in (Path(out) / "runs").glob("*/meta.json")})
