"""`alongside reproduce field`: the pipeline on a smoke preset (not the numbers), the policy
argument's checks, and the claims decided over seeds."""

import json

import pytest

from alongside.plots.field import claims
from alongside.reproduce.field import PRESETS, parse_policies, reproduce_field

CROWD = "src/alongside/policies/crowd"


def test_reproduce_field_smoke(tmp_path):
    out, docs = tmp_path / "f", tmp_path / "docs"
    summary = reproduce_field("smoke", out, docs, policies=f"fetch={CROWD}")
    fams = [*PRESETS["smoke"].families, "all"]
    assert [(r["method"], r["family"]) for r in summary["rows"]] == [
        (m, f) for m in ("proposed", "switch", "random", "dwa", "sfm") for f in fams]
    saved = json.loads((docs / "field.json").read_text())
    for r in saved["rows"]:
        assert {"method", "robot", "family", "sr", "tvr", "tint", "tinp", "jerk", "collision", "episodes",
                "seeds", "sr_std"} <= set(r) and r["robot"] == "fetch" and 0.0 <= r["sr"] <= 1.0
    assert [len(r["seeds"]) for r in saved["rows"] if r["family"] == "all"] == [1, 0, 3, 0, 0]
    for r in saved["rows"]:  # every collision is of one kind: the target, another person or an obstacle
        assert r["hit_person"] + r["hit_other"] + r["collision_obstacle"] == pytest.approx(r["collision"])
    assert "hit: target / others / obstacles %" in (docs / "field.md").read_text()
    assert saved["claims"] and all({"claim", "test", "p_value", "decision"} <= set(c) for c in saved["claims"])
    assert (docs / "field.md").exists() and (docs / "field_sr_fetch.png").exists()
    again = reproduce_field("smoke", out, None, policies=f"fetch={CROWD}")  # the saved cells are reused
    assert again["rows"] == summary["rows"]
    cell = out / "cells" / "fetch" / "dwa_s0" / "doorway.json"  # as another preset's, of more episodes
    cell.write_text(json.dumps({**json.loads(cell.read_text()), "episodes": 100}))
    with pytest.raises(ValueError, match="dwa_s0/doorway.json holds 100 episodes, not preset smoke's 1.*new --out"):
        reproduce_field("smoke", out, None, policies=f"fetch={CROWD}")


@pytest.mark.parametrize("text, words", [("fetch", "ROBOT=DIR"), ("fetch=", "ROBOT=DIR"),
                                         ("fetch=/nonexistent", "not a policy set")])
def test_bad_policies_are_refused_with_the_fix(text, words):
    with pytest.raises(ValueError, match=words):
        parse_policies(text)


def _row(method, family, sr, robot="fast", coll=0.0, tinp=0.0, seeds=3):
    det = method not in ("proposed", "random")
    vals = [sr] if det else [sr - 0.01, sr, sr + 0.01][:seeds]
    return {"method": method, "robot": robot, "family": family, "episodes": 50, "seeds": [] if det else [0, 1, 2],
            "deterministic": det, "sr": sr, "collision": coll, "tinp": tinp,
            "per_seed": {"sr": vals, "collision": [coll] * len(vals), "tinp": [tinp] * len(vals)}}


def test_field_claims_are_decided_over_seeds():
    fams = ["doorway", "circular"]
    rows = [_row("proposed", f, 0.9) for f in [*fams, "all"]]
    rows += [_row(m, f, 0.5) for m in ("switch", "random", "dwa", "sfm") for f in [*fams, "all"]]
    result = {c["claim"]: c["decision"] for c in claims({"rows": rows, "families": fams})}
    assert result["fast: the proposed follower's SR over all families is at least 85 %"] == "held"
    assert result["fast: the proposed follower's SR is at least 70 % in every family"] == "held"
    assert result["fast: the proposed follower's SR over all families beats the DWA follower's by ≥ 15 points"] == "held"
    assert result["fast, doorway: the learned meta-agent's SR beats random choices' by ≥ 10 points"] == "held"
    assert result["fast: the learned meta-agent's SR over all families beats the distance switch's"] == "held"
    assert result["fast: the proposed follower collides less than the DWA follower over all families"] == "undecided"
    rows = [_row("proposed", f, 0.6) for f in [*fams, "all"]] + [_row("dwa", "all", 0.55)]
    result = {c["claim"]: c["decision"] for c in claims({"rows": rows, "families": fams})}
    assert result["fast: the proposed follower's SR over all families is at least 85 %"] == "not held"
    assert result["fast: the proposed follower's SR over all families beats the DWA follower's by ≥ 15 points"] == "not held"


def test_the_command_runs_and_refuses_a_bad_set(tmp_path, capsys):
    from alongside.cli import main

    assert main(["reproduce", "field", "--preset", "smoke", "--out", str(tmp_path / "f"), "--policies", "fetch=crowd",
                 "--methods", "dwa"]) == 0
    assert "field.md" in capsys.readouterr().out
    assert main(["reproduce", "field", "--preset", "smoke", "--out", str(tmp_path / "g"),
                 "--policies", f"fast={CROWD}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "fetch" in err and "fast" in err


def test_a_follower_trained_for_the_fast_base_on_the_field_pipeline(tmp_path):
    summary = reproduce_field("smoke", tmp_path, None, methods=("proposed", "dwa"), train=("fast",), seeds=2, jobs=1)
    sets = summary["policies"]["fast"]
    assert [p.rsplit("/", 1)[1] for p in sets] == ["set_s0", "set_s1"]
    cfg = json.loads((tmp_path / "train" / "fast" / "runs" / "meta_s1" / "config.json").read_text())
    assert (cfg["robot"], cfg["map"], cfg["target_obs"], cfg["eval_map"], cfg["seed"]) == (
        "fast", "random:field", "visible", "suite:field-select", 1)
    assert json.loads((tmp_path / "train" / "fast" / "runs" / "nav_s0" / "config.json").read_text())["robot"] == "fast"
    # two left attending seeds, each scored as a follower on the selection scenes; the meta-agents use the one kept
    runs = tmp_path / "train" / "fast" / "runs"
    seeds = [json.loads((runs / f"left_s{k}" / "config.json").read_text())["seed"] for k in (0, 1)]
    assert seeds[1] == seeds[0] + 1 and (runs / "right_s1" / "policy.pt").exists()
    choice = json.loads((tmp_path / "train" / "fast" / "attend_choice.json").read_text())
    assert [c["left"] for c in choice["candidates"]] == ["left_s0", "left_s1"] and choice["split"] == "select"
    assert all(len(c["by_family"]) == 7 for c in choice["candidates"])
    kept = f"left_s{choice['chosen']}"
    assert cfg["left"].endswith(kept) and cfg["right"].endswith(f"right_s{choice['chosen']}")
    assert json.loads((tmp_path / "train" / "fast" / "set_s0" / "manifest.json").read_text())["left_chosen_on"][
        "scores"].keys() == {"left_s0", "left_s1"}
    row = next(r for r in summary["rows"] if (r["method"], r["family"]) == ("proposed", "all"))
    assert row["robot"] == "fast" and row["seeds"] == [0, 1]
    # --ship: the seed chosen on the selection rounds (none in smoke: seed 0), then the best round's
    from alongside.reproduce.field import ship_field_set
    from alongside.tasks.policy_sets import load_policy_set

    dest = ship_field_set(tmp_path, "fast", [type(tmp_path)(p) for p in sets], summary, dest=tmp_path / "shipped")
    manifest = json.loads((dest / "manifest.json").read_text())
    assert (manifest["selected_seed"], manifest["selection_scores"]) == (0, [None, None])
    assert manifest["validation"]["sr"] == row["per_seed"]["sr"][0] and "--train fast --seeds 2 --methods proposed,dwa --ship" in manifest["command"]
    assert manifest["sources"]["nav"] == "OUT/train/fast/runs/nav_s0"
    assert load_policy_set(dest, robot="fast")[2].seed == 0
    for s, rounds in ((0, "0.5,0.1\n0.6,0.3\n"), (1, "0.4,0.0\n")):  # seed 0's best round 0.4, seed 1's 0.4
        (tmp_path / "train" / "fast" / "runs" / f"meta_s{s}" / "eval.csv").write_text("success,collision\n" + rounds)
    assert json.loads((ship_field_set(tmp_path, "fast", [type(tmp_path)(p) for p in sets], summary,
                                      dest=tmp_path / "shipped") / "manifest.json").read_text())["selected_seed"] == 0
    (tmp_path / "train" / "fast" / "runs" / "meta_s1" / "eval.csv").write_text("success,collision\n0.7,0.2\n")
    dest = ship_field_set(tmp_path, "fast", [type(tmp_path)(p) for p in sets], summary, dest=tmp_path / "shipped")
    assert json.loads((dest / "manifest.json").read_text())["selected_seed"] == 1
    assert load_policy_set(dest, robot="fast")[2].seed == 1
    # following options the report was scored with go into the manifest, and every load applies them
    opts = {"hidden_nav": 0.5, "predict_horizon": 8.0, "shield_clear": 0.3}
    dest = ship_field_set(tmp_path, "fast", [type(tmp_path)(p) for p in sets], {**summary, "follow_options": opts},
                          dest=tmp_path / "shipped")
    assert json.loads((dest / "manifest.json").read_text())["follow_options"] == opts
    cfg = load_policy_set(dest, robot="fast")[2]
    assert (cfg.hidden_nav, cfg.predict_horizon, cfg.shield_clear, cfg.seed) == (0.5, 8.0, 0.3, 1)
    # a per-robot value: this robot's
    per_robot = {"hidden_nav": 0.5, "predict_horizon": {"fast": 6.0, "fetch": 2.0}}
    dest = ship_field_set(tmp_path, "fast", [type(tmp_path)(p) for p in sets], {**summary, "follow_options": per_robot},
                          dest=tmp_path / "shipped")
    assert json.loads((dest / "manifest.json").read_text())["follow_options"] == {"hidden_nav": 0.5, "predict_horizon": 6.0}


def test_a_following_option_may_be_given_per_robot(tmp_path, capsys):
    """--predict-horizon fetch=8: that robot's followers run with it, the summary and the command
    say so; a robot not in the report, or an unreadable value, is refused in one line."""
    from alongside.cli import main
    from alongside.reproduce.field import robot_options

    assert robot_options({"side_widen": {"fast": 0.8}, "hidden_nav": 0.5}, "fast") == {"side_widen": 0.8, "hidden_nav": 0.5}
    assert robot_options({"side_widen": {"fast": 0.8}, "hidden_nav": 0.5}, "fetch") == {"hidden_nav": 0.5}
    out = tmp_path / "s"
    args = ["reproduce", "field", "--preset", "smoke", "--out", str(out), "--policies", f"fetch={CROWD}",
            "--methods", "switch"]
    assert main([*args, "--predict-horizon", "fetch=8"]) == 0
    saved = json.loads((out / "field.json").read_text())
    assert saved["follow_options"] == {"predict_horizon": {"fetch": 8.0}}
    assert saved["command"].endswith("--predict-horizon fetch=8.0") and "8.0 (fetch)" in (out / "field.md").read_text()
    capsys.readouterr()
    assert main([*args, "--out", str(tmp_path / "t"), "--predict-horizon", "fast=8"]) == 2
    assert "robot ['fast'] is not in this report" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main([*args, "--predict-horizon", "fetch=soon"])
    assert "'fetch=soon': unreadable. Fix:" in capsys.readouterr().err


def test_rows_hold_tinp_at_the_spot_only_where_every_cell_does():
    """Cells saved before ``tinp_spot`` existed make rows without it (and the table a dash)."""
    from alongside.plots.field import _table
    from alongside.reproduce.field import KINDS, METRICS, _pooled, _row

    base = {k: 0.5 for k in METRICS if k != "tinp_spot"}
    new, old = [{**base, "seed": s, "episodes": 2, "tinp_spot": 0.6, "per_episode": {}} for s in (0, 1)], \
        [{**base, "seed": s, "episodes": 2, "per_episode": {}} for s in (0, 1)]
    assert _row("proposed", "fast", "corridor", new)["tinp_spot"] == pytest.approx(0.6)
    assert "tinp_spot" not in _row("proposed", "fast", "corridor", [new[0], old[1]])
    assert "tinp_spot" not in _pooled([new, old])[0] and _pooled([new, new])[0]["tinp_spot"] == pytest.approx(0.6)
    rows = [_row("proposed", "fast", "corridor", new), _row("switch", "fast", "corridor", old)]
    table = _table({"rows": rows}, "fast")
    assert "TinP at his side" in table[0] and " 60.0 ± 0.0 |" in table[2] and "| – |" in table[3]
    assert "TinP at his side" not in _table({"rows": rows[1:]}, "fast")[0]
    assert "hit: target" in table[0] and table[2].count("| 50.0 / 50.0 / 50.0 |") == 1  # the kinds' column
    assert "hit: target" not in _table({"rows": [_row("switch", "fast", "corridor", [
        {k: v for k, v in c.items() if k not in KINDS} for c in old])]}, "fast")[0]


def test_ship_needs_a_follower_trained_here(tmp_path):
    with pytest.raises(ValueError, match="--ship.*--train"):
        reproduce_field("smoke", tmp_path, None, policies=f"fetch={CROWD}", ship=True)


def test_a_trained_robot_reports_its_training_time_by_part(tmp_path):
    summary = reproduce_field("smoke", tmp_path, tmp_path / "docs", methods=("dwa",), train=("fast",), seeds=1, jobs=1)
    t = summary["training"]["fast"]
    assert t["nav_s"] > 0 and len(t["left_s"]) == 2 and min(t["left_s"]) > 0 and len(t["meta_s"]) == 1
    assert t["meta_s"][0] > 0 and t["choose_s"] > 0 and t["left_chosen"] in (0, 1)
    assert t["wall_s"] >= max(t["nav_s"], *t["left_s"]) and "min of wall time" in (tmp_path / "docs" / "field.md").read_text()
    assert "Trained here" in (tmp_path / "docs" / "field.md").read_text()
    assert f"(2 seeds; seed {t['left_chosen']}, whose follower scored best" in (tmp_path / "docs" / "field.md").read_text()
    # the results folder copied elsewhere resumes: nothing trained again, the sets name the copy's runs
    import shutil

    moved = tmp_path / "moved"
    shutil.copytree(tmp_path / "train", moved / "train")
    meta = moved / "train" / "fast" / "runs" / "meta_s0" / "policy.pt"
    before = meta.stat().st_mtime_ns
    again = reproduce_field("smoke", moved, None, methods=("dwa",), train=("fast",), seeds=1, jobs=1)
    assert meta.stat().st_mtime_ns == before and again["policies"]["fast"] == [str(moved / "train" / "fast" / "set_s0")]
    # a later call adds a seed: the one call's wall time is told as what it trained, not all of it
    more = reproduce_field("smoke", moved, moved / "docs", methods=("dwa",), train=("fast",), seeds=2, jobs=1)
    t = more["training"]["fast"]
    assert (t["wall_seeds"], len(t["meta_s"])) == (1, 2) and t["meta_s"][1] > 0
    assert "The sub-policies and the first meta-agent (a later call trained the rest) took" in \
        (moved / "docs" / "field.md").read_text()


def test_the_left_attending_policy_kept_is_the_best_follower_of_its_seeds(tmp_path):
    """choose_attending: the most SR minus collisions over every family (ties: the first),
    from the saved scores; made once."""
    from alongside.reproduce.field_train import TRAINING, choose_attending
    from alongside.sim.field import FAMILIES

    def scored(k, sr, coll):
        for f in FAMILIES:
            path = tmp_path / "r" / "choose" / f"left_s{k}" / f"{f}.json"
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps({"family": f, "episodes": 1, "sr": sr, "collision": coll, "wall_s": 1.0}))

    lefts, rights = [tmp_path / "left_s0", tmp_path / "left_s1"], [tmp_path / "right_s0", tmp_path / "right_s1"]
    scored(0, 0.9, 0.3)  # 0.6
    scored(1, 0.8, 0.1)  # 0.7: kept, though its SR is lower
    assert choose_attending(tmp_path / "r", "fast", TRAINING["smoke"], tmp_path / "nav", lefts, rights, 1) == 1
    saved = json.loads((tmp_path / "r" / "attend_choice.json").read_text())
    assert [round(c["score"], 6) for c in saved["candidates"]] == [0.6, 0.7] and saved["chosen"] == 1
    scored(0, 1.0, 0.0)  # made once: later scores do not change it
    assert choose_attending(tmp_path / "r", "fast", TRAINING["smoke"], tmp_path / "nav", lefts, rights, 1) == 1
    (tmp_path / "r" / "attend_choice.json").unlink()
    scored(1, 1.0, 0.0)  # a tie: the first
    assert choose_attending(tmp_path / "r", "fast", TRAINING["smoke"], tmp_path / "nav", lefts, rights, 1) == 0
    assert choose_attending(tmp_path / "one", "fast", TRAINING["smoke"], tmp_path / "nav", lefts[:1], rights[:1], 1) == 0


def test_design_choices_run_on_the_selection_scenes_with_following_options(tmp_path, capsys):
    """--split select with --predict-horizon and --hidden-nav: field_select.* on the selection
    scenes, the options in the summary and the command; an out keeps its split and options."""
    from alongside.cli import main

    out = tmp_path / "s"
    args = ["reproduce", "field", "--preset", "smoke", "--out", str(out), "--policies", f"fetch={CROWD}",
            "--methods", "proposed,switch"]
    assert main([*args, "--split", "select", "--predict-horizon", "8", "--hidden-nav", "0.5"]) == 0
    assert "field_select.md" in capsys.readouterr().out
    saved = json.loads((out / "field_select.json").read_text())
    assert saved["split"] == "select" and saved["follow_options"] == {"predict_horizon": 8.0, "hidden_nav": 0.5}
    assert saved["command"].endswith("--methods proposed,switch --split select --hidden-nav 0.5 --predict-horizon 8.0")
    assert "selection scenes per family" in (out / "field_select.md").read_text() and not (out / "field.md").exists()
    assert main(args) == 2  # the validation scenes without options: another out
    assert "its cells were evaluated with" in capsys.readouterr().err
    with pytest.raises(ValueError, match="--ship"):
        reproduce_field("smoke", tmp_path / "t", None, policies=f"fetch={CROWD}", ship=True, split="select")
    # an option the set cannot take (the crowd set has no shield to clear): refused before any cell
    with pytest.raises(ValueError, match="policy set .*crowd.*shield_clear"):
        reproduce_field("smoke", tmp_path / "u", None, policies=f"fetch={CROWD}", follow={"shield_clear": 0.3})
    assert not (tmp_path / "u").exists()


def test_a_finished_meta_agent_run_of_the_shifted_layout_is_reused_and_an_unfinished_one_refused(tmp_path):
    """`--train` finds a meta-agent run made before `meta_layout` done and reuses it as it was
    trained (the shipped report's own --out); one left unfinished cannot resume in the new layout."""
    import dataclasses

    from alongside.reproduce.field_train import _meta_run
    from alongside.tasks.follow_config import FollowTrainConfig

    cfg = FollowTrainConfig(target_obs="visible", map="random:field")
    saved = {k: v for k, v in dataclasses.asdict(cfg).items() if k != "meta_layout"}  # as runs made before it
    folder = tmp_path / "meta_s0"
    folder.mkdir()
    (folder / "config.json").write_text(json.dumps(saved))
    with pytest.raises(ValueError, match=r"other settings \{'meta_layout': \('shifted', 'union'\)\}"):
        _meta_run((cfg, folder))
    (folder / "policy.pt").write_bytes(b"")  # finished
    assert _meta_run((cfg, folder)) == "meta_s0: done before"
