"""Person following (thesis ch. 5) end to end at toy size: tiny sub-policy runs, the Double-DQN
meta-agent and a SAC baseline trained on them, policy sets, `alongside follow`, and the one-line
refusals of wrong run folders."""

import dataclasses
import json

import numpy as np
import pytest

from alongside.cli import main
from alongside.tasks.attend import AttendTrainConfig
from alongside.tasks.follow_config import FollowTrainConfig
from alongside.tasks.nav import NavTrainConfig
from alongside.tasks.follow_eval import DistanceSwitch, evaluate_follow
from alongside.tasks.follow_config import follow_params
from alongside.tasks.policy_sets import load_policy_set, load_subpolicies, write_policy_set
from alongside.tasks.follow import train_follow
from alongside.tasks.mirror import mirror_run
from alongside.training.policies import load_policy
from alongside.tasks.attend import train_attend
from alongside.tasks.nav import train_nav
from alongside.agents import DoubleDQN

SMALL = dict(hidden=16, batch_size=16, buffer_size=2_000, checkpoint_every=1e9, threads=1, seed=1)
NAV = NavTrainConfig(speed="D", episodes=2, num_envs=2, max_steps=15, learning_starts=20, eval_every=0, **SMALL)
ATT = AttendTrainConfig(episodes=2, num_envs=2, max_steps=15, learning_starts=20, eval_every=0, **SMALL)
FOLLOW = FollowTrainConfig(episodes=3, num_envs=2, max_steps=20, learning_starts=20, target_update_every=5, **SMALL)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("subpolicies")
    train_nav(NAV, root / "nav", progress=False, tensorboard=False)
    train_attend(ATT, root / "left", progress=False, tensorboard=False)
    mirror_run(root / "left", root / "right")
    return root


def _cfg(runs, **kw):
    return dataclasses.replace(FOLLOW, nav=str(runs / "nav"), left=str(runs / "left"), right=str(runs / "right"), **kw)


def test_meta_agent_trains_on_the_subpolicies(runs, tmp_path):
    cfg = _cfg(runs)
    summary = train_follow(cfg, tmp_path / "meta", progress=False, tensorboard=False)
    assert summary["episodes_run"] >= 3 and summary["updates"] > 0
    agent, loaded = load_policy(tmp_path / "meta", "follow")
    assert isinstance(agent, DoubleDQN) and loaded == cfg
    header = (tmp_path / "meta" / "episodes.csv").read_text().splitlines()[0].split(",")
    assert {"choice_left", "choice_nav", "choice_right", "reached", "collision"} <= set(header)
    # a policy set made of the four runs loads and follows on any map with a person
    ps = write_policy_set(tmp_path / "set", runs / "nav", runs / "left", runs / "right", tmp_path / "meta",
                          {"command": "test"})
    sub, meta, _ = load_policy_set(ps)
    r = evaluate_follow(meta, follow_params(cfg), episodes=2, seed=0, map_name="follow", policies=sub)
    assert 0.0 <= r["collision"] <= 1.0 and abs(sum(r["choice"].values()) - 1.0) < 1e-6
    out = tmp_path / "follow-out"
    assert main(["follow", "--map", "corridor", "--policies", str(ps), "--out", str(out), "--episodes", "2",
                 "--max-steps", "30"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["episodes"] == 2 and (out / "follow.gif").stat().st_size > 0
    # the following suite: a generated room per episode, the rates per category beside the whole
    assert main(["follow", "--map", "suite:generated", "--policies", str(ps), "--out", str(out), "--episodes", "4",
                 "--max-steps", "20", "--no-gif"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["map"] == "suite:generated" and list(metrics["by_group"]) == ["open", "clutter", "doorways", "walking"]
    assert all(g["episodes"] == 1 for g in metrics["by_group"].values())
    assert main(["follow", "--map", "suite:nope", "--policies", str(ps), "--out", str(out)]) == 2


@pytest.mark.parametrize("method", ["sac-attending", "sac-navigation", "sac-transfer", "half"])
def test_baselines_train(runs, tmp_path, method):
    summary = train_follow(_cfg(runs, method=method, episodes=2), tmp_path / method, progress=False, tensorboard=False)
    assert summary["episodes_run"] >= 2
    agent, cfg = load_policy(tmp_path / method, "follow")
    obs_dim = {"sac-attending": 667, "sac-navigation": 666, "sac-transfer": 14, "half": 667}[method]
    assert agent.obs_dim == obs_dim


def test_transfer_starts_from_the_navigation_weights(runs):
    from alongside.tasks.follow import FOLLOW

    cfg = _cfg(runs, method="sac-transfer")
    env = FOLLOW.make_env(cfg)
    agent = FOLLOW.make_agent(cfg, env.single_observation_space, env.single_action_space, 0)
    nav, _ = load_policy(runs / "nav", "nav")
    obs = np.random.default_rng(0).uniform(0, 2, (4, 14)).astype(np.float32)
    assert np.allclose(agent.act(obs, deterministic=True), nav.act(obs, deterministic=True))


def test_wrong_run_folders_are_refused(runs, tmp_path):
    with pytest.raises(ValueError, match="--nav .*kind 'attend', not 'nav'"):
        load_subpolicies(runs / "left", runs / "left", runs / "right")
    with pytest.raises(ValueError, match="--left .*no policy.pt"):
        load_subpolicies(runs / "nav", tmp_path, runs / "right")
    with pytest.raises(ValueError, match="--right .*attends the left side"):
        load_subpolicies(runs / "nav", runs / "left", runs / "left")
    out = tmp_path / "x"
    assert main(["train", "follow", "--out", str(out), "--nav", str(runs / "left"), "--left", str(runs / "left"),
                 "--right", str(runs / "right"), "--episodes", "1", "--no-progress"]) == 2
    with pytest.raises(ValueError, match="policy set .*no such folder"):
        load_policy_set(tmp_path / "missing")


def test_distance_switch_picks_by_distance_and_side():
    n = 662
    obs = np.zeros((3, n + 5), np.float32)
    obs[0, n:n + 2] = (5.0, 0.0)  # far ahead: navigate
    obs[1, n:n + 2] = (0.0, -1.0)  # the person 1 m to the robot's right, both facing +x: robot on his left
    obs[2, n:n + 2] = (0.0, 1.0)  # 1 m to the robot's left: the robot is on his right
    assert DistanceSwitch().act(obs).tolist() == [1, 0, 2]


def test_eval_and_render_take_a_following_run(runs, tmp_path):
    from alongside.tasks.runs import eval_run, render_run

    run = tmp_path / "meta"
    train_follow(_cfg(runs), run, progress=False, tensorboard=False)
    m = eval_run(run, "follow", episodes=2)
    assert m["episodes"] == 2 and (run / "eval-follow" / "metrics.json").exists()
    assert render_run(run, "follow").stat().st_size > 0


def test_robust_attending_runs_plug_into_following_behind_the_shield(runs, tmp_path):
    # an attending run that reads the planner's waypoint and his velocity (attend-robust's observation), its mirror
    robust = dataclasses.replace(ATT, side="left", obs_waypoint=1.5, obs_person_velocity=True, v_min=-0.25)
    train_attend(robust, tmp_path / "left", progress=False, tensorboard=False)
    mirror_run(tmp_path / "left", tmp_path / "right")
    # and a navigation run that reads a planner's waypoint (nav-planner's observation)
    train_nav(dataclasses.replace(NAV, obs_waypoint=1.5), tmp_path / "nav", progress=False, tensorboard=False)
    sub = load_subpolicies(tmp_path / "nav", tmp_path / "left", tmp_path / "right")
    assert sub.att_waypoint == 1.5 and sub.att_person_velocity and sub.att_bounds[0] == -0.25
    assert sub.nav_waypoint == 1.5
    cfg = dataclasses.replace(FOLLOW, nav=str(tmp_path / "nav"), left=str(tmp_path / "left"),
                              right=str(tmp_path / "right"), shield=1.5)
    r = evaluate_follow(DistanceSwitch(), follow_params(cfg), episodes=2, seed=0, policies=sub)
    assert r["episodes"] == 2 and np.isfinite(r["collision"])
    with pytest.raises(ValueError, match="read different observations"):
        load_subpolicies(runs / "nav", tmp_path / "left", runs / "right")


@pytest.mark.parametrize("policies, target_obs", [("dwa", "oracle"), ("switch", "visible")])
def test_follow_runs_rule_based_followers_and_line_of_sight(tmp_path, capsys, policies, target_obs):
    out = tmp_path / "f"
    assert main(["follow", "--map", "follow", "--policies", policies, "--target-obs", target_obs, "--episodes", "2",
                 "--max-steps", "40", "--no-gif", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["policies"] == policies and metrics["target_obs"] == target_obs
    assert set(metrics["field"]) >= {"sr", "tvr", "tint", "tint_side", "tinp", "jerk", "max_lost_steps"}
    assert "Follow-Bench SR" in capsys.readouterr().out


def test_a_following_run_can_train_on_the_person_as_seen_and_choose_on_another_suite():
    import pytest

    from alongside.tasks.follow_config import FollowTrainConfig, follow_params

    cfg = FollowTrainConfig(target_obs="visible", eval_map="suite:field-select", map="random:field")
    assert follow_params(cfg).target_obs == "visible"
    assert follow_params(FollowTrainConfig()).target_obs == "oracle"  # the thesis' setting by default
    with pytest.raises(ValueError, match="target_obs.*Fix: use one of oracle, visible"):
        FollowTrainConfig(target_obs="seen")


@pytest.mark.parametrize("eval_map, success", [("suite:field-select", 0.25), ("suite:select", 0.75), (None, 0.75)])
def test_a_meta_agent_is_kept_on_sr_on_the_field_and_on_reached_and_held_elsewhere(monkeypatch, eval_map, success):
    """best.pt's score reads the evaluation's success: Follow-Bench's SR on the field's scenes
    (what the field report validates), the loose reached-and-held anywhere else."""
    import types

    from alongside.tasks import follow as mod
    from alongside.tasks.follow_config import FollowTrainConfig

    ev = {"reached_and_held_loose": 0.75, "collision": 0.1, "time_to_spot_s": 3.0, "return": 1.0,
          "field": {"sr": 0.25}}
    monkeypatch.setattr(mod, "evaluate_follow", lambda *a, **k: ev)
    monkeypatch.setattr(mod, "robot_eval_rooms", lambda *a, **k: [])
    monkeypatch.setattr(mod, "follow_map", lambda cfg: "follow")
    fp = types.SimpleNamespace(v_max=1.0, w_max=1.0)
    env = types.SimpleNamespace(task=types.SimpleNamespace(generator=None, follow=fp))
    got = mod._follow_eval(None, FollowTrainConfig(eval_map=eval_map), env, seed=0)
    assert (got["success"], got["collision"]) == (success, 0.1)


def test_side_widen_is_a_meta_agents_option():
    """side_widen widens a meta-agent's attending spots: refused for a SAC follower or ≤ 0 m, in
    one line naming the field; set, it reaches the generator's parameters."""
    with pytest.raises(ValueError, match="config field 'side_widen'"):
        FollowTrainConfig(method="sac-attending", side_widen=0.8)
    with pytest.raises(ValueError, match="config field 'side_widen'=0.0"):
        FollowTrainConfig(side_widen=0.0)
    assert follow_params(FollowTrainConfig(side_widen=0.8)).generator.side_widen == 0.8


def test_a_meta_agent_in_line_of_sight_reads_the_person_where_the_union_state_has_him():
    """Under target_obs visible the observation is the union state then τ and his last seen
    velocity (670): the network reads the 662 beams as the laser and the rest as extras, and the
    domain mask reads the person's distance and side from the union state. A run made before
    (meta_layout shifted, its saved config without the field) keeps the layout it was trained in."""
    from alongside.tasks.follow import _make_agent, _spaces
    from alongside.training.config import with_legacy

    cfg = FollowTrainConfig(target_obs="visible", attend_within=4.0, nav_beyond=2.0, own_side_within=2.0)
    assert cfg.meta_layout == "union"
    obs_space, act_space = _spaces(cfg)
    agent = _make_agent(cfg, obs_space, act_space, 0)
    assert (agent.layout.laser, agent.layout.extra) == (662, 8)
    obs = np.zeros((3, 670), np.float32)
    obs[:, :662] = 5.0
    obs[0, 662:664] = (10.0, 0.0)  # 10 m ahead: navigation only
    obs[1, 662:664] = (1.0, 1.0)  # 1.4 m, facing +x: the robot is behind his right, so that side only
    obs[2, 662:664] = (3.0, 0.0)  # 3 m: either side or navigation
    obs[:, 665:667] = (0.5, 0.2)  # previous ω and α, which the shifted layout read as the person
    assert agent.admissible(obs).tolist() == [[False, True, False], [False, False, True], [True, True, True]]
    old = FollowTrainConfig(**with_legacy({"target_obs": "visible", "attend_within": 4.0, "nav_beyond": 2.0,
                                           "own_side_within": 2.0}, FollowTrainConfig))
    assert old.meta_layout == "shifted"
    shifted = _make_agent(old, obs_space, act_space, 0)
    assert (shifted.layout.laser, shifted.layout.extra) == (665, 5)
    # the person in line of sight at all times: one layout, recorded as union (old runs too)
    assert FollowTrainConfig(meta_layout="shifted").meta_layout == "union"
    assert FollowTrainConfig(**with_legacy({}, FollowTrainConfig)).meta_layout == "union"
    with pytest.raises(ValueError, match="meta_layout.*Fix: use union"):
        FollowTrainConfig(target_obs="visible", meta_layout="beams")
    # the shipped field sets were trained before: they load as they were trained
    _, meta, fast = load_policy_set("field-fast")
    assert fast.meta_layout == "shifted" and meta.layout.laser == 665
