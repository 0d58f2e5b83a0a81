"""Every committed report's claims are decided by a test over seeds, and re-deciding them from
the JSON alone gives what is committed (a stale report fails here)."""

import json
import shutil
from pathlib import Path

import pytest

from alongside.plots.report import MODULES, main, redecide

DOCS = Path(__file__).resolve().parents[2] / "docs" / "results"
REPORTS = sorted(p for p in DOCS.glob("*.json") if p.stem in MODULES)


def test_every_report_is_here():
    assert {p.stem for p in REPORTS} == set(MODULES)


@pytest.mark.parametrize("path", REPORTS, ids=lambda p: p.stem)
def test_every_claim_has_a_test_a_p_value_and_a_decision(path):
    claims = json.loads(path.read_text())["claims"]
    assert claims
    for c in claims:
        assert {"test", "p_value", "decision"} <= set(c), c["claim"]
        assert c["decision"] in ("held", "not held", "undecided"), c
        assert c["held"] == (c["decision"] == "held")
        assert c["p_value"] is None or 0.0 <= c["p_value"] <= 1.0
        assert c["test"], c
        if c["p_value"] is None:  # no sampling test: said why, or decided by what every run showed
            assert c["test"].startswith(("none:", "observed", "all of", "any of")), c


@pytest.mark.parametrize("path", REPORTS, ids=lambda p: p.stem)
def test_claims_re_decided_from_the_json_are_the_committed_ones(path, tmp_path):
    for f in DOCS.iterdir():
        if f.is_file():
            shutil.copy(f, tmp_path / f.name)
    if (DOCS / "navigation").is_dir():
        shutil.copytree(DOCS / "navigation", tmp_path / "navigation")
    redecide(tmp_path / path.name)
    before = json.loads(path.read_text())["claims"]
    after = json.loads((tmp_path / path.name).read_text())["claims"]
    assert [(c["claim"], c["decision"], c["test"]) for c in after] == [(c["claim"], c["decision"], c["test"])
                                                                     for c in before]
    assert [c["p_value"] for c in after] == pytest.approx([c["p_value"] for c in before])
    assert (tmp_path / path.with_suffix(".md").name).read_text() == path.with_suffix(".md").read_text()


def test_differences_inside_the_spread_are_not_held():
    """dynamic.json's personal-space claim (4.3 vs 4.4 intrusions per minute) and the learned
    meta-agent against the distance switch among the pedestrians (11.0 ± 2.9 vs 7.0 %
    collisions) compare means inside the spread."""
    claims = json.loads((DOCS / "dynamic.json").read_text())["claims"]
    for start in ("The personal-space penalty intrudes", "The social meta-agent (the best scenario) collides less than "
                  "the distance switch"):
        c = next(c for c in claims if c["claim"].startswith(start))
        assert c["decision"] != "held" and c["p_value"] > 0.05, c


def test_report_command_refuses_what_is_not_a_report(tmp_path, capsys):
    (tmp_path / "other.json").write_text("{}")
    assert main([str(tmp_path / "other.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a report's JSON" in err and "Fix:" in err
    assert main([str(tmp_path / "following.json")]) == 2
    assert "no such file" in capsys.readouterr().err
