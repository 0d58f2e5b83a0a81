"""Smoke run of `alongside reproduce generalise` (the pipeline, not the numbers)."""

import json

import pytest

from alongside.cli import main


def test_reproduce_generalise_smoke(tmp_path):
    out, docs = tmp_path / "g", tmp_path / "docs"
    assert main(["reproduce", "generalise", "--preset", "smoke", "--out", str(out), "--jobs", "1",
                 "--docs", str(docs)]) == 0
    summary = json.loads((docs / "generalisation.json").read_text())
    suites = {(r["policy"], r["suite"]) for r in summary["rows"]}
    for policy in ("thesis", "robust"):
        assert {(policy, "nav-train"), (policy, "nav-val"), (policy, "generated")} <= suites
        assert any(p == policy and s.startswith("generated/") for p, s in suites)
    for r in summary["rows"]:
        assert {"policy", "suite", "success", "collision", "episodes"} <= set(r)
    assert summary["claims"] and (docs / "generalisation.md").exists()
    mtime = (out / "runs" / "nav-robust" / "policy.pt").stat().st_mtime_ns
    assert main(["reproduce", "generalise", "--preset", "smoke", "--out", str(out), "--jobs", "1"]) == 0
    assert (out / "runs" / "nav-robust" / "policy.pt").stat().st_mtime_ns == mtime
    # a second seed trains beside the first (kept), and the rows become means over both
    assert main(["reproduce", "generalise", "--preset", "smoke", "--out", str(out), "--jobs", "1", "--seeds", "2"]) == 0
    assert (out / "runs" / "nav-robust" / "policy.pt").stat().st_mtime_ns == mtime
    assert (out / "runs" / "nav-robust_s1" / "policy.pt").exists() and (out / "runs" / "nav-thesis_s1" / "policy.pt").exists()
    two = json.loads((out / "summary.json").read_text())
    assert all(r["seeds"] == [0, 1] and "success_std" in r for r in two["rows"])
    one = {(r["policy"], r["suite"]): r for r in summary["rows"]}
    for r in two["rows"]:
        first = json.loads((out / "runs" / f"nav-{r['policy']}_s1" / "generalise.json").read_text())
        other = next(x for x in first if x["suite"] == r["suite"])
        assert r["success"] == pytest.approx((one[r["policy"], r["suite"]]["success"] + other["success"]) / 2)
