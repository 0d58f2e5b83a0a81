"""Realism models (docs/simulator.md, "Realism models"): with every model off the simulator is
the one before them, bit for bit; each model's statistics match its parameters; profiles and
profile files are checked like map files."""

import dataclasses

import numpy as np
import pytest

from alongside import sim
from alongside.envs.navigation import NavigationTask
from alongside.integration.following import FollowingTask, FollowParams
from alongside.sim.maps import MapError
from alongside.sim.realism import PROFILES, apply_realism, realism_fields, realism_sim_params
from tests.sim.helpers import world

OPEN = np.zeros((0, 4))  # no walls
# fast tracking: the velocity reaches the command in one tick, so distances read delays exactly
FAST = sim.SimParams(robot=sim.RobotParams(max_accel_v=1e6, max_accel_w=1e6))
FIXED = sim.StepSpec(procedure="fixed", fixed_duration=0.2)


def _real(params: sim.SimParams = FAST, **kw) -> sim.SimParams:
    return dataclasses.replace(params, realism=sim.RealismParams(**kw))


def _one_action(params: sim.SimParams, step: sim.StepSpec = FIXED, batch: int = 2000, v: float = 0.5, seed: int = 0):
    """Every world, at rest, commands (v, 0) for one action; returns (distance, duration, state)."""
    state = world(segments=OPEN, pose=(0.0, 0.0, 0.0), batch=batch, seed=seed)
    state.robot.cmd[:] = (v, 0.0)
    b = state.batch
    duration, _ = sim.advance(state, params, step, np.zeros((b, 2)), np.full(b, -1.0))
    return state.robot.pose[:, 0].copy(), duration, state


# ---- ideal: the simulator as it was ------------------------------------------------------------
def _rollouts() -> dict[str, float]:
    """Sums over observations, rewards and step times of seeded random rollouts (the three step
    procedures on nav-train; APF pedestrians on follow-crowd)."""
    out = {}
    for step in ("stc", "odometry", "fixed"):
        t = NavigationTask(num_worlds=4, map="nav-train", speed="C", step=step)
        t.seed([1, 2, 3, 4])
        t.reset(np.arange(4))
        rng, tot = np.random.default_rng(0), 0.0
        for _ in range(60):
            obs, r, term, trunc, info = t.step(rng.uniform(-1, 1, (4, 2)))
            tot += float(np.sum(obs)) + float(np.sum(r)) + float(np.sum(info["step_time"]))
            if (term | trunc).any():
                t.reset(np.nonzero(term | trunc)[0])
        out[step] = tot
    t = FollowingTask(num_worlds=3, map="follow-crowd", params=FollowParams(interface="continuous"))
    t.seed([5, 6, 7])
    t.reset(np.arange(3))
    rng, tot = np.random.default_rng(1), 0.0
    for _ in range(80):
        obs, r, term, trunc, info = t.step(rng.uniform(-1, 1, (3, 2)))
        tot += float(np.sum(obs)) + float(np.sum(r))
        if (term | trunc).any():
            t.reset(np.nonzero(term | trunc)[0])
    out["follow-crowd"] = tot
    return out


def test_ideal_is_the_simulator_before_the_realism_models():
    # recorded at revision c77afb7, the last one without the realism models
    before = {"stc": 5558.14539154744, "odometry": 5568.324365699052, "fixed": 5222.910136877068,
              "follow-crowd": 1127546.7542442372}
    got = _rollouts()
    for k, v in before.items():
        assert got[k] == pytest.approx(v, rel=1e-12, abs=0), k
    assert realism_sim_params("ideal") == sim.SimParams() and sim.SimParams().realism.ideal


# ---- each model's statistics -------------------------------------------------------------------
def test_latency_delays_each_command_by_its_drawn_time():
    dist, duration, state = _one_action(_real(latency=0.04, latency_std=0.01))
    delay = duration - dist / 0.5  # the robot stands until the command arrives, then drives at 0.5 m/s
    assert delay.mean() == pytest.approx(0.04, abs=0.002)
    # normal(0.04, 0.01) rounded to 0.02 s ticks: std² ≈ 0.01² + 0.02²/12
    assert delay.std() == pytest.approx(np.hypot(0.01, 0.02 / np.sqrt(12)), rel=0.15)
    assert np.allclose(delay / 0.02, np.round(delay / 0.02), atol=1e-6)
    assert (state.robot.applied == state.robot.cmd).all()  # after the action the wheels follow it
    # off: no delay at all
    dist0, duration0, _ = _one_action(FAST, batch=4)
    assert dist0 == pytest.approx(0.5 * duration0)


def test_real_time_factor_paces_wall_timed_waits():
    step = sim.StepSpec(procedure="fixed", fixed_duration=0.1)
    _, duration, _ = _one_action(_real(rtf=0.9, rtf_std=0.2), step)
    assert duration.mean() == pytest.approx(0.09, abs=0.003)
    assert duration.std() == pytest.approx(np.hypot(0.1 * 0.9 * 0.2, 0.02 / np.sqrt(12)), rel=0.2)
    # stc's shortest action (min_duration) is a wall-timed wait too; its terminal tests are not
    stc = sim.StepSpec(procedure="stc", min_duration=0.2)
    _, d_stc, _ = _one_action(_real(rtf=0.5), stc, batch=8, v=0.0)
    assert d_stc == pytest.approx(0.1)


def test_scan_lag_moves_the_robot_on_after_the_scan():
    params = _real(scan_lag=0.06)
    state = world(segments=OPEN, pose=(0.0, 0.0, 0.0), batch=4000)
    state.robot.vel[:] = state.robot.cmd[:] = state.robot.applied[:] = (0.5, 0.0)
    extra = sim.coast(state, params)
    ticks = np.round(extra / 0.02).astype(int)
    assert set(ticks.tolist()) == {0, 1, 2, 3}  # uniform over 0 … 0.06 s in whole ticks
    assert np.bincount(ticks) / len(ticks) == pytest.approx([0.25] * 4, abs=0.03)
    assert state.robot.pose[:, 0] == pytest.approx(0.5 * extra)
    assert (sim.coast(state, FAST) == 0).all()


def test_wheel_slip_moves_the_body_less_than_the_wheels_report():
    dist, duration, state = _one_action(_real(slip=0.1, slip_std=0.02, odom_pose=True), batch=500)
    share = dist / (0.5 * duration)
    assert share.mean() == pytest.approx(0.9, abs=0.003)
    # ten ticks of independent draws: std of the mean share ≈ 0.02 / √10
    assert share.std() == pytest.approx(0.02 / np.sqrt(10), rel=0.2)
    # the odometry counts the wheels: the robot's own estimate runs ahead of where it is
    assert state.robot.est[:, 0] == pytest.approx(0.5 * duration)
    assert (state.robot.odom[:, 0] == 0.5).all()


def test_odometry_scale_and_noise_make_the_estimate_drift():
    dist, _, state = _one_action(_real(odom_scale=1.05, odom_pose=True), batch=4)
    assert state.robot.est[:, 0] == pytest.approx(1.05 * dist)
    _, _, state = _one_action(_real(odom_scale=1.05), batch=4)  # nothing reads the estimate: not kept
    assert (state.robot.est == 0).all()
    params = dataclasses.replace(FAST, robot=dataclasses.replace(FAST.robot, odom_noise_v=0.05))
    _, _, state = _one_action(params, batch=4000)
    assert state.robot.odom[:, 0].std() == pytest.approx(0.05, rel=0.05)
    assert state.robot.odom[:, 0].mean() == pytest.approx(0.5, abs=0.003)


def test_odometry_step_waits_for_a_velocity_that_a_wall_stops():
    # pushing against a wall the wheels stall: the odometry procedure (openai_ros) waits in vain
    state = world(segments=[(0.31, -5, 0.31, 5)], pose=(0.0, 0.0, 0.0))
    state.robot.cmd[:] = (0.5, 0.0)
    step = sim.StepSpec(procedure="odometry", stall_limit=2.0)
    duration, stalled = sim.advance(state, sim.SimParams(), step, np.zeros((1, 2)), np.full(1, -1.0))
    assert stalled[0] and duration[0] == pytest.approx(2.0) and state.robot.contact[0]
    assert state.robot.odom[0, 0] < 0.05


def test_laser_noise_dropouts_and_spurious_returns():
    exact = world(pose=(5.0, 5.0, 0.3), batch=200)
    truth = sim.scan(exact, sim.SimParams())
    laser = sim.LaserParams(noise_std=0.02, dropout=0.02, spurious=0.01)
    got = sim.scan(world(pose=(5.0, 5.0, 0.3), batch=200), sim.SimParams(laser=laser))
    dropped = got == laser.range_max
    assert dropped.mean() == pytest.approx(0.02, abs=0.002)
    short = ~dropped & (truth - got > 0.1)  # well beyond the noise: spurious returns
    assert short.mean() == pytest.approx(0.98 * 0.01, abs=0.0015)
    share = (got[short] - laser.range_min) / (truth[short] - laser.range_min)
    assert share.mean() == pytest.approx(0.5, abs=0.05)  # uniform below the true range
    rest = ~dropped & ~short
    assert (got - truth)[rest].std() == pytest.approx(0.02, rel=0.05)
    assert abs((got - truth)[rest].mean()) < 0.001


def test_realism_draws_are_seeded():
    params = realism_sim_params("gazebo")
    a = _one_action(params, sim.StepSpec(procedure="odometry"), batch=16, seed=3)
    b = _one_action(params, sim.StepSpec(procedure="odometry"), batch=16, seed=3)
    for x, y in zip(a[:2], b[:2]):
        np.testing.assert_array_equal(x, y)


# ---- profiles and files ------------------------------------------------------------------------
def test_profiles_and_files(tmp_path):
    g = realism_sim_params("gazebo")
    assert g.realism.latency == PROFILES["gazebo"]["latency"] and g.laser.noise_std == PROFILES["gazebo"]["laser_noise"]
    assert not g.realism.ideal
    f = tmp_path / "lab.yaml"
    f.write_text("base: gazebo\nlatency: 0.08\nlaser_noise: 0.0\n")
    fields = realism_fields(f)
    assert fields["latency"] == 0.08 and fields["laser_noise"] == 0.0 and fields["slip"] == PROFILES["gazebo"]["slip"]
    assert apply_realism(sim.SimParams(), fields).realism.latency == 0.08


@pytest.mark.parametrize("text, field, fix", [
    ("latncy: 0.05\n", "latncy", "one of"),
    ("latency: fast\n", "latency", "number"),
    ("base: webots\n", "base", "one of"),
    ("slip: 1.5\n", "slip", "range"),
    ("rtf: -1\n", "rtf", "range"),
    ("- 1\n- 2\n", None, "mapping"),
])
def test_bad_profile_files_name_the_file_field_and_fix(tmp_path, text, field, fix):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(MapError) as err:
        realism_fields(f)
    assert str(f) in str(err.value) and err.value.field == field and fix in str(err.value)
    with pytest.raises(ValueError, match="neither a profile nor a file"):
        realism_fields("gazeebo")


def test_a_noisy_laser_does_not_fake_collisions():
    # spurious short returns and dropouts are not collisions: the crash test reads the noise-free distance
    params = realism_sim_params("gazebo")
    params = dataclasses.replace(params, laser=dataclasses.replace(params.laser, spurious=0.05))
    task = NavigationTask(num_worlds=8, map="nav-train", speed="A", sim_params=params)
    task.seed(list(range(8)))
    task.reset(np.arange(8))
    for _ in range(20):
        _, _, term, _, info = task.step(np.tile([-1.0, 0.0], (8, 1)))  # v = 0: standing
        assert not info["crash"].any()
        assert (task.scan.min(-1) < 0.4).any()  # while the scan itself shows short returns


def test_randomised_profiles_draw_around_the_profile_and_resume():
    """random:gazebo: each set of episodes draws every model's strength uniform in [0, 2×] the
    profile's (mean the profile), the same seed the same draws, and a checkpoint's curriculum
    state brings the current draw back."""
    from alongside.envs.navigation import NavigationTask
    from alongside.sim.realism import PROFILES, is_randomised, randomised, realism_fields

    assert is_randomised("random:gazebo") and not is_randomised("gazebo")
    assert realism_fields("random:gazebo") == PROFILES["gazebo"]
    with pytest.raises(ValueError, match="name the profile"):
        realism_fields("random:")
    g = np.random.default_rng(0)
    draws = [randomised(PROFILES["gazebo"], g) for _ in range(4000)]
    lat = np.array([d["latency"] for d in draws])
    assert lat.min() >= 0 and lat.max() <= 0.06 and abs(lat.mean() - 0.03) < 0.002
    rtf = np.array([d["rtf"] for d in draws])
    assert rtf.max() <= 1.0 and rtf.min() >= 0.9 and abs(rtf.mean() - 0.95) < 0.003
    assert all(d["odom_pose"] is True for d in draws)

    def task():
        t = NavigationTask(num_worlds=4, map="nav-train")
        t.randomise_realism(PROFILES["gazebo"], seed=5)
        t.seed([1, 2, 3, 4])
        return t

    a = task()
    seen = []
    for _ in range(3):
        a.reset(np.arange(4))
        seen.append(a.sim_params.realism.latency)
    assert len(set(seen)) == 3  # a new draw for every set of 4 episodes
    state = a.curriculum_state()
    b = task()
    b.load_curriculum_state(state)
    assert b.sim_params == a.sim_params
    a.reset(np.arange(4))
    b.reset(np.arange(4))
    assert b.sim_params == a.sim_params  # the generator went on from the same state
