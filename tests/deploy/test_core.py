"""The transport-agnostic follower core: fed the simulator's laser and poses it commands what
the simulator's FollowingTask + ActionGenerator executed; scans of other layouts are resampled
(known values), narrower ones refused; stale or invalid inputs stop the robot; no command is
ever NaN or out of range."""

import math

import numpy as np
import pytest

from alongside.deploy.core import CoreParams, FollowerCore, LaserMount, LaserResampler, OnnxFollower, TorchFollower
from alongside.deploy.ros_bridge import quaternion
from alongside.deploy.ros_node import yaw_of
from alongside.deploy.export import export_onnx
from alongside.sim.world import LaserParams, beam_angles

LASER = LaserParams()
THETA = beam_angles(LASER)
FOV_MIN = float(THETA[0])
INC = float(THETA[1] - THETA[0])
BOUNDS = np.array([-0.75, 0.75, -1.2, 1.2])


class Fixed:
    """A backend that answers the same (possibly wild) command: the core must still send a safe one."""

    bounds = BOUNDS

    def __init__(self, cmd):
        self.cmd = np.asarray(cmd, np.float64)

    def decide(self, union):
        return self.cmd, 1


def feed(core, rec, i, t):
    core.on_scan(rec["scan"][i], FOV_MIN, INC, LASER.range_min, LASER.range_max, t)
    core.on_odom(*rec["robot"][i], t)
    core.on_target(*rec["person"][i], t)
    core.prev_cmd = rec["prev"][i].copy()


@pytest.mark.parametrize("backend", ["torch", "onnx"])
def test_core_commands_what_the_simulator_executed(backend, recorded, tmp_path):
    if backend == "onnx":
        export_onnx("shipped", tmp_path / "f.onnx")
        be = OnnxFollower(tmp_path / "f.onnx")
    else:
        be = TorchFollower("shipped")
    core = FollowerCore(be, CoreParams(step="fixed", shield=False))  # a decision per call, as the recorded steps
    for i in range(len(recorded["cmd"])):
        feed(core, recorded, i, t=0.1 * i)
        np.testing.assert_allclose(core.union()[0], recorded["union"][i], atol=1e-5)
        c = core.step(0.1 * i)
        assert c.ok and c.choice == recorded["choice"][i]
        np.testing.assert_allclose([c.v, c.w], recorded["cmd"][i], atol=1e-5)


# ---- resampling -------------------------------------------------------------------------------
def ring(angles):
    """A known scene: range 2 + sin(angle) m."""
    return 2.0 + np.sin(angles)


def test_same_layout_is_the_identity():
    r = np.random.default_rng(0).uniform(0.1, 20.0, LASER.n_beams)
    got, bad = LaserResampler(FOV_MIN, INC, LASER.n_beams)(r, LASER.range_min, LASER.range_max)
    np.testing.assert_array_equal(got, r.astype(np.float32))
    assert bad == 0.0


@pytest.mark.parametrize("angle_min, n", [(-math.pi, 360), (0.0, 360), (-math.pi, 1440), (math.radians(-135), 811)])
def test_other_layouts_resample_to_the_policy_beams(angle_min, n):
    inc = (2 * math.pi / n) if n in (360, 1440) else math.radians(270) / (n - 1)
    a = angle_min + inc * np.arange(n)
    got, _ = LaserResampler(angle_min, inc, n)(ring(a), 0.05, 30.0)
    # each policy beam reads a range of the scene within one input increment of its angle
    assert np.max(np.abs(got - ring(THETA))) <= inc * 1.01


def test_clockwise_scan():
    n, inc = 500, -math.radians(240) / 499
    a = math.radians(120) + inc * np.arange(n)
    got, _ = LaserResampler(math.radians(120), inc, n)(ring(a), 0.05, 30.0)
    assert np.max(np.abs(got - ring(THETA))) <= abs(inc) * 1.01


def test_finer_laser_keeps_a_thin_obstacle():
    n = 3 * LASER.n_beams
    inc = LASER.fov / (n - 1)
    r = np.full(n, 10.0)
    r[n // 2 + 1] = 0.8  # one fine beam sees a pole
    got, _ = LaserResampler(-LASER.fov / 2, inc, n)(r, 0.05, 30.0)
    assert got.min() == pytest.approx(0.8)


def test_narrower_field_is_refused():
    n = 541
    with pytest.raises(ValueError, match=r"narrower than the policy's .*Fix: use a laser with a ≥ 220° field"):
        LaserResampler(math.radians(-90), math.radians(180) / (n - 1), n)


@pytest.mark.parametrize("mount", [LaserMount(x=0.235), LaserMount(x=0.1, y=-0.05, yaw=0.2)])
def test_off_centre_laser_is_read_from_the_centre(mount):
    """A round wall of 3 m radius about the base centre, seen by a laser mounted off the centre:
    re-read from the centre, every policy beam reads 3 m."""
    n = 1081
    a = math.radians(-135) + math.radians(270) / (n - 1) * np.arange(n)
    u = np.stack([np.cos(a + mount.yaw), np.sin(a + mount.yaw)], -1)
    o = np.array([mount.x, mount.y])
    ou = u @ o
    r = -ou + np.sqrt(ou**2 - o @ o + 9.0)  # |o + r u| = 3
    got, _ = LaserResampler(math.radians(-135), math.radians(270) / (n - 1), n, mount=mount)(r, 0.05, 30.0)
    np.testing.assert_allclose(got, 3.0, atol=1e-5)
    centred, _ = LaserResampler(math.radians(-135), math.radians(270) / (n - 1), n)(r, 0.05, 30.0)
    assert np.abs(centred - 3.0).max() > 0.1  # not correcting would be wrong by the offset


def test_yaw_and_quaternion_round_trip():
    class Q:
        def __init__(self, x, y, z, w):
            self.x, self.y, self.z, self.w = x, y, z, w

    for yaw in (-3.0, -1.0, 0.0, 0.5, 3.1):
        assert yaw_of(Q(*quaternion(yaw))) == pytest.approx(yaw)


def test_invalid_readings():
    r = np.full(LASER.n_beams, 3.0)
    r[:5], r[5:10], r[10:15], r[15:20] = np.nan, np.inf, -np.inf, 0.0
    got, bad = LaserResampler(FOV_MIN, INC, LASER.n_beams)(r, 0.05, 20.0)
    assert (got[:10] == LASER.range_max).all() and (got[10:15] == LASER.range_min).all()
    assert (got[15:20] == LASER.range_max).all() and bad == pytest.approx(10 / LASER.n_beams)


# ---- stopping -------------------------------------------------------------------------------
def ready(core, t=0.0):
    core.on_scan(np.full(LASER.n_beams, 5.0), FOV_MIN, INC, 0.05, 25.0, t)
    core.on_odom(0.0, 0.0, 0.0, t)
    core.on_target(3.0, 1.0, 0.0, t)


def test_stale_and_invalid_inputs_stop_the_robot():
    core = FollowerCore(Fixed([0.5, 0.3]))
    c = core.step(0.0)
    assert not c.ok and (c.v, c.w) == (0.0, 0.0) and c.reason == "no scan yet"
    ready(core)
    c = core.step(0.4)
    assert c.ok and (c.v, c.w) == (0.5, 0.3)
    np.testing.assert_array_equal(core.prev_cmd, [0.5, 0.3])
    c = core.step(0.51)
    assert not c.ok and c.v == c.w == 0.0 and c.reason.startswith("no scan for 0.51 s")
    np.testing.assert_array_equal(core.prev_cmd, [0.0, 0.0])  # the next union state sees the stop
    ready(core, 1.0)
    core.on_odom(float("nan"), 0.0, 0.0, 1.0)
    assert core.step(1.0).reason == "odometry pose is not finite (NaN/inf)"
    ready(core, 2.0)
    core.on_target(1.0, float("inf"), 0.0, 2.0)
    assert core.step(2.0).reason == "target pose is not finite (NaN/inf)"
    ready(core, 3.0)
    core.on_scan(np.full(LASER.n_beams, np.nan), FOV_MIN, INC, 0.05, 25.0, 3.0)
    assert "invalid beams" in core.step(3.0).reason
    ready(core, 4.0)
    assert "in the future" in core.step(2.0).reason
    ready(core, 5.0)
    assert core.step(5.0).ok


def test_target_in_the_robot_frame():
    core = FollowerCore(Fixed([0.0, 0.0]))
    ready(core)
    core.on_odom(1.0, 2.0, math.pi / 2, 0.0)
    core.on_target(2.0, 0.5, 0.1, 0.0, robot_frame=True)  # 2 m ahead, 0.5 m left of a robot facing +y
    u = core.union()[0]
    np.testing.assert_allclose(u[662:664], [2.0, 0.5], atol=1e-6)
    assert u[666] == pytest.approx(0.1, abs=1e-6)


@pytest.mark.parametrize("cmd", [[np.nan, 0.0], [0.0, np.inf], [50.0, -50.0], [-3.0, 2.0]])
def test_never_nan_or_out_of_range(cmd):
    core = FollowerCore(Fixed(cmd))
    rng = np.random.default_rng(7)
    for k in range(50):
        t = 0.1 * k
        if rng.random() < 0.8:
            core.on_scan(rng.uniform(0.0, 30.0, LASER.n_beams), FOV_MIN, INC, 0.05, 25.0, t)
        core.on_odom(*rng.normal(0, 5, 3), t)
        core.on_target(*rng.normal(0, 5, 3), t)
        c = core.step(t + rng.uniform(0, 0.7))
        assert math.isfinite(c.v) and math.isfinite(c.w)
        assert BOUNDS[0] <= c.v <= BOUNDS[1] and BOUNDS[2] <= c.w <= BOUNDS[3]


def test_core_params_refuse_bad_values():
    with pytest.raises(ValueError, match=r"CoreParams.scan_timeout=0: must be a time > 0 s"):
        CoreParams(scan_timeout=0)
    with pytest.raises(ValueError, match=r"CoreParams.step='odometry': unknown"):
        CoreParams(step="odometry")


class Counting(Fixed):
    def __init__(self):
        super().__init__([0.5, 0.0])
        self.calls = 0

    def decide(self, union):
        self.calls += 1
        return self.cmd, 1


def test_stc_holds_a_command_until_the_base_matches_it():
    """As the stc step of training: at least 0.1 s, then until odometry is within 0.3 of the
    command on v and ω; at most 1 s."""
    be = Counting()
    core = FollowerCore(be)
    ready(core)
    assert core.step(0.0).ok and be.calls == 1
    core.on_odom(0.0, 0.0, 0.0, 0.05, v=0.45, w=0.0)  # matched, but too soon
    core.step(0.05)
    assert be.calls == 1
    core.on_odom(0.0, 0.0, 0.0, 0.12, v=0.1, w=0.0)  # old enough, not matched
    core.step(0.12)
    assert be.calls == 1
    core.on_odom(0.0, 0.0, 0.0, 0.2, v=0.25, w=0.1)  # |0.5 − 0.25| < 0.3 and |0 − 0.1| < 0.3
    core.step(0.2)
    assert be.calls == 2
    for k in range(1, 10):  # a blocked base (v stays 0): decide again after max_duration
        t = 0.2 + 0.1 * k
        ready(core, t)
        core.step(t)
    assert be.calls == 2
    ready(core, 1.2)
    core.step(1.2)
    assert be.calls == 3


def test_refused_inputs_stop_until_a_good_one():
    core = FollowerCore(Fixed([0.2, 0.0]))
    ready(core)
    with pytest.raises(ValueError, match="narrower"):
        core.on_scan(np.full(100, 2.0), -0.5, 0.01, 0.05, 25.0, 0.1)
    assert "narrower" in core.step(0.1).reason
    core.refuse("target", "target pose in frame 'map'", 0.2)
    ready(core, 0.3)
    assert core.step(0.3).ok
    with pytest.raises(ValueError, match="input 'laser' is unknown"):
        core.refuse("laser", "x", 0.0)
