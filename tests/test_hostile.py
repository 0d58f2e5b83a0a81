"""Hostile and careless inputs: every case ends with a clear one-line error (exit code 2) or a
clean stop, never a hang, a traceback, a NaN that passes silently or a file lost."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from alongside.cli import main
from alongside.tasks.nav import NavTrainConfig

TINY = NavTrainConfig(speed="A", episodes=400, num_envs=2, max_steps=25, hidden=16, batch_size=16, buffer_size=2_000,
                      learning_starts=40, eval_every=0, checkpoint_every=1e9, threads=1, seed=3)


def _args(cfg, out):
    args = [sys.executable, "-m", "alongside.cli", "train", "nav", "--out", str(out), "--no-progress"]
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        args += [f"--{f.name.replace('_', '-')}", "none" if value is None else str(value)]
    return args


def _rows(path):
    return [line.split(",") for line in Path(path).read_text().splitlines()[1:]]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_signal_during_training_writes_a_checkpoint_and_the_run_resumes(tmp_path, sig):
    run = tmp_path / "run"
    proc = subprocess.Popen(_args(TINY, run), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not (run / "episodes.csv").exists():  # the loop has started
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.2)
    time.sleep(2.0)  # well into training (episodes of 25 steps take a few ms)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + int(sig), err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and "checkpoint" in lines[0] and "resume" in lines[0] and "Traceback" not in err
    assert (run / "checkpoint.pt").exists() and not (run / "summary.json").exists()
    from alongside.training.checkpoint import load_checkpoint

    done_before = load_checkpoint(run / "checkpoint.pt")["counters"]["episodes"]
    assert 0 < done_before < TINY.episodes
    assert len(_rows(run / "episodes.csv")) >= done_before  # nothing lost but the episodes in flight
    again = subprocess.run(_args(TINY, run), capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    summary = json.loads((run / "summary.json").read_text())
    assert summary["episodes_run"] >= TINY.episodes
    ep = [int(r[0]) for r in _rows(run / "episodes.csv")]
    assert ep == list(range(1, len(ep) + 1))


def test_a_map_file_of_nested_aliases_is_refused_at_once(tmp_path, capsys):
    bomb = ["version: 1", "a: &a [x, x, x, x, x, x, x, x, x]"]
    for prev, name in zip("abcdefgh", "bcdefghi"):
        bomb.append(f"{name}: &{name} [{', '.join(['*' + prev] * 9)}]")
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(bomb) + "\n")
    start = time.perf_counter()
    assert main(["maps", "--check", str(path)]) == 2
    assert time.perf_counter() - start < 10
    err = capsys.readouterr().err
    assert "aliases" in err and str(path) in err and err.count("\n") == 1


@pytest.mark.parametrize("target", ["file", "dir-as-gif"])
def test_os_errors_are_one_line(tmp_path, capsys, target):
    blocker = tmp_path / "blocker"
    blocker.write_text("a file, not a folder")
    if target == "file":
        argv = ["train", "nav", "--out", str(blocker / "run"), "--episodes", "1", "--no-progress"]
    else:
        argv = ["maps", "--check", str(tmp_path)]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("alongside: error:") and err.count("\n") == 1 and "Fix:" in err


# ---- bad option values: one line, exit code 2, nothing written ---------------------------------
BAD_OPTIONS = [
    (["train", "nav", "--time-limit", "nan"], "finite"),
    (["train", "nav", "--time-limit", "inf"], "finite"),
    (["train", "nav", "--time-limit", "0"], "time_limit"),
    (["train", "nav", "--time-limit", "-5"], "time_limit"),
    (["train", "nav", "--utd", "inf"], "finite"),
    (["train", "nav", "--utd", "0"], "utd"),
    (["train", "nav", "--lr", "nan"], "finite"),
    (["train", "nav", "--threads", "0"], "threads"),
    (["train", "nav", "--threads", "1000"], "threads"),
    (["train", "nav", "--episodes", "0"], "episodes"),
    (["train", "nav", "--speed", "E"], "speed"),
    (["train", "nav", "--step", "teleport"], "step"),
    (["train", "nav", "--reward", "money"], "reward"),
    (["train", "nav", "--gamma", "1.5"], "gamma"),
    (["train", "nav", "--map", "no-such-map"], "no-such-map"),
    (["train", "attend", "--side", "middle"], "side"),
    (["train", "attend", "--smoothing", "lots"], "smoothing"),
    (["train", "attend", "--net", "transformer"], "net"),
    (["train", "attend", "--collision-penalty", "100"], "penalty"),
    (["train", "follow", "--method", "magic"], "method"),
    (["train", "follow", "--eps-end", "2"], "eps"),
    (["train", "follow", "--dqn-loss", "l3"], "dqn_loss"),
    (["train", "nav", "--preset", "nav-turbo"], "preset"),
]


@pytest.mark.parametrize("argv, needle", BAD_OPTIONS, ids=[" ".join(a[1:]) for a, _ in BAD_OPTIONS])
def test_bad_training_options_are_refused_before_anything_is_written(tmp_path, capsys, argv, needle):
    out = tmp_path / "run"
    code = main([*argv, "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists() or not any(out.iterdir())


ARGPARSE_REFUSALS = [
    ["train", "nav", "--out", "x", "--stop-on-stall", "maybe"],
    ["train", "nav", "--out", ""],
    ["train", "nav", "--out", "x", "--speed", "none"],
    ["train", "nav", "--out", "x", "--episodes", "ten"],
    ["follow", "--episodes", "0"],
    ["reproduce", "follow", "--seeds", "0"],
    ["reproduce", "nav", "--jobs", "-1"],
    ["eval", "x", "--episodes", "1.5"],
    ["bench", "gpu"],
]


@pytest.mark.parametrize("argv", ARGPARSE_REFUSALS, ids=[" ".join(a) for a in ARGPARSE_REFUSALS])
def test_malformed_options_get_argparse_errors(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "error:" in err and "Traceback" not in err


def test_none_means_none(tmp_path):
    out = tmp_path / "run"
    assert main(["train", "nav", "--out", str(out), "--to", "none", "--episodes", "1", "--learning-starts", "1",
                 "--max-steps", "5", "--num-envs", "1", "--no-progress"]) == 0
    assert json.loads((out / "config.json").read_text())["to"] is None  # the preset's D is not used


def test_demo_budget_is_checked(tmp_path, capsys):
    for value in ("-1", "nan", "1.5", "2000000000"):
        with pytest.raises(SystemExit) as exc:
            main(["demo", "--out", str(tmp_path / "d"), "--train-steps", value])
        assert exc.value.code == 2 and "train-steps" in capsys.readouterr().err
    from alongside.reproduce.demo import run_demo

    with pytest.raises(ValueError, match="--train-steps=-1: must be a whole number ≥ 0"):
        run_demo(tmp_path / "d", train_steps=-1)


FILE_CASES = ["missing-run", "not-a-checkpoint", "config-null", "map-without-person", "policy-set-missing",
              "render-out-is-dir"]


@pytest.mark.parametrize("case", FILE_CASES)
def test_bad_files_get_one_line(tmp_path, capsys, case):
    run = tmp_path / "run"
    run.mkdir()
    if case == "missing-run":
        argv = ["eval", str(tmp_path / "nowhere")]
    elif case == "not-a-checkpoint":
        (run / "policy.pt").write_bytes(os.urandom(2048))
        argv = ["eval", str(run)]
    elif case == "config-null":
        (run / "config.json").write_text("null")
        argv = ["train", "nav", "--out", str(run), "--no-progress"]
    elif case == "map-without-person":
        argv = ["follow", "--map", "nav-train", "--out", str(tmp_path / "f")]
    elif case == "policy-set-missing":
        argv = ["follow", "--policies", str(tmp_path / "nowhere"), "--out", str(tmp_path / "f")]
    else:
        argv = ["render", str(tmp_path / "nowhere"), "--out", str(tmp_path)]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("alongside: error:") and err.count("\n") == 1, err
    assert "weights_only=False" not in err  # never the advice to load a file unsafely


def test_numba_cache_moves_to_the_user_cache_when_the_package_is_read_only(tmp_path, monkeypatch):
    import alongside

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    package = os.path.dirname(alongside.__file__)
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if p == package else real(p, mode))
    alongside._numba_cache_dir()
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "alongside" / "numba")


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    import torch

    from alongside.training import checkpoint as ck

    path = tmp_path / "policy.pt"
    ck.save_checkpoint(path, {"kind": "x", "n": 1})

    def full_disk(*args, **kwargs):
        raise RuntimeError("PytorchStreamWriter failed writing file data/0: file write failed")

    monkeypatch.setattr(torch, "save", full_disk)
    with pytest.raises(OSError) as exc:
        ck.save_checkpoint(path, {"kind": "x", "n": 2})
    assert exc.value.filename == str(path)
    assert ck.load_checkpoint(path)["n"] == 1 and not (tmp_path / "policy.pt.tmp").exists()
    monkeypatch.undo()
    from alongside.cli import os_error_line

    assert "Fix:" in os_error_line(exc.value) and str(path) in os_error_line(exc.value)


def test_map_values_beyond_a_float_and_link_loops(tmp_path, capsys):
    big = tmp_path / "big.yaml"
    big.write_text("version: 1\nwidth: 1.0e400\nheight: 10\nrobot_starts: [{x: 1, y: 1, yaw_deg: 0}]\n")
    assert main(["maps", "--check", str(big)]) == 2
    assert "overflows" in capsys.readouterr().err
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.symlink_to(b)
    b.symlink_to(a)
    assert main(["maps", "--check", str(a)]) == 2
    assert "loop" in capsys.readouterr().err


# ---- the Python API: clear ValueErrors naming the field and the fix --------------------------
def _api_cases():
    import gymnasium as gym
    import numpy as np

    import alongside.envs  # noqa: F401
    from alongside.integration import FollowingTask, FollowParams
    from alongside.sim.procgen import RoomParams

    def step_following(action):
        from tests.integration.controllers import scripted_subpolicies

        task = FollowingTask(num_worlds=1, map="follow", policies=scripted_subpolicies())
        task.reset(np.array([0]))
        task.step(np.array([action]))

    return {
        "nav unknown speed": (lambda: gym.make("alongside/Navigation-v0", speed="Z"), "speed"),
        "nav unknown step": (lambda: gym.make("alongside/Navigation-v0", step="warp"), "step"),
        "nav negative eps_goal": (lambda: gym.make("alongside/Navigation-v0", eps_goal=-1.0), "eps_goal"),
        "attend unknown side": (lambda: gym.make("alongside/Attending-v0", side="up"), "side"),
        "attend map without person": (lambda: gym.make("alongside/Attending-v0", map="nav-train"), "person"),
        "nav map without goals": (lambda: gym.make("alongside/Navigation-v0", map="attend"), "goals"),
        "follow discrete without policies": (lambda: FollowingTask(num_worlds=1, map="follow"), "sub-policies"),
        "follow bad obs mode": (lambda: FollowParams(interface="continuous", obs_mode="lidar"), "obs_mode"),
        "follow fractional action": (lambda: step_following(1.5), "whole numbers"),
        "follow action out of range": (lambda: step_following(7), "left attending"),
        "rooms too small": (lambda: RoomParams(width=(2.0, 3.0)), "4 m"),
        "rooms bad range": (lambda: RoomParams(cylinders=(5, 2)), "cylinders"),
        "rooms unknown mix": (lambda: RoomParams(mix=("jungle",)), "mix"),
        "rooms unknown preset": (lambda: gym.make("alongside/Navigation-v0", map="random:jungle"), "random:<name>"),
        "vector num_envs 0": (lambda: gym.make_vec("alongside/Navigation-v0", num_envs=0,
                                                   vectorization_mode="vector_entry_point"), "num_envs"),
    }


API = list(_api_cases())


@pytest.mark.parametrize("case", API)
def test_api_misuse_is_a_clear_value_error(case):
    call, needle = _api_cases()[case]
    with pytest.raises(ValueError, match=needle):
        call()


def test_every_json_written_parses_strictly(tmp_path):
    from alongside.tasks.runs import eval_run
    from alongside.tasks.nav import train_nav

    def strict(path):
        def refuse(name):
            raise AssertionError(f"{path}: {name}")

        return json.loads(Path(path).read_text(), parse_constant=refuse)

    run = tmp_path / "run"
    train_nav(dataclasses.replace(TINY, episodes=2, max_steps=10), run, progress=False, tensorboard=False)
    eval_run(run, "nav-val", episodes=2)  # nobody reaches the goal: time to goal is "none", not NaN
    for path in [*run.glob("*.json"), *run.glob("*/*.json")]:
        strict(path)
    assert strict(run / "eval-nav-val" / "metrics.json")["time_to_goal_s"] is None
