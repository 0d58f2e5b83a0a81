"""Procedural rooms: every room obeys the map-file rules and the path check, same seed same room,
the curriculum's density, the suites, and a new room per episode inside the batched reset."""

import numpy as np
import pytest

from alongside.envs.attending import AttendingTask
from alongside.envs.navigation import NavigationTask
from alongside.sim.build import load_world, state_from_maps
from alongside.sim.maps import parse_map
from alongside.sim.procgen import (
    ROOM_PRESETS,
    RoomParams,
    clearance,
    distance_field,
    generate_room,
    generated_suite,
    reachable,
    room_capacity,
    room_params,
    room_yaml,
)
from alongside.sim.maps import Cylinder, MapSpec, Pose, Segment

NOTHING = (np.zeros((0, 3)), np.zeros((0, 5)), np.zeros((0, 4)), np.zeros((0, 3)))


def _arrays(spec):
    segs = np.array([(s.x0, s.y0, s.x1, s.y1) for s in spec.border_segments()])
    circ = np.array([(c.x, c.y, c.r) for c in spec.cylinders]).reshape(-1, 3)
    box = np.array([(b.x, b.y, b.w, b.h, b.yaw) for b in spec.boxes]).reshape(-1, 5)
    disc = np.array([(h.x, h.y, h.radius) for h in spec.humans]).reshape(-1, 3)
    return circ, box, segs, disc


@pytest.mark.parametrize("name", sorted(ROOM_PRESETS))
@pytest.mark.parametrize("task", ["nav", "attend", "follow"])
def test_rooms_pass_the_map_file_rules_and_the_path_check(name, task):
    rng = np.random.default_rng(3)
    p = room_params(name, task)
    for i in range(12):
        spec = generate_room(p, rng, name=f"{name}-{i}")
        again = parse_map(room_yaml(spec), source=f"<{name}-{i}>")  # the map loader's own checks
        assert again.width == pytest.approx(spec.width, abs=1e-3)
        arrays = _arrays(spec)
        start = np.array([spec.robot_starts[0].x, spec.robot_starts[0].y])
        assert clearance(start[None], *arrays)[0] >= 0.3 + p.clearance - 1e-6
        cap = room_capacity(p)
        assert len(spec.cylinders) <= cap["circles"] and len(spec.boxes) <= cap["boxes"]
        if task == "nav":
            assert reachable(arrays, spec.width, spec.height, start, np.array(spec.goals), p.path_clearance, p.grid).all()
        else:
            pp = spec.person
            assert clearance(np.array([[pp.x, pp.y]]), *arrays)[0] >= pp.radius
            spots = np.array([[pp.x - np.sin(pp.heading), pp.y + np.cos(pp.heading)],
                              [pp.x + np.sin(pp.heading), pp.y - np.cos(pp.heading)]])
            free = clearance(spots, *arrays) >= 0.3 + p.clearance - 1e-6
            assert free.all() if task == "attend" else free.any()
            if task == "attend":  # the robot's laser sees him from its start: no body on the line between
                d = np.hypot(pp.x - start[0], pp.y - start[1])
                line = start + np.linspace(0, (d - pp.radius) / d, 60)[:, None] * (np.array([pp.x, pp.y]) - start)
                assert clearance(line, *arrays).min() > 0.0


def test_reachability_sees_a_closed_wall():
    wall = np.array([[5.0, 0.0, 5.0, 10.0]])
    border = np.array([(0, 0, 10, 0), (10, 0, 10, 10), (10, 10, 0, 10), (0, 10, 0, 0)], float)
    closed = (np.zeros((0, 3)), np.zeros((0, 5)), np.concatenate([wall, border]), np.zeros((0, 3)))
    door = np.array([[5.0, 0.0, 5.0, 4.0], [5.0, 5.5, 5.0, 10.0]])
    opened = (np.zeros((0, 3)), np.zeros((0, 5)), np.concatenate([door, border]), np.zeros((0, 3)))
    start, goal = np.array([2.0, 5.0]), np.array([[8.0, 5.0]])
    assert not reachable(closed, 10, 10, start, goal, 0.45)[0]
    assert reachable(opened, 10, 10, start, goal, 0.45)[0]  # a 1.5 m doorway
    narrow = (np.zeros((0, 3)), np.zeros((0, 5)), np.concatenate([[[5, 0, 5, 4], [5, 4.8, 5, 10]], border]),
              np.zeros((0, 3)))
    assert not reachable(narrow, 10, 10, start, goal, 0.45)[0]  # 0.8 m: narrower than 2 × 0.45 m


def _room(walls=(), cylinders=()):
    return MapSpec(name="t", source="<test>", width=10.0, height=10.0, border_walls=True, walls=tuple(walls),
                   cylinders=tuple(cylinders), boxes=(), humans=(), robot_starts=(Pose(2.0, 5.0, 0.0),),
                   robot_start_region=None, goals=((8.0, 5.0),), person=None)


def test_distance_field_is_the_path_length_round_the_walls():
    open_f = distance_field(_room(), (8.0, 5.0))
    # open room: the straight line, to within the grid's 8-connected steps (≤ 8 % longer) and a cell
    assert open_f.at(np.array([[2.05, 5.05]]))[0] == pytest.approx(6.0, abs=0.15)
    # a wall across x = 5 with its doorway at y ∈ (0, 2): the path goes down through it
    door = distance_field(_room(walls=[Segment(5.0, 2.0, 5.0, 10.0)]), (8.0, 5.0))
    via = 2 * np.hypot(3.0, 4.0)  # (2, 5) → the doorway near (5, 1) → (8, 5)
    assert door.at(np.array([[2.05, 5.05]]))[0] == pytest.approx(via, rel=0.08)


def test_a_goal_inside_a_wall_is_planned_to_from_the_free_cell_nearest_it():
    """A goal in the border's clearance (a person believed past the wall): with snap_goal the field
    is the path round the wall through its doorway to the free cell nearest the goal; without,
    every cell is cut off and the field is the straight line (leading into the wall)."""
    room = _room(walls=[Segment(5.0, 2.0, 5.0, 10.0)])
    goal, start = (9.95, 5.0), np.array([[2.05, 5.05]])
    straight = float(np.hypot(*(start[0] - goal)))
    stuck = distance_field(room, goal)
    snapped = distance_field(room, goal, snap_goal=True)
    assert stuck.at(start)[0] > straight + 5.0  # cut off: the straight line plus the room's diagonal
    via = np.hypot(3.0, 4.0) + np.hypot(4.6 - 0.05, 4.0)  # (2, 5) → the doorway near (5, 1) → (9.6, 5)
    assert snapped.at(start)[0] == pytest.approx(via, rel=0.1)
    assert snapped.at(np.array([[9.55, 5.05]]))[0] < 0.2


def test_path_margin_keeps_the_planned_path_away_from_bodies():
    from alongside.sim.procgen import path_waypoints

    # a pillar just off the straight line from (2, 5) to (8, 5): the shortest path grazes it at the
    # clearance (0.4 m), the planned one with a margin keeps clear of it by more
    room = _room(cylinders=[Cylinder(5.0, 5.6, 0.3)])
    pillar = np.array([5.0, 5.6])

    def nearest_approach(field):
        xy, far = np.array([[2.05, 5.05]]), np.inf
        for _ in range(60):
            xy, _ = path_waypoints(field.values[None], np.array([field.values.shape]), np.array([[field.cx, field.cy]]),
                                   xy, 0.1)
            far = min(far, float(np.hypot(*(xy[0] - pillar))) - 0.3)
        return far

    plain, planned = distance_field(room, (8.0, 5.0)), distance_field(room, (8.0, 5.0), margin=0.3)
    assert nearest_approach(plain) < 0.55 <= nearest_approach(planned)


def test_clearance_known_values():
    pts = np.array([[0.0, 0.0], [3.0, 0.0]])
    circles = np.array([[1.0, 0.0, 0.5]])
    boxes = np.array([[3.0, 2.0, 2.0, 1.0, 0.0]])  # 2 m wide along x, 1 m along y, centred at (3, 2)
    assert clearance(pts, circles, np.zeros((0, 5)), np.zeros((0, 4))) == pytest.approx([0.5, 1.5])
    assert clearance(pts[1:], np.zeros((0, 3)), boxes, np.zeros((0, 4)))[0] == pytest.approx(1.5)


def test_same_seed_same_room_and_density_scales_the_clutter():
    p = RoomParams(cylinders=(0, 12), boxes=(0, 6))
    a = generate_room(p, np.random.default_rng(5))
    b = generate_room(p, np.random.default_rng(5))
    assert a == b
    sparse = [generate_room(p, np.random.default_rng(s), density=0.0) for s in range(10)]
    dense = [generate_room(p, np.random.default_rng(s), density=1.0) for s in range(10)]
    assert all(len(r.cylinders) == 0 for r in sparse)
    assert np.mean([len(r.cylinders) for r in dense]) > 3
    curriculum = RoomParams(density_episodes=100, density_start=0.2)
    assert curriculum.density(0) == pytest.approx(0.2) and curriculum.density(50) == pytest.approx(0.6)
    assert curriculum.density(1000) == 1.0


def test_suites_are_fixed_and_cover_their_categories():
    a, b = generated_suite("nav", 8), generated_suite("nav", 8)
    assert a == b and [r.name for r in a[:4]] == ["open-0", "clutter-1", "doorways-2", "narrow-3"]
    assert generated_suite("nav", 8, "select") != a
    walking = [r for r in generated_suite("attend", 9) if r.name.startswith("walking")]
    assert walking and all(r.person.kind == "path" for r in walking)
    with pytest.raises(ValueError, match="suite"):
        generated_suite("nav", 4, "train")


def test_load_world_rewrites_one_world_in_place():
    p = room_params("clutter")
    rooms = [generate_room(p, np.random.default_rng(s)) for s in range(3)]
    state, _ = state_from_maps(rooms[:2], capacity=room_capacity(p))
    before = state.geometry.circles[0].copy()
    load_world(state, 1, rooms[2])
    assert np.array_equal(state.geometry.circles[0], before)  # world 0 untouched
    assert state.geometry.n_circles[1] == len(rooms[2].cylinders)
    assert np.allclose(state.geometry.circles[1, : len(rooms[2].cylinders), 0], [c.x for c in rooms[2].cylinders])
    small, _ = state_from_maps(rooms[:1])
    big = max(rooms, key=lambda r: len(r.cylinders))
    if len(big.cylinders) > small.geometry.circles.shape[1]:
        with pytest.raises(ValueError, match="capacity"):
            load_world(small, 0, big)


def test_tasks_draw_a_new_room_per_episode():
    task = NavigationTask(num_worlds=2, map="random:clutter")
    task.seed([0, 1])
    task.reset(np.arange(2))
    first = list(task.maps)
    task.reset(np.array([1]))
    assert task.maps[0] is first[0] and task.maps[1] != first[1]
    assert np.array_equal(task.goal[1], task.maps[1].goals[0])
    again = NavigationTask(num_worlds=2, map="random:clutter")
    again.seed([0, 1])
    again.reset(np.arange(2))
    assert again.maps == first  # seeded: same rooms
    att = AttendingTask(num_worlds=2, map="random", side="left")
    att.seed([3, 4])
    att.reset(np.arange(2))
    assert all(m.person is not None for m in att.maps)
    with pytest.raises(ValueError, match="random:<name>"):
        NavigationTask(num_worlds=1, map="random:jungle")
