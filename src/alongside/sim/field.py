"""The field's scenes as a procedural suite: corridors, doorways, intersections, clutter and
crowd flows, with a target person who walks a path and a robot that starts behind or beside
him, drawn from seeds (docs/maps.md, "Field scenes").

Follow-Bench (Ye et al. 2025) is the reference the families are shaped on: the same kinds of
layout, the same ranges of widths, door widths, box and people counts, and its episode budget
m. The scenes are a distribution, not copies of its scenes: every scene is drawn from a seed,
and the seeds fall in three ranges that never meet (``SPLITS``): training draws from
``train`` (``random:field``), policies are chosen on ``select`` (``suite:field-select``), and
reports quote ``validation`` (``suite:field``).

A scene is a :class:`FieldScene`, a :class:`~alongside.sim.maps.MapSpec` with its family, path
kind, seed and episode budget: used, drawn and written (:func:`scene_yaml`) like any map.
Names: ``random:field``, ``random:field/<family>``; ``suite:field``, ``suite:field/<family>``,
``suite:field-select[/<family>]``, ``suite:field-train[/<family>]``.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, fields

import numpy as np

from alongside.sim.field_scenes import LAYOUTS, build
from alongside.sim.maps import HUMAN_KINDS, Box, HumanSpec, MapSpec, Pose, map_yaml
from alongside.sim.world import SimParams

__all__ = ["FAMILIES", "PATH_KINDS", "SPLITS", "STEP_S", "FieldParams", "FieldScene", "add_stops", "draw_scene",
           "field_capacity", "field_eval", "field_map", "field_params", "field_suite", "generate_scene", "is_field_name",
           "path_kind", "scene_yaml", "target_budget"]

FAMILIES = tuple(LAYOUTS)  # corridor, doorway, intersection, clutter, circular, perpendicular, parallel
PATH_KINDS = ("straight", "l_turn", "u_turn", "eight", "stop_and_go")
_SHAPES = PATH_KINDS[:4]  # the kinds with a shape of their own; stop_and_go is one of them with stops
# scene seeds [first, last + 1) of each split: training, selection and validation never share a scene
SPLITS = {"train": (0, 100_000), "select": (100_000, 101_000), "validation": (200_000, 201_000)}
_SUITES = {"field": "validation", "field-select": "select", "field-train": "train"}
STEP_S = 0.1  # s, Follow-Bench's step: a scene's budget m counts steps of this length
_TRIES = 80  # draws of one scene before giving up
_FLOWS = ("circular", "perpendicular", "parallel")
_KIND_WORDS = {"straight": "a straight", "l_turn": "an L-turn", "u_turn": "a U-turn", "eight": "a figure-eight",
               "stop_and_go": "a stop-and-go"}
_START_WORDS = {"behind": "behind him", "left": "to his left", "right": "to his right"}


@dataclass(frozen=True)
class FieldParams:
    """The distribution of field scenes (m, m/s; integer ranges inclusive).

    The target's speed is drawn per scene from ``target_speed`` with its top capped at 0.9 ×
    ``robot_top_speed``, rounded down to 0.05 m/s (a robot that keeps up with him: Fetch's
    0.75 m/s gives at most 0.65 m/s, a 1.8 m/s base the range's top, 1.5 m/s). The speed comes
    from its own stream of the scene's seed, so robots of every speed see the same layouts.
    """

    families: tuple[str, ...] = FAMILIES  # each scene from one of these at random (random:field)
    path_kinds: tuple[str, ...] = PATH_KINDS  # the target's path, one of these at random per scene
    split: str = "train"  # random:field draws its scene seeds from this range of SPLITS
    robot_top_speed: float = 0.75  # m/s, the robot's top speed (Fetch, thesis Table 5.1)
    target_speed: tuple[float, float] = (0.5, 1.5)  # m/s, the target's walking speed (top capped, above)
    # the pedestrians' kind in the map schema (any kind that walks to goals): ORCA, as Follow-Bench's
    # layout scenes; those who yield keep the robot's berth (WalkerParams.robot_berth)
    crowd_kind: str = "orca"
    crowd_speed: tuple[float, float] = (0.8, 1.4)  # m/s, each pedestrian's speed
    crowd_yields: bool | None = None  # the pedestrians' yields flag where the schema has one (None: its default)
    person_radius: float = 0.30  # m, every person's disc (Follow-Bench's people)
    # m, the robot's start keeps this + start_clearance from every body: the circle round the fast
    # base's 0.7 × 0.55 m rectangle about its turning point (0.66 m), so one scene suits both profiles
    robot_radius: float = 0.67
    # m: the envs' own start rule (AttendParams.start_clearance), so every start a scene keeps is
    # one the envs accept (at 0.15 m the fast base's circle failed it in some training scenes)
    start_clearance: float = 0.2
    target_clearance: float = 0.7  # m, from every point of the target's path to the nearest surface
    goal_clearance: float = 1.0  # m, from a pedestrian's goal to the nearest surface (APF rests short of nearer ones)
    side_start: float = 0.5  # probability the robot starts beside the target rather than behind him
    layout_start: tuple[float, float] = (1.3, 2.0)  # m, robot to target at the start: corridor, doorway, intersection
    clutter_start: tuple[float, float] = (1.5, 2.5)  # m, the same in clutter
    flow_start: tuple[float, float] = (1.5, 2.0)  # m, the same in the crowd flows
    uturn_shift: tuple[float, float] = (2.0, 3.5)  # m, a U-turn's lane offset (capped by a corridor's width)
    stop_count: tuple[int, int] = (2, 4)  # stops of a stop-and-go path, at random interior points
    stop_time: tuple[float, float] = (2.0, 6.0)  # s, each stop's length (to 0.1 s)
    eight_radius: tuple[float, float] = (1.5, 4.0)  # m, a figure eight's lobe radius (capped by the space)
    corridor_width: tuple[float, float] = (5.0, 7.0)  # m
    corridor_length: tuple[float, float] = (30.0, 40.0)  # m, along its centreline (an L: both arms)
    corridor_people: tuple[int, int] = (4, 28)
    door_width: tuple[float, float] = (2.5, 3.4)  # m
    doorway_size: tuple[float, float] = (20.0, 28.0)  # m, the world's width along the wall
    doorway_depth: tuple[float, float] = (16.0, 22.0)  # m, the world's height across the wall
    doorway_people: tuple[int, int] = (2, 14)
    intersection_width: tuple[float, float] = (4.0, 6.0)  # m, each corridor's width
    intersection_size: tuple[float, float] = (30.0, 40.0)  # m, the square world's side
    intersection_people: tuple[int, int] = (2, 26)
    clutter_size: tuple[float, float] = (25.0, 30.0)  # m, the square room's side
    clutter_boxes: tuple[int, int] = (10, 40)
    clutter_box_side: tuple[float, float] = (0.7, 2.0)  # m, each side of a box
    clutter_gap: float = 1.0  # m, between boxes, and from the target's path to a box
    clutter_people: tuple[int, int] = (5, 30)
    flow_size: tuple[float, float] = (28.0, 32.0)  # m, the open square world's side
    flow_square: tuple[float, float] = (8.0, 12.0)  # m, the side of the square the crowd walks in
    flow_people: tuple[int, int] = (5, 30)

    def __post_init__(self) -> None:
        for name, allowed in (("families", FAMILIES), ("path_kinds", PATH_KINDS)):
            v = getattr(self, name)
            if not isinstance(v, tuple) or not v:
                raise ValueError(f"FieldParams.{name}={v!r}: need a non-empty tuple. Fix: e.g. {allowed[:2]}.")
            for item in v:
                if item not in allowed:
                    raise ValueError(f"FieldParams.{name}: {item!r} is unknown. Fix: use some of {list(allowed)}.")
        if self.split not in SPLITS:
            raise ValueError(f"FieldParams.split={self.split!r}: unknown. Fix: use one of {list(SPLITS)}.")
        moving = [k for k in HUMAN_KINDS if k not in ("static", "path")]
        if self.crowd_kind not in moving:
            raise ValueError(f"FieldParams.crowd_kind={self.crowd_kind!r}: not a kind of pedestrian that walks to "
                             f"goals. Fix: use one of {moving}.")
        if self.crowd_yields is not None and "yields" not in {f.name for f in fields(HumanSpec)}:
            raise ValueError("FieldParams.crowd_yields: this map schema has no 'yields' field for humans. "
                             "Fix: leave crowd_yields=None.")
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("families", "path_kinds"):
                continue
            if isinstance(v, tuple):
                if len(v) != 2 or not all(isinstance(x, (int, float)) and math.isfinite(x) for x in v) \
                        or not 0 <= v[0] <= v[1]:
                    raise ValueError(f"FieldParams.{f.name}={v}: need a range (low, high) with 0 ≤ low ≤ high. "
                                     f"Fix: e.g. {getattr(FieldParams, f.name)}.")
                counts = f.name.endswith("_people") or f.name in ("clutter_boxes", "stop_count")
                if counts and not all(isinstance(x, int) for x in v):
                    raise ValueError(f"FieldParams.{f.name}={v}: counts are whole numbers. Fix: e.g. "
                                     f"{getattr(FieldParams, f.name)}.")
            elif isinstance(v, float) and not (math.isfinite(v) and v >= 0):
                raise ValueError(f"FieldParams.{f.name}={v}: must be finite and ≥ 0. Fix: e.g. {getattr(FieldParams, f.name)}.")
        if not 0.0 <= self.side_start <= 1.0:
            raise ValueError(f"FieldParams.side_start={self.side_start}: a probability in [0, 1]. Fix: 0.5.")
        if not (self.robot_top_speed > 0 and self.target_speed[0] > 0 and self.crowd_speed[0] > 0):
            raise ValueError("FieldParams: robot_top_speed and the low ends of target_speed and crowd_speed must be "
                             "> 0 m/s. Fix: e.g. 0.75, (0.5, 1.5), (0.8, 1.4).")
        if self.stop_count[0] < 1 or self.stop_time[0] <= 0:
            raise ValueError(f"FieldParams: stop_count={self.stop_count} and stop_time={self.stop_time}: a stop-and-go "
                             "path stops at least once, for more than 0 s. Fix: e.g. (2, 4) and (2.0, 6.0).")
        if self.person_radius <= 0 or self.target_clearance < self.person_radius:
            raise ValueError(f"FieldParams: need person_radius > 0 and target_clearance ≥ person_radius "
                             f"({self.person_radius} m), got {self.target_clearance}. Fix: use 0.30 and 0.7.")
        if self.door_width[0] < 2 * (self.goal_clearance + 0.15):
            raise ValueError(f"FieldParams.door_width={self.door_width}: narrower than 2 × (goal_clearance + 0.15) = "
                             f"{2 * (self.goal_clearance + 0.15):.2f} m, so no lane through the door keeps the "
                             "pedestrians' goal clearance. Fix: widen the door or lower goal_clearance.")
        for name in ("corridor_width", "intersection_width"):
            if getattr(self, name)[0] < 2 * self.target_clearance + 1.0:
                raise ValueError(f"FieldParams.{name}={getattr(self, name)}: below 2 × target_clearance + 1 m "
                                 f"({2 * self.target_clearance + 1.0:.1f} m). Fix: widen it.")

    @classmethod
    def for_robot(cls, robot, **overrides) -> FieldParams:
        """The distribution for a robot profile (``alongside.sim.robots.load_robot``): its top
        speed caps the target's, and its footprint's circle widens the start's clearance where
        it is larger than the default's (the shipped profiles fit the default: same layouts)."""
        radius = max(cls.robot_radius, robot.footprint.circumscribed)
        return cls(**{"robot_top_speed": robot.v_max, "robot_radius": radius, **overrides})

    @property
    def speed_range(self) -> tuple[float, float]:
        """m/s: the range the target's speed is drawn from, after the robot's cap."""
        cap = math.floor(0.9 * self.robot_top_speed / 0.05 + 1e-9) * 0.05
        hi = min(self.target_speed[1], cap)
        return (min(self.target_speed[0], hi), hi)

    # the interface the batched reset reads from procedural rooms (alongside.envs.core.BatchTask)
    task = "follow"

    def density(self, episode: int) -> float:
        """Field scenes have no clutter curriculum: always 1."""
        return 1.0

    @property
    def width(self) -> tuple[float, float]:
        """m: the widest world any family draws (observation bounds)."""
        return (0.0, max(self.corridor_length[1] + self.corridor_width[1], self.doorway_size[1],
                         self.intersection_size[1], self.clutter_size[1], self.flow_size[1]))

    @property
    def height(self) -> tuple[float, float]:
        return self.width


@dataclass(frozen=True)
class FieldScene(MapSpec):
    """A field scene: a MapSpec with where it came from and its episode budget.

    ``budget_steps`` is Follow-Bench's m: the number of ``STEP_S`` steps the target needs to walk
    his whole path undisturbed (:func:`target_budget`). An episode lasts at most ``max_steps`` =
    2·m steps with people in the scene (m without), and the target counts as lost after more
    than ``lost_steps`` = ⌊0.5·m⌋ steps in a row out of sight (SR's rule)."""

    family: str = ""
    path_kind: str = ""
    seed: int = -1
    start_mode: str = ""  # where the robot starts: "behind" | "left" | "right" of the target
    budget_steps: int = 0  # m, steps of STEP_S
    drawn: tuple[tuple[str, float], ...] = ()  # the family's drawn parameters (width, door, people, ...)

    @property
    def max_steps(self) -> int:
        return 2 * self.budget_steps if self.humans else self.budget_steps

    @property
    def lost_steps(self) -> int:
        return int(0.5 * self.budget_steps)


def target_budget(path: np.ndarray, speed: float, dwell=(), tick_s: float = SimParams.dt,
                  step_s: float = STEP_S) -> int:
    """Follow-Bench's m for a target who walks ``path`` (k, 2) at ``speed`` m/s, standing
    ``dwell[j]`` s at waypoint j (none if empty): the steps of ``step_s`` the scripted walker
    needs, ticking at ``tick_s`` s. The walker covers speed·tick per tick and takes one tick to
    step onto a waypoint it is within a tick of (it starts on path[0]), so a leg of length ℓ takes
    max(1, ⌈ℓ / (speed·tick)⌉) ticks; a stand of d s takes ⌈d / tick⌉ ticks (to 1 ns), every
    waypoint's but the last's (he is there: his path is walked)."""
    legs = np.hypot(*np.diff(np.asarray(path, np.float64), axis=0).T)
    step = speed * tick_s
    ticks = 1 + int(np.maximum(1, np.ceil(legs / step - 1e-9)).sum())
    stands = np.asarray(dwell, np.float64).reshape(-1)[:-1]
    ticks += int(np.ceil((stands[stands > 0.0] - 1e-9) / tick_s).sum())
    return math.ceil(ticks * tick_s / step_s - 1e-9)


def add_stops(path: np.ndarray, rng: np.random.Generator, count: tuple[int, int],
              times: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """A stop-and-go version of ``path`` (k, 2): n stops (``count``, inclusive) at random interior
    points, one uniform in each of n equal stretches of its length between 10 % and 90 %, each
    of a uniform time in ``times`` to 0.1 s. A stop within 5 cm of a waypoint is made there;
    elsewhere a waypoint is inserted (on the leg: the path keeps its shape). Returns the path
    and its dwell (one time per waypoint, 0 where he walks straight on)."""
    path = np.asarray(path, np.float64)
    n = int(rng.integers(count[0], count[1] + 1))
    at = np.cumsum(np.concatenate([[0.0], np.hypot(*np.diff(path, axis=0).T)]))  # m along the path, per waypoint
    length = at[-1]
    edges = np.linspace(0.1 * length, 0.9 * length, n + 1)
    spots = rng.uniform(edges[:-1], edges[1:])
    secs = np.round(rng.uniform(times[0], times[1], n), 1)
    # (m along the path, order among equals, point, dwell) of every waypoint, old and new
    points = [(at[j], float(j), path[j], 0.0) for j in range(len(path))]
    for s, t in zip(spots, secs):
        j = int(np.argmin(np.abs(at - s)))
        if abs(at[j] - s) <= 0.05 and 0 < j < len(path) - 1 and points[j][3] == 0.0:
            points[j] = (at[j], float(j), path[j], float(t))
            continue
        i = int(np.searchsorted(at, s, side="right")) - 1  # s lies on leg i (path[i] → path[i + 1])
        u = (s - at[i]) / (at[i + 1] - at[i])
        points.append((s, i + 0.5, path[i] + u * (path[i + 1] - path[i]), float(t)))
    points.sort(key=lambda e: (e[0], e[1]))
    return np.array([e[2] for e in points]), np.array([e[3] for e in points])


def _stream(family: str, seed: int) -> tuple[np.random.Generator, np.random.Generator, np.random.Generator]:
    """The scene's three generators (layout, target speed, stops) from its family and seed (the
    first two as before stops existed: a scene without stops is the one it was)."""
    ss = np.random.SeedSequence([int(seed), zlib.crc32(family.encode())])
    return tuple(np.random.default_rng(c) for c in ss.spawn(3))


def _draw_kind(p: FieldParams, rng: np.random.Generator, stop_rng: np.random.Generator) -> tuple[str, str]:
    """The target path's shape, from the layout's generator as before stop_and_go existed, and
    its kind: stop_and_go (when asked for) takes its share of the kinds by a draw of its own
    stream and stops on that shape."""
    shapes = tuple(k for k in p.path_kinds if k != "stop_and_go") or _SHAPES
    shape = shapes[int(rng.integers(len(shapes)))]
    stops = "stop_and_go" in p.path_kinds and stop_rng.random() < 1.0 / len(p.path_kinds)
    return shape, "stop_and_go" if stops else shape


def path_kind(family: str, seed: int, params: FieldParams | None = None) -> str:
    """The path kind of ``generate_scene(family, seed, params)``, without building the scene."""
    rng, _, stop_rng = _stream(family, seed)
    return _draw_kind(params or FieldParams(), rng, stop_rng)[1]


def generate_scene(family: str, seed: int, params: FieldParams | None = None, name: str | None = None) -> FieldScene:
    """The scene of ``family`` drawn from ``seed`` (same family, seed and params: the same scene)."""
    p = params or FieldParams()
    if family not in FAMILIES:
        raise ValueError(f"field family {family!r}: unknown. Fix: use one of {list(FAMILIES)}.")
    if not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise ValueError(f"field scene seed {seed!r}: must be a whole number ≥ 0. Fix: e.g. 200000.")
    rng, speed_rng, stop_rng = _stream(family, seed)
    shape, kind = _draw_kind(p, rng, stop_rng)
    stops = kind == "stop_and_go"
    for _ in range(_TRIES):
        draft = build(p, family, shape, rng)
        if draft is not None:
            break
    else:
        raise RuntimeError(f"generate_scene: no valid {family} scene with a {shape} path from seed {seed} in {_TRIES} "
                           "draws. Fix: widen the family's sizes or lower its counts and clearances.")
    lo, hi = p.speed_range
    speed = float(lo + speed_rng.random() * (hi - lo))
    lay = draft.layout
    waypoints, dwell = lay.path, np.zeros(0)
    if stops:
        waypoints, dwell = add_stops(lay.path, stop_rng, p.stop_count, p.stop_time)
    path = tuple((float(x), float(y)) for x, y in waypoints)
    heading = math.atan2(path[1][1] - path[0][1], path[1][0] - path[0][0])
    person = HumanSpec(*path[0], heading, kind="path", path=path, speed=speed, radius=p.person_radius,
                       dwell=tuple(float(t) for t in dwell))
    extra = {} if p.crowd_yields is None else {"yields": p.crowd_yields}
    if p.crowd_kind != "apf":  # APF walkers take their goals round by themselves; sfm / orca stop at the last unless looping
        extra["loop"] = True
    crowd = tuple(HumanSpec(float(s[0]), float(s[1]), math.atan2(g[0, 1] - s[1], g[0, 0] - s[0]), kind=p.crowd_kind,
                            goals=tuple((float(x), float(y)) for x, y in g), speed=float(rng.uniform(*p.crowd_speed)),
                            radius=p.person_radius, **extra)
                  for s, g in draft.crowd)
    budget = target_budget(waypoints, speed, dwell)
    drawn = {**lay.drawn, "people": float(len(crowd)), "speed": speed}
    walk = f"{_KIND_WORDS[kind]} path"
    if stops:
        drawn.update(stops=float((dwell > 0).sum()), stop_time=float(dwell.sum()))
        walk += (f" ({_KIND_WORDS[shape]} one, standing {int((dwell > 0).sum())} times for {dwell[dwell > 0].min():.1f}–"
                 f"{dwell.max():.1f} s)")
    name = name or f"{family}-{seed}"
    return FieldScene(
        name=name, source=f"<field {family} seed {seed}>", width=float(lay.w), height=float(lay.h), border_walls=True,
        walls=(), cylinders=(), boxes=tuple(Box(*map(float, b)) for b in lay.boxes), humans=crowd,
        robot_starts=(Pose(*map(float, draft.robot)),), robot_start_region=None, goals=(), person=person,
        description=(f"field scene: {family}, seed {seed}; the target walks {walk} at {speed:.2f} "
                     f"m/s; the robot starts {_START_WORDS[draft.start_mode]}; budget m = {budget} steps of {STEP_S:g} s"),
        family=family, path_kind=kind, seed=int(seed), start_mode=draft.start_mode, budget_steps=budget,
        drawn=tuple(sorted(drawn.items())))


def draw_scene(params: FieldParams, rng: np.random.Generator, density: float = 1.0, name: str | None = None) -> FieldScene:
    """A scene for a new episode: a family from ``params.families`` and a seed from its split,
    both drawn from ``rng`` (a world's own generator). ``density`` is ignored (no curriculum)."""
    lo, hi = SPLITS[params.split]
    family = params.families[int(rng.integers(len(params.families)))]
    seed = int(rng.integers(lo, hi))
    return generate_scene(family, seed, params, name=None if name is None else f"{name}-{family}-{seed}")


def field_suite(n: int, split: str = "validation", families: tuple[str, ...] = FAMILIES,
                params: FieldParams | None = None) -> list[FieldScene]:
    """``n`` fixed scenes of ``split``, the families in turn: scene i is family i mod F with the
    split's (i div F)-th seed, so the doorways of ``suite:field`` are those of ``suite:field/doorway``."""
    if split not in SPLITS:
        raise ValueError(f"field suite split {split!r}: unknown. Fix: use one of {list(SPLITS)}.")
    lo, hi = SPLITS[split]
    per = -(-n // len(families))
    if not isinstance(n, int) or n < 1 or per > hi - lo:
        raise ValueError(f"field suite: n={n!r} scenes; the {split} split holds {hi - lo} seeds per family. "
                         f"Fix: ask for 1 to {(hi - lo) * len(families)} scenes.")
    return [generate_scene(families[i % len(families)], lo + i // len(families), params) for i in range(n)]


def is_field_name(name) -> bool:
    """Whether a map name is one of the field's (``random:field…``, ``suite:field…``)."""
    return isinstance(name, str) and (name.partition("/")[0] in ("random:field", *(f"suite:{s}" for s in _SUITES)))


def _family_part(name: str, rest: str) -> tuple[str, ...]:
    if not rest:
        return FAMILIES
    if rest not in FAMILIES:
        raise ValueError(f"map {name!r}: {rest!r} is not a field family. Fix: use {name.partition('/')[0]} or "
                         f"{name.partition('/')[0]}/<family> with <family> one of {', '.join(FAMILIES)}.")
    return (rest,)


def field_params(name: str, **overrides) -> FieldParams:
    """``random:field`` / ``random:field/<family>`` → the training distribution (``overrides``:
    FieldParams fields, e.g. ``robot_top_speed=1.8``)."""
    head, _, rest = name.partition("/")
    if head != "random:field":
        raise ValueError(f"map {name!r}: not a field distribution. Fix: use random:field or random:field/<family>.")
    return FieldParams(families=_family_part(name, rest), **overrides)


def _check_task(name: str, task: str) -> None:
    if task not in ("follow", "attend"):
        raise ValueError(f"map {name!r}: field scenes hold a walking target and no navigation goal, so they serve "
                         f"following or attending, not {task!r}. Fix: use random, random:<preset> or "
                         f"suite:generated for {task}.")


def field_map(name: str, task: str) -> FieldParams:
    """A run's training map for ``random:field[/<family>]`` (``alongside.sim.procgen.room_map``)."""
    _check_task(name, task)
    return field_params(name)


def field_eval(name: str, task: str, n: int) -> list[FieldScene]:
    """``suite:field[-select|-train][/<family>]`` → ``n`` scenes of that split
    (``alongside.sim.procgen.eval_rooms``)."""
    _check_task(name, task)
    head, _, rest = name.partition("/")
    which = head.partition(":")[2]
    if which not in _SUITES:
        raise ValueError(f"map {name!r}: unknown field suite. Fix: use one of "
                         f"{', '.join('suite:' + s for s in _SUITES)}, optionally with /<family>.")
    return field_suite(n, _SUITES[which], _family_part(name, rest))


def field_capacity(params: FieldParams) -> dict[str, int]:
    """Upper bounds of a scene's counts (to size the batched arrays for random:field)."""
    p = params
    people = {"corridor": p.corridor_people, "doorway": p.doorway_people, "intersection": p.intersection_people,
              "clutter": p.clutter_people, **{f: p.flow_people for f in _FLOWS}}
    boxes = {"corridor": 1, "doorway": 2, "intersection": 4, "clutter": p.clutter_boxes[1], **{f: 0 for f in _FLOWS}}
    circle = max(16, math.ceil(2 * math.pi * p.eight_radius[1] / 0.5))
    return {"circles": 0, "boxes": max(boxes[f] for f in p.families), "segments": 4,
            "humans": 1 + max(people[f][1] for f in p.families),
            "path": max(2 * circle + 4, 13) + (p.stop_count[1] if "stop_and_go" in p.path_kinds else 0)}


def scene_yaml(spec: MapSpec) -> str:
    """A scene (or any map) as a map file of the docs/maps.md schema, every kind of human included."""
    return map_yaml(spec)
