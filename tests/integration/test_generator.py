"""The action generator (thesis Fig. 5.2–5.3): state conversions against the sub-tasks' own
observations, every branch of the action adjustment at known values, each output in its own
range, and one batched call per sub-policy per step."""

import numpy as np
import pytest

from alongside.envs.navigation import SPEEDS, NavigationTask
from alongside.integration import (
    LEFT,
    NAV,
    RIGHT,
    ActionGenerator,
    FollowingTask,
    GeneratorParams,
    SubPolicies,
    adjust_action,
    admissible,
    executed_choice,
    robot_side,
    sigma_att,
    sigma_nav,
    smoothing_mask,
)
from alongside.sim.maps import Cylinder, HumanSpec, MapSpec, Pose
from tests.integration.controllers import N_BEAMS

K1, K2 = np.array([0.3, 0.1]), np.array([0.7, 0.9])


def scene(start=(5.0, 9.0, 0.3)):
    return MapSpec(name="scene", source="<test>", width=16.0, height=16.0, border_walls=True, walls=(),
                   cylinders=(Cylinder(8.0, 8.0, 0.5), Cylinder(4.0, 11.0, 0.4)), boxes=(), humans=(),
                   robot_starts=(Pose(*start),), robot_start_region=None, goals=((11.0, 8.0),),
                   person=HumanSpec(11.0, 8.0, 0.0))


class Constant:
    """A policy that always answers the same normalised action, counting its calls."""

    def __init__(self, action):
        self.action, self.calls = np.asarray(action, np.float32), []

    def act(self, obs, deterministic=False):
        self.calls.append(np.asarray(obs).shape)
        return np.tile(self.action, (len(obs), 1))


def constant_set(left=(0.0, 0.0), nav=(0.0, 0.0), right=(0.0, 0.0)):
    return SubPolicies(left=Constant(left), nav=Constant(nav), right=Constant(right),
                       nav_bounds=SPEEDS["D"].as_array(), att_bounds=np.array([-0.75, 0.75, -1.2, 1.2]))


# ---- state conversion ---------------------------------------------------------------------------
def test_sigma_nav_is_the_navigation_observation_with_the_person_as_goal():
    follow = FollowingTask(num_worlds=1, map=scene(), interface="continuous")
    follow.reset(np.array([0]))
    follow.prev_cmd[:] = (0.4, -0.3)
    nav = NavigationTask(num_worlds=1, map=scene())
    nav.reset(np.array([0]))
    nav.goal[0] = follow.person_pose[0, :2]
    nav.prev_cmd[:] = (0.4, -0.3)
    assert np.allclose(sigma_nav(follow.union_state()), nav.observe(), atol=1e-6)


def test_sigma_nav_caps_the_goal_distance_keeping_its_direction():
    u = np.zeros((2, N_BEAMS + 5), np.float32)
    u[:, :N_BEAMS] = 1.0
    u[0, N_BEAMS:N_BEAMS + 2] = (12.0, -16.0)  # 20 m off
    u[1, N_BEAMS:N_BEAMS + 2] = (3.0, 4.0)  # 5 m off: unchanged
    nav = sigma_nav(u, goal_clip=8.0)
    assert nav[0, 10:12] == pytest.approx([4.8, -6.4])
    assert nav[1, 10:12] == pytest.approx([3.0, 4.0])


def test_sigma_att_is_the_union_state_and_checks_its_width():
    u = np.random.default_rng(0).uniform(0, 5, (3, N_BEAMS + 5)).astype(np.float32)
    assert np.array_equal(sigma_att(u), u)
    with pytest.raises(ValueError, match="union state"):
        sigma_att(u[:, :4])


# ---- Fig. 5.3: every branch ---------------------------------------------------------------------
CANDS = np.array([[[0.5, 1.0], [0.7, -0.5], [-0.2, 0.8]]] * 4)  # (left, nav, right) per world
PREV = np.array([[0.1, 0.2]] * 4)


@pytest.mark.parametrize("variant, idx, d, smoothed", [
    ("proposed", LEFT, 5.0, True),     # an attending policy chosen: smooth
    ("proposed", RIGHT, 5.0, True),
    ("proposed", NAV, 1.5, True),      # navigation chosen but the person within ξ = 2 m: smooth
    ("proposed", NAV, 2.5, False),     # navigation far from the person: as the policy says
    ("proposed", NAV, 2.0, False),     # ξ itself is outside ("d_tgt < ξ")
    ("full", NAV, 5.0, True),          # full: always
    ("full", LEFT, 0.5, True),
    ("half", NAV, 1.0, False),         # half: attending choices only, whatever the distance
    ("half", RIGHT, 5.0, True),
])
def test_adjustment_branches(variant, idx, d, smoothed):
    p = GeneratorParams(variant=variant)
    a = adjust_action(CANDS[:1], np.array([idx]), PREV[:1], np.array([d]), p)[0]
    chosen = CANDS[0, idx]
    want = K1 * chosen + K2 * PREV[0] if smoothed else chosen
    assert a == pytest.approx(want)
    assert smoothing_mask(np.array([idx]), np.array([d]), p)[0] == smoothed


@pytest.mark.parametrize("nav_beyond, same", [(2.0, True), (3.0, True), (1.0, False), (None, False)])
def test_half_smoothing_is_the_proposed_one_when_navigation_acts_only_beyond_xi(nav_beyond, same):
    """Table 5.2's half smoothing differs from the proposed one only for navigation within ξ:
    with navigation's domain at ξ or beyond, every choice executes and is smoothed alike (the
    report trains no half row then); with a nearer domain or none they differ."""
    rng = np.random.default_rng(5)
    n = 20_000
    union = np.zeros((n, 4 + 5))
    union[:, 4:6] = rng.uniform(-6.0, 6.0, (n, 2))  # the person in the robot frame
    union[:, 8] = rng.uniform(-np.pi, np.pi, n)  # his heading
    d = np.hypot(union[:, 4], union[:, 5])
    idx = rng.integers(0, 3, n)
    cands, prev = rng.uniform(-1.0, 1.0, (n, 3, 2)), rng.uniform(-1.0, 1.0, (n, 2))
    out = {}
    for variant in ("proposed", "half"):
        p = GeneratorParams(variant=variant, attend_within=4.0, nav_beyond=nav_beyond, own_side_within=2.0)
        acted = executed_choice(idx, d, p, union)
        out[variant] = adjust_action(cands, acted, prev, d, p)
    assert np.array_equal(out["proposed"], out["half"]) == same


def test_adjustment_is_per_world():
    idx = np.array([LEFT, NAV, NAV, RIGHT])
    d = np.array([5.0, 5.0, 1.0, 0.8])
    a = adjust_action(CANDS, idx, PREV, d, GeneratorParams())
    assert a[0] == pytest.approx(K1 * CANDS[0, 0] + K2 * PREV[0])
    assert a[1] == pytest.approx(CANDS[1, 1])
    assert a[2] == pytest.approx(K1 * CANDS[2, 1] + K2 * PREV[2])
    assert a[3] == pytest.approx(K1 * CANDS[3, 2] + K2 * PREV[3])


def test_generator_params_are_checked():
    with pytest.raises(ValueError, match="variant"):
        GeneratorParams(variant="quarter")
    with pytest.raises(ValueError, match="k1"):
        GeneratorParams(k1=(1.3, 0.1))
    with pytest.raises(ValueError, match="xi"):
        GeneratorParams(xi=float("nan"))
    with pytest.raises(ValueError, match="attend_within"):
        GeneratorParams(attend_within=0.0)
    with pytest.raises(ValueError, match="nav_beyond"):
        GeneratorParams(attend_within=2.0, nav_beyond=3.0)


# ---- the attending policies' domain (attend_within) -----------------------------------------------
def test_attending_beyond_its_domain_runs_navigation():
    idx = np.array([LEFT, RIGHT, NAV, LEFT, RIGHT])
    d = np.array([5.0, 4.1, 9.0, 4.0, 1.0])
    np.testing.assert_array_equal(executed_choice(idx, d, GeneratorParams()), idx)  # thesis: any policy anywhere
    np.testing.assert_array_equal(executed_choice(idx, d, GeneratorParams(attend_within=4.0)),
                                  [NAV, NAV, NAV, LEFT, RIGHT])
    # the command is navigation's, unsmoothed beyond ξ, and the choice counted is the one that acted
    a = adjust_action(CANDS[:1], executed_choice(idx[:1], d[:1], GeneratorParams(attend_within=4.0)), PREV[:1], d[:1],
                      GeneratorParams(attend_within=4.0))
    assert a[0] == pytest.approx(CANDS[0, NAV])
    # navigation within nav_beyond: the attending policy of the robot's side acts
    union = np.zeros((2, N_BEAMS + 5), np.float32)
    union[:, N_BEAMS:N_BEAMS + 2] = [[0.0, -1.0], [0.0, 1.0]]  # the person on the robot's right, then left
    np.testing.assert_array_equal(robot_side(union), [LEFT, RIGHT])  # facing the same way: the robot is on his left
    np.testing.assert_array_equal(executed_choice(np.array([NAV, NAV]), np.array([1.0, 3.0]),
                                                  GeneratorParams(nav_beyond=2.0), union), [LEFT, NAV])
    with pytest.raises(ValueError, match="union"):
        executed_choice(np.array([NAV]), np.array([1.0]), GeneratorParams(nav_beyond=2.0))
    mask = admissible(np.array([1.0, 3.0, 5.0]), GeneratorParams(attend_within=4.0, nav_beyond=2.0))
    np.testing.assert_array_equal(mask, [[True, False, True], [True, True, True], [False, True, False]])
    import torch

    assert admissible(torch.tensor([5.0]), GeneratorParams(attend_within=4.0)).tolist() == [[False, True, False]]
    sub = constant_set(left=(0.0, 1.0), nav=(1.0, 0.0))
    task = FollowingTask(num_worlds=1, map=scene(), policies=sub, attend_within=1.0)
    task.reset(np.array([0]))
    task.step(np.array([LEFT]))
    assert task.d_person()[0] > 1.0 and task.choice[0] == NAV
    assert task.prev_cmd[0] == pytest.approx([0.75, 0.0])


# ---- the robot's own side near the person (own_side_within) ----------------------------------------
def test_near_the_person_only_the_robots_side_attends():
    union = np.zeros((4, N_BEAMS + 5), np.float32)
    # person ahead on the robot's right (robot on his left), on its left (robot on his right); α = 0
    union[:, N_BEAMS:N_BEAMS + 2] = [[0.0, -1.0], [0.0, 1.0], [0.0, -3.0], [0.0, 3.0]]
    d = np.hypot(union[:, N_BEAMS], union[:, N_BEAMS + 1]).astype(np.float64)
    side = robot_side(union)
    np.testing.assert_array_equal(side, [LEFT, RIGHT, LEFT, RIGHT])
    gp = GeneratorParams(own_side_within=2.0)
    # within 2 m the other side's policy is not admissible; beyond it both are
    np.testing.assert_array_equal(admissible(d, gp, side), [[True, True, False], [False, True, True],
                                                            [True, True, True], [True, True, True]])
    with pytest.raises(ValueError, match="side"):
        admissible(d, gp)
    # the other side chosen within 2 m runs the robot's own side; beyond it the choice itself
    np.testing.assert_array_equal(executed_choice(np.array([RIGHT, LEFT, RIGHT, LEFT]), d, gp, union),
                                  [LEFT, RIGHT, RIGHT, LEFT])
    np.testing.assert_array_equal(executed_choice(np.array([NAV] * 4), d, gp, union), [NAV] * 4)
    import torch

    t = torch.from_numpy(union)
    assert robot_side(t).tolist() == side.tolist()
    assert admissible(torch.from_numpy(d), gp, robot_side(t)).tolist() == admissible(d, gp, side).tolist()
    # α rotates the person's frame: facing the robot (α = π), a person ahead on its right has it on his right
    union[0, N_BEAMS + 4] = np.pi
    assert robot_side(union[:1])[0] == RIGHT
    with pytest.raises(ValueError, match="own_side_within"):
        GeneratorParams(own_side_within=-1.0)


# ---- candidates: own ranges, one batched call each ------------------------------------------------
def test_each_output_is_scaled_into_its_own_range():
    gen = ActionGenerator(constant_set(left=(-1.0, 1.0), nav=(-1.0, -1.0), right=(1.0, 0.0)))
    c = gen.candidates(np.zeros((2, N_BEAMS + 5), np.float32))
    assert c[0, LEFT] == pytest.approx([-0.75, 1.2])  # attending: v ∈ [−0.75, 0.75]
    assert c[0, NAV] == pytest.approx([0.0, -1.2])  # navigation (speed D): v ∈ [0, 0.75]
    assert c[0, RIGHT] == pytest.approx([0.75, 0.0])


def test_one_call_per_policy_per_step_over_all_worlds():
    sub = constant_set()
    task = FollowingTask(num_worlds=5, map=scene(), policies=sub)
    task.reset(np.arange(5))
    for _ in range(3):
        task.step(np.array([0, 1, 2, 1, 0]))
    assert sub.left.calls == sub.right.calls == [(5, N_BEAMS + 5)] * 3
    assert sub.nav.calls == [(5, 14)] * 3


def test_the_chosen_command_is_executed():
    # navigation far from the person: its command unsmoothed; then the left policy: smoothed
    task = FollowingTask(num_worlds=1, map=scene(), policies=constant_set(left=(0.0, 1.0), nav=(1.0, 0.0)))
    task.reset(np.array([0]))
    task.step(np.array([NAV]))
    assert task.prev_cmd[0] == pytest.approx([0.75, 0.0])
    task.step(np.array([LEFT]))
    assert task.prev_cmd[0] == pytest.approx(K1 * np.array([0.0, 1.2]) + K2 * np.array([0.75, 0.0]))
    with pytest.raises(ValueError, match="0 \\(left attending\\)"):
        task.step(np.array([3]))


def test_generator_needs_subpolicies():
    with pytest.raises(ValueError, match="SubPolicies"):
        ActionGenerator(object())
    with pytest.raises(ValueError, match="needs the sub-policies"):
        FollowingTask(num_worlds=1, map=scene())
    with pytest.raises(ValueError, match="nav_bounds"):
        SubPolicies(left=None, nav=None, right=None, nav_bounds=(0.0, 0.0, -1.0, 1.0), att_bounds=(-1, 1, -1, 1))


# ---- side_widen: the spots further out beside a walking person ---------------------------------
def test_a_walking_person_is_shown_further_out_to_each_side_by_his_speed():
    """The left policy sees him moved to his right, the right policy to his left, by his speed
    less 0.5 m/s (capped), so each holds its spot that much wider; a person at rest: unchanged."""
    from alongside.integration.generator import side_widening, widened_person

    n = 4
    union = np.zeros((3, n + 5), np.float32)
    union[:, n:n + 2] = (2.0, 1.0)  # he is 2 m ahead, 1 m to the left
    union[:, n + 4] = (0.0, np.pi / 2, 0.0)  # facing the robot's heading, to its left, the same
    vel = np.array([[1.3, 0.0], [0.0, 0.9], [0.2, 0.1]])  # m/s: walking fast, slower, all but at rest
    w = side_widening(vel, 0.6)
    np.testing.assert_allclose(w, [0.6, 0.4, 0.0], atol=1e-6)  # 0.8 capped at 0.6; 0.4; below 0.5 m/s
    left, right = widened_person(union, w, LEFT), widened_person(union, w, RIGHT)
    np.testing.assert_allclose(left[0, n:n + 2], [2.0, 0.4], atol=1e-6)  # to his right (−y as he faces +x)
    np.testing.assert_allclose(right[0, n:n + 2], [2.0, 1.6], atol=1e-6)
    np.testing.assert_allclose(left[1, n:n + 2], [2.4, 1.0], atol=1e-6)  # facing +y: his right is +x
    np.testing.assert_allclose(left[2], union[2])  # at rest: as he is
    assert side_widening(vel, None) == 0.0


def test_side_widen_needs_attending_policies_that_read_his_velocity():
    with pytest.raises(ValueError, match="side_widen=-0.5.*> 0 m"):
        GeneratorParams(side_widen=-0.5)
    with pytest.raises(ValueError, match="do not read his velocity"):
        ActionGenerator(constant_set(), GeneratorParams(side_widen=0.8))
