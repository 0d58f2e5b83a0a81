"""From map files to batched simulator state."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from alongside.limits import check_memory, memory_budget
from alongside.sim.maps import HumanSpec, MapSpec
from alongside.sim.world import (
    HUMAN_APF,
    HUMAN_ORCA,
    HUMAN_PATH,
    HUMAN_SFM,
    HUMAN_STATIC,
    Geometry,
    SimState,
    box_rows,
    make_geometry,
    make_humans,
    make_state,
    seed_worlds,
)

__all__ = ["geometry_from_maps", "humans_from_maps", "state_from_maps", "sample_start", "reset_humans", "load_world"]

_KINDS = {"static": HUMAN_STATIC, "path": HUMAN_PATH, "apf": HUMAN_APF, "sfm": HUMAN_SFM, "orca": HUMAN_ORCA}
_GOAL_KINDS = ("apf", "sfm", "orca")  # their goals ride in the path arrays (the kernels walk them in turn)


def _arrays(s: MapSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return (np.array([(c.x, c.y, c.r) for c in s.cylinders], float).reshape(-1, 3),
            np.array([(b.x, b.y, b.w, b.h, b.yaw) for b in s.boxes], float).reshape(-1, 5),
            np.array([(w.x0, w.y0, w.x1, w.y1) for w in s.border_segments()], float).reshape(-1, 4))


def geometry_from_maps(specs: Sequence[MapSpec], capacity: dict[str, int] | None = None) -> Geometry:
    """Static obstacles of one world per map (``capacity``: see ``make_geometry``)."""
    circles, boxes, segments = zip(*(_arrays(s) for s in specs)) if specs else ((), (), ())
    return make_geometry(list(circles), list(boxes), list(segments), capacity)


def _human_dict(h: HumanSpec, person: bool = False) -> dict:
    # the target person never yields to the robot (Follow-Bench's rule: he is followed, not avoided)
    return dict(x=h.x, y=h.y, heading=h.heading, radius=h.radius, kind=_KINDS[h.kind], speed=h.speed,
                path=np.asarray(h.goals if h.kind in _GOAL_KINDS else h.path, float).reshape(-1, 2), loop=h.loop,
                yields=h.yields and not person, dwell=h.dwell if h.kind == "path" else ())


def humans_from_maps(specs: Sequence[MapSpec], capacity: dict[str, int] | None = None):
    """Humans of one world per map; the target person, where a map has one, is human 0."""
    lists, has_person, made = [], [], {}
    for s in specs:
        if id(s) not in made:  # worlds of one map share its rows (a batch of 64 of a crowded map)
            person = [_human_dict(s.person, person=True)] if s.person is not None else []
            made[id(s)] = person + [_human_dict(h) for h in s.humans]
        lists.append(made[id(s)])
        has_person.append(s.person is not None)
    return make_humans(len(specs), lists, np.array(has_person), capacity)


def load_world(state: SimState, b: int, spec: MapSpec) -> None:
    """Rewrite world b of ``state`` in place with the map ``spec`` (obstacles and humans, at
    their initial poses): a procedural room drawn for a new episode. The state's arrays must
    have room for it (``state_from_maps(..., capacity=...)``)."""
    g, h = state.geometry, state.humans
    circles, boxes, segments = _arrays(spec)
    fresh = humans_from_maps([spec])
    npath = fresh.path.shape[2]
    for name, have, need in (("circles", g.circles.shape[1], len(circles)), ("boxes", g.boxes.shape[1], len(boxes)),
                             ("segments", g.segments.shape[1], len(segments)), ("humans", h.pose.shape[1], fresh.n[0]),
                             ("path", h.path.shape[2], int(fresh.path_len[0].max(initial=0)))):
        if need > have:
            raise ValueError(f"{spec.source}: {need} {name} do not fit the state's {have}. Fix: build the state "
                             f"with state_from_maps(..., capacity={{'{name}': {need}}}) or more.")
    g.circles[b, : len(circles)] = circles
    g.n_circles[b] = len(circles)
    g.boxes[b, : len(boxes)] = box_rows(boxes)
    g.n_boxes[b] = len(boxes)
    g.segments[b, : len(segments)] = segments
    g.n_segments[b] = len(segments)
    k = int(fresh.n[0])
    for name in ("pose", "radius", "kind", "speed", "path_len", "path_idx", "loop", "vel", "yields", "memory", "wait"):
        getattr(h, name)[b, :k] = getattr(fresh, name)[0, :k]
    h.clock[b] = 0.0  # the walkers decide at the next tick
    for name in ("path", "dwell"):
        rows = getattr(h, name)
        rows[b, :k] = 0.0
        rows[b, :k, : min(npath, rows.shape[2])] = getattr(fresh, name)[0, :k, : rows.shape[2]]
    h.n[b] = k
    h.has_person[b] = fresh.has_person[0]


def reset_humans(state: SimState, specs: Sequence[MapSpec], worlds: np.ndarray) -> None:
    """Put the humans of the given worlds back at their initial poses and first waypoints, at
    rest, with nothing remembered (no stand at a waypoint left)."""
    fresh = humans_from_maps([specs[b] for b in worlds])
    h = state.humans
    nh = fresh.pose.shape[1]
    h.pose[worlds, :nh] = fresh.pose
    h.path_idx[worlds, :nh] = 0
    h.vel[worlds, :nh] = 0.0
    h.memory[worlds, :nh] = 0.0
    h.wait[worlds, :nh] = 0.0
    h.clock[worlds] = 0.0


def sample_start(spec: MapSpec, gen: np.random.Generator) -> np.ndarray:
    """A robot start pose (x, y, yaw) drawn from the map's fixed starts or its start region."""
    if spec.robot_start_region is not None:
        reg = spec.robot_start_region
        return np.array([gen.uniform(*reg.x), gen.uniform(*reg.y), gen.uniform(*reg.yaw)])
    p = spec.robot_starts[int(gen.integers(len(spec.robot_starts)))]
    return np.array([p.x, p.y, p.yaw])


def _check_memory(specs: Sequence[MapSpec], capacity: dict[str, int]) -> None:
    """Refuse a state whose arrays (padded to the largest world) would not fit the memory
    budget, before they are allocated."""
    if not specs:
        return
    nh = max(capacity.get("humans", 1), max(len(s.humans) + (s.person is not None) for s in specs))
    npath = max(capacity.get("path", 1), max((len(h.path) or len(h.goals) for s in specs for h in s.humans),
                                             default=1))
    nc = max(capacity.get("circles", 1), max(len(s.cylinders) for s in specs))
    nb = max(capacity.get("boxes", 1), max(len(s.boxes) for s in specs))
    ns = max(capacity.get("segments", 1), max(len(s.border_segments()) for s in specs))
    per_world = nh * (24 * npath + 120) + 24 * nc + 96 * nb + 32 * ns + 4096  # bytes, the arrays' rows
    budget = memory_budget()
    fits = budget // per_world
    check_memory(f"{len(specs):,} worlds of {nh:,} humans ({npath:,} waypoints each), {nc:,} circles, {nb:,} boxes "
                 f"and {ns:,} walls", len(specs) * per_world,
                 f"run at most {fits:,} worlds together, or give the map fewer humans, waypoints or obstacles",
                 budget=budget)


def state_from_maps(specs: Sequence[MapSpec], seed: int | np.random.SeedSequence = 0,
                    capacity: dict[str, int] | None = None) -> tuple[SimState, list[np.random.Generator]]:
    """A fresh state with one world per map and the robots at a sampled start; also returns the
    per-world numpy generators split from ``seed`` (for later resets). ``capacity``: room for at
    least this many circles, boxes, segments, humans and path waypoints per world, for worlds
    rewritten later by ``load_world``."""
    _check_memory(specs, capacity or {})
    gens, rng_state = seed_worlds(seed, len(specs))
    state = make_state(geometry_from_maps(specs, capacity), humans_from_maps(specs, capacity), rng_state)
    for b, s in enumerate(specs):
        state.robot.pose[b] = sample_start(s, gens[b])
    return state, gens
