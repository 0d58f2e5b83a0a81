"""Machinery shared by every task: a batch of B worlds stepped together, per-world seeding and
episode bookkeeping, and the two Gymnasium faces of a task (a single ``gymnasium.Env`` and a
batch-native ``gymnasium.vector.VectorEnv``).

A task subclasses ``BatchTask`` and supplies the task-specific parts (reset poses, commands from
actions, observation, reward, terminal tests). ``step`` is one compiled ``advance`` call and one
compiled scan for all B worlds; the rest is vectorized numpy over the world axis.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from alongside import sim
from alongside.limits import check_count, shown
from alongside.sim.build import load_world, reset_humans, sample_start, state_from_maps
from alongside.sim.maps import MapSpec, load_map
from alongside.sim.field import FieldParams, draw_scene, field_capacity, field_map
from alongside.sim.procgen import CrowdParams, RoomParams, add_pedestrians, generate_room, room_capacity, room_params

__all__ = ["BatchTask", "SingleEnv", "BatchVectorEnv", "EPISODE_KEYS", "WORLD_BYTES", "scale_action", "resolve_maps",
           "world_diagonal", "check_seeds"]

# Per-episode metrics reported in info["episode"] when an episode ends (SPEC §3, issue "metrics").
EPISODE_KEYS = ("return", "steps", "time", "success", "crash", "stall", "time_to_goal", "path_length",
                "mean_abs_dv", "mean_abs_dw")


def scale_action(actions: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """Normalised actions (B, 2) in [−1, 1] → commands (v m/s, ω rad/s) in the bounds
    (v_min, v_max, ω_min, ω_max), (4,) or (B, 4): linear (thesis Eq. 3.5–3.6), then clipped
    (Eq. 3.7–3.8). float64."""
    a = np.asarray(actions, np.float64)
    b = np.asarray(bounds, np.float64)
    lo, hi = b[..., [0, 2]], b[..., [1, 3]]
    return np.clip(lo + (a + 1.0) * (hi - lo) / 2.0, lo, hi)


# bytes a world takes before any grid over its map (measured: 6 kB a navigation world, 25 kB an
# attending one, 28 kB with a procedural room; the distance fields are counted apart, GoalFields)
WORLD_BYTES = 64_000


def _whole(x: Any) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


def check_seeds(seed: Any, n: int, who: str = "reset") -> list[int] | None:
    """``seed`` (None, an int, or one int per world) → one seed per world (int seed: seed + b),
    or None. Refused with one line: a seed that is not a whole number ≥ 0, a list of another
    length than the worlds."""
    if seed is None:
        return None
    fix = f"Fix: pass {who}(seed=0), or a list of {n} whole numbers ≥ 0."
    if _whole(seed):
        seeds = [int(seed) + b for b in range(n)]
    elif isinstance(seed, (list, tuple, np.ndarray)):
        seeds = list(seed)
        if len(seeds) != n:
            raise ValueError(f"{who}: {len(seeds)} seed(s) for {n} world(s). {fix}")
        bad = [s for s in seeds if not _whole(s)]
        if bad:
            raise ValueError(f"{who}: seed {shown(bad[0])} is not a whole number. {fix}")
        seeds = [int(s) for s in seeds]
    else:
        raise ValueError(f"{who}: seed={shown(seed)} is not a whole number or a list of them. {fix}")
    if min(seeds) < 0:
        raise ValueError(f"{who}: seed {min(seeds)} is negative (seeds are whole numbers ≥ 0). {fix}")
    return seeds


def world_seed(seed: int) -> tuple[np.random.Generator, np.uint64]:
    """One world's generators from its integer seed: numpy for resets, uint64 for the kernels."""
    ss = np.random.SeedSequence(int(seed))
    return np.random.Generator(np.random.PCG64(ss)), ss.generate_state(2, np.uint64)[1]


class BatchTask:
    """B worlds of one task, stepped together. Subclasses set ``observation_space`` and
    ``action_space`` (single-world spaces) and implement the hooks below."""

    observation_space: gym.spaces.Box
    action_space: gym.spaces.Space

    def __init__(self, maps: list[MapSpec], sim_params: sim.SimParams, step: sim.StepSpec, max_steps: int,
                 rooms: RoomParams | None = None, crowd: CrowdParams | None = None) -> None:
        if not _whole(max_steps) or max_steps < 1:
            raise ValueError(f"max_steps={shown(max_steps)}: must be a whole number ≥ 1. Fix: use e.g. 500.")
        self.maps = list(maps)
        self.batch = len(maps)
        self.sim_params = sim_params
        self.step_spec = step
        self.max_steps = int(max_steps)
        # procedural worlds: a new room per episode, drawn at reset (``maps[b]`` is the current one)
        self.rooms = rooms
        # APF pedestrians added to every world at each episode's start (``maps[b]`` then holds
        # them; ``base_maps[b]`` is the world without them)
        self.crowd = crowd if crowd is not None and crowd.n > 0 else None
        self.base_maps = list(maps)
        capacity = None if rooms is None else field_capacity(rooms) if isinstance(rooms, FieldParams) \
            else room_capacity(rooms)
        if self.crowd is not None:
            capacity = dict(capacity or {})
            base_h = capacity.get("humans", max(len(m.humans) + (m.person is not None) for m in maps))
            capacity["humans"] = base_h + self.crowd.n
            capacity["path"] = max(capacity.get("path", 0), self.crowd.goals[1],
                                   max((len(h.path) for m in maps for h in m.humans), default=0))
        self.state, _ = state_from_maps(self.maps, 0, capacity)
        self.gens = [world_seed(b)[0] for b in range(self.batch)]
        self.episode_count = 0  # episodes started across all worlds: drives curricula
        b = self.batch
        self.steps = np.zeros(b, np.int64)
        self.time = np.zeros(b)
        self.ret = np.zeros(b)
        self.path_length = np.zeros(b)
        self.sum_abs_da = np.zeros((b, 2))
        self.prev_cmd = np.zeros((b, 2))  # last executed command (v, ω): part of the observation
        self.prev_reward = np.zeros(b)
        self.scan = np.zeros((b, sim_params.laser.n_beams), np.float32)
        # domain randomisation of the realism models (``randomise_realism``): off
        self._realism: dict[str, Any] | None = None
        # the crash test of a footprint other than the thesis' disc (``alongside.envs.clearance``,
        # set by the task after this): None, the thesis' nearest range below ε_obs
        self.body = None

    def randomise_realism(self, fields: dict[str, float | bool], seed: int) -> None:
        """Train under a randomised realism profile: before every ``batch`` episodes started,
        the models' strengths are drawn anew around ``fields`` (``alongside.sim.realism.randomised``)
        from a generator seeded by ``seed``, for all worlds (the kernels take one parameter set)."""
        self._realism = {"fields": dict(fields), "base": self.sim_params, "next": self.episode_count,
                         "rng": np.random.default_rng([int(seed), 0x5EA1]), "now": None}

    def _draw_realism(self) -> None:
        from alongside.sim.realism import apply_realism, randomised

        r = self._realism
        r["now"] = randomised(r["fields"], r["rng"])
        r["next"] = self.episode_count + self.batch
        self.sim_params = apply_realism(r["base"], r["now"])

    # ---- hooks ---------------------------------------------------------------------------------
    def reset_worlds(self, worlds: np.ndarray) -> None:
        """Task-specific reset of the given worlds (goals, curricula...); robot already placed."""

    def commands(self, actions: np.ndarray) -> np.ndarray:
        """(B, ...) agent actions → (B, 2) commands (v m/s, ω rad/s)."""
        raise NotImplementedError

    def goal_test(self) -> tuple[np.ndarray, np.ndarray]:
        """(goal (B, 2), eps_goal (B,)) for the stc step's in-action goal test (eps < 0: none)."""
        b = self.batch
        return np.zeros((b, 2)), np.full(b, -1.0)

    def observe(self) -> np.ndarray:
        """(B, obs_dim) float32 observation of every world's current state."""
        raise NotImplementedError

    def render_goal(self, b: int) -> tuple[float, float] | None:
        """The goal marker drawn for world b, if any."""
        return None

    def evaluate(self, stalled: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """After an action: (reward (B,), terminated (B,), flags with 'success' and 'crash')."""
        raise NotImplementedError

    def nearest_range(self, eps: float) -> np.ndarray:
        """(B,) m: d_obs, the nearest range along the laser's beams that the crash test (< eps)
        reads: the scan's minimum; with a noisy laser (realism) the noise-free distance decides
        below eps — a dropout or a spurious short return is not a collision — and values
        above it read the scan's minimum, at least eps. A footprint other than the thesis' disc
        (``self.body``): the clearance of the returns to the footprint plus 0.30 m, the range the
        Fetch would read at that clearance (``alongside.envs.clearance``), by the same rule."""
        lp = self.sim_params.laser
        noisy = not (lp.noise_std == 0.0 and lp.dropout == 0.0 and lp.spurious == 0.0)
        if self.body is not None:
            d = self.body.d_obs(self.scan)
            if not noisy:
                return d
            clean = dataclasses.replace(self.sim_params, laser=dataclasses.replace(lp, noise_std=0.0, dropout=0.0,
                                                                                   spurious=0.0))
            exact = self.body.d_obs(sim.scan(self.state, clean))
            return np.where(exact < eps, exact, np.maximum(d, eps))
        d = self.scan.min(-1)
        if not noisy:
            return d
        exact = sim.near_min_range(self.state, self.sim_params, eps)
        return np.where(exact < eps, exact, np.maximum(d, eps)).astype(d.dtype)

    def place(self, worlds: np.ndarray, poses: np.ndarray) -> None:
        """Put the robots of ``worlds`` at ``poses`` (k, 3) after a reset (evaluation starts):
        the pose and the robot's own estimate of it, which the odometry integrates from there."""
        r = self.state.robot
        r.pose[worlds] = poses
        r.est[worlds] = r.pose[worlds]

    # ---- episodes ------------------------------------------------------------------------------
    def seed(self, seeds: list[int]) -> None:
        """Seed every world: ``seeds`` holds one whole number ≥ 0 per world."""
        for b, s in enumerate(check_seeds(list(seeds), self.batch, "seed")):
            self.gens[b], self.state.rng[b] = world_seed(s)

    def start_pose(self, b: int) -> np.ndarray:
        return sample_start(self.maps[b], self.gens[b])

    def reset(self, worlds: np.ndarray) -> None:
        worlds = np.asarray(worlds, np.int64)
        if worlds.size == 0:
            return
        if self._realism is not None and self.episode_count >= self._realism["next"]:
            self._draw_realism()
        r = self.state.robot
        if self.rooms is not None:
            for i, b in enumerate(worlds):
                density = self.rooms.density(self.episode_count + i)
                draw = draw_scene if isinstance(self.rooms, FieldParams) else generate_room
                self.maps[b] = self.base_maps[b] = draw(self.rooms, self.gens[b], density,
                                                                 name=f"random-{self.episode_count + i}")
                load_world(self.state, int(b), self.maps[b])
        reset_humans(self.state, self.maps, worlds)
        for b in worlds:
            r.pose[b] = self.start_pose(int(b))  # the room and its humans are in place: starts are checked against them
        if self.crowd is not None:  # pedestrians around the robot's start
            for b in worlds:
                self.maps[b] = add_pedestrians(self.base_maps[b], self.crowd, self.gens[b], r.pose[b, :2])
                load_world(self.state, int(b), self.maps[b])
        r.vel[worlds] = r.cmd[worlds] = r.odom[worlds] = r.applied[worlds] = 0.0
        r.est[worlds] = r.pose[worlds]
        r.contact[worlds] = False
        for arr in (self.steps, self.time, self.ret, self.path_length, self.sum_abs_da, self.prev_cmd, self.prev_reward):
            arr[worlds] = 0
        mask = np.zeros(self.batch, bool)
        mask[worlds] = True
        sim.scan(self.state, self.sim_params, self.scan, active=mask)
        self.reset_worlds(worlds)
        self.episode_count += worlds.size

    def step(self, actions: np.ndarray, active: np.ndarray | None = None
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Advance every world (or the ``active`` ones) by one agent action. Returns (obs,
        reward, terminated, truncated, info) as they are after the action (no autoreset here).
        Inactive worlds do not move; their entries are not meaningful."""
        act = np.ones(self.batch, bool) if active is None else np.asarray(active, bool)
        cmd = self.commands(self.check_actions(actions))
        r = self.state.robot
        r.cmd[act] = cmd[act]
        last = self.steps + 1 >= self.max_steps
        xy0 = r.pose[:, :2].copy()
        goal, eps_goal = self.goal_test()
        duration, stalled = sim.advance(self.state, self.sim_params, self.step_spec, goal, eps_goal, last, act)
        sim.scan(self.state, self.sim_params, self.scan, active=act)
        if self.sim_params.realism.scan_lag > 0:  # the robot moves on after the scan (realism)
            duration = duration + sim.coast(self.state, self.sim_params, act)
        self.steps += act
        self.time += duration
        self.path_length += np.hypot(*(r.pose[:, :2] - xy0).T)
        moved = act & (self.steps > 1)
        self.sum_abs_da += np.where(moved[:, None], np.abs(cmd - self.prev_cmd), 0.0)
        self.prev_cmd[act] = cmd[act]
        reward, terminated, flags = self.evaluate(stalled)
        self.prev_reward[act] = reward[act]
        self.ret += np.where(act, reward, 0.0)
        truncated = ~terminated & (last | stalled)
        info = {"step_time": duration, "stall": stalled, **flags}
        done = terminated | truncated
        if done.any():
            info["episode"] = self.episode_metrics(done, flags, stalled)
        return self.observe(), reward, terminated, truncated, info

    def check_actions(self, actions: Any) -> np.ndarray:
        """The actions as an array of the action space's batched shape; a wrong shape or a
        non-finite value (NaN would pass into the reward and the observation) is refused."""
        space = self.action_space
        shape = (self.batch, *space.shape)
        if np.iscomplexobj(actions) or (isinstance(actions, (list, tuple)) and any(isinstance(v, complex)
                                                                                   for v in np.ravel(actions))):
            raise ValueError(f"step: complex actions {shown(actions)}: an action is real. Fix: pass an array of "
                             f"shape {shape} of real numbers.")
        try:
            a = np.asarray(actions, dtype=np.float64 if isinstance(space, gym.spaces.Box) else None)
        except (TypeError, ValueError):
            raise ValueError(f"step: actions {shown(actions)} are not numbers. Fix: pass an array of shape {shape}.") \
                from None
        if a.dtype.kind not in "biuf":
            raise ValueError(f"step: actions {shown(actions)} are not numbers. Fix: pass an array of shape {shape}.")
        if a.size != int(np.prod(shape)) or a.ndim < len(space.shape):
            raise ValueError(f"step: actions of shape {a.shape}; expected {shape} ({self.batch} world(s) × "
                             f"{space}). Fix: pass one action per world.")
        a = a.reshape(shape)
        if isinstance(space, gym.spaces.Discrete) and a.dtype.kind in "fc" and np.all(np.isfinite(a)) \
                and not np.all(a == np.round(a)):
            raise ValueError(f"step: actions {a.ravel()[:8].tolist()} are not whole numbers; this env takes "
                             f"{space}. Fix: pass integer actions.")
        if a.dtype.kind in "fc" and not np.all(np.isfinite(a)):
            bad = np.nonzero(~np.isfinite(a.reshape(self.batch, -1)).all(-1))[0]
            raise ValueError(f"step: non-finite actions (NaN or inf) in world(s) {bad.tolist()[:10]}. Fix: check the "
                             "policy's output; actions must be finite numbers in [-1, 1].")
        return a

    def episode_metrics(self, done: np.ndarray, flags: dict[str, np.ndarray], stalled: np.ndarray) -> dict[str, np.ndarray]:
        """Metrics of the episodes that end now (entries of other worlds are meaningless)."""
        n_da = np.maximum(self.steps - 1, 1)[:, None]
        success = flags["success"] & done
        return {
            "return": self.ret.copy(),
            "steps": self.steps.copy(),
            "time": self.time.copy(),
            "success": success,
            "crash": flags["crash"] & done,
            "stall": stalled & done,
            "time_to_goal": np.where(success, self.time, np.nan),
            "path_length": self.path_length.copy(),
            "mean_abs_dv": self.sum_abs_da[:, 0] / n_da[:, 0],
            "mean_abs_dw": self.sum_abs_da[:, 1] / n_da[:, 0],
            "_done": done.copy(),
        }

    # ---- checkpoints ---------------------------------------------------------------------------
    def curriculum_state(self) -> dict[str, Any]:
        out: dict[str, Any] = {"episode_count": int(self.episode_count)}
        if self._realism is not None:
            r = self._realism
            out["realism"] = {"rng": r["rng"].bit_generator.state, "next": int(r["next"]), "now": r["now"]}
        return out

    def load_curriculum_state(self, state: dict[str, Any]) -> None:
        from alongside.sim.realism import apply_realism

        self.episode_count = int(state["episode_count"])
        if self._realism is not None and "realism" in state:
            r, saved = self._realism, state["realism"]
            r["rng"].bit_generator.state = saved["rng"]
            r["next"], r["now"] = int(saved["next"]), saved["now"]
            if r["now"] is not None:
                self.sim_params = apply_realism(r["base"], r["now"])


def resolve_maps(map_name: str | MapSpec | RoomParams | list[MapSpec], n: int, task: str = "nav"
                 ) -> tuple[list[MapSpec], RoomParams | None]:
    """The worlds of a task: (one map per world, the room distribution or None).

    ``map_name``: a shipped map's name or a map file (every world), a MapSpec, a list of n
    MapSpecs (one per world: a validation suite), or procedural rooms — ``"random"``,
    ``"random:<preset>"`` (``alongside.sim.procgen.ROOM_PRESETS``) or a RoomParams — with a new
    room per episode (the first ones drawn from seed 0 until the worlds are seeded and reset).
    """
    check_count("num_worlds", n, per_item=WORLD_BYTES, what="worlds", example=64)
    rooms = None
    if isinstance(map_name, FieldParams) or (isinstance(map_name, str) and map_name.startswith("random:field")):
        rooms = field_map(map_name, task) if isinstance(map_name, str) else map_name
    elif isinstance(map_name, RoomParams):
        rooms = map_name if map_name.task == task else dataclasses.replace(map_name, task=task)
    elif isinstance(map_name, str) and (map_name == "random" or map_name.startswith("random:")):
        rooms = room_params(map_name.partition(":")[2] or "random", task=task)
    if rooms is not None:
        gen = np.random.default_rng(0)
        draw = draw_scene if isinstance(rooms, FieldParams) else generate_room
        return [draw(rooms, gen, rooms.density(0)) for _ in range(n)], rooms
    if isinstance(map_name, (list, tuple)):
        if len(map_name) != n or not all(isinstance(m, MapSpec) for m in map_name):
            raise ValueError(f"map: a list of maps needs one MapSpec per world ({n}), got {len(map_name)} items.")
        return list(map_name), None
    if not isinstance(map_name, (str, os.PathLike, MapSpec)) or (isinstance(map_name, str) and not map_name.strip()):
        raise ValueError(f"map={shown(map_name)}: not a map. Fix: pass a shipped map's name (e.g. map='nav-train'), "
                         "the path of a .yaml map file, a MapSpec, a list of MapSpecs, 'random' or 'random:<preset>'.")
    spec = map_name if isinstance(map_name, MapSpec) else load_map(map_name)
    return [spec] * n, None


def world_diagonal(maps: list[MapSpec], rooms: RoomParams | None) -> float:
    """m: the longest distance inside any of the worlds (observation bounds)."""
    if rooms is not None:
        return float(np.hypot(rooms.width[1], rooms.height[1]))
    return float(max(np.hypot(m.width, m.height) for m in maps))


class SingleEnv(gym.Env):
    """A ``gymnasium.Env`` over one world of a ``BatchTask``. Subclasses set ``task_cls``."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    task_cls: type[BatchTask]

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r}: only 'rgb_array' is supported. Fix: pass render_mode='rgb_array'.")
        self.task = self.task_cls(num_worlds=1, **kwargs)
        self.observation_space = self.task.observation_space
        self.action_space = self.task.action_space
        self.render_mode = render_mode
        self._trail: list[np.ndarray] = []
        self._was_reset = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None and not (_whole(seed) and seed >= 0):
            raise ValueError(f"reset: seed={shown(seed)} must be a whole number ≥ 0 or None. Fix: e.g. reset(seed=0).")
        super().reset(seed=None if seed is None else int(seed))
        if seed is not None:
            self.task.seed([int(seed)])
        self.task.reset(np.array([0]))
        self._was_reset = True
        self._trail = [self.task.state.robot.pose[0, :2].copy()]
        return self.task.observe()[0], {}

    def step(self, action):
        if not self._was_reset:
            raise ValueError(f"{type(self).__name__}.step before reset: the world holds no episode yet. "
                             "Fix: call reset() (e.g. reset(seed=0)) first.")
        obs, reward, terminated, truncated, info = self.task.step(np.asarray(action)[None])
        self._trail.append(self.task.state.robot.pose[0, :2].copy())
        single = {k: (v[0] if isinstance(v, np.ndarray) else v) for k, v in info.items() if k != "episode"}
        if "episode" in info:
            single["episode"] = {k: v[0].item() for k, v in info["episode"].items() if not k.startswith("_")}
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), single

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from alongside.sim.render import draw_scene

        t = self.task
        h = t.state.humans
        humans = [tuple(h.pose[0, k]) + (h.radius[0, k],) for k in range(h.n[0])]
        person = None
        if h.has_person[0]:
            person, humans = humans[0], humans[1:]
        return draw_scene(t.maps[0], tuple(t.state.robot.pose[0]), humans=humans, person=person,
                          scan=t.scan[0], goal=t.render_goal(0), trail=np.array(self._trail),
                          footprint=t.sim_params.robot)


class BatchVectorEnv(VectorEnv):
    """A batch-native ``gymnasium.vector.VectorEnv``: one call steps all worlds in compiled code.

    Autoreset mode SAME_STEP: a world whose episode ends is reset within the same ``step``; the
    returned observation is the new episode's first, the last one is in ``info["final_obs"]``
    (with the mask ``info["_final_obs"]``) and the episode metrics in ``info["episode"]`` (mask
    ``info["_episode"]``). World b seeded with ``seed + b`` equals a single env seeded so.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}
    task_cls: type[BatchTask]

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        num_envs = check_count("num_envs", num_envs, per_item=WORLD_BYTES, what="worlds", example=64)
        self.task = self.task_cls(num_worlds=num_envs, **kwargs)
        self.num_envs = num_envs
        self.single_observation_space = self.task.observation_space
        self.single_action_space = self.task.action_space
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self._was_reset = False

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        seeds = check_seeds(seed, self.num_envs)
        if seeds is not None:
            self.task.seed(seeds)
            self._np_random, _ = gym.utils.seeding.np_random(seeds[0])
        self.task.reset(np.arange(self.num_envs))
        self._was_reset = True
        return self.task.observe().copy(), {}

    def step(self, actions):
        if not self._was_reset:
            raise ValueError(f"{type(self).__name__}.step before reset: the worlds hold no episode yet. "
                             "Fix: call reset() (e.g. reset(seed=0)) first.")
        obs, reward, terminated, truncated, info = self.task.step(actions)
        done = terminated | truncated
        if done.any():
            info["final_obs"] = obs.copy()
            info["_final_obs"] = done.copy()
            info["_episode"] = info["episode"].pop("_done")
            worlds = np.nonzero(done)[0]
            self.task.reset(worlds)
            obs = self.task.observe()
        return obs.copy(), reward.astype(np.float64), terminated, truncated, info
