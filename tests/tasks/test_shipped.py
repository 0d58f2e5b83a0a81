"""The policy set shipped in the package: its files load (acting-only), the registered env's
default interface runs on them, and the follower follows on the map it was made for."""

import dataclasses
import json

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env

import alongside.envs  # noqa: F401 - registers the ids
from alongside.tasks.follow_eval import evaluate_follow
from alongside.tasks.follow_config import follow_params
from alongside.tasks.policy_sets import load_policy_set, shipped_policy_set

SHIPPED = shipped_policy_set()


def test_the_shipped_files_are_small_and_described():
    for part in ("nav", "left", "right", "meta"):
        assert (SHIPPED / part / "policy.pt").stat().st_size < 2_000_000, part  # acting-only
    manifest = json.loads((SHIPPED / "manifest.json").read_text())
    assert manifest["command"].startswith("alongside reproduce follow")
    assert {"git", "validation", "corridor", "selected_seed"} <= set(manifest)


def test_the_registered_env_runs_the_shipped_set():
    env = gym.make("alongside/Following-v0", max_steps=40)
    assert env.action_space.n == 3
    check_env(env.unwrapped, skip_render_check=True)


def test_the_shipped_follower_follows():
    sub, meta, cfg = load_policy_set("shipped")
    r = evaluate_follow(meta, follow_params(cfg), episodes=16, seed=7, map_name="follow", policies=sub)
    assert r["collision"] <= 0.25, r
    assert r["reached"] >= 0.6 and r["reached_and_held"] >= 0.6, r
    with pytest.raises(ValueError, match="not a meta-agent|no policy.pt|no such folder"):
        load_policy_set(SHIPPED / "nav")


def test_the_shipped_crowd_follower_runs_among_pedestrians():
    """The set `reproduce dynamic --ship` made (the best scenario's selected seed) loads and runs
    on follow-crowd; its numbers are in its manifest and docs/results/dynamic.md."""
    from alongside.reproduce.dynamic import shipped_crowd_set

    crowd = shipped_crowd_set()
    if not (crowd / "manifest.json").exists():
        pytest.skip("no crowd policy set shipped")
    manifest = json.loads((crowd / "manifest.json").read_text())
    assert manifest["command"].startswith("alongside reproduce dynamic") and "validation" in manifest
    sub, meta, cfg = load_policy_set(crowd)
    assert cfg.map == "follow-crowd"
    r = evaluate_follow(meta, follow_params(cfg), episodes=8, seed=7, map_name="follow-crowd", policies=sub)
    assert r["collision"] <= 0.5 and r["reached"] >= 0.25, r  # it follows there (validation: the manifest)


@pytest.mark.parametrize("robot,other,family", [("fast", "fetch", "corridor"), ("fetch", "fast", "clutter")])
def test_the_shipped_field_follower_follows_its_base_through_field_scenes(robot, other, family):
    """The set `reproduce field --train ROBOT --ship` made (the seed chosen on suite:field-select)
    loads for its base only, by its name, and follows on validation scenes (the Fetch: clutter,
    where its report has it surest; its corridors: 59 %) with the
    target in line of sight; its figures over every family are in its manifest and
    docs/results/field.md."""
    import dataclasses

    import numba
    import torch

    from alongside.integration.followers import UnionView
    from alongside.reproduce.field_eval import field_scenes as _scenes
    from alongside.tasks.robot import robot_sim_params
    from alongside.training.process import use_threads

    name = f"field-{robot}"
    manifest = json.loads((shipped_policy_set(name) / "manifest.json").read_text())
    assert manifest["command"].startswith("alongside reproduce field") and manifest["robot"] == robot
    assert {"selected_seed", "selection_scores", "validation"} <= set(manifest)
    with pytest.raises(ValueError, match=robot):
        load_policy_set(name, robot=other)
    sub, meta, cfg = load_policy_set(name, robot=robot)
    scenes = _scenes(robot, family, 6)
    params = dataclasses.replace(follow_params(cfg), target_obs="visible", max_steps=max(s.max_steps for s in scenes))
    threads = (torch.get_num_threads(), numba.get_num_threads())
    use_threads(1)  # as reproduce field evaluates: two threads on two busy cores ran 20 × slower
    try:
        r = evaluate_follow(UnionView(meta), params, 6, 7, scenes, sub, sim_params=robot_sim_params(robot))
    finally:
        torch.set_num_threads(threads[0])
        numba.set_num_threads(threads[1])
    assert r["field"]["sr"] >= 0.5 and r["collision"] <= 0.2, r["field"]


def test_follow_runs_a_field_set_with_its_own_target_obs_and_refuses_oracle(tmp_path):
    """`alongside follow --policies field-fast`: the person in line of sight, as the set was
    trained (the default); asked for oracle, one clear line (its meta-agent reads τ)."""
    from alongside.tasks.follow_eval import follow_run

    r = follow_run("follow", "field-fast", tmp_path / "f", episodes=2, gif=False, max_steps=20)
    assert r["target_obs"] == "visible" and r["robot"] == "fast" and r["episodes"] == 2
    with pytest.raises(ValueError, match="trained with the target in line of sight.*--target-obs visible"):
        follow_run("follow", "field-fast", tmp_path / "g", episodes=2, gif=False, max_steps=20, target_obs="oracle")
    assert follow_run("follow", "shipped", tmp_path / "h", episodes=2, gif=False, max_steps=20)["target_obs"] == "oracle"
    # navigation round the walls toward a hidden person, and a longer prediction, at evaluation time
    r = follow_run("suite:field/doorway", "field-fast", tmp_path / "i", episodes=2, gif=False, max_steps=30,
                   hidden_nav=0.5, predict_horizon=8.0)
    assert r["episodes"] == 2 and r["target_obs"] == "visible"
    # the rates per family and per target path kind of the field's scenes, each scene's own
    from alongside.sim.field import PATH_KINDS
    from alongside.tasks.follow_eval import _follow_rooms

    kinds = [s.path_kind for s in _follow_rooms("suite:field/doorway", 2, "fast")[0]]
    assert set(r["by_path"]) == set(kinds) <= set(PATH_KINDS) and list(r["by_group"]) == ["doorway"]
    assert [r["by_path"][k]["episodes"] for k in dict.fromkeys(kinds)] == [kinds.count(k) for k in dict.fromkeys(kinds)]
    for k, g in r["by_path"].items():
        eps = [i for i, x in enumerate(kinds) if x == k]
        assert g["collision"] == pytest.approx(sum(r["per_episode"]["collision"][i] for i in eps) / len(eps))
        assert g["sr"] == pytest.approx(sum(r["per_episode"]["sr"][i] for i in eps) / len(eps))
    assert "by_path" not in follow_run("follow", "field-fast", tmp_path / "p", episodes=1, gif=False, max_steps=5)
    with pytest.raises(ValueError, match="hidden_nav"):
        follow_run("follow", "shipped", tmp_path / "j", episodes=2, gif=False, max_steps=20, hidden_nav=0.5)
    # the shield forgetting what the scan sees past: for a set with a shield; the crowd set has none
    r = follow_run("suite:field/parallel", "field-fast", tmp_path / "k", episodes=2, gif=False, max_steps=30,
                   shield_clear=0.3)
    assert r["episodes"] == 2
    with pytest.raises(ValueError, match="shield_clear.*with a shield"):
        follow_run("follow", "crowd", tmp_path / "l", episodes=2, gif=False, max_steps=20, shield_clear=0.3)
    # the shield's horizon at evaluation: the set's own unless given; a shield lets clearing be set
    from alongside.envs.attend_params import shield_params

    r = follow_run("suite:field/parallel", "field-fast", tmp_path / "o", episodes=2, gif=False, max_steps=30,
                   shield=2.5)
    assert r["episodes"] == 2 and r["shield"] == 2.5
    cfg = load_policy_set("field-fast")[2]
    assert r["shield"] != cfg.shield and shield_params(follow_params(cfg).attend).horizon == cfg.shield
    assert shield_params(follow_params(dataclasses.replace(cfg, shield=2.5)).attend).horizon == 2.5
    r = follow_run("follow", "crowd", tmp_path / "q", episodes=1, gif=False, max_steps=10, shield=1.5,
                   shield_clear=0.3)
    assert (r["shield"], r["shield_clear"]) == (1.5, 0.3)
    # the person followed checked over a longer horizon than the returns: for a set with a shield
    r = follow_run("suite:field/doorway", "field-fast", tmp_path / "t", episodes=2, gif=False, max_steps=30,
                   shield_person=2.5)
    assert r["episodes"] == 2 and r["shield_person"] == 2.5
    assert shield_params(follow_params(dataclasses.replace(cfg, shield_person=2.5)).attend).person_horizon == 2.5
    with pytest.raises(ValueError, match="'shield_person'=2.5: the person's horizon of a shield"):
        follow_run("follow", "crowd", tmp_path / "u", episodes=1, gif=False, max_steps=5, shield_person=2.5)
    # the person's margin growing along the roll-out: for a set with a shield
    r = follow_run("suite:field/circular", "field-fast", tmp_path / "w", episodes=2, gif=False, max_steps=30,
                   shield_spread=0.25)
    assert r["episodes"] == 2 and r["shield_spread"] == 0.25
    assert shield_params(follow_params(dataclasses.replace(cfg, shield_spread=0.25)).attend).person_spread == 0.25
    assert shield_params(follow_params(cfg).attend).person_spread == 0.5  # the set's own (its manifest's)
    assert shield_params(follow_params(load_policy_set("field-fetch")[2]).attend).person_spread == 0.0
    with pytest.raises(ValueError, match="'shield_spread'=0.25: the growth of the person's margin in a shield"):
        follow_run("follow", "crowd", tmp_path / "x", episodes=1, gif=False, max_steps=5, shield_spread=0.25)
    with pytest.raises(ValueError, match="'shield'=0.0: must be > 0 s"):
        follow_run("follow", "field-fast", tmp_path / "s", episodes=1, gif=False, max_steps=5, shield=0.0)
    # the spots wider beside a walking person: for attending policies that read his velocity
    r = follow_run("suite:field/parallel", "field-fast", tmp_path / "m", episodes=2, gif=False, max_steps=30,
                   side_widen=0.8)
    assert r["episodes"] == 2 and r["side_widen"] == 0.8
    with pytest.raises(ValueError, match="side_widen.*do not read his velocity"):
        follow_run("follow", "crowd", tmp_path / "n", episodes=2, gif=False, max_steps=20, side_widen=0.8)


@pytest.mark.parametrize("options, words", [
    ({"hidden_nav": 0.5, "shield_clear": 0.3}, None),
    ({"horizon": 8}, "follow_options.horizon"),
    ({"hidden_nav": "soon"}, "follow_options.hidden_nav"),
    ([0.5], "must map option names"),
    ({"shield_clear": -1.0}, "shield_clear"),
])
def test_a_sets_manifest_gives_its_following_options(tmp_path, options, words):
    """A manifest's follow_options are set on the meta-agent's config at every load; a bad one
    is refused in one line naming the file and the field."""
    import shutil

    folder = tmp_path / "set"
    shutil.copytree(shipped_policy_set("field-fast"), folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    (folder / "manifest.json").write_text(json.dumps({**manifest, "follow_options": options}))
    if words is None:
        cfg = load_policy_set(folder)[2]
        assert (cfg.hidden_nav, cfg.shield_clear) == (0.5, 0.3)
        (folder / "manifest.json").write_text(json.dumps({k: v for k, v in manifest.items() if k != "follow_options"}))
        assert load_policy_set(folder)[2].shield_clear is None  # none given: the config's own
    else:
        with pytest.raises(ValueError, match="manifest.json") as e:
            load_policy_set(folder)
        assert words in str(e.value)
