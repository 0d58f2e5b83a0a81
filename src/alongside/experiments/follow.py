"""Person following (thesis ch. 5): loading the frozen sub-policies and policy sets, the training
task of the meta-agent and of the SAC baselines, the following evaluation, and
``alongside follow`` (a policy set on any map: GIF and metrics).

A *policy set* is a folder with the four run folders of a follower, each holding its
``policy.pt``::

    nav/    navigation SAC (thesis ch. 3)        left/   left attending SAC (ch. 4)
    right/  right attending (e.g. a mirror)      meta/   the Double-DQN meta-agent (ch. 5)
    manifest.json   the command, revision and validation figures that made it

The package ships one (``alongside/policies/follow``), made by ``alongside reproduce follow``.
"""

from __future__ import annotations

import dataclasses
import time
from importlib import resources
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from alongside import sim
from alongside.agents import DoubleDQN, DQNConfig, ObsLayout
from alongside.envs.attending import AttendParams
from alongside.envs.mirror import MirroredPolicy
from alongside.envs.navigation import SPEEDS, NavParams
from alongside.experiments.checkpoint import atomic_write_json, load_checkpoint, save_checkpoint
from alongside.experiments.config import FollowTrainConfig, NavTrainConfig
from alongside.experiments.train import (TASKS, TaskSpec, _load_agent, checkpoint_config, laser_net, load_policy,
                                         make_agent, nav_params, policy_file, policy_kind)
from alongside.integration.following import FollowingTask, FollowingVectorEnv, FollowParams, FollowingEnv
from alongside.integration.generator import LEFT, NAV, RIGHT, UNION_EXTRA, SubPolicies, admissible, robot_side
from alongside.sim.maps import load_map
from alongside.sim.realism import realism_sim_params

__all__ = ["SHIPPED", "FOLLOW", "FOLLOW_COLUMNS", "shipped_policy_set", "load_subpolicies", "load_policy_set",
           "follow_params", "evaluate_follow", "DistanceSwitch", "write_policy_set", "follow_run", "FollowEnv",
           "FollowVectorEnv", "train_follow"]

SHIPPED = "shipped"  # the name of the policy set inside the package


def shipped_policy_set() -> Path:
    """The folder of the policy set shipped in the package."""
    return Path(str(resources.files("alongside") / "policies" / "follow"))


def _resolve(run: str | Path | None, part: str) -> Path:
    return shipped_policy_set() / part if run is None or str(run) == SHIPPED else Path(run)


def _check_run(path: Path, want: str, flag: str) -> None:
    if not (path / "policy.pt").exists():
        raise ValueError(f"{flag} {path}: no policy.pt there. Fix: give a finished run folder (`alongside train "
                         f"{want} --out ...`), or leave {flag} out to use the shipped policy.")
    kind = policy_kind(path)
    if kind != want:
        raise ValueError(f"{flag} {path}: holds a policy of kind '{kind or 'unknown'}', not '{want}'. Fix: pass a "
                         f"`alongside train {want}` run folder as {flag}.")


def load_subpolicies(nav: str | Path | None = None, left: str | Path | None = None,
                     right: str | Path | None = None) -> SubPolicies:
    """The three frozen sub-policies from their run folders (None: the shipped ones), checked:
    a navigation run as ``nav``, attending runs of the left and the right side, observations of
    the layouts the action generator feeds them. Each run's best.pt where it kept one (its best
    periodic evaluation round), else its policy.pt; ``sources`` names the files."""
    paths = {"nav": _resolve(nav, "nav"), "left": _resolve(left, "left"), "right": _resolve(right, "right")}
    _check_run(paths["nav"], "nav", "--nav")
    nav_agent, nav_cfg = load_policy(paths["nav"], "nav", "auto")
    view = nav_params(nav_cfg).view
    agents, cfgs = {}, {}
    for side in ("left", "right"):
        flag = f"--{side}"
        _check_run(paths[side], "attend", flag)
        agent, cfg = load_policy(paths[side], "attend", "auto")
        if cfg.side != side:
            raise ValueError(f"{flag} {paths[side]}: attends the {cfg.side} side, not the {side}. Fix: pass a "
                             f"{side} run, or make one with `alongside mirror {paths[side]} --out RUN`.")
        if cfg.net == "mlp":
            raise ValueError(f"{flag} {paths[side]}: an 'mlp' attending policy reads the whole observation as one "
                             "vector; the action generator feeds the laser layout (662 beams + 5). Fix: train it with "
                             "--net cnn or --net sectors.")
        agents[side], cfgs[side] = agent, cfg
    # what each attending policy reads beyond the union state, and its velocity range: both sides alike
    reads = {side: (c.obs_waypoint, c.obs_person_velocity, c.v_min) for side, c in cfgs.items()}
    if reads["left"] != reads["right"]:
        raise ValueError(f"--left {paths['left']} and --right {paths['right']}: the attending policies read different "
                         "observations or speeds (obs_waypoint, obs_person_velocity, v_min: "
                         f"{reads['left']} vs {reads['right']}). Fix: pass two runs of one preset, or a run and its mirror.")
    left_cfg = cfgs["left"]
    att = AttendParams(v_min=left_cfg.v_min)
    return SubPolicies(left=agents["left"], nav=nav_agent, right=agents["right"],
                       nav_bounds=SPEEDS[nav_cfg.to or nav_cfg.speed].as_array(), att_bounds=att.bounds,
                       nav_view=view, sources={k: str(policy_file(v, "auto")) for k, v in paths.items()},
                       att_waypoint=left_cfg.obs_waypoint, att_person_velocity=left_cfg.obs_person_velocity,
                       nav_waypoint=nav_cfg.obs_waypoint)


def load_policy_set(folder: str | Path = SHIPPED) -> tuple[SubPolicies, DoubleDQN, FollowTrainConfig]:
    """A policy set (folder with nav/, left/, right/, meta/; ``"shipped"``: the package's):
    the sub-policies, the meta-agent and its training config."""
    root = shipped_policy_set() if str(folder) == SHIPPED else Path(folder)
    if not root.is_dir():
        raise ValueError(f"policy set {root}: no such folder. Fix: give a folder with nav/, left/, right/ and meta/ "
                         "(made by `alongside reproduce follow`), or 'shipped'.")
    sub = load_subpolicies(root / "nav", root / "left", root / "right")
    _check_run(root / "meta", "follow", "meta")
    meta, cfg = load_policy(root / "meta", "follow")
    if not cfg.meta:
        raise ValueError(f"policy set {root}: meta/ holds a '{cfg.method}' policy, not a meta-agent. Fix: put a "
                         "proposed/full/half run there.")
    return sub, meta, cfg


# ---- training ---------------------------------------------------------------------------------
def follow_params(cfg: FollowTrainConfig, nav_cfg: NavTrainConfig | None = None) -> FollowParams:
    """Env parameters of a following run (method → interface, smoothing, observation).
    ``nav_cfg``: the navigation run's config, which sac-transfer takes its observation and
    velocity range from (so the transferred actor keeps its meaning)."""
    base = dict(max_steps=cfg.max_steps, collision_penalty=cfg.collision_penalty, k_crash=cfg.k_crash,
                person_clip=cfg.person_clip, nav=NavParams(k_attr=cfg.k_attr), pedestrians=cfg.pedestrians,
                intrusion_penalty=cfg.intrusion_penalty, attend=AttendParams(side="both", shield=cfg.shield))
    if cfg.meta:
        return FollowParams(interface="discrete", smoothing=cfg.method, attend_within=cfg.attend_within,
                            nav_beyond=cfg.nav_beyond, own_side_within=cfg.own_side_within, **base)
    mode = {"sac-attending": "attending", "sac-navigation": "navigation", "sac-transfer": "sectors"}[cfg.method]
    if cfg.method == "sac-transfer":
        nav_cfg = nav_cfg if nav_cfg is not None else _nav_config(cfg)
        b = SPEEDS[nav_cfg.to or nav_cfg.speed].as_array()
        base["nav"] = dataclasses.replace(nav_params(nav_cfg), k_attr=cfg.k_attr)
        return FollowParams(interface="continuous", obs_mode=mode, v_min=float(b[0]), v_max=float(b[1]),
                            w_min=float(b[2]), w_max=float(b[3]), **base)
    return FollowParams(interface="continuous", obs_mode=mode, **base)


def _nav_config(cfg: FollowTrainConfig) -> NavTrainConfig:
    path = _resolve(cfg.nav, "nav")
    _check_run(path, "nav", "--nav")
    nav_cfg = checkpoint_config(load_checkpoint(path / "policy.pt"), NavTrainConfig, path / "policy.pt")
    _check_no_waypoint(nav_cfg, path)
    return nav_cfg


def _check_no_waypoint(nav_cfg: NavTrainConfig, path: Path) -> None:
    if nav_cfg.obs_waypoint is not None:
        raise ValueError(f"--nav {path}: its policy reads a path waypoint (config field 'obs_waypoint'="
                         f"{nav_cfg.obs_waypoint}), which following does not compute. Fix: give a navigation run "
                         "trained without it (the nav-quick preset, say).")


def _make_env(cfg: FollowTrainConfig) -> FollowingVectorEnv:
    policies = load_subpolicies(cfg.nav, cfg.left, cfg.right) if cfg.meta else None
    return FollowingVectorEnv(num_envs=cfg.num_envs, map=follow_map(cfg), params=follow_params(cfg),
                              policies=policies, sim_params=realism_sim_params(cfg.realism))


def follow_map(cfg: FollowTrainConfig):
    """The training map, or for procedural rooms (``random``, ``random:<preset>``) their
    distribution for the following task."""
    if cfg.map == "random" or cfg.map.startswith("random:"):
        from alongside.sim.procgen import room_params

        return room_params(cfg.map.partition(":")[2] or "random", "follow")
    return cfg.map


def _layout(cfg: FollowTrainConfig, obs_dim: int) -> ObsLayout:
    if cfg.method == "sac-transfer":
        return ObsLayout(extra=obs_dim)
    return ObsLayout(laser=obs_dim - (4 if cfg.method == "sac-navigation" else 5),
                     extra=4 if cfg.method == "sac-navigation" else 5)


def _domain_mask(gp, n: int):
    """The meta-agent's action mask: the sub-policies admissible at the person's distance (and
    the robot's side of him) read from its observation (the union state, person (x, y) after the
    n beams)."""
    def mask(obs):
        side = robot_side(obs) if gp.own_side_within is not None else None
        return admissible((obs[:, n] * obs[:, n] + obs[:, n + 1] * obs[:, n + 1]) ** 0.5, gp, side)

    return mask


def _make_agent(cfg: FollowTrainConfig, obs_space, act_space, seed: int):
    layout = _layout(cfg, obs_space.shape[0])
    if cfg.meta:
        dqn = DQNConfig(lr=cfg.lr, gamma=cfg.gamma, batch_size=cfg.batch_size, buffer_size=cfg.buffer_size,
                        hidden=cfg.hidden, eps_start=cfg.eps_start, eps_end=cfg.eps_end,
                        eps_decay_steps=max(1, int(cfg.eps_decay * cfg.episodes * cfg.max_steps)),
                        target_update_every=cfg.target_update_every, loss=cfg.dqn_loss, **laser_net(cfg))
        agent = DoubleDQN(obs_space, act_space, dqn, layout=layout, seed=seed)
        gp = follow_params(cfg).generator
        if (gp.attend_within, gp.nav_beyond, gp.own_side_within) != (None, None, None):
            agent.admissible = _domain_mask(gp, obs_space.shape[0] - UNION_EXTRA)
        return agent
    agent = make_agent(cfg, obs_space, act_space, seed, layout)
    if cfg.method == "sac-transfer":  # thesis §5.3.1 (5): start from the navigation policy's weights
        path = _resolve(cfg.nav, "nav") / "policy.pt"
        ck = load_checkpoint(path, kind="nav-policy")
        if ck["agent"].get("acting_only"):  # a shipped policy: its actor; the critics start afresh
            agent.actor.load_state_dict(ck["agent"]["nets"]["actor"])
            agent.actor.mark_updated()
        else:
            _load_agent(agent, ck, path)
    return agent


def _spaces(cfg: FollowTrainConfig) -> tuple[gym.spaces.Box, gym.spaces.Space]:
    """The meta-agent's or baseline's spaces, without loading the sub-policies."""
    p = follow_params(cfg)
    if cfg.meta:
        p = dataclasses.replace(p, interface="continuous")
    task = FollowingTask(num_worlds=1, map="follow", params=p)
    return task.observation_space, (gym.spaces.Discrete(3) if cfg.meta else task.action_space)


FOLLOW_COLUMNS = ("episode", "world", "env_steps", "wall_s", "return", "steps", "time", "success", "collision",
                  "hit_person", "collision_obstacle", "reached", "time_to_spot", "time_at_spot", "min_d_person",
                  "choice_left", "choice_nav", "choice_right", "mean_abs_dv", "mean_abs_dw", "fb_visibility")


def _follow_eval(agent, cfg: FollowTrainConfig, env, seed: int) -> dict[str, Any]:
    policies = env.task.generator.policies if env.task.generator is not None else None
    ev = evaluate_follow(agent, env.task.follow, cfg.eval_episodes, seed, cfg.map, policies,
                         sim_params=realism_sim_params(cfg.realism))
    return {"success": ev["reached_and_held"], "collision": ev["collision"], "time_to_goal_s": ev["time_to_spot_s"],
            "path_length_m": float("nan"), "return": ev["return"], "v_max": 0.75, "w_max": 1.2}


def _follow_row(env, ep: dict, b: int) -> dict[str, Any]:
    return {k: ep[k][b] for k in FOLLOW_COLUMNS[4:]}


def _init_agent(cfg: FollowTrainConfig, agent) -> None:
    """A fresh meta-agent run with ``init_meta``: start from that run's meta-agent (its best.pt
    where it kept one), online and target networks alike (thesis ch. 6.2, transfer)."""
    if cfg.init_meta is None:
        return
    import torch

    folder = Path(cfg.init_meta)
    src = folder / "best.pt" if (folder / "best.pt").exists() else folder / "policy.pt"
    if not src.exists():
        raise ValueError(f"--init-meta {folder}: no policy.pt (or best.pt) there. Fix: name a finished "
                         "`alongside train follow` run (method proposed, full or half).")
    ck = load_checkpoint(src)
    nets = ck.get("agent", {}).get("nets", {})
    if "q_net" not in nets:
        raise ValueError(f"--init-meta {src}: not a meta-agent (no Q network). Fix: name a run of method "
                         "proposed, full or half.")
    try:
        agent.q_net.load_state_dict(nets["q_net"])
    except RuntimeError as exc:
        raise ValueError(f"--init-meta {src}: its network does not fit this run's ({str(exc).splitlines()[0]}). "
                         "Fix: use the same --net and --hidden as that run.") from None
    with torch.no_grad():
        for dst, p in zip(agent.q_target.parameters(), agent.q_net.parameters()):
            dst.copy_(p)
    agent.q_net.mark_updated()
    agent.q_target.mark_updated()


FOLLOW = TaskSpec(kind="follow", config_cls=FollowTrainConfig, make_env=_make_env, make_agent=_make_agent,
                  evaluate=_follow_eval, columns=FOLLOW_COLUMNS, row=_follow_row, stall_ends_run=lambda cfg: False,
                  spaces=_spaces, init_agent=_init_agent)
TASKS["follow"] = FOLLOW


# ---- evaluation -------------------------------------------------------------------------------
class DistanceSwitch:
    """A hand-written meta-policy over the union state: navigation while the person is ξ or
    farther away, else the attending policy of the side the robot is on. What the thesis'
    Fig. 5.6 shows the trained agent doing; a reference row and a test of the generator."""

    def __init__(self, xi: float = 2.0, n_beams: int = 662) -> None:
        self.xi, self.n = float(xi), int(n_beams)

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        o = np.asarray(obs, np.float64)
        return np.where(np.hypot(o[:, self.n], o[:, self.n + 1]) >= self.xi, NAV, robot_side(o)).astype(np.int64)


VAL_SEED = 1_000_000  # validation episodes: worlds seeded VAL_SEED + b (training draws elsewhere)
SUMMARY_KEYS = ("collision", "collision_obstacle", "hit_person", "time", "return", "reached", "reached_and_held",
                "time_to_spot", "time_at_spot", "held", "min_d_person", "min_gap", "choice_left", "choice_nav",
                "choice_right", "mean_abs_dv", "mean_abs_dw", "fb_success", "fb_visibility", "fb_gap_in_range",
                "fb_other_close", "fb_max_lost_s", "mean_jerk", "steps", "hit_other", "intrusions",
                "intrusions_per_min", "min_gap_other")


def evaluate_follow(agent, params: FollowParams, episodes: int = 100, seed: int = VAL_SEED, map_name: str = "follow",
                    policies: SubPolicies | None = None, trajectories: bool = False,
                    sim_params: sim.SimParams | None = None, groups: list[str] | None = None) -> dict[str, Any]:
    """Deterministic episodes, one per world (starts from the map's start region, world b seeded
    ``seed + b``): collision rates, duration, reward, reached / reached-and-held, time to a spot,
    time at a spot, distances, policy choices, smoothness and the Follow-Bench metrics.
    ``reached_and_held`` is over the episodes without a collision; the rest over all.
    ``groups``: a label per episode (e.g. a suite room's category): ``by_group`` then holds the
    main rates per label."""
    if episodes < 1:
        raise ValueError(f"episodes={episodes}: must be ≥ 1.")
    task = FollowingTask(num_worlds=episodes, map=map_name, params=params, policies=policies, sim_params=sim_params)
    task.seed([seed + b for b in range(episodes)])
    task.reset(np.arange(episodes))
    active = np.ones(episodes, bool)
    res = {k: np.zeros(episodes) for k in SUMMARY_KEYS}
    log: list[list[tuple]] | None = [[] for _ in range(episodes)] if trajectories else None

    def record() -> None:
        r, h = task.state.robot.pose, task.state.humans.pose
        d = task.d_person()
        for b in np.nonzero(active)[0]:
            log[b].append((float(task.time[b]), *r[b].round(4).tolist(), *h[b, 0].round(4).tolist(),
                           round(float(d[b]), 4), int(task.choice[b])))

    if trajectories:
        record()
    obs = task.observe()
    while active.any():
        obs, _, term, trunc, info = task.step(agent.act(obs, deterministic=True), active=active)
        if trajectories:
            record()
        done = active & (term | trunc)
        if done.any():
            for k in SUMMARY_KEYS:
                res[k][done] = info["episode"][k][done]
            active &= ~done
    ok = res["collision"] == 0
    reached = ~np.isnan(res["time_to_spot"])
    out = {
        "episodes": episodes, "map": task.maps[0].name, "seed": seed,
        "collision": float(res["collision"].mean()),
        "collision_obstacle": float(res["collision_obstacle"].mean()),
        "hit_person": float(res["hit_person"].mean()),
        "hit_other": float(res["hit_other"].mean()),  # collisions with a person other than the target
        "intrusions_per_min": float(res["intrusions_per_min"].mean()),  # entries < personal_space of another person
        "min_gap_other_m": (float(res["min_gap_other"].min()) if np.isfinite(res["min_gap_other"]).any() else None),
        "duration_s": float(res["time"].mean()),
        "return": float(res["return"].mean()),
        "reached": float(res["reached"].mean()),
        "reached_and_held": float(res["reached_and_held"][ok].mean()) if ok.any() else 0.0,
        "time_to_spot_s": float(res["time_to_spot"][reached].mean()) if reached.any() else None,
        "time_at_spot": float(res["time_at_spot"].mean()),
        "min_d_person_m": float(res["min_d_person"].mean()),
        "min_gap_m": float(res["min_gap"].min()),
        "choice": {"left": float(res["choice_left"].mean()), "nav": float(res["choice_nav"].mean()),
                   "right": float(res["choice_right"].mean())},
        "mean_abs_dv": float(res["mean_abs_dv"].mean()), "mean_abs_dw": float(res["mean_abs_dw"].mean()),
        "follow_bench": {"success": float(res["fb_success"].mean()), "visibility": float(res["fb_visibility"].mean()),
                         "gap_in_range": float(res["fb_gap_in_range"].mean()),
                         "other_close": float(res["fb_other_close"].mean()),
                         "max_lost_s": float(res["fb_max_lost_s"].max()), "mean_jerk": float(res["mean_jerk"].mean())},
    }
    if groups is not None:
        labels = np.asarray(groups)
        out["by_group"] = {}
        for g in dict.fromkeys(groups):
            m = labels == g
            okm, rm = ok & m, reached & m
            out["by_group"][str(g)] = {
                "episodes": int(m.sum()), "collision": float(res["collision"][m].mean()),
                "hit_person": float(res["hit_person"][m].mean()), "reached": float(res["reached"][m].mean()),
                "reached_and_held": float(res["reached_and_held"][okm].mean()) if okm.any() else 0.0,
                "time_to_spot_s": float(res["time_to_spot"][rm].mean()) if rm.any() else None,
                "time_at_spot": float(res["time_at_spot"][m].mean())}
    if trajectories:
        out["trajectories"] = [{"columns": ["t", "x", "y", "yaw", "px", "py", "pheading", "d_person", "choice"],
                                "collision": bool(res["collision"][b]), "reached_and_held": bool(res["reached_and_held"][b]),
                                "rows": log[b]} for b in range(episodes)]
    return out


# ---- policy sets and `alongside follow` -------------------------------------------------------
def write_policy_set(folder: str | Path, nav: Path, left: Path, right: Path, meta: Path, manifest: dict[str, Any]) -> Path:
    """Gather four run folders into a policy set with its manifest: each policy.pt rewritten
    acting-only (networks that act, no critics or optimizer state: small enough to ship), and
    atomically."""
    folder = Path(folder)
    for part, src in (("nav", nav), ("left", left), ("right", right), ("meta", meta)):
        path = policy_file(src, "auto")  # best.pt where the run kept one
        ck = load_checkpoint(path)
        kind = str(ck.get("kind", "")).removesuffix("-policy")
        agent, _ = load_policy(src, kind, "auto")
        inner = agent.policy if isinstance(agent, MirroredPolicy) else agent
        (folder / part).mkdir(parents=True, exist_ok=True)
        save_checkpoint(folder / part / "policy.pt", {**{k: v for k, v in ck.items() if k not in ("format", "version")},
                                                       "agent": inner.state_dict(acting_only=True)})
    atomic_write_json(folder / "manifest.json", manifest)
    return folder


def follow_run(map_name: str = "follow", policies: str | Path = SHIPPED, out: str | Path = "runs/follow",
               episodes: int = 20, seed: int = 0, gif: bool = True, max_steps: int | None = None,
               threads: int | None = 1) -> dict[str, Any]:
    """``alongside follow``: a policy set on a map: metrics.json over ``episodes`` episodes and a
    GIF of the first one."""
    from alongside.experiments.train import use_threads
    from alongside.sim.render import save_gif

    if episodes < 1:
        raise ValueError(f"--episodes={episodes}: must be ≥ 1.")
    if max_steps is not None and max_steps < 1:
        raise ValueError(f"--max-steps={max_steps}: must be ≥ 1.")
    use_threads(threads)
    sub, meta, cfg = load_policy_set(policies)
    rooms, groups = _follow_rooms(map_name, episodes)
    spec = rooms[0] if rooms else load_map(map_name)
    if spec.person is None:
        raise ValueError(f"--map {spec.source}: has no target person. Fix: add person: {{x: ..., y: ..., "
                         "heading_deg: ...}} (docs/maps.md).")
    params = dataclasses.replace(follow_params(cfg), max_steps=max_steps or cfg.max_steps)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: is a file. Fix: choose a folder.")
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    result = evaluate_follow(meta, params, episodes, seed, rooms or spec, sub, trajectories=True, groups=groups)
    trajs = result.pop("trajectories")
    result.update({"policies": str(policies), "wall_s": time.perf_counter() - start})
    if rooms:
        result["map"] = map_name
    atomic_write_json(out / "metrics.json", result)
    atomic_write_json(out / "trajectories.json", trajs, indent=None)
    if gif:
        frames = render_episode(meta, sub, params, spec, seed)
        save_gif(frames, out / "follow.gif", fps=15)
        result["gif"] = str(out / "follow.gif")
    return result


def _follow_rooms(map_name: str, episodes: int) -> tuple[list | None, list[str] | None]:
    """``suite:generated`` / ``suite:select``: ``episodes`` rooms of the following suite (one per
    episode; open, clutter, doorways, walking) and their categories; a map name: (None, None)."""
    if not (isinstance(map_name, str) and map_name.startswith("suite:")):
        return None, None
    from alongside.experiments.train import eval_rooms
    from alongside.sim.procgen import room_category

    try:
        rooms = eval_rooms(map_name, "follow", episodes)
    except ValueError as exc:
        raise ValueError(f"--map {map_name}: {exc}") from None
    return rooms, [room_category(r) for r in rooms]


def render_episode(meta, sub: SubPolicies, params: FollowParams, spec, seed: int, every: int = 3,
                   size_px: int = 360) -> list[np.ndarray]:
    """Frames of one deterministic following episode (every ``every``-th step)."""
    from alongside.sim.render import draw_scene

    task = FollowingTask(num_worlds=1, map=spec, params=params, policies=sub)
    task.seed([seed])
    task.reset(np.array([0]))
    view = 10.0 if max(spec.width, spec.height) > 25 else None
    trail, frames = [task.state.robot.pose[0, :2].copy()], []
    obs = task.observe()
    for t in range(params.max_steps):
        obs, _, term, trunc, _ = task.step(meta.act(obs, deterministic=True))
        trail.append(task.state.robot.pose[0, :2].copy())
        if t % every == 0 or term[0] or trunc[0]:
            h = task.state.humans
            humans = [tuple(h.pose[0, k]) + (h.radius[0, k],) for k in range(1, h.n[0])]
            person = tuple(h.pose[0, 0]) + (float(h.radius[0, 0]),)
            frames.append(draw_scene(spec, tuple(task.state.robot.pose[0]), humans=humans, person=person,
                                     scan=task.scan[0], goal=task.render_goal(0), trail=np.array(trail),
                                     size_px=size_px, view=view))
        if term[0] or trunc[0]:
            break
    return frames


# ---- the registered env: resolves "shipped" / a policy-set folder to the sub-policies --------
def _policies_arg(kwargs: dict[str, Any]) -> dict[str, Any]:
    params = kwargs.get("params")
    interface = kwargs.get("interface", params.interface if isinstance(params, FollowParams) else "discrete")
    if interface == "discrete" and not isinstance(kwargs.get("policies"), SubPolicies):
        ps = kwargs.get("policies") or SHIPPED
        kwargs["policies"] = load_subpolicies(*(_resolve_set(ps) / part for part in ("nav", "left", "right")))
    return kwargs


def _resolve_set(ps: str | Path) -> Path:
    return shipped_policy_set() if str(ps) == SHIPPED else Path(ps)


class FollowEnv(FollowingEnv):
    """``alongside/Following-v0``: :class:`~alongside.integration.following.FollowingEnv` whose
    ``policies`` may also be ``"shipped"`` (default) or a policy-set folder."""

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        super().__init__(render_mode=render_mode, **_policies_arg(kwargs))


class FollowVectorEnv(FollowingVectorEnv):
    """The vector form of :class:`FollowEnv`."""

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        super().__init__(num_envs=num_envs, **_policies_arg(kwargs))


def train_follow(cfg: FollowTrainConfig, out: str | Path, **kw) -> dict[str, Any]:
    """Train (or resume) a following run in ``out``; returns the summary (see ``train``)."""
    from alongside.experiments.train import train

    return train(FOLLOW, cfg, out, **kw)
