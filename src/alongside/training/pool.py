"""What the reproductions share: running their independent training tasks (in worker processes
when ``jobs`` > 1, or as Ray tasks), retrying and reporting the ones that fail, and adding up
their wall time over calls."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import time
import types
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager, suppress
from pathlib import Path

from alongside.training.checkpoint import atomic_write_json
from alongside.training.process import Stopped, TrainingInterrupted

__all__ = ["run_tasks", "stack_runs", "STACK", "use_executor", "EXECUTORS", "FAILED", "add_wall_time", "wall_clock", "check_preset", "check_run_folder",
           "runs_git"]


# Runs per stacked learner in a reproduction's worker (``--stack``): beyond ~4 the stacked update
# gains little more per run on one core (docs/agents.md), and fewer, longer tasks balance worse.
STACK = 4

# How long a stopped grid waits for its workers' runs to checkpoint before it kills them (a step
# and a checkpoint of the largest run take seconds)
STOP_GRACE_S = 120.0


def stack_runs(runs: list, key: Callable, size: int) -> list[list]:
    """``runs`` cut into stacks of at most ``size`` neighbours with equal ``key(run)`` (the
    order kept: a row's seeds side by side stack first). ``size`` 1: one run per stack."""
    if not isinstance(size, int) or size < 1:
        raise ValueError(f"--stack {size!r}: must be a whole number ≥ 1 (1: every run alone).")
    stacks: list[list] = []
    open_: dict = {}
    for run in runs:
        k = key(run)
        if k in open_ and len(open_[k]) < size:
            open_[k].append(run)
        else:
            open_[k] = [run]
            stacks.append(open_[k])
    return stacks


# Where run_tasks sends its tasks: set for a whole reproduction (or `reproduce all`) by
# :func:`use_executor`; failed tasks of every call are gathered in ``FAILED``.
_EXECUTOR = {"kind": "local", "address": None, "retries": 1}
FAILED: list[str] = []
EXECUTORS = ("local", "ray")


@contextmanager
def use_executor(kind: str = "local", address: str | None = None, retries: int = 1):
    """Run every :func:`run_tasks` inside the block on ``kind``: ``"local"`` (a process pool of
    ``jobs`` workers) or ``"ray"`` (one Ray task per run, with its CPU request, on the cluster
    at ``address``; None: a local Ray instance sized to this machine's cores). A failed task is
    retried ``retries`` times (on Ray also when its worker process dies), then reported in
    ``FAILED``; it never stops the other tasks."""
    if kind not in EXECUTORS:
        raise ValueError(f"--executor {kind!r}: unknown. Fix: use one of {list(EXECUTORS)}.")
    if address is not None and kind != "ray":
        raise ValueError(f"--ray-address {address}: only --executor ray reaches a cluster. Fix: add --executor ray, "
                         "or leave --ray-address out.")
    if address is not None and not str(address).strip():
        raise ValueError("--ray-address '': an empty address. Fix: give ray://HOST:10001 or auto, or leave it out "
                         "for a local Ray instance.")
    if kind == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ValueError("--executor ray: Ray is not installed. Fix: pip install 'alongside[ray]' "
                             "(or use --executor local).") from None
    saved = dict(_EXECUTOR)
    _EXECUTOR.update(kind=kind, address=address, retries=int(retries))
    try:
        yield
    finally:
        _EXECUTOR.clear()
        _EXECUTOR.update(saved)
        if kind == "ray":
            import ray

            if ray.is_initialized():
                ray.shutdown()


def run_tasks(fn: Callable[[tuple], str], tasks: list[tuple], jobs: int, cpus: int = 1) -> list[str]:
    """Call ``fn`` on every task and print the line it returns: ``jobs`` at once in worker
    processes (spawned, so each starts with its own torch and numba thread settings), or as Ray
    tasks of ``cpus`` CPUs each (:func:`use_executor`). ``fn`` must be a module-level function.
    A task that raises (or whose process dies) is retried, then reported: the others go on; a
    ValueError (bad settings, such as a run folder of another preset) is raised at once.
    Returns the failures' messages (also appended to ``FAILED``)."""
    if _EXECUTOR["kind"] == "ray" and tasks:
        rounds = _ray_rounds(fn, cpus)
    elif jobs == 1 or len(tasks) <= 1:
        rounds = _serial_rounds(fn)
    else:
        rounds = _pool_rounds(fn, jobs)
    failed = _retried(fn, tasks, rounds)
    for msg in failed:
        print(f"FAILED {msg}", flush=True)
    FAILED.extend(failed)
    return failed


def _describe(fn: Callable, task: tuple, exc: BaseException) -> str:
    head = ", ".join(str(x) for x in task if isinstance(x, (str, int, float)))[:120]
    return f"{fn.__name__}({head}): {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"


def _retried(fn: Callable, tasks: list[tuple], run_round: Callable) -> list[str]:
    """Rounds of ``run_round(pending)`` — it yields (task, line or exception) — until every task
    succeeded or the retries are spent; prints the lines, returns the last errors. A ValueError
    (bad settings: the same again would fail again) is raised at once."""
    pending, errors = list(tasks), {}
    for _ in range(_EXECUTOR["retries"] + 1):
        if not pending:
            break
        again = []
        for t, outcome in run_round(pending):
            if isinstance(outcome, ValueError):
                raise outcome
            if isinstance(outcome, BaseException):
                errors[id(t)] = _describe(fn, t, outcome)
                again.append(t)
            else:
                print(outcome, flush=True)
        pending = again
    return [errors[id(t)] for t in pending]


def _serial_rounds(fn: Callable):
    def run_round(pending):
        for t in pending:
            try:
                yield t, fn(t)
            except (Stopped, TrainingInterrupted):  # a stop signal: the reproduction stops, not only this run
                raise
            except Exception as exc:  # noqa: BLE001 - reported, retried
                yield t, exc

    return run_round


def _pool_rounds(fn: Callable, jobs: int):
    def run_round(pending):
        with ProcessPoolExecutor(max_workers=min(jobs, len(pending)), mp_context=mp.get_context("spawn"),
                                 initializer=_watch_parent, initargs=(os.getpid(),)) as pool:
            futures = {pool.submit(fn, t): t for t in pending}
            try:
                for fut in as_completed(futures):
                    try:
                        yield futures[fut], fut.result()
                    except Exception as exc:  # noqa: BLE001 - a task's error or a dead worker (BrokenProcessPool)
                        yield futures[fut], exc
            except BaseException as exc:  # a stop signal here (or where the rounds are read): stop the workers too
                _stop_workers(pool, futures)
                if isinstance(exc, Stopped):
                    raise Stopped(exc.signum, "while its runs trained in worker processes", resume=True) from None
                raise

    return run_round


def _stop_workers(pool: ProcessPoolExecutor, futures) -> None:
    """Pass a stop to the pool's workers (SIGTERM: a training run checkpoints at its next step
    and stops) and wait for them, the tasks not started cancelled. A signal that reached the
    whole process group reaches them twice, and the second stops them at once: each run then
    resumes from its last periodic checkpoint. A worker idle at the task queue dies of the
    SIGTERM and may leave the queue's lock taken, so a worker whose run then returns would wait
    for that lock for ever: once the running tasks are done (or after ``STOP_GRACE_S``), every
    worker still alive is killed."""
    import signal

    procs = [p for p in list((getattr(pool, "_processes", None) or {}).values()) if p.is_alive()]
    pool.shutdown(wait=False, cancel_futures=True)  # not started: never starts
    try:
        for proc in procs:
            with suppress(ProcessLookupError):
                os.kill(proc.pid, signal.SIGTERM)
        deadline = time.monotonic() + STOP_GRACE_S
        while any(f.running() for f in futures) and time.monotonic() < deadline:
            time.sleep(0.1)
    finally:
        for proc in procs:
            if proc.is_alive():
                proc.kill()
        pool.shutdown(wait=True, cancel_futures=True)


def _watch_parent(parent: int) -> None:
    """In a pool worker: end the worker when the process that started it is gone (killed, even
    by SIGKILL), instead of training on as an orphan beside a re-run of the same command. A run
    it leaves resumes from its last checkpoint (written atomically)."""
    import threading

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="watch-parent").start()


def _ray_rounds(fn: Callable, cpus: int):
    import ray

    if not ray.is_initialized():
        address = _EXECUTOR["address"]
        # the workers import this package from the same interpreter and source tree
        env = {"env_vars": {"PYTHONPATH": os.pathsep.join(p for p in (str(Path(__file__).resolve().parents[2]),
                                                                        os.environ.get("PYTHONPATH")) if p)}}
        try:
            if address:
                ray.init(address=address, runtime_env=env, log_to_driver=False)
            else:
                ray.init(num_cpus=os.cpu_count() or 1, include_dashboard=False, runtime_env=env, log_to_driver=False)
        except Exception as exc:  # noqa: BLE001 - Ray raises ConnectionError, RuntimeError, ValueError ...
            detail = str(exc).strip().splitlines()[0][:200] if str(exc).strip() else type(exc).__name__
            where = f"--ray-address {address}" if address else "--executor ray (a local Ray instance)"
            raise ValueError(f"{where}: Ray did not start ({detail}). Fix: give the address of a running cluster's "
                             "head (ray://HOST:10001, or auto on a node of the cluster), leave --ray-address out "
                             "for a local instance, or use --executor local.") from None
    # a dead worker process is retried by Ray itself; an exception raised by the task by the rounds
    remote = ray.remote(num_cpus=cpus, max_retries=_EXECUTOR["retries"])(fn)

    def run_round(pending):
        for ref, t in [(remote.remote(t), t) for t in pending]:
            try:
                yield t, ray.get(ref)
            except Exception as exc:  # noqa: BLE001 - the task's own exception is its cause
                yield t, getattr(exc, "cause", None) or exc

    return run_round


def add_wall_time(path: Path, start: float) -> float:
    """Add the seconds since ``start`` (``time.perf_counter``) to the total kept in ``path``
    (``{"wall_s": ...}``, written atomically) and return the new total: the wall time of all
    calls into one results folder, a resumed run counted once."""
    previous = json.loads(path.read_text())["wall_s"] if path.exists() else 0.0
    wall = previous + time.perf_counter() - start
    atomic_write_json(path, {"wall_s": wall}, indent=None)
    return wall


@contextmanager
def wall_clock(path: Path) -> Iterator[types.SimpleNamespace]:
    """Time the block and add its seconds to the total kept in ``path`` (:func:`add_wall_time`)
    on the way out, whether the block finished or stopped with an error (or Ctrl-C): a call
    that fails after an hour of training still counts its hour, and the call that resumes it
    counts only its own time. After the block, ``clock.total`` is the new total."""
    clock = types.SimpleNamespace(total=None)
    start = time.perf_counter()
    try:
        yield clock
    except BaseException:
        with suppress(OSError):  # the error that stopped the call is the one to show
            clock.total = add_wall_time(path, start)
        raise
    clock.total = add_wall_time(path, start)


def check_preset(presets: dict, name: str, seeds: int = 1, jobs: int = 1):
    """The named preset of a reproduction, with its --seeds and --jobs checked."""
    if name not in presets:
        raise ValueError(f"--preset {name!r} is unknown. Fix: use one of {sorted(presets)}.")
    from alongside.options import MAX_SEEDS

    if seeds < 1 or jobs < 1:
        raise ValueError("--seeds and --jobs must be ≥ 1. Fix: e.g. --seeds 3 --jobs 2.")
    if seeds > MAX_SEEDS:
        raise ValueError(f"--seeds {seeds:,}: at most {MAX_SEEDS:,} (every seed trains each row again). Fix: e.g. --seeds 3.")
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
    from alongside.training.config import LEGACY, legacy_value

    defaults = {f.name: legacy_value(f.name, have) if f.name in LEGACY else f.default for f in dataclasses.fields(want)
                if f.default is not dataclasses.MISSING}
    diff = {k: (have.get(k, defaults.get(k)), v) for k, v in dataclasses.asdict(want).items()
            if k not in ignore and have.get(k, defaults.get(k)) != v}
    if diff:
        raise ValueError(f"{path}: this run was made with other settings {diff} (another preset?). "
                         "Fix: use a new --out, or remove the folder.")


def runs_git(out: Path) -> list[str]:
    """The revisions the runs under ``out/runs`` were trained at (a report may be redrawn later
    from the same runs)."""
    return sorted({json.loads(m.read_text()).get("git", "unknown") for m in (Path(out) / "runs").glob("*/meta.json")})
