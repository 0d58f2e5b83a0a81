"""The deployed shield runs a set's shield options as the simulator's does: the memory forgets
what the current scan sees past (``shield_clear``), and the person's margin grows along the
roll-out (``shield_spread``); an exported follower records them and the ONNX backend reads them."""

import json

import numpy as np
import onnx
import pytest

from alongside.deploy.core import FollowerCore, CoreParams, OnnxFollower, TorchFollower
from alongside.deploy.export import export_onnx
from alongside.deploy.shield import DeployShield, shield_options
from alongside.envs.attending import AttendParams, shield_params
from alongside.sim.robots import load_robot
from alongside.tasks.follow_config import follow_params
from alongside.tasks.policy_sets import load_policy_set
from alongside.sim.world import LaserParams, beam_angles

LASER = LaserParams()
THETA = beam_angles(LASER)
FAST = load_robot("fast")
BOUNDS = np.array([-0.5, 1.8, -2.0, 2.0])
OPEN = np.full(LASER.n_beams, LASER.range_max)


def _wall(at: float) -> np.ndarray:
    """A wall ``at`` m ahead of the laser, across its whole forward view."""
    r = np.minimum(at / np.maximum(np.cos(THETA), 1e-9), LASER.range_max)
    r[np.cos(THETA) <= 0] = LASER.range_max
    return r


def test_a_sets_options_reach_the_deployed_shield():
    # the shipped fast field set's options, as deployment would take them from a set
    attend = follow_params(load_policy_set("field-fast")[2]).attend
    options = shield_options(attend)
    assert options == {"clear_m": 0.3, "person_spread": 0.5}  # its manifest's follow_options
    shield = DeployShield(attend.shield, LASER, FAST, options)
    assert (shield.params.clear, shield.params.person_spread, shield.params.person_horizon) == (0.3, 0.5, None)
    assert shield.params == shield_params(attend)  # the simulator's shield of the set, margins and footprint included
    assert shield_options(follow_params(load_policy_set("field-fetch")[2]).attend) == {"clear_m": 0.3}
    backend = TorchFollower("field-fast")  # and through the torch backend into the core
    assert backend.shield_options == options
    assert FollowerCore(backend).shield.params == shield.params


def test_a_walking_persons_margin_grows_in_the_deployed_shield():
    # he is 3 m ahead and 1.1 m to the left, walking past at 1 m/s; the robot drives at 1 m/s: on
    # the straight line he is predicted on they pass clear, a margin growing by half his way does not
    cmd, vel, pose = np.array([1.0, 0.0]), np.array([1.0, 0.0]), np.zeros(3)
    person, walking = np.array([3.0, 1.1]), np.array([-1.0, 0.0])
    fixed = DeployShield(2.0, LASER, FAST)
    np.testing.assert_array_equal(fixed(cmd, vel, OPEN, pose, person, walking, BOUNDS), cmd)
    out = DeployShield(2.0, LASER, FAST, {"person_spread": 0.5})(cmd, vel, OPEN, pose, person, walking, BOUNDS)
    assert out[0] < 1.0 or out[1] < -0.5  # slower, or turned away from him
    standing = DeployShield(2.0, LASER, FAST, {"person_spread": 0.5})
    np.testing.assert_array_equal(standing(cmd, vel, OPEN, pose, person, np.zeros(2), BOUNDS), cmd)


@pytest.mark.parametrize("clear", [None, 0.3])
def test_the_deployed_memory_forgets_what_the_scan_sees_past(clear):
    # a wall 1.5 m ahead in the first scan, gone from the second (a crowd that walked on): with
    # shield_clear the memory forgets it and the robot may go on, without it it keeps away
    options = None if clear is None else {"clear_m": clear}
    shield = DeployShield(1.5, LASER, FAST, options)
    cmd, vel, pose, person = np.array([1.5, 0.0]), np.array([1.5, 0.0]), np.zeros(3), np.array([6.0, 3.0])
    first = shield(cmd, vel, _wall(1.5), pose, person, np.zeros(2), BOUNDS)
    assert first[0] < 1.5  # the wall itself: slowed either way
    second = shield(cmd, vel, OPEN, pose, person, np.zeros(2), BOUNDS)
    if clear is None:
        assert second[0] < 1.5
    else:
        np.testing.assert_array_equal(second, cmd)


def test_unknown_shield_options_are_refused():
    with pytest.raises(ValueError, match=r"shield options \['spread'\]: unknown.*Fix: give a dict of clear_m"):
        DeployShield(1.5, LASER, FAST, {"spread": 0.5})
    with pytest.raises(ValueError, match="shield_spread"):  # the value checked as AttendParams checks it
        DeployShield(1.5, LASER, FAST, {"person_spread": 2.0})
    assert shield_options(AttendParams()) == {}


def _set_metadata(src, dst, key, value):
    model = onnx.load(str(src))
    for prop in model.metadata_props:
        if prop.key == key:
            prop.value = json.dumps(value)
    onnx.save(model, str(dst))


def test_an_exported_follower_records_its_shield_options_and_the_onnx_backend_runs_them(tmp_path):
    path = tmp_path / "follower.onnx"
    md = export_onnx("shipped", path)
    assert md["shield_options"] == TorchFollower("shipped").shield_options == {}  # the thesis' room: none
    assert OnnxFollower(path).shield_options == {}
    _set_metadata(path, tmp_path / "spread.onnx", "alongside.shield_options", {"person_spread": 0.5})
    core = FollowerCore(OnnxFollower(tmp_path / "spread.onnx"), CoreParams())
    assert core.shield.params.person_spread == 0.5
    _set_metadata(path, tmp_path / "bad.onnx", "alongside.shield_options", {"grow": 1})
    with pytest.raises(ValueError, match=r"bad.onnx: metadata field 'alongside.shield_options'.*unknown"):
        OnnxFollower(tmp_path / "bad.onnx")
