"""The navigation task (thesis ch. 3): its config and presets, env parameters, evaluation and
episode rows."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from alongside import sim
from alongside.agents import SAC
from alongside.envs.navigation import SPEEDS, NavigationTask, NavigationVectorEnv, NavParams
from alongside.sim import STEP_MODES
from alongside.sim.procgen import eval_rooms
from alongside.sim.robots import load_robot
from alongside.training.agents import make_agent
from alongside.training.config import LearnerConfig, check_common, field
from alongside.training.loop import train
from alongside.training.spec import TaskSpec, randomised_env, register_task
from alongside.tasks.robot import robot_map, robot_sim_params

__all__ = ["NavTrainConfig", "PRESETS", "EPISODE_COLUMNS", "nav_params", "nav_map", "evaluate_nav", "NAV", "train_nav",
           "START_JITTER"]



@dataclass(frozen=True)
class NavTrainConfig(LearnerConfig):
    """Training SAC on the navigation task (thesis ch. 3)."""

    map: str = field("nav-train", "training map (name or YAML path)")
    eval_map: str = field("nav-val", "map of the periodic evaluation episodes")
    speed: str = field("A", "speed setting A–D (start of VIS when --to is set)")
    to: str | None = field(None, "VIS target speed A–D; none: fixed speed")
    vis_episodes: int | None = field(None, "episodes over which VIS grows the bounds; none: --episodes")
    step: str = field("stc", "step procedure: stc | odometry | fixed")
    reward: str = field("progress", "navigation reward: progress | literal (Eq. 3.9 as printed) | geodesic (progress "
                                    "along the shortest path round the obstacles)")
    max_steps: int = field(500, "steps per episode (N)")
    episodes: int = field(10_000, "training episodes")
    eval_every: int = field(500, "episodes between evaluation rounds (0: never)")
    eval_episodes: int = field(30, "deterministic episodes per evaluation round")
    stop_on_stall: bool = field(True, "end the run when an action stalls (openai_ros' failure), as the thesis did")
    obs_sectors: int | None = field(None, "laser sectors in the observation; none: the thesis' 10 (Eq. 3.3)")
    obs_stat: str = field("mean", "each sector's value: mean (Eq. 3.3) | min (its nearest range)")
    obs_clip: float | None = field(None, "m, the observation's laser clip; none: the thesis' 2 m (Eq. 3.2)")
    obs_waypoint: float | None = field(None, "m: add to the observation where the shortest path round the obstacles "
                                             "leads after this much path (a grid planner on the map; docs/navigation.md); "
                                             "none: the thesis' observation")
    clutter_episodes: int = field(0, "map random: episodes over which the rooms' clutter grows to full (0: full from the start)")
    k_crash: float = field(100.0, "penalty of a collision (Table 3.1: 100)")

    def __post_init__(self) -> None:
        for name in ("speed", "to"):
            v = getattr(self, name)
            if v is not None and v not in SPEEDS:
                raise ValueError(f"config field '{name}'={v!r}: unknown speed. Fix: use one of {sorted(SPEEDS)}.")
        if self.step not in STEP_MODES:
            raise ValueError(f"config field 'step'={self.step!r}: unknown. Fix: use one of {sorted(STEP_MODES)}.")
        if self.reward not in ("progress", "literal", "geodesic"):
            raise ValueError(f"config field 'reward'={self.reward!r}: unknown. Fix: use progress, literal or geodesic.")
        if self.obs_stat not in ("mean", "min"):
            raise ValueError(f"config field 'obs_stat'={self.obs_stat!r}: unknown. Fix: use mean or min.")
        if self.clutter_episodes < 0:
            raise ValueError(f"config field 'clutter_episodes'={self.clutter_episodes}: must be ≥ 0.")
        if not self.k_crash >= 0:
            raise ValueError(f"config field 'k_crash'={self.k_crash}: must be ≥ 0. Fix: use 100 (Table 3.1).")
        check_common(self)


PRESETS: dict[str, NavTrainConfig] = {
    # The thesis' proposed setting: stc + VIS A→D over 10,000 episodes, the thesis' SAC (v1).
    "nav-thesis": NavTrainConfig(speed="A", to="D", episodes=10_000, algo="sac-v1"),
    # Fits in minutes on a laptop: VIS over the first 1,500 episodes, 2,000 in all (SAC v1).
    "nav-quick": NavTrainConfig(speed="A", to="D", episodes=2_000, vis_episodes=1_500, utd=0.5, algo="sac-v1"),
    # Rooms it has never seen (docs/navigation.md): a new procedural room per episode from every
    # kind (open, cluttered, doorways, narrow, slalom), clutter and speed growing over the first
    # half; 20 sectors of the nearest range to 3 m; progress measured along the shortest path, a
    # collision costing 300; batches of 512 at a quarter of the update rate (as many samples, a
    # quarter of the dispatches); the best round on the selection suite kept as best.pt.
    "nav-robust": NavTrainConfig(map="random:mixed", speed="A", to="D", episodes=3_000, vis_episodes=1_500,
                                 clutter_episodes=1_500, obs_sectors=20, obs_stat="min", obs_clip=3.0,
                                 reward="geodesic", k_crash=300.0, batch_size=512, utd=0.125,
                                 eval_map="suite:select", eval_every=250, eval_episodes=100),
    # nav-robust with a global planner's carrot (docs/navigation.md): the observation also holds
    # where the planned path round the obstacles (a grid planner on the room's map) leads 1.5 m
    # on. A user's robot needs the room's map for it; following does not compute it yet.
    "nav-planner": NavTrainConfig(map="random:mixed", speed="A", to="D", episodes=3_000, vis_episodes=1_500,
                                  clutter_episodes=1_500, obs_sectors=20, obs_stat="min", obs_clip=3.0,
                                  obs_waypoint=1.5, reward="geodesic", k_crash=300.0, batch_size=512, utd=0.125,
                                  eval_map="suite:select", eval_every=250, eval_episodes=100),
}


# nav-planner in ≤ 20 min on a 2-core CPU without bf16 (docs/navigation.md): learning rate 1e-3,
# 2,000 episodes with VIS and the clutter curriculum over the first 1,000, and both cores for the
# learner (train it alone on the machine)
PRESETS["nav-planner-fast"] = dataclasses.replace(PRESETS["nav-planner"], episodes=2_000, vis_episodes=1_000,
                                                  clutter_episodes=1_000, lr=1e-3, threads=2)


EPISODE_COLUMNS = ("episode", "world", "env_steps", "wall_s", "return", "steps", "time", "success", "crash",
                   "stall", "time_to_goal", "path_length", "mean_abs_dv", "mean_abs_dw", "v_max", "w_max")


def nav_params(cfg: NavTrainConfig, *, final_speed: bool = False) -> NavParams:
    """Env parameters of a run, for its robot (``NavParams.for_robot``: the speed settings scaled
    to the profile's limits); ``final_speed`` gives the speed the curriculum ends at, fixed."""
    robot = load_robot(cfg.robot)
    common = dict(step=cfg.step, reward=cfg.reward, max_steps=cfg.max_steps, obs_sectors=cfg.obs_sectors,
                  obs_stat=cfg.obs_stat, obs_l_max=cfg.obs_clip, k_crash=cfg.k_crash,
                  obs_waypoint=cfg.obs_waypoint)
    if final_speed:
        return NavParams.for_robot(robot, speed=cfg.to or cfg.speed, **common)
    return NavParams.for_robot(robot, speed=cfg.speed, speed_to=cfg.to, vis_episodes=cfg.vis_episodes or cfg.episodes,
                               **common)


def nav_map(cfg: NavTrainConfig):
    """The training map of a navigation run (see ``room_map``; procedural rooms for its robot)."""
    return robot_map(cfg.map, "nav", cfg.robot, cfg.clutter_episodes)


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


def _nav_eval(agent: SAC, cfg: NavTrainConfig, env, seed: int) -> dict[str, Any]:
    b_now = env.task.speed_bounds(env.task.episode_count)
    ev = evaluate_nav(agent, eval_rooms(cfg.eval_map, "nav", cfg.eval_episodes), nav_params(cfg, final_speed=True),
                      cfg.eval_episodes, seed=seed, bounds=b_now, sim_params=robot_sim_params(cfg.robot, cfg.realism))
    return {**{k: ev[k] for k in ("success", "collision", "time_to_goal_s", "path_length_m", "return")},
            "v_max": b_now[1], "w_max": b_now[3]}


def _nav_row(env, ep: dict, b: int) -> dict[str, Any]:
    return {"v_max": env.task.bounds[b, 1], "w_max": env.task.bounds[b, 3],
            **{k: ep[k][b] for k in ("return", "steps", "time", "success", "crash", "stall", "time_to_goal",
                                     "path_length", "mean_abs_dv", "mean_abs_dw")}}


NAV = register_task(TaskSpec(
    kind="nav", config_cls=NavTrainConfig,
    make_env=lambda cfg: randomised_env(NavigationVectorEnv(num_envs=cfg.num_envs, map=nav_map(cfg),
                                                            params=nav_params(cfg),
                                                            sim_params=robot_sim_params(cfg.robot, cfg.realism)), cfg),
    make_agent=lambda cfg, obs, act, seed: make_agent(cfg, obs, act, seed),
    evaluate=_nav_eval, columns=EPISODE_COLUMNS, row=_nav_row, stall_ends_run=lambda cfg: cfg.stop_on_stall,
    best_from=lambda cfg: max(cfg.vis_episodes or cfg.episodes if cfg.to else 0, cfg.clutter_episodes),
))


def train_nav(cfg: NavTrainConfig, out: str | Path, **kw) -> dict[str, Any]:
    """Train (or resume) a navigation run in ``out``; returns the summary (see ``train``)."""
    return train(NAV, cfg, out, **kw)
