"""Robot dynamics, contact and determinism."""

import copy

import numpy as np
import pytest

from alongside import sim
from alongside.sim.reference import tick_reference
from tests.sim.helpers import world

P = sim.SimParams()


def test_velocity_tracking_is_acceleration_limited():
    state = world(pose=(2, 5, 0))
    state.robot.cmd[0] = (0.75, 1.2)
    sim.tick(state, P)
    assert state.robot.vel[0] == pytest.approx((1.0 * 0.02, 3.0 * 0.02))
    for _ in range(100):
        sim.tick(state, P)
    assert state.robot.vel[0] == pytest.approx((0.75, 1.2))


def test_straight_drive_distance():
    state = world(segments=np.zeros((0, 4)), pose=(0, 0, 0))
    state.robot.vel[0] = (0.5, 0.0)
    state.robot.cmd[0] = (0.5, 0.0)
    for _ in range(50):  # 1 s
        sim.tick(state, P)
    assert state.robot.pose[0] == pytest.approx((0.5, 0.0, 0.0), abs=1e-12)


def test_arc_is_exact():
    # Constant (v, ω) = (0.5, 1.0) for π s traces half a circle of radius 0.5 m.
    params = sim.SimParams(dt=np.pi / 100)
    state = world(segments=np.zeros((0, 4)), pose=(0, 0, 0))
    state.robot.vel[0] = state.robot.cmd[0] = (0.5, 1.0)
    for _ in range(100):
        sim.tick(state, params)
    assert state.robot.pose[0, :2] == pytest.approx((0.0, 1.0), abs=1e-9)


@pytest.mark.parametrize("speed", [0.5, 2.0, 5.0])
def test_no_tunneling_into_thin_box(speed):
    # A 1 cm thick box across the robot's path; the robot arrives at `speed` m/s.
    state = world(boxes=[(5, 5, 0.01, 3, 0)], pose=(3, 5, 0))
    state.robot.vel[0] = state.robot.cmd[0] = (speed, 0.0)
    for _ in range(200):
        sim.tick(state, P)
        assert state.robot.pose[0, 0] <= 5 - 0.005 - P.robot.radius + 1e-9
    assert state.robot.pose[0, 0] == pytest.approx(5 - 0.005 - P.robot.radius, abs=1e-4)
    assert state.robot.contact[0]


def test_no_tunneling_with_coarse_ticks():
    # Even a tick that would carry the robot 2 m past a thin wall stops it at contact.
    params = sim.SimParams(dt=0.5)
    state = world(segments=[(5, 0, 5, 10)], pose=(3, 5, 0))
    state.robot.vel[0] = state.robot.cmd[0] = (5.0, 0.0)
    sim.tick(state, params)
    assert state.robot.pose[0, 0] == pytest.approx(5 - P.robot.radius, abs=1e-4)


def test_pushing_into_wall_stays_at_contact_and_odometry_shows_blocked_velocity():
    state = world(pose=(9.0, 5, 0))  # the x = 10 wall is 1 m ahead
    state.robot.cmd[0] = (0.5, 0.0)
    for _ in range(500):  # 10 s of pushing
        sim.tick(state, P)
    assert state.robot.pose[0, 0] == pytest.approx(10 - P.robot.radius, abs=1e-4)
    assert state.robot.contact[0]
    assert abs(state.robot.odom[0, 0]) < 0.03  # commanded 0.5 m/s, blocked
    assert abs(state.robot.odom[0, 0] - state.robot.cmd[0, 0]) >= 0.3  # never within ξ


def test_rotation_in_place_at_contact_is_free():
    state = world(pose=(10 - 0.3 - 1e-6, 5, 0))
    state.robot.cmd[0] = (0.0, 1.0)
    for _ in range(50):
        sim.tick(state, P)
    assert state.robot.pose[0, 2] > 0.5
    assert state.robot.pose[0, 0] == pytest.approx(10 - 0.3, abs=1e-4)


def test_leaving_contact_works():
    state = world(pose=(10 - 0.3 - 1e-6, 5, np.pi))
    state.robot.cmd[0] = (0.5, 0.0)
    for _ in range(50):
        sim.tick(state, P)
    assert state.robot.pose[0, 0] < 9.5
    assert not state.robot.contact[0]


def test_contact_with_human_and_cylinder():
    state = world(circles=[(7, 5, 0.4)], humans=[dict(x=5, y=7, heading=0)], pose=(5, 5, 0))
    state.robot.cmd[0] = (1.0, 0.0)
    for _ in range(400):
        sim.tick(state, P)
    assert state.robot.pose[0, 0] == pytest.approx(7 - 0.4 - 0.3, abs=1e-4)
    state.robot.pose[0] = (5, 5, np.pi / 2)
    state.robot.vel[0] = 0
    for _ in range(400):
        sim.tick(state, P)
    assert state.robot.pose[0, 1] == pytest.approx(7 - 0.25 - 0.3, abs=1e-4)


def test_path_human_walks_and_waits_for_robot():
    h = dict(x=2, y=2, heading=0, kind=sim.HUMAN_PATH, speed=1.0, path=[(2, 2), (8, 2)])
    state = world(humans=[h], pose=(5, 8, 0))
    for _ in range(100):  # 2 s at 1 m/s
        sim.tick(state, P)
    assert state.humans.pose[0, 0, :2] == pytest.approx((4.0, 2.0), abs=0.03)
    blocker = world(humans=[h], pose=(5, 2, 0))
    for _ in range(400):
        sim.tick(blocker, P)
    assert blocker.humans.pose[0, 0, 0] <= 5 - 0.55 + 1e-6  # stopped before the robot


def test_kernel_tick_matches_reference():
    rng = np.random.default_rng(0)
    circles = np.column_stack([rng.uniform(1, 9, (10, 2)), rng.uniform(0.1, 0.5, 10)])
    boxes = np.column_stack([rng.uniform(1, 9, (4, 2)), rng.uniform(0.2, 1, (4, 2)), rng.uniform(-3, 3, 4)])
    state = world(circles=circles, boxes=boxes, batch=32)
    state.robot.pose[:] = np.column_stack([rng.uniform(1, 9, 32), rng.uniform(1, 9, 32), rng.uniform(-3, 3, 32)])
    # Start every robot clear of every body (one reference tick with zero motion is a no-op).
    keep = sim.near_min_range(state, P, 0.31) >= 0.31
    state.robot.cmd[:] = np.column_stack([rng.uniform(0, 3, 32), rng.uniform(-2, 2, 32)])
    ref = copy.deepcopy(state)
    for _ in range(300):
        sim.tick(state, P)
        tick_reference(ref, P)
    assert np.abs(state.robot.pose[keep] - ref.robot.pose[keep]).max() < 1e-6
    assert np.array_equal(state.robot.contact[keep], ref.robot.contact[keep])
    assert state.robot.contact[keep].any()


def test_same_seed_same_numbers():
    params = sim.SimParams(robot=sim.RobotParams(odom_noise_v=0.05, odom_noise_w=0.05),
                           laser=sim.LaserParams(noise_std=0.02))

    def run(seed):
        state = world(circles=[(7, 5, 0.4)], seed=seed, batch=4)
        state.robot.cmd[:] = (0.6, 0.3)
        odo = []
        for _ in range(20):
            sim.tick(state, params)
            odo.append(state.robot.odom.copy())
        return np.array(odo), sim.scan(state, params)

    a, b, c = run(7), run(7), run(8)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])
    assert not np.array_equal(a[0][:, 0], a[0][:, 1])  # worlds draw from their own generators


def test_bad_robot_params():
    with pytest.raises(ValueError, match="max_accel_v"):
        sim.RobotParams(max_accel_v=-1.0)
