"""Training configurations as frozen dataclasses; their field docs become ``--help``.

Named configs live in ``PRESETS`` so values can be grepped; the CLI starts from one and
overrides fields given on the command line.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from alongside.agents._common import field  # the one documented-field helper (metadata["help"])
from alongside.envs.navigation import SPEEDS
from alongside.sim import STEP_MODES

__all__ = ["LearnerConfig", "NavTrainConfig", "AttendTrainConfig", "FollowTrainConfig", "FOLLOW_METHODS", "PRESETS",
           "ATTEND_PRESETS", "FOLLOW_PRESETS", "config_from_json", "add_config_arguments", "config_from_args"]


@dataclass(frozen=True)
class LearnerConfig:
    """The learner and loop fields every training config shares (SAC defaults: Table 3.1)."""

    time_limit: float | None = field(None, "stop after this many wall-clock seconds (none: no limit)")
    algo: str = field("sac-v2", "sac-v1 (thesis: V net, fixed α) | sac-v2 (twin target Q, auto α)")
    hidden: int = field(256, "width of the two hidden layers of every network")
    lr: float = field(3e-4, "Adam learning rate (Table 3.1)")
    gamma: float = field(0.99, "discount (Table 3.1)")
    n_step: int = field(1, "n-step returns: each stored transition sums the discounted rewards of up to this many "
                           "steps and bootstraps with γ^n (1: the thesis' one-step targets; docs/agents.md)")
    tau: float = field(0.01, "soft target update (Table 3.1)")
    batch_size: int = field(128, "minibatch size (Table 3.1)")
    buffer_size: int = field(100_000, "replay capacity (Table 3.1)")
    alpha: float = field(0.2, "entropy temperature (v1: fixed; v2: initial)")
    num_envs: int = field(8, "worlds stepped together")
    schedule: str = field("steps", "updates: 'episode' (thesis: at each episode end, one per step) | 'steps' (every update_every vector steps)")
    update_every: int = field(1, "schedule 'steps': vector steps between update rounds")
    utd: float = field(0.25, "schedule 'steps': gradient updates per collected transition")
    learning_starts: int = field(2_000, "transitions collected with uniform random actions before learning")
    checkpoint_every: float = field(60.0, "wall-clock seconds between checkpoints")
    threads: int | None = field(1, "torch and numba threads; 1 is fastest for these network sizes (docs/agents.md); none: all cores")
    seed: int = field(0, "run seed: envs, networks, replay and exploration draw from it")
    realism: str = field("ideal", "simulator realism models: ideal (none) | gazebo | a profile YAML file "
                                  "(latency, pacing, scan lag, laser noise, slip, odometry: docs/simulator.md) | "
                                  "random:<profile> (drawn anew for every set of episodes, none to twice the profile)")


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
        _check_common(self)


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
        _check_laser_cover(self)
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
        _check_common(self)

    def env_options(self) -> dict[str, Any]:
        """The AttendParams fields this config sets beyond side, steps, smoothing and penalty:
        what ``attend_params`` passes on and what ``__post_init__`` checks."""
        return {name: getattr(self, name) for name in ("obstacle_cost", "obstacle_margin", "k_progress", "mask_person",
                                                       "obs_waypoint", "obs_person_velocity", "spot_bonus",
                                                       "reward_radius", "v_min", "shield")}


# Table 5.2's methods: the meta-agent with the proposed, full or half smoothing, and SAC trained
# on the following task itself (attending mode: with α; navigation mode: without; transfer: the
# navigation policy's weights and observation as the start).
FOLLOW_METHODS = ("proposed", "full", "half", "sac-attending", "sac-navigation", "sac-transfer")


@dataclass(frozen=True)
class FollowTrainConfig(LearnerConfig):
    """Training the person-following agent (thesis ch. 5): the Double-DQN meta-agent over the
    frozen sub-policies, or a SAC baseline of Table 5.2."""

    method: str = field("proposed", "proposed | full | half (Double DQN over the sub-policies, Fig. 5.3 smoothing "
                                    "variants) | sac-attending | sac-navigation | sac-transfer (SAC baselines)")
    nav: str | None = field(None, "navigation run folder (policy.pt); none: the shipped policy")
    left: str | None = field(None, "left attending run folder; none: the shipped policy")
    right: str | None = field(None, "right attending run folder (e.g. made by `alongside mirror`); none: shipped")
    map: str = field("follow", "following map (name or YAML path)")
    max_steps: int = field(1500, "steps per episode (thesis: 1,500)")
    episodes: int = field(1000, "training episodes (thesis: 1,000)")
    collision_penalty: float = field(-500.0, "reward of a collision within 2 m of the person (r_att)")
    k_crash: float = field(100.0, "r_nav's collision penalty, beyond 2 m of the person (Table 3.1: 100)")
    k_attr: float = field(100.0, "r_nav's attractive constant: progress toward the person per metre (Table 3.1: 100)")
    eps_start: float = field(1.0, "Double DQN: ε at the start (Alg. 5.1 line 20)")
    eps_end: float = field(0.05, "Double DQN: final ε")
    eps_decay: float = field(0.3, "Double DQN: share of the run's env steps over which ε decays")
    target_update_every: int = field(1000, "Double DQN: updates between target-network copies (C)")
    dqn_loss: str = field("mse", "Double DQN loss: mse (Alg. 5.1 line 28) | huber")
    person_clip: float | None = field(8.0, "m: the learner's observation shows the person at most this far, same "
                                      "direction (none: unclipped)")
    attend_within: float | None = field(None, "m, meta-agent only: the attending policies' domain — admissible only "
                                        "this near the person (none: anywhere, the thesis)")
    nav_beyond: float | None = field(None, "m, meta-agent only: the navigation policy's domain — admissible only this "
                                     "far from the person (none: anywhere, the thesis)")
    own_side_within: float | None = field(None, "m, meta-agent only: this near the person only the attending policy "
                                          "of the side the robot is on is admissible (none: either side, the thesis)")
    pedestrians: int = field(0, "APF pedestrians added to every world at each episode's start (thesis ch. 6.2)")
    shield: float | None = field(None, "s: the safety shield checks every executed command's roll-out over this "
                                       "horizon and replaces an unsafe one (none: none, the thesis; docs/attending.md)")
    intrusion_penalty: float = field(0.0, "reward per step inside a non-target person's personal space (≤ 0; "
                                          "0: none, the thesis)")
    init_meta: str | None = field(None, "meta-agent only: start from this run's meta-agent (its best.pt, else "
                                        "policy.pt): transfer (thesis ch. 6.2); none: from scratch")
    net: str = field("cnn", "laser encoder of the meta-agent and the SAC baselines: cnn (Fig. 4.3) | sectors | "
                            "no-laser (meta-agent only: it reads the person, the previous action and α; the "
                            "sub-policies see the obstacles)")
    laser_sectors: int = field(30, "net sectors: how many sectors")
    laser_cover: str = field("all", "net cnn: the beams the CNN reads: all (padded with free space, mirror-"
                                    "symmetric) | stride (the last 6 of 662 unread, as runs made before this field; "
                                    "other nets record stride)")
    eval_every: int = field(0, "episodes between evaluation rounds (0: never)")
    eval_episodes: int = field(16, "episodes per evaluation round")

    def __post_init__(self) -> None:
        _check_laser_cover(self)
        if self.method not in FOLLOW_METHODS:
            raise ValueError(f"config field 'method'={self.method!r}: unknown. Fix: use one of {list(FOLLOW_METHODS)}.")
        if not self.collision_penalty <= 0:
            raise ValueError(f"config field 'collision_penalty'={self.collision_penalty}: a penalty must be ≤ 0. "
                             "Fix: use e.g. -500.")
        if not self.k_crash >= 0:
            raise ValueError(f"config field 'k_crash'={self.k_crash}: must be ≥ 0. Fix: use 100 (Table 3.1).")
        if not self.k_attr >= 0:
            raise ValueError(f"config field 'k_attr'={self.k_attr}: must be ≥ 0. Fix: use 100 (Table 3.1).")
        if self.person_clip is not None and not self.person_clip > 0:
            raise ValueError(f"config field 'person_clip'={self.person_clip}: must be > 0 m (or none: unclipped). "
                             "Fix: use 8.")
        if self.attend_within is not None and not self.attend_within > 0:
            raise ValueError(f"config field 'attend_within'={self.attend_within}: must be > 0 m (or none). Fix: use 4.")
        if not (isinstance(self.pedestrians, int) and self.pedestrians >= 0):
            raise ValueError(f"config field 'pedestrians'={self.pedestrians!r}: must be a whole number ≥ 0. Fix: e.g. 6.")
        if not self.intrusion_penalty <= 0:
            raise ValueError(f"config field 'intrusion_penalty'={self.intrusion_penalty}: a penalty must be ≤ 0. "
                             "Fix: use e.g. -5, or 0 (none).")
        if self.shield is not None and not (isinstance(self.shield, (int, float)) and self.shield > 0):
            raise ValueError(f"config field 'shield'={self.shield}: must be > 0 s (or none). Fix: use e.g. 1.5.")
        if self.init_meta is not None and not self.meta:
            raise ValueError(f"config field 'init_meta' with method {self.method!r}: only a meta-agent starts from one. "
                             "Fix: drop --init-meta.")
        if self.nav_beyond is not None and not self.nav_beyond > 0:
            raise ValueError(f"config field 'nav_beyond'={self.nav_beyond}: must be > 0 m (or none). Fix: use 2.")
        if None not in (self.attend_within, self.nav_beyond) and self.nav_beyond > self.attend_within:
            raise ValueError(f"config fields nav_beyond={self.nav_beyond} > attend_within={self.attend_within}: the "
                             "distances between them would have no policy. Fix: nav_beyond ≤ attend_within.")
        if self.own_side_within is not None and not self.own_side_within > 0:
            raise ValueError(f"config field 'own_side_within'={self.own_side_within}: must be > 0 m (or none). "
                             "Fix: use 2.")
        for name in ("attend_within", "nav_beyond", "own_side_within"):
            if getattr(self, name) is not None and not self.meta:
                raise ValueError(f"config field '{name}' with method {self.method!r}: only the meta-agent chooses "
                                 f"policies. Fix: drop --{name.replace('_', '-')}.")
        if not 0.0 <= self.eps_end <= self.eps_start <= 1.0:
            raise ValueError(f"config fields eps_start={self.eps_start}, eps_end={self.eps_end}: need "
                             "0 ≤ eps_end ≤ eps_start ≤ 1. Fix: use 1.0 and 0.05.")
        if not 0.0 < self.eps_decay <= 1.0:
            raise ValueError(f"config field 'eps_decay'={self.eps_decay}: must be in (0, 1]. Fix: use 0.3.")
        if self.target_update_every < 1:
            raise ValueError(f"config field 'target_update_every'={self.target_update_every}: must be ≥ 1.")
        if self.dqn_loss not in ("huber", "mse"):
            raise ValueError(f"config field 'dqn_loss'={self.dqn_loss!r}: unknown. Fix: use huber or mse.")
        if self.net not in ("cnn", "sectors", "no-laser"):
            raise ValueError(f"config field 'net'={self.net!r}: unknown. Fix: use cnn, sectors or no-laser.")
        if self.net == "no-laser" and self.method not in ("proposed", "full", "half"):
            raise ValueError(f"config field 'net'='no-laser' with method {self.method!r}: a SAC baseline drives the robot "
                             "itself and must read the laser. Fix: use --net cnn or --net sectors.")
        _check_common(self)

    @property
    def meta(self) -> bool:
        """The Double-DQN meta-agent (not a SAC baseline)."""
        return self.method in ("proposed", "full", "half")


def _check_laser_cover(cfg) -> None:
    """``laser_cover`` is read by the CNN only: other nets record ``stride``, the layout their runs
    made before the field had, so those runs stay valid."""
    if cfg.net != "cnn":
        object.__setattr__(cfg, "laser_cover", "stride")
    if cfg.laser_cover not in ("all", "stride"):
        raise ValueError(f"config field 'laser_cover'={cfg.laser_cover!r}: unknown. Fix: use all or stride.")


def _check_common(cfg) -> None:
    # every number finite: NaN compares false with every bound (a NaN time limit was "no limit")
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"config field '{f.name}'={v}: must be a finite number. Fix: give a number"
                             + (" or none" if "None" in str(f.type) else "") + ".")
    if cfg.time_limit is not None and not cfg.time_limit > 0:
        raise ValueError(f"config field 'time_limit'={cfg.time_limit}: must be > 0 s (or none: no limit). "
                         "Fix: e.g. --time-limit 600.")
    cores = os.cpu_count() or 1
    if cfg.threads is not None and not 1 <= cfg.threads <= cores:
        raise ValueError(f"config field 'threads'={cfg.threads}: this machine has {cores} cores. Fix: use 1 to "
                         f"{cores}, or none for all of them.")
    if not isinstance(cfg.realism, str) or not cfg.realism:
        raise ValueError(f"config field 'realism'={cfg.realism!r}: must be a profile name or a file. Fix: use ideal, "
                         "gazebo or a YAML path.")
    from alongside.sim.realism import realism_fields

    try:
        realism_fields(cfg.realism)
    except ValueError as exc:
        raise ValueError(f"config field 'realism': {exc}") from None
    if cfg.algo not in ("sac-v1", "sac-v2"):
        raise ValueError(f"config field 'algo'={cfg.algo!r}: unknown. Fix: use sac-v1 or sac-v2.")
    if cfg.schedule not in ("episode", "steps"):
        raise ValueError(f"config field 'schedule'={cfg.schedule!r}: unknown. Fix: use episode or steps.")
    if not isinstance(cfg.n_step, int) or isinstance(cfg.n_step, bool):
        raise ValueError(f"config field 'n_step'={cfg.n_step!r}: must be a whole number. Fix: use 1 (one-step) or e.g. 3.")
    for name in ("episodes", "num_envs", "max_steps", "hidden", "batch_size", "buffer_size", "update_every", "eval_episodes",
                 "n_step"):
        if not getattr(cfg, name) >= 1:
            raise ValueError(f"config field '{name}'={getattr(cfg, name)}: must be ≥ 1.")
    for name in ("lr", "utd", "alpha", "checkpoint_every"):
        if not getattr(cfg, name) > 0:
            raise ValueError(f"config field '{name}'={getattr(cfg, name)}: must be > 0.")
    if not 0 < cfg.gamma <= 1 or not 0 < cfg.tau <= 1:
        raise ValueError("config fields 'gamma' and 'tau' must be in (0, 1].")
    if cfg.learning_starts < 0 or cfg.eval_every < 0:
        raise ValueError("config fields 'learning_starts' and 'eval_every' must be ≥ 0.")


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


FOLLOW_PRESETS: dict[str, FollowTrainConfig] = {
    # The thesis' setting: 1,000 episodes of 1,500 steps.
    "follow-thesis": FollowTrainConfig(episodes=1000, max_steps=1500),
    # Minutes on a laptop (docs/following.md): the thesis' 1,000 episodes at 600 steps over 16
    # worlds; the nearest range of 30 sectors instead of the CNN; the squared TD error (Alg. 5.1;
    # the Huber loss's unit slope made −100 and −500 the same signal); a collision costing −500
    # anywhere and 10 per metre of progress, so that reaching a side safely is worth more than
    # getting near fast; the best round on selection starts kept as best.pt; the sub-policies'
    # domains (attending within 4 m of the person, navigation beyond 2 m, within 2 m only the
    # attending policy of the robot's side: docs/following.md).
    "follow-quick": FollowTrainConfig(episodes=1000, max_steps=600, num_envs=16, utd=0.125, learning_starts=5_000,
                                      net="sectors", dqn_loss="mse", k_crash=500.0, k_attr=10.0, eval_every=50,
                                      eval_episodes=64, attend_within=4.0, nav_beyond=2.0, own_side_within=2.0),
}


# Fields added after runs were saved whose default for new runs differs from what those runs had:
# a saved config without the field gets this value (it describes the run as it was trained).
LEGACY: dict[str, Any] = {"laser_cover": "stride"}


def with_legacy(data: dict[str, Any], cls: type) -> dict[str, Any]:
    """A saved config's fields with ``LEGACY`` values for the fields it lacks."""
    names = {f.name for f in dataclasses.fields(cls)}
    return {**{k: v for k, v in LEGACY.items() if k in names and k not in data}, **data}


def config_from_json(path: str | Path, cls: type = NavTrainConfig) -> Any:
    """Load a config saved by a run, with a clear error for unknown or bad fields."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc}). Fix: restore the file from the run or start a new run.") from exc
    if not isinstance(data, dict):
        raise ValueError(f"{path}: holds {type(data).__name__}, not the run's settings (a mapping of fields). "
                         "Fix: restore the file from the run, or start a new run in another --out.")
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ValueError(f"{path}: unknown config field(s) {unknown}. Fix: remove them (known: {sorted(names)}).")
    try:
        return cls(**with_legacy(data, cls))
    except TypeError as exc:
        raise ValueError(f"{path}: {exc}. Fix: restore the file from the run, or start a new run.") from None


class _NoneGiven:
    """``--field none`` on the command line: the field set to None, which "option not given"
    (None in the parsed namespace) must not be confused with."""

    def __repr__(self) -> str:
        return "none"


NONE = _NoneGiven()


def _parse_optional(kind: type, optional: bool):
    def parse(text: str):
        if text.strip().lower() in ("none", ""):
            if not optional:
                raise argparse.ArgumentTypeError("this option needs a value (none is not one of its choices)")
            return NONE
        try:
            return kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {'an integer' if kind is int else 'a number' if kind is float else 'valid'}") from None

    return parse


def _parse_bool(text: str) -> bool:
    t = text.strip().lower()
    if t in ("1", "true", "yes", "on"):
        return True
    if t in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"{text!r} is not a yes/no value (use true or false)")


def add_config_arguments(parser, cls: type = NavTrainConfig, skip: tuple[str, ...] = (), preset: Any = None,
                         preset_name: str | None = None) -> None:
    """One ``--name`` option per config field, default None (= keep the preset's value); the
    help shows the value of ``preset`` (the subcommand's default preset), which is what a run
    gets when the option is left out."""
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        doc = f.metadata.get("help", "")
        flag = "--" + f.name.replace("_", "-")
        value = getattr(preset, f.name) if preset is not None else f.default
        shown = f"{preset_name} uses: {_show(value)}" if preset_name else f"default: {_show(value)}"
        if isinstance(f.default, bool):
            parser.add_argument(flag, type=_parse_bool, default=None, metavar="BOOL", help=f"{doc} ({shown})")
            continue
        kind = {int: int, float: float}.get(type(f.default), str)
        if f.type in ("int | None",):
            kind = int
        elif f.type in ("float | None",):
            kind = float
        parser.add_argument(flag, type=_parse_optional(kind, "None" in str(f.type)), default=None,
                            help=f"{doc} ({shown})")


def _show(value: Any) -> str:
    return "none" if value is None else str(value)


def config_from_args(args, base: Any) -> Any:
    """The base config with every option given on the command line applied (``--x none``:
    the field set to None)."""
    changes = {f.name: (None if getattr(args, f.name) is NONE else getattr(args, f.name))
               for f in dataclasses.fields(base) if getattr(args, f.name, None) is not None}
    return dataclasses.replace(base, **changes)
