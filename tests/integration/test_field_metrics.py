"""Follow-Bench's metrics (``integration.field_metrics``): the running sums against Follow-Bench's
own computation written out, the lost-run and early-end rules at their edges, the jerk at known
values, and in the env: a side spot that TinT never counts (its side counterpart does), a robot
standing still while the person is far away succeeding by none of them."""

import numpy as np
import pytest

from alongside.integration import FollowingTask
from alongside.integration.field_metrics import FieldMetrics, lost_limit, reference_metrics
from alongside.integration.following import LEGACY_KEYS
from alongside.sim.maps import HumanSpec
from tests.integration.test_following import room, task_at

R_ROBOT, R_TARGET = 0.30, 0.25


def run_accumulator(robot_xy, v_xy, target_xy, others_xy, visible, dt, max_steps, collided, zone=(0.45, 1.2)):
    """The accumulator over one episode's per-step arrays (world 0 of a batch of 1)."""
    f = FieldMetrics(1)
    f.reset(np.array([0]))
    radii = R_ROBOT + R_TARGET
    for k in range(len(visible)):
        gap = np.linalg.norm(robot_xy[k] - target_xy[k]) - radii
        d_h = np.linalg.norm(others_xy[k] - robot_xy[k], axis=-1).min() if others_xy.shape[1] else np.inf
        f.record(np.array([True]), np.array([dt[k]]), np.array([visible[k]]), np.array([zone[0] < gap < zone[1]]),
                 np.array([False]), np.array([d_h - radii < zone[0]]), v_xy[k][None])
    return {k: float(v[0]) for k, v in f.result(np.array([np.sum(dt)]), max_steps, np.array([collided])).items()}


def episode(seed=0, steps=120):
    """A made-up episode of 0.1 s steps: a robot trailing a walking person, one other person
    crossing, the person out of sight in runs."""
    rng = np.random.default_rng(seed)
    t = np.arange(steps) * 0.1
    target = np.stack([0.5 * t, np.zeros(steps)], -1)
    robot = target - np.stack([1.2 + 0.6 * np.sin(t), 0.2 * np.cos(2 * t)], -1)
    v = np.gradient(robot, 0.1, axis=0) + rng.normal(0, 0.05, (steps, 2))
    others = np.stack([robot[:, 0] + 3.0 - 0.4 * t, np.full(steps, 0.5)], -1)[:, None]
    visible = rng.random(steps) > 0.3
    visible[40:70] = False
    return robot, v, target, others, visible


@pytest.mark.parametrize("seed, max_steps", [(0, 400), (1, 120), (2, 200)])
def test_running_sums_equal_follow_bench_on_equal_steps(seed, max_steps):
    robot, v, target, others, visible = episode(seed)
    got = run_accumulator(robot, v, target, others, visible, np.full(len(visible), 0.1), max_steps, False)
    want = reference_metrics(robot, v, target, others, visible, False, max_steps, R_ROBOT, R_TARGET)
    for k in ("sr", "tvr", "tint", "tinp", "jerk"):
        assert got[k] == pytest.approx(want[k], rel=1e-9, abs=1e-12), k
    assert 0 < got["tint"] < 1 and 0 < got["tinp"] < 1 and got["jerk"] > 0
    assert got["max_lost_steps"] >= 30


def test_lost_run_at_the_limit():
    steps = 200
    limit = lost_limit(steps)
    assert limit == 50  # ⌊N/4⌋: Follow-Bench's 0.5·m of 2·m
    z = np.zeros((steps, 2))
    for run, ok in ((limit, True), (limit + 1, False)):
        visible = np.ones(steps, bool)
        visible[10:10 + run] = False
        got = run_accumulator(z, z, z + [1.5, 0.0], np.zeros((steps, 0, 2)), visible, np.full(steps, 0.1), steps, False)
        assert got["sr"] == ok and got["max_lost_steps"] == run
        assert got["sr"] == reference_metrics(z, z, z + [1.5, 0.0], np.zeros((steps, 0, 2)), visible, False, steps,
                                              R_ROBOT, R_TARGET)["sr"]


def test_an_early_end_loses_its_share_of_the_budget():
    z = np.zeros((20, 2))
    got = run_accumulator(z, z, z + [1.5, 0.0], np.zeros((20, 0, 2)), np.ones(20, bool), np.full(20, 0.1), 100, True)
    assert got["tvr"] == pytest.approx(0.2) and got["tint"] == pytest.approx(0.2) and got["sr"] == 0.0


def test_jerk_known_values():
    steps, dt, a = 30, 0.1, 0.8
    const = np.tile([0.5, 0.0], (steps, 1))
    z = np.zeros((steps, 2))
    args = (np.zeros((steps, 0, 2)), np.ones(steps, bool))
    assert run_accumulator(z, const, z, *args, np.full(steps, dt), steps, False)["jerk"] == 0.0
    # constant acceleration from rest: only Follow-Bench's two prepended terms, 2‖v₀ − v₁‖/dt² each
    ramp = np.stack([a * dt * np.arange(1, steps + 1), np.zeros(steps)], -1)
    got = run_accumulator(z, ramp, z, *args, np.full(steps, dt), steps, False)["jerk"]
    assert got == pytest.approx(2 * (2 * a * dt / dt**2) / steps)
    # unequal steps: each velocity change over its own step; a constant acceleration still adds nothing later
    dts = np.where(np.arange(steps) % 3 == 0, 0.3, 0.1)
    ramp = np.stack([a * np.cumsum(dts), np.zeros(steps)], -1)
    got = run_accumulator(z, ramp, z, *args, dts, steps, False)["jerk"]
    assert got == pytest.approx(2 * (2 * a * dts[1] / dts[1] ** 2) / steps)


def test_time_shares_on_unequal_steps():
    """TinT = time in the zone ÷ the episode's time × steps ÷ N."""
    z = np.zeros((4, 2))
    target = np.array([[1.5, 0.0], [1.5, 0.0], [5.0, 0.0], [5.0, 0.0]])  # in the zone for the first two steps
    got = run_accumulator(z, z, target, np.zeros((4, 0, 2)), np.ones(4, bool), np.array([0.1, 0.3, 0.1, 0.1]), 8, False)
    assert got["tint"] == pytest.approx(0.4 / 0.6 * 4 / 8)


def stand(task, steps):
    ep = None
    for _ in range(steps):
        _, _, term, trunc, info = task.step(np.zeros((1, 2)))  # (v, ω) = (0, 0)
        assert not term[0]
        ep = info.get("episode", ep)
    return {k: float(v[0]) for k, v in ep.items()}


def test_a_side_spot_is_no_tint_but_is_tint_side():
    beside = stand(task_at((0.0, 0.98), max_steps=40), 40)  # at his left spot (1 m): gap 0.43 m
    behind = stand(task_at((-1.6, 0.0), max_steps=40), 40)  # 1.6 m behind him: gap 1.05 m
    assert beside["tint"] == 0.0 and beside["tint_side"] == pytest.approx(1.0)
    assert behind["tint"] == pytest.approx(1.0) and behind["tint_side"] == 0.0
    for ep in (beside, behind):
        assert ep["sr"] == 1.0 and ep["tvr"] == pytest.approx(1.0) and ep["tinp"] == 0.0
        assert ep["jerk"] == 0.0 and ep["max_lost_steps"] == 0.0


def test_tinp_counts_another_person_near():
    t = task_at((-3.0, 0.0), map_=room(humans=(HumanSpec(11.0, 10.8, 0.0),)), max_steps=20)  # 0.8 m off the robot
    assert stand(t, 20)["tinp"] == pytest.approx(1.0)


def test_tinp_spot_measures_from_his_side_spot_not_the_robot():
    """TinP's reference counts another person near the side spot the robot is nearer (his left at
    (14, 11) here), wherever the robot is; TinP counts one near the robot."""
    near_robot = stand(task_at((-3.0, 0.0), map_=room(humans=(HumanSpec(11.0, 10.8, 0.0),)), max_steps=20), 20)
    near_spot = stand(task_at((-3.0, 1.0), map_=room(humans=(HumanSpec(14.5, 11.6, 0.0),)), max_steps=20), 20)
    assert near_robot["tinp"] == pytest.approx(1.0) and near_robot["tinp_spot"] == 0.0
    assert near_spot["tinp"] == 0.0 and near_spot["tinp_spot"] == pytest.approx(1.0)


def test_standing_still_while_he_is_far_is_no_success():
    """The robot 6–9 m behind a standing person, never moving: out of sight range all episode."""
    t = FollowingTask(num_worlds=1, map="follow", interface="continuous", max_steps=120)
    t.seed([3])
    t.reset(np.array([0]))
    assert t.d_person()[0] > 6.0
    ep = stand(t, 120)
    assert ep["sr"] == 0.0 and ep["tvr"] == 0.0 and ep["tint"] == 0.0 and ep["tint_side"] == 0.0
    assert ep["reached_and_held"] == 0.0 and ep["time_at_spot"] == 0.0 and ep["max_lost_steps"] == 120
    assert ep["collision"] == 0.0


def test_earlier_names_carry_the_same_values():
    ep = stand(task_at((-1.6, 0.0), max_steps=10), 10)
    for new, old in LEGACY_KEYS.items():
        assert ep[old] == ep[new]
