"""The field's scenes through the env API: `random:field[/family]` draws a new scene per episode."""

import gymnasium as gym
import numpy as np
import pytest

import alongside.envs  # noqa: F401 - registers the env ids
from alongside.envs.navigation import NavigationTask


def test_following_env_draws_doorway_scenes_per_episode():
    env = gym.make("alongside/Following-v0", map="random:field/doorway")
    env.reset(seed=3)
    first = env.unwrapped.task.maps[0]
    env.reset(seed=4)
    second = env.unwrapped.task.maps[0]
    assert first.person is not None and second.person is not None
    assert (first.width, first.height) != (second.width, second.height) or first.boxes != second.boxes
    obs, *_ = env.step(env.action_space.sample())
    assert np.all(np.isfinite(obs))


def test_navigation_refuses_field_scenes_in_one_line():
    with pytest.raises(ValueError) as err:
        NavigationTask(num_worlds=1, map="random:field")
    assert "\n" not in str(err.value) and "Fix" in str(err.value)


def test_every_start_a_field_scene_keeps_is_one_the_envs_accept():
    """The scene generator's start rule is the envs' (AttendParams.start_clearance): training
    scenes whose start the fast base's circle failed by a few cm now start (they stopped a run)."""
    from alongside.envs.attend_params import AttendParams
    from alongside.envs.attending import AttendingTask
    from alongside.sim.field import FieldParams, generate_scene
    from alongside.sim.robots import load_robot

    robot = load_robot("fast")
    fp, ap = FieldParams.for_robot(robot), AttendParams.for_robot(robot)
    assert fp.robot_radius + fp.start_clearance >= ap.robot_radius + ap.start_clearance
    for family, seed in (("corridor", 3711), ("intersection", 70668), ("intersection", 47836)):
        task = AttendingTask(num_worlds=1, map=generate_scene(family, seed, fp), params=ap)
        task.seed([0])
        task.reset(np.array([0]))  # it raised: no start with 0.2 m clearance in 1000 draws
        start = task.maps[0].robot_starts[0]
        assert task.start_clear(0, np.array([start.x, start.y]))
