"""What a training process needs from its surroundings: threads, signals, the revision."""

from __future__ import annotations

import signal
import subprocess
import threading
from pathlib import Path
from typing import Any

__all__ = ["git_revision", "use_threads", "TrainingInterrupted", "StopRequest", "Stopped", "STOP_SIGNALS",
           "stop_on_signals"]

# the signals that stop a command cleanly: Ctrl-C, `kill`/`timeout`, a closed terminal or SSH session
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))



def git_revision() -> str:
    """Short revision of the checkout, with "-dirty" when tracked files differ from it."""
    try:
        run = dict(capture_output=True, text=True, cwd=Path(__file__).parent, timeout=5)
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], **run).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], **run).stdout.strip()
        return (rev + ("-dirty" if dirty else "")) if rev else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


class Stopped(Exception):
    """A stop signal (SIGINT, SIGTERM, SIGHUP) outside a training loop's steps: while a command
    starts (imports, building envs), evaluates or writes. The CLI prints its one line and exits
    with 128 + the signal's number."""

    def __init__(self, signum: int, doing: str = "while starting up, before training began", resume: bool = False) -> None:
        self.signum = signum
        kept = ("each run wrote its checkpoint. Fix: run the same command again to resume." if resume else
                "nothing half-written is kept. Fix: run the same command again to start over.")
        super().__init__(f"{signal.Signals(signum).name} {doing}: stopped; {kept}")


def stop_on_signals() -> dict[int, Any]:
    """SIGTERM and SIGHUP raise :class:`Stopped` (SIGINT raises KeyboardInterrupt as always);
    returns the handlers they replace (give them to ``signal.signal`` to restore). Main thread
    only: elsewhere nothing is installed."""
    old: dict[int, Any] = {}
    if threading.current_thread() is not threading.main_thread():
        return old

    def handle(signum, frame):
        raise Stopped(signum)

    for sig in STOP_SIGNALS:
        if sig != signal.SIGINT:
            old[sig] = signal.signal(sig, handle)
    return old


class TrainingInterrupted(Exception):
    """Training stopped by SIGINT (Ctrl-C), SIGTERM or SIGHUP after writing its checkpoint."""

    def __init__(self, signum: int, out: Path, episodes: int) -> None:
        self.signum = signum
        name = signal.Signals(signum).name
        super().__init__(f"{name}: stopped after {episodes} episodes; the checkpoint is written to "
                         f"{out / 'checkpoint.pt'}. Fix: run the same command again to resume.")


class StopRequest:
    """SIGINT, SIGTERM and SIGHUP, while training runs, ask the loop to stop at the next vector
    step (so the checkpoint it writes is consistent); a second signal stops at once. Before the
    loop's first step (``running`` false: building the envs, the agents, the buffers) a signal
    stops at once with :class:`Stopped`: there is nothing to checkpoint yet."""

    SIGNALS = STOP_SIGNALS

    def __init__(self) -> None:
        self.signal: int | None = None
        self.running = False
        self._old: dict[int, Any] = {}

    def install(self) -> "StopRequest":
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def uninstall(self) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}

    def _handle(self, signum, frame) -> None:
        if not self.running:  # still setting up: nothing to keep
            raise Stopped(signum)
        if self.signal is not None:  # the second one: no more waiting
            self.uninstall()
            raise KeyboardInterrupt
        self.signal = signum


def use_threads(threads: int | None = 1) -> None:
    """Torch and numba threads of this process (None: all cores). One is fastest for these
    network sizes (docs/agents.md), and numba's pool must match torch's: with numba at two threads
    its idle workers spin through torch's calls and every forward pass gets several times slower."""
    import numba  # here, not at the top: the CLI imports this module for its signals before anything heavy
    import torch

    n = threads or numba.config.NUMBA_NUM_THREADS
    torch.set_num_threads(n)
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))
