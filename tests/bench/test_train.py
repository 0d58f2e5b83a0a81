"""bench train: the time-to-bar benchmark runs end to end and keeps its output contract."""

import json
import subprocess
import sys

import pytest

pytest.importorskip("stable_baselines3")


def test_bench_train_quick_gives_the_contract(tmp_path):
    import os

    from alongside.bench.train import OURS

    tmp = tmp_path / "tmp"
    tmp.mkdir()
    out = subprocess.run([sys.executable, "-m", "alongside.cli", "bench", "train", "--quick", "--seeds", "1",
                          "--tasks", "nav", "--jobs", "1", "--sb3-ours-hp", "--json"],
                         capture_output=True, text=True, timeout=600, env={**os.environ, "TMPDIR": str(tmp)})
    assert out.returncode == 0, out.stderr[-2000:]
    assert not [p.name for p in tmp.iterdir() if p.name.startswith("SB3-")]  # SB3's logger wrote no folder
    result = json.loads(out.stdout)
    assert result["benchmark"] == "train" and result["bar"] == 0.9
    rows = {r["impl"]: r for r in result["rows"]}
    assert {(r["impl"], r["task"], r["seed"]) for r in result["rows"]} == {
        ("alongside", "nav", 0), ("sb3", "nav", 0), ("sb3-ours-hp", "nav", 0)}
    assert (rows["sb3"]["hidden"], rows["sb3"]["lr"]) == (256, 3e-4)  # Table 3.1
    mine = (OURS["nav"]["hidden"], OURS["nav"]["lr"])
    assert (rows["alongside"]["hidden"], rows["alongside"]["lr"]) == mine == (rows["sb3-ours-hp"]["hidden"],
                                                                             rows["sb3-ours-hp"]["lr"])
    for r in result["rows"]:
        assert set(r) >= {"impl", "task", "seed", "wall_s_to_bar", "env_steps", "updates"}
        assert r["env_steps"] > 0 and r["evaluations"] and all(0.0 <= e <= 1.0 for e in r["evaluations"])
        assert r["wall_s_to_bar"] is None or r["wall_s_to_bar"] > 0
    assert set(result["ratio_vs_sb3"]) == {"nav"} and set(result["ratio_is_lower_bound"]) == {"nav"}
    assert set(result["ratio_vs_sb3_ours_hp"]) == {"nav"}


def test_bench_train_refuses_an_unknown_task():
    from alongside.bench.train import run

    with pytest.raises(ValueError, match="unknown"):
        run(quick=True, tasks=("swim",))


def test_bench_train_attending_behind_the_shield(tmp_path):
    from alongside.bench.train import ATTEND_PRESET, BUDGETS, OURS, _case, run
    from alongside.tasks.attend import ATTEND_PRESETS

    row = _case(("alongside", "attend", 0, BUDGETS["quick"], tmp_path, 1.5))
    assert row["impl"] == "alongside" and row["env_steps"] > 0
    cfg = json.loads((tmp_path / "attend_s0" / "config.json").read_text())
    assert cfg["shield"] == 1.5  # it trained behind it
    assert cfg["lr"] == OURS["attend"]["lr"]  # with ours' settings
    assert cfg["spot_bonus"] == ATTEND_PRESETS[ATTEND_PRESET].spot_bonus > 0  # on attend-fast's task
    with pytest.raises(ValueError, match="--attend-shield -1.0: must be > 0"):
        run(quick=True, tasks=("attend",), attend_shield=-1.0)
    with pytest.raises(ValueError, match="--attend-budget 0.0: must be > 0"):
        run(quick=True, tasks=("attend",), attend_budget=0.0)


def test_bench_train_attending_task_is_attend_fast_with_table_3_1_for_sb3():
    from alongside.bench.train import ATTEND_PRESET, OURS, _attend_config
    from alongside.tasks.attend import ATTEND_PRESETS, AttendTrainConfig

    fast = ATTEND_PRESETS[ATTEND_PRESET]
    sb3 = _attend_config(3)  # what SB3 trains with: the preset's env, Table 3.1's learner
    assert (sb3.lr, sb3.hidden, sb3.seed) == (AttendTrainConfig.lr, AttendTrainConfig.hidden, 3)
    assert (sb3.spot_bonus, sb3.max_steps, sb3.collision_penalty) == (fast.spot_bonus, fast.max_steps,
                                                                      fast.collision_penalty)
    assert sb3.n_step == 1 < fast.n_step
    assert (OURS["attend"]["lr"], OURS["attend"]["n_step"]) == (fast.lr, fast.n_step)  # ours: --preset attend-fast

