"""The field's scenes (alongside.sim.field): every family draws valid scenes (the map-file rules,
clear starts, a robot behind or beside the target, his path clear, the crowd's goals clear and
reachable), seeds reproduce, the seed ranges never meet, the families' ranges hold, names
select families, bad names and parameters are refused with a fix, and the budget m is the
walker's own time."""

import dataclasses
import itertools
import math

import numpy as np
import pytest

from alongside import sim
from alongside.sim.build import state_from_maps
from alongside.sim.field import (
    FAMILIES,
    PATH_KINDS,
    SPLITS,
    STEP_S,
    FieldParams,
    FieldScene,
    draw_scene,
    field_capacity,
    field_suite,
    generate_scene,
    path_kind,
    scene_yaml,
    target_budget,
)
from alongside.sim.grid import Grid, clearance, spec_arrays
from alongside.sim.maps import parse_map
from alongside.sim.procgen import eval_rooms, room_map
from alongside.sim.robots import load_robot

P = FieldParams()
PEOPLE = {"corridor": P.corridor_people, "doorway": P.doorway_people, "intersection": P.intersection_people,
          "clutter": P.clutter_people, "circular": P.flow_people, "perpendicular": P.flow_people,
          "parallel": P.flow_people}
START = {"clutter": P.clutter_start, "circular": P.flow_start, "perpendicular": P.flow_start,
         "parallel": P.flow_start}


def _statics(spec):
    circles, boxes, segs, _ = spec_arrays(spec)
    return circles, boxes, segs


def _densify(path, step=0.05):
    pts = [path[:1]]
    for a, b in itertools.pairwise(path):
        k = max(1, math.ceil(np.hypot(*(b - a)) / step))
        pts.append(a + np.linspace(0, 1, k + 1)[1:, None] * (b - a))
    return np.concatenate(pts)


def check_scene(spec: FieldScene, p: FieldParams = P) -> None:
    """Every rule a field scene keeps (see the module's docstring)."""
    again = parse_map(scene_yaml(spec), source=f"<{spec.name}>")  # the map loader's own checks: no overlaps, inside
    assert again.width == pytest.approx(spec.width, abs=1e-3) and len(again.humans) == len(spec.humans)
    statics = _statics(spec)
    person, start = spec.person, spec.robot_starts[0]
    path = np.array(person.path)
    assert (person.x, person.y) == person.path[0] and person.kind == "path" and person.radius == p.person_radius
    # the target's path keeps target_clearance from every surface and stays inside the world
    assert clearance(_densify(path), *statics).min() >= p.target_clearance - 1e-6
    assert (path >= 0).all() and (path[:, 0] <= spec.width).all() and (path[:, 1] <= spec.height).all()
    # the robot starts clear of every body, behind or beside him at the family's distance, facing his way
    xy = np.array([start.x, start.y])
    need = p.robot_radius + p.start_clearance
    assert need <= start.x <= spec.width - need and need <= start.y <= spec.height - need
    assert clearance(xy[None], *statics)[0] >= need - 1e-6
    people = np.array([(h.x, h.y) for h in spec.humans]).reshape(-1, 2)
    assert (np.hypot(*(people - xy).T) >= 1.5 - 1e-9).all()
    heading = math.atan2(path[1, 1] - path[0, 1], path[1, 0] - path[0, 0])
    u, n = np.array([math.cos(heading), math.sin(heading)]), np.array([-math.sin(heading), math.cos(heading)])
    rel = xy - path[0]
    lo, hi = START.get(spec.family, P.layout_start)
    if spec.start_mode == "behind":
        assert -rel @ u == pytest.approx(np.hypot(*rel), abs=1e-9) and lo <= -rel @ u <= hi
    else:
        lateral = rel @ n if spec.start_mode == "left" else -(rel @ n)
        assert lo - 1e-9 <= lateral <= hi + 1e-9 and 0.0 <= -(rel @ u) <= 0.5 + 1e-9
    assert abs(math.remainder(start.yaw - heading, 2 * math.pi)) <= math.radians(15) + 1e-9
    # the crowd: the family's count, the kind asked for, goals clear and reachable from the target's start
    lo_n, hi_n = PEOPLE[spec.family]
    assert lo_n <= len(spec.humans) <= hi_n
    grid = Grid((*statics, np.zeros((0, 3))), spec.width, spec.height, p.person_radius + 0.05, 0.2)
    seen = grid.reached_from(path[0])
    for h in spec.humans:
        assert h.kind == p.crowd_kind and p.crowd_speed[0] <= h.speed <= p.crowd_speed[1] and h.goals
        assert clearance(np.array(h.goals), *statics).min() >= p.goal_clearance - 1e-6
        assert grid.hits(seen, np.array([(h.x, h.y), *h.goals])).all()
    # the target's speed and the budget m
    lo_v, hi_v = p.speed_range
    assert lo_v <= person.speed <= hi_v
    assert spec.budget_steps == target_budget(path, person.speed, person.dwell) > 0
    # a stop-and-go target stands 2–6 s at 2–4 interior waypoints, and only there
    dwell = np.array(person.dwell)
    if spec.path_kind == "stop_and_go":
        stops = dwell[dwell > 0]
        assert len(dwell) == len(path) and dwell[0] == dwell[-1] == 0.0
        assert p.stop_count[0] <= len(stops) <= p.stop_count[1] and (stops >= p.stop_time[0]).all()
        assert (stops <= p.stop_time[1]).all() and dict(spec.drawn)["stop_time"] == pytest.approx(stops.sum())
        assert "stop-and-go" in spec.description
    else:
        assert person.dwell == ()
    assert spec.max_steps == (2 * spec.budget_steps if spec.humans else spec.budget_steps)
    assert spec.lost_steps == spec.budget_steps // 2


@pytest.mark.parametrize("family", FAMILIES)
def test_every_family_draws_valid_scenes_over_many_seeds(family):
    kinds = set()
    for split in SPLITS.values():
        for i in range(6):
            spec = generate_scene(family, split[0] + 37 * i)
            assert spec.family == family and spec.name == f"{family}-{split[0] + 37 * i}"
            check_scene(spec)
            kinds.add(spec.path_kind)
    assert kinds <= set(PATH_KINDS) and len(kinds) >= 2


@pytest.mark.parametrize("kind", PATH_KINDS)
def test_every_path_kind_fits_every_family(kind):
    p = FieldParams(path_kinds=(kind,))
    for family in FAMILIES:
        spec = generate_scene(family, 100_000 + len(family), p)
        assert spec.path_kind == kind
        check_scene(spec, p)
        path = np.array(spec.person.path)
        turns = np.degrees(np.abs(np.diff(np.unwrap(np.arctan2(*np.diff(path, axis=0).T[::-1])))))
        if kind == "straight":
            assert turns.max(initial=0.0) < 1e-6
        elif kind == "l_turn":
            assert turns.max() == pytest.approx(90.0) and turns.sum() == pytest.approx(90.0)
        elif kind == "u_turn":
            assert np.sort(turns)[-2:] == pytest.approx([90.0, 90.0]) and turns.sum() == pytest.approx(180.0)
            legs = np.diff(path, axis=0)
            assert np.dot(legs[0], legs[-1]) < 0  # he comes back the way he went
        elif kind == "stop_and_go":  # the shape this seed's layout drew, with stops on its legs
            plain = set(generate_scene(family, 100_000 + len(family)).person.path)
            assert plain <= set(spec.person.path)
            added = [j for j, q in enumerate(spec.person.path) if q not in plain]
            assert all(spec.person.dwell[j] > 0 for j in added) and (turns[np.array(added, int) - 1] < 1e-6).all()
        else:  # two full circles: 720° of turning, and he ends his eight where it began, heading his first way
            heading = np.unwrap(np.arctan2(*np.diff(path, axis=0).T[::-1]))
            assert abs(heading[1:-1].max() - heading[1:-1].min()) > 2 * math.pi - 0.5


def test_same_seed_same_scene_and_robots_of_every_speed_see_the_same_layout():
    a, b = generate_scene("doorway", 200_123), generate_scene("doorway", 200_123)
    assert a == b and scene_yaml(a) == scene_yaml(b)
    assert generate_scene("doorway", 200_124) != a
    assert generate_scene("corridor", 200_123).name != a.name
    fetch, fast = (FieldParams.for_robot(load_robot(name)) for name in ("fetch", "fast"))
    assert fetch == P and fast.robot_top_speed == 1.8 and fast.robot_radius == P.robot_radius
    a_fast = generate_scene("doorway", 200_123, fast)
    assert a_fast.boxes == a.boxes and a_fast.humans == a.humans and a_fast.person.path == a.person.path
    assert a_fast.person.speed > a.person.speed and a_fast.budget_steps < a.budget_steps


def test_the_target_speed_is_capped_by_the_robot():
    assert FieldParams(robot_top_speed=0.75).speed_range == pytest.approx((0.5, 0.65))  # Fetch
    assert FieldParams(robot_top_speed=1.8).speed_range == pytest.approx((0.5, 1.5))  # a fast base
    assert FieldParams(robot_top_speed=0.3).speed_range == pytest.approx((0.25, 0.25))  # slower than any range
    speeds = [generate_scene("circular", 200_000 + i, FieldParams(robot_top_speed=1.8)).person.speed for i in range(20)]
    assert 0.5 <= min(speeds) and max(speeds) <= 1.5 and max(speeds) > 1.0


def test_the_three_seed_ranges_are_apart_and_suites_draw_from_theirs():
    spans = sorted(SPLITS.values())
    assert all(a[1] <= b[0] for a, b in itertools.pairwise(spans))
    for split, (lo, hi) in SPLITS.items():
        scenes = field_suite(14, split)
        assert [s.family for s in scenes] == list(FAMILIES) * 2
        assert all(lo <= s.seed < hi for s in scenes) and {s.seed for s in scenes} == {lo, lo + 1}
    gen = np.random.default_rng(7)
    train = [draw_scene(FieldParams(), gen) for _ in range(10)]
    assert all(SPLITS["train"][0] <= s.seed < SPLITS["train"][1] for s in train)
    assert len({s.family for s in train}) > 2


def test_the_families_ranges_hold():
    for i in range(12):
        c = generate_scene("corridor", 200_000 + i)
        width = c.height if not c.boxes else c.height - c.boxes[0].h  # straight, or an L (a block inside it)
        assert 5.0 - 1e-2 <= width <= 7.0 + 1e-2
        assert dict(c.drawn)["width"] == pytest.approx(width, abs=2e-3)
        d = generate_scene("doorway", 200_000 + i)
        left, right = sorted(d.boxes, key=lambda b: b.x)
        door = (right.x - right.w / 2) - (left.x + left.w / 2)
        assert 2.5 <= door <= 3.4 and dict(d.drawn)["door"] == pytest.approx(door)
        x = generate_scene("intersection", 200_000 + i)
        sw, se = sorted(x.boxes, key=lambda b: (b.y, b.x))[:2]
        assert 4.0 <= (se.x - se.w / 2) - (sw.x + sw.w / 2) <= 6.0
        k = generate_scene("clutter", 200_000 + i)
        assert 10 <= len(k.boxes) <= 40 and all(0.7 <= min(b.w, b.h) and max(b.w, b.h) <= 2.0 for b in k.boxes)
        for family, (lo, hi) in PEOPLE.items():
            assert lo <= len(generate_scene(family, 100_500 + i).humans) <= hi


def test_names_select_families():
    doors = eval_rooms("suite:field/doorway", "follow", 5)
    assert [s.family for s in doors] == ["doorway"] * 5 and doors[0].seed == SPLITS["validation"][0]
    mixed = eval_rooms("suite:field", "follow", 14)
    assert [s for s in mixed if s.family == "doorway"] == doors[:2]  # the same scenes, whichever way asked
    sel = eval_rooms("suite:field-select/clutter", "follow", 2)
    assert all(s.family == "clutter" and SPLITS["select"][0] <= s.seed < SPLITS["select"][1] for s in sel)
    params = room_map("random:field/corridor", "follow")
    assert isinstance(params, FieldParams) and params.families == ("corridor",) and params.split == "train"
    assert draw_scene(params, np.random.default_rng(0)).family == "corridor"
    assert room_map("random:field", "attend").families == FAMILIES
    assert room_map("follow", "follow") == "follow" and eval_rooms("follow", "follow", 3) == "follow"


@pytest.mark.parametrize("call, words", [
    (lambda: eval_rooms("suite:field/doorways", "follow", 2), "'doorways' is not a field family. Fix:"),
    (lambda: room_map("random:field/hall", "follow"), "'hall' is not a field family. Fix:"),
    (lambda: eval_rooms("suite:fields", "follow", 2), "unknown field suite. Fix: use one of suite:field,"),
    (lambda: room_map("random:fields", "follow"), "not a field distribution. Fix: use random:field"),
    (lambda: room_map("random:field", "nav"), "no navigation goal"),
    (lambda: eval_rooms("suite:field", "nav", 2), "no navigation goal"),
    (lambda: field_suite(8000), "holds 1000 seeds per family. Fix: ask for 1 to 7000"),
    (lambda: generate_scene("hall", 1), "field family 'hall': unknown. Fix:"),
    (lambda: generate_scene("corridor", -1), "must be a whole number ≥ 0. Fix:"),
    (lambda: FieldParams(stop_count=(0, 2)), "stops at least once, for more than 0 s. Fix:"),
    (lambda: FieldParams(path_kinds=("zigzag",)), "'zigzag' is unknown. Fix:"),
    (lambda: FieldParams(crowd_kind="static"), "crowd_kind='static': not a kind of pedestrian that walks"),
    (lambda: FieldParams(corridor_width=(7.0, 5.0)), "need a range (low, high) with 0 ≤ low ≤ high. Fix:"),
    (lambda: FieldParams(corridor_people=(4.5, 28)), "counts are whole numbers. Fix:"),
    (lambda: FieldParams(door_width=(1.5, 2.0)), "no lane through the door"),
    (lambda: FieldParams(split="test"), "split='test': unknown. Fix:"),
])
def test_bad_names_and_parameters_get_one_line_with_the_fix(call, words):
    with pytest.raises(ValueError) as err:
        call()
    msg = str(err.value)
    assert words in msg and "Fix:" in msg and "\n" not in msg


def test_the_budget_is_the_walkers_own_time():
    # known value: 10 m at 1 m/s on 0.02 s ticks: 1 tick onto path[0], 500 ticks of 0.02 m → 10.02 s → 101 steps
    assert target_budget(np.array([[0.0, 0.0], [10.0, 0.0]]), 1.0) == 101
    ell = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]])  # 3 m and 4 m at 0.01 m a tick
    assert target_budget(ell, 0.5) == math.ceil((1 + 300 + 400) * 0.02 / STEP_S)
    # the simulator's scripted walker reaches the end of a scene's path within the budget, and not much sooner
    brisk = FieldParams(robot_top_speed=1.8, target_speed=(1.3, 1.5), path_kinds=("straight", "l_turn", "u_turn"))
    scenes = [generate_scene(f, 200_000 + i, brisk) for f in ("circular", "parallel") for i in range(2)]
    params = sim.SimParams()
    state, _ = state_from_maps(scenes)
    state.robot.pose[:] = (0.6, 0.6, 0.0)  # the corner, off every path
    done = np.full(len(scenes), -1)
    budget = np.array([s.budget_steps for s in scenes])
    for t in range(1, int(budget.max() * STEP_S / params.dt) + 10):
        sim.tick(state, params)
        end = (state.humans.path_idx[:, 0] >= state.humans.path_len[:, 0]) & (done < 0)
        done[end] = t
    assert (done > 0).all()
    walked = done * params.dt  # s
    assert (walked <= budget * STEP_S + 1e-9).all() and (walked > (budget - 1) * STEP_S - 0.03).all()


def test_stop_and_go_takes_its_share_and_its_budget_covers_the_stops():
    kinds = [path_kind(f, 200_000 + i) for f in FAMILIES for i in range(1000)]  # every validation scene
    for kind in PATH_KINDS:
        assert abs(kinds.count(kind) / len(kinds) - 1 / len(PATH_KINDS)) < 0.015, kind
    assert [generate_scene(f, 200_000 + i).path_kind for f in FAMILIES[:3] for i in range(3)] == \
        [kinds[1000 * j + i] for j in range(3) for i in range(3)]
    # the simulator's walker, stops and all, walks his path within the budget, and not much sooner
    brisk = FieldParams(robot_top_speed=1.8, target_speed=(1.3, 1.5), path_kinds=("stop_and_go",))
    scenes = [generate_scene(f, 200_000 + i, brisk) for f, i in (("circular", 0), ("parallel", 1), ("corridor", 3))]
    empty = [dataclasses.replace(s, humans=()) for s in scenes]  # the target alone: the budget needs no crowd
    params = sim.SimParams()
    state, _ = state_from_maps(empty)
    state.robot.pose[:] = (0.6, 0.6, 0.0)  # the corner, off every path
    done = np.full(len(scenes), -1)
    budget = np.array([s.budget_steps for s in scenes])
    for t in range(1, int(budget.max() * STEP_S / params.dt) + 10):
        sim.tick(state, params)
        end = (state.humans.path_idx[:, 0] >= state.humans.path_len[:, 0]) & (done < 0)
        done[end] = t
    walked = done * params.dt  # s
    assert (done > 0).all() and (walked <= budget * STEP_S + 1e-9).all() and (walked > (budget - 1) * STEP_S - 0.03).all()
    stood = np.array([sum(s.person.dwell) for s in scenes])
    plain = np.array([target_budget(s.person.path, s.person.speed) for s in scenes])
    assert (stood >= 4.0).all() and (np.abs((budget - plain) * STEP_S - stood) <= STEP_S).all()


def test_capacity_holds_every_scene_and_a_suite_runs_in_the_following_env():
    from alongside.integration.following import FollowingTask, FollowParams

    scenes = field_suite(7)
    cap = field_capacity(P)
    for s in scenes:
        assert len(s.humans) + 1 <= cap["humans"] and len(s.boxes) <= cap["boxes"]
        assert max(len(s.person.path), *(len(h.goals) for h in s.humans)) <= cap["path"]
    task = FollowingTask(num_worlds=len(scenes), map=scenes, params=FollowParams(interface="continuous"))
    task.seed(list(range(len(scenes))))
    task.reset(np.arange(len(scenes)))
    start = task.state.humans.pose[:, 0, :2].copy()
    for _ in range(20):
        obs, reward, _, _, _ = task.step(np.zeros((len(scenes), 2), np.float32))
    assert np.isfinite(obs).all() and np.isfinite(reward).all()
    assert (np.hypot(*(task.state.humans.pose[:, 0, :2] - start).T) > 0.5).all()  # every target walks
