"""Deploying a policy set of another robot (``fast``): its exports record the robot and the range
each policy was trained for, the core bounds every command to the robot's range and its shield
uses the robot's footprint and accelerations, the simulated robot drives the profile. A file
exported before the metadata named a robot reads as fetch, and fetch's exports are as before."""

import numpy as np
import pytest

from alongside.cli import main
from alongside.deploy.core import CoreParams, DeployShield, FollowerCore, OnnxFollower, TorchFollower
from alongside.deploy.export import export_onnx
from alongside.deploy.onnx_runtime import read_metadata
from alongside.deploy.sim_robot import SimRobot
from alongside.envs.attending import AttendParams, shield_params
from alongside.envs.navigation import SPEEDS
from alongside.integration.following import FollowParams
from alongside.limits import InputError
from alongside.sim import SimParams
from alongside.sim.robots import load_robot
from alongside.sim.world import LaserParams, RobotParams, beam_angles
from alongside.tasks.attend import AttendTrainConfig, train_attend
from alongside.tasks.follow import train_follow
from alongside.tasks.follow_config import FollowTrainConfig, follow_params
from alongside.tasks.mirror import mirror_run
from alongside.tasks.nav import NavTrainConfig, train_nav
from alongside.tasks.policy_sets import load_policy_set, shipped_policy_set, write_policy_set
from alongside.training.policies import load_policy

SMALL = dict(hidden=16, batch_size=16, buffer_size=2_000, checkpoint_every=1e9, threads=1, seed=3, robot="fast")
FAST = [-0.5, 1.8, -2.0, 2.0]  # fast.yaml: v_min, v_max, ±w_max
FETCH = [-0.75, 0.75, -1.2, 1.2]
LASER = LaserParams()
THETA = beam_angles(LASER)


def _bounds(md):
    b = md["bounds"]
    return [b["v_min_mps"], b["v_max_mps"], b["w_min_radps"], b["w_max_radps"]]


@pytest.fixture(scope="module")
def fast_set(tmp_path_factory):
    """A tiny policy set of robot fast (a few steps of each run), trained behind a 1.5 s shield."""
    root = tmp_path_factory.mktemp("fast-set")
    att = AttendTrainConfig(episodes=1, num_envs=2, max_steps=10, learning_starts=20, eval_every=0, side="left", **SMALL)
    train_attend(att, root / "left", progress=False, tensorboard=False)
    mirror_run(root / "left", root / "right")
    nav = NavTrainConfig(speed="D", episodes=1, num_envs=2, max_steps=10, learning_starts=20, eval_every=0, **SMALL)
    train_nav(nav, root / "nav", progress=False, tensorboard=False)
    meta = FollowTrainConfig(episodes=1, num_envs=2, max_steps=10, learning_starts=20, target_update_every=5,
                             nav=str(root / "nav"), left=str(root / "left"), right=str(root / "right"), shield=1.5,
                             **SMALL)
    train_follow(meta, root / "meta", progress=False, tensorboard=False)
    return write_policy_set(root / "set", root / "nav", root / "left", root / "right", root / "meta",
                            {"command": "test"})


@pytest.fixture(scope="module")
def fast_onnx(fast_set, tmp_path_factory):
    out = tmp_path_factory.mktemp("fast-onnx")
    files = {part: out / f"{part}.onnx" for part in ("nav", "left", "right", "meta", "follower")}
    for part, f in files.items():
        export_onnx(fast_set if part == "follower" else fast_set.parent / part, f)
    return files


def test_export_records_the_robot_and_its_bounds(fast_onnx):
    md = {part: read_metadata(f) for part, f in fast_onnx.items()}
    assert {part: m["robot"] for part, m in md.items()} == dict.fromkeys(md, "fast")
    assert _bounds(md["nav"]) == pytest.approx([0.0, 1.8, -2.0, 2.0])  # setting D scaled to the base, forward only
    assert _bounds(md["left"]) == _bounds(md["right"]) == FAST  # attending: the profile's range (v_min −0.75 → −0.5)
    assert _bounds(md["follower"]) == FAST and md["follower"]["shield_s"] == 1.5
    assert md["follower"]["nav_bounds"] == _bounds(md["nav"]) and md["follower"]["att_bounds"] == FAST


def _ready(core, t=0.0):
    core.on_scan(np.full(LASER.n_beams, 6.0), float(THETA[0]), float(THETA[1] - THETA[0]), LASER.range_min,
                 LASER.range_max, t)
    core.on_odom(0.0, 0.0, 0.0, t, 0.0, 0.0)
    core.on_target(3.0, 0.0, 0.0, t)


@pytest.mark.parametrize("backend", ["torch", "onnx"])
def test_core_takes_the_sets_robot(backend, fast_set, fast_onnx):
    be = TorchFollower(fast_set) if backend == "torch" else OnnxFollower(fast_onnx["follower"])
    core = FollowerCore(be, CoreParams(step="fixed"))
    assert (be.robot, core.profile.name) == ("fast", "fast")
    np.testing.assert_array_equal(core.bounds, FAST)
    # the shield the set trained behind, for the fast base (its footprint's reach), with its accelerations
    _, _, cfg = load_policy_set(fast_set)
    assert core.shield.params == shield_params(follow_params(cfg).attend) != shield_params(AttendParams(shield=1.5))
    assert core.shield.params.horizon == 1.5
    assert (core.shield.robot.max_accel_v, core.shield.robot.max_accel_w) == (2.0, 3.14)
    _ready(core)
    c = core.step(0.0)
    assert c.ok and FAST[0] <= c.v <= FAST[1] and FAST[2] <= c.w <= FAST[3]


class Wild:
    """A backend that answers (50, −50) over a wide range: the core must bound it to the robot's."""

    bounds = np.array([-5.0, 5.0, -5.0, 5.0])

    def __init__(self, robot=None):
        if robot is not None:
            self.robot = robot

    def decide(self, union):
        return np.array([50.0, -50.0]), 1


@pytest.mark.parametrize("robot,want", [("fast", (1.8, -2.0)), ("fetch", (0.75, -1.2)), (None, (0.75, -1.2))])
def test_core_bounds_commands_to_the_robots_range(robot, want):
    core = FollowerCore(Wild(robot), CoreParams(step="fixed", shield=False))
    _ready(core)
    c = core.step(0.0)
    assert c.ok and (c.v, c.w) == want


def test_core_refuses_a_range_outside_the_robot():
    wild = Wild("fetch")
    wild.bounds = np.array([1.0, 1.8, -2.0, 2.0])  # forward only, faster than the Fetch
    with pytest.raises(ValueError, match=r"Wild: its range v \[1, 1.8\].*outside robot 'fetch'.*Fix: run a policy set"):
        FollowerCore(wild)


def test_old_file_without_a_robot_reads_as_fetch(fast_onnx, tmp_path):
    import onnx

    model = onnx.load(str(fast_onnx["follower"]))
    keep = [(p.key, p.value) for p in model.metadata_props if p.key != "alongside.robot"]
    del model.metadata_props[:]
    onnx.helper.set_model_props(model, dict(keep))
    onnx.save(model, str(tmp_path / "old.onnx"))
    assert "robot" not in read_metadata(tmp_path / "old.onnx")
    be = OnnxFollower(tmp_path / "old.onnx")
    core = FollowerCore(be)
    assert (be.robot, be.policy.robot, core.profile.name) == ("fetch", "fetch", "fetch")
    np.testing.assert_array_equal(core.bounds, [-0.5, 0.75, -1.2, 1.2])  # its fast range within the Fetch's
    assert core.shield.params == shield_params(AttendParams(shield=1.5)) and core.shield.robot == RobotParams()


def test_fetch_exports_as_before(tmp_path):
    """The shipped (fetch) set's exports: robot fetch, and the ranges the exports had before they
    took them from the run's robot (the thesis' SPEEDS, AttendParams(v_min), the following range)."""
    root = shipped_policy_set()
    _, _, cfg = load_policy_set("shipped")
    md = {part: export_onnx(root / part, tmp_path / f"{part}.onnx") for part in ("nav", "left")}
    md["follower"] = export_onnx("shipped", tmp_path / "f.onnx")
    assert {part: read_metadata(tmp_path / f"{'f' if part == 'follower' else part}.onnx")["robot"]
            for part in md} == dict.fromkeys(md, "fetch")
    _, nav_cfg = load_policy(root / "nav", "nav", "auto")
    s = SPEEDS[nav_cfg.to or nav_cfg.speed]
    assert _bounds(md["nav"]) == [s.v_min, s.v_max, s.w_min, s.w_max]
    _, att_cfg = load_policy(root / "left", "attend", "auto")
    a = AttendParams(v_min=att_cfg.v_min)
    assert _bounds(md["left"]) == [a.v_min, a.v_max, a.w_min, a.w_max]
    assert _bounds(md["follower"]) == FETCH
    assert list(md["nav"]) == ["kind", "source", "inputs", "outputs", "bounds", "robot", "opset"]
    # the fetch shield as before profiles: AttendParams' own circle and RobotParams' accelerations
    shield = DeployShield(cfg.shield)
    assert shield.params == shield_params(AttendParams(shield=cfg.shield)) and shield.robot == RobotParams()


def test_sim_robot_drives_the_profile():
    fast, fetch = SimRobot(truth=False, robot="fast"), SimRobot(truth=False)
    assert fast.task.sim_params.robot == load_robot("fast").robot_params()
    assert fast.task.follow.attend.robot_radius == pytest.approx(load_robot("fast").footprint.circumscribed)
    assert fetch.task.sim_params == SimParams() and fetch.task.follow == FollowParams(interface="continuous")
    for robot in (fast, fetch):
        for _ in range(10):  # 0.2 s at full speed ahead: each base's own acceleration limit
            robot.tick(1.8, 0.0)
    assert fast.task.state.robot.vel[0, 0] == pytest.approx(2.0 * 0.2)
    assert fetch.task.state.robot.vel[0, 0] == pytest.approx(1.0 * 0.2)
    with pytest.raises(InputError, match=r"--robot 'nope'.*Fix: use one of fetch, fast"):
        SimRobot(truth=False, robot="nope")


@pytest.mark.parametrize("argv,want", [([], "fetch"), (["--robot", "fast"], "fast")])
def test_ros2_sim_takes_robot(argv, want, monkeypatch):
    import alongside.deploy.ros2_bridge as bridge

    got = {}

    def run_bridge(params, **kwargs):
        got["robot"] = params.robot
        return 0

    monkeypatch.setattr(bridge, "run_bridge", run_bridge)
    assert main(["ros2", "sim", "--duration", "1", *argv]) == 0
    assert got == {"robot": want}


@pytest.mark.parametrize("argv,want", [([], "fetch"), (["--robot", "fast"], "fast")])
def test_ros_sim_takes_robot(argv, want, monkeypatch):
    import alongside.deploy.ros_bridge as bridge

    got = {}

    def run_bridge(**kwargs):
        got["robot"] = kwargs["robot"]
        return 0

    monkeypatch.setattr(bridge, "run_bridge", run_bridge)
    assert main(["ros", "sim", "--duration", "1", *argv]) == 0
    assert got == {"robot": want}
