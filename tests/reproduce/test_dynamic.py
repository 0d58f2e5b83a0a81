"""Smoke run of `alongside reproduce dynamic` (the pipeline, not the numbers) and its claims."""

import json

from alongside.cli import main
from alongside.plots.dynamic import claims
from alongside.reproduce.dynamic import PRESETS, _score, choose, config_hash

ROW_KEYS = {"scenario", "seeds", "collision", "collision_std", "intrusions_per_min"}


def test_reproduce_dynamic_smoke(tmp_path, capsys):
    follow, out, docs = tmp_path / "f", tmp_path / "d", tmp_path / "docs"
    # without a static reproduction: refused with the fix
    assert main(["reproduce", "dynamic", "--preset", "smoke", "--seeds", "1", "--out", str(out),
                 "--follow", str(follow)]) == 2
    assert "reproduce follow" in capsys.readouterr().err
    assert main(["reproduce", "follow", "--preset", "smoke", "--seeds", "1", "--out", str(follow), "--jobs", "1",
                 "--methods", "proposed"]) == 0
    assert main(["reproduce", "dynamic", "--preset", "smoke", "--seeds", "1", "--out", str(out), "--jobs", "1",
                 "--follow", str(follow), "--docs", str(docs)]) == 0
    summary = json.loads((docs / "dynamic.json").read_text())
    assert [r["scenario"] for r in summary["rows"]] == ["static", "scratch", "transfer", "social", "random", "switch"]
    for row in summary["rows"]:
        assert ROW_KEYS <= set(row) and 0.0 <= row["collision"] <= 1.0
    assert summary["rows"][-1]["deterministic"] and summary["rows"][-2]["seeds"] == [0]
    assert summary["claims"] and all({"claim", "held", "evidence", "test", "p_value", "decision"} <= set(c)
                                     for c in summary["claims"])
    assert (docs / "dynamic_episodes.json").exists()
    for name in ("dynamic.md", "dynamic_fig6_7_curves.png", "dynamic.gif"):
        assert (docs / name).exists(), name
    manifest = json.loads((out / "policy-set" / "manifest.json").read_text())
    assert manifest["scenario"] == summary["shipped"] and manifest["selected_seed"] == summary["shipped_seed"] == 0
    assert summary["config_hash"] == config_hash(PRESETS["smoke"])
    scores = summary["selection"]["scores"]
    assert set(scores) == {"static", "scratch", "transfer", "social"}
    assert all(set(e["per_seed"]) == {"0"} and e["episodes"] == 2 for e in scores.values())
    assert (out / "runs" / "static_s0" / "select" / "metrics.json").exists()
    assert (out / "policy-set" / "meta" / "policy.pt").exists()
    cfg = json.loads((out / "runs" / "social_s0" / "config.json").read_text())
    assert cfg["map"] == "follow-crowd" and cfg["init_meta"].endswith("proposed_s0") and cfg["intrusion_penalty"] < 0
    assert json.loads((out / "runs" / "scratch_s0" / "config.json").read_text())["init_meta"] is None


def _row(scenario, col, train=None, intr=1.0, std=0.01):
    return {"scenario": scenario, "seeds": [0, 1, 2], "collision": col, "collision_std": std,
            "train_collision": col if train is None else train, "train_collision_std": std,
            "intrusions_per_min": intr, "intrusions_per_min_std": std}


def test_claims_are_decided_by_tests_over_seeds():
    rows = [_row("static", 0.5), _row("scratch", 0.4), _row("transfer", 0.25, 0.35), _row("social", 0.2, intr=0.5)]
    result = claims({"rows": rows, "val_episodes": 100, "best": "transfer", "metrics_version": 2})
    assert len(result) == 4 and all(c["decision"] == "held" for c in result), result
    rows = [_row("static", 0.1), _row("scratch", 0.4), _row("transfer", 0.35, 0.5), _row("social", 0.31, intr=2.0)]
    assert [c["decision"] for c in claims({"rows": rows, "val_episodes": 100, "best": "transfer",
                                          "metrics_version": 2})] == ["not held"] * 4
    # dynamic.json's intrusions (2.64 ± 0.35 vs 2.95 ± 0.54 over 3 seeds): inside the spread
    rows = [_row("transfer", 0.2), {**_row("social", 0.26), "intrusions_per_min": 2.64, "intrusions_per_min_std": 0.35}]
    rows[0].update(intrusions_per_min=2.95, intrusions_per_min_std=0.54)
    c = next(c for c in claims({"rows": rows, "val_episodes": 100, "best": "transfer"})
             if c["claim"].startswith("The personal-space penalty"))
    assert c["decision"] == "undecided" and c["p_value"] > 0.05 and c["test"].startswith("Welch")


def _sel(col, held, seeds=(0, 1, 2)):
    per = {str(s): {"collision": c, "reached_and_held": h} for s, c, h in zip(seeds, col, held)}
    return {"episodes": 50, "per_seed": per, "collision": sum(col) / len(col), "reached_and_held": sum(held) / len(held)}


def test_the_best_scenario_is_chosen_on_the_selection_set_and_shipped_only_if_it_beats_static():
    table = {"static": _sel([0.1, 0.0, 0.2], [0.5, 0.6, 0.4]), "scratch": _sel([0.3, 0.3, 0.3], [0.9] * 3),
             "transfer": _sel([0.2, 0.1, 0.1], [0.5, 0.7, 0.6]), "social": _sel([0.2, 0.1, 0.1], [0.5, 0.5, 0.5])}
    # transfer: fewest collisions among the trained (tie with social broken by reached-and-held), but not below static
    assert choose(table) == {"best": "transfer", "selected_seed": 1, "beats_static": False, "shipped": "static",
                             "shipped_seed": 1}
    table["transfer"] = _sel([0.05, 0.0, 0.1], [0.5, 0.7, 0.6])
    assert choose(table) == {"best": "transfer", "selected_seed": 1, "beats_static": True, "shipped": "transfer",
                             "shipped_seed": 1}
    assert choose({"static": table["static"]})["best"] is None


def test_the_config_hash_changes_with_what_is_run():
    import dataclasses

    quick = PRESETS["quick"]
    assert config_hash(quick) == config_hash(dataclasses.replace(quick))
    assert config_hash(quick) != config_hash(dataclasses.replace(quick, intrusion_penalty=-4.0))
    assert config_hash(quick) != config_hash(quick, ("scratch", "transfer"))


def test_the_committed_report_matches_what_reproduce_dynamic_runs_today():
    """A dynamic.json made by another configuration than today's is stale: rerun
    `alongside reproduce dynamic` (docs/following.md) when this fails."""
    from pathlib import Path

    saved = json.loads((Path(__file__).parents[2] / "docs" / "results" / "dynamic.json").read_text())
    scenarios = tuple(r["scenario"] for r in saved["rows"] if r["scenario"] in ("scratch", "transfer", "social"))
    assert saved["config_hash"] == config_hash(PRESETS[saved["preset"]], scenarios)
    # the shipped crowd set is what the selection set chose, never worse than the static meta-agent there
    sel = saved["selection"]["scores"]
    shipped = saved["shipped"]
    assert shipped == (saved["best"] if saved["beats_static"] else "static")
    assert _score(sel[shipped]) <= _score(sel["static"])
