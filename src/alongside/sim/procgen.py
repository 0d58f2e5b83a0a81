"""Procedural worlds: a seeded generator of rooms for training and validating skills that work in
rooms they were not trained in.

A room is a rectangle with border walls, thin interior walls each broken by a doorway,
cylinders, rotated boxes and static human models; for navigation a robot start and a goal the
robot can reach, for attending and following a target person (standing, or walking a path) with
free attending spots and a robot start. Every world passes the rules of a map file (bodies do
not overlap, starts and goals are clear of every body by the robot's radius plus
``clearance``) and a path check: the goal (or a spot) is reachable from the start on a grid
whose free cells keep ``path_clearance`` from every surface, so a robot that never comes within
ε_obs of a surface can get there.

:func:`generate_room` returns a :class:`~alongside.sim.maps.MapSpec`, so a generated room is
used, drawn and written out (:func:`room_yaml`) like any map file. Sampling is vectorized per
room (candidate points, clearances and the grid are numpy arrays; the grid search is compiled);
the counts of obstacles follow a ``density`` in [0, 1] that a curriculum may raise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from alongside.sim.crowd import CrowdParams, add_pedestrians
from alongside.sim.grid import DistanceField, Grid, clearance, distance_field, path_waypoints, reachable
from alongside.sim.maps import HUMAN_RADIUS, ROBOT_RADIUS, Box, Cylinder, HumanSpec, MapSpec, Pose, Segment, map_yaml

__all__ = ["ROOM_TASKS", "RoomParams", "ROOM_PRESETS", "TASK_DEFAULTS", "room_params", "generate_room", "room_capacity",
           "clearance", "reachable", "distance_field", "DistanceField", "room_yaml", "room_category", "path_waypoints", "SUITE_CATEGORIES", "SUITE_SEEDS", "generated_suite", "room_map", "eval_rooms",
           "CrowdParams", "add_pedestrians"]

ROOM_TASKS = ("nav", "attend", "follow")
_TRIES = 60  # rooms drawn before giving up on the obstacle layout (then the obstacles thin out)
_CANDIDATES = 96  # candidate points per draw of a start, goal or person


@dataclass(frozen=True)
class RoomParams:
    """A distribution of rooms (m, rad; integer ranges are inclusive)."""

    task: str = "nav"  # "nav": start + goal | "attend": person + start behind him | "follow": person + start far off
    width: tuple[float, float] = (8.0, 16.0)  # m, room width drawn from this range
    height: tuple[float, float] = (8.0, 16.0)  # m
    walls: tuple[int, int] = (0, 2)  # interior thin walls across the room, each with one doorway
    baffles: tuple[int, int] = (0, 0)  # walls from alternate sides across the long axis, the gap at the free end (a slalom)
    baffle_gap: tuple[float, float] = (1.8, 3.0)  # m between consecutive baffles
    mix: tuple[str, ...] = ()  # each room drawn from one of these ROOM_PRESETS in turn at random (a mixture)
    doorway: tuple[float, float] = (1.3, 2.0)  # m, doorway width
    cylinders: tuple[int, int] = (2, 10)  # count at full density
    cylinder_r: tuple[float, float] = (0.15, 0.5)  # m
    boxes: tuple[int, int] = (1, 6)
    box_side: tuple[float, float] = (0.3, 1.6)  # m, each side of a box
    humans: tuple[int, int] = (0, 3)  # static human models
    clearance: float = 0.2  # m beyond the robot's radius around starts, goals and spots (the attending start rule)
    # m, the disc about the turning point that holds the robot (fetch's 0.30; a profile's
    # ``footprint.circumscribed``): starts, goals, spots and a walking person's spots keep it + clearance
    robot_radius: float = ROBOT_RADIUS
    path_clearance: float = 0.45  # m from any surface for a grid cell of the reachability check
    goal_distance: tuple[float, float] = (3.0, 12.0)  # m from the start (nav); at low density the range is shorter
    start_distance: tuple[float, float] = (1.5, 4.0)  # m, attend: behind the person; follow: from him
    start_lateral: float = 2.0  # m, attend: start at most this far to his side
    near_person: tuple[int, int] = (0, 0)  # attend/follow: extra pillars or a wall 1–2 m from the person
    walk_prob: float = 0.0  # attend/follow: probability the person walks a path
    walk_speed: tuple[float, float] = (0.3, 0.8)  # m/s
    walk_turns: tuple[int, int] = (1, 3)  # waypoints of his path (a turn at each)
    density_episodes: int = 0  # curriculum: episodes over which the counts grow from density_start to 1 (0: none)
    density_start: float = 0.0  # the first rooms are empty but for the border (and the person)
    grid: float = 0.15  # m, cell of the reachability grid

    def __post_init__(self) -> None:
        if self.task not in ROOM_TASKS:
            raise ValueError(f"RoomParams.task={self.task!r}: unknown. Fix: use one of {list(ROOM_TASKS)}.")
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "mix":
                unknown = [m for m in v if m not in ROOM_PRESETS or ROOM_PRESETS[m].get("mix")]
                if unknown:
                    raise ValueError(f"RoomParams.mix={v}: {unknown} are not plain ROOM_PRESETS. Fix: use some of "
                                     f"{sorted(k for k, d in ROOM_PRESETS.items() if not d.get('mix'))}.")
            elif isinstance(v, tuple):
                if len(v) != 2 or not all(isinstance(x, (int, float)) and math.isfinite(x) for x in v) or v[0] > v[1] \
                        or v[0] < 0:
                    raise ValueError(f"RoomParams.{f.name}={v}: need a range (low, high) with 0 ≤ low ≤ high. "
                                     f"Fix: e.g. {getattr(RoomParams, f.name)}.")
            elif isinstance(v, float) and not math.isfinite(v):
                raise ValueError(f"RoomParams.{f.name}={v}: must be finite.")
        if self.width[0] < 4.0 or self.height[0] < 4.0:
            raise ValueError(f"RoomParams: rooms must be at least 4 m wide and high, got width {self.width}, "
                             f"height {self.height}. Fix: use e.g. (8, 16).")
        if not (self.clearance >= 0 and self.path_clearance >= ROBOT_RADIUS and self.grid > 0 and self.robot_radius > 0):
            raise ValueError(f"RoomParams: need clearance ≥ 0, path_clearance ≥ the robot radius ({ROBOT_RADIUS} m), "
                             "grid > 0 and robot_radius > 0. Fix: use clearance 0.15, path_clearance 0.45, grid 0.1, "
                             f"robot_radius {ROBOT_RADIUS}.")
        if self.doorway[0] < 2 * self.path_clearance:
            raise ValueError(f"RoomParams.doorway={self.doorway}: a doorway narrower than 2 × path_clearance "
                             f"({2 * self.path_clearance:.2f} m) cannot be passed. Fix: widen it.")
        if not 0.0 <= self.walk_prob <= 1.0 or not 0.0 <= self.density_start <= 1.0:
            raise ValueError("RoomParams: walk_prob and density_start must be in [0, 1].")
        if self.density_episodes < 0:
            raise ValueError(f"RoomParams.density_episodes={self.density_episodes}: must be ≥ 0.")

    def density(self, episode: int) -> float:
        """The curriculum's density for an episode index (1 without a curriculum)."""
        if self.density_episodes <= 0:
            return 1.0
        frac = min(max(episode, 0), self.density_episodes) / self.density_episodes
        return self.density_start + frac * (1.0 - self.density_start)


# Named distributions (fields over RoomParams' defaults and the task's, TASK_DEFAULTS): "random"
# is the training distribution of the robust presets; open, clutter, doorways, narrow are the
# categories of the navigation suite; still and walking fix what the person does.
ROOM_PRESETS: dict[str, dict] = {
    "random": {},
    "open": {"walls": (0, 0), "cylinders": (0, 3), "boxes": (0, 2), "humans": (0, 1), "width": (10.0, 18.0),
             "height": (10.0, 18.0)},
    "clutter": {"walls": (0, 0), "cylinders": (8, 14), "boxes": (4, 8), "humans": (1, 4)},
    "doorways": {"walls": (1, 2), "cylinders": (1, 5), "boxes": (0, 3), "humans": (0, 2), "goal_distance": (4.0, 12.0)},
    "narrow": {"walls": (0, 1), "width": (5.0, 7.0), "height": (10.0, 16.0), "cylinders": (3, 7), "boxes": (2, 5),
               "cylinder_r": (0.15, 0.35), "box_side": (0.3, 1.0), "humans": (0, 1), "doorway": (1.3, 1.6)},
    "slalom": {"walls": (0, 0), "baffles": (3, 6), "width": (4.0, 5.5), "height": (12.0, 20.0), "cylinders": (0, 3),
               "boxes": (0, 2), "cylinder_r": (0.15, 0.3), "box_side": (0.3, 0.8), "humans": (0, 1),
               "goal_distance": (5.0, 16.0)},
    "still": {"walk_prob": 0.0},
    "walking": {"walk_prob": 1.0},
    # the robust presets' training distribution: each room one of the kinds above
    "mixed": {"mix": ("random", "open", "clutter", "doorways", "narrow", "slalom")},
}


# What a task changes in a named distribution: where the robot starts relative to the person.
# Attending and following rooms hold bodies near the person (walls beside him, pillars near the
# spots) and, half the time, a person who walks.
TASK_DEFAULTS = {"nav": {},
                 "attend": {"start_distance": (1.5, 4.0), "near_person": (0, 3), "walk_prob": 0.5},
                 "follow": {"start_distance": (4.0, 10.0), "near_person": (0, 2), "walk_prob": 0.5}}


def room_params(name: str, task: str = "nav", **overrides) -> RoomParams:
    """A named room distribution (``ROOM_PRESETS``) for a task, with fields replaced."""
    if name not in ROOM_PRESETS:
        raise ValueError(f"room distribution {name!r} is unknown. Fix: use 'random' or 'random:<name>' with "
                         f"<name> one of {sorted(ROOM_PRESETS)}.")
    if task not in ROOM_TASKS:
        raise ValueError(f"task {task!r}: unknown. Fix: use one of {list(ROOM_TASKS)}.")
    return RoomParams(**{"task": task, **TASK_DEFAULTS[task], **ROOM_PRESETS[name], **overrides})


# The categories of the generated validation suites, per task: (name, preset, overrides).
SUITE_CATEGORIES: dict[str, tuple[tuple[str, str, dict], ...]] = {
    "nav": (("open", "open", {}), ("clutter", "clutter", {}), ("doorways", "doorways", {}), ("narrow", "narrow", {}),
            ("slalom", "slalom", {})),
    # attending: bodies 1–2 m from the person (walls beside him, pillars near the spots), a
    # person walking 0.3–0.8 m/s with turns, and cluttered rooms
    "attend": (("near", "random", {"near_person": (1, 3), "walk_prob": 0.0}),
               ("walking", "open", {"near_person": (0, 1), "walk_prob": 1.0}),
               ("clutter", "clutter", {"walk_prob": 0.0})),
    "follow": (("open", "open", {"walk_prob": 0.0}), ("clutter", "clutter", {"walk_prob": 0.0}),
               ("doorways", "doorways", {"walk_prob": 0.0}), ("walking", "open", {"walk_prob": 1.0})),
}
SUITE_SEEDS = {"generated": 20_211_215, "select": 20_211_216}  # the reported suite, and the one policies are chosen on


def generated_suite(task: str = "nav", n: int = 100, which: str = "generated") -> list[MapSpec]:
    """A fixed, seeded suite of ``n`` rooms for ``task``, an equal share from each of its
    ``SUITE_CATEGORIES`` (named ``<category>-<i>``). ``which``: "generated" (the suite reports
    quote) or "select" (another draw of the same categories, for choosing a policy)."""
    if which not in SUITE_SEEDS:
        raise ValueError(f"suite {which!r}: unknown. Fix: use one of {sorted(SUITE_SEEDS)}.")
    if task not in SUITE_CATEGORIES:
        raise ValueError(f"task {task!r}: unknown. Fix: use one of {sorted(SUITE_CATEGORIES)}.")
    cats = SUITE_CATEGORIES[task]
    rng = np.random.default_rng(SUITE_SEEDS[which])
    out = []
    for i in range(n):
        name, preset, over = cats[i % len(cats)]
        out.append(generate_room(room_params(preset, task, **over), rng, name=f"{name}-{i}"))
    return out


def room_category(spec: MapSpec) -> str:
    """The suite category a generated room was drawn from (its name is ``<category>-<index>``)."""
    return spec.name.rsplit("-", 1)[0]


def room_map(name: str, task: str, clutter_episodes: int = 0):
    """A run's map: the name itself, or for procedural rooms (``random``, ``random:<preset>``)
    their distribution for ``task`` with the run's clutter curriculum; ``random:field[/<family>]``:
    the field's scenes (``alongside.sim.field.FieldParams``, no curriculum)."""
    if isinstance(name, str) and name.startswith("random:field"):
        from alongside.sim.field import field_map

        return field_map(name, task)
    if isinstance(name, str) and (name == "random" or name.startswith("random:")):
        return room_params(name.partition(":")[2] or "random", task, density_episodes=clutter_episodes)
    return name


def eval_rooms(name: str, task: str, n: int):
    """An evaluation map: the name itself, or ``suite:generated`` / ``suite:select`` for ``n``
    rooms of the seeded validation suite (``alongside.sim.procgen.generated_suite``), or
    ``suite:field[-select|-train][/<family>]`` for ``n`` field scenes (``alongside.sim.field``)."""
    if isinstance(name, str) and name.startswith("suite:field"):
        from alongside.sim.field import field_eval

        return field_eval(name, task, n)
    if isinstance(name, str) and name.startswith("suite:"):
        return generated_suite(task, n, name.partition(":")[2])
    return name




# ---- sampling ---------------------------------------------------------------------------------
def _count(rng: np.random.Generator, lo_hi: tuple[int, int], density: float) -> int:
    lo, hi = lo_hi
    return int(rng.integers(lo, lo + round(density * (hi - lo)) + 1))


def _interior_walls(rng, p: RoomParams, w: float, h: float, n: int) -> np.ndarray:
    """n walls across the room (alternately along x and y, at 30–70 % of the room), each with a
    doorway of ``p.doorway`` width somewhere along it; (2n, 4) segments."""
    out = []
    vertical = bool(rng.integers(2))
    for _ in range(n):
        span, across = (h, w) if vertical else (w, h)
        at = rng.uniform(0.3, 0.7) * across
        door = rng.uniform(*p.doorway)
        c = rng.uniform(0.6 + door / 2, span - 0.6 - door / 2)
        for a, b in ((0.0, c - door / 2), (c + door / 2, span)):
            out.append((at, a, at, b) if vertical else (a, at, b, at))
        vertical = not vertical
    return np.array(out, np.float64).reshape(-1, 4)


def _baffles(rng, p: RoomParams, w: float, h: float, n: int) -> np.ndarray:
    """n walls across the room's long axis from alternate sides, each leaving a gap of
    ``p.doorway`` at its free end, ``p.baffle_gap`` apart, centred along the room: (n, 4)."""
    if n == 0:
        return np.zeros((0, 4))
    vertical = w >= h  # the long axis is x: baffles are vertical segments
    span, length = (h, w) if vertical else (w, h)
    gaps = rng.uniform(*p.baffle_gap, n - 1)
    first = (length - gaps.sum()) / 2
    if first < 1.0:
        return np.zeros((0, 4))
    at = first + np.concatenate([[0.0], np.cumsum(gaps)])
    side = int(rng.integers(2))
    out = []
    for k, a in enumerate(at):
        door = rng.uniform(*p.doorway)
        lo, hi = (0.0, span - door) if (k + side) % 2 == 0 else (door, span)
        out.append((a, lo, a, hi) if vertical else (lo, a, hi, a))
    return np.array(out, np.float64)


def _obstacles(rng, p: RoomParams, w: float, h: float, density: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    walls = _interior_walls(rng, p, w, h, _count(rng, p.walls, 1.0 if p.walls[0] else density))
    walls = np.concatenate([walls, _baffles(rng, p, w, h, _count(rng, p.baffles, 1.0 if p.baffles[0] else density))])
    nc, nb = _count(rng, p.cylinders, density), _count(rng, p.boxes, density)
    r = rng.uniform(*p.cylinder_r, nc)
    circles = np.column_stack([rng.uniform(r, w - r), rng.uniform(r, h - r), r]) if nc else np.zeros((0, 3))
    sides = rng.uniform(*p.box_side, (nb, 2))
    margin = np.hypot(sides[:, 0], sides[:, 1]) / 2
    boxes = (np.column_stack([rng.uniform(margin, w - margin), rng.uniform(margin, h - margin), sides,
                              rng.uniform(0, np.pi, nb)]) if nb else np.zeros((0, 5)))
    return circles, boxes, walls


def _border(w: float, h: float) -> np.ndarray:
    return np.array([(0, 0, w, 0), (w, 0, w, h), (w, h, 0, h), (0, h, 0, 0)], np.float64)


def _draw_points(rng, w: float, h: float, n: int = _CANDIDATES, margin: float = 0.5) -> np.ndarray:
    return np.column_stack([rng.uniform(margin, w - margin, n), rng.uniform(margin, h - margin, n)])


def _humans(rng, p: RoomParams, w, h, density, circles, boxes, segs) -> np.ndarray:
    """Static human models (k, 3) x, y, heading, clear of every body and of each other."""
    n = _count(rng, p.humans, density)
    placed: list[tuple[float, float, float]] = []
    if n == 0:
        return np.zeros((0, 3))
    pts = _draw_points(rng, w, h)
    ok = clearance(pts, circles, boxes, segs) >= 0.25 + 0.05
    for q in pts[ok]:
        if len(placed) == n:
            break
        if all(math.hypot(q[0] - a, q[1] - b) >= 0.55 for a, b, _ in placed):
            placed.append((float(q[0]), float(q[1]), float(rng.uniform(-np.pi, np.pi))))
    return np.array(placed, np.float64).reshape(-1, 3)


def _spec(name: str, w: float, h: float, walls, circles, boxes, humans, start, goals=(), person=None) -> MapSpec:
    return MapSpec(
        name=name, source=f"<generated {name}>", width=float(w), height=float(h), border_walls=True,
        walls=tuple(Segment(*map(float, s)) for s in walls),
        cylinders=tuple(Cylinder(*map(float, c)) for c in circles),
        boxes=tuple(Box(*map(float, b)) for b in boxes),
        humans=tuple(HumanSpec(float(x), float(y), float(t)) for x, y, t in humans),
        robot_starts=(Pose(*map(float, start)),), robot_start_region=None,
        goals=tuple((float(g[0]), float(g[1])) for g in goals), person=person)


def generate_room(params: RoomParams, rng: np.random.Generator, density: float = 1.0, name: str = "random") -> MapSpec:
    """One room of the distribution, drawn from ``rng``; counts scaled by ``density`` ∈ [0, 1]."""
    p = params
    if p.mix:  # a mixture: this room from one of its presets, with the mixture's task and curriculum
        pick = p.mix[int(rng.integers(len(p.mix)))]
        p = room_params(pick, p.task, density_episodes=p.density_episodes, density_start=p.density_start,
                        robot_radius=p.robot_radius)
    density = float(np.clip(density, 0.0, 1.0))
    need = p.robot_radius + p.clearance
    for attempt in range(_TRIES):
        thin = attempt >= _TRIES // 2  # a layout that keeps failing loses its clutter
        w, h = rng.uniform(*p.width), rng.uniform(*p.height)
        circles, boxes, walls = _obstacles(rng, p, w, h, 0.0 if thin else density)
        segs = np.concatenate([walls, _border(w, h)])
        if p.task == "nav":
            spec = _nav_room(rng, p, w, h, density, circles, boxes, walls, segs, need, name)
        else:
            spec = _person_room(rng, p, w, h, density, circles, boxes, walls, segs, need, name)
        if spec is not None:
            return spec
    raise RuntimeError(f"generate_room: no valid {p.task} room in {_TRIES} draws of {p}. Fix: widen the rooms, "
                       "lower the counts or the clearances.")


def _nav_room(rng, p, w, h, density, circles, boxes, walls, segs, need, name) -> MapSpec | None:
    humans = _humans(rng, p, w, h, density, circles, boxes, segs)
    discs = np.column_stack([humans[:, :2], np.full(len(humans), 0.25)]) if len(humans) else np.zeros((0, 3))
    arrays = (circles, boxes, segs, discs)
    pts = _draw_points(rng, w, h)
    clear = pts[clearance(pts, *arrays) >= need]
    if len(clear) < 2:
        return None
    start = clear[0]
    lo, hi = p.goal_distance
    hi = lo + density * (hi - lo) if p.density_episodes else hi
    d = np.hypot(*(clear[1:] - start).T)
    cands = clear[1:][(d >= lo) & (d <= max(hi, lo + 0.5))]
    if not len(cands):
        return None
    ok = reachable(arrays, w, h, start, cands, p.path_clearance, p.grid)
    if not ok.any():
        return None
    goal = cands[int(np.argmax(ok))]
    yaw = rng.uniform(-np.pi, np.pi)
    return _spec(name, w, h, walls, circles, boxes, humans, (start[0], start[1], yaw), goals=(goal,))


def _clip_segment(seg: tuple, w: float, h: float, margin: float = 0.05) -> tuple | None:
    """The part of a segment inside [margin, w − margin] × [margin, h − margin] (Liang–Barsky), or None."""
    x0, y0, x1, y1 = seg
    dx, dy = x1 - x0, y1 - y0
    t0, t1 = 0.0, 1.0
    for pk, qk in ((-dx, x0 - margin), (dx, w - margin - x0), (-dy, y0 - margin), (dy, h - margin - y0)):
        if pk == 0:
            if qk < 0:
                return None
            continue
        t = qk / pk
        if pk < 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
    if t1 - t0 < 1e-6:
        return None
    return (x0 + t0 * dx, y0 + t0 * dy, x0 + t1 * dx, y0 + t1 * dy)


def _near_person(rng, p, person: np.ndarray, n: int, w: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Obstacles 1–2 m from the person: pillars anywhere around him, or a wall beside him."""
    circles, walls = [], []
    for _ in range(n):
        if rng.random() < 0.35:  # a wall parallel to his heading, 1.7–2.0 m to one side
            side = rng.choice([-1.0, 1.0])
            off = side * rng.uniform(1.7, 2.0)
            c, s = math.cos(person[2]), math.sin(person[2])
            cx, cy = person[0] - s * off, person[1] + c * off
            half = rng.uniform(2.0, 4.0)
            seg = _clip_segment((cx - c * half, cy - s * half, cx + c * half, cy + s * half), w, h)
            if seg is not None:
                walls.append(seg)
        else:
            a, d, r = rng.uniform(-np.pi, np.pi), rng.uniform(1.0, 2.0), rng.uniform(0.15, 0.35)
            x, y = person[0] + d * math.cos(a), person[1] + d * math.sin(a)
            if r < x < w - r and r < y < h - r:
                circles.append((x, y, r))
    return np.array(circles, np.float64).reshape(-1, 3), np.array(walls, np.float64).reshape(-1, 4)


def _person_room(rng, p, w, h, density, circles, boxes, walls, segs, need, name) -> MapSpec | None:
    pts = _draw_points(rng, w, h, margin=1.6)
    ok = clearance(pts, circles, boxes, segs) >= 0.25 + 1.0 + need  # his spots clear around him
    if not ok.any():
        return None
    person = np.array([*pts[np.argmax(ok)], rng.uniform(-np.pi, np.pi)])
    c, s = math.cos(person[2]), math.sin(person[2])
    near_c, near_w = _near_person(rng, p, person, _count(rng, p.near_person, density), w, h)
    circles, walls = np.concatenate([circles, near_c]), np.concatenate([walls, near_w])
    segs = np.concatenate([walls, _border(w, h)])
    humans = _humans(rng, p, w, h, density, circles, boxes, segs)
    if len(humans):  # keep static models off the person and his spots
        keep = np.hypot(humans[:, 0] - person[0], humans[:, 1] - person[1]) >= 2.0
        humans = humans[keep]
    discs = np.column_stack([humans[:, :2], np.full(len(humans), 0.25)]) if len(humans) else np.zeros((0, 3))
    arrays = (circles, boxes, segs, discs)
    spots = np.array([[person[0] - s, person[1] + c], [person[0] + s, person[1] - c]])  # left, right
    spot_ok = clearance(spots, *arrays) >= need
    # attending trains one side at a time, so both spots must be free; following needs one
    enough = spot_ok.all() if p.task == "attend" else spot_ok.any()
    if clearance(person[None, :2], *arrays)[0] < 0.25 + 0.05 or not enough:
        return None
    with_person = (circles, boxes, segs, np.concatenate([discs, [[person[0], person[1], 0.25]]]))
    if p.task == "attend":
        n = _CANDIDATES
        dx, dy = rng.uniform(*p.start_distance, n), rng.uniform(-p.start_lateral, p.start_lateral, n)
        cand = np.column_stack([person[0] - c * dx - s * dy, person[1] - s * dx + c * dy])
        yaw = person[2] + rng.uniform(-np.pi / 6, np.pi / 6, n)
    else:
        n = _CANDIDATES
        ang, dist = rng.uniform(-np.pi, np.pi, n), rng.uniform(*p.start_distance, n)
        cand = np.column_stack([person[0] + dist * np.cos(ang), person[1] + dist * np.sin(ang)])
        yaw = rng.uniform(-np.pi, np.pi, n)
    inside = (cand[:, 0] > need) & (cand[:, 0] < w - need) & (cand[:, 1] > need) & (cand[:, 1] < h - need)
    ok = inside & (clearance(cand, *with_person) >= need)
    if p.task == "attend":  # attending starts where the robot's laser sees him (no body on the line between)
        ok &= _sees(cand, person[:2], arrays)
    good = np.nonzero(ok)[0]
    if not len(good):
        return None
    grid = Grid(with_person, w, h, p.path_clearance, p.grid)
    seen = np.zeros(grid.nx * grid.ny, bool)
    for spot in spots[spot_ok]:  # the cells from which a free spot can be reached
        seen |= grid.reached_from(spot)
    hit = grid.hits(seen, cand[good[:12]])
    if not hit.any():
        return None
    k = good[int(np.argmax(hit))]
    target = _target(rng, p, person, w, h, (circles, boxes, segs, discs), density)
    if p.walk_prob * density >= 1.0 and target.kind != "path":  # a walking person was asked for: draw again
        return None
    return _spec(name, w, h, walls, circles, boxes, humans, (*cand[k], yaw[k]), person=target)


def _sees(points: np.ndarray, person: np.ndarray, arrays: tuple, step: float = 0.1, margin: float = 0.05) -> np.ndarray:
    """(n,) bool: the straight line from each point to the person's surface keeps ``margin`` m from
    every body and wall in ``arrays`` (the robot's laser sees him from there)."""
    d = person[None, :] - points
    dist = np.hypot(d[:, 0], d[:, 1])
    k = max(2, int(np.ceil(dist.max() / step)) + 1)
    t = np.linspace(0.0, 1.0, k)[None, :] * np.maximum(dist - HUMAN_RADIUS, 0.0)[:, None] / np.maximum(dist, 1e-9)[:, None]
    line = points[:, None, :] + t[..., None] * d[:, None, :]  # (n, k, 2), up to his surface
    return (clearance(line.reshape(-1, 2), *arrays).reshape(len(points), k) >= margin).all(1)


def _target(rng, p: RoomParams, person: np.ndarray, w: float, h: float, arrays: tuple, density: float) -> HumanSpec:
    """The target person: standing, or (``walk_prob`` × ``density``) walking a path of ``walk_turns`` legs of
    1.5–5 m, each leg clear of every body by his spots' distance plus the robot's clearance."""
    x, y, heading = map(float, person)
    if rng.random() >= p.walk_prob * density:
        return HumanSpec(x, y, heading)
    path, here, head = [], np.array([x, y]), heading
    for _ in range(int(rng.integers(p.walk_turns[0], p.walk_turns[1] + 1))):
        for _ in range(40):
            turn = head + rng.uniform(-np.pi / 2, np.pi / 2)
            nxt = here + rng.uniform(1.5, 5.0) * np.array([math.cos(turn), math.sin(turn)])
            line = here + np.linspace(0, 1, 12)[:, None] * (nxt - here)
            # his spots, 1 m to each side, stay clear of every body by the robot's radius + 0.15 m
            if (1.5 < nxt[0] < w - 1.5 and 1.5 < nxt[1] < h - 1.5
                    and clearance(line, *arrays).min() >= 1.0 + p.robot_radius + p.clearance):
                path.append((float(nxt[0]), float(nxt[1])))
                here, head = nxt, turn
                break
    if not path:
        return HumanSpec(x, y, heading)
    first = math.atan2(path[0][1] - y, path[0][0] - x)
    return HumanSpec(x, y, first, kind="path", path=((x, y), *path), speed=float(rng.uniform(*p.walk_speed)))


def room_capacity(params: RoomParams) -> dict[str, int]:
    """Upper bounds of the counts in a room of the distribution (to size the batched arrays)."""
    if params.mix:
        caps = [room_capacity(room_params(m, params.task)) for m in params.mix]
        return {k: max(c[k] for c in caps) for k in caps[0]}
    p = params
    return {"circles": p.cylinders[1] + p.near_person[1], "boxes": p.boxes[1],
            "segments": 2 * p.walls[1] + p.baffles[1] + p.near_person[1] + 4, "humans": 1 + p.humans[1],
            "path": 2 + p.walk_turns[1]}


def room_yaml(spec: MapSpec) -> str:
    """A generated room as a map file (docs/maps.md schema), e.g. to keep a validation room; its
    humans of every kind (pedestrians and a walking person included)."""
    return map_yaml(spec, "generated by alongside.sim.procgen")
