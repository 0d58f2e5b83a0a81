"""Action smoothing (thesis Eq. 4.1): WSAS schedule, baselines, the blend, and its use in the
attending task (per-episode weights from the checkpointed episode counter)."""

import numpy as np
import pytest

from alongside.envs.attending import AttendingTask
from alongside.envs.smoothing import SmoothingParams, smooth, smoothing_weights


# ---- schedule --------------------------------------------------------------------------------------
def test_wsas_weights_at_0_half_and_end():
    p = SmoothingParams("wsas", episodes=5000)
    assert smoothing_weights(p, 0) == pytest.approx([0.0, 0.0])
    assert smoothing_weights(p, 2500) == pytest.approx([0.35, 0.45])
    assert smoothing_weights(p, 5000) == pytest.approx([0.7, 0.9])
    assert smoothing_weights(p, 12_000) == pytest.approx([0.7, 0.9])  # held after N
    assert smoothing_weights(p, 1) == pytest.approx([0.7 / 5000, 0.9 / 5000])  # Δ = eps·C/N


def test_baselines_none_and_fixed():
    for eps in (0, 10, 5000, 10_000):
        assert smoothing_weights(SmoothingParams("none"), eps) == pytest.approx([0.0, 0.0])
        assert smoothing_weights(SmoothingParams("fixed"), eps) == pytest.approx([0.7, 0.9])


def test_weights_of_many_episodes_at_once():
    w = smoothing_weights(SmoothingParams("wsas", c_v=0.5, c_w=0.8, episodes=10), np.array([0, 5, 10, 20]))
    assert w.shape == (4, 2)
    assert w == pytest.approx(np.array([[0, 0], [0.25, 0.4], [0.5, 0.8], [0.5, 0.8]]))


def test_smooth_known_values():
    a_pi, a_prev = np.array([0.5, -1.0]), np.array([0.1, 1.0])
    assert smooth(a_pi, a_prev, np.array([0.0, 0.0])) == pytest.approx(a_pi)
    assert smooth(a_pi, a_prev, np.array([0.7, 0.9])) == pytest.approx([0.3 * 0.5 + 0.7 * 0.1, 0.1 * -1.0 + 0.9 * 1.0])
    batch = smooth(np.tile(a_pi, (3, 1)), np.tile(a_prev, (3, 1)), np.array([[0, 0], [0.5, 0.5], [0.7, 0.9]]))
    assert batch[1] == pytest.approx([0.3, 0.0]) and batch[2] == pytest.approx([0.22, 0.8])


def test_bad_smoothing_parameters():
    with pytest.raises(ValueError, match="kind"):
        SmoothingParams("cai")
    with pytest.raises(ValueError, match="c_w"):
        SmoothingParams(c_w=1.0)
    with pytest.raises(ValueError, match="episodes"):
        SmoothingParams(episodes=0)


# ---- in the attending task --------------------------------------------------------------------------
def _task(kind="wsas", episodes=10, batch=1):
    task = AttendingTask(num_worlds=batch, step="fixed", max_steps=2,
                         smoothing=SmoothingParams(kind, episodes=episodes))
    task.seed(list(range(batch)))
    task.reset(np.arange(batch))
    return task


def test_fixed_smoothing_blends_with_the_previous_executed_command():
    task = _task("fixed")
    action = np.array([[1.0, 1.0]])  # policy: (0.75 m/s, 1.2 rad/s)
    obs, _, _, _, _ = task.step(action)  # a_0 = 0 at reset
    assert obs[0, 664:666] == pytest.approx([0.3 * 0.75, 0.1 * 1.2])
    obs, _, _, _, _ = task.step(action)
    assert obs[0, 664:666] == pytest.approx([0.3 * 0.75 + 0.7 * 0.225, 0.1 * 1.2 + 0.9 * 0.12])
    assert task.state.robot.cmd[0] == pytest.approx([0.0, 0.0])  # last step stops the robot
    task.reset(np.array([0]))  # a new episode starts from a_{t-1} = 0 again
    assert task.commands(action)[0] == pytest.approx([0.225, 0.12])


def test_no_smoothing_passes_the_policy_through():
    task = _task("none")
    obs, *_ = task.step(np.array([[0.4, -0.5]]))
    assert obs[0, 664:666] == pytest.approx([0.3, -0.6])


def test_wsas_weights_follow_the_episode_counter_per_world():
    task = _task("wsas", episodes=10, batch=3)  # episodes 0, 1, 2 start together
    assert task.smooth_w == pytest.approx(np.array([[0, 0], [0.07, 0.09], [0.14, 0.18]]))
    task.reset(np.array([1]))  # episode 3 starts in world 1
    assert task.smooth_w[1] == pytest.approx([0.21, 0.27]) and task.episode_count == 4
    task.prev_cmd[:] = [0.5, 1.0]
    cmd = task.commands(np.zeros((3, 2)))  # the policy asks for (0, 0)
    assert cmd == pytest.approx(task.smooth_w * [0.5, 1.0])


def test_wsas_schedule_survives_checkpoint_and_resume():
    task = _task("wsas", episodes=10)
    for _ in range(6):
        task.step(np.zeros((1, 2)))
        task.reset(np.array([0]))
    assert task.episode_count == 7 and task.smooth_w[0] == pytest.approx([0.7 * 6 / 10, 0.9 * 6 / 10])
    saved = task.curriculum_state()
    fresh = AttendingTask(step="fixed", max_steps=2, smoothing=SmoothingParams("wsas", episodes=10))
    fresh.load_curriculum_state(saved)
    fresh.reset(np.array([0]))
    assert fresh.smooth_w[0] == pytest.approx([0.7 * 7 / 10, 0.9 * 7 / 10])
    for _ in range(5):
        fresh.reset(np.array([0]))
    assert fresh.smooth_w[0] == pytest.approx([0.7, 0.9])  # held at (C_v, C_ω) from episode N on
    _, _, _, _, info = fresh.step(np.zeros((1, 2)))
    _, _, _, _, info = fresh.step(np.zeros((1, 2)))
    assert info["episode"]["smoothing_dv"][0] == pytest.approx(0.7)
    assert info["episode"]["smoothing_dw"][0] == pytest.approx(0.9)


def test_smoothing_by_name_in_the_task_parameters():
    task = AttendingTask(smoothing="fixed")
    assert task.params.smoothing == SmoothingParams("fixed")
