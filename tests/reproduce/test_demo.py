"""The README's main job, at a tiny budget: the shipped follower on both maps and the first steps
of the field scene (the person seen only in line of sight, Follow-Bench's metrics), a short
navigation training, and a closing line that says whether it beats random actions beyond the
noise."""

import json

import imageio.v3 as iio
import numpy as np
import pytest

from alongside.reproduce.demo import FIELD_MAP, NAV_EPISODES, RandomActions, run_demo, verdict


def test_demo_follows_and_trains(tmp_path, capsys):
    summary = run_demo(tmp_path / "demo", seed=0, train_steps=2_100, field_steps=12)
    for name in ("follow", "corridor", "field"):
        assert iio.imread(tmp_path / "demo" / name / "follow.gif", index=None).ndim == 4
        assert 0.0 <= summary[name]["collision"] <= 1.0
    field = json.loads((tmp_path / "demo" / "field" / "metrics.json").read_text())
    assert (field["map"], field["target_obs"], field["episodes"], field["robot"]) == (FIELD_MAP, "visible", 1, "fetch")
    assert field["steps"] <= 12 and summary["field"]["sr"] == field["field"]["sr"]
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("field ("))
    assert all(k in line for k in ("SR ", "TVR ", "TinT ", "TinP ", "the thesis-room follower on the Fetch base",
                                   "never trained for"))
    assert (tmp_path / "demo" / "train" / "policy.pt").exists()
    saved = json.loads((tmp_path / "demo" / "summary.json").read_text())
    assert 2_100 <= saved["train"]["env_steps"] < 2_100 + 8  # stopped at the budget (8 worlds a vector step)
    # one check on the selection episodes, at 2,000 env steps, below the bar
    assert [c["env_steps"] for c in saved["train"]["checks"]] == [2_000] and saved["train"]["checks"][0]["success"] < 0.9
    assert set(saved["validation"]) == {"trained", "untrained"}
    v = saved["validation"]
    assert v["trained"]["map"] == "nav-val" and v["trained"]["episodes"] == NAV_EPISODES == v["untrained"]["episodes"]
    assert v["untrained"]["success"] == 0.0  # random actions never reach the goal
    assert "the navigation policy" in saved["verdict"] and f"{saved['train']['env_steps']:,} env steps" in saved["verdict"]


def _m(successes, n=30):
    return {"episodes": n, "success": successes / n}


def test_verdict_says_learned_only_beyond_the_noise():
    same = verdict(_m(2), _m(0), 15_000, 60.0)
    assert "does not yet reach" in same and "2 vs 0 of 30" in same and "p = 0.25" in same
    better = verdict(_m(29), _m(0), 15_000, 60.0)
    assert "it learned" in better and "29 vs 0 of 30" in better and "does not" not in better


def test_random_actions_are_seeded_and_in_range():
    a, b = RandomActions(3).act(np.zeros((5, 4))), RandomActions(3).act(np.zeros((5, 4)))
    assert np.array_equal(a, b) and a.shape == (5, 2) and np.all(np.abs(a) <= 1.0)


def test_the_field_steps_are_checked(tmp_path):
    with pytest.raises(ValueError, match="field_steps=-1: must be a whole number ≥ 0"):
        run_demo(tmp_path / "demo", field_steps=-1)
