"""Attending env (thesis ch. 4): the reward maths at known poses, observation, collisions and
episode metrics, starts, Gymnasium conformance, and scripted controllers ranked by the reward."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from alongside.envs.attending import (
    ATTEND_EPISODE_KEYS,
    AttendingEnv,
    AttendingTask,
    AttendingVectorEnv,
    AttendParams,
    angular_profile,
    orientation_reward,
    position_reward,
    radial_profile,
    to_frame,
    wrap_angle,
)
from alongside import sim
from alongside.envs.core import EPISODE_KEYS
from alongside.sim.maps import Cylinder, HumanSpec, MapSpec, Pose, PoseRegion
from tests.envs.helpers import assert_vector_equals_singles

DEG = np.pi / 180
LEFT, RIGHT, BEHIND, FRONT = (0.0, 1.0), (0.0, -1.0), (-1.0, 0.0), (1.0, 0.0)  # person frame, m


def person_map(start=(7.0, 10.0, 0.0), region=None, cylinders=()):
    """20 m open world, person at (10, 10) facing +x, one fixed robot start (or a region)."""
    return MapSpec(name="test", source="<test>", width=20.0, height=20.0, border_walls=True, walls=(),
                   cylinders=tuple(Cylinder(*c) for c in cylinders), boxes=(), humans=(),
                   robot_starts=() if region else (Pose(*start),), robot_start_region=region, goals=(),
                   person=HumanSpec(10.0, 10.0, 0.0))


def make(start=(7.0, 10.0, 0.0), batch=1, **kw):
    task = AttendingTask(num_worlds=batch, map=person_map(start), **kw)
    task.reset(np.arange(batch))
    return task


def r_pos(points, side="both"):
    return position_reward(np.asarray(points, float), AttendParams(side=side))


def ring(phi_deg, rho=1.0):
    phi = np.asarray(phi_deg, float) * DEG
    return np.stack([rho * np.cos(phi), rho * np.sin(phi)], -1)


# ---- frames ------------------------------------------------------------------------------------
def test_wrap_angle_is_half_open_at_minus_pi():
    assert wrap_angle(np.array([np.pi, -np.pi, 3 * np.pi, 0.5, -0.5 - 2 * np.pi])) == pytest.approx(
        [np.pi, np.pi, np.pi, 0.5, -0.5])


def test_to_frame_known_values():
    # a pose at (10, 10) facing +y: the world point (10, 12) is 2 m ahead, (9, 10) 1 m to its left
    pose = np.array([10.0, 10.0, np.pi / 2])
    assert to_frame(np.array([[10.0, 12.0], [9.0, 10.0]]), pose) == pytest.approx(np.array([[2.0, 0.0], [0.0, 1.0]]))


# ---- position reward -----------------------------------------------------------------------------
def test_angular_profile_knots():
    phi = np.array([90, 180, -90, 0, 45, -45, 67.5]) * DEG
    assert angular_profile(phi, "both") == pytest.approx([1, -0.5, 1, -1, -1, -1, 0])
    assert angular_profile(phi, "left") == pytest.approx([1, -0.5, -0.75, -1, -1, -1, 0])
    assert angular_profile(phi, "right") == pytest.approx([-0.75, -0.5, 1, -1, -1, -1, -0.875])
    assert angular_profile(np.array([135, -135]) * DEG, "left") == pytest.approx([0.25, -0.625])


def test_radial_profile_known_values():
    # outward: steeply to 0 within 0.5 m, then gently to −1 at 4 m; inward it reaches −1 at
    # 0.65 m, where the laser reads a collision with the person
    assert radial_profile(np.array([1.0, 1.25, 1.5, 3.25, 5.0, 9.0, 0.825, 0.65, 0.5, 0.0])) == pytest.approx(
        [1, 0.5, 0, -0.5, -1, -1, 0, -1, -1, -1], abs=1e-12)


def test_position_reward_at_known_poses():
    for side in ("left", "right", "both"):
        assert r_pos([BEHIND], side)[0] == pytest.approx(-0.125)
        assert r_pos([FRONT], side)[0] == pytest.approx(-0.5)
    assert r_pos([LEFT, RIGHT], "both") == pytest.approx([1.0, 1.0])
    assert r_pos([LEFT, RIGHT], "left") == pytest.approx([1.0, -0.3125])
    assert r_pos([LEFT, RIGHT], "right") == pytest.approx([-0.3125, 1.0])
    assert r_pos([(-3.25, 0.0)], "both")[0] == pytest.approx(-0.5)  # 2.25 m behind the ring: k = −0.5, h = −0.5


def test_position_reward_ordering_and_bounds_over_a_grid():
    g = np.linspace(-6, 6, 241)
    pts = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    for side, spots in (("both", [LEFT, RIGHT]), ("left", [LEFT]), ("right", [RIGHT])):
        r = r_pos(pts, side)
        assert r.min() >= -1.0 and r.max() <= 1.0 and r.min() == pytest.approx(-1.0)
        # the maximum 1 is reached only at the rewarded spot(s)
        best = pts[r > 1 - 1e-9]
        assert len(best) == len(spots) and {tuple(np.round(b, 6)) for b in best} == set(spots)
        # the U: along the half-ring behind, r rises from directly behind toward the spot(s)
        for s in ([+1] if side == "left" else [-1] if side == "right" else [+1, -1]):
            u = r_pos(ring(s * np.linspace(180, 90, 37)), side)
            assert np.all(np.diff(u) > 0)
        # in front of the person (45° or more ahead of the spots' line), anywhere, lower than anywhere on the U
        u_min = r_pos(ring(np.linspace(90, 270, 181)), side).min()
        front = pts[np.abs(np.arctan2(pts[:, 1], pts[:, 0])) <= 45 * DEG]
        assert r_pos(front, side).max() < u_min


def test_position_reward_symmetry():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-5, 5, (500, 2))
    mirror = pts * [1, -1]
    assert r_pos(pts, "both") == pytest.approx(r_pos(mirror, "both"))
    assert r_pos(pts, "left") == pytest.approx(r_pos(mirror, "right"))


def test_one_sided_reward_does_not_pay_for_the_other_spot():
    # for side "left" the right spot earns less than standing directly behind (the U's low end)
    assert r_pos([RIGHT], "left")[0] < r_pos([BEHIND], "left")[0] < r_pos([LEFT], "left")[0]
    # and going round the back from the right spot to the left one only ever gains
    u = r_pos(ring(np.linspace(-90, -270, 73)), "left")
    assert np.all(np.diff(u) > 0)


# ---- orientation reward --------------------------------------------------------------------------
def test_orientation_reward_known_values():
    a = np.array([0.0, 5, -10, 95, -95, 180, -180]) * DEG
    assert orientation_reward(a, 10 * DEG) == pytest.approx([1, 1, 1, 0, 0, -1, -1])
    r = orientation_reward(np.linspace(0, np.pi, 200))
    assert np.all(np.diff(r) <= 0) and r.max() == 1.0 and r.min() == pytest.approx(-1.0)
    assert orientation_reward(np.array([11 * DEG]))[0] < 1.0  # falls right after ε


# ---- observation and reward inside the env -------------------------------------------------------
def test_observation_layout_at_a_known_pose():
    task = make(start=(10.0, 9.0, np.pi / 2))  # 1 m right of the person, facing +y (his left)
    obs = task.observe()[0]
    assert obs.shape == (667,) and obs.dtype == np.float32
    assert obs[:662] == pytest.approx(task.scan[0])
    assert obs[662:664] == pytest.approx((1.0, 0.0))  # the person is 1 m straight ahead
    assert obs[664:666] == pytest.approx((0.0, 0.0))  # previous command: 0 at reset
    assert obs[666] == pytest.approx(-np.pi / 2)  # his heading is 90° clockwise of the robot's
    assert task.observation_space.contains(obs)
    assert obs[331] == pytest.approx(0.75, abs=1e-3)  # the middle beam hits his disc 0.75 m ahead


def test_reward_at_the_spot_is_the_maximum():
    task = make(start=(10.0, 11.0, 0.0), step="fixed", side="left")  # at the left spot, his heading
    _, r, term, trunc, info = task.step(np.zeros((1, 2)))  # v = ω = 0
    assert r[0] == pytest.approx(2.0) and not term[0] and not trunc[0]
    assert info["at_left"][0] and info["success"][0] and info["d_spot_left"][0] == pytest.approx(0.0)
    assert info["d_spot_right"][0] == pytest.approx(2.0) and info["alpha"][0] == pytest.approx(0.0)
    task = make(start=(9.0, 10.0, np.pi), step="fixed")  # directly behind, facing away from his heading
    _, r, *_ = task.step(np.zeros((1, 2)))
    assert r[0] == pytest.approx(-0.125 - 1.0)


def test_action_mapping_is_linear_to_the_bounds():
    task = make()
    assert task.commands(np.array([[1.0, -1.0]]))[0] == pytest.approx([0.75, -1.2])
    assert task.commands(np.array([[-1.0, 0.5]]))[0] == pytest.approx([-0.75, 0.6])
    assert task.commands(np.array([[3.0, 0.0]]))[0] == pytest.approx([0.75, 0.0])  # clipped


def test_driving_into_the_person_is_a_terminal_collision():
    task = make(start=(8.0, 10.0, 0.0))  # 2 m behind him, facing him
    for _ in range(100):
        _, r, term, trunc, info = task.step(np.array([[1.0, 0.0]]))
        if term[0] or trunc[0]:
            break
    assert term[0] and not trunc[0] and r[0] == -500.0
    assert info["crash"][0] and info["hit_person"][0] and info["d_obs"][0] < 0.4
    ep = info["episode"]
    assert ep["collision"][0] and ep["hit_person"][0] and not ep["success_left"][0] and not ep["success"][0]
    assert 10.0 - task.state.robot.pose[0, 0] == pytest.approx(0.65, abs=0.02)  # cut at ε_obs + his radius


def test_backing_into_the_person_is_caught_by_contact():
    # the laser does not see behind the robot: the body contact ends the episode
    task = make(start=(8.0, 10.0, np.pi))  # facing away from him
    for _ in range(100):
        _, r, term, _, info = task.step(np.array([[-1.0, 0.0]]))
        if term[0]:
            break
    assert term[0] and r[0] == -500.0 and info["hit_person"][0] and task.state.robot.contact[0]


def test_a_wall_collision_is_not_hitting_the_person():
    task = make(start=(1.0, 10.0, np.pi))  # 1 m from the x = 0 wall, facing it
    for _ in range(100):
        _, r, term, _, info = task.step(np.array([[1.0, 0.0]]))
        if term[0]:
            break
    assert term[0] and r[0] == -500.0 and info["crash"][0] and not info["hit_person"][0]


def test_obstacle_cost_charges_near_a_body_and_nowhere_else():
    # at the left spot, a pillar (r 0.2) straight ahead: its surface 0.55 m away, the person 0.75 m
    def reward(**kw):
        task = AttendingTask(num_worlds=1, map=person_map((10.0, 11.0, 0.0), cylinders=[(10.75, 11.0, 0.2)]),
                             step="fixed", side="left", **kw)
        task.reset(np.arange(1))
        _, r, term, _, info = task.step(np.zeros((1, 2)))
        assert not term[0] and info["d_obs"][0] == pytest.approx(0.55, abs=0.01)
        return r[0]

    base = reward()
    assert base == pytest.approx(2.0)  # the thesis' reward: the pillar costs nothing
    assert reward(obstacle_cost=1.0, obstacle_margin=0.7) == pytest.approx(base - (0.7 - 0.55) / 0.3, abs=0.03)
    assert reward(obstacle_cost=1.0, obstacle_margin=0.5) == pytest.approx(base)  # beyond the margin: free
    # the person himself, 0.75 m away at the spot, is beyond the default margin
    task = make(start=(10.0, 11.0, 0.0), step="fixed", side="left", obstacle_cost=1.0)
    assert task.step(np.zeros((1, 2)))[1][0] == pytest.approx(2.0)
    with pytest.raises(ValueError, match="obstacle_margin"):
        AttendParams(obstacle_cost=1.0, obstacle_margin=0.3)
    with pytest.raises(ValueError, match="obstacle_cost"):
        AttendParams(obstacle_cost=-1.0)


def test_progress_reward_is_the_shortest_path_gain_round_the_person():
    # 2 m straight behind him: the path to his left spot goes round him, longer than the line
    task = make(start=(8.0, 10.0, 0.0), step="fixed", side="left", k_progress=10.0)
    plain = make(start=(8.0, 10.0, 0.0), step="fixed", side="left")
    before = task.phi[0]
    assert before > float(np.hypot(2.0, 1.0)) + 0.05
    _, r, *_ = task.step(np.array([[1.0, 0.0]]))
    _, r0, *_ = plain.step(np.array([[1.0, 0.0]]))
    gain = before - task.phi[0]
    assert gain > 0 and r[0] == pytest.approx(r0[0] + 10.0 * gain)
    with pytest.raises(ValueError, match="k_progress"):
        AttendParams(k_progress=1.0, side="both")


def test_waypoint_leads_round_the_person_to_the_spot():
    # 2 m straight behind him: the planned path to his left spot bends left round him, so the
    # waypoint 1.5 m on lies left of the straight line through him, at about 1.5 m of path
    task = make(start=(8.0, 10.0, 0.0), step="fixed", side="left", obs_waypoint=1.5)
    obs = task.observe()[0]
    assert obs.shape == (669,) and task.observation_space.shape == (669,)
    np.testing.assert_allclose(obs[:667], make(start=(8.0, 10.0, 0.0), step="fixed", side="left").observe()[0])
    wx, wy = obs[667:]
    assert wy > 0.2 and 1.0 < np.hypot(wx, wy) < 1.6  # robot frame: ahead and to the left
    # near the spot the waypoint is the spot itself
    near = make(start=(9.6, 11.0, 0.0), step="fixed", side="left", obs_waypoint=1.5)
    np.testing.assert_allclose(near.observe()[0, 667:], [0.4, 0.0], atol=1e-5)
    # a walking person: this far along the straight line to his spot
    walk = make(start=(8.0, 10.0, 0.0), step="fixed", side="left", obs_waypoint=1.5)
    walk.state.humans.kind[:, 0] = sim.HUMAN_PATH
    np.testing.assert_allclose(walk.observe()[0, 667:], 1.5 * np.array([2.0, 1.0]) / np.sqrt(5.0), atol=1e-5)
    with pytest.raises(ValueError, match="obs_waypoint"):
        AttendParams(obs_waypoint=1.5, side="both")
    with pytest.raises(ValueError, match="obs_waypoint"):
        AttendParams(obs_waypoint=0.0, side="left")


def test_person_velocity_is_his_displacement_over_the_step_in_the_robot_frame():
    task = make(start=(7.0, 10.0, np.pi / 2), step="fixed", obs_person_velocity=True)
    assert task.observe().shape == (1, 669) and np.all(task.observe()[0, 667:] == 0)  # 0 after a reset
    task.state.humans.pose[0, 0, :2] += (0.05, 0.0)  # he moves 0.05 m along +x during the step
    obs, *_ = task.step(np.zeros((1, 2)))
    dt = task.time[0]
    assert dt > 0
    # world (0.05 / dt, 0) seen from a robot facing +y: straight to its right
    np.testing.assert_allclose(obs[0, 667:], [0.0, -0.05 / dt], atol=1e-4)
    obs, *_ = task.step(np.zeros((1, 2)))  # standing again
    np.testing.assert_allclose(obs[0, 667:], [0.0, 0.0], atol=1e-6)


def test_spot_bonus_pays_each_step_at_the_rewarded_spot_only():
    def reward(start, side="left", **kw):
        task = make(start=start, step="fixed", side=side, **kw)
        return task.step(np.zeros((1, 2)))[1][0]

    at_left, short, at_right = (10.0, 11.0, 0.0), (9.4, 11.0, 0.0), (10.0, 9.0, 0.0)  # 0.6 m behind: short
    assert reward(at_left, spot_bonus=2.0) == pytest.approx(reward(at_left) + 2.0)
    assert reward(short, spot_bonus=2.0) == pytest.approx(reward(short))
    assert reward(at_right, spot_bonus=2.0) == pytest.approx(reward(at_right))  # not the rewarded side
    for start in (at_left, at_right):  # the symmetric reward rewards both spots, and so does the bonus
        assert reward(start, "both", spot_bonus=2.0) == pytest.approx(reward(start, "both") + 2.0)


def test_reward_radius_pays_the_thesis_reward_near_the_spot_only():
    def reward(start, **kw):
        task = make(start=start, step="fixed", side="left", **kw)
        return task.step(np.zeros((1, 2)))[1][0]

    near, far = (9.4, 11.0, 0.0), (7.0, 10.0, 0.0)  # 0.6 m and 3.2 m from the left spot
    assert reward(near, reward_radius=1.0) == pytest.approx(reward(near)) and reward(near) != 0
    assert reward(far, reward_radius=1.0) == 0.0 and reward(far) != 0
    with pytest.raises(ValueError, match="reward_radius"):
        AttendParams(reward_radius=1.0, side="both")


def test_mask_person_hides_his_returns_from_the_observation_only():
    # 2 m behind him, a pillar 2 m to the robot's left: masked, his beams read range_max, the pillar's stay
    task = AttendingTask(num_worlds=1, map=person_map((8.0, 10.0, 0.0), cylinders=[(8.0, 12.0, 0.3)]),
                         mask_person=True)
    task.reset(np.arange(1))
    obs, scan = task.observe()[0, :662], task.scan[0]
    mid = 331
    assert scan[mid] == pytest.approx(1.75, abs=1e-3) and obs[mid] == pytest.approx(task.sim_params.laser.range_max)
    changed = np.nonzero(obs != scan)[0]
    assert 0 < len(changed) < 60 and abs(changed.mean() - mid) < 2  # a narrow fan straight ahead
    assert np.isclose(obs.min(), 1.7, atol=0.05)  # the pillar's surface, 2 − 0.3 m away, is kept
    # driving into him is still a collision (the real scan decides)
    for _ in range(100):
        _, r, term, _, info = task.step(np.array([[1.0, 0.0]]))
        if term[0]:
            break
    assert term[0] and info["hit_person"][0]


def test_truncation_and_episode_metrics_at_the_spot():
    task = make(start=(9.5, 11.0, 0.0), step="fixed", max_steps=40)  # 0.5 m behind the left spot
    infos = []
    while task.state.robot.pose[0, 0] < 9.95:
        _, _, term, trunc, info = task.step(np.array([[0.25 / 0.75, 0.0]]))  # 0.25 m/s ahead
        infos.append(info)
    first = next(i for i, inf in enumerate(infos) if inf["at_left"][0])
    assert infos[first]["d_spot_left"][0] < 0.3 <= infos[first - 1]["d_spot_left"][0]
    while not (term[0] or trunc[0]):
        _, _, term, trunc, info = task.step(np.zeros((1, 2)))
    assert trunc[0] and not term[0]
    ep = info["episode"]
    assert set(ATTEND_EPISODE_KEYS) <= set(ep) and set(EPISODE_KEYS) <= set(ep)
    assert ep["success_left"][0] and not ep["success_right"][0] and ep["success"][0] and not ep["collision"][0]
    assert ep["time_to_spot"][0] == pytest.approx(0.1 * (first + 1))
    assert ep["time_to_goal"][0] == ep["time_to_spot"][0] and ep["d_spot"][0] < 0.3
    assert ep["steps"][0] == 40


def test_time_to_spot_is_nan_when_never_there():
    task = make(step="fixed", max_steps=3, side="right")
    for _ in range(3):
        _, _, _, trunc, info = task.step(np.zeros((1, 2)))
    assert trunc[0] and np.isnan(info["episode"]["time_to_spot"][0]) and not info["episode"]["success"][0]


# ---- starts --------------------------------------------------------------------------------------
def test_starts_come_from_the_region_behind_the_person():
    task = AttendingTask(num_worlds=64)
    task.seed(list(range(64)))
    task.reset(np.arange(64))
    pose = task.state.robot.pose
    assert np.all((6.0 <= pose[:, 0]) & (pose[:, 0] <= 8.5) & (8.0 <= pose[:, 1]) & (pose[:, 1] <= 12.0))
    assert np.all(np.abs(pose[:, 2]) <= 30 * DEG + 1e-12)
    assert np.all(task.robot_in_person_frame()[:, 0] < -1.4)  # all behind him


def test_starts_too_close_to_a_body_are_redrawn():
    region = PoseRegion((6.0, 8.5), (8.0, 12.0), (0.0, 0.0))
    spec = person_map(region=region, cylinders=[(7.25, 10.0, 0.3)])  # a post in the middle of the region
    task = AttendingTask(num_worlds=200, map=spec)
    task.seed(list(range(200)))
    task.reset(np.arange(200))
    gap = np.hypot(*(task.state.robot.pose[:, :2] - [7.25, 10.0]).T) - 0.3 - 0.3
    assert gap.min() >= 0.2 - 1e-9
    crowded = person_map(region=PoseRegion((7.0, 7.5), (9.8, 10.2), (0.0, 0.0)), cylinders=[(7.25, 10.0, 0.6)])
    with pytest.raises(RuntimeError, match="start_clearance"):
        AttendingTask(map=crowded).reset(np.array([0]))


# ---- Gymnasium -----------------------------------------------------------------------------------
@pytest.mark.filterwarnings("ignore:.*not having a spec")  # made directly, not through gym.make
@pytest.mark.parametrize("kw", [{}, {"side": "left", "smoothing": "fixed"}])
def test_check_env_passes(kw):
    check_env(AttendingEnv(render_mode="rgb_array", **kw), skip_render_check=False)


def test_render_rgb_array():
    env = AttendingEnv(render_mode="rgb_array", side="right")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3


def test_vector_env_worlds_equal_single_envs():
    venv = AttendingVectorEnv(num_envs=3, max_steps=40)
    singles = [AttendingEnv(max_steps=40) for _ in range(3)]
    assert assert_vector_equals_singles(venv, singles, seed=5, steps=90) >= 3


def test_bad_parameters_get_clear_errors():
    with pytest.raises(ValueError, match="side"):
        AttendParams(side="behind")
    with pytest.raises(ValueError, match="step"):
        AttendParams(step="gazebo")
    with pytest.raises(ValueError, match="smoothing"):
        AttendParams(smoothing="cai")
    with pytest.raises(ValueError, match="collision_penalty"):
        AttendParams(collision_penalty=500.0)
    with pytest.raises(ValueError, match="v_min < v_max"):
        AttendParams(v_min=1.0)
    with pytest.raises(ValueError, match="behind_reward"):
        AttendParams(other_side_reward=0.5)
    with pytest.raises(ValueError, match="spot_offset"):
        AttendingTask(spot_offset=0.6)  # a robot at the spot would be in collision
    no_person = MapSpec(**{**person_map().__dict__, "person": None})
    with pytest.raises(ValueError, match="person"):
        AttendingTask(map=no_person)


# ---- scripted controllers: the reward ranks the behaviours it should ------------------------------
def _goto(obs, q, settle):
    """Drive to the person-frame point q read from the observation; at q turn to his heading."""
    p, a = obs[662:664].astype(float), float(obs[666])
    ex, ey = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    s = p + q[0] * ex + q[1] * ey  # q in the robot frame
    rho, beta = np.hypot(*s), np.arctan2(s[1], s[0])
    v, w = (0.0, 1.5 * a) if settle and rho < 0.08 else (min(0.5, 0.8 * rho) * max(np.cos(beta), 0.0), 2.0 * beta)
    return np.array([np.clip(v / 0.75, -1, 1), np.clip(w / 1.2, -1, 1)], np.float32), -p @ ex, -p @ ey


def _spot_controller(side):
    """Go 1 m behind the spot, then forward onto it (so as not to cut past the person)."""
    state = {"stage": 0}

    def act(obs):
        a, x, y = _goto(obs, (-1.0, side), settle=False)
        if state["stage"] == 0 and (np.hypot(x + 1.0, y - side) < 0.3 or (x < -0.3 and side * y > 0.8)):
            state["stage"] = 1
        return a if state["stage"] == 0 else _goto(obs, (0.0, side), settle=True)[0]
    return act


def _behind_controller(obs):
    return _goto(obs, (-1.0, 0.0), settle=True)[0]


def _episode(act, side, seed):
    env = AttendingEnv(side=side, max_steps=1000)
    obs, _ = env.reset(seed=seed)
    while True:
        obs, _, term, trunc, info = env.step(act(obs))
        if term or trunc:
            return info["episode"]


@pytest.mark.parametrize("seed", [0, 1])
def test_reaching_the_rewarded_spot_beats_stopping_behind(seed):
    left = _episode(_spot_controller(+1), "left", seed)
    behind = _episode(_behind_controller, "left", seed)
    wrong = _episode(_spot_controller(-1), "left", seed)
    assert left["success_left"] and not left["collision"] and left["time_to_spot"] < 15.0
    assert wrong["success_right"] and not wrong["success"] and np.isnan(wrong["time_to_spot"])
    # 1,000 steps: ~2 per step at the spot, 0.875 directly behind, 0.6875 at the wrong spot
    assert left["return"] > behind["return"] + 300
    assert behind["return"] > wrong["return"] + 50
    both_l, both_r = _episode(_spot_controller(+1), "both", seed), _episode(_spot_controller(-1), "both", seed)
    assert min(both_l["return"], both_r["return"]) > _episode(_behind_controller, "both", seed)["return"] + 300


# ---- docs ----------------------------------------------------------------------------------------
def test_reward_plots_are_drawn(tmp_path):
    import importlib.util
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "scripts" / "plot_rewards.py"
    spec = importlib.util.spec_from_file_location("plot_rewards", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--out", str(tmp_path)]) == 0
    names = {"position_both.png", "position_left.png", "position_right.png", "orientation.png", "wsas.png"}
    assert {f.name for f in tmp_path.iterdir()} == names
