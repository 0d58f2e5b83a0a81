"""The following task (thesis ch. 5): the meta-agent's and the SAC baselines' training env and
agents, episode rows and periodic evaluation, registered with the loop."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import gymnasium as gym

from alongside.agents import DoubleDQN, DQNConfig, ObsLayout
from alongside.integration.following import FollowingTask, FollowingVectorEnv
from alongside.integration.generator import UNION_EXTRA, admissible, robot_side
from alongside.integration.visibility import SIGHTING_EXTRA
from alongside.training.checkpoint import load_checkpoint
from alongside.training.agents import laser_net, load_agent_state, make_agent
from alongside.training.loop import train
from alongside.training.spec import TaskSpec, register_task
from alongside.tasks.follow_config import FollowTrainConfig, follow_params
from alongside.tasks.follow_eval import evaluate_follow
from alongside.tasks.policy_sets import load_subpolicies, resolve_run
from alongside.sim.field import is_field_name
from alongside.tasks.robot import robot_eval_rooms, robot_map, robot_sim_params

__all__ = ["FOLLOW", "FOLLOW_COLUMNS", "follow_map", "train_follow"]



def _make_env(cfg: FollowTrainConfig) -> FollowingVectorEnv:
    policies = load_subpolicies(cfg.nav, cfg.left, cfg.right, robot=cfg.robot) if cfg.meta else None
    return FollowingVectorEnv(num_envs=cfg.num_envs, map=follow_map(cfg), params=follow_params(cfg),
                              policies=policies, sim_params=robot_sim_params(cfg.robot, cfg.realism))


def follow_map(cfg: FollowTrainConfig):
    """The training map, or for procedural rooms (``random``, ``random:<preset>``) their
    distribution for the following task; ``random:field…``: the field's scenes for the run's robot."""
    if cfg.map.startswith("random:field"):
        return robot_map(cfg.map, "follow", cfg.robot)
    if cfg.map == "random" or cfg.map.startswith("random:"):
        from alongside.sim.procgen import room_params

        return room_params(cfg.map.partition(":")[2] or "random", "follow")
    return cfg.map


def _sighting_read(cfg: FollowTrainConfig) -> int:
    """How many of the observation's last values are the sighting's (τ, his last seen velocity)
    and read after the union state's: ``SIGHTING_EXTRA`` under ``target_obs`` visible, 0 in a run
    made before ``meta_layout`` (shifted: its network counted them among the beams)."""
    return SIGHTING_EXTRA if cfg.target_obs == "visible" and cfg.meta_layout == "union" else 0


def _layout(cfg: FollowTrainConfig, obs_dim: int) -> ObsLayout:
    if cfg.method == "sac-transfer":
        return ObsLayout(extra=obs_dim)
    extra = (4 if cfg.method == "sac-navigation" else 5) + _sighting_read(cfg)
    return ObsLayout(laser=obs_dim - extra, extra=extra)


def _domain_mask(gp, n: int):
    """The meta-agent's action mask: the sub-policies admissible at the person's distance (and
    the robot's side of him) read from its observation (the union state, person (x, y) after the
    n beams, and what follows it)."""
    def mask(obs):
        union = obs[:, :n + UNION_EXTRA]
        side = robot_side(union) if gp.own_side_within is not None else None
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
            agent.admissible = _domain_mask(gp, obs_space.shape[0] - UNION_EXTRA - _sighting_read(cfg))
        return agent
    agent = make_agent(cfg, obs_space, act_space, seed, layout)
    if cfg.method == "sac-transfer":  # thesis §5.3.1 (5): start from the navigation policy's weights
        path = resolve_run(cfg.nav, "nav") / "policy.pt"
        ck = load_checkpoint(path, kind="nav-policy")
        if ck["agent"].get("acting_only"):  # a shipped policy: its actor; the critics start afresh
            agent.actor.load_state_dict(ck["agent"]["nets"]["actor"])
            agent.actor.mark_updated()
        else:
            load_agent_state(agent, ck, path)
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
    # the evaluation map (a suite's scenes for the run's robot, or a map), else the training map
    rooms = robot_eval_rooms(cfg.eval_map, "follow", cfg.eval_episodes, cfg.robot) if cfg.eval_map else follow_map(cfg)
    ev = evaluate_follow(agent, env.task.follow, cfg.eval_episodes, seed, rooms, policies,
                         sim_params=robot_sim_params(cfg.robot, cfg.realism))
    fp = env.task.follow
    # best.pt is chosen on the figure runs were selected by before the stricter reached-and-held
    # (a run's training and selection stay what they were); on the field's scenes on
    # Follow-Bench's SR, what the field's report validates
    success = ev["field"]["sr"] if is_field_name(cfg.eval_map) else ev["reached_and_held_loose"]
    return {"success": success, "collision": ev["collision"], "time_to_goal_s": ev["time_to_spot_s"],
            "path_length_m": float("nan"), "return": ev["return"], "v_max": fp.v_max, "w_max": fp.w_max}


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


FOLLOW = register_task(TaskSpec(kind="follow", config_cls=FollowTrainConfig, make_env=_make_env, make_agent=_make_agent,
                  evaluate=_follow_eval, columns=FOLLOW_COLUMNS, row=_follow_row, stall_ends_run=lambda cfg: False,
                  spaces=_spaces, init_agent=_init_agent))


def train_follow(cfg: FollowTrainConfig, out: str | Path, **kw) -> dict[str, Any]:
    """Train (or resume) a following run in ``out``; returns the summary (see ``train``)."""
    return train(FOLLOW, cfg, out, **kw)
