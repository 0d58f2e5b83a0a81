"""Navigation env: rewards at known poses, step procedures, VIS, Gymnasium conformance."""

import numpy as np
import pytest
import gymnasium as gym
from gymnasium.utils.env_checker import check_env

import alongside.envs  # noqa: F401  (registers the ids)
from alongside import sim
from alongside.envs import ENV_IDS, SPEEDS, NavigationTask, NavigationVectorEnv, NavParams, sector_means, vis_bounds
from alongside.sim.maps import Cylinder, MapSpec, Pose
from tests.envs.helpers import assert_vector_equals_singles


def open_map(goal=(8.0, 5.0), start=(1.0, 5.0, 0.0), cylinders=()):
    return MapSpec(name="test", source="<test>", width=10.0, height=10.0, border_walls=True, walls=(),
                   cylinders=tuple(Cylinder(*c) for c in cylinders), boxes=(), humans=(),
                   robot_starts=(Pose(*start),), robot_start_region=None, goals=(goal,), person=None)


def make(spec, batch=1, sim_params=None, **kw):
    task = NavigationTask(num_worlds=batch, map=spec, sim_params=sim_params, **kw)
    task.reset(np.arange(batch))
    return task


# ---- observation and reward at known poses -------------------------------------------------------
def test_sector_means_known_values():
    scan = np.concatenate([np.full(331, 1.0), np.full(331, 5.0)])[None].astype(np.float32)
    s = sector_means(scan, 10, 2.0)[0]
    assert s[:4] == pytest.approx(1.0) and s[-4:] == pytest.approx(2.0)  # clipped at l_max
    # sector 4 holds beams 264..330 (67 beams, all 1.0); sector 5 holds 331..396 (clipped 2.0)
    assert s[4] == pytest.approx(1.0) and s[5] == pytest.approx(2.0)


def test_observation_goal_in_robot_frame():
    task = make(open_map(goal=(3.0, 7.0), start=(1.0, 5.0, np.pi / 2)))
    obs = task.observe()[0]
    assert obs.shape == (14,)
    assert obs[10:12] == pytest.approx((2.0, -2.0))  # 2 m ahead, 2 m to the right
    assert obs[12:] == pytest.approx((0.0, 0.0))


def test_waypoint_leads_along_the_shortest_path():
    from alongside.sim.maps import Segment

    # open room: the waypoint lies 1.5 m along the straight line to the goal (within a cell)
    task = make(open_map(goal=(8.0, 5.0), start=(1.0, 5.0, np.pi / 2)), obs_waypoint=1.5)
    obs = task.observe()[0]
    assert obs.shape == (16,) and task.observation_space.shape == (16,)
    assert task.waypoint()[0] == pytest.approx((2.5, 5.0), abs=0.1)
    assert obs[12:14] == pytest.approx((0.0, -1.5), abs=0.1)  # in the robot frame: to its right (it faces +y)
    # a wall across the room with its doorway at the left: the waypoint heads for the doorway,
    # not straight through the wall toward the goal
    wall = MapSpec(name="door", source="<test>", width=10.0, height=10.0, border_walls=True,
                   walls=(Segment(2.5, 5.0, 10.0, 5.0),), cylinders=(), boxes=(), humans=(),
                   robot_starts=(Pose(7.0, 2.0, 0.0),), robot_start_region=None, goals=((7.0, 8.0),), person=None)
    task = make(wall, obs_waypoint=3.0)
    wp = task.waypoint()[0]
    assert wp[0] < 5.0 and wp[1] < 5.0  # toward the doorway (x < 2.5 at y = 5), still below the wall
    # once the path to the goal is shorter than the lookahead: the goal itself
    task.place(0, np.array([7.0, 7.5, 0.0]))
    assert task.waypoint()[0] == pytest.approx((7.0, 8.0))
    with pytest.raises(ValueError, match="obs_waypoint"):
        NavParams(obs_waypoint=0.0)


def test_progress_reward_known_value():
    # Free space (walls farther than l_max): U_rep = 0, so r = k_attr (d_{t-1} - d_t).
    task = make(open_map(goal=(8.0, 5.0), start=(4.0, 5.0, 0.0)), step="fixed", speed="A")
    d0 = task.d_goal()[0]
    _, r, term, trunc, _ = task.step(np.array([[1.0, 0.0]]))  # v = 0.4 m/s, ω = 0 for 0.1 s
    d1 = task.d_goal()[0]
    # accelerating from rest at 1 m/s², five 0.02 s ticks at 0.02, 0.04, ..., 0.10 m/s
    assert d0 - d1 == pytest.approx(sum(0.02 * k * 0.02 for k in range(1, 6)), abs=1e-9)
    assert r[0] == pytest.approx(100.0 * (d0 - d1), abs=1e-9)
    assert not term[0] and not trunc[0]


def test_repulsive_field_known_value():
    # A cylinder r = 0.5 at 1.5 m ahead: the reward drop equals k_rep Σ(1/(c+d_i) − 1/(c+l_max)).
    task = make(open_map(goal=(1.0, 9.0), start=(4.0, 5.0, 0.0), cylinders=[(5.5, 5.0, 0.5)]), step="fixed")
    p = task.params
    d = sector_means(task.scan, 10, 2.0)[0]
    u_rep = p.k_rep * np.sum(1 / (p.c + d) - 1 / (p.c + p.l_max))
    assert u_rep > 0.5
    assert task.potential[0] == pytest.approx(p.k_attr * task.d_goal()[0] + u_rep)


def test_literal_reward_is_recursion_as_printed():
    task = make(open_map(goal=(8.0, 5.0), start=(4.0, 5.0, 0.0)), step="fixed", reward="literal")
    _, r1, *_ = task.step(np.array([[1.0, 0.0]]))
    phi1 = 100 * task.d_goal()[0]
    assert r1[0] == pytest.approx(-phi1)  # r_0 = 0
    _, r2, *_ = task.step(np.array([[1.0, 0.0]]))
    assert r2[0] == pytest.approx(-100 * task.d_goal()[0] - r1[0])


def test_goal_and_crash_rewards():
    task = make(open_map(goal=(1.5, 5.0), start=(1.0, 5.0, 0.0)))
    _, r, term, _, info = task.step(np.array([[-1.0, 0.0]]))
    assert term[0] and info["success"][0] and r[0] == 100.0
    task = make(open_map(goal=(1.0, 9.0), start=(1.0, 5.0, 0.0), cylinders=[(1.9, 5.0, 0.3)]))
    for _ in range(20):
        _, r, term, _, info = task.step(np.array([[1.0, 0.0]]))
        if term[0]:
            break
    assert info["crash"][0] and r[0] == -100.0 and info["d_obs"][0] < 0.4


# ---- step procedures --------------------------------------------------------------------------------
SLOW = sim.SimParams(robot=sim.RobotParams(max_accel_v=0.1))  # a long action: 4.5 s to reach 0.45 m/s


def test_stc_cuts_action_at_goal_while_odometry_drives_through():
    spec = open_map(goal=(1.5, 5.0), start=(1.0, 5.0, 0.0))
    stc = make(spec, sim_params=SLOW, step="stc", speed="C", eps_goal=0.3)
    _, r, term, _, info = stc.step(np.array([[1.0, 0.0]]))
    assert term[0] and info["success"][0] and r[0] == 100.0
    assert info["step_time"][0] < 4.0  # cut mid-action
    assert stc.d_goal()[0] == pytest.approx(0.3, abs=0.01)

    odo = make(spec, sim_params=SLOW, step="odometry", speed="C", eps_goal=0.3)
    _, r, term, _, info = odo.step(np.array([[1.0, 0.0]]))
    assert info["step_time"][0] == pytest.approx(4.5, abs=0.05)  # until |v − 0.75| < ξ
    assert odo.state.robot.pose[0, 0] > 1.5 + 0.3  # drove through the goal region
    assert not term[0] and not info["success"][0]


def test_blocked_robot_stalls_under_odometry_not_under_stc():
    # A slowly accelerating robot 0.9 m (clearance) before the x = 10 wall: it touches the wall at
    # 0.42 m/s, before its odometry comes within ξ of the commanded 0.75 m/s, and stays blocked.
    spec = open_map(goal=(1.0, 9.0), start=(8.8, 5.0, 0.0))
    odo = make(spec, sim_params=SLOW, step="odometry", speed="C")
    for _ in range(10):
        _, _, term, trunc, info = odo.step(np.array([[1.0, 0.0]]))
        if term[0] or trunc[0]:
            break
    # The blocked robot is also in collision when the action finally ends: terminated, and flagged.
    assert info["stall"][0] and info["crash"][0] and term[0] and not trunc[0]
    assert info["step_time"][0] == pytest.approx(30.0, abs=0.03)
    assert info["episode"]["stall"][0] and odo.state.robot.contact[0]
    stc = make(spec, sim_params=SLOW, step="stc", speed="C")
    for _ in range(10):
        _, _, term, trunc, info = stc.step(np.array([[1.0, 0.0]]))
        if term[0] or trunc[0]:
            break
    assert term[0] and info["crash"][0] and not info["stall"][0]


def test_fixed_steps_last_exactly_a_tenth_of_a_second():
    task = make(open_map(), step="fixed", speed="C")
    for a in ([1.0, 0.0], [-1.0, 1.0], [0.3, -0.7]):
        _, _, _, _, info = task.step(np.array([a]))
        assert info["step_time"][0] == pytest.approx(0.1, abs=1e-12)


def test_stc_and_odometry_steps_last_until_velocity_matches():
    task = make(open_map(), step="stc", speed="C")
    _, _, _, _, info = task.step(np.array([[1.0, 0.0]]))  # 0 → 0.75 m/s at 1 m/s²: within ξ after 0.46 s
    assert info["step_time"][0] == pytest.approx(0.46, abs=0.021)
    _, _, _, _, info = task.step(np.array([[1.0, 0.0]]))  # already there: the minimum duration
    assert info["step_time"][0] == pytest.approx(0.1, abs=1e-9)


def test_truncation_after_max_steps_is_not_termination():
    task = make(open_map(goal=(1.0, 9.0), start=(5.0, 5.0, 0.0)), step="fixed", max_steps=3)
    for t in range(3):
        _, _, term, trunc, info = task.step(np.array([[-1.0, 0.0]]))  # stand still
    assert trunc[0] and not term[0]
    assert info["episode"]["steps"][0] == 3 and not info["episode"]["success"][0]
    assert np.all(task.state.robot.cmd[0] == 0.0)  # the last step stops the robot


# ---- VIS -----------------------------------------------------------------------------------------------
def test_vis_bounds_at_0_half_and_end():
    a, d = SPEEDS["A"], SPEEDS["C"]
    assert vis_bounds(a, d, 0, 1000) == pytest.approx([0.0, 0.4, -1.2, 1.2])
    assert vis_bounds(a, d, 500, 1000) == pytest.approx([0.0, 0.575, -1.6, 1.6])
    assert vis_bounds(a, d, 1000, 1000) == pytest.approx([0.0, 0.75, -2.0, 2.0])
    assert vis_bounds(a, d, 5000, 1000) == pytest.approx([0.0, 0.75, -2.0, 2.0])
    assert vis_bounds(a, SPEEDS["D"], 500, 1000) == pytest.approx([0.0, 0.575, -1.2, 1.2])


def test_vis_is_driven_by_the_episode_counter_and_resumes():
    task = make(open_map(), speed="A", speed_to="C", vis_episodes=10, step="fixed", max_steps=1)
    for _ in range(4):
        task.step(np.array([[0.0, 0.0]]))
        task.reset(np.array([0]))
    assert task.episode_count == 5
    assert task.bounds[0] == pytest.approx(vis_bounds(SPEEDS["A"], SPEEDS["C"], 4, 10))
    saved = task.curriculum_state()
    fresh = make(open_map(), speed="A", speed_to="C", vis_episodes=10, step="fixed", max_steps=1)
    fresh.load_curriculum_state(saved)
    fresh.reset(np.array([0]))
    assert fresh.bounds[0] == pytest.approx(vis_bounds(SPEEDS["A"], SPEEDS["C"], 5, 10))
    # the command mapping follows the episode's bounds (Eq. 3.5–3.8)
    assert fresh.commands(np.array([[1.0, -1.0]]))[0] == pytest.approx([fresh.bounds[0, 1], fresh.bounds[0, 2]])


# ---- Gymnasium -----------------------------------------------------------------------------------------
# the following env's default (discrete) interface runs the shipped policy set: tested with it in
# tests/tasks/test_shipped.py; here its continuous interface
KWARGS = {"alongside/Following-v0": {"interface": "continuous"}}


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_check_env_passes(env_id):
    check_env(gym.make(env_id, **KWARGS.get(env_id, {})).unwrapped, skip_render_check=False)


@pytest.mark.parametrize("step", ["stc", "odometry", "fixed"])
def test_vector_env_worlds_equal_single_envs(step):
    venv = gym.make_vec("alongside/Navigation-v0", num_envs=3, vectorization_mode="vector_entry_point", step=step)
    singles = [gym.make("alongside/Navigation-v0", step=step) for _ in range(3)]
    assert assert_vector_equals_singles(venv, singles, seed=10, steps=150) > 0


def test_episode_metrics_are_reported():
    env = gym.make("alongside/Navigation-v0", step="stc", speed="C")
    env.reset(seed=0)
    while True:
        _, _, term, trunc, info = env.step(np.array([1.0, 0.0], np.float32))
        if term or trunc:
            break
    ep = info["episode"]
    assert set(alongside.envs.EPISODE_KEYS) <= set(ep)
    assert ep["crash"] and not ep["success"] and np.isnan(ep["time_to_goal"])
    assert ep["path_length"] > 1.0 and ep["time"] > 1.0 and ep["mean_abs_dv"] == pytest.approx(0.0)


def test_render_rgb_array():
    env = gym.make("alongside/Navigation-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3


def test_bad_parameters_get_clear_errors():
    with pytest.raises(ValueError, match="speed"):
        NavParams(speed="E")
    with pytest.raises(ValueError, match="step"):
        NavParams(step="gazebo")
    with pytest.raises(ValueError, match="reward"):
        NavParams(reward="sparse")
    with pytest.raises(ValueError, match="max_steps"):
        NavParams(max_steps=0)
    with pytest.raises(ValueError, match="no shipped map"):
        gym.make("alongside/Navigation-v0", map="no-such-map")


def test_sb3_sac_trains_unmodified(tmp_path, monkeypatch):
    from stable_baselines3 import SAC

    monkeypatch.setenv("SB3_LOGDIR", str(tmp_path))  # SB3's logger folder, else a new one in /tmp
    env = gym.make("alongside/Navigation-v0")
    model = SAC("MlpPolicy", env, learning_starts=50, batch_size=32, policy_kwargs=dict(net_arch=[32, 32]), seed=0)
    model.learn(total_timesteps=150)
    action, _ = model.predict(env.reset(seed=1)[0], deterministic=True)
    assert env.action_space.contains(action)


def test_bad_actions_and_stepping_before_reset_are_refused():
    env = gym.make("alongside/Navigation-v0").unwrapped
    with pytest.raises(ValueError, match="before reset"):
        env.step(np.zeros(2, np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.array([np.nan, 0.0], np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, np.float32))
    venv = NavigationVectorEnv(num_envs=3)
    with pytest.raises(ValueError, match="before reset"):
        venv.step(np.zeros((3, 2)))
    venv.reset(seed=0)
    bad = np.zeros((3, 2))
    bad[1, 0] = np.inf
    with pytest.raises(ValueError, match=r"world\(s\) \[1\]"):
        venv.step(bad)
    obs, reward, *_ = venv.step(np.zeros((3, 2)))  # the refused step changed nothing
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))
