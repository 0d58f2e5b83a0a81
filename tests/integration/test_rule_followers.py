"""The rule-based followers (``integration.rule_followers``) and the named followers of
``integration.followers``: the free arc length of a disc at known values and against its numpy
reference, the detour, the goals, the actions' mapping; DWA and SFM reaching and holding a side
of a person behind a pillar without a collision, in sight and out of it; every follower's action
of a world independent of the batch, and deterministic. A robot profile's box
(``swept_footprint``): its free time along arcs against the exact distance at sampled poses, its
straight sweep at known values, the ``fast`` DWA follower through a 1.0 m gap the 0.66 m circle
refuses and short of a wall; the Fetch's decisions as recorded before the box was judged."""

import dataclasses

import numpy as np
import pytest

from alongside import sim
from alongside.envs.core import scale_action
from alongside.integration import FollowingTask, FollowParams
from alongside.integration.followers import (FOLLOWERS, DistanceSwitch, RandomChoices, UnionView,
                                             make_follower, rule_params_for)
from alongside.integration.generator import NAV
from alongside.integration.rule_followers import (DwaFollower, FollowerView, RuleParams, SfmFollower, arc_end,
                                                  follow_goal, free_arc_length, free_arc_length_reference,
                                                  local_carrot, to_action)
from alongside.integration.swept_footprint import free_arc_time, free_ray_box
from alongside.sim.map_types import Box, HumanSpec, MapSpec, Pose
from alongside.sim.maps import Cylinder
from alongside.sim.robots import load_robot
from tests.integration.test_following import room

R = 0.45


def test_free_arc_length_known_values():
    pts = np.array([[[2.0, 0.0], [2.0, 0.3], [1.0, 1.0], [-1.0, 0.0]]])
    one = np.ones((1, 4), bool)

    def only(j, v, w):
        real = np.zeros((1, 4), bool)
        real[0, j] = True
        return free_arc_length(np.array([[[v, w]]]), pts, real, R)[0, 0]

    assert only(0, 0.5, 0.0) == pytest.approx(2.0 - R)  # straight at it
    assert only(1, 0.5, 0.0) == pytest.approx(2.0 - np.sqrt(R**2 - 0.09))  # straight, 0.3 m off the line
    # on the arc of radius 1 round (0, 1) the centre passes (1, 1) a quarter turn on; it comes R near
    # at the chord R: 2·asin(R/2) before it
    assert only(2, 0.5, 0.5) == pytest.approx(np.pi / 2 - 2 * np.arcsin(R / 2))
    assert np.isinf(only(3, 0.5, 0.0))  # behind: never
    assert np.isinf(free_arc_length(np.array([[[0.0, 1.0]]]), pts, one, R)[0, 0])  # turning in place
    near = np.array([[[0.3, 0.1], [-0.3, 0.0]]])
    assert free_arc_length(np.array([[[0.4, 0.0]]]), near, np.array([[True, False]]), R)[0, 0] == 0.0  # inside, ahead
    assert np.isinf(free_arc_length(np.array([[[0.4, 0.0]]]), near, np.array([[False, True]]), R)[0, 0])  # behind


def test_free_arc_length_compiled_equals_the_reference():
    rng = np.random.default_rng(0)
    cand = np.stack([rng.uniform(0, 0.75, (5, 40)), rng.uniform(-1.2, 1.2, (5, 40))], -1)
    cand[:, :5, 1] = 0.0  # straight ones
    cand[:, 5:8, 0] = 0.0  # turning in place
    pts = rng.uniform(-3, 3, (5, 60, 2))
    real = rng.random((5, 60)) > 0.2
    got, want = free_arc_length(cand, pts, real, R), free_arc_length_reference(cand, pts, real, R)
    assert np.array_equal(np.isinf(got), np.isinf(want))
    assert np.allclose(got[np.isfinite(got)], want[np.isfinite(want)], atol=1e-9)


def test_arc_end_known_values():
    xy, th = arc_end(np.array([1.0, 1.0]), np.array([0.0, np.pi / 2]), np.array([2.0, 1.0]))
    assert xy[0] == pytest.approx([2.0, 0.0]) and xy[1] == pytest.approx([2 / np.pi, 2 / np.pi])
    assert th[1] == pytest.approx(np.pi / 2)


def test_local_carrot_takes_the_gap():
    angles = np.linspace(-np.pi / 2, np.pi / 2, 91)
    wall = np.stack([np.full(20, 1.5), np.linspace(-2.0, 0.5, 20)], -1)[None]  # a wall ahead, open above y = 0.5
    goal = np.array([[4.0, 0.0]])
    carrot, detour = local_carrot(goal, wall, np.ones((1, 20), bool), angles, R, 1.5)
    assert detour[0] and carrot[0, 1] > 0.0 and np.hypot(*carrot[0]) <= 1.5 + 1e-9
    clear, detour = local_carrot(goal, wall + [0.0, 5.0], np.ones((1, 20), bool), angles, R, 1.5)
    assert not detour[0] and clear[0] == pytest.approx(goal[0])


def test_to_action_inverts_the_env_mapping():
    bounds = FollowParams().bounds
    cmd = np.array([[0.3, -0.5], [0.0, 0.0], [0.75, 1.2]])
    assert scale_action(to_action(cmd, bounds), bounds) == pytest.approx(cmd, abs=1e-6)


def view(person, alpha=0.0, tau=0.0, vel=(0.0, 0.0)):
    return FollowerView(scan=np.full((1, 662), 25.0), person=np.array([person], float), prev=np.zeros((1, 2)),
                        alpha=np.array([alpha]), tau=np.array([tau]), vel=np.array([vel], float))


def test_follow_goal_known_values():
    rp = RuleParams()
    goal, heading, searching = follow_goal(view((3.0, 0.2)), rp, 1.0, 2.0)
    assert goal[0] == pytest.approx([3.0, -0.8]) and heading[0] == 0.0 and not searching[0]  # his right is nearer
    goal, _, _ = follow_goal(view((3.0, 0.0), alpha=np.pi / 2), rp, 1.0, 2.0)
    assert goal[0] == pytest.approx([2.0, 0.0])  # facing +y: his left is toward the robot, and nearer
    goal, heading, _ = follow_goal(view((3.0, 0.0)), dataclasses.replace(rp, spot="behind"), 1.0, 2.0)
    assert goal[0] == pytest.approx([1.5, 0.0]) and heading[0] == 0.0
    # out of sight 1 s: the prediction's point 2 s after the sighting, 0.2 m short
    goal, heading, searching = follow_goal(view((3.0, 0.0), tau=1.0, vel=(0.5, 0.0)), rp, 1.0, 2.0)
    assert searching[0] and goal[0] == pytest.approx([3.3, 0.0]) and heading[0] == 0.0
    # 4 s: that point walked on along his heading at 0.5 m/s for the 2 s past the horizon
    goal, _, _ = follow_goal(view((3.0, 0.0), tau=4.0, vel=(0.5, 0.0)), rp, 1.0, 2.0)
    assert goal[0] == pytest.approx([3.8, 0.0])


def pillar_room():
    return room(cylinders=(Cylinder(10.5, 10.0, 0.4),))  # right between the start region and the person


@pytest.mark.parametrize("name", ["dwa", "sfm"])
@pytest.mark.parametrize("target_obs", ["oracle", "visible"])
def test_rule_followers_reach_and_hold_a_side(name, target_obs):
    agent, fp = make_follower(name, FollowParams(max_steps=400, target_obs=target_obs))
    t = FollowingTask(num_worlds=4, map=pillar_room(), params=fp)
    t.seed([10, 11, 12, 13])
    t.reset(np.arange(4))
    obs, ep = t.observe(), None
    for _ in range(fp.max_steps):
        obs, _, term, trunc, info = t.step(agent.act(obs))
        assert not term.any()
        ep = info.get("episode", ep)
    assert ep["reached_and_held"].all() and ep["collision"].sum() == 0
    assert (ep["tint_side"] > 0.5).all() and ep["sr"].all()


@pytest.mark.parametrize("name", FOLLOWERS)
def test_a_worlds_action_does_not_depend_on_the_batch(name):
    agent, fp = make_follower(name, FollowParams(target_obs="visible"), seed=3)
    t = FollowingTask(num_worlds=5, map="follow", params=dataclasses.replace(fp, interface="continuous"))
    t.seed(list(range(5)))
    t.reset(np.arange(5))
    obs = t.observe()
    for _ in range(3):
        obs, *_ = t.step(np.tile([[0.5, 0.1]], (5, 1)))
    if name == "random":
        a5, a2 = agent.act(obs), RandomChoices(3).act(obs[:2])
        assert np.array_equal(a5[:2], a2)
        again = RandomChoices(3)
        assert np.array_equal(again.act(obs), a5) and not np.array_equal(again.act(obs), a5)  # seeded, moves on
        return
    a5 = agent.act(obs)
    assert np.array_equal(agent.act(obs), a5)
    for b in range(5):
        assert np.array_equal(agent.act(obs[b:b + 1])[0], a5[b])


def test_random_choices_draw_all_three():
    a = np.concatenate([RandomChoices(0).act(np.zeros((64, 1))) for _ in range(3)])
    assert set(np.unique(a)) == {0, 1, 2} and 0.25 < np.mean(a == NAV) < 0.42


def test_distance_switch_reads_any_following_observation():
    obs = np.zeros((2, 670), np.float32)
    obs[0, 662:664] = (5.0, 0.0)  # far: navigation
    obs[1, 662:664] = (0.0, -1.0)  # beside him, the robot to his left
    obs[1, 666] = 0.0
    assert DistanceSwitch().act(obs).tolist() == [NAV, DistanceSwitch().act(obs[:, :667])[1]]
    assert DistanceSwitch().act(obs)[1] != NAV


def test_union_view_reads_the_first_values():
    class Width:
        obs_dim = 667

        def act(self, obs, deterministic=True):
            return np.full(len(obs), obs.shape[1])

    assert UnionView(Width()).act(np.zeros((3, 670))).tolist() == [667] * 3


def test_followers_are_checked():
    with pytest.raises(ValueError, match="follower 'pid'.*dwa"):
        make_follower("pid", FollowParams())
    with pytest.raises(ValueError, match="continuous interface's attending observation"):
        DwaFollower(FollowParams())
    with pytest.raises(ValueError, match=r"\(B, 670\)"):
        SfmFollower(FollowParams(interface="continuous", target_obs="visible")).act(np.zeros((1, 667)))
    with pytest.raises(ValueError, match="spot"):
        RuleParams(spot="front")
    _, fp = make_follower("dwa", FollowParams(attend=dataclasses.replace(FollowParams().attend, shield=1.5)))
    assert fp.interface == "continuous" and fp.attend.shield is None
    # a shield's own options (the person's horizon, his margin's growth) go with it: dwa and sfm have none
    shielded = dataclasses.replace(FollowParams().attend, shield=1.5, shield_person=2.5, shield_spread=0.5)
    for name in ("dwa", "sfm"):
        _, fp = make_follower(name, FollowParams(attend=shielded))
        assert (fp.attend.shield, fp.attend.shield_person, fp.attend.shield_spread) == (None, None, None)


# ---- a robot profile's box ---------------------------------------------------------------------
FAST = load_robot("fast")  # 0.7 × 0.55 m, front edge 0.6 m ahead of the turning point, laser over it
FAST_SIM = sim.SimParams(robot=FAST.robot_params())
M = 0.15  # m: the margin the rule followers keep round the box (rule_params_for)


def _clearance_along(v, w, ts, pts, keep):
    """(len(ts),) the least clearance less ``keep`` of the points at the arc's poses (Footprint.distance)."""
    xy, th = arc_end(np.full_like(ts, v), np.full_like(ts, w), ts)
    dx, dy = pts[None, :, 0] - xy[:, None, 0], pts[None, :, 1] - xy[:, None, 1]
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    return (FAST.footprint.distance(np.stack([c * dx + s * dy, -s * dx + c * dy], -1)) - keep).min(-1)


def test_free_arc_time_keeps_the_margin_of_the_box_itself():
    rng = np.random.default_rng(1)
    cand = np.stack([rng.uniform(0, 1.8, (2, 16)), rng.uniform(-2, 2, (2, 16))], -1)
    cand[:, :3, 1] = 0.0  # straight
    cand[:, 3:6, 0] = 0.0  # turning in place
    pts = rng.uniform(-2.5, 2.5, (2, 40, 2))
    real = np.ones((2, 40), bool)
    t = free_arc_time(cand, pts, real, FAST.footprint, M, 3.0)
    keep = np.minimum(M, FAST.footprint.distance(pts) - 0.01)
    assert np.isfinite(t).sum() > 10
    for b in range(2):
        for k in range(16):
            v, w = cand[b, k]
            cap = min(3.0 / v if v > 1e-9 else np.inf, 2 * np.pi / abs(w) if abs(w) > 1e-9 else np.inf)
            end = t[b, k] if np.isfinite(t[b, k]) else cap
            assert _clearance_along(v, w, np.linspace(0.0, end, 300), pts[b], keep[b]).min() > -0.02  # clear till then
            if np.isfinite(t[b, k]):  # and blocked within 0.03 m of the box's motion after it
                after = np.linspace(end, end + 0.03 / (v + abs(w) * FAST.footprint.circumscribed), 30)
                assert _clearance_along(v, w, after, pts[b], keep[b]).min() < 0.0


def test_box_sweeps_at_known_values():
    one = np.ones((1, 1), bool)

    def ray(point, a=0.0):
        return free_ray_box(np.array([[a]]), np.array([[point]], float), one, FAST.footprint, M)[0, 0]

    def arc(point, v, w):
        return free_arc_time(np.array([[[v, w]]]), np.array([[point]], float), one, FAST.footprint, M, 3.0)[0, 0]

    assert ray((2.0, 0.0)) == pytest.approx(2.0 - 0.6 - M)  # the front edge, the margin short of it
    assert ray((2.0, 0.35)) == pytest.approx(1.4 - np.sqrt(M**2 - 0.075**2))  # the margin's round corner
    assert np.isinf(ray((2.0, 0.5))) and np.isinf(ray((0.3, 0.35)))  # past the side; beside it already
    assert ray((0.0, 2.0), np.pi / 2) == pytest.approx(2.0 - 0.6 - M)  # turned to face it
    assert arc((2.0, 0.0), 1.0, 0.0) == pytest.approx(1.25, abs=0.02)
    # a margin per return (the person's returns keep more): 0.5 m short of the front edge
    pt, half = np.array([[[2.0, 0.0]]]), np.array([[0.5]])
    assert free_ray_box(np.zeros((1, 1)), pt, one, FAST.footprint, half)[0, 0] == pytest.approx(0.9)
    assert free_arc_time(np.array([[[1.0, 0.0]]]), pt, one, FAST.footprint, half, 3.0)[0, 0] == pytest.approx(0.9, abs=0.02)
    assert np.isinf(arc((0.3, 0.4), 1.0, 0.0))  # 0.125 m beside the side: driving on does not near it
    assert np.isinf(arc((2.0, 0.0), 1e-10, 0.0)) and arc((2.0, 0.0), 1e-8, 0.0) == pytest.approx(1.25e8, rel=0.02)
    # turning in place the front corner (0.66 m out) sweeps within 0.15 m of a point 0.75 m to the left
    assert 0.0 < arc((0.0, 0.75), 0.0, 1.0) < np.pi / 2 and np.isinf(arc((0.0, 0.9), 0.0, 1.0))


def _walls(gap: bool) -> MapSpec:
    """A 0.4 m thick wall across the room 2.6 m ahead of the robot's start: with a 1.0 m gap
    straight ahead (y 9.5–10.5), or closed; the person at rest 7 m ahead."""
    boxes = (Box(9.0, 4.75, 0.4, 9.5, 0.0), Box(9.0, 15.25, 0.4, 9.5, 0.0)) if gap else (Box(9.0, 10.0, 0.4, 20.0, 0.0),)
    return MapSpec(name="gap", source="<test>", width=20.0, height=20.0, border_walls=True, walls=(), cylinders=(),
                   boxes=boxes, humans=(), robot_starts=(Pose(6.0, 10.0, 0.0),), robot_start_region=None, goals=(),
                   person=HumanSpec(13.0, 10.0, 0.0))


def _drive(gap: bool, rule=None, steps: int = 80) -> np.ndarray:
    """(steps, 3) the fast DWA follower's poses in ``_walls(gap)``; fails on a collision."""
    agent, fp = make_follower("dwa", FollowParams.for_robot(FAST, max_steps=200), rule=rule, sim_params=FAST_SIM)
    t = FollowingTask(num_worlds=1, map=_walls(gap), params=fp, sim_params=FAST_SIM)
    t.seed([0])
    t.reset(np.arange(1))
    obs, poses = t.observe(), []
    for _ in range(steps):
        obs, _, term, _, _ = t.step(agent.act(obs))
        assert not term.any()
        poses.append(t.state.robot.pose[0].copy())
    return np.array(poses)


def test_the_box_dwa_follower_drives_through_a_gap_the_circle_refuses():
    # 1.0 m between the boxes: the 0.66 m circle about the turning point (+ 0.05 m) needs 1.42 m,
    # the 0.55 m wide box with its 0.15 m margin 0.85 m
    assert _drive(True)[:, 0].max() > 10.0
    circle = dataclasses.replace(rule_params_for(FollowParams.for_robot(FAST), FAST_SIM), footprint=None)
    assert _drive(True, circle)[:, 0].max() < 8.5  # judged as the circle it stays before the wall


def test_the_box_dwa_follower_stops_short_of_a_wall_ahead():
    poses = _drive(False)
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    front = np.max([poses[:, 0] + c * x - s * y for x in (0.6, -0.1) for y in (-0.275, 0.275)], axis=0)
    assert front.max() < 8.8 - 0.1  # the box never within the env's 0.1 m skin of the wall's face
    assert front.max() > 8.8 - 0.6  # and it drove up to it


FETCH_RECORDED = {  # the Fetch's commands on _fixed_obs(), recorded before a box was judged as itself
    "dwa": [[0.9333333373069763, 0.1666666716337204], [0.4000000059604645, -0.75], [1.0, 0.3333333432674408]],
    "sfm": [[0.5922355055809021, 0.07453840970993042], [0.04629639536142349, -1.0],
            [0.9117149114608765, 0.19000381231307983]],
}


def _fixed_obs() -> np.ndarray:
    """Three worlds of the attending observation: a wall 2 m ahead, open above y = 1 m, the person at three places."""
    lp = sim.SimParams().laser
    a = sim.beam_angles(lp)
    with np.errstate(divide="ignore"):
        r = np.where(np.cos(a) > 0, 2.0 / np.cos(a), np.inf)
    scan = np.minimum(np.where(r * np.sin(a) < 1.0, r, np.inf), lp.range_max)
    rows = [np.concatenate([scan, person, prev, [alpha]]) for person, prev, alpha in
            (((3.0, 1.5), (0.4, 0.2), 0.3), ((1.2, -0.4), (0.0, 0.0), -1.0), ((4.0, 3.0), (0.7, -0.5), 2.0))]
    return np.array(rows, np.float32)


@pytest.mark.parametrize("name", ["dwa", "sfm"])
def test_the_fetch_decisions_are_as_recorded(name):
    agent, _ = make_follower(name, FollowParams())
    assert rule_params_for(FollowParams()).footprint is None
    np.testing.assert_array_equal(agent.act(_fixed_obs()), np.array(FETCH_RECORDED[name], np.float32))
