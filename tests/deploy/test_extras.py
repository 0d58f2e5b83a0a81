"""Deploying a set of robust sub-policies (attending runs that read a waypoint toward their spot
and the person's velocity, a navigation run that reads a waypoint toward him): the core computes
those along straight lines, and the torch and ONNX followers command what the simulator's task
executes with ``FollowParams(carrot="straight")`` and no shield (``deployed_params``)."""

import math

import numpy as np
import pytest

from alongside.deploy.core import DeployExtras, FollowerCore, CoreParams, OnnxFollower, TorchFollower, deployed_params
from alongside.deploy.export import export_onnx
from alongside.deploy.onnx_runtime import read_metadata
from alongside.tasks.attend import AttendTrainConfig
from alongside.tasks.follow_config import FollowTrainConfig
from alongside.tasks.nav import NavTrainConfig
from alongside.tasks.follow_config import follow_params
from alongside.tasks.policy_sets import load_policy_set, write_policy_set
from alongside.tasks.follow import train_follow
from alongside.tasks.mirror import mirror_run
from alongside.tasks.attend import train_attend
from alongside.tasks.nav import train_nav
from alongside.integration.following import FollowingTask
from alongside.sim.world import LaserParams, beam_angles
from tests.deploy.rollouts import record_steps

SMALL = dict(hidden=16, batch_size=16, buffer_size=2_000, checkpoint_every=1e9, threads=1, seed=3)
LASER = LaserParams()
THETA = beam_angles(LASER)


@pytest.fixture(scope="module")
def robust_set(tmp_path_factory):
    root = tmp_path_factory.mktemp("robust-set")
    att = AttendTrainConfig(episodes=2, num_envs=2, max_steps=15, learning_starts=20, eval_every=0, side="left",
                            obs_waypoint=1.5, obs_person_velocity=True, v_min=-0.25, **SMALL)
    train_attend(att, root / "left", progress=False, tensorboard=False)
    mirror_run(root / "left", root / "right")
    nav = NavTrainConfig(speed="D", episodes=2, num_envs=2, max_steps=15, learning_starts=20, eval_every=0,
                         obs_waypoint=1.5, **SMALL)
    train_nav(nav, root / "nav", progress=False, tensorboard=False)
    meta = FollowTrainConfig(episodes=2, num_envs=2, max_steps=20, learning_starts=20, target_update_every=5,
                             nav=str(root / "nav"), left=str(root / "left"), right=str(root / "right"), shield=1.5,
                             attend_within=4.0, nav_beyond=2.0, own_side_within=2.0, **SMALL)
    train_follow(meta, root / "meta", progress=False, tensorboard=False)
    return write_policy_set(root / "set", root / "nav", root / "left", root / "right", root / "meta",
                            {"command": "test"})


def _rollout(policy_set, steps=120):
    """Every 3rd step of two episodes of the set on `follow` as deployment runs it."""
    sub, meta, cfg = load_policy_set(policy_set)
    params = deployed_params(follow_params(cfg))
    assert params.carrot == "straight" and params.attend.shield is None
    task = FollowingTask(num_worlds=2, map="follow", params=params, policies=sub)
    task.seed([5, 6])
    task.reset(np.arange(2))
    spec = DeployExtras.of(sub)
    return record_steps(task, meta, lambda: (task.scan.copy(), task.state.robot.pose.copy(), task.person_pose.copy(),
                                             task.prev_cmd.copy(), task.union_state(),
                                             spec.pack(task.subpolicy_extras())),
                        ("scan", "robot", "person", "prev", "union", "extras", "cmd"), steps, 3)


def test_straight_extras_match_the_simulators(robust_set):
    sub, _, _ = load_policy_set(robust_set)
    spec = DeployExtras.of(sub)
    assert spec.slices == {"nav": (0, 2), "left": (2, 6), "right": (6, 10)} and spec.width == 10
    rec = _rollout(robust_set, steps=30)
    got = spec.pack(spec.compute(rec["union"], np.zeros((len(rec["union"]), 2))))  # he stands: velocity 0
    np.testing.assert_allclose(got, rec["extras"], atol=1e-5)
    # the spots are 1 m beside him: with him 2 m ahead facing the robot's way, the left spot is (2, 1),
    # its waypoint 1.5 m along the line to it, and navigation's 1.5 m along the line to him
    union = np.zeros((2, 667), np.float32)
    union[0, 662:664] = (2.0, 0.0)
    union[1, 662:664] = (0.0, 1.0)  # 1 m to the robot's left, facing away from it (α = π/2)
    union[1, 666] = math.pi / 2
    e = spec.compute(union, np.array([[0.3, -0.1], [0.0, 0.0]]))
    k = 1.5 / math.sqrt(5.0)
    np.testing.assert_allclose(e["left"][0], [2 * k, k, 0.3, -0.1], atol=1e-6)
    np.testing.assert_allclose(e["right"][0, :2], [2 * k, -k], atol=1e-6)
    np.testing.assert_allclose(e["nav"], [[1.5, 0.0], [0.0, 1.0]], atol=1e-6)  # nearer than 1.5 m: him
    np.testing.assert_allclose(e["left"][1, :2], [-1.0, 1.0], atol=1e-6)  # his left is the robot's −x; nearer: the spot


@pytest.mark.parametrize("backend", ["torch", "onnx"])
def test_deployed_robust_set_commands_what_the_simulator_executed(robust_set, backend, tmp_path):
    rec = _rollout(robust_set)
    if backend == "onnx":
        md = export_onnx(robust_set, tmp_path / "f.onnx")
        assert [e["name"] for e in md["inputs"]["extras"]] == ["nav", "left", "right"]
        assert read_metadata(tmp_path / "f.onnx")["extras"]["att_waypoint_m"] == 1.5
        be = OnnxFollower(tmp_path / "f.onnx")
    else:
        be = TorchFollower(robust_set)
    assert be.extras is not None
    assert be.shield == 1.5  # it trained behind the shield: the core runs one, off here to compare a decision
    core = FollowerCore(be, CoreParams(step="fixed", shield=False))
    inc = float(THETA[1] - THETA[0])
    for i in range(len(rec["cmd"])):
        t = 0.1 * i
        core.on_scan(rec["scan"][i], float(THETA[0]), inc, LASER.range_min, LASER.range_max, t)
        core.on_odom(*rec["robot"][i], t)
        core.on_target(*rec["person"][i], t)
        core.prev_cmd = rec["prev"][i].copy()
        c = core.step(t)
        assert c.ok
        np.testing.assert_allclose([c.v, c.w], rec["cmd"][i], atol=1e-5)


def test_onnx_follower_needs_its_extras(robust_set, tmp_path):
    export_onnx(robust_set, tmp_path / "f.onnx")
    with pytest.raises(ValueError, match="extras= is missing"):
        OnnxFollower(tmp_path / "f.onnx").decide(np.zeros((1, 667), np.float32))


def test_person_velocity_is_tracked_in_the_robot_frame():
    core = FollowerCore(TorchFollower("shipped"))
    core.on_odom(0.0, 0.0, math.pi / 2, 0.0)  # the robot faces +y
    assert core.person_velocity().tolist() == [0.0, 0.0]  # no target yet
    for k in range(6):  # he walks +x at 0.5 m/s, poses at 20 Hz
        core.on_target(2.0 + 0.5 * 0.05 * k, 1.0, 0.0, 0.05 * k)
    np.testing.assert_allclose(core.person_velocity(), [0.0, -0.5], atol=1e-9)  # +x is the robot's right
    core.on_target(math.nan, 0.0, 0.0, 0.3)  # a bad pose forgets the track
    core.on_target(3.0, 1.0, 0.0, 0.35)
    assert core.person_velocity().tolist() == [0.0, 0.0]


class Ahead:
    """Full speed ahead, from a set that trained behind a 1.5 s shield."""

    bounds = np.array([-0.75, 0.75, -1.2, 1.2])
    shield = 1.5

    def decide(self, union):
        return np.array([0.75, 0.0]), 1


@pytest.mark.parametrize("shield", [True, False])
def test_deployed_shield_stops_short_of_a_wall(shield):
    core = FollowerCore(Ahead(), CoreParams(step="fixed", shield=shield))
    ranges = np.minimum(0.8 / np.maximum(np.cos(THETA), 1e-9), LASER.range_max)  # a wall 0.8 m ahead
    ranges[np.cos(THETA) <= 0] = LASER.range_max
    core.on_scan(ranges, float(THETA[0]), float(THETA[1] - THETA[0]), LASER.range_min, LASER.range_max, 0.0)
    core.on_odom(0.0, 0.0, 0.0, 0.0, v=0.5, w=0.0)
    core.on_target(3.0, 3.0, 0.0, 0.0)
    c = core.step(0.0)
    assert c.ok
    if shield:  # 0.5 m/s now, 0.8 m to the wall: full speed for 1.5 s would hit it
        assert c.v < 0.5 and core.shield is not None
    else:
        assert c.v == 0.75 and core.shield is None


def test_deployment_runs_a_set_whose_shield_has_options_without_it():
    """The shipped fast field set's shield has its options (a growing margin round the person);
    deployment drops them with the simulator's shield instead of refusing the set."""
    cfg = load_policy_set("field-fast")[2]
    assert follow_params(cfg).attend.shield_spread == 0.5
    attend = deployed_params(follow_params(cfg)).attend
    assert (attend.shield, attend.shield_person, attend.shield_spread) == (None, None, None)
