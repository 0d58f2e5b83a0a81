"""From map files to batched simulator state."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from alongside.sim.maps import HumanSpec, MapSpec
from alongside.sim.world import (
    HUMAN_APF,
    HUMAN_PATH,
    HUMAN_STATIC,
    Geometry,
    SimState,
    make_geometry,
    make_humans,
    make_state,
    seed_worlds,
)

__all__ = ["geometry_from_maps", "humans_from_maps", "state_from_maps", "sample_start", "reset_humans"]

_KINDS = {"static": HUMAN_STATIC, "path": HUMAN_PATH, "apf": HUMAN_APF}


def geometry_from_maps(specs: Sequence[MapSpec]) -> Geometry:
    """Static obstacles of one world per map."""
    circles = [np.array([(c.x, c.y, c.r) for c in s.cylinders], float).reshape(-1, 3) for s in specs]
    boxes = [np.array([(b.x, b.y, b.w, b.h, b.yaw) for b in s.boxes], float).reshape(-1, 5) for s in specs]
    segments = [np.array([(w.x0, w.y0, w.x1, w.y1) for w in s.border_segments()], float).reshape(-1, 4) for s in specs]
    return make_geometry(circles, boxes, segments)


def _human_dict(h: HumanSpec) -> dict:
    return dict(x=h.x, y=h.y, heading=h.heading, radius=h.radius, kind=_KINDS[h.kind], speed=h.speed,
                path=np.asarray(h.path, float).reshape(-1, 2), loop=h.loop)


def humans_from_maps(specs: Sequence[MapSpec]):
    """Humans of one world per map; the target person, where a map has one, is human 0."""
    lists, has_person = [], []
    for s in specs:
        hs = ([s.person] if s.person is not None else []) + list(s.humans)
        lists.append([_human_dict(h) for h in hs])
        has_person.append(s.person is not None)
    return make_humans(len(specs), lists, np.array(has_person))


def reset_humans(state: SimState, specs: Sequence[MapSpec], worlds: np.ndarray) -> None:
    """Put the humans of the given worlds back at their initial poses and first waypoints."""
    fresh = humans_from_maps([specs[b] for b in worlds])
    h = state.humans
    nh = fresh.pose.shape[1]
    h.pose[worlds, :nh] = fresh.pose
    h.path_idx[worlds, :nh] = 0


def sample_start(spec: MapSpec, gen: np.random.Generator) -> np.ndarray:
    """A robot start pose (x, y, yaw) drawn from the map's fixed starts or its start region."""
    if spec.robot_start_region is not None:
        reg = spec.robot_start_region
        return np.array([gen.uniform(*reg.x), gen.uniform(*reg.y), gen.uniform(*reg.yaw)])
    p = spec.robot_starts[int(gen.integers(len(spec.robot_starts)))]
    return np.array([p.x, p.y, p.yaw])


def state_from_maps(specs: Sequence[MapSpec], seed: int | np.random.SeedSequence = 0) -> tuple[SimState, list[np.random.Generator]]:
    """A fresh state with one world per map and the robots at a sampled start; also returns the
    per-world numpy generators split from ``seed`` (for later resets)."""
    gens, rng_state = seed_worlds(seed, len(specs))
    state = make_state(geometry_from_maps(specs), humans_from_maps(specs), rng_state)
    for b, s in enumerate(specs):
        state.robot.pose[b] = sample_start(s, gens[b])
    return state, gens
