"""The README's main job, at a tiny budget."""

import json

import imageio.v3 as iio

from alongside.experiments.demo import run_demo


def test_demo_scripted_and_short_training(tmp_path):
    summary = run_demo(tmp_path / "demo", seed=0, train_seconds=2.0)
    assert len(summary["scripted"]["episodes"]) == 3
    assert any(ep["success"] for ep in summary["scripted"]["episodes"])  # the APF rule reaches a goal
    assert iio.imread(tmp_path / "demo" / "scripted" / "demo.gif", index=None).ndim == 4
    assert (tmp_path / "demo" / "train" / "policy.pt").exists()
    assert (tmp_path / "demo" / "train" / "render-nav-val.gif").exists()
    assert json.loads((tmp_path / "demo" / "summary.json").read_text())["validation"]["success"] >= 0.0
