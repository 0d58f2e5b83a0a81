"""A rectangle's collision, clearance and shield (alongside.envs.clearance): the envs judge the
``fast`` box by its own edge, not by the circle about its turning point that holds it. The
simulator's contact model is left at the thesis' disc here (it lies inside the box): what is
tested is the envs' laser test and the shield."""
import dataclasses

import numpy as np
import pytest

from alongside import sim
from alongside.envs.attending import AttendingTask, AttendParams
from alongside.envs.clearance import Clearance, beam_edges
from alongside.envs.navigation import NavigationTask, NavParams
from alongside.envs.shield import ShieldParams, shield_commands
from alongside.integration.following import FollowingTask, FollowParams
from alongside.sim.maps import Box, Cylinder, HumanSpec, MapSpec, Pose
from alongside.sim.robots import Footprint, load_robot

FAST = load_robot("fast")  # 0.7 × 0.55 m, front edge 0.6 m ahead of the turning point, laser over it
BOX = FAST.footprint
SIM = sim.SimParams(robot=sim.RobotParams(max_accel_v=FAST.accel_v, max_accel_w=FAST.accel_w))
X, Y = 5.0, 5.0  # the robot's turning point, facing +x


def world(cylinders=(), boxes=(), person=None):
    return MapSpec(name="t", source="<test>", width=10.0, height=10.0, border_walls=True, walls=(),
                   cylinders=tuple(Cylinder(*c) for c in cylinders), boxes=tuple(Box(*b) for b in boxes), humans=(),
                   robot_starts=(Pose(X, Y, 0.0),), robot_start_region=None, goals=((9.0, 9.0),), person=person)


def test_edges_and_clearance_at_known_points():
    a = np.deg2rad([0.0, 90.0, -90.0, 45.0])
    np.testing.assert_allclose(beam_edges(BOX, 0.0, a), [0.6, 0.275, 0.275, 0.275 / np.sin(np.pi / 4)])
    disc = Footprint("disc", radius=0.3)
    np.testing.assert_allclose(beam_edges(disc, 0.1, np.array([0.0, np.pi])), [0.2, 0.4])  # laser 0.1 m ahead
    c = Clearance(BOX, 0.0, a, eps_obs=0.4)
    assert c.skin == pytest.approx(0.1)
    # returns 0.4 m beside the side, 0.05 m ahead of the front: clearance = their distance to the box
    assert c.clearance(np.array([[5.0, 0.675, 5.0, 5.0]]))[0] == pytest.approx(0.4)
    assert c.clearance(np.array([[0.65, 5.0, 5.0, 5.0]]))[0] == pytest.approx(0.05)
    # the compiled minimum is Footprint.distance of the returns (a laser off the turning point too)
    scan = np.random.default_rng(0).uniform(0.05, 2.0, (3, 4))
    for body, laser_x in ((BOX, 0.0), (BOX, 0.3), (disc, -0.1)):
        c = Clearance(body, laser_x, a, 0.4)
        np.testing.assert_allclose(c.clearance(scan), body.distance(c.points(scan)).min(-1), rtol=0, atol=1e-12)
    # the disc on its laser: the range less the radius, the thesis' test
    assert Clearance(disc, 0.0, a, 0.4).clearance(np.array([[0.7, 0.5, 0.9, 0.45]]))[0] == pytest.approx(0.15)


@pytest.mark.parametrize("body, crash", [
    ((X + 0.25, Y + 0.275 + 0.4 + 0.2, 0.2), False),  # a pillar 0.4 m beside the box's side
    ((X + 0.6 + 0.05 + 0.2, Y, 0.2), True),  # 0.05 m ahead of its front edge
    ((X + 0.6 + 0.15 + 0.2, Y, 0.2), False),  # 0.15 m ahead of it: outside the 0.1 m skin
    ((X - 0.1 - 0.05 * 0.6 - 0.2 * 0.6, Y + 0.275 + 0.05 * 0.8 + 0.2 * 0.8, 0.2), True),  # 0.05 m off the rear corner
])
def test_a_crash_is_a_body_within_the_skin_of_the_box(body, crash):
    nav = NavigationTask(1, world(cylinders=(body,)), NavParams.for_robot(FAST), sim_params=SIM)
    nav.reset(np.arange(1))
    _, term, flags = nav.evaluate(np.zeros(1, bool))
    assert flags["crash"][0] == crash and term[0] == crash


def test_a_wall_behind_the_rear_edge_is_no_crash():
    # a wall 0.3 m behind the rear edge: within the 0.66 m circle about the turning point, clear of the box
    nav = NavigationTask(1, world(boxes=((X - 0.1 - 0.3 - 0.05, Y, 0.1, 3.0, 0.0),)), NavParams.for_robot(FAST),
                         sim_params=SIM)
    nav.reset(np.arange(1))
    assert not nav.evaluate(np.zeros(1, bool))[2]["crash"][0]


def test_the_stc_step_ends_an_action_only_where_a_crash_is_certain():
    nav = NavigationTask(1, world(), NavParams.for_robot(FAST), sim_params=SIM)
    assert nav.step_spec.eps_obs == pytest.approx(0.375)  # the box's side (0.275 m) + the skin
    assert NavigationTask(1, world(), NavParams(), sim_params=SIM).step_spec.eps_obs == 0.4


def test_gaps_to_people_are_measured_from_the_box():
    # a person 0.4 m beside the box's side and another 0.05 m ahead of its front edge
    m = dataclasses.replace(world(person=HumanSpec(X + 3.0, Y, 0.0)), humans=(HumanSpec(X - 3.0, Y + 3.0, 0.0),))
    task = FollowingTask(1, m, FollowParams.for_robot(FAST, interface="continuous"), sim_params=SIM)
    task.reset(np.arange(1))
    task.state.humans.pose[0, 0, :2] = (X + 0.2, Y - 0.275 - 0.4 - 0.25)
    task.state.humans.pose[0, 1, :2] = (X - 0.1 - 0.3 - 0.25, Y)  # another person 0.3 m behind the rear edge
    assert task.person_gap()[0] == pytest.approx(0.4) and task.other_gap()[0] == pytest.approx(0.3)
    task.state.humans.pose[0, 0, :2] = (X + 0.6 + 0.05 + 0.25, Y)
    assert task.person_gap()[0] == pytest.approx(0.05)
    assert task.hit_target(np.array([True]), task.d_person())[0]
    assert task._bench == pytest.approx((0.25, np.hypot(0.35, 0.275)))  # Follow-Bench's circle about the box's centre
    att = AttendingTask(1, world(person=HumanSpec(X + 3.0, Y, 0.0)), AttendParams.for_robot(FAST, side="left"),
                        sim_params=SIM)
    assert att.params.footprint == BOX and AttendParams.for_robot(load_robot("fetch")).footprint is None


def _shield_cmd(points, cmd, p):
    return shield_commands(np.array([cmd]), np.array([cmd]), np.asarray(points, np.float64)[None],
                           np.array([[50.0, 50.0]]), np.zeros((1, 2)), FAST.bounds, p, FAST.accel_v, FAST.accel_w)[0]


def test_the_shield_lets_the_box_pass_alongside_a_wall_beside_it():
    # a wall 0.3 m from the box's side, starting 0.5 m ahead of the turning point: full speed along it
    wall = np.stack([np.linspace(0.5, 6.0, 60), np.full(60, 0.275 + 0.3)], -1)
    fast = AttendParams.for_robot(FAST, side="left", shield=1.0)
    from alongside.envs.attend_params import shield_params

    np.testing.assert_array_equal(_shield_cmd(wall, (1.8, 0.0), shield_params(fast)), [1.8, 0.0])
    # the circle about the turning point that holds the box (0.66 m + 0.05) would stop it
    circle = ShieldParams(horizon=1.0, radius=BOX.circumscribed + 0.05, person_radius=1.0)
    assert _shield_cmd(wall, (1.8, 0.0), circle)[0] < 1.8


def test_the_shield_stops_the_box_before_its_front_reaches_a_wall():
    # full speed at a wall 3 m ahead of the front edge, through the env (fixed 0.1 s steps): it comes to
    # a stop outside the skin, as near as the grid of commands lets it (0.33 m)
    wall_x = X + 0.6 + 3.0
    m = world(boxes=((wall_x + 0.1, Y, 0.1, 3.0, 0.0),), person=HumanSpec(X - 3.0, Y + 3.0, 0.0))
    task = AttendingTask(1, m, AttendParams.for_robot(FAST, side="left", shield=1.0, step="fixed"), sim_params=SIM)
    task.reset(np.arange(1))
    for _ in range(60):
        _, _, term, _, info = task.step(np.array([[1.0, 0.0]]))
        assert not term[0]
    front_gap = wall_x - (task.state.robot.pose[0, 0] + 0.6)
    assert 0.1 < front_gap < 0.5 and task.state.robot.vel[0, 0] == 0.0 and abs(task.state.robot.pose[0, 1] - Y) < 0.05


def test_the_shield_keeps_room_for_the_box_to_stop():
    # at 1.8 m/s a wall 2.3 m ahead of the front edge is clear for the 1 s horizon (1.8 m on), but
    # braking from 1.8 m/s at 2 m/s² takes 0.81 m more: the command is slowed
    wall = np.stack([np.full(40, 0.6 + 2.3), np.linspace(-2.0, 2.0, 40)], -1)
    p = dict(horizon=1.0, radius=0.15, person_radius=0.4, footprint=BOX)
    assert _shield_cmd(wall, (1.8, 0.0), ShieldParams(**p, brake=False))[0] == 1.8
    assert _shield_cmd(wall, (1.8, 0.0), ShieldParams(**p))[0] < 1.8
