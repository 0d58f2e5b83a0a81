"""Hostile inputs, round two, at the command line: one writer per folder, outputs that stay in
their folder, bounded counts, signals while starting up, files that are not what they claim.
Every case: the exit code, one stderr line that names the problem and the fix, no traceback,
nothing written where it should not be, and bounded memory where it matters."""

from __future__ import annotations

import dataclasses
import errno
import json
import os
import resource
import signal
import subprocess
import sys
import time

import pytest

from alongside.cli import main, os_error_line
from alongside.training.lock import LOCK_NAME, FolderBusy, folder_lock
from tests.test_hostile import TINY, _args

MAP = "version: 1\nwidth: 10\nheight: 10\nrobot_starts: [{x: 5, y: 1, yaw_deg: 90}]\ngoals: [[5, 8]]\n"


def _line(err: str, *needles: str) -> None:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].count("Fix:") == 1, err
    for needle in needles:
        assert needle in lines[0], (needle, err)


def _cli(argv, capsys, code: int = 2, *needles: str) -> str:
    assert main(argv) == code
    err = capsys.readouterr().err
    _line(err, *needles)
    return err


@pytest.fixture(scope="module")
def nav_run(tmp_path_factory):
    """A finished two-episode navigation run."""
    from alongside.tasks.nav import train_nav

    run = tmp_path_factory.mktemp("runs") / "nav"
    train_nav(dataclasses.replace(TINY, episodes=2, max_steps=10), run, progress=False, tensorboard=False)
    return run


# ---- one writer per folder ------------------------------------------------------------------------
def test_a_second_training_into_the_same_folder_is_refused_and_a_killed_one_leaves_no_lock(tmp_path):
    run = tmp_path / "run"
    cfg = dataclasses.replace(TINY, episodes=100_000)
    first = subprocess.Popen(_args(cfg, run), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not (run / "episodes.csv").exists():
            assert first.poll() is None, first.stderr.read()
            time.sleep(0.2)
        second = subprocess.run(_args(cfg, run), capture_output=True, text=True, timeout=120)
        assert second.returncode == 2
        _line(second.stderr, str(run), "is writing there now", f"pid {first.pid}", "choose another --out")
    finally:
        first.kill()  # kill -9: the kernel drops the lock with the process
        first.wait(timeout=60)
    with folder_lock(run, "test"):  # not stuck
        pass
    rows = [line.split(",")[0] for line in (run / "episodes.csv").read_text().splitlines()[1:]]
    assert len(rows) == len(set(rows))  # no interleaved writer: episode ids are unique


def test_the_lock_is_released_when_its_holder_dies(tmp_path):
    code = f"from alongside.training.lock import folder_lock\nimport time\nwith folder_lock({str(tmp_path)!r}, 'x'):\n" \
           "    print('held', flush=True)\n    time.sleep(60)\n"
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    with pytest.raises(FolderBusy, match="is writing there now"):
        with folder_lock(tmp_path, "y"):
            pass
    holder.send_signal(signal.SIGKILL)
    holder.wait(timeout=30)
    with folder_lock(tmp_path, "y"):
        assert (tmp_path / LOCK_NAME).exists()


def test_eval_is_refused_while_its_run_trains(nav_run, capsys):
    code = f"from alongside.training.lock import folder_lock\nimport time\nwith folder_lock({str(nav_run)!r}, " \
           "'train nav'):\n    print('held', flush=True)\n    time.sleep(60)\n"
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        _cli(["eval", str(nav_run), "--episodes", "1"], capsys, 2, "alongside train nav", "is writing there now")
    finally:
        holder.kill()
        holder.wait(timeout=30)


# ---- signals ------------------------------------------------------------------------------------
def test_sigint_during_the_imports_is_one_line_and_exit_130(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "alongside.cli", "train", "nav", "--out", str(tmp_path / "r"),
                             "--no-progress"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    time.sleep(1.0)  # still importing torch, numba, the tasks
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    if proc.returncode == 0:
        pytest.skip("the command finished within a second")
    assert proc.returncode == 130, err
    _line(err, "SIGINT" if "SIGINT" in err else "interrupted")


def test_sigterm_while_building_the_worlds_is_honoured_at_once(tmp_path):
    run = tmp_path / "r"
    proc = subprocess.Popen(_args(dataclasses.replace(TINY, num_envs=150_000), run), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(12.0)  # imports done, the 150,000 worlds being made
    start = time.perf_counter()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert time.perf_counter() - start < 20
    if proc.returncode == 0:
        pytest.skip("the run finished before the signal")
    assert proc.returncode == 128 + signal.SIGTERM, err
    _line(err, "SIGTERM")
    assert not (run / "checkpoint.pt").exists()


# ---- outputs stay inside their folder -------------------------------------------------------------
def test_a_map_named_like_a_path_writes_inside_the_run(nav_run, tmp_path, capsys):
    hostile = tmp_path / "hostile.yaml"
    hostile.write_text(MAP + 'name: "../../../../../x"\n')
    before = set(tmp_path.parent.rglob("*"))
    assert main(["eval", str(nav_run), "--map", str(hostile), "--episodes", "1"]) == 0
    capsys.readouterr()
    assert (nav_run / "eval-x" / "metrics.json").exists()
    outside = {p for p in set(tmp_path.parent.rglob("*")) - before if nav_run not in p.parents}
    assert not outside, outside


def test_two_map_files_of_one_name_do_not_overwrite_each_other(nav_run, tmp_path, capsys):
    for i in range(2):
        (tmp_path / f"m{i}.yaml").write_text(MAP + "name: same-room\n")
    assert main(["eval", str(nav_run), "--map", str(tmp_path / "m0.yaml"), "--episodes", "1"]) == 0
    first = (nav_run / "eval-same-room" / "metrics.json").read_text()
    capsys.readouterr()
    _cli(["eval", str(nav_run), "--map", str(tmp_path / "m1.yaml"), "--episodes", "1"], capsys, 2,
         "holds the results of another map of the same name", "m0.yaml", "another 'name:'")
    assert (nav_run / "eval-same-room" / "metrics.json").read_text() == first
    assert main(["eval", str(nav_run), "--map", str(tmp_path / "m0.yaml"), "--episodes", "1"]) == 0  # its own: fine


@pytest.mark.parametrize("name", ["random", "suite:generated"])
def test_eval_takes_random_rooms_and_suites(nav_run, capsys, name):
    assert main(["eval", str(nav_run), "--map", name, "--episodes", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["episodes"] == 2 and out["map"] == name
    assert (nav_run / f"eval-{name.replace(':', '-')}" / "metrics.json").exists()


def test_render_refuses_a_gif_under_another_name(nav_run, tmp_path, capsys):
    _cli(["render", str(nav_run), "--out", str(tmp_path / "x.png")], capsys, 2, "writes a GIF", "x.gif")
    assert not (tmp_path / "x.png").exists()


# ---- files that are not what they claim -----------------------------------------------------------
def test_a_fifo_as_policy_pt_is_refused_at_once(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    os.mkfifo(run / "policy.pt")
    start = time.perf_counter()
    _cli(["eval", str(run)], capsys, 2, "FIFO", "only regular files")
    assert time.perf_counter() - start < 10


@pytest.mark.parametrize("content", [b"", b"junk" * 50, None], ids=["empty", "junk", "truncated"])
def test_a_bad_onnx_file_is_one_line_naming_it(tmp_path, content):
    from alongside.deploy.onnx_runtime import OnnxPolicy

    path = tmp_path / "f.onnx"
    if content is None:  # the first half of a real export
        from alongside.deploy.export import export_onnx

        export_onnx("shipped", tmp_path / "full.onnx")
        content = (tmp_path / "full.onnx").read_bytes()[:4000]
    path.write_bytes(content)
    with pytest.raises(ValueError) as err:
        OnnxPolicy(path)
    _line(str(err.value), str(path), "not a readable ONNX file", "alongside export")


@pytest.mark.parametrize("content, needles", [
    (b"\xff\xfe{}", ("config.json", "not UTF-8")),
    (json.dumps({**dataclasses.asdict(TINY), "hidden": "sixteen"}).encode(), ("config.json", "'hidden'", "sixteen")),
], ids=["not-utf8", "hidden-sixteen"])
def test_a_bad_config_json_names_the_file(tmp_path, capsys, content, needles):
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.json").write_bytes(content)
    _cli(["train", "nav", "--out", str(run), "--no-progress"], capsys, 2, *needles)


def test_a_bad_eval_map_is_not_saved_before_it_fails(tmp_path, capsys):
    run = tmp_path / "run"
    args = ["train", "nav", "--out", str(run), "--no-progress", "--episodes", "2", "--max-steps", "10",
            "--num-envs", "2", "--hidden", "16", "--batch-size", "16", "--learning-starts", "40", "--eval-every", "1"]
    _cli([*args, "--eval-map", "nowhere-room"], capsys, 2, "--eval-map nowhere-room")
    assert not run.exists()
    assert main([*args, "--eval-map", "nav-val"]) == 0  # the corrected command is not "other settings"


# ---- counts bounded before allocating ---------------------------------------------------------------
BOUNDS = [
    (["train", "nav", "--num-envs", "10000000"], ("--num-envs=10,000,000", "at most")),
    (["train", "nav", "--buffer-size", "1000000000000"], ("--buffer-size=1,000,000,000,000", "at most")),
    (["train", "nav", "--hidden", "1000000"], ("--hidden", "at most")),
    (["train", "nav", "--eval-episodes", "1000000000000"], ("--eval-episodes", "at most")),
    (["train", "nav", "--seed", "-1"], ("'seed'=-1", "≥ 0")),
    (["train", "follow", "--pedestrians", "1000000"], ("'pedestrians'", "at most 200")),
    (["follow", "--episodes", "1000000000000", "--no-gif"], ("--episodes=1,000,000,000,000", "at most")),
    (["eval", "RUN", "--episodes", "1000000000000"], ("--episodes=1,000,000,000,000", "at most")),
]


@pytest.mark.parametrize("argv, needles", BOUNDS, ids=[" ".join(a[:3]) for a, _ in BOUNDS])
def test_counts_are_bounded_before_anything_is_allocated(tmp_path, argv, needles, nav_run):
    out = tmp_path / "out"
    argv = [str(nav_run) if a == "RUN" else a for a in argv]
    if argv[0] in ("train", "follow"):
        argv = [*argv, "--out", str(out)] + (["--no-progress"] if argv[0] == "train" else [])
    # the child's own peak (VmHWM): ru_maxrss would also count this process, carried across fork and exec
    code = ("import sys\nfrom alongside.cli import main\nrc = main(sys.argv[1:])\n"
            "print([l for l in open('/proc/self/status') if l.startswith('VmHWM:')][0].split()[1])\nsys.exit(rc)\n")
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    _line(proc.stderr, *needles)
    assert int(proc.stdout.split()[-1]) / 1024 < 1000  # MB
    assert time.perf_counter() - start < 60
    assert not out.exists()


@pytest.mark.parametrize("argv", [["maps", "--check", ""], ["reproduce", "all", "--only", ""],
                                  ["reproduce", "nav", "--seeds", "1000000000"], ["bench", "sim", "--threads", "0"],
                                  ["bench", "sim", "--threads", "100000"], ["eval", "x", "--seed", "-1"],
                                  ["reproduce", "nav", "--jobs", "1000000"]])
def test_empty_and_out_of_range_options_are_argparse_errors(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert "error: argument" in capsys.readouterr().err


def test_a_ray_address_without_ray_is_refused_with_a_fix(tmp_path, capsys):
    _cli(["reproduce", "nav", "--preset", "smoke", "--out", str(tmp_path / "r"), "--ray-address", "ray://x:1"],
         capsys, 2, "--executor ray")
    assert not (tmp_path / "r").exists()


# ---- full disks ---------------------------------------------------------------------------------
def test_a_full_disk_outside_training_does_not_promise_a_checkpoint():
    exc = OSError(errno.ENOSPC, "No space left on device", "/x/metrics.json")
    assert "checkpoint" not in os_error_line(exc, "eval") and "checkpoint" in os_error_line(exc, "train")


def test_a_gif_on_a_full_disk_is_one_error_and_no_leftover(tmp_path, monkeypatch):
    import numpy as np

    from alongside.sim import render

    real = os.write

    def full(fd, data):
        if len(data) > 1000:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data)

    monkeypatch.setattr(render.os, "write", full)
    frames = [np.random.default_rng(i).integers(0, 255, (60, 60, 3), dtype=np.uint8) for i in range(5)]
    with pytest.raises(OSError) as err:
        render.save_gif(frames, tmp_path / "follow.gif")
    assert err.value.errno == errno.ENOSPC and err.value.filename == str(tmp_path / "follow.gif")
    assert list(tmp_path.iterdir()) == []


def test_export_on_a_full_disk_leaves_no_temporary(tmp_path, monkeypatch, capsys):
    from alongside.training import checkpoint

    def full(path, write):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(checkpoint, "_write_atomic", full)
    out = tmp_path / "f.onnx"
    err = _cli(["export", "shipped", "--onnx", str(out)], capsys, 2, str(out), "free some disk space")
    assert "checkpoint" not in err
    assert list(tmp_path.iterdir()) == []


def test_memory_of_a_refused_count_stays_small():
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 < 4000


def test_a_refused_eval_map_leaves_no_folder(nav_run, capsys):
    _cli(["eval", str(nav_run), "--map", "attend", "--episodes", "1"], capsys, 2, "goals")
    assert not (nav_run / "eval-attend").exists()
