"""Progress output that is not a terminal, and reuse of run folders made by older revisions."""

import io

import pytest

from alongside.training.logs import LogProgress


def test_log_progress_prints_plain_lines_at_most_every_interval():
    out = io.StringIO()
    bar = LogProgress(1000, every=3600.0, file=out)
    for _ in range(500):
        bar.update(1)
        bar.set_postfix(success="0.50")
    assert out.getvalue() == ""  # within the interval: nothing
    bar.every = 0.0
    bar.update(100)
    bar.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and "\r" not in out.getvalue()
    assert lines[0].startswith("600/1000 episodes (60 %)") and lines[0].endswith("success=0.50")


def test_a_run_made_before_a_field_existed_matches_its_default(tmp_path):
    import dataclasses
    import json

    import pytest

    from alongside.tasks.follow_config import FollowTrainConfig
    from alongside.training.pool import check_run_folder

    cfg = FollowTrainConfig(method="sac-attending")
    old = {k: v for k, v in dataclasses.asdict(cfg).items() if k not in ("pedestrians", "intrusion_penalty")}
    (tmp_path / "config.json").write_text(json.dumps(old))
    check_run_folder(tmp_path, cfg)  # the missing fields' defaults are what the run was made with
    with pytest.raises(ValueError, match="pedestrians"):
        check_run_folder(tmp_path, dataclasses.replace(cfg, pedestrians=3))



def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie does not)."""
    import os

    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return open(f"/proc/{pid}/stat").read().split()[2] != "Z"


def _start_grid(tmp_path, script: str, **popen):
    """Run ``script`` (a grid of two sleeping tasks writing their pids to tmp_path/w0, w1) in a
    process of its own; return it and its workers' pids once both started."""
    import os
    import subprocess
    import sys
    import time
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    (tmp_path / "grid.py").write_text(script)
    parent = subprocess.Popen([sys.executable, str(tmp_path / "grid.py")], cwd=root,
                              env={**os.environ, "PYTHONPATH": os.pathsep.join([str(root), str(root / "src")])}, **popen)
    deadline = time.time() + 120
    while not all((tmp_path / f"w{i}").exists() for i in range(2)) and time.time() < deadline:
        time.sleep(0.2)
    return parent, [int((tmp_path / f"w{i}").read_text()) for i in range(2)]


def test_pool_workers_end_when_their_parent_is_killed(tmp_path):
    """SIGKILL the process running a grid: its workers stop too (no orphan training on)."""
    import signal
    import time

    script = ("from alongside.training.pool import run_tasks\n"
              "from tests.training.ray_tasks import sleep_long\n"
              "if __name__ == '__main__':\n"
              f"    run_tasks(sleep_long, [({str(tmp_path / 'w0')!r},), ({str(tmp_path / 'w1')!r},)], jobs=2)\n")
    parent, pids = _start_grid(tmp_path, script)
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    deadline = time.time() + 20
    while any(_alive(p) for p in pids) and time.time() < deadline:
        time.sleep(0.2)
    assert not any(_alive(p) for p in pids), pids


def test_a_stop_signal_to_the_parent_stops_its_workers_too(tmp_path):
    """SIGTERM to the process running a grid (a job scheduler's stop): the workers are told to
    stop, the parent does not wait for their runs to finish, and its line says how to resume."""
    import signal
    import subprocess
    import time

    script = ("import sys\n"
              "from alongside.training.pool import run_tasks\n"
              "from alongside.training.process import Stopped, stop_on_signals\n"
              "from tests.training.ray_tasks import sleep_long\n"
              "if __name__ == '__main__':\n"
              "    stop_on_signals()\n"
              "    try:\n"
              f"        run_tasks(sleep_long, [({str(tmp_path / 'w0')!r},), ({str(tmp_path / 'w1')!r},)], jobs=2)\n"
              "    except Stopped as exc:\n"
              "        print(exc)\n"
              "        sys.exit(3)\n")
    parent, pids = _start_grid(tmp_path, script, stdout=subprocess.PIPE, text=True)
    start = time.time()
    parent.send_signal(signal.SIGTERM)
    out, _ = parent.communicate(timeout=60)
    assert parent.returncode == 3 and time.time() - start < 30  # not the workers' 120 s
    assert "SIGTERM while its runs trained in worker processes" in out and "to resume" in out
    assert not any(_alive(p) for p in pids), pids


def test_a_stopped_grid_whose_run_returns_beside_an_idle_worker_ends(tmp_path):
    """SIGTERM while one worker waits idle at the task queue and the other's run takes the stop
    at its next step and returns: the idle worker dies holding the queue's lock, and the parent
    still ends, every worker with it (it used to wait for the returned worker for ever)."""
    import signal
    import subprocess
    import time

    script = ("import sys\n"
              "from alongside.training.pool import run_tasks\n"
              "from alongside.training.process import Stopped, stop_on_signals\n"
              "from tests.training.ray_tasks import either\n"
              "if __name__ == '__main__':\n"
              "    stop_on_signals()\n"
              "    try:\n"
              f"        run_tasks(either, [({str(tmp_path / 'w0')!r}, 'write_pid'), "
              f"({str(tmp_path / 'w1')!r}, 'stop_at_next_step')], jobs=2)\n"
              "    except Stopped as exc:\n"
              "        print(exc)\n"
              "        sys.exit(3)\n")
    parent, pids = _start_grid(tmp_path, script, stdout=subprocess.PIPE, text=True)
    time.sleep(1.0)  # the first task's worker back at the queue
    start = time.time()
    parent.send_signal(signal.SIGTERM)
    try:
        out, _ = parent.communicate(timeout=60)
    finally:
        if parent.poll() is None:
            parent.kill()
    assert parent.returncode == 3 and time.time() - start < 30, out
    assert "SIGTERM while its runs trained in worker processes" in out
    deadline = time.time() + 10
    while any(_alive(p) for p in pids) and time.time() < deadline:
        time.sleep(0.2)
    assert not any(_alive(p) for p in pids), pids


def test_a_stop_signal_in_a_serial_grid_stops_the_grid_not_only_its_run(tmp_path):
    """With one job the runs train in this process: a run stopped by SIGTERM (its checkpoint
    written) stops the grid; the next run does not start, and no retry takes the stop for a
    failure."""
    import signal

    from alongside.training.pool import run_tasks
    from alongside.training.process import Stopped, TrainingInterrupted

    for stop in (TrainingInterrupted(signal.SIGTERM, tmp_path, 3), Stopped(signal.SIGTERM)):
        calls = []

        def fn(task, stop=stop):
            calls.append(task)
            raise stop

        with pytest.raises(type(stop)):
            run_tasks(fn, [("a",), ("b",)], jobs=1)
        assert calls == [("a",)]
