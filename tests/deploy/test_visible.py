"""Deploying a set trained with the person in line of sight only (``target_obs`` visible: the
shipped field sets): the torch and ONNX backends command what the simulator executed, from its
union state (the person as believed), its waypoints and its sighting (τ, his last seen
velocity); the core believes him where it last saw him, moved on, while the tracker is silent."""

import math

import numpy as np
import pytest

from alongside.deploy.core import CoreParams, FollowerCore, OnnxFollower, TorchFollower, deployed_params
from alongside.deploy.export import export_onnx
from alongside.deploy.extras import DeployExtras
from alongside.deploy.onnx_runtime import read_metadata
from alongside.integration.following import FollowingTask
from alongside.reproduce.field_eval import field_scenes
from alongside.sim.world import LaserParams, beam_angles
from alongside.tasks.follow_config import follow_params
from alongside.tasks.policy_sets import load_policy_set
from alongside.tasks.robot import robot_sim_params
from tests.deploy.rollouts import record_steps

LASER = LaserParams()
THETA = beam_angles(LASER)


@pytest.fixture(scope="module")
def recorded_field():
    """Every 2nd step of two validation doorway episodes of the shipped fast field set, as
    deployment decides (straight waypoints, no shield, no planner round the walls)."""
    sub, meta, cfg = load_policy_set("field-fast")
    scenes = field_scenes("fast", "doorway", 2)
    params = deployed_params(follow_params(cfg))
    assert params.target_obs == "visible" and params.hidden_nav is None and params.attend.shield is None
    task = FollowingTask(num_worlds=2, map=scenes, params=params, policies=sub, sim_params=robot_sim_params("fast"))
    task.seed([11, 12])
    task.reset(np.arange(2))
    spec = DeployExtras.of(sub, params.generator.side_widen)
    out = record_steps(task, meta, lambda: (task.union_state(), spec.pack(task.subpolicy_extras()),
                                            task.sighting.extra(task.time, task.state.robot.pose).astype(np.float32)),
                       ("union", "extras", "sighting", "cmd"), 160, 2)
    assert (out["sighting"][:, 0] > 0).mean() > 0.05  # he was hidden for part of it: τ > 0
    return out


def _unpack(spec: DeployExtras, packed: np.ndarray) -> dict[str, np.ndarray]:
    return {k: packed[:, a:b] for k, (a, b) in spec.slices.items()}


@pytest.mark.parametrize("backend", ["torch", "onnx"])
def test_a_deployed_field_set_commands_what_the_simulator_executed(recorded_field, backend, tmp_path):
    if backend == "onnx":
        md = export_onnx("field-fast", tmp_path / "f.onnx")
        assert [e["name"] for e in md["inputs"]["sighting"]] == ["tau", "last_seen_velocity"]
        saved = read_metadata(tmp_path / "f.onnx")
        assert saved["target_obs"] == "visible" and saved["predict_horizon_s"] == 8.0
        assert saved["extras"]["side_widen_m"] == 0.8
        be = OnnxFollower(tmp_path / "f.onnx")
    else:
        be = TorchFollower("field-fast")
    assert be.target_obs == "visible" and be.predict_horizon == 8.0
    for i in range(len(recorded_field["cmd"])):
        extras = {**_unpack(be.extras, recorded_field["extras"][i:i + 1]), "sighting": recorded_field["sighting"][i:i + 1]}
        cmd, _ = be.decide(recorded_field["union"][i:i + 1], extras)
        np.testing.assert_allclose(cmd, recorded_field["cmd"][i], atol=1e-4)
    with pytest.raises(ValueError, match=r"extras\['sighting'\] is missing"):
        be.decide(recorded_field["union"][:1], _unpack(be.extras, recorded_field["extras"][:1]))


def test_the_core_believes_him_where_it_last_saw_him_moved_on():
    core = FollowerCore(TorchFollower("field-fast"), CoreParams(step="fixed", shield=False))
    assert core.sighting is not None and core.sighting.horizon == 8.0
    inc = float(THETA[1] - THETA[0])
    open_scan = np.full(LASER.n_beams, LASER.range_max)
    for k in range(6):  # he walks +y at 1 m/s 3 m ahead, poses at 10 Hz, seen
        t = 0.1 * k
        core.on_scan(open_scan, float(THETA[0]), inc, LASER.range_min, LASER.range_max, t)
        core.on_odom(0.0, 0.0, 0.0, t, 0.0, 0.0)
        core.on_target(3.0, 0.1 * k, math.pi / 2, t)
    assert core.step(0.5).ok
    for k in range(6, 40):  # then hidden: no pose for 3.4 s, longer than target_timeout
        t = 0.1 * k
        core.on_scan(open_scan, float(THETA[0]), inc, LASER.range_min, LASER.range_max, t)
        core.on_odom(0.0, 0.0, 0.0, t, 0.0, 0.0)
    c = core.step(3.9)
    assert c.ok, c.reason  # it goes on from its belief
    union = core.union(3.9)
    n = LASER.n_beams
    np.testing.assert_allclose(union[0, n:n + 2], [3.0, 0.5 + 3.4], atol=1e-5)  # 3.4 s on at 1 m/s
    assert union[0, n + 4] == pytest.approx(math.pi / 2)  # α: his heading when last seen
    np.testing.assert_allclose(core.sighting.extra(3.9, 0.0), [[3.4, 0.0, 1.0]], atol=1e-5)
    np.testing.assert_allclose(core.person_velocity(), [0.0, 1.0], atol=1e-6)
    assert core.union(20.0)[0, n + 1] == pytest.approx(0.5 + 8.0)  # the belief stops predict_horizon on


def test_a_set_that_knows_the_person_still_stops_when_the_tracker_is_silent():
    core = FollowerCore(TorchFollower("shipped"), CoreParams(step="fixed", shield=False))
    assert core.sighting is None
    inc = float(THETA[1] - THETA[0])
    core.on_scan(np.full(LASER.n_beams, 4.0), float(THETA[0]), inc, LASER.range_min, LASER.range_max, 2.0)
    core.on_odom(0.0, 0.0, 0.0, 2.0, 0.0, 0.0)
    core.on_target(3.0, 0.0, 0.0, 0.0)
    c = core.step(2.0)
    assert not c.ok and "no target pose for 2.00 s" in c.reason
