"""Navigation toward a person out of sight (``FollowParams.hidden_nav``): behind a wall with a
door, the navigation goal leads along the planner's path toward the door, not into the wall,
and navigation acts whatever the meta-agent chose; off (None), nothing changes."""

import numpy as np
import pytest

from alongside import sim
from alongside.envs.attend_maths import to_frame
from alongside.integration import FollowingTask
from alongside.integration.generator import LEFT, NAV
from alongside.integration.hidden_nav import AHEAD
from alongside.sim.maps import Box, HumanSpec
from tests.integration.controllers import scripted_subpolicies
from tests.integration.test_following import room

N = 662


def behind_the_wall(hidden_nav):
    """A wall across the room at y = 10 with a door at x 14–16; the person stands at (8, 13)
    beyond it, last seen 5 s ago; the robot at (8, 7) facing him."""
    wall = (Box(7.0, 10.0, 14.0, 0.3, 0.0), Box(18.0, 10.0, 4.0, 0.3, 0.0))
    t = FollowingTask(num_worlds=1, map=room(person=HumanSpec(8.0, 13.0, 0.0), boxes=wall),
                      policies=scripted_subpolicies(), target_obs="visible", hidden_nav=hidden_nav, max_steps=50)
    t.reset(np.array([0]))
    t.state.robot.pose[0] = (8.0, 7.0, np.pi / 2)
    sim.scan(t.state, t.sim_params, t.scan)
    t.sighting.reset(np.array([0]), t.person_pose[:, :2], t.person_pose[:, 2], t.time)
    t.sighting.t_seen[:] = t.time - 5.0
    return t


def test_the_goal_leads_round_the_wall_toward_the_door():
    t = behind_the_wall(0.5)
    union = t.union_state()
    hidden, nav_union = t._hidden_nav(t, union, t.believed_xy())
    assert hidden.tolist() == [True]
    pose = t.state.robot.pose[0]
    goal_robot = nav_union[0, N:N + 2]
    c, s = np.cos(pose[2]), np.sin(pose[2])
    goal = pose[:2] + np.array([c * goal_robot[0] - s * goal_robot[1], s * goal_robot[0] + c * goal_robot[1]])
    assert np.hypot(*(goal - pose[:2])) == pytest.approx(AHEAD, abs=0.3)  # a point along the path ...
    assert goal[0] > pose[0] + 0.5  # ... toward the door, where the straight line runs into the wall at x = 8
    assert union[0, N:N + 2] == pytest.approx(to_frame(t.believed_xy(), t.state.robot.pose)[0])  # the rest unchanged
    np.testing.assert_array_equal(np.delete(nav_union, [N, N + 1], 1), np.delete(union, [N, N + 1], 1))


def test_a_belief_in_the_border_still_leads_toward_the_door():
    """His prediction ran on into the border wall (y = 20): the planner plans to the free cell
    nearest it, so the goal still leads toward the door, not straight into the wall."""
    t = behind_the_wall(0.5)
    t.sighting.reset(np.array([0]), np.array([[8.0, 19.95]]), t.person_pose[:, 2], t.time)
    t.sighting.t_seen[:] = t.time - 5.0
    _, nav_union = t._hidden_nav(t, t.union_state(), t.believed_xy())
    pose = t.state.robot.pose[0]
    c, s = np.cos(pose[2]), np.sin(pose[2])
    g = nav_union[0, N:N + 2]
    goal = pose[:2] + np.array([c * g[0] - s * g[1], s * g[0] + c * g[1]])
    assert goal[0] > pose[0] + 0.5


@pytest.mark.parametrize("hidden_nav, acted", [(None, LEFT), (0.5, NAV)])
def test_navigation_acts_while_he_is_hidden(hidden_nav, acted):
    t = behind_the_wall(hidden_nav)
    t.step(np.array([LEFT]))
    assert t.choice.tolist() == [acted]


def test_hidden_nav_is_checked():
    with pytest.raises(ValueError, match="hidden_nav"):
        FollowingTask(num_worlds=1, map=room(), policies=scripted_subpolicies(), target_obs="visible", hidden_nav=-1.0)


def test_a_config_refuses_hidden_nav_without_line_of_sight():
    from alongside.tasks.follow_config import FollowTrainConfig

    with pytest.raises(ValueError, match="'hidden_nav'.*target_obs: visible"):
        FollowTrainConfig(hidden_nav=0.5)
    assert FollowTrainConfig(hidden_nav=0.5, target_obs="visible").hidden_nav == 0.5
