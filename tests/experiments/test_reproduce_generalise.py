"""Smoke run of `alongside reproduce generalise` (the pipeline, not the numbers)."""

import json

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
