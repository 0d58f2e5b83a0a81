"""The one training loop: vector envs, curricula, periodic evaluation, CSV and TensorBoard
logs, a progress bar, atomic checkpoints and resume after a kill.

A run lives in one folder:
    config.json      the NavTrainConfig (a rerun with other values is refused)
    meta.json        seed, git revision, start time
    episodes.csv     one row per finished training episode
    eval.csv         one row per evaluation round
    checkpoint.pt    everything needed to resume (agent, optimizers, replay, curriculum, RNGs)
    policy.pt        the final agent (what ``alongside eval`` and ``render`` load)
    summary.json     the run's figures when it ends
    tb/              TensorBoard scalars
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import signal
import subprocess
import sys
import threading
import time
from collections import deque
from pathlib import Path
from dataclasses import dataclass
from typing import Any, Callable

import gymnasium as gym
import numba
import numpy as np
import torch

from alongside import sim
from alongside.agents import SAC, NStepWriter, ObsLayout, ReplayBuffer, SACConfig
from alongside.envs.attending import AttendingTask, AttendingVectorEnv, AttendParams
from alongside.envs.navigation import NavigationTask, NavigationVectorEnv, NavParams
from alongside.envs.mirror import MirroredPolicy
from alongside.envs.smoothing import SmoothingParams, smoothing_weights
from alongside.experiments.checkpoint import atomic_write_json, atomic_write_text, load_checkpoint, np_to_torch, save_checkpoint, torch_to_np
from alongside.experiments.config import AttendTrainConfig, NavTrainConfig, config_from_json
from alongside.sim.realism import realism_sim_params

__all__ = ["train", "train_nav", "train_attend", "make_agent", "evaluate_nav", "evaluate_attend", "nav_params",
           "attend_params", "load_policy", "checkpoint_config", "policy_kind", "trained_episodes", "TaskSpec", "NAV", "ATTEND",
           "TASKS", "task_spec", "use_threads", "train_many", "Probe", "stack_group", "TrainingInterrupted", "policy_file", "eval_rooms", "room_map", "EPISODE_COLUMNS",
           "git_revision"]

EPISODE_COLUMNS = ("episode", "world", "env_steps", "wall_s", "return", "steps", "time", "success", "crash",
                   "stall", "time_to_goal", "path_length", "mean_abs_dv", "mean_abs_dw", "v_max", "w_max")


def git_revision() -> str:
    """Short revision of the checkout, with "-dirty" when tracked files differ from it."""
    try:
        run = dict(capture_output=True, text=True, cwd=Path(__file__).parent, timeout=5)
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], **run).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], **run).stdout.strip()
        return (rev + ("-dirty" if dirty else "")) if rev else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def nav_params(cfg: NavTrainConfig, *, final_speed: bool = False) -> NavParams:
    """Env parameters of a run; ``final_speed`` gives the speed the curriculum ends at, fixed."""
    common = dict(step=cfg.step, reward=cfg.reward, max_steps=cfg.max_steps, obs_sectors=cfg.obs_sectors,
                  obs_stat=cfg.obs_stat, obs_l_max=cfg.obs_clip, k_crash=cfg.k_crash,
                  obs_waypoint=cfg.obs_waypoint)
    if final_speed:
        return NavParams(speed=cfg.to or cfg.speed, **common)
    return NavParams(speed=cfg.speed, speed_to=cfg.to, vis_episodes=cfg.vis_episodes or cfg.episodes, **common)


def room_map(name: str, task: str, clutter_episodes: int = 0):
    """A run's map: the name itself, or for procedural rooms (``random``, ``random:<preset>``)
    their distribution for ``task`` with the run's clutter curriculum."""
    if isinstance(name, str) and (name == "random" or name.startswith("random:")):
        from alongside.sim.procgen import room_params

        return room_params(name.partition(":")[2] or "random", task, density_episodes=clutter_episodes)
    return name


def nav_map(cfg: NavTrainConfig):
    """The training map of a navigation run (see ``room_map``)."""
    return room_map(cfg.map, "nav", cfg.clutter_episodes)


class LogProgress:
    """Progress for output that is not a terminal (a log file, CI): one plain line per
    ``every`` seconds and one at the end, where tqdm would redraw its bar on every update."""

    def __init__(self, total: int, initial: int = 0, every: float = 30.0, file: Any = None, label: str = "") -> None:
        self.total, self.n, self.every, self.label = int(total), int(initial), float(every), label
        self.file = file or sys.stderr
        self.start = self.last = time.perf_counter()
        self.postfix = ""

    def update(self, k: int = 1) -> None:
        self.n += int(k)
        now = time.perf_counter()
        if now - self.last >= self.every:
            self.last = now
            self._line(now)

    def set_postfix(self, **kw: Any) -> None:
        self.postfix = ", ".join(f"{k}={v}" for k, v in kw.items())

    def _line(self, now: float) -> None:
        pct = 100.0 * self.n / max(self.total, 1)
        print(f"{self.label + ': ' if self.label else ''}{self.n}/{self.total} episodes ({pct:.0f} %), {now - self.start:.0f} s"
              + (f", {self.postfix}" if self.postfix else ""), file=self.file, flush=True)

    def close(self) -> None:
        self._line(time.perf_counter())


def laser_net(cfg) -> dict[str, Any]:
    """The laser encoder fields of an agent config from a run config's ``net`` (cnn | sectors | no-laser)."""
    net = getattr(cfg, "net", "cnn")
    if net == "sectors":
        return {"laser_encoder": "sectors", "laser_features": cfg.laser_sectors}
    if net == "no-laser":
        return {"laser_encoder": "none"}
    out: dict[str, Any] = {"laser_cover": getattr(cfg, "laser_cover", "stride")}
    if hasattr(cfg, "laser_shared"):  # SAC only
        out["laser_shared"] = cfg.laser_shared
    return out


def init_actor_delay(cfg) -> int:
    """Updates before the actor of a run started from another run's networks (``init``) first
    steps: ``init_critic_updates``; 0 for a run from random weights."""
    return int(getattr(cfg, "init_critic_updates", 0)) if getattr(cfg, "init", None) else 0


def make_agent(cfg, obs_space, act_space, seed, layout: ObsLayout | None = None) -> SAC:
    sac_cfg = SACConfig(variant=cfg.algo.split("-")[1], lr=cfg.lr, gamma=cfg.gamma, tau=cfg.tau,
                        batch_size=cfg.batch_size, buffer_size=cfg.buffer_size, hidden=cfg.hidden, alpha=cfg.alpha,
                        actor_delay=init_actor_delay(cfg), **laser_net(cfg))
    return SAC(obs_space, act_space, sac_cfg, layout=layout, seed=seed)


# Validation starts are jittered around the map's start: the simulator is deterministic, so with
# a deterministic policy every episode to the same goal would otherwise be the same episode
# (Gazebo's never were). Uniform in ±0.2 m on x and y and ±10° on the heading.
START_JITTER = (0.2, float(np.deg2rad(10.0)))


def evaluate_nav(agent: SAC, map_name, params: NavParams, episodes: int, seed: int,
                 bounds: np.ndarray | None = None, trajectories: bool = False,
                 start_jitter: tuple[float, float] = START_JITTER,
                 sim_params: sim.SimParams | None = None) -> dict[str, Any]:
    """Deterministic-policy episodes, one per world, goals cycling over the map's candidates,
    starts jittered by ``start_jitter`` (m, rad) with each world's seeded generator.
    ``map_name`` may be a list of maps (a suite of rooms): one episode in each, to its first
    goal, from its start unjittered.

    Returns success rate, mean time to goal (s, successes only), collision rate, mean path
    length and, with ``trajectories``, each episode's (x, y) path and goal.
    """
    suite = isinstance(map_name, (list, tuple))
    if suite:
        episodes, start_jitter = len(map_name), (0.0, 0.0)
    task = NavigationTask(num_worlds=episodes, map=map_name, params=params, sim_params=sim_params)
    task.seed([seed + b for b in range(episodes)])
    task.reset(np.arange(episodes))
    goals = task.maps[0].goals
    dxy, dyaw = start_jitter
    for b in range(episodes):
        own = task.maps[b].goals
        task.goal[b] = own[b % len(own)] if not suite else own[0]
        if dxy or dyaw:
            task.place(b, task.state.robot.pose[b] + task.gens[b].uniform([-dxy, -dxy, -dyaw], [dxy, dxy, dyaw]))
        if bounds is not None:
            task.bounds[b] = bounds
    sim.scan(task.state, task.sim_params, task.scan)
    task.potential[:] = task._potential()
    active = np.ones(episodes, bool)
    result = {k: np.zeros(episodes) for k in ("success", "crash", "stall", "time", "path_length", "return")}
    paths = [[task.state.robot.pose[b, :2].copy()] for b in range(episodes)] if trajectories else None
    while active.any():
        actions = agent.act(task.observe(), deterministic=True)
        _, _, term, trunc, info = task.step(actions, active=active)
        if trajectories:
            for b in np.nonzero(active)[0]:
                paths[b].append(task.state.robot.pose[b, :2].copy())
        done = active & (term | trunc)
        if done.any():
            ep = info["episode"]
            for k in result:
                result[k][done] = ep[k][done]
            active &= ~done
    success = result["success"].astype(bool)
    out = {
        "episodes": episodes,
        "success": float(success.mean()),
        "collision": float(result["crash"].mean()),
        "stall": float(result["stall"].mean()),
        "time_to_goal_s": float(result["time"][success].mean()) if success.any() else float("nan"),
        "path_length_m": float(result["path_length"].mean()),
        "return": float(result["return"].mean()),
    }
    if suite:
        cats = np.array([str(m.name.rsplit("-", 1)[0]) for m in task.maps])
        out["per_category_success"] = {str(c): float(success[cats == c].mean()) for c in sorted(set(cats))}
        out["per_category_collision"] = {str(c): float(result["crash"][cats == c].mean()) for c in sorted(set(cats))}
    else:
        out["per_goal_success"] = {str(tuple(g)): float(success[i::len(goals)].mean()) for i, g in enumerate(goals)}
    if trajectories:
        out["trajectories"] = [{"goal": task.goal[b].tolist(), "success": bool(success[b]),
                                "xy": np.array(paths[b]).round(4).tolist()} for b in range(episodes)]
    return out


ATTEND_COLUMNS = ("episode", "world", "env_steps", "wall_s", "return", "steps", "time", "success", "collision",
                  "hit_person", "success_left", "success_right", "time_to_spot", "d_spot", "mean_abs_dv",
                  "mean_abs_dw", "smoothing_dv", "smoothing_dw")
EVAL_COLUMNS = ("episode", "env_steps", "wall_s", "success", "collision", "time_to_goal_s", "path_length_m",
                "return", "v_max", "w_max")


def attend_params(cfg: AttendTrainConfig, *, final: bool = False, episodes_run: int | None = None) -> AttendParams:
    """Env parameters of an attending run. ``final``: smoothing held at the weights the WSAS
    schedule had reached after ``episodes_run`` training episodes (None: the run's full
    ``episodes``, where WSAS equals fixed smoothing), so a run stopped early by its time limit
    is evaluated as it was trained."""
    smoothing = SmoothingParams(kind=cfg.smoothing, episodes=cfg.episodes)
    if final and cfg.smoothing == "wsas":
        w = smoothing_weights(smoothing, cfg.episodes if episodes_run is None else episodes_run)
        smoothing = SmoothingParams(kind="fixed", c_v=float(w[0]), c_w=float(w[1]))
    return AttendParams(side=cfg.side, max_steps=cfg.max_steps, smoothing=smoothing,
                        collision_penalty=cfg.collision_penalty, **cfg.env_options())


def trained_episodes(run: str | Path) -> int | None:
    """Training episodes behind a run's policy.pt (None for files written before this was kept)."""
    ck = load_checkpoint(Path(run) / "policy.pt")
    n = ck.get("episodes_run")
    return None if n is None else int(n)


def attend_vectors(cfg: AttendTrainConfig) -> int:
    """(x, y) values an attending run's observation holds after α: the waypoint, the person's velocity."""
    return int(cfg.obs_waypoint is not None) + int(cfg.obs_person_velocity)


def attend_layout(cfg: AttendTrainConfig) -> ObsLayout:
    extra = 5 + 2 * attend_vectors(cfg)  # person (x, y), previous (v, ω), α [, waypoint (x, y)] [, his velocity]
    return ObsLayout(extra=662 + extra) if cfg.net == "mlp" else ObsLayout(laser=662, extra=extra)


# Start grid of the attending evaluation (person frame: x ahead of him, y to his left; m, rad):
# 3 distances behind × 4 lateral offsets, facing the person's heading (thesis Fig. 4.5).
ATTEND_EVAL_STARTS = np.array([(-dx, dy, 0.0) for dx in (1.5, 2.5, 3.5) for dy in (-1.5, -0.5, 0.5, 1.5)])


def evaluate_attend(agent: SAC, params: AttendParams, starts: np.ndarray | None = ATTEND_EVAL_STARTS, seed: int = 0,
                    map_name="attend", trajectories: bool = False,
                    sim_params: sim.SimParams | None = None) -> dict[str, Any]:
    """Deterministic episodes from given starts (n, 3) in the person frame, or (``starts=None``)
    from each world's own start (the map's starts or start region; one world per room when
    ``map_name`` is a list of rooms, a suite). Given starts that break the start rule (a body or
    wall within the robot's radius + ``start_clearance``: inside a wall beside the person, say)
    are skipped and counted in ``skipped``.

    Returns success per side (within 0.3 m of the spot and |α| < 15° at the end), time to spot,
    smoothness, collisions, and ``side_time``: the share of the time the robot spent within 2 m
    of the person on the rewarded side (his left or right half-plane)."""
    n = len(map_name) if isinstance(map_name, (list, tuple)) else len(starts)
    task = AttendingTask(num_worlds=n, map=map_name, params=params, sim_params=sim_params)
    task.seed([seed + b for b in range(n)])
    task.reset(np.arange(n))
    person = task.person_pose.copy()
    keep = np.ones(n, bool)
    if starts is not None:
        starts = np.asarray(starts, np.float64)
        c, s_ = np.cos(person[:, 2]), np.sin(person[:, 2])
        task.place(np.arange(n), np.stack([person[:, 0] + c * starts[:, 0] - s_ * starts[:, 1],
                                           person[:, 1] + s_ * starts[:, 0] + c * starts[:, 1],
                                           person[:, 2] + starts[:, 2]], -1))
        keep = np.array([task.start_clear(b, task.state.robot.pose[b, :2]) for b in range(n)])
    sim.scan(task.state, task.sim_params, task.scan)
    active = keep.copy()
    keys = ("success", "success_left", "success_right", "collision", "time_to_spot", "mean_abs_dv", "mean_abs_dw",
            "return", "time")
    result = {k: np.zeros(n) for k in keys}
    side_t = np.zeros(n)
    sign = {"left": 1.0, "right": -1.0}.get(params.side, 0.0)
    paths = [[task.state.robot.pose[b].copy()] for b in range(n)] if trajectories else None
    t_prev = task.time.copy()
    while active.any():
        _, _, term, trunc, info = task.step(agent.act(task.observe(), deterministic=True), active=active)
        rp = task.robot_in_person_frame()
        on_side = (np.hypot(rp[:, 0], rp[:, 1]) < 2.0) & ((rp[:, 1] * sign > 0) if sign else True)
        side_t += (task.time - t_prev) * on_side
        t_prev = task.time.copy()
        if trajectories:
            for b in np.nonzero(active)[0]:
                paths[b].append(task.state.robot.pose[b].copy())
        done = active & (term | trunc)
        if done.any():
            for k in keys:
                result[k][done] = info["episode"][k][done]
            active &= ~done
    m = keep
    ok = m & ~np.isnan(result["time_to_spot"])
    out = {"starts": int(m.sum()), "skipped": int((~m).sum()), "success": float(result["success"][m].mean()),
           "success_left": float(result["success_left"][m].mean()), "success_right": float(result["success_right"][m].mean()),
           "collisions": int(result["collision"][m].sum()), "collision": float(result["collision"][m].mean()),
           "time_to_spot_s": float(result["time_to_spot"][ok].mean()) if ok.any() else float("nan"),
           "mean_abs_dv": float(result["mean_abs_dv"][m].mean()), "mean_abs_dw": float(result["mean_abs_dw"][m].mean()),
           "return": float(result["return"][m].mean()),
           "side_time": float((side_t[m] / np.maximum(result["time"][m], 1e-9)).mean())}
    if isinstance(map_name, (list, tuple)):
        cats = np.array([str(mp.name.rsplit("-", 1)[0]) for mp in task.maps])
        out["per_category"] = {str(c): {"success": float(result["success"][m & (cats == c)].mean()),
                                        "collision": float(result["collision"][m & (cats == c)].mean()),
                                        "side_time": float((side_t / np.maximum(result["time"], 1e-9))[m & (cats == c)].mean())}
                               for c in sorted(set(cats))}
    if trajectories:
        out["trajectories"] = [{"start": starts[b].tolist() if starts is not None else None, "room": task.maps[b].name,
                                "person": person[b].tolist(),
                                "success_left": bool(result["success_left"][b]),
                                "success_right": bool(result["success_right"][b]),
                                "pose": np.array(paths[b]).round(4).tolist()} for b in range(n) if m[b]]
    return out


@dataclass(frozen=True)
class TaskSpec:
    """What the training loop needs to know about a task."""

    kind: str  # "nav" | "attend": names the checkpoint kinds
    config_cls: type
    make_env: Callable[[Any], Any]  # cfg → batch-native vector env
    make_agent: Callable[[Any, Any, Any, int], SAC]  # cfg, obs space, act space, seed → agent
    evaluate: Callable[[SAC, Any, Any, int], dict[str, Any]]  # agent, cfg, env, seed → eval.csv row fields
    columns: tuple[str, ...]  # episodes.csv
    row: Callable[[Any, dict, int], dict[str, Any]]  # env, info["episode"], world → task columns
    stall_ends_run: Callable[[Any], bool]
    # cfg → (single obs space, single action space) without building the env (loading a policy);
    # None: from a one-world env
    spaces: Callable[[Any], tuple[Any, Any]] | None = None
    # cfg → the episode from which an evaluation round may make best.pt (the curricula are done)
    best_from: Callable[[Any], int] = lambda cfg: 0
    # cfg, agent → None: what a fresh run starts from (e.g. another run's weights); not called on
    # resume, nor when a finished run's policy is loaded
    init_agent: Callable[[Any, Any], None] | None = None


def eval_rooms(name: str, task: str, n: int):
    """An evaluation map: the name itself, or ``suite:generated`` / ``suite:select`` for ``n``
    rooms of the seeded validation suite (``alongside.sim.procgen.generated_suite``)."""
    if isinstance(name, str) and name.startswith("suite:"):
        from alongside.sim.procgen import generated_suite

        return generated_suite(task, n, name.partition(":")[2])
    return name


def _nav_eval(agent: SAC, cfg: NavTrainConfig, env, seed: int) -> dict[str, Any]:
    b_now = env.task.speed_bounds(env.task.episode_count)
    ev = evaluate_nav(agent, eval_rooms(cfg.eval_map, "nav", cfg.eval_episodes), nav_params(cfg, final_speed=True),
                      cfg.eval_episodes, seed=seed, bounds=b_now, sim_params=realism_sim_params(cfg.realism))
    return {**{k: ev[k] for k in ("success", "collision", "time_to_goal_s", "path_length_m", "return")},
            "v_max": b_now[1], "w_max": b_now[3]}


def _nav_row(env, ep: dict, b: int) -> dict[str, Any]:
    return {"v_max": env.task.bounds[b, 1], "w_max": env.task.bounds[b, 3],
            **{k: ep[k][b] for k in ("return", "steps", "time", "success", "crash", "stall", "time_to_goal",
                                     "path_length", "mean_abs_dv", "mean_abs_dw")}}


def _attend_eval(agent: SAC, cfg: AttendTrainConfig, env, seed: int) -> dict[str, Any]:
    rooms = eval_rooms(cfg.eval_map, "attend", cfg.eval_episodes)
    # a suite: one episode per room from its own start; a map: the grid of starts behind the person
    starts = None if isinstance(rooms, list) else ATTEND_EVAL_STARTS[np.arange(cfg.eval_episodes) % len(ATTEND_EVAL_STARTS)]
    ev = evaluate_attend(agent, attend_params(cfg, final=True, episodes_run=env.task.episode_count), starts,
                         seed=seed, map_name=rooms, sim_params=realism_sim_params(cfg.realism))
    return {"success": ev["success"], "collision": ev["collision"], "time_to_goal_s": ev["time_to_spot_s"],
            "path_length_m": float("nan"), "return": ev["return"], "v_max": 0.75, "w_max": 1.2}


def _attend_row(env, ep: dict, b: int) -> dict[str, Any]:
    return {k: ep[k][b] for k in ATTEND_COLUMNS[4:]}


def randomised_env(env, cfg):
    """``env`` with its realism models drawn anew for every set of episodes when the run's
    ``realism`` is ``random:<profile>`` (domain randomisation, docs/simulator.md)."""
    from alongside.sim.realism import is_randomised, realism_fields

    if is_randomised(cfg.realism):
        env.task.randomise_realism(realism_fields(cfg.realism), seed=cfg.seed)
    return env


NAV = TaskSpec(
    kind="nav", config_cls=NavTrainConfig,
    make_env=lambda cfg: randomised_env(NavigationVectorEnv(num_envs=cfg.num_envs, map=nav_map(cfg),
                                                            params=nav_params(cfg),
                                                            sim_params=realism_sim_params(cfg.realism)), cfg),
    make_agent=lambda cfg, obs, act, seed: make_agent(cfg, obs, act, seed),
    evaluate=_nav_eval, columns=EPISODE_COLUMNS, row=_nav_row, stall_ends_run=lambda cfg: cfg.stop_on_stall,
    best_from=lambda cfg: max(cfg.vis_episodes or cfg.episodes if cfg.to else 0, cfg.clutter_episodes),
)
ATTEND = TaskSpec(
    kind="attend", config_cls=AttendTrainConfig,
    make_env=lambda cfg: randomised_env(AttendingVectorEnv(num_envs=cfg.num_envs,
                                                           map=room_map(cfg.map, "attend", cfg.clutter_episodes),
                                                           params=attend_params(cfg),
                                                           sim_params=realism_sim_params(cfg.realism)), cfg),
    make_agent=lambda cfg, obs, act, seed: make_agent(cfg, obs, act, seed, attend_layout(cfg)),
    evaluate=_attend_eval, columns=ATTEND_COLUMNS, row=_attend_row, stall_ends_run=lambda cfg: False,
    best_from=lambda cfg: cfg.clutter_episodes, init_agent=lambda cfg, agent: init_from_run(agent, cfg.init, "attend", cfg.init_alpha),
)
# Every task by its kind (the checkpoint kinds "<kind>-train" / "<kind>-policy"); the following
# task registers itself from alongside.experiments.follow.
TASKS: dict[str, TaskSpec] = {"nav": NAV, "attend": ATTEND}


class _Csv:
    """Append-only CSV that can be cut back to a row count (resume)."""

    def __init__(self, path: Path, columns: tuple[str, ...], keep_rows: int | None) -> None:
        self.path, self.columns = path, columns
        if keep_rows is None or not path.exists():
            path.write_text(",".join(columns) + "\n")
        else:
            lines = path.read_text().splitlines(keepends=True)[: keep_rows + 1]
            path.write_text("".join(lines))
        self.rows = max(0, len(self.path.read_text().splitlines()) - 1)
        self.fh = open(path, "a", newline="")
        self.writer = csv.writer(self.fh)

    def write(self, row: dict[str, Any]) -> None:
        self.writer.writerow([_fmt(row[c]) for c in self.columns])
        self.rows += 1

    def flush(self) -> None:
        self.fh.flush()

    def close(self) -> None:
        self.fh.close()


def _fmt(x: Any) -> str:
    if isinstance(x, (bool, np.bool_)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return "" if math.isnan(x) else f"{x:.6g}"
    return str(x)


class TrainingInterrupted(Exception):
    """Training stopped by SIGINT (Ctrl-C) or SIGTERM after writing its checkpoint."""

    def __init__(self, signum: int, out: Path, episodes: int) -> None:
        self.signum = signum
        name = signal.Signals(signum).name
        super().__init__(f"{name}: stopped after {episodes} episodes; the checkpoint is written to "
                         f"{out / 'checkpoint.pt'}. Fix: run the same command again to resume.")


class _StopRequest:
    """SIGINT and SIGTERM, while training runs, ask the loop to stop at the next vector step (so
    the checkpoint it writes is consistent); a second signal stops at once."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.signal: int | None = None
        self._old: dict[int, Any] = {}

    def install(self) -> "_StopRequest":
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def uninstall(self) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}

    def _handle(self, signum, frame) -> None:
        if self.signal is not None:  # the second one: no more waiting
            self.uninstall()
            raise KeyboardInterrupt
        self.signal = signum


def use_threads(threads: int | None = 1) -> None:
    """Torch and numba threads of this process (None: all cores). One is fastest for these
    network sizes (docs/agents.md), and numba's pool must match torch's: with numba at two threads
    its idle workers spin through torch's calls and every forward pass gets several times slower."""
    n = threads or numba.config.NUMBA_NUM_THREADS
    torch.set_num_threads(n)
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))


def _random_actions(space, rng: np.random.Generator, n: int) -> np.ndarray:
    """n uniform random actions of a single-world space: Box(-1, 1, (A,)) or Discrete(k)."""
    if isinstance(space, gym.spaces.Discrete):
        return rng.integers(0, int(space.n), n).astype(np.int64)
    return rng.uniform(-1, 1, (n, *space.shape)).astype(np.float32)


def train_nav(cfg: NavTrainConfig, out: str | Path, **kw) -> dict[str, Any]:
    """Train (or resume) a navigation run in ``out``; returns the summary (see ``train``)."""
    return train(NAV, cfg, out, **kw)


def train_attend(cfg: AttendTrainConfig, out: str | Path, **kw) -> dict[str, Any]:
    """Train (or resume) an attending run in ``out``; returns the summary (see ``train``)."""
    return train(ATTEND, cfg, out, **kw)


def train(spec: TaskSpec, cfg, out: str | Path, *, progress: bool = True, tensorboard: bool = True,
          stop_after_episodes: int | None = None, probe: "Probe | None" = None) -> dict[str, Any]:
    """Train (or resume) a run of ``spec``'s task in ``out``; returns the summary.

    ``stop_after_episodes`` ends this call early (a checkpoint is written), as a kill would; the
    run resumes on the next call. ``probe`` looks at the policy every so often with the clock
    stopped and may end the run (:class:`Probe`).
    """
    return train_many(spec, [cfg], [out], progress=progress, tensorboard=tensorboard,
                      stop_after_episodes=stop_after_episodes, probes=[probe])[0]


@dataclass(frozen=True)
class Probe:
    """Every ``every_s`` seconds of a run's training time (its ``charged_s``), ``check(agent,
    counters)`` is called with the run's clock stopped, so neither its wall time nor its time limit
    counts the check; a true result ends the run there, as its last episode would (policy.pt and
    summary.json are written). The episodes in flight go on across checks, unlike a run resumed in
    slices. In ``train_many`` a check stops only its own run's clock. ``bench train`` checks a
    policy against its bar this way."""

    every_s: float
    check: Callable[[Any, dict], bool]


def stack_group(cfg) -> tuple:
    """Runs whose groups are equal train in lockstep as one stacked learner (``train_many``):
    one agent architecture and hyperparameters, and an update schedule that asks for the same
    number of updates at every vector step (the ``steps`` schedule with equal worlds, ratio,
    period and learning start)."""
    if cfg.schedule != "steps" or init_actor_delay(cfg):  # the stacked learner has no critic warm-up
        return ("alone", id(cfg))
    agent = {k: getattr(cfg, k) for k in ("algo", "lr", "gamma", "tau", "batch_size", "buffer_size", "hidden",
                                          "alpha", "net", "laser_sectors", "laser_cover", "laser_shared")
             if hasattr(cfg, k)}
    return (tuple(sorted(agent.items())), cfg.num_envs, cfg.utd, cfg.update_every, cfg.learning_starts)


def train_many(spec: TaskSpec, cfgs: list, outs: list, *, progress: bool = True, tensorboard: bool = True,
               stop_after_episodes: int | None = None, stack: bool = True,
               probes: list["Probe | None"] | None = None) -> list[dict[str, Any]]:
    """Train (or resume) several runs of ``spec``'s task in one process; returns their summaries.

    Every run keeps its own folder, envs, replay buffer, generators, logs and checkpoints, exactly
    as ``train`` alone would write them. Runs of one :func:`stack_group` (the seeds of a row, the
    rows of a table) step in lockstep and their SAC agents update as one stacked model
    (:class:`~alongside.agents.stack.SACStack`): one batched pass of every network for all of
    them. ``stack=False`` steps the runs in lockstep but updates each agent on its own (for
    comparison). ``probes``: one :class:`Probe` (or None) per run.

    A run's time limit counts its share of the process: the wall time divided by the number of
    runs training in it at the moment (``charged_s`` in its counters), so a run in a stack gets
    at least the compute it would get alone within its limit; ``wall_s`` stays the wall time."""
    if len(cfgs) != len(outs) or not cfgs:
        raise ValueError("train_many: give one out folder per config (and at least one run)")
    probes = probes or [None] * len(cfgs)
    if len(probes) != len(cfgs):
        raise ValueError("train_many: give one probe (or None) per config")
    if len({str(Path(o).resolve()) for o in outs}) != len(outs):
        raise ValueError(f"train_many: two runs share a folder ({[str(o) for o in outs]}). Fix: one --out per run.")
    threads = {c.threads for c in cfgs}
    if len(threads) > 1:
        raise ValueError(f"train_many: the runs ask for different thread counts {sorted(map(str, threads))}; one "
                         "process has one. Fix: give them the same 'threads'.")
    stop = _StopRequest().install()
    try:
        return _drive(spec, cfgs, [Path(o) for o in outs], stop, progress=progress, tensorboard=tensorboard,
                      stop_after_episodes=stop_after_episodes, stack=stack, probes=probes)
    finally:
        stop.uninstall()


class _Learner:
    """The agents of one stack group: a :class:`SACStack` over those that are still training, or
    each agent on its own (one run, a non-SAC agent, ``stack=False``)."""

    def __init__(self, runs: list[int], agents: dict[int, Any], stack: bool) -> None:
        self.agents, self.want_stack = agents, stack
        self.runs: list[int] = []
        self.stack = None
        self.set_runs(runs)

    def set_runs(self, runs: list[int]) -> None:
        from alongside.agents.stack import SACStack, stack_refusal

        self.sync()
        self.runs = list(runs)
        members = [self.agents[i] for i in self.runs]
        stackable = (self.want_stack and len(members) > 1 and all(isinstance(a, SAC) for a in members)
                     and stack_refusal(members) is None)
        self.stack = SACStack(members) if stackable else None

    def sync(self) -> None:
        if self.stack is not None:
            self.stack.sync()

    def act(self, obs: dict[int, np.ndarray]) -> dict[int, np.ndarray]:
        if self.stack is None:
            return {i: self.agents[i].act(o) for i, o in obs.items()}
        want = [k for k, i in enumerate(self.runs) if i in obs]
        some = next(iter(obs.values()))
        full = [obs.get(i, np.zeros_like(some)) for i in self.runs]
        acts = self.stack.act(full, runs=want)
        return {self.runs[k]: acts[k] for k in want}

    def update(self, requests: dict[int, tuple]) -> dict[int, tuple[int, dict]]:
        """requests: run → (updates asked, updates so far, buffer, batch size, stop check)."""
        if self.stack is None:
            out = {}
            for i, (k, u0, buffer, bs, check) in requests.items():
                done, losses = 0, {}
                while done < k:
                    losses = self.agents[i].update(buffer.sample(bs))
                    done += 1
                    if (u0 + done) % 64 == 0 and check():
                        break
                out[i] = (done, losses)
            return out
        asked = {r[0] for r in requests.values()}
        if len(asked) != 1 or set(requests) != set(self.runs):
            raise RuntimeError(f"stacked runs asked for different update counts {asked}: they left lockstep")
        k = asked.pop()
        u0 = next(iter(requests.values()))[1]
        done, losses = 0, [{}] * len(self.runs)
        while done < k:
            losses = self.stack.update([requests[i][2].sample(requests[i][3]) for i in self.runs])
            done += 1
            if (u0 + done) % 64 == 0 and any(requests[i][4]() for i in self.runs):
                break
        return {i: (done, losses[j]) for j, i in enumerate(self.runs)}


def _drive(spec: TaskSpec, cfgs: list, outs: list[Path], stop: "_StopRequest", *, progress: bool,
           tensorboard: bool, stop_after_episodes: int | None, stack: bool,
           probes: list) -> list[dict[str, Any]]:
    """Step every run's loop (``_run_loop``, a generator) in lockstep: each vector step a run asks
    for actions, then for updates; the runs of one group are served together."""
    use_threads(cfgs[0].threads)
    results: dict[int, dict[str, Any]] = {}
    agents: dict[int, Any] = {}
    loops: dict[int, Any] = {}
    requests: dict[int, tuple] = {}
    groups: dict[tuple, list[int]] = {}
    learners: dict[int, _Learner] = {}  # run → its group's learner
    position = 0
    for i, (cfg, out) in enumerate(zip(cfgs, outs)):
        loop = _run_loop(spec, cfg, out, stop, progress=progress, tensorboard=tensorboard,
                         stop_after_episodes=stop_after_episodes, position=position,
                         sync=lambda i=i: learners[i].sync(), share=lambda: max(1, len(loops)),
                         probe=probes[i])
        first = next(loop)
        if first[0] == "done":  # finished before: nothing to train
            results[i] = first[1]
            continue
        agents[i] = first[1]
        learners[i] = _Learner([i], agents, False)  # alone until the groups are formed
        try:
            requests[i] = next(loop)
        except StopIteration as end:  # nothing left to train (e.g. resumed at its last episode)
            results[i] = end.value
            continue
        loops[i] = loop
        position += 1
        groups.setdefault((stack_group(cfg), agents[i].updates if isinstance(agents[i], SAC) else 0), []).append(i)
    for runs in groups.values():
        learner = _Learner(runs, agents, stack)
        for i in runs:
            learners[i] = learner
    last_ckpt = time.perf_counter()
    interrupted: TrainingInterrupted | None = None

    def send(i: int, value: Any) -> None:
        """Hand run i its answer; a run that ends leaves its group's stack."""
        nonlocal interrupted
        try:
            requests[i] = loops[i].send(value)
            return
        except StopIteration as end:
            results[i] = end.value
        except TrainingInterrupted as exc:  # the others still write their checkpoints
            interrupted = interrupted or exc
            results[i] = {"interrupted": True}
        loops.pop(i)
        requests.pop(i, None)
        learners[i].set_runs([r for r in learners[i].runs if r != i])

    def active_learners() -> list[_Learner]:
        return list({id(lr): lr for i, lr in learners.items() if i in loops}.values())

    while loops:
        # 1) actions: every run is at its "act" request
        for learner in active_learners():
            want = {i: requests[i][1] for i in learner.runs if requests[i][1] is not None}
            acts = learner.act(want) if want else {}
            for i in list(learner.runs):
                send(i, acts.get(i))
        if not loops:
            break
        # 2) updates: every run still going is at its "update" request
        due = time.perf_counter() - last_ckpt >= min(cfgs[i].checkpoint_every for i in loops)
        if due:
            last_ckpt = time.perf_counter()
        for learner in active_learners():
            asked = {i: requests[i][1:] for i in learner.runs if requests[i][1] > 0}
            served = learner.update(asked) if asked else {}
            for i in list(learner.runs):
                send(i, (*served.get(i, (0, {})), due))
    if interrupted is not None:
        raise interrupted
    return [results[i] for i in range(len(cfgs))]


def _run_loop(spec: TaskSpec, cfg, out: Path, stop: "_StopRequest", *, progress: bool, tensorboard: bool,
              stop_after_episodes: int | None, position: int, sync: Callable[[], None],
              share: Callable[[], int] = lambda: 1, probe: "Probe | None" = None):
    """One run's training loop as a generator (driven by ``_drive``). Yields ("agent", agent)
    once, then per vector step ("act", obs or None) — sent back the actions (None: the run drew
    random ones itself) — and ("update", k, updates so far, buffer, batch size, stop check) —
    sent back (updates done, last losses, checkpoint due). Returns the summary; yields
    ("done", summary) first when the run had finished before. ``sync`` brings the agent's
    weights up to date (a stacked learner trains them elsewhere) before it is read; ``share``
    says how many runs share the process now (the time limit counts wall time / share);
    ``probe``: see :class:`Probe`."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: is a file. Fix: choose a folder for the run.")
    cfg_path, ckpt_path = out / "config.json", out / "checkpoint.pt"
    saved = config_from_json(cfg_path, spec.config_cls) if cfg_path.exists() else None
    summary_path = out / "summary.json"
    if saved is not None and saved != cfg:
        diff = {f.name: (getattr(saved, f.name), getattr(cfg, f.name)) for f in dataclasses.fields(cfg)
                if getattr(saved, f.name) != getattr(cfg, f.name)}
        if not _continues(saved, cfg, diff, summary_path, ckpt_path):
            raise ValueError(f"{cfg_path}: the run folder holds a run with other settings {diff} (saved, asked). "
                             "Fix: use a new --out, or the same settings to resume (a finished run continues when "
                             "only --episodes or --time-limit is raised).")
    if saved == cfg and summary_path.exists():
        done = json.loads(summary_path.read_text())
        print(f"{out}: this run finished before ({done.get('episodes_run')} episodes); nothing to do. To train it "
              "longer, give a higher --episodes or --time-limit.", file=sys.stderr)
        yield ("done", done)
        return done
    seeds = np.random.SeedSequence(cfg.seed).spawn(4)
    env = spec.make_env(cfg)  # before anything is written: a bad map or sub-policy fails here
    out.mkdir(parents=True, exist_ok=True)
    if saved != cfg:
        atomic_write_json(cfg_path, dataclasses.asdict(cfg))
    if not (out / "meta.json").exists():
        atomic_write_text(out / "meta.json", json.dumps({"seed": cfg.seed, "git": git_revision(),
                                                         "started": time.strftime("%Y-%m-%dT%H:%M:%S")}, indent=2))
    summary_path.unlink(missing_ok=True)  # a continued run is not finished any more
    agent = spec.make_agent(cfg, env.single_observation_space, env.single_action_space,
                            int(seeds[0].generate_state(1)[0]))
    buffer = ReplayBuffer(env.single_observation_space, env.single_action_space, cfg.buffer_size,
                          rng=np.random.Generator(np.random.PCG64(seeds[1])))
    nstep = NStepWriter(buffer, cfg.n_step, cfg.gamma, cfg.num_envs)  # n = 1: straight into the buffer
    explore = np.random.Generator(np.random.PCG64(seeds[2]))
    counters = {"episodes": 0, "env_steps": 0, "updates": 0, "wall_s": 0.0, "charged_s": 0.0, "evals": 0,
                "stalled": False, "best_score": -math.inf}
    recent: deque = deque(maxlen=100)
    ep_rows = eval_rows = None
    if not ckpt_path.exists() and spec.init_agent is not None:
        spec.init_agent(cfg, agent)
    if ckpt_path.exists():
        ck = load_checkpoint(ckpt_path, kind=f"{spec.kind}-train")
        _load_agent(agent, ck, ckpt_path)
        buffer.load_state_dict(torch_to_np(ck["buffer"]))
        if "nstep" in ck:  # the transitions waiting for their n steps, stored as cut: their episodes restart
            nstep.load_state_dict(torch_to_np(ck["nstep"]))
            nstep.flush()
        explore.bit_generator.state = ck["explore_rng"]
        counters.update({"charged_s": ck["counters"]["wall_s"], **ck["counters"]})  # older files: wall time
        recent.extend(ck["recent"])
        env.task.load_curriculum_state(ck["curriculum"])
        env.task.episode_count -= cfg.num_envs  # the episodes in flight at the checkpoint restart now
        for b, st in enumerate(ck["world_rngs"]):
            env.task.gens[b].bit_generator.state = st
        env.task.state.rng[:] = torch_to_np(ck["kernel_rng"])
        ep_rows, eval_rows = ck["csv_rows"], ck["eval_rows"]
        obs, _ = env.reset()
    else:
        obs, _ = env.reset(seed=int(seeds[3].generate_state(1)[0] % 2**31))
    episodes_csv = _Csv(out / "episodes.csv", spec.columns, ep_rows)
    eval_csv = _Csv(out / "eval.csv", EVAL_COLUMNS, eval_rows)
    writer = None
    if tensorboard:
        from torch.utils.tensorboard import SummaryWriter

        writer = SummaryWriter(str(out / "tb"), purge_step=counters["episodes"])

    def checkpoint() -> None:
        sync()
        episodes_csv.flush()
        eval_csv.flush()
        save_checkpoint(ckpt_path, {
            "kind": f"{spec.kind}-train", "config": json.dumps(dataclasses.asdict(cfg)),
            "agent": agent.state_dict(), "buffer": np_to_torch(buffer.state_dict()),
            "nstep": np_to_torch(nstep.state_dict()),
            "explore_rng": explore.bit_generator.state, "counters": dict(counters), "recent": list(recent),
            "curriculum": env.task.curriculum_state(),
            "world_rngs": [g.bit_generator.state for g in env.task.gens],
            "kernel_rng": np_to_torch(env.task.state.rng.copy()),
            "csv_rows": episodes_csv.rows, "eval_rows": eval_csv.rows,
        })

    def close() -> None:
        for f in (episodes_csv, eval_csv, bar, writer):
            if f is not None:
                f.close()

    bar = None
    if progress and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=cfg.episodes, initial=counters["episodes"], unit="ep", dynamic_ncols=True,
                   position=position, desc=out.name if position else None)
    elif progress:  # a log file, not a terminal: a plain line now and then, not a redrawn bar
        bar = LogProgress(cfg.episodes, counters["episodes"], label=out.name if position else "")
    start_wall = time.perf_counter() - counters["wall_s"]
    pending_updates = 0.0
    next_eval = (counters["evals"] + 1) * cfg.eval_every if cfg.eval_every else None
    stop_at = None if stop_after_episodes is None else counters["episodes"] + stop_after_episodes
    losses: dict[str, float] = {}
    yield ("agent", agent)

    clock = [time.perf_counter()]
    next_probe = None if probe is None else counters["charged_s"] + probe.every_s

    def out_of_time() -> bool:
        now = time.perf_counter()
        counters["charged_s"] += (now - clock[0]) / share()
        clock[0] = now
        return cfg.time_limit is not None and counters["charged_s"] >= cfg.time_limit

    def stop_check() -> bool:
        return out_of_time() or stop.signal is not None

    while counters["episodes"] < cfg.episodes and not counters["stalled"]:
        if stop.signal is not None:  # Ctrl-C or SIGTERM: keep everything, say how to resume
            counters["wall_s"] = time.perf_counter() - start_wall
            checkpoint()
            close()
            raise TrainingInterrupted(stop.signal, out, counters["episodes"])
        learning = len(buffer) >= cfg.learning_starts
        # a run started from another's networks collects with that policy from the first step
        actions = yield ("act", obs if learning or getattr(cfg, "init", None) else None)
        if actions is None:
            actions = _random_actions(env.single_action_space, explore, cfg.num_envs)
        elif getattr(cfg, "init_noise", 0.0) and counters["updates"] < init_actor_delay(cfg):
            # while only the critics learn: actions round the loaded policy's, so that they learn how
            # the value changes with the action there (the actor then follows that slope)
            actions = np.clip(actions + explore.normal(0.0, cfg.init_noise, np.shape(actions)), -1.0, 1.0)
        next_obs, reward, term, trunc, info = env.step(actions)
        done = term | trunc
        real_next = np.where(done[:, None], info["final_obs"], next_obs) if done.any() else next_obs
        nstep.add(obs, actions, reward, real_next, term, trunc)
        obs = next_obs
        counters["env_steps"] += cfg.num_envs
        ended_steps = 0
        if done.any():
            ep = info["episode"]
            for b in np.nonzero(done)[0]:
                counters["episodes"] += 1
                ended_steps += int(ep["steps"][b])
                episodes_csv.write({"episode": counters["episodes"], "world": b, "env_steps": counters["env_steps"],
                                    "wall_s": time.perf_counter() - start_wall, **spec.row(env, ep, b)})
                recent.append((bool(ep["success"][b]), float(ep["time_to_goal"][b])))
                if ep["stall"][b] and spec.stall_ends_run(cfg):
                    counters["stalled"] = True
            rate = float(np.mean([s for s, _ in recent]))
            ttg = [t for s, t in recent if s]
            if bar is not None:
                bar.update(int(done.sum()))
                bar.set_postfix(success=f"{rate:.2f}", ttg=f"{np.mean(ttg):.1f}s" if ttg else "-")
            if writer is not None:
                writer.add_scalar("train/success_rate_100", rate, counters["episodes"])
                writer.add_scalar("train/return", float(ep["return"][done].mean()), counters["episodes"])
                if ttg:
                    writer.add_scalar("train/time_to_goal_100", float(np.mean(ttg)), counters["episodes"])
        # Updates (SPEC §5): the thesis' schedule, or every k vector steps at a chosen ratio.
        asked = 0
        if len(buffer) >= max(cfg.learning_starts, cfg.batch_size):
            if cfg.schedule == "episode":
                pending_updates += ended_steps
            elif counters["env_steps"] // cfg.num_envs % cfg.update_every == 0:
                pending_updates += cfg.utd * cfg.num_envs * cfg.update_every
            asked = int(pending_updates)
        # the time limit (and a stop request) hold inside a long round of updates too
        n_done, new_losses, ckpt_due = yield ("update", asked, counters["updates"], buffer, cfg.batch_size, stop_check)
        if asked:
            counters["updates"] += n_done
            pending_updates = pending_updates - n_done if n_done == asked else 0.0
            losses = new_losses or losses
            if writer is not None and losses and counters["updates"] % 1000 < 8:
                for k, v in losses.items():
                    writer.add_scalar(f"loss/{k}", v, counters["updates"])
        if next_eval is not None and counters["episodes"] >= next_eval:
            sync()
            counters["evals"] += 1
            next_eval = (counters["evals"] + 1) * cfg.eval_every
            ev = spec.evaluate(agent, cfg, env, 10_000 + counters["evals"])
            eval_csv.write({"episode": counters["episodes"], "env_steps": counters["env_steps"],
                            "wall_s": time.perf_counter() - start_wall, **ev})
            if writer is not None:
                writer.add_scalar("eval/success", ev["success"], counters["episodes"])
            # keep the best policy so far (SB3's EvalCallback keeps best_model): judged on the
            # periodic rounds' selection episodes, never on the set a report quotes; only once the
            # curricula that change the task (VIS, clutter) are complete
            score = ev["success"] - ev["collision"]
            if counters["episodes"] >= spec.best_from(cfg) and score > counters["best_score"]:
                counters["best_score"] = score
                save_checkpoint(out / "best.pt", {"kind": f"{spec.kind}-policy", "config": json.dumps(dataclasses.asdict(cfg)),
                                                  "agent": agent.state_dict(), "episodes_run": counters["episodes"],
                                                  "eval": {k: float(v) for k, v in ev.items() if isinstance(v, (int, float))}})
        counters["wall_s"] = time.perf_counter() - start_wall
        if out_of_time():
            break
        if next_probe is not None and counters["charged_s"] >= next_probe:
            sync()
            paused = time.perf_counter()
            passed = probe.check(agent, dict(counters))
            paused = time.perf_counter() - paused
            start_wall += paused  # the check is not training time
            clock[0] += paused
            next_probe += probe.every_s
            if passed:
                break
        if ckpt_due:
            checkpoint()
        if stop_at is not None and counters["episodes"] >= stop_at:
            checkpoint()
            close()
            return {"interrupted": True, **counters}
    checkpoint()  # kept: a finished run can be continued with a higher --episodes or --time-limit
    close()
    save_checkpoint(out / "policy.pt", {"kind": f"{spec.kind}-policy", "config": json.dumps(dataclasses.asdict(cfg)),
                                        "agent": agent.state_dict(), "episodes_run": counters["episodes"]})
    rate = float(np.mean([s for s, _ in recent])) if recent else 0.0
    ttg = [t for s, t in recent if s]
    summary = {"episodes_run": counters["episodes"], "env_steps": counters["env_steps"], "updates": counters["updates"],
               "wall_s": counters["wall_s"], "stalled": bool(counters["stalled"]),
               "train_success_last100": rate, "train_time_to_goal_last100_s": float(np.mean(ttg)) if ttg else None,
               "git": git_revision(), "seed": cfg.seed}
    atomic_write_json(out / "summary.json", summary)
    return summary


def _continues(saved, cfg, diff: dict, summary_path: Path, ckpt_path: Path) -> bool:
    """A finished run asked for more episodes or a longer time limit, nothing else changed."""
    if not (summary_path.exists() and ckpt_path.exists()) or not set(diff) <= {"episodes", "time_limit"}:
        return False
    if "episodes" in diff and cfg.episodes < saved.episodes:
        return False
    if "time_limit" in diff and cfg.time_limit is not None and (saved.time_limit is None
                                                                 or cfg.time_limit < saved.time_limit):
        return False
    return True


def init_from_run(agent: SAC, run: str | None, kind: str, alpha: float | None = None) -> None:
    """A fresh run's start from another run of ``kind`` (``--init``): its networks, targets and
    entropy temperature (from its best.pt where it kept one, else policy.pt); the optimizers, the
    generators and the update count start anew. ``run`` None: nothing (random weights)."""
    if run is None:
        return
    folder = Path(run)
    src = folder / "best.pt" if (folder / "best.pt").exists() else folder / "policy.pt"
    if not src.exists():
        raise ValueError(f"--init {folder}: no policy.pt (or best.pt) there. Fix: name a finished "
                         f"`alongside train {kind}` run.")
    ck = load_checkpoint(src)
    if ck.get("kind") != f"{kind}-policy":
        raise ValueError(f"--init {src}: a {ck.get('kind')!r} file, not a {kind} policy. Fix: name a finished "
                         f"`alongside train {kind}` run.")
    sd = ck["agent"]
    if sd.get("acting_only"):
        raise ValueError(f"--init {src}: holds the actor only (a shipped policy), no critics to start from. "
                         "Fix: name a run folder that training wrote.")
    try:  # this agent's own optimizers (fresh Adam moments), generators and update count
        agent.load_state_dict({**agent.state_dict(), "config": sd["config"], "layout": sd["layout"],
                               "nets": sd["nets"], "log_alpha": sd["log_alpha"]})
    except (RuntimeError, KeyError, ValueError) as exc:
        raise ValueError(f"--init {src}: its networks do not fit this run's ({str(exc).splitlines()[0][:200]}). "
                         "Fix: use the same --net, --laser-sectors, --hidden and --algo as that run.") from None
    if alpha is not None:  # start from this temperature instead of the loaded one
        with torch.no_grad():
            agent.log_alpha.fill_(math.log(alpha))


def _load_agent(agent: SAC, ck: dict, path: Path) -> None:
    try:
        agent.load_state_dict(ck["agent"])
    except (RuntimeError, KeyError, ValueError) as exc:
        raise ValueError(f"{path}: field 'agent' does not fit this run's networks ({str(exc)[:200]}). "
                         "Fix: the file comes from another config or release; retrain, or load it with its own config.") from exc


def checkpoint_config(ck: dict, cls: type, path: Path) -> Any:
    """The training config a checkpoint or policy file ``path`` was written with."""
    try:
        from alongside.experiments.config import with_legacy

        return cls(**with_legacy(json.loads(ck["config"]), cls))
    except (TypeError, KeyError) as exc:
        raise ValueError(f"{path}: field 'config' does not fit this release ({exc}). Fix: retrain the run.") from exc


def task_spec(kind: str) -> TaskSpec:
    """The TaskSpec of a kind ("nav", "attend", "follow")."""
    if kind == "follow" and kind not in TASKS:
        import alongside.experiments.follow  # noqa: F401 - registers the following task
    if kind not in TASKS:
        raise ValueError(f"policy kind {kind!r} is unknown. Fix: use one of {sorted(TASKS) + ['follow']}.")
    return TASKS[kind]


POLICY_FILES = {"final": "policy.pt", "best": "best.pt"}


def policy_file(run: str | Path, which: str = "final") -> Path:
    """A run's policy file: ``final`` (policy.pt, what training ended with), ``best`` (best.pt,
    the best periodic evaluation round) or ``auto`` (best.pt where the run kept one, else policy.pt)."""
    if which == "auto":
        which = "best" if (Path(run) / "best.pt").exists() else "final"
    if which not in POLICY_FILES:
        raise ValueError(f"policy {which!r}: unknown. Fix: use final, best or auto.")
    return Path(run) / POLICY_FILES[which]


def load_policy(run: str | Path, kind: str = "nav", which: str = "final") -> tuple[Any, Any]:
    """The agent of a run folder and its config; ``kind``: "nav" | "attend" | "follow";
    ``which``: see :func:`policy_file`. A run made by ``alongside mirror`` gives a
    :class:`MirroredPolicy` (it has ``act`` only); a following meta-agent run a DoubleDQN."""
    spec = task_spec(kind)
    path = policy_file(run, which)
    ck = load_checkpoint(path, kind=f"{kind}-policy")
    cfg = checkpoint_config(ck, spec.config_cls, path)
    if spec.spaces is not None:
        obs_space, act_space = spec.spaces(cfg)
    else:
        env = spec.make_env(dataclasses.replace(cfg, num_envs=1))
        obs_space, act_space = env.single_observation_space, env.single_action_space
    agent = spec.make_agent(cfg, obs_space, act_space, 0)
    _load_agent(agent, ck, path)
    mirror = ck.get("mirror")
    if mirror:  # a run made by `alongside mirror`: the source's agent acting in the mirror image
        try:
            return MirroredPolicy(agent, list(mirror["variants"]), attend_vectors(cfg)), cfg
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{path}: field 'mirror' is malformed ({exc}). Fix: remake the run with "
                             "`alongside mirror SOURCE --out RUN`.") from exc
    return agent, cfg


def policy_kind(run: str | Path) -> str:
    """"nav", "attend" or "follow", read from the run's policy file."""
    ck = load_checkpoint(Path(run) / "policy.pt")
    return str(ck.get("kind", "")).removesuffix("-policy")
