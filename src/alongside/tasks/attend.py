"""The attending task (thesis ch. 4): its config and presets, env parameters, evaluation and
episode rows."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from alongside import sim
from alongside.agents import SAC, ObsLayout
from alongside.envs.attending import AttendingTask, AttendingVectorEnv, AttendParams
from alongside.envs.mirror import MirroredPolicy
from alongside.envs.smoothing import SmoothingParams, smoothing_weights
from alongside.sim.robots import load_robot
from alongside.training.agents import init_from_run, make_agent
from alongside.training.config import LearnerConfig, check_common, check_laser_cover, field
from alongside.training.loop import train
from alongside.training.spec import TaskSpec, randomised_env, register_task
from alongside.tasks.robot import robot_eval_rooms, robot_map, robot_sim_params

__all__ = ["AttendTrainConfig", "ATTEND_PRESETS", "ATTEND_COLUMNS", "attend_params", "attend_vectors", "attend_layout",
           "ATTEND_EVAL_STARTS", "VAL_STARTS", "VAL_SEED", "evaluate_attend", "ATTEND", "train_attend"]



@dataclass(frozen=True)
class AttendTrainConfig(LearnerConfig):
    """Training the laser-CNN SAC on the attending task (thesis ch. 4)."""

    map: str = field("attend", "attending map (name or YAML path)")
    side: str = field("left", "rewarded side: left | right | both (the thesis' symmetric reward)")
    smoothing: str = field("wsas", "action smoothing (Eq. 4.1): wsas | none | fixed")
    max_steps: int = field(1000, "steps per episode (thesis: 1,000)")
    episodes: int = field(5_000, "training episodes (thesis: 5,000); WSAS schedules over them")
    net: str = field("cnn", "laser encoder: cnn (1D CNN over the 662 beams, Fig. 4.3) | sectors (nearest range "
                            "per sector, then the MLP) | mlp (no encoder)")
    laser_sectors: int = field(30, "net sectors: how many sectors")
    laser_cover: str = field("all", "net cnn: the beams the CNN reads: all (padded with free space, mirror-"
                                    "symmetric) | stride (the last 6 of 662 unread, as runs made before this field; "
                                    "other nets record stride)")
    laser_shared: bool = field(False, "net cnn: one CNN for the actor and the critics, trained by the critics' "
                                      "losses, the actor reading its features detached (SAC-AE / DrQ; docs/agents.md)")
    clutter_episodes: int = field(0, "map random: episodes over which the rooms' clutter grows to full (0: full from the start)")
    collision_penalty: float = field(-500.0, "reward of a collision or of hitting the person (SPEC default -500; "
                                             "attend-quick: -100, docs/attending.md)")
    obstacle_cost: float = field(0.0, "per-step cost of coming near a body: 0 at --obstacle-margin m of the nearest "
                                      "range, this at eps_obs (0: the thesis' reward; docs/attending.md)")
    obstacle_margin: float = field(0.7, "m, nearest range below which --obstacle-cost starts to charge")
    k_progress: float = field(0.0, "reward per metre of progress toward the spot along the shortest path round the "
                                   "bodies (0: the thesis' reward; docs/attending.md)")
    mask_person: bool = field(False, "the observation's laser without the target person's returns (his pose is in "
                                     "the observation already); collisions still read the real scan")
    obs_waypoint: float | None = field(None, "m: the observation also holds where a grid planner's path to the spot "
                                             "(round the bodies, the person included) leads after this much path (none: "
                                             "the thesis' 667 values; docs/attending.md)")
    obs_person_velocity: bool = field(False, "the observation also holds the person's velocity in the robot frame "
                                             "(his displacement over the last step; docs/attending.md)")
    spot_bonus: float = field(0.0, "reward of each step at the rewarded spot on top of the thesis' reward (0: none; "
                                   "docs/attending.md)")
    reward_radius: float | None = field(None, "m: the thesis' per-step reward paid only within this distance of the "
                                              "spot (none: everywhere; docs/attending.md)")
    shield: float | None = field(None, "s: the safety shield checks each command's roll-out over this horizon "
                                       "(the scan, a memory of past scans, what lay behind at the start, the person "
                                       "on his way) and replaces an unsafe one (none: none, the thesis; "
                                       "docs/attending.md)")
    v_min: float = field(-0.75, "m/s, the linear velocity of action −1 (the thesis: −0.75; the robot's laser does "
                                "not see behind it)")
    init: str | None = field(None, "attending run folder whose networks (its best.pt where it kept one) a fresh run "
                                   "starts from (same --net, --hidden, --algo), collecting with that policy from "
                                   "the first step; none: random weights")
    init_alpha: float | None = field(None, "with --init: the entropy temperature α to start from (none: the loaded "
                                           "run's; a higher one explores round the loaded policy)")
    init_noise: float = field(0.0, "with --init: σ of Gaussian noise added to the loaded policy's actions ([-1, 1] "
                                   "units) while only the critics learn (0: none)")
    init_critic_updates: int = field(5_000, "with --init: updates during which only the critics learn (the loaded "
                                            "actor and α wait), so that the critics' first fits to the new task do "
                                            "not drive the actor")
    eval_map: str = field("attend", "map of the evaluation rounds: a map (the grid of starts behind the person) or "
                                    "suite:select (rooms of the selection suite, each from its own start)")
    eval_every: int = field(200, "episodes between evaluation rounds (0: never)")
    eval_episodes: int = field(12, "evaluation episodes, from the grid of starts behind the person (or rooms)")

    def __post_init__(self) -> None:
        check_laser_cover(self)
        if self.side not in ("left", "right", "both"):
            raise ValueError(f"config field 'side'={self.side!r}: unknown. Fix: use left, right or both.")
        if self.smoothing not in ("wsas", "none", "fixed"):
            raise ValueError(f"config field 'smoothing'={self.smoothing!r}: unknown. Fix: use wsas, none or fixed.")
        if self.net not in ("cnn", "sectors", "mlp"):
            raise ValueError(f"config field 'net'={self.net!r}: unknown. Fix: use cnn, sectors or mlp.")
        if self.laser_sectors < 2:
            raise ValueError(f"config field 'laser_sectors'={self.laser_sectors}: must be ≥ 2. Fix: use 30.")
        if not self.collision_penalty <= 0:
            raise ValueError(f"config field 'collision_penalty'={self.collision_penalty}: a penalty must be ≤ 0. "
                             "Fix: use e.g. -500 or -100.")
        from alongside.envs.attending import AttendParams

        try:  # the env's own rules for the options it takes (reward, observation, speeds)
            AttendParams(side=self.side, **self.env_options())
        except ValueError as exc:
            raise ValueError(f"config: {exc}") from None
        if not self.init_noise >= 0:
            raise ValueError(f"config field 'init_noise'={self.init_noise}: must be ≥ 0. Fix: use 0 or e.g. 0.3.")
        if self.init_alpha is not None and not (isinstance(self.init_alpha, (int, float)) and self.init_alpha > 0):
            raise ValueError(f"config field 'init_alpha'={self.init_alpha}: must be > 0. Fix: use e.g. 0.2, or none.")
        check_common(self)

    def env_options(self) -> dict[str, Any]:
        """The AttendParams fields this config sets beyond side, steps, smoothing and penalty:
        what ``attend_params`` passes on and what ``__post_init__`` checks."""
        return {name: getattr(self, name) for name in ("obstacle_cost", "obstacle_margin", "k_progress", "mask_person",
                                                       "obs_waypoint", "obs_person_velocity", "spot_bonus",
                                                       "reward_radius", "v_min", "shield")}


ATTEND_PRESETS: dict[str, AttendTrainConfig] = {
    # The thesis' setting: 5,000 episodes of 1,000 steps, WSAS over all of them.
    "attend-thesis": AttendTrainConfig(episodes=5_000),
    # Shorter episodes and run for a laptop: 900 episodes of 300 steps (≈ 20–25 min on 2 cores),
    # collision penalty −100: with −500 the short runs learn to keep back (docs/attending.md).
    "attend-quick": AttendTrainConfig(episodes=900, max_steps=300, collision_penalty=-100.0),
    # The quickest to a working open-world policy (docs/attending.md, "Time to a working policy"):
    # attend-quick where each step at the rewarded spot earns 2 more (the success condition paid
    # outright, not only through the reward's peak), at a learning rate of 1e-3, with 3-step returns.
    "attend-fast": AttendTrainConfig(episodes=900, max_steps=300, collision_penalty=-100.0, spot_bonus=2.0, lr=1e-3,
                                     n_step=3),
    # attend-quick with the nearest range of 30 sectors instead of the CNN (updates as cheap as a
    # plain MLP's), its best round on the 12-start grid kept as best.pt (docs/attending.md)
    "attend-sectors": AttendTrainConfig(episodes=900, max_steps=300, collision_penalty=-100.0, net="sectors",
                                        laser_sectors=30, eval_every=100, eval_episodes=12),
    # Rooms it has never seen (docs/attending.md), trained from scratch: a new procedural room every
    # episode (bodies near the person, half the persons walking at full clutter), clutter growing over
    # the first half; the observation also holds where a grid planner's path to the spot leads 1.5 m
    # on and the person's velocity; the thesis' per-step reward paid only within 1 m of the spot, 2
    # more for each step at it, 10 per metre of progress along the path, each step near a body
    # costing up to 1; backing up at most 0.25 m/s (the laser does not see behind the robot);
    # every command behind the safety shield (1.5 s horizon); batches of 512 at an eighth of the
    # update rate; the best round on 60 rooms of the selection suite kept as best.pt.
    "attend-robust": AttendTrainConfig(map="random", net="sectors", laser_sectors=30, clutter_episodes=750,
                                       episodes=1_500, max_steps=300, collision_penalty=-100.0, obstacle_cost=1.0,
                                       k_progress=10.0, obs_waypoint=1.5, obs_person_velocity=True, spot_bonus=2.0,
                                       reward_radius=1.0, v_min=-0.25, shield=1.5, batch_size=512, utd=0.125,
                                       eval_map="suite:select", eval_every=100, eval_episodes=60),
    # What was tried first (docs/attending.md): an attend-sectors policy (--init) trained on in the
    # same rooms with the thesis' observation and reward (its smoothing held at the weights WSAS
    # ended on, each step near a body costing up to 1, batches of 512 at an eighth of the update rate).
    "attend-finetune": AttendTrainConfig(map="random", net="sectors", laser_sectors=30, smoothing="fixed",
                                         clutter_episodes=750, episodes=1_500, max_steps=300, collision_penalty=-100.0,
                                         obstacle_cost=1.0, batch_size=512, utd=0.125, eval_map="suite:select",
                                         eval_every=100, eval_episodes=60),
}


ATTEND_COLUMNS = ("episode", "world", "env_steps", "wall_s", "return", "steps", "time", "success", "collision",
                  "hit_person", "success_left", "success_right", "time_to_spot", "d_spot", "mean_abs_dv",
                  "mean_abs_dw", "smoothing_dv", "smoothing_dw")


def attend_params(cfg: AttendTrainConfig, *, final: bool = False, episodes_run: int | None = None) -> AttendParams:
    """Env parameters of an attending run. ``final``: smoothing held at the weights the WSAS
    schedule had reached after ``episodes_run`` training episodes (None: the run's full
    ``episodes``, where WSAS equals fixed smoothing), so a run stopped early by its time limit
    is evaluated as it was trained. The robot's profile gives the action range
    (``AttendParams.for_robot``), reversing at most as fast as ``v_min`` and the profile allow."""
    robot = load_robot(cfg.robot)
    options = {**cfg.env_options(), "v_min": max(cfg.v_min, robot.v_min)}
    smoothing = SmoothingParams(kind=cfg.smoothing, episodes=cfg.episodes)
    if final and cfg.smoothing == "wsas":
        w = smoothing_weights(smoothing, cfg.episodes if episodes_run is None else episodes_run)
        smoothing = SmoothingParams(kind="fixed", c_v=float(w[0]), c_w=float(w[1]))
    return AttendParams.for_robot(robot, side=cfg.side, max_steps=cfg.max_steps, smoothing=smoothing,
                                  collision_penalty=cfg.collision_penalty, **options)


def attend_vectors(cfg: AttendTrainConfig) -> int:
    """(x, y) values an attending run's observation holds after α: the waypoint, the person's velocity."""
    return int(cfg.obs_waypoint is not None) + int(cfg.obs_person_velocity)


def attend_layout(cfg: AttendTrainConfig) -> ObsLayout:
    extra = 5 + 2 * attend_vectors(cfg)  # person (x, y), previous (v, ω), α [, waypoint (x, y)] [, his velocity]
    return ObsLayout(extra=662 + extra) if cfg.net == "mlp" else ObsLayout(laser=662, extra=extra)


# Start grid of the attending evaluation (person frame: x ahead of him, y to his left; m, rad):
# 3 distances behind × 4 lateral offsets, facing the person's heading (thesis Fig. 4.5).
ATTEND_EVAL_STARTS = np.array([(-dx, dy, 0.0) for dx in (1.5, 2.5, 3.5) for dy in (-1.5, -0.5, 0.5, 1.5)])


# Validation starts in the person frame (x ahead of him, y to his left; m, rad): 4 distances
# behind × 5 lateral offsets, facing his heading — inside the training start region.
VAL_STARTS = np.array([(-dx, dy, 0.0) for dx in (1.5, 2.3, 3.1, 3.9) for dy in (-1.6, -0.8, 0.0, 0.8, 1.6)])
VAL_SEED = 1_000  # the validation episodes' seed (the periodic rounds draw from 10,000 on)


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


def _attend_eval(agent: SAC, cfg: AttendTrainConfig, env, seed: int) -> dict[str, Any]:
    rooms = robot_eval_rooms(cfg.eval_map, "attend", cfg.eval_episodes, cfg.robot)
    # a suite: one episode per room from its own start; a map: the grid of starts behind the person
    starts = None if isinstance(rooms, list) else ATTEND_EVAL_STARTS[np.arange(cfg.eval_episodes) % len(ATTEND_EVAL_STARTS)]
    params = attend_params(cfg, final=True, episodes_run=env.task.episode_count)
    ev = evaluate_attend(agent, params, starts, seed=seed, map_name=rooms,
                         sim_params=robot_sim_params(cfg.robot, cfg.realism))
    return {"success": ev["success"], "collision": ev["collision"], "time_to_goal_s": ev["time_to_spot_s"],
            "path_length_m": float("nan"), "return": ev["return"], "v_max": params.v_max, "w_max": params.w_max}


def _attend_row(env, ep: dict, b: int) -> dict[str, Any]:
    return {k: ep[k][b] for k in ATTEND_COLUMNS[4:]}


def _loaded(agent, cfg: AttendTrainConfig, ck: dict, path) -> Any:
    """A run made by ``alongside mirror``: the source's agent acting in the mirror image."""
    mirror = ck.get("mirror")
    if not mirror:
        return agent
    try:
        return MirroredPolicy(agent, list(mirror["variants"]), attend_vectors(cfg))
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path}: field 'mirror' is malformed ({exc}). Fix: remake the run with "
                         "`alongside mirror SOURCE --out RUN`.") from exc


ATTEND = register_task(TaskSpec(
    kind="attend", config_cls=AttendTrainConfig,
    make_env=lambda cfg: randomised_env(AttendingVectorEnv(num_envs=cfg.num_envs,
                                                           map=robot_map(cfg.map, "attend", cfg.robot,
                                                                         cfg.clutter_episodes),
                                                           params=attend_params(cfg),
                                                           sim_params=robot_sim_params(cfg.robot, cfg.realism)), cfg),
    make_agent=lambda cfg, obs, act, seed: make_agent(cfg, obs, act, seed, attend_layout(cfg)),
    evaluate=_attend_eval, columns=ATTEND_COLUMNS, row=_attend_row, stall_ends_run=lambda cfg: False,
    best_from=lambda cfg: cfg.clutter_episodes, init_agent=lambda cfg, agent: init_from_run(agent, cfg.init, "attend", cfg.init_alpha),
    loaded=_loaded,
))


def train_attend(cfg: AttendTrainConfig, out: str | Path, **kw) -> dict[str, Any]:
    """Train (or resume) an attending run in ``out``; returns the summary (see ``train``)."""
    return train(ATTEND, cfg, out, **kw)
