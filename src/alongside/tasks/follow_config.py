"""The following task's config and presets (thesis ch. 5), and its env parameters."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path


from alongside.envs.attending import AttendParams
from alongside.envs.navigation import NavParams
from alongside.integration.following import FollowParams
from alongside.integration.visibility import TARGET_OBS
from alongside.sim.robots import load_robot
from alongside.training.checkpoint import load_checkpoint
from alongside.training.config import LearnerConfig, check_common, check_laser_cover, check_robot, field
from alongside.training.policies import checkpoint_config
from alongside.tasks.nav import NavTrainConfig, nav_params
from alongside.tasks.policy_sets import check_run, resolve_run

__all__ = ["FollowTrainConfig", "FOLLOW_METHODS", "META_LAYOUTS", "FOLLOW_PRESETS", "follow_params", "nav_config", "check_no_waypoint"]



# Table 5.2's methods: the meta-agent with the proposed, full or half smoothing, and SAC trained
# on the following task itself (attending mode: with α; navigation mode: without; transfer: the
# navigation policy's weights and observation as the start).
FOLLOW_METHODS = ("proposed", "full", "half", "sac-attending", "sac-navigation", "sac-transfer")
# how a learner's network reads an observation with the sighting's values (FollowTrainConfig.meta_layout)
META_LAYOUTS = ("union", "shifted")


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
    pedestrians: int = field(0, "pedestrians added to every world at each episode's start (thesis ch. 6.2)")
    pedestrian_kind: str = field("apf", "the pedestrians' model: apf (thesis Eq. 6.1-6.3), sfm (social force) or orca "
                                        "(docs/simulator.md)")
    pedestrian_yields: float = field(1.0, "share of the pedestrians who avoid the robot, in [0, 1] (the rest ignore it)")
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
    eval_map: str | None = field(None, "map of the evaluation rounds that choose best.pt (none: the training map); "
                                       "e.g. suite:field-select, scenes apart from training and validation")
    target_obs: str = field("oracle", "what the follower knows of the person: oracle (always, the thesis' setting) | "
                                      "visible (only in the laser's line of sight, else where it last saw him)")
    meta_layout: str = field("union", "target_obs visible: how the meta-agent's (or a SAC baseline's) network reads "
                                      "its observation: union (the 662 beams, then the union state's 5 values, τ and "
                                      "his last seen velocity) | shifted (runs made before this field: 665 values read "
                                      "as beams, the person among them, and the domains read from the previous ω and "
                                      "α); target_obs oracle records union")
    predict_horizon: float = field(2.0, "s, target_obs visible: the belief runs on at his last seen velocity this long "
                                        "past a sighting (Follow-Bench's baselines: 2.0)")
    hidden_nav: float | None = field(None, "s, target_obs visible, a meta-agent: out of sight this long, navigation "
                                           "acts toward a planner's path to the belief, whatever was chosen (none: "
                                           "off; docs/following.md)")
    shield_clear: float | None = field(None, "m, with a shield: it forgets a remembered return once the current scan "
                                             "sees this far past it, so people who walked on leave no phantom trail "
                                             "(none: kept while remembered; docs/following.md)")
    shield_person: float | None = field(None, "s, with a shield: the person followed is checked over this longer "
                                              "horizon than the returns, to give way to him in time (none: the "
                                              "shield's; docs/following.md)")
    shield_spread: float | None = field(None, "m per m walked, with a shield: the person's margin grows by this share "
                                              "of the way he walks over the roll-out, for a person who turns off the "
                                              "line it predicts (none: the same margin; docs/following.md)")
    side_widen: float | None = field(None, "m, a meta-agent with robust attending: beside a walking person its spots "
                                           "lie up to this much further out, 1 m per m/s of his speed beyond 0.5 "
                                           "(none: the thesis' spots; docs/following.md)")

    def __post_init__(self) -> None:
        check_laser_cover(self)
        if self.target_obs not in TARGET_OBS:
            raise ValueError(f"config field 'target_obs'={self.target_obs!r}: unknown. Fix: use one of "
                             f"{', '.join(TARGET_OBS)}.")
        if self.target_obs != "visible":  # no sighting values: the two layouts are one
            object.__setattr__(self, "meta_layout", "union")
        if self.meta_layout not in META_LAYOUTS:
            raise ValueError(f"config field 'meta_layout'={self.meta_layout!r}: unknown. Fix: use union (or shifted, "
                             "for a run made before the field).")
        if self.hidden_nav is not None and (self.target_obs != "visible" or not self.meta):
            raise ValueError(f"config field 'hidden_nav'={self.hidden_nav}: acts for a meta-agent on a person out of "
                             "sight (target_obs visible). Fix: set target_obs: visible, or drop hidden_nav.")
        if self.shield_clear is not None and not (self.shield is not None and self.shield_clear > 0):
            raise ValueError(f"config field 'shield_clear'={self.shield_clear}: forgets what the shield remembers, "
                             "a distance > 0 m with a shield. Fix: set shield (e.g. 1.5) and shield_clear (e.g. 0.3), "
                             "or drop shield_clear.")
        if self.shield_person is not None and not (self.shield is not None and self.shield_person >= self.shield):
            raise ValueError(f"config field 'shield_person'={self.shield_person}: the person's horizon of a shield, at "
                             f"least its own ({self.shield} s). Fix: set shield (e.g. 1.5) and shield_person (e.g. "
                             "2.5), or drop shield_person.")
        if self.shield_spread is not None and not (self.shield is not None and 0.0 < self.shield_spread <= 1.0):
            raise ValueError(f"config field 'shield_spread'={self.shield_spread}: the growth of the person's margin in "
                             "a shield, a share in (0, 1]. Fix: set shield (e.g. 1.5) and shield_spread (e.g. 0.25), "
                             "or drop shield_spread.")
        if self.side_widen is not None and not (self.meta and self.side_widen > 0):
            raise ValueError(f"config field 'side_widen'={self.side_widen}: widens a meta-agent's attending spots, a "
                             "distance > 0 m. Fix: use a meta-agent's method (proposed/full/half) and e.g. 0.8, or drop "
                             "side_widen.")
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
        if self.pedestrian_kind not in ("apf", "sfm", "orca"):
            raise ValueError(f"config field 'pedestrian_kind'={self.pedestrian_kind!r}: unknown. Fix: use apf, sfm or orca.")
        if not 0.0 <= self.pedestrian_yields <= 1.0:
            raise ValueError(f"config field 'pedestrian_yields'={self.pedestrian_yields}: must be in [0, 1]. Fix: e.g. 0.8.")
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
        check_common(self)

    @property
    def meta(self) -> bool:
        """The Double-DQN meta-agent (not a SAC baseline)."""
        return self.method in ("proposed", "full", "half")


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


def follow_params(cfg: FollowTrainConfig, nav_cfg: NavTrainConfig | None = None) -> FollowParams:
    """Env parameters of a following run (method → interface, smoothing, observation), for its
    robot (``FollowParams.for_robot``: the profile's action range and footprint). ``nav_cfg``:
    the navigation run's config, which sac-transfer takes its observation and velocity range
    from (so the transferred actor keeps its meaning)."""
    robot = load_robot(cfg.robot)
    base = dict(max_steps=cfg.max_steps, collision_penalty=cfg.collision_penalty, k_crash=cfg.k_crash,
                person_clip=cfg.person_clip, nav=NavParams.for_robot(robot, k_attr=cfg.k_attr),
                pedestrians=cfg.pedestrians, pedestrian_kind=cfg.pedestrian_kind,
                pedestrian_yields=cfg.pedestrian_yields, intrusion_penalty=cfg.intrusion_penalty,
                target_obs=cfg.target_obs, predict_horizon=cfg.predict_horizon, hidden_nav=cfg.hidden_nav,
                side_widen=cfg.side_widen,
                attend=AttendParams.for_robot(robot, side="both", shield=cfg.shield, shield_clear=cfg.shield_clear,
                                            shield_person=cfg.shield_person, shield_spread=cfg.shield_spread))
    if cfg.meta:
        return FollowParams.for_robot(robot, interface="discrete", smoothing=cfg.method, attend_within=cfg.attend_within,
                                      nav_beyond=cfg.nav_beyond, own_side_within=cfg.own_side_within, **base)
    mode = {"sac-attending": "attending", "sac-navigation": "navigation", "sac-transfer": "sectors"}[cfg.method]
    if cfg.method == "sac-transfer":
        nav_cfg = nav_cfg if nav_cfg is not None else nav_config(cfg)
        base["nav"] = dataclasses.replace(nav_params(nav_cfg), k_attr=cfg.k_attr)
        b = base["nav"].speed_range(nav_cfg.to or nav_cfg.speed).as_array()
        return FollowParams.for_robot(robot, interface="continuous", obs_mode=mode, v_min=float(b[0]),
                                      v_max=float(b[1]), w_min=float(b[2]), w_max=float(b[3]), **base)
    return FollowParams.for_robot(robot, interface="continuous", obs_mode=mode, **base)


def nav_config(cfg: FollowTrainConfig) -> NavTrainConfig:
    path = resolve_run(cfg.nav, "nav")
    check_run(path, "nav", "--nav")
    nav_cfg = checkpoint_config(load_checkpoint(path / "policy.pt"), NavTrainConfig, path / "policy.pt")
    check_robot(f"--nav {path}", nav_cfg.robot, cfg.robot, f"give a navigation run trained with --robot {cfg.robot}")
    check_no_waypoint(nav_cfg, path)
    return nav_cfg


def check_no_waypoint(nav_cfg: NavTrainConfig, path: Path) -> None:
    if nav_cfg.obs_waypoint is not None:
        raise ValueError(f"--nav {path}: its policy reads a path waypoint (config field 'obs_waypoint'="
                         f"{nav_cfg.obs_waypoint}), which following does not compute. Fix: give a navigation run "
                         "trained without it (the nav-quick preset, say).")
