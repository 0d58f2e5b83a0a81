"""Laser: known values, agreement with the float64 reference, the cheap d_obs check."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from alongside import sim
from alongside.sim.reference import scan_reference
from tests.sim.helpers import world

P = sim.SimParams()
ANGLES = sim.beam_angles(P.laser)
CENTRE = P.laser.n_beams // 2  # 662 beams: the two middle beams straddle 0 rad


def test_beam_layout_is_thesis_laser():
    assert ANGLES.shape == (662,)
    assert ANGLES[0] == pytest.approx(-np.deg2rad(110)) and ANGLES[-1] == pytest.approx(np.deg2rad(110))


def test_circle_straight_ahead():
    # Robot at (2, 5) facing +x, cylinder r=0.5 at (6, 5): the beams nearest 0 rad read ≈ 3.5 m.
    s = sim.scan(world(circles=[(6, 5, 0.5)], pose=(2, 5, 0)), P)[0]
    a = ANGLES[CENTRE]
    expected = 4 * np.cos(a) - np.sqrt(0.5**2 - (4 * np.sin(a)) ** 2)
    assert s[CENTRE] == pytest.approx(expected, abs=1e-5)
    assert s.min() == pytest.approx(3.5, abs=2e-4)  # no beam points exactly at 0 rad


def test_circle_when_robot_is_rotated():
    # Same geometry seen by a robot facing +y: the cylinder is at -90° in the robot frame.
    s = sim.scan(world(circles=[(6, 5, 0.5)], segments=np.zeros((0, 4)), pose=(2, 5, np.pi / 2)), P)[0]
    j = int(np.argmin(s))
    assert ANGLES[j] == pytest.approx(-np.pi / 2, abs=np.deg2rad(0.4))
    assert s[j] == pytest.approx(3.5, abs=1e-4)


def test_box_corner():
    # A unit box rotated 45° at (5, 5): its corner points at the robot at (3, 5) → 2 − √2/2 m.
    s = sim.scan(world(boxes=[(5, 5, 1, 1, np.pi / 4)], pose=(3, 5, 0)), P)[0]
    assert s.min() == pytest.approx(2 - np.sqrt(2) / 2, abs=5e-3)  # nearest beam is 0.17° off the corner


def test_box_face():
    s = sim.scan(world(boxes=[(5, 5, 1, 2, 0.0)], pose=(3, 5, 0)), P)[0]
    assert s.min() == pytest.approx(1.5, abs=1e-5)


def test_max_range_in_free_space():
    s = sim.scan(world(segments=np.zeros((0, 4))), P)[0]
    assert np.all(s == np.float32(P.laser.range_max))


def test_walls_and_humans_are_seen():
    s = sim.scan(world(humans=[dict(x=7, y=5, heading=0)], pose=(5, 5, 0)), P)[0]
    assert s.min() == pytest.approx(2 - 0.25, abs=2e-4)  # human disc r = 0.25 m
    s = sim.scan(world(pose=(5, 5, np.pi)), P)[0]  # facing the x = 0 wall
    assert s[CENTRE] == pytest.approx(5 / np.cos(ANGLES[CENTRE]), abs=1e-4)


def _random_world(seed: int):
    rng = np.random.default_rng(seed)
    nc = rng.integers(0, 12)
    circles = np.column_stack([rng.uniform(0.5, 9.5, (nc, 2)), rng.uniform(0.05, 0.8, nc)])
    nb = rng.integers(0, 6)
    boxes = np.column_stack([rng.uniform(0.5, 9.5, (nb, 2)), rng.uniform(0.05, 1.5, (nb, 2)), rng.uniform(-4, 4, nb)])
    humans = [dict(x=x, y=y, heading=0.0) for x, y in rng.uniform(0.5, 9.5, (rng.integers(0, 4), 2))]
    state = world(circles=circles.reshape(-1, 3), boxes=boxes.reshape(-1, 5), humans=humans)
    for _ in range(1000):  # a pose outside every body (the laser sits inside the robot disc)
        pose = np.array([rng.uniform(0.35, 9.65), rng.uniform(0.35, 9.65), rng.uniform(-np.pi, np.pi)])
        state.robot.pose[0] = pose
        if sim.near_min_range(state, P, 0.3)[0] >= 0.3 and _outside_all(pose, circles, boxes, humans):
            break
    return state


def _outside_all(pose, circles, boxes, humans, margin=0.3):
    x, y = pose[:2]
    if len(circles) and np.any(np.hypot(circles[:, 0] - x, circles[:, 1] - y) < circles[:, 2] + margin):
        return False
    for bx, by, w, h, yaw in boxes:
        qx = np.cos(yaw) * (x - bx) + np.sin(yaw) * (y - by)
        qy = np.cos(yaw) * (y - by) - np.sin(yaw) * (x - bx)
        if np.hypot(max(abs(qx) - w / 2, 0), max(abs(qy) - h / 2, 0)) < margin:
            return False
    return all(np.hypot(h["x"] - x, h["y"] - y) > 0.25 + margin for h in humans)


def test_kernel_matches_reference_on_1000_random_worlds():
    worst = 0.0
    for seed in range(1000):
        state = _random_world(seed)
        worst = max(worst, float(np.abs(sim.scan(state, P)[0] - scan_reference(state, P)[0]).max()))
    assert worst < 1e-3, worst


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), eps=st.floats(0.3, 30.0))
def test_near_min_equals_scan_minimum_below_eps(seed, eps):
    state = _random_world(seed)
    scan_min = sim.scan(state, P)[0].min()
    near = sim.near_min_range(state, P, eps)[0]
    if scan_min < eps:
        assert near == pytest.approx(scan_min, abs=1e-6)
    else:
        assert near >= eps


def test_noise_and_dropout_are_seeded():
    params = sim.SimParams(laser=sim.LaserParams(noise_std=0.01, dropout=0.1))
    a = sim.scan(world(circles=[(6, 5, 0.5)], seed=3), params)
    b = sim.scan(world(circles=[(6, 5, 0.5)], seed=3), params)
    c = sim.scan(world(circles=[(6, 5, 0.5)], seed=4), params)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    clean = sim.scan(world(circles=[(6, 5, 0.5)]), P)
    dropped = (a == P.laser.range_max) & (clean < P.laser.range_max)
    assert 0.05 < dropped.mean() / (clean < P.laser.range_max).mean() < 0.15


def test_bad_laser_params():
    with pytest.raises(ValueError, match="dropout"):
        sim.LaserParams(dropout=1.5)
    with pytest.raises(ValueError, match="range_min"):
        sim.LaserParams(range_min=30.0)
