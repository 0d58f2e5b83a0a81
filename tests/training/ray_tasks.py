"""Module-level tasks for the Ray executor tests (Ray workers import them by name)."""

import os
import signal
from pathlib import Path


def die_once(task: tuple) -> str:
    """The first call kills its own worker process (SIGKILL, mid-run); the retry finishes."""
    marker, value = Path(task[0]), task[1]
    if not marker.exists():
        marker.write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return f"done {value} in {os.getpid()}"


def always_fails(task: tuple) -> str:
    raise RuntimeError(f"task {task[0]} breaks")


def sleep_long(task: tuple) -> str:
    """Write this worker's pid, then sleep (a run that would outlive its parent)."""
    import time

    Path(task[0]).write_text(str(os.getpid()))
    time.sleep(120)
    return "slept"


def write_pid(task: tuple) -> str:
    """Write this worker's pid and return at once (its worker then waits at the task queue)."""
    Path(task[0]).write_text(str(os.getpid()))
    return "written"


def stop_at_next_step(task: tuple) -> str:
    """A run as a training loop takes SIGTERM: a flag, the step finished (0.5 s), then return."""
    import time

    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    Path(task[0]).write_text(str(os.getpid()))
    deadline = time.time() + 120
    while not stop and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    return "checkpointed"


def either(task: tuple) -> str:
    """(path, name): the task of this module called ``name`` on (path,)."""
    return globals()[task[1]]((task[0],))
