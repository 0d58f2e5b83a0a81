"""The README's main job, at a tiny budget: the shipped follower on both maps and the first steps
of the field scene (the person seen only in line of sight, Follow-Bench's metrics), a short
training, and closing lines that say what the short run is (a start) beside random choices."""

import json

import imageio.v3 as iio
import pytest

from alongside.reproduce.demo import FIELD_MAP, run_demo, verdict


def test_demo_follows_and_trains(tmp_path, capsys):
    summary = run_demo(tmp_path / "demo", seed=0, train_seconds=2.0, field_steps=12)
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
    assert set(saved["validation"]) == {"trained", "untrained"}
    # the short run and random choices on the episodes the shipped follower ran (not the validation ones)
    assert saved["validation"]["trained"]["episodes"] == saved["follow"]["episodes"]
    assert saved["validation"]["trained"]["seed"] == 0
    assert "random choices already reach and hold a side in" in saved["verdict"]


def _m(held, n=16):
    return {"episodes": n, "per_episode": {"reached_and_held": [1.0] * held + [0.0] * (n - held)}}


def test_verdict_says_a_start_unless_the_difference_is_beyond_the_noise():
    same = verdict(_m(15), _m(15), 90.0)
    assert "is a start" in same and "15 vs 15 of 16" in same and "p = 0.76" in same
    better = verdict(_m(16), _m(6), 90.0)
    assert "more of these episodes than random choices" in better and "is a start" not in better


def test_the_field_steps_are_checked(tmp_path):
    with pytest.raises(ValueError, match="field_steps=-1: must be a whole number ≥ 0"):
        run_demo(tmp_path / "demo", field_steps=-1)
