"""Social-force (Helbing & Molnár 1995) and ORCA (van den Berg et al. 2011) pedestrians: known
values of both models, the compiled decisions against the numpy reference, no overlap over long
runs, counter-flows that get through, reciprocal avoidance, people who ignore the robot, and
results that do not depend on the batch."""

import dataclasses
import math

import numpy as np
import pytest

from alongside import sim
from alongside.sim import crowd_kernels
from alongside.sim.reference import decide_reference, orca_solve_reference

from .helpers import world

R = 0.25  # m, a pedestrian's radius
ROBOT_R = sim.RobotParams().radius
PARAMS = sim.SimParams()
WALK = PARAMS.walkers
KINDS = {"sfm": sim.HUMAN_SFM, "orca": sim.HUMAN_ORCA, "apf": sim.HUMAN_APF}


def ped(x, y, goals, kind, speed=1.2, yields=True, loop=False, heading=0.0):
    return dict(x=x, y=y, heading=heading, radius=R, kind=KINDS.get(kind, kind), speed=speed,
                path=np.asarray(goals, float).reshape(-1, 2), yields=yields, loop=loop)


def run(state, seconds, params=PARAMS, each=None):
    for _ in range(int(round(seconds / params.dt))):
        sim.tick(state, params)
        if each is not None:
            each(state)


def decide(state, b=0, params=PARAMS, robot_vel=(0.0, 0.0)):
    """One decision of world b's walkers, straight through the compiled kernel."""
    g, h = state.geometry, state.humans
    crowd_kernels.decide_world(b, state.robot.pose[b, 0], state.robot.pose[b, 1], robot_vel[0], robot_vel[1],
                               params.robot.radius, g.circles, g.n_circles, g.boxes, g.n_boxes, g.segments,
                               g.n_segments, h.pose, h.radius, h.kind, h.speed, h.path, h.path_len, h.path_idx,
                               h.loop, h.vel, h.yields, h.memory, h.n, params.walkers.array(), state.rng)


def worst_gaps(state):
    """Per world, the smallest edge-to-edge gap of any human to another human, to a static body
    and to the robot: (B, 3)."""
    g, h = state.geometry, state.humans
    out = np.full((state.batch, 3), np.inf)
    for b in range(state.batch):
        n = int(h.n[b])
        p, r = h.pose[b, :n, :2], h.radius[b, :n]
        pair = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1)) - r[:, None] - r[None]
        np.fill_diagonal(pair, np.inf)
        c = g.circles[b, : g.n_circles[b]]
        static = [(np.hypot(*(p[:, None] - c[None, :, :2]).transpose(2, 0, 1)) - c[:, 2]).ravel()]
        bx = g.boxes[b, : g.n_boxes[b]]  # (the point-to-box distance of the kernels, over all pairs)
        rel = p[:, None] - bx[None, :, :2]
        q = np.abs(np.stack([bx[:, 4] * rel[..., 0] + bx[:, 5] * rel[..., 1],
                             bx[:, 4] * rel[..., 1] - bx[:, 5] * rel[..., 0]], -1)) - bx[:, 2:4]
        static.append(np.where((q <= 0).all(-1), q.max(-1), np.hypot(*np.maximum(q, 0).transpose(2, 0, 1))).ravel())
        sg = g.segments[b, : g.n_segments[b]]
        e = sg[:, 2:] - sg[:, :2]
        u = np.clip(((p[:, None] - sg[:, :2]) * e).sum(-1) / (e**2).sum(-1), 0, 1)
        static.append(np.hypot(*(p[:, None] - sg[:, :2] - u[..., None] * e).transpose(2, 0, 1)).ravel())
        static_gap = min((x.reshape(n, -1) - r[:, None]).min(initial=np.inf) for x in static)
        robot = np.hypot(*(p - state.robot.pose[b, :2]).T) - r - ROBOT_R
        out[b] = pair.min(), static_gap, robot.min()
    return out


# ---- known values --------------------------------------------------------------------------
def test_social_force_of_a_standing_person_ahead_is_helbing_molnar_at_a_known_distance():
    # a walker at rest heading +x for its goal, a standing person 1.0 m ahead: the push is
    # V0/σ·exp(−(d − R)/σ) straight back (s = 0: b = d), the goal pull v0/τ straight on
    state = world(humans=[ped(3.0, 5.0, [(9.0, 5.0)], "sfm", speed=1.0), dict(x=4.0, y=5.0, heading=0.0, radius=R)],
                  pose=(9.5, 9.5, 0.0), segments=np.zeros((0, 4)))  # (the robot out of reach)
    p = dataclasses.replace(PARAMS, walkers=dataclasses.replace(WALK, jitter=0.0))
    decide(state, params=p)
    sf = WALK.sfm
    push = sf.v0_ped / sf.sigma * math.exp(-(1.0 - 2 * R) / sf.sigma)
    pull = 1.0 / sf.tau
    np.testing.assert_allclose(state.humans.vel[0, 0], (WALK.period * (pull - push), 0.0), atol=1e-12)


def test_social_force_from_behind_is_weighted_c():
    state = world(humans=[ped(3.0, 5.0, [(9.0, 5.0)], "sfm", speed=1.0), dict(x=2.0, y=5.0, heading=0.0, radius=R)],
                  pose=(9.5, 9.5, 0.0), segments=np.zeros((0, 4)))  # (the robot out of reach)
    p = dataclasses.replace(PARAMS, walkers=dataclasses.replace(WALK, jitter=0.0))
    decide(state, params=p)
    sf = WALK.sfm
    push = sf.c_behind * sf.v0_ped / sf.sigma * math.exp(-(1.0 - 2 * R) / sf.sigma)
    np.testing.assert_allclose(state.humans.vel[0, 0], (WALK.period * (1.0 / sf.tau + push), 0.0), atol=1e-12)


def test_wall_force_is_u0_over_r_at_the_centre_distance():
    # a wall 0.6 m below a walker at rest: U0/R·exp(−0.6/R) up, plus the goal pull along +x
    state = world(humans=[ped(3.0, 0.6, [(9.0, 0.6)], "sfm", speed=1.0)], segments=[(0, 0, 10, 0)],
                  pose=(9.5, 9.5, 0.0))
    p = dataclasses.replace(PARAMS, walkers=dataclasses.replace(WALK, jitter=0.0))
    decide(state, params=p)
    sf = WALK.sfm
    up = sf.u0_wall / sf.r_wall * math.exp(-0.6 / sf.r_wall)
    np.testing.assert_allclose(state.humans.vel[0, 0], WALK.period * np.array([1.0 / sf.tau, up]), atol=1e-12)


def test_orca_linear_program_known_values():
    proj = np.empty((8, 4))
    # one line: u_y ≥ 0.5 (direction (1, 0) has the permitted side on its left); preferred (1, 0)
    lines = np.array([[0.0, 0.5, 1.0, 0.0]])
    assert crowd_kernels.lp_solve(lines, 1, 0, 2.0, 1.0, 0.0, proj) == pytest.approx((1.0, 0.5))
    # the speed disc: the nearest permitted point of radius 1 toward (3, 0)
    assert crowd_kernels.lp_solve(lines, 0, 0, 1.0, 3.0, 0.0, proj) == pytest.approx((1.0, 0.0))
    # a corner: u_y ≥ 0.5 and u_x ≤ −0.2 (direction (0, 1))
    lines = np.array([[0.0, 0.5, 1.0, 0.0], [-0.2, 0.0, 0.0, 1.0]])
    assert crowd_kernels.lp_solve(lines, 2, 0, 2.0, 1.0, 0.0, proj) == pytest.approx((-0.2, 0.5))
    # no room (u_y ≥ 0.5 and u_y ≤ −0.5, both soft): the least violation of both is u_y = 0
    lines = np.array([[0.0, 0.5, 1.0, 0.0], [0.0, -0.5, -1.0, 0.0]])
    x, y = crowd_kernels.lp_solve(lines, 2, 0, 2.0, 1.0, 0.0, proj)
    assert y == pytest.approx(0.0, abs=1e-9) and abs(x) <= 2.0
    # the same with the first kept hard: it holds, the other takes the violation
    x, y = crowd_kernels.lp_solve(lines, 2, 1, 2.0, 1.0, 0.0, proj)
    assert y == pytest.approx(0.5, abs=1e-9)


def test_reference_solver_agrees_with_the_linear_program_on_random_lines():
    rng = np.random.default_rng(0)
    proj = np.empty((12, 4))
    for _ in range(300):
        n = int(rng.integers(1, 10))
        ang = rng.uniform(-np.pi, np.pi, n)
        d = np.stack([np.cos(ang), np.sin(ang)], -1)
        pts = rng.uniform(-1.0, 1.0, (n, 2))
        lines = np.column_stack([pts, d])
        pref = rng.uniform(-2, 2, 2)
        hard = int(rng.integers(0, 2)) if n > 1 else 0
        normals = np.stack([-d[:, 1], d[:, 0]], -1)
        c = (normals * pts).sum(-1)
        u_ref, t = orca_solve_reference(normals, c, hard, 1.5, pref)
        u = np.array(crowd_kernels.lp_solve(lines, n, hard, 1.5, pref[0], pref[1], proj))
        if u_ref is not None:
            np.testing.assert_allclose(u, u_ref, atol=1e-9)
        else:
            viol = c - normals @ u
            if hard and np.hypot(*pts[0]) < 1.5:  # (a hard line the disc can meet is met)
                assert viol[0] <= 1e-9
            assert np.hypot(*u) <= 1.5 + 1e-9 and viol[hard:].max() <= t + 1e-6


# ---- the compiled decisions against the numpy reference -------------------------------------
def _random_world(rng):
    circles = [(rng.uniform(2, 8), rng.uniform(2, 8), rng.uniform(0.2, 0.6)) for _ in range(rng.integers(0, 4))]
    boxes = [(rng.uniform(2, 8), rng.uniform(2, 8), rng.uniform(0.3, 1.2), rng.uniform(0.3, 1.2), rng.uniform(-3, 3))
             for _ in range(rng.integers(0, 3))]
    kinds = ["sfm", "orca", "sfm", "orca", sim.HUMAN_STATIC, "apf", sim.HUMAN_PATH]
    pts = []
    for _ in range(400):
        if len(pts) >= 14:
            break
        q = rng.uniform(0.5, 9.5, 2)
        if (any(np.hypot(*(q - a)) < 0.55 for a in pts) or any(np.hypot(*(q - c[:2])) < c[2] + 0.3 for c in circles)
                or any(np.hypot(*(q - bx[:2])) < 0.9 for bx in boxes)):
            continue
        pts.append(q)
    humans = [ped(q[0], q[1], rng.uniform(1, 9, (rng.integers(1, 4), 2)), kinds[rng.integers(len(kinds))],
                  speed=rng.uniform(0.5, 1.5), yields=bool(rng.integers(2)), loop=bool(rng.integers(2)),
                  heading=rng.uniform(-3, 3)) for q in pts]
    state = world(circles=circles, boxes=boxes, humans=humans, seed=int(rng.integers(1000)),
                  pose=(rng.uniform(1, 9), rng.uniform(1, 9), rng.uniform(-3, 3)))
    n = len(humans)
    h = state.humans
    h.vel[0, :n] = rng.uniform(-1.2, 1.2, (n, 2))
    h.path_idx[0, :n] = rng.integers(0, 3, n)
    h.memory[0, :n, 0] = rng.choice([0.0, 1.95, 0.5], n)  # about to stall, or not
    h.memory[0, :n, 1] = rng.choice([0.0, 0.0, 0.55], n)  # on a detour, or not
    h.memory[0, :n, 3] = rng.integers(0, 4, n)
    return state


def test_compiled_decisions_match_the_reference():
    rng = np.random.default_rng(7)
    checked = {"sfm": 0, "orca": 0, "orca_no_room": 0}
    for _ in range(120):
        state = _random_world(rng)
        robot_vel = rng.uniform(-1.0, 1.0, 2)
        ref = decide_reference(state, PARAMS, 0, robot_vel)
        decide(state, robot_vel=robot_vel)
        h = state.humans
        n = int(h.n[0])
        assert int(state.rng[0]) == ref["rng"]  # the same draws from the world's generator
        np.testing.assert_array_equal(h.path_idx[0], ref["path_idx"])
        np.testing.assert_allclose(h.memory[0, :n], ref["memory"][:n], atol=1e-12)
        for k in range(n):
            if h.kind[0, k] == sim.HUMAN_SFM:  # analytic gradient vs central differences
                np.testing.assert_allclose(h.vel[0, k], ref["vel"][k], atol=1e-7)
                checked["sfm"] += 1
            elif h.kind[0, k] == sim.HUMAN_ORCA:
                normals, c, hard, v_max, t = ref["lines"][k]
                u = h.vel[0, k]
                if np.isnan(ref["vel"][k]).any():  # no velocity meets every line: the least violation
                    viol = c - normals @ u
                    assert np.hypot(*u) <= v_max + 1e-9 and (viol[:hard] <= 1e-9).all()
                    assert viol[hard:].max() <= t + 1e-6
                    checked["orca_no_room"] += 1
                else:  # the nearest permitted velocity, found by enumeration
                    np.testing.assert_allclose(u, ref["vel"][k], atol=1e-9)
                    checked["orca"] += 1
    assert checked["sfm"] > 200 and checked["orca"] > 200 and checked["orca_no_room"] > 0, checked


# ---- no overlaps, ever ---------------------------------------------------------------------
def _dense_world(batch, seed):
    """B different cluttered rooms, each with a dense mixed crowd and the robot driving about."""
    rng = np.random.default_rng(seed)
    geos, crowds = [], []
    for _ in range(batch):
        circles = [(rng.uniform(2, 8), rng.uniform(2, 8), rng.uniform(0.2, 0.5)) for _ in range(3)]
        boxes = [(rng.uniform(2, 8), rng.uniform(2, 8), rng.uniform(0.4, 1.0), rng.uniform(0.4, 1.0),
                  rng.uniform(-3, 3)) for _ in range(2)]
        pts = []
        while len(pts) < 16:
            q = rng.uniform(0.6, 9.4, 2)
            if (all(np.hypot(*(q - a)) > 0.6 for a in pts) and all(np.hypot(*(q - c[:2])) > c[2] + 0.3 for c in circles)
                    and all(np.hypot(*(q - bx[:2])) > 1.0 for bx in boxes) and np.hypot(*(q - (5, 5))) > 0.7):
                pts.append(q)
        kinds = ["sfm"] * 6 + ["orca"] * 6 + ["apf"] * 2 + [sim.HUMAN_STATIC] * 2
        crowds.append([ped(q[0], q[1], rng.uniform(1, 9, (4, 2)), kinds[i], speed=rng.uniform(0.6, 1.6),
                           yields=bool(rng.random() < 0.7), loop=True) for i, q in enumerate(pts)])
        geos.append((circles, boxes))
    g = sim.make_geometry([np.array(c, float).reshape(-1, 3) for c, _ in geos],
                          [np.array(b, float).reshape(-1, 5) for _, b in geos],
                          [np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0]], float)] * batch)
    _, rng_state = sim.seed_worlds(seed, batch)
    state = sim.make_state(g, sim.make_humans(batch, crowds), rng_state)
    state.robot.pose[:] = (5.0, 5.0, 0.0)
    return state, rng


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_walkers_never_overlap_a_body_in_long_dense_runs(seed):
    state, rng = _dense_world(8, seed)
    worst = np.full(3, np.inf)
    start = state.humans.pose[:, :12, :2].copy()
    for t in range(4000):  # 80 s
        if t % 50 == 0:  # the robot drives about, into the crowd too
            state.robot.cmd[:] = np.column_stack([rng.uniform(-0.3, 1.0, 8), rng.uniform(-1.5, 1.5, 8)])
        sim.tick(state, PARAMS)
        if t % 5 == 0:
            worst = np.minimum(worst, worst_gaps(state).min(0))
    assert (worst >= -1e-9).all(), worst  # people, static bodies, the robot
    walked = np.hypot(*(state.humans.pose[:, :12, :2] - start).transpose(2, 0, 1))
    assert (walked > 0.5).mean() > 0.9  # and they walked


# ---- crowds get through each other ---------------------------------------------------------
def _corridor(kind, seed, n=10, width=6.0, length=24.0):
    """Two groups of n, 3 abreast, walking at each other along a corridor, each to the other's
    end in its own formation (nobody's goal lies behind someone who has already arrived)."""
    rng = np.random.default_rng(seed)
    segs = [(0, 0, length, 0), (0, width, length, width), (0, 0, 0, width), (length, 0, length, width)]
    humans, goals = [], []
    for side in (0, 1):
        for i in range(n):
            x = 2.0 + (i // 3) if side == 0 else length - 2.0 - (i // 3)
            y = 1.0 + (i % 3) * 2.0 + rng.uniform(-0.3, 0.3)
            gx = x + (length - 7.0) * (1 if side == 0 else -1)
            humans.append(ped(x, y, [(gx, y)], kind, rng.uniform(1.0, 1.4)))
            goals.append((gx, y))
    state = world(humans=humans, segments=segs, pose=(length / 2, -5.0, 0.0))  # the robot outside
    return state, np.array(goals)


@pytest.mark.parametrize(("kind", "within"), [("sfm", 45.0), ("orca", 25.0)])
@pytest.mark.parametrize("seed", [0, 1])
def test_counter_flows_pass_through_each_other_in_a_corridor(kind, within, seed):
    state, goals = _corridor(kind, seed)
    reached = np.zeros(len(goals), bool)
    worst = [np.inf]

    def note(s):
        reached[:] |= np.hypot(*(s.humans.pose[0, : len(goals), :2] - goals).T) < 0.6
        worst[0] = min(worst[0], worst_gaps(s)[0, 0])

    run(state, within, each=note)
    assert reached.all(), np.flatnonzero(~reached)
    assert worst[0] >= -1e-9


@pytest.mark.parametrize("kind", ["sfm", "orca"])
def test_counter_flows_get_through_a_doorway(kind):
    # 7 and 7 through a 2.5 m door (a waypoint before and after it), everybody across within 60 s
    rng = np.random.default_rng(0)
    door = 2.5
    segs = [(0, 0, 12, 0), (12, 0, 12, 12), (12, 12, 0, 12), (0, 12, 0, 0), (0, 6, 6 - door / 2, 6), (6 + door / 2, 6, 12, 6)]
    humans, side = [], []
    for s in (0, 1):
        for i in range(7):
            x = 3.5 + (i % 4) * 1.5 + rng.uniform(-0.2, 0.2)
            y = 2.0 + (i // 4) * 1.2 if s == 0 else 10.0 - (i // 4) * 1.2
            door_wp = [(6.0, 5.3), (6.0, 6.7)] if s == 0 else [(6.0, 6.7), (6.0, 5.3)]
            humans.append(ped(x, y, [*door_wp, (x, y + (7.6 if s == 0 else -7.6))], kind, rng.uniform(1.0, 1.4)))
            side.append(s)
    state = world(humans=humans, segments=segs, pose=(-5.0, -5.0, 0.0))
    side = np.array(side)
    across = np.zeros(14, bool)

    def note(s):
        y = s.humans.pose[0, :14, 1]
        across[:] |= np.where(side == 0, y > 7.0, y < 5.0)

    run(state, 60.0, each=note)
    assert across.all(), np.flatnonzero(~across)


# ---- reciprocal avoidance; people who ignore the robot --------------------------------------
def _lateral(kind_a, kind_b, seconds=8.0):
    state = world(humans=[ped(1.0, 5.0, [(9.0, 5.0)], kind_a), ped(9.0, 5.0, [(1.0, 5.0)], kind_b)],
                  pose=(5.0, 0.5, 0.0))
    dev = np.zeros(2)

    def note(s):
        dev[:] = np.maximum(dev, np.abs(s.humans.pose[0, :2, 1] - 5.0))

    run(state, seconds, each=note)
    return dev, state


def test_two_orca_walkers_on_a_collision_course_both_deviate():
    dev, state = _lateral("orca", "orca")
    assert (dev > 0.1).all(), dev
    assert abs(dev[0] - dev[1]) <= 0.2 * dev.max(), dev  # each takes half
    assert np.hypot(*(state.humans.pose[0, 0, :2] - (9, 5))) < WALK.arrive_tol + 0.05  # and both arrive


def test_an_orca_walker_takes_the_whole_manoeuvre_against_a_scripted_walker():
    dev, _ = _lateral("orca", sim.HUMAN_PATH)
    assert dev[1] < 1e-9 and dev[0] > 0.2, dev  # the scripted walker goes straight, the other round him


@pytest.mark.parametrize("kind", ["sfm", "orca", "apf"])
def test_people_who_do_not_yield_walk_into_the_robot_and_the_others_go_round(kind):
    # the robot stands on the straight line between each walker and its goal
    closest = {}
    for yields in (True, False):
        state = world(humans=[ped(1.0, 5.0, [(9.0, 5.0)], kind, speed=1.0, yields=yields)], pose=(5.0, 5.0, 0.0))
        gap, dev = [np.inf], [0.0]

        def note(s, gap=gap, dev=dev):
            gap[0] = min(gap[0], worst_gaps(s)[0, 2])
            if s.humans.pose[0, 0, 0] < 4.0:  # before he reaches the robot
                dev[0] = max(dev[0], abs(s.humans.pose[0, 0, 1] - 5.0))

        run(state, 20.0, each=note)
        closest[yields] = (gap[0], dev[0], state.humans.pose[0, 0, :2].copy())
    gap, _, end = closest[True]
    # they keep the robot's berth (outside its collision skin), ORCA its safety margin on top
    room = WALK.robot_berth + (WALK.orca.safety if kind == "orca" else 0.0) - 1e-3
    assert gap > room and np.hypot(*(end - (9, 5))) < 0.5, closest  # round the robot, with room, to the goal
    gap, dev, end = closest[False]
    assert -1e-9 <= gap < 1e-3 and dev < 0.05, closest  # straight on, stopped at contact (never through)


def test_the_target_person_never_yields():
    from alongside.sim.build import state_from_maps
    from alongside.sim.maps import parse_map

    spec = parse_map("""
version: 1
width: 10
height: 10
person: {kind: orca, x: 1, y: 5, goals: [[9, 5]], speed: 1.0}
humans:
  - {kind: orca, x: 1, y: 8, goals: [[9, 8]], speed: 1.0}
robot_starts: [{x: 5, y: 5, yaw_deg: 0}]
""")
    state, _ = state_from_maps([spec])
    assert state.humans.yields[0].tolist()[:2] == [False, True]
    run(state, 8.0)
    assert 5.0 - state.humans.pose[0, 0, 0] == pytest.approx(R + ROBOT_R, abs=1e-3)  # walked into the robot


# ---- goals, and the same numbers whatever the batch ----------------------------------------
@pytest.mark.parametrize("kind", ["sfm", "orca"])
def test_walkers_take_their_goals_in_turn_and_stand_at_the_last(kind):
    goals = [(8.0, 2.0), (8.0, 8.0), (2.0, 8.0)]
    once = world(humans=[ped(2.0, 2.0, goals, kind)], pose=(0.6, 0.6, 0.0))
    run(once, 25.0)
    h = once.humans
    assert h.path_idx[0, 0] == 2 and np.hypot(*(h.pose[0, 0, :2] - goals[2])) < WALK.arrive_tol
    assert np.hypot(*h.vel[0, 0]) < 1e-6  # standing
    looping = world(humans=[ped(2.0, 2.0, goals, kind, loop=True)], pose=(0.6, 0.6, 0.0))
    seen = []
    run(looping, 30.0, each=lambda s: seen.append(int(s.humans.path_idx[0, 0])))
    assert 2 in seen and 0 in seen[seen.index(2):]  # after the last goal, round again


def test_walkers_are_deterministic_and_identical_whatever_the_batch():
    ref, _ = _dense_world(1, 11)
    one = ref.humans
    cmds = np.random.default_rng(5).uniform(-1.0, 1.0, (40, 2))

    def drive(state, ticks=2000):
        for t in range(ticks):
            if t % 50 == 0:
                state.robot.cmd[:] = cmds[t // 50]
            sim.tick(state, PARAMS)

    drive(ref)
    again, _ = _dense_world(1, 11)
    drive(again)
    np.testing.assert_array_equal(again.humans.pose, one.pose)
    for batch in (2, 7, 64):
        state, _ = _dense_world(batch, 12)  # other worlds everywhere, world 11's copy in the first and last slot
        src, _ = _dense_world(1, 11)
        for slot in (0, batch - 1):
            for name in ("pose", "radius", "kind", "speed", "path", "path_len", "path_idx", "loop", "vel", "yields",
                         "memory"):
                getattr(state.humans, name)[slot] = getattr(src.humans, name)[0]
            state.humans.n[slot] = src.humans.n[0]
            for name in ("circles", "n_circles", "boxes", "n_boxes", "segments", "n_segments"):
                arr = getattr(state.geometry, name)
                arr[slot] = 0
                arr[slot, ...] = getattr(src.geometry, name)[0] if arr.ndim == 1 else \
                    np.pad(getattr(src.geometry, name)[0], ((0, arr.shape[1] - getattr(src.geometry, name).shape[1]), (0, 0)))
            state.rng[slot] = src.rng[0]
        drive(state)
        for slot in (0, batch - 1):
            np.testing.assert_array_equal(state.humans.pose[slot], one.pose[0])
            np.testing.assert_array_equal(state.humans.vel[slot], one.vel[0])


def test_advance_walks_them_as_tick_does():
    a, _ = _dense_world(2, 3)
    b, _ = _dense_world(2, 3)
    a.robot.cmd[:] = b.robot.cmd[:] = (0.4, 0.3)
    spec = sim.StepSpec(procedure="fixed", fixed_duration=0.1)
    for _ in range(100):
        sim.advance(a, PARAMS, spec, np.zeros((2, 2)), np.full(2, -1.0))
    run(b, 10.0)
    np.testing.assert_array_equal(a.humans.pose, b.humans.pose)


@pytest.mark.parametrize(("cls", "field", "value"), [
    (sim.WalkerParams, "period", 0.0), (sim.WalkerParams, "neighbours", 0), (sim.WalkerParams, "neighbours", 2.5),
    (sim.WalkerParams, "reach", -1.0), (sim.WalkerParams, "speed_factor", 0.0), (sim.WalkerParams, "jitter", -0.1),
    (sim.SocialForceParams, "tau", 0.0), (sim.SocialForceParams, "sigma", -0.3), (sim.SocialForceParams, "phi", 4.0),
    (sim.SocialForceParams, "c_behind", 1.5), (sim.OrcaParams, "tau", 0.0), (sim.OrcaParams, "safety", -0.01),
])
def test_walker_params_are_checked(cls, field, value):
    with pytest.raises(ValueError, match=field):
        cls(**{field: value})
