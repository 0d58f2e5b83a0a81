"""bench train: the time-to-bar benchmark runs end to end and keeps its output contract."""

import json
import subprocess
import sys

import pytest

pytest.importorskip("stable_baselines3")


def test_bench_train_quick_gives_the_contract(tmp_path):
    out = subprocess.run([sys.executable, "-m", "alongside.cli", "bench", "train", "--quick", "--seeds", "1",
                          "--tasks", "nav", "--jobs", "1", "--json"], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout)
    assert result["benchmark"] == "train" and result["bar"] == 0.9
    assert {(r["impl"], r["task"], r["seed"]) for r in result["rows"]} == {("alongside", "nav", 0), ("sb3", "nav", 0)}
    for r in result["rows"]:
        assert set(r) >= {"impl", "task", "seed", "wall_s_to_bar", "env_steps", "updates"}
        assert r["env_steps"] > 0 and r["evaluations"] and all(0.0 <= e <= 1.0 for e in r["evaluations"])
        assert r["wall_s_to_bar"] is None or r["wall_s_to_bar"] > 0
    assert set(result["ratio_vs_sb3"]) == {"nav"} and set(result["ratio_is_lower_bound"]) == {"nav"}


def test_bench_train_refuses_an_unknown_task():
    from alongside.experiments.bench_train import run

    with pytest.raises(ValueError, match="unknown"):
        run(quick=True, tasks=("swim",))


def test_bench_train_attending_behind_the_shield(tmp_path):
    from alongside.experiments.bench_train import BUDGETS, _case, run

    row = _case(("alongside", "attend", 0, BUDGETS["quick"], tmp_path, 1.5))
    assert row["impl"] == "alongside" and row["env_steps"] > 0
    assert json.loads((tmp_path / "attend_s0" / "config.json").read_text())["shield"] == 1.5  # it trained behind it
    with pytest.raises(ValueError, match="--attend-shield -1.0: must be > 0"):
        run(quick=True, tasks=("attend",), attend_shield=-1.0)


def test_bench_train_runs_sb3_with_ours_settings_beside(tmp_path):
    from alongside.experiments.bench_train import BUDGETS, OURS, _case

    ours = _case(("alongside", "nav", 0, BUDGETS["quick"], tmp_path, None))
    base = _case(("sb3", "nav", 0, BUDGETS["quick"], tmp_path, None))
    same = _case(("sb3-ours-hp", "nav", 0, BUDGETS["quick"], tmp_path, None))
    assert (base["impl"], base["hidden"], base["lr"]) == ("sb3", 256, 3e-4)  # Table 3.1
    assert (same["impl"], same["hidden"], same["lr"]) == ("sb3-ours-hp", OURS["nav"]["hidden"], OURS["nav"]["lr"])
    assert (ours["hidden"], ours["lr"]) == (same["hidden"], same["lr"])
    assert json.loads((tmp_path / "nav_s0" / "config.json").read_text())["utd"] == OURS["nav"]["utd"]
