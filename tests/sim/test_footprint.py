"""The robot's contact footprint (docs/simulator.md, "Robot profiles" and "Contact"): the
default robot (a 0.30 m disc) moves bit for bit as it did before footprints of several discs
existed; a rectangle is covered by discs along its axis that hold every point of it, and the
tick stops it at its own edges (front, rear, corners turning in place, sides against people)."""

import dataclasses
import hashlib
import math

import numpy as np
import pytest

from alongside import sim
from alongside.sim.build import state_from_maps
from alongside.sim.field import FieldParams, generate_scene
from alongside.sim.maps import load_map
from alongside.sim.robots import load_robot
from tests.sim.helpers import ROOM, world

P = sim.SimParams()
FAST = load_robot("fast")
BOX = sim.SimParams(robot=FAST.robot_params(max_accel_v=50.0, max_accel_w=50.0))  # 0.7 × 0.55 m, front 0.6 m
FRONT, REAR, HALF = 0.6, 0.1, 0.275  # m from the turning point to the front and rear edges; half the width

# SHA-256 of the rollout below, recorded with the single-disc contact code before footprints
# existed (fetch's disc must give exactly these bits)
FETCH_ROLLOUT = "137bb0ae4c1986d88a430255eac2d3aa9be98127956754b3100abadebb3a0136"


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _fetch_rollout(params: sim.SimParams = P) -> str:
    """Seeded random driving among every kind of body and person: shipped maps (APF crowd,
    scripted walkers), field scenes with social-force and ORCA crowds, and small rooms where the
    robot drives into a wall, a box, a pillar and a standing person; ticks and stc actions."""
    specs = [load_map("follow-crowd"), load_map("corridor"),
             generate_scene("corridor", 200_001, FieldParams(crowd_kind="sfm")),
             generate_scene("doorway", 200_002, FieldParams(crowd_kind="orca"))]
    state, _ = state_from_maps(specs, seed=11)
    rooms = [world(pose=(9.0, 5.0, 0.1)), world(boxes=[(7.0, 5.0, 1.0, 2.0, 0.4)], pose=(5.0, 5.2, 0.0)),
             world(circles=[(5.0, 7.0, 0.4)], pose=(5.0, 5.0, 1.5)),
             world(humans=[dict(x=3.5, y=5.0, heading=0.0)], pose=(5.0, 5.1, np.pi))]
    rng = np.random.default_rng(3)
    contacts = np.zeros(1 + len(rooms), np.int64)
    parts = []
    for s_i, st in enumerate([state, *rooms]):
        for t in range(240):
            if t % 15 == 0:  # the small rooms' robots head for their bodies first
                w_max = 1.2 if s_i == 0 or t >= 150 else 0.1
                st.robot.cmd[:] = np.column_stack([rng.uniform(0.2 if s_i else -0.3, 0.75, st.batch),
                                                   rng.uniform(-w_max, w_max, st.batch)])
            sim.tick(st, params)
            contacts[s_i] += int(st.robot.contact.sum())
        for _ in range(5):
            sim.advance(st, params, sim.StepSpec(), np.zeros((st.batch, 2)), np.full(st.batch, -1.0))
        parts += [st.robot.pose, st.robot.vel, st.robot.odom, st.humans.pose, st.humans.vel]
    assert (contacts[1:] > 0).all()  # every small room's robot met its body
    return _digest(contacts, *parts)


def test_fetch_moves_bit_for_bit_as_before_footprints():
    # recorded before the walkers kept a berth off the robot (WalkerParams.robot_berth): without it
    # every body, walker and contact moves as it did then
    assert _fetch_rollout(dataclasses.replace(P, walkers=dataclasses.replace(P.walkers, robot_berth=0.0))) \
        == FETCH_ROLLOUT


def _corners(pose) -> np.ndarray:
    """The fast base's four corners (4, 2) at pose (x, y, yaw)."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    local = np.array([(FRONT, HALF), (FRONT, -HALF), (-REAR, -HALF), (-REAR, HALF)])
    return np.column_stack([x + c * local[:, 0] - s * local[:, 1], y + s * local[:, 0] + c * local[:, 1]])


def _drive(state, params, v, w, ticks):
    state.robot.cmd[:] = (v, w)
    for _ in range(ticks):
        sim.tick(state, params)
    return state.robot.pose[0].copy()


def test_the_profiles_give_the_simulator_their_footprints():
    assert load_robot("fetch").robot_params() == sim.RobotParams() and not sim.RobotParams().footprint().any()
    rp = FAST.robot_params()
    assert (rp.length, rp.width, rp.front, rp.max_accel_v) == (0.7, 0.55, 0.6, 2.0)
    np.testing.assert_allclose(rp.footprint(), [FRONT, REAR, HALF, 0.25])
    # people see it as the disc about its centre that holds it (Follow-Bench's 0.445 m)
    centre = np.array([0.25, 0.0])
    assert rp.radius == pytest.approx(0.4451, abs=1e-4)
    assert np.hypot(*(_corners((0, 0, 0)) - centre).T).max() == pytest.approx(rp.radius)
    with pytest.raises(ValueError, match="people would walk into"):
        sim.RobotParams(radius=0.3, length=0.7, width=0.55, front=0.6)
    with pytest.raises(ValueError, match="a rectangle needs length > 0"):
        sim.RobotParams(length=0.7, front=0.6)


# (start pose, v, the obstacle, which edge meets it: 'front' or 'rear', the body's coordinate along x)
WALLS = [
    ((8.0, 5.0, 0.0), 1.5, dict(), "front", 10.0),  # the room's right wall
    ((2.0, 5.0, 0.0), -0.5, dict(), "rear", 0.0),  # backwards into the left wall
    ((5.0, 5.0, 0.0), 1.5, dict(boxes=[(7.0, 5.0, 0.4, 3.0, 0.0)]), "front", 6.8),  # a box's face
    ((5.0, 5.0, np.pi), 1.5, dict(segments=[(2.0, 0.0, 2.0, 10.0)]), "front", 2.0),  # a thin wall, heading −x
    ((5.0, 5.0, 0.0), 1.5, dict(circles=[(7.0, 5.0, 0.3)]), "front", 6.7),  # a pillar, hit square on
    ((5.0, 5.0, 0.0), 1.5, dict(humans=[dict(x=7.0, y=5.0, heading=0.0, radius=0.3)]), "front", 6.7),  # a person
]


@pytest.mark.parametrize(("pose", "v", "bodies", "edge", "at"), WALLS, ids=[f"{w[3]}-{i}" for i, w in enumerate(WALLS)])
def test_the_rectangle_stops_with_its_edge_at_the_body(pose, v, bodies, edge, at):
    state = world(pose=pose, **bodies)
    end = _drive(state, BOX, v, 0.0, 200)
    reach = FRONT if edge == "front" else -REAR
    edge_x = end[0] + reach * math.cos(end[2])
    assert state.robot.contact[0] and abs(edge_x - at) < 2e-3, (edge_x, at)
    assert abs(state.robot.vel[0, 0]) < 1e-3  # the wheels stall against it
    # the same robot as a disc holding its footprint (the former contact model) stopped 6–22 cm short
    disc = world(pose=pose, **bodies)
    far = _drive(disc, sim.SimParams(robot=sim.RobotParams(radius=FAST.footprint.circumscribed)), v, 0.0, 200)
    assert abs(far[0] + reach * math.cos(far[2]) - at) > 0.05


@pytest.mark.parametrize("w", [2.0, -2.0])
def test_turning_in_place_beside_a_wall_stops_before_a_corner_enters_it(w):
    # the right side 5 mm above the bottom wall (y = 0): turning left swings the rear corner
    # down into it, turning right the front corner
    state = world(pose=(5.0, HALF + 0.005, 0.0))
    headings, lowest = [], []
    state.robot.cmd[:] = (0.0, w)
    for _ in range(60):
        sim.tick(state, BOX)
        headings.append(state.robot.pose[0, 2])
        lowest.append(_corners(state.robot.pose[0])[:, 1].min())
    assert min(lowest) > -1e-9 and min(lowest) < 1e-4  # a corner at the wall, never in it
    assert state.robot.contact[0] and abs(state.robot.vel[0, 1]) < 0.1  # the turn stalls
    # where it stopped: the corner's height, 0.280 − 0.1·sin θ − 0.275·cos θ (left) or
    # 0.280 + 0.6·sin θ − 0.275·cos θ (right), is 0
    th = headings[-1]
    height = HALF + 0.005 + (-REAR if w > 0 else FRONT) * math.sin(th) - HALF * math.cos(th)
    assert abs(height) < 1e-4 and 0.0 < abs(th) < 0.5
    # far from the wall it turns freely
    free = world(pose=(5.0, 5.0, 0.0))
    assert abs(_drive(free, BOX, 0.0, w, 60)[2]) > 1.5


def test_a_person_beside_the_box_is_met_at_its_side():
    person = dict(x=5.25, y=5.0 + HALF + 0.25 + 0.01, heading=0.0)  # 1 cm beside the left side, mid-length
    # driving on past him: nothing touches (the holding disc about the turning point would have)
    state = world(pose=(5.0, 5.0, 0.0), humans=[person])
    end = _drive(state, BOX, 1.0, 0.0, 50)
    assert end[0] > 5.5 and not state.robot.contact[0]
    # turning toward him: the side swings into him and stops there, the side against his disc
    state = world(pose=(5.0, 5.0, 0.0), humans=[person])
    end = _drive(state, BOX, 0.0, 2.0, 40)
    c, s = math.cos(end[2]), math.sin(end[2])
    lx, ly = c * (person["x"] - end[0]) + s * (person["y"] - end[1]), c * (person["y"] - end[1]) - s * (person["x"] - end[0])
    assert state.robot.contact[0] and 0.0 < end[2] < 0.2
    assert -REAR < lx < FRONT and ly - HALF == pytest.approx(0.25, abs=1e-4)  # nearest the side, not a corner


def test_people_keep_out_of_the_rectangle():
    # a scripted walker heading for the standing box waits at its holding disc, outside the box
    walker = dict(x=9.0, y=5.3, heading=np.pi, kind=sim.HUMAN_PATH, speed=1.0, path=[(2.0, 5.3)])
    state = world(pose=(5.0, 5.0, 0.0), humans=[walker])
    for _ in range(300):
        sim.tick(state, BOX)
    centre = state.robot.pose[0, :2] + (0.25, 0.0)
    gap = np.hypot(*(state.humans.pose[0, 0, :2] - centre)) - 0.25 - BOX.robot.radius
    assert state.humans.pose[0, 0, 0] > 5.6 and abs(gap) < 0.02


def test_a_frame_draws_the_rectangle():
    from alongside.sim.render import ROBOT_RGB, draw_scene

    spec = load_map("follow")
    pose = (spec.width / 2, spec.height / 2, 0.0)
    s = 400 / max(spec.width, spec.height)  # px / m

    def colour_at(img, x, y):
        return tuple(img[round((spec.height - y) * s), round(x * s)])

    box = draw_scene(spec, pose, footprint=BOX.robot)
    disc = draw_scene(spec, pose)
    ahead = (pose[0] + 0.5, pose[1] + 0.2)  # inside the rectangle, outside the 0.30 m disc
    assert colour_at(box, *ahead) == ROBOT_RGB and colour_at(disc, *ahead) != ROBOT_RGB
    assert np.array_equal(disc, draw_scene(spec, pose, footprint=sim.RobotParams()))


def test_discs_along_the_axis_cover_the_box_only_by_reaching_past_its_ends():
    # why the rectangle is swept as itself (docs/simulator.md, "Robot profiles"): three discs of
    # 0.32 m at x = 0, 0.25, 0.5 m hold every point of the box, but reach 22 cm past its front
    # and rear edges; any disc of radius r that holds a corner reaches r − √(r² − 0.275²) past
    # the edge, more than 6 cm for every r below the circumscribed 0.66 m
    xs, ys = np.meshgrid(np.linspace(-REAR, FRONT, 141), np.linspace(-HALF, HALF, 56))
    pts = np.column_stack([xs.ravel(), ys.ravel()])
    centres, r = np.array([0.0, 0.25, 0.5]), 0.32
    inside = np.hypot(pts[:, :1] - centres, pts[:, 1:]) <= r + 1e-12
    assert inside.any(axis=1).all()
    assert centres[-1] + r - FRONT == pytest.approx(0.22) and (centres[0] - r) - -REAR == pytest.approx(-0.22)
    radii = np.linspace(HALF, 0.655, 50)
    assert (radii - np.sqrt(radii ** 2 - HALF ** 2) > 0.06).all()
    # the profile's own cover for discs-only planners: tighter, 2.4 cm past the sides
    centres, r = FAST.footprint.cover(3)
    assert np.hypot(pts[:, :1] - centres, pts[:, 1:]).min(axis=1).max() <= r + 1e-12
    assert centres == pytest.approx([0.1 / 6, 0.25, 0.6 - 0.35 / 3]) and r - HALF == pytest.approx(0.0237, abs=1e-4)
    assert load_robot("fetch").footprint.cover() == (pytest.approx([0.0]), 0.30)


def test_the_rectangle_never_overlaps_a_body_driving_among_boxes_and_a_crowd_that_ignores_it():
    from alongside.sim.grid import clearance, spec_arrays

    scenes = [generate_scene("clutter", 200_000 + i, FieldParams(crowd_kind=kind, crowd_yields=False))
              for i, kind in enumerate(("sfm", "orca", "apf"))]
    state, _ = state_from_maps(scenes, seed=5)
    statics = [spec_arrays(s)[:3] for s in scenes]
    fp = FAST.footprint
    rng = np.random.default_rng(2)
    outline = np.concatenate([np.column_stack([np.linspace(-REAR, FRONT, 15), np.full(15, side)]) for side in (-HALF, HALF)]
                             + [np.column_stack([np.full(12, end), np.linspace(-HALF, HALF, 12)]) for end in (-REAR, FRONT)])
    worst_people, worst_static, contacts = np.inf, np.inf, 0
    for t in range(400):
        if t % 25 == 0:
            state.robot.cmd[:] = np.column_stack([rng.uniform(-0.5, 1.8, 3), rng.uniform(-2.0, 2.0, 3)])
        sim.tick(state, BOX)
        contacts += int(state.robot.contact.sum())
        for b in range(3):
            x, y, th = state.robot.pose[b]
            c, s = math.cos(th), math.sin(th)
            h = state.humans
            rel = h.pose[b, : h.n[b], :2] - (x, y)
            local = np.column_stack([c * rel[:, 0] + s * rel[:, 1], c * rel[:, 1] - s * rel[:, 0]])
            worst_people = min(worst_people, float((fp.distance(local) - h.radius[b, : h.n[b]]).min()))
            world_pts = np.column_stack([x + c * outline[:, 0] - s * outline[:, 1], y + s * outline[:, 0] + c * outline[:, 1]])
            inside_world = min(world_pts.min(), float((np.array([scenes[b].width, scenes[b].height]) - world_pts).min()))
            worst_static = min(worst_static, float(clearance(world_pts, *statics[b]).min()), inside_world)
    assert worst_people > -1e-9 and worst_static > -1e-9 and contacts > 0
    assert min(worst_people, worst_static) < 0.01  # it did meet them


def test_the_rectangle_never_crosses_a_slanted_wall_or_a_pillar():
    # rooms of random slanted thin walls and pillars, the fast base driving and turning at random
    rng = np.random.default_rng(4)
    fp = FAST.footprint
    for room in range(3):
        while True:  # bodies clear of the robot's start (5, 5) heading +x
            walls = [(*rng.uniform(1, 9, 2), *rng.uniform(1, 9, 2)) for _ in range(6)]
            pillars = [(*rng.uniform(1, 9, 2), rng.uniform(0.1, 0.4)) for _ in range(4)]
            start = np.concatenate([np.linspace(w[:2], w[2:], 2000) for w in walls]) - (5.0, 5.0)
            if fp.distance(start).min() > 0.05 and all(fp.distance(np.array(q[:2]) - 5.0) > q[2] + 0.05
                                                       for q in pillars):
                break
        state = world(segments=np.vstack([ROOM, walls]), circles=pillars, pose=(5.0, 5.0, 0.0))
        pts = np.concatenate([np.linspace(w[:2], w[2:], 2000) for w in walls])  # every 5 mm or less
        worst, contacts = np.inf, 0
        for t in range(400):
            if t % 20 == 0:
                state.robot.cmd[:] = (rng.uniform(-0.5, 1.8), rng.uniform(-2.0, 2.0))
            sim.tick(state, BOX)
            contacts += int(state.robot.contact[0])
            x, y, th = state.robot.pose[0]
            c, s = math.cos(th), math.sin(th)
            rel = pts - (x, y)
            worst = min(worst, float(fp.distance(np.column_stack([c * rel[:, 0] + s * rel[:, 1],
                                                                   c * rel[:, 1] - s * rel[:, 0]])).min()))
            for px, py, pr in pillars:
                q = (c * (px - x) + s * (py - y), c * (py - y) - s * (px - x))
                worst = min(worst, float(fp.distance(np.array(q)) - pr))
        assert -1e-6 < worst < 0.01 and contacts > 0, (room, worst, contacts)  # it met them, never crossed one
