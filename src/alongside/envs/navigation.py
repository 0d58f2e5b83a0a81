"""Navigation to a goal among obstacles (thesis ch. 3.2): observation, action mapping, the APF
reward, the three step procedures and the velocity increment scheduling (VIS) curriculum."""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from alongside import sim
from alongside.limits import check_memory, memory_budget, shown
from alongside.envs.clearance import Clearance, check_footprint, profile_body, step_eps
from alongside.envs.core import BatchTask, BatchVectorEnv, SingleEnv, resolve_maps, scale_action, world_diagonal
from alongside.sim.maps import MapSpec
from alongside.sim.robots import Footprint
from alongside.sim.procgen import distance_field, path_waypoints

__all__ = ["SPEEDS", "FETCH_TOP", "SpeedRange", "NavParams", "SectorView", "vis_bounds", "sector_means", "apf_potential", "GoalFields", "NavigationTask",
           "NavigationEnv", "NavigationVectorEnv"]


@dataclass(frozen=True)
class SpeedRange:
    """Velocity bounds of a speed setting (thesis ch. 3.3.1)."""

    v_min: float  # m/s
    v_max: float  # m/s
    w_min: float  # rad/s
    w_max: float  # rad/s

    def __post_init__(self) -> None:
        if not (self.v_min <= self.v_max and self.w_min <= self.w_max and self.v_max > 0 and self.w_max > 0):
            raise ValueError(f"{self}: need v_min ≤ v_max, ω_min ≤ ω_max and positive maxima. "
                             "Fix: e.g. SpeedRange(0.0, 0.4, -1.2, 1.2).")

    def as_array(self) -> np.ndarray:
        return np.array([self.v_min, self.v_max, self.w_min, self.w_max])

    def scaled(self, k_v: float, k_w: float) -> "SpeedRange":
        """The setting with its v bounds times ``k_v`` and its ω bounds times ``k_w``."""
        return SpeedRange(self.v_min * k_v, self.v_max * k_v, self.w_min * k_w, self.w_max * k_w)


# (m/s, rad/s): the Fetch base's limits (Table 5.1), speed D's top; a robot profile's (v_max,
# w_max) scales every speed setting by its ratio to these (NavParams.top_speed)
FETCH_TOP = (0.75, 1.2)


SPEEDS = {
    "A": SpeedRange(0.0, 0.4, -1.2, 1.2),
    "B": SpeedRange(0.0, 0.5, -1.5, 1.5),
    "C": SpeedRange(0.0, 0.75, -2.0, 2.0),
    "D": SpeedRange(0.0, 0.75, -1.2, 1.2),
}


REWARDS = ("progress", "literal", "geodesic")
_FIELD_CELL = 0.1  # m, cell of the geodesic reward's distance field
# m: the waypoint's planner costs steps nearer a body than ε_obs + this three times their length
WAYPOINT_MARGIN = 0.3


@dataclass(frozen=True)
class NavParams:
    """Navigation task parameters; defaults are thesis Table 3.1."""

    n_sectors: int = 10  # M, laser sectors in the observation (Eq. 3.3)
    k_goal: float = 100.0  # reward on arriving at the goal
    eps_goal: float = 0.6  # m, goal distance threshold
    k_crash: float = 100.0  # penalty on a collision
    eps_obs: float = 0.4  # m, laser distance that counts as a collision
    k_attr: float = 100.0  # attractive field constant (Eq. 3.10)
    k_rep: float = 2.0  # repulsive field constant (Eq. 3.11)
    c: float = 0.04  # m, limits the repulsive field (Eq. 3.11)
    l_max: float = 2.0  # m, laser values are clipped to this (Eq. 3.2)
    xi: float = 0.3  # m/s and rad/s, velocity tolerance of the step procedures
    max_steps: int = 500  # N, steps per episode
    # "progress": Φ_{t-1} − Φ_t; "literal": Eq. 3.9 as printed; "geodesic": progress with U_attr on
    # the shortest-path distance round the obstacles instead of the straight line (the robust presets)
    reward: str = "progress"
    speed: str = "A"  # speed setting (A–D), the start of VIS when speed_to is set
    speed_to: str | None = None  # VIS target speed; None: no curriculum
    vis_episodes: int = 10_000  # N of Eq. 3.14–3.15: episodes over which VIS grows the bounds
    step: str = "stc"  # step procedure: "stc" | "odometry" | "fixed"
    # The observation's laser sectors (the reward keeps Eq. 3.2–3.3's n_sectors means at l_max):
    # None keeps the thesis' observation; the robust presets see more, nearer detail (docs/navigation.md)
    obs_sectors: int | None = None  # sectors in the observation; None: n_sectors
    obs_stat: str = "mean"  # "mean" (Eq. 3.3) | "min" (the nearest range of each sector)
    obs_l_max: float | None = None  # m, the observation's laser clip; None: l_max
    # m: the observation also gets a waypoint, where the shortest path round the obstacles (a grid
    # planner on the room's map, the geodesic reward's distance field) leads after this much path,
    # in the robot frame — a global planner's carrot for the local policy; None: none (the thesis)
    obs_waypoint: float | None = None
    # (m/s, rad/s): the robot's (v_max, w_max), the top of the speed schedule: every setting A–D is
    # the thesis' scaled by top_speed / FETCH_TOP on v and ω apart, so D, VIS' usual target, is the
    # robot's own limits (the default: the Fetch base, the thesis' settings as they are)
    top_speed: tuple[float, float] = FETCH_TOP
    # the robot's footprint and its laser, m ahead of the turning point (alongside.envs.clearance):
    # None, the thesis' 0.30 m disc on its laser, whose crash is the nearest range below eps_obs;
    # another footprint crashes where a return comes within eps_obs − 0.30 m of the footprint itself
    footprint: Footprint | None = None
    laser_x: float = 0.0

    @classmethod
    def for_robot(cls, robot, **overrides) -> "NavParams":
        """The parameters for a robot profile (``alongside.sim.robots.load_robot``): its top
        speed and turn rate scale the speed schedule (``top_speed``), and its footprint and laser
        set the crash test (``footprint``, ``laser_x``; the Fetch: the thesis' test)."""
        return cls(**{"top_speed": (float(robot.v_max), float(robot.w_max)), **profile_body(robot), **overrides})

    def speed_range(self, name: str) -> SpeedRange:
        """Speed setting ``name`` (A–D) for this robot: the thesis' bounds scaled by
        ``top_speed`` / ``FETCH_TOP`` (the thesis' own for the Fetch base)."""
        if tuple(self.top_speed) == FETCH_TOP:
            return SPEEDS[name]
        return SPEEDS[name].scaled(self.top_speed[0] / FETCH_TOP[0], self.top_speed[1] / FETCH_TOP[1])

    def __post_init__(self) -> None:
        top = self.top_speed
        if not (isinstance(top, (tuple, list)) and len(top) == 2 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and np.isfinite(x) and x > 0 for x in top)):
            raise ValueError(f"NavParams.top_speed={shown(top)}: need (v_max m/s, w_max rad/s), both > 0. Fix: use "
                             f"{FETCH_TOP} (the Fetch base) or NavParams.for_robot(load_robot(NAME)).")
        object.__setattr__(self, "top_speed", (float(top[0]), float(top[1])))
        for name in ("n_sectors", "max_steps", "vis_episodes"):
            v = getattr(self, name)
            if not (isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v > 0):
                raise ValueError(f"NavParams.{name}={shown(v)}: must be a whole number > 0. Fix: use the default, "
                                 f"{getattr(NavParams, name)}.")
        for name in ("eps_goal", "eps_obs", "l_max", "xi", "k_goal", "k_crash", "k_attr", "k_rep", "c"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not np.isfinite(v):
                raise ValueError(f"NavParams.{name}={shown(v)}: must be a finite number. Fix: use the default, "
                                 f"{getattr(NavParams, name)}.")
        for name in ("eps_goal", "eps_obs", "l_max", "xi"):
            if not getattr(self, name) > 0:
                raise ValueError(f"NavParams.{name}={getattr(self, name)}: must be > 0. Fix: use the default, "
                                 f"{getattr(NavParams, name)}.")
        if self.c < 0 or self.k_rep < 0 or self.k_attr < 0:
            raise ValueError("NavParams: k_attr, k_rep and c must be ≥ 0.")
        if self.reward not in REWARDS:
            raise ValueError(f"NavParams.reward={self.reward!r}: unknown. Fix: use one of {list(REWARDS)}.")
        for name in ("speed", "speed_to"):
            value = getattr(self, name)
            if (value is None and name == "speed") or (value is not None and value not in SPEEDS):
                raise ValueError(f"NavParams.{name}={shown(value)}: unknown speed. Fix: use one of {sorted(SPEEDS)}"
                                 f"{' (or None: no curriculum)' if name == 'speed_to' else ''}.")
        if self.step not in sim.STEP_MODES:
            raise ValueError(f"NavParams.step={self.step!r}: unknown. Fix: use one of {sorted(sim.STEP_MODES)}.")
        if self.obs_waypoint is not None and not (np.isfinite(self.obs_waypoint) and self.obs_waypoint > 0):
            raise ValueError(f"NavParams.obs_waypoint={self.obs_waypoint}: must be a path length > 0 m or None. "
                             "Fix: use 1.5.")
        _ = self.view  # validates the observation's sectors
        check_footprint("NavParams", self.footprint, self.laser_x, self.eps_obs)

    @property
    def view(self) -> "SectorView":
        """The laser sectors of the observation."""
        return SectorView(self.obs_sectors or self.n_sectors, self.obs_l_max or self.l_max, self.obs_stat)


@dataclass(frozen=True)
class SectorView:
    """How the navigation observation reads the laser: ``n`` consecutive sectors of the beams,
    each the mean (Eq. 3.3) or the minimum of its ranges clipped at ``l_max`` m."""

    n: int = 10
    l_max: float = 2.0  # m
    stat: str = "mean"  # "mean" | "min"

    def __post_init__(self) -> None:
        if not (isinstance(self.n, (int, np.integer)) and self.n >= 1):
            raise ValueError(f"SectorView.n={self.n}: need an int ≥ 1 sectors. Fix: use 10.")
        if not (np.isfinite(self.l_max) and self.l_max > 0):
            raise ValueError(f"SectorView.l_max={self.l_max}: must be a range > 0 m. Fix: use 2.0.")
        if self.stat not in ("mean", "min"):
            raise ValueError(f"SectorView.stat={self.stat!r}: unknown. Fix: use 'mean' or 'min'.")

    def __call__(self, scan: np.ndarray) -> np.ndarray:
        """scan (B, n_beams) m → (B, n) sectors."""
        if self.stat == "mean":
            return sector_means(scan, self.n, self.l_max)
        n = scan.shape[-1]
        return np.minimum.reduceat(np.minimum(scan, self.l_max), (np.arange(self.n) * n) // self.n, axis=-1)


def vis_bounds(speed_from: SpeedRange, speed_to: SpeedRange | None, episode: int, n_episodes: int) -> np.ndarray:
    """(v_min, v_max, ω_min, ω_max) for an episode under VIS (Eq. 3.14–3.15).

    The upper bound of v and both bounds of ω move linearly from speed_from to speed_to over
    n_episodes, then stay; v_min stays at speed_from's (zero: no driving backwards).
    """
    a = speed_from.as_array()
    if speed_to is None:
        return a
    frac = min(max(episode, 0), n_episodes) / n_episodes
    b = speed_to.as_array()
    return np.array([a[0], a[1] + frac * (b[1] - a[1]),
                     a[2] - frac * (abs(b[2]) - abs(a[2])), a[3] + frac * (b[3] - a[3])])


def sector_means(scan: np.ndarray, n_sectors: int, l_max: float) -> np.ndarray:
    """Eq. 3.2–3.3: ranges clipped to l_max, averaged over n_sectors consecutive sectors.

    scan (B, n) → (B, n_sectors). When n is not a multiple of n_sectors (662 beams, 10 sectors)
    sector i holds beams [⌊i n / M⌋, ⌊(i+1) n / M⌋), so sizes differ by at most one beam.
    """
    n = scan.shape[-1]
    starts = (np.arange(n_sectors) * n) // n_sectors
    counts = np.diff(np.append(starts, n))
    return np.add.reduceat(np.minimum(scan, l_max), starts, axis=-1) / counts


class GoalFields:
    """Every world's distance field to its goal (``alongside.sim.procgen.distance_field`` with
    ``margin``), padded to one array so a per-step lookup is one gather over all worlds; made
    when a world's goal changes (cached for fixed maps). ``refresh(task)`` reads the task's
    ``goal`` (B, 2), ``maps``, ``rooms`` and ``field_map(b)`` (the map the field is made on)."""

    # a task may hold several fields (the attending and following tasks up to five): each may take
    # this share of the memory budget
    BUDGET_SHARE = 1 / 8

    def __init__(self, maps, batch: int, margin: float, snap_goal: bool = False) -> None:
        w, h = max(m.width for m in maps), max(m.height for m in maps)  # grows with bigger rooms
        shape = (batch, int(np.ceil(h / _FIELD_CELL)) + 1, int(np.ceil(w / _FIELD_CELL)) + 1)
        per_world = 8.0 * shape[1] * shape[2]
        budget = int(memory_budget() * self.BUDGET_SHARE)
        check_memory(f"{batch:,} worlds' distance fields ({shape[1]:,} × {shape[2]:,} cells of {_FIELD_CELL} m each)",
                     batch * per_world, f"run at most {max(int(budget // per_world), 0):,} worlds of this map "
                     "together, or use a smaller map", budget=budget)
        self.values = np.zeros(shape)
        self.cell = np.ones((batch, 2))
        self.shape = np.ones((batch, 2), np.int64)
        self.goal = np.full((batch, 2), np.nan)
        self.margin = margin
        self.snap_goal = snap_goal  # a goal inside a body's clearance: planned to from the nearest free cell
        self.cache: dict = {}

    def refresh(self, task, goal: np.ndarray | None = None, field_map=None,
                only: np.ndarray | None = None) -> "GoalFields":
        """The fields for the task's ``goal`` (B, 2) (``goal``: these goals instead), remade
        where a world's goal changed, on ``task.field_map(b)`` (``field_map``: this function of b
        instead); ``only`` (B,) bool: in these worlds alone (the others keep theirs)."""
        goal = task.goal if goal is None else goal
        field_map = task.field_map if field_map is None else field_map
        changed = ~np.all(self.goal == goal, axis=1)
        for b in np.nonzero(changed if only is None else changed & only)[0]:
            key = (task.maps[b], tuple(goal[b]))
            f = self.cache.get(key) if task.rooms is None else None
            if f is None:
                f = distance_field(field_map(b), tuple(goal[b]), cell=_FIELD_CELL, margin=self.margin,
                                   snap_goal=self.snap_goal)
                if task.rooms is None:
                    self.cache[key] = f
            ny, nx = f.values.shape
            if ny > self.values.shape[1] or nx > self.values.shape[2]:  # a bigger room than any before
                grown = np.zeros((len(self.values), max(ny, self.values.shape[1]), max(nx, self.values.shape[2])))
                grown[:, : self.values.shape[1], : self.values.shape[2]] = self.values
                self.values = grown
            self.values[b] = 0.0
            self.values[b, :ny, :nx] = f.values
            self.cell[b] = (f.cx, f.cy)
            self.shape[b] = (ny, nx)
            self.goal[b] = goal[b]
        return self

    def at(self, xy: np.ndarray) -> np.ndarray:
        """(B,) the field at the points (B, 2), bilinear between the four nearest cell centres: the
        field is smooth in the position, so the progress reward has no steps at cell borders."""
        _, ny, nx = self.values.shape
        u = np.clip(xy[:, 0] / self.cell[:, 0] - 0.5, 0.0, nx - 1.001)
        v = np.clip(xy[:, 1] / self.cell[:, 1] - 0.5, 0.0, ny - 1.001)
        j, i = u.astype(np.int64), v.astype(np.int64)
        fu, fv, b = u - j, v - i, np.arange(len(xy))
        f = self.values
        return ((1 - fv) * ((1 - fu) * f[b, i, j] + fu * f[b, i, j + 1])
                + fv * ((1 - fu) * f[b, i + 1, j] + fu * f[b, i + 1, j + 1]))


def apf_potential(d_goal: np.ndarray, sectors: np.ndarray, params: NavParams) -> np.ndarray:
    """Φ = U_attr + U_rep (Eq. 3.10–3.11): U_attr = k_attr·d_goal, U_rep = k_rep Σ_i (1/(c + d_i)
    − 1/(c + l_max)) over the clipped sector values d_i (B, M) m. (B,)."""
    p = params
    return p.k_attr * d_goal + p.k_rep * (1.0 / (p.c + sectors) - 1.0 / (p.c + p.l_max)).sum(-1)


class NavigationTask(BatchTask):
    """B navigation worlds. See ``NavigationEnv`` for the spaces, rewards and episode ends."""

    def __init__(self, num_worlds: int = 1, map: str | MapSpec = "nav-train", params: NavParams | None = None,
                 sim_params: sim.SimParams | None = None, **overrides) -> None:
        params = params or NavParams()
        if overrides:
            params = NavParams(**{**params.__dict__, **overrides})
        self.params = params
        maps, rooms = resolve_maps(map, num_worlds, "nav")
        for m in maps:
            if not m.goals:
                raise ValueError(f"{m.source}: field 'goals': a navigation map needs goal candidates. "
                                 "Fix: add goals: [[x, y], ...].")
        sim_params = sim_params or sim.SimParams()
        body = None if params.footprint is None else Clearance(params.footprint, params.laser_x,
                                                               sim.beam_angles(sim_params.laser), params.eps_obs)
        step = sim.StepSpec(params.step, xi=params.xi, eps_obs=step_eps(params.eps_obs, body))
        super().__init__(maps, sim_params, step, params.max_steps, rooms)
        self.body = body
        self.goal = np.zeros((num_worlds, 2))
        start = params.speed_range(params.speed)
        self.bounds = np.tile(start.as_array(), (num_worlds, 1))  # per-episode VIS bounds
        self.potential = np.zeros(num_worlds)
        top = params.speed_range(params.speed_to or params.speed)
        diag = world_diagonal(maps, rooms)
        view = params.view
        wp = [] if params.obs_waypoint is None else [diag, diag]
        low = np.r_[np.zeros(view.n), -diag, -diag, np.negative(wp), min(top.v_min, 0.0), min(top.w_min, start.w_min)]
        high = np.r_[np.full(view.n, view.l_max), diag, diag, wp, max(top.v_max, start.v_max),
                     max(top.w_max, start.w_max)]
        self.observation_space = gym.spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        # reward "geodesic": the distance field to each world's goal; the waypoint: a path cost that
        # keeps away from bodies where the room lets it (WAYPOINT_MARGIN)
        self._geodesic = GoalFields(maps, num_worlds, 0.0) if params.reward == "geodesic" else None
        self._planner = GoalFields(maps, num_worlds, WAYPOINT_MARGIN) if params.obs_waypoint is not None else None

    # ---- curriculum ----------------------------------------------------------------------------
    def speed_bounds(self, episode: int) -> np.ndarray:
        p = self.params
        return vis_bounds(p.speed_range(p.speed), p.speed_range(p.speed_to) if p.speed_to else None, episode,
                          p.vis_episodes)

    # ---- hooks ---------------------------------------------------------------------------------
    def reset_worlds(self, worlds: np.ndarray) -> None:
        for i, b in enumerate(worlds):
            goals = self.maps[b].goals
            self.goal[b] = goals[int(self.gens[b].integers(len(goals)))]
            self.bounds[b] = self.speed_bounds(self.episode_count + i)
        self.potential[worlds] = self._potential()[worlds]

    def goal_test(self) -> tuple[np.ndarray, np.ndarray]:
        return self.goal, np.full(self.batch, self.params.eps_goal)

    def render_goal(self, b: int) -> tuple[float, float]:
        return float(self.goal[b, 0]), float(self.goal[b, 1])

    def commands(self, actions: np.ndarray) -> np.ndarray:
        """Eq. 3.5–3.8: [−1, 1] → [min, max] of the episode's bounds, then clipped."""
        return scale_action(np.asarray(actions, np.float64).reshape(self.batch, 2), self.bounds)

    def field_map(self, b: int) -> MapSpec:
        """The map world b's distance fields are made on: its own."""
        return self.maps[b]

    def d_goal(self) -> np.ndarray:
        return np.hypot(*(self.goal - self.state.robot.pose[:, :2]).T)

    def goal_in_robot_frame(self) -> np.ndarray:
        """(B, 2) m: the goal in the robot frame, seen from its true pose or, with the realism
        model ``odom_pose``, from its own odometry estimate."""
        return self._in_robot_frame(self.goal)

    def _in_robot_frame(self, points: np.ndarray) -> np.ndarray:
        pose = self.state.robot.est if self.sim_params.realism.odom_pose else self.state.robot.pose
        d = points - pose[:, :2]
        c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        return np.stack([c * d[:, 0] + s * d[:, 1], c * d[:, 1] - s * d[:, 0]], -1)

    def observe(self) -> np.ndarray:
        p = self.params
        parts = [p.view(self.scan), self.goal_in_robot_frame()]
        if p.obs_waypoint is not None:
            parts.append(self._in_robot_frame(self.waypoint()))
        return np.concatenate([*parts, self.prev_cmd], -1).astype(np.float32)

    def waypoint(self) -> np.ndarray:
        """(B, 2) m, world frame: where the planned path from each robot to its goal leads after
        ``obs_waypoint`` m (``alongside.sim.procgen.path_waypoints`` over a distance field that
        costs steps within ``WAYPOINT_MARGIN`` of the clearance ε_obs three times their length),
        or the goal itself once the path reaches it. The path starts at the true position (the
        planner's localisation is taken as exact)."""
        f = self._planner.refresh(self)
        pts, arrived = path_waypoints(f.values, f.shape, f.cell, np.ascontiguousarray(self.state.robot.pose[:, :2]),
                                      self.params.obs_waypoint)
        return np.where(arrived[:, None], self.goal, pts)

    def geodesic(self) -> np.ndarray:
        """(B,) m: the shortest-path distance from each robot to its goal, round the obstacles
        (through gaps the robot passes, ``alongside.sim.procgen.distance_field``). Fields are
        made when a world's goal changes (cached for fixed maps)."""
        return self._geodesic.refresh(self).at(self.state.robot.pose[:, :2])

    def _potential(self, d_goal: np.ndarray | None = None) -> np.ndarray:
        """Φ = U_attr + U_rep (Eq. 3.10–3.11) over the clipped sector values; U_attr on the
        geodesic distance with ``reward="geodesic"``."""
        p = self.params
        d = self.geodesic() if p.reward == "geodesic" else (self.d_goal() if d_goal is None else d_goal)
        return apf_potential(d, sector_means(self.scan, p.n_sectors, p.l_max), p)

    def evaluate(self, stalled: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        p = self.params
        d_obs = self.nearest_range(p.eps_obs)
        crash = (d_obs < p.eps_obs) | self.state.robot.contact
        d_goal = self.d_goal()
        success = ~crash & (d_goal < p.eps_goal)  # Algorithm 3.1 tests the crash first
        phi = self._potential(d_goal)
        if p.reward in ("progress", "geodesic"):
            shaped = self.potential - phi
        else:  # Eq. 3.9 as printed: −U_attr − U_rep − r_{t−1}
            shaped = -phi - self.prev_reward
        self.potential[:] = phi
        reward = np.where(success, p.k_goal, np.where(crash, -p.k_crash, shaped))
        return reward, crash | success, {"success": success, "crash": crash, "d_goal": d_goal, "d_obs": d_obs}


class NavigationEnv(SingleEnv):
    """Navigate a differential-drive robot to a goal among obstacles (thesis ch. 3).

    ## Action Space
    ``Box(-1, 1, (2,), float32)``: (v, ω) normalised; mapped to the speed setting's bounds by
    Eq. 3.5–3.6 and clipped (Eq. 3.7–3.8). Speeds: A v∈[0, 0.4] ω∈[−1.2, 1.2]; B [0, 0.5]
    [−1.5, 1.5]; C [0, 0.75] [−2, 2]; D [0, 0.75] [−1.2, 1.2]. With ``speed_to`` the bounds grow
    per episode by VIS (Eq. 3.14–3.15). Another robot (``NavParams.for_robot``): every setting's
    v bounds × v_max / 0.75 and ω bounds × w_max / 1.2, so D is the robot's own limits.

    ## Observation Space
    ``Box(14,) float32``: 10 sector means of the 662-beam laser clipped at l_max = 2 m (Eq. 3.2–
    3.3), the goal (p_x, p_y) in the robot frame (m), the previous executed command (v m/s, ω rad/s).
    ``obs_sectors`` / ``obs_stat`` / ``obs_l_max`` change the laser part; ``obs_waypoint`` = L adds,
    after the goal, where the planned path to it leads L m on, in the robot frame (``Box(16,)``
    with the thesis' sectors; docs/navigation.md).

    ## Rewards
    +k_goal (100) when d_goal < ε_goal (0.6 m); −k_crash (100) when the laser minimum
    d_obs < ε_obs (0.4 m) or the robot touches a body (another ``footprint``: a return within
    ε_obs − 0.30 m of the footprint, ``alongside.envs.clearance``); otherwise, with Φ = k_attr d_goal +
    k_rep Σ_i (1/(c + d_i) − 1/(c + l_max)): ``reward="progress"`` (default) Φ_{t−1} − Φ_t, or
    ``reward="literal"`` −Φ_t − r_{t−1} (Eq. 3.9 as printed), or ``reward="geodesic"``: progress
    with U_attr on the shortest-path distance round the obstacles (the robust presets).

    ## Episode End
    Terminated on goal or crash; truncated after ``max_steps`` (500) steps. An action that lasts
    longer than the stall limit (30 s: the ``odometry`` step on a blocked robot) ends the episode
    too and sets ``info["stall"]`` (terminated when the robot is then in collision, as it usually
    is, else truncated); a training loop ends the run there, as openai_ros did.

    ## Step procedures
    ``step="stc"`` (thesis Algorithm 3.1), ``"odometry"`` (openai_ros), ``"fixed"`` (gym-gazebo,
    0.1 s). ``info["step_time"]`` is the simulated time the action took.

    ## Version History
    * v0: initial version.
    """

    task_cls = NavigationTask


class NavigationVectorEnv(BatchVectorEnv):
    """``num_envs`` navigation worlds stepped together (see ``NavigationEnv``)."""

    task_cls = NavigationTask
