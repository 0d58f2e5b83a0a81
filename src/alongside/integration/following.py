"""Person following (thesis ch. 5.2.2): navigate to the person among obstacles, then walk at his
left or right side.

The world is a map with a target person (``follow``: 16 m room, person at rest; ``corridor``: a
narrow corridor, the person walks). The state is the union of the navigation and attending
states (Eq. 5.6), laid out as the attending observation; the reward is the attending reward
within ξ = 2 m of the person and the navigation reward, with the person as the goal, beyond it
(Eq. 5.8). Two action interfaces:

- ``interface="discrete"``: ``Discrete(3)``, the meta-agent's choice of a frozen sub-policy
  (0 left attending, 1 navigation, 2 right attending), turned into (v, ω) by the
  :class:`~alongside.integration.generator.ActionGenerator` (needs ``policies``);
- ``interface="continuous"``: ``Box(-1, 1, (2,))`` mapped to the following range (Table 5.1),
  for the SAC baselines, with the observation in ``obs_mode`` "attending" (the union state),
  "navigation" (without α) or "sectors" (the navigation policy's own 14 values, for transfer).

What the follower is told of the person is ``target_obs``: "oracle" (the thesis) his pose at
every step; "visible" his pose only while he is in line of sight (``integration.visibility``),
else the prediction from the last sighting. The rewards and metrics read his true pose; the
episode's Follow-Bench metrics come from ``integration.field_metrics``.

The task is the attending task (spots, α, starts with clearance, the union observation) in
another world with another reward and action; ``self.params`` stays the attending parameters
the inherited geometry reads, ``self.follow`` holds the following ones.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from alongside import sim
from alongside.envs.attending import (ATTEND_EPISODE_KEYS, AttendingTask, AttendParams, spot_positions, straight_carrot,
                                      to_frame, wrap_angle)
from alongside.envs.core import BatchVectorEnv, SingleEnv, scale_action, world_diagonal
from alongside.envs.navigation import WAYPOINT_MARGIN, GoalFields, NavParams, apf_potential, sector_means
from alongside.integration.generator import (LEFT, NAV, RIGHT, SMOOTHING_VARIANTS, ActionGenerator, GeneratorParams,
                                             SubPolicies, clip_person, side_widening, sigma_nav)
from alongside.integration.field_metrics import (FIELD_KEYS, FieldMetrics, bench_circle, episode_result, lost_limit,
                                                 record_step)
from alongside.integration.hidden_nav import HiddenNav
from alongside.integration.visibility import TARGET_OBS, TAU_CAP, VEL_CAP, Sighting, line_of_sight, sight_scan
from alongside.sim.field import FieldScene
from alongside.sim.maps import MapSpec
from alongside.sim.procgen import CrowdParams

__all__ = ["INTERFACES", "OBS_MODES", "FOLLOW_EPISODE_KEYS", "FollowParams", "FollowingTask", "FollowingEnv",
           "FollowingVectorEnv"]

INTERFACES = ("discrete", "continuous")
OBS_MODES = ("attending", "navigation", "sectors")
CARROTS = ("planner", "straight")

# The earlier names of six field metrics (docs/following.md, "Field metrics"), reported beside
# the new ones with the same values until every reader has moved: new name → earlier name.
LEGACY_KEYS = {"sr": "fb_success", "tvr": "fb_visibility", "tint": "fb_gap_in_range", "tinp": "fb_other_close",
               "max_lost_s": "fb_max_lost_s", "jerk": "mean_jerk"}

# info["episode"] of the following task: the attending keys and these (docs/following.md).
FOLLOW_EPISODE_KEYS = ATTEND_EPISODE_KEYS + (
    "collision_obstacle", "reached", "time_at_spot", "held", "reached_and_held", "min_d_person", "min_gap",
    "choice_left", "choice_nav", "choice_right", "hit_other", "intrusions", "intrusions_per_min", "min_gap_other",
) + FIELD_KEYS + tuple(LEGACY_KEYS.values())


@dataclass(frozen=True)
class FollowParams:
    """Person-following task parameters (thesis ch. 5.2.2, 5.3; Table 5.1)."""

    interface: str = "discrete"  # "discrete": Discrete(3) through the action generator | "continuous": (v, ω)
    obs_mode: str = "attending"  # continuous: "attending" (667) | "navigation" (666, no α) | "sectors" (14)
    smoothing: str = "proposed"  # discrete: the generator's variant "proposed" | "full" | "half" (Table 5.2)
    xi: float = 2.0  # m, ξ: r_att within it, r_nav beyond (Eq. 5.8); the generator smooths within it (Fig. 5.3)
    max_steps: int = 1500  # N, steps per episode (thesis §5.3.1)
    collision_penalty: float = -500.0  # r_att of a collision or of hitting the person (within ξ)
    k_crash: float = 100.0  # r_nav's collision penalty (−k_crash, beyond ξ; Table 3.1)
    v_min: float = -0.75  # m/s, continuous action −1 (Table 5.1: the following range)
    v_max: float = 0.75  # m/s, continuous action +1
    w_min: float = -1.2  # rad/s
    w_max: float = 1.2  # rad/s
    hold_radius: float = 0.5  # m: "holding a side" means within this of the left or right spot ...
    hold_share: float = 0.75  # ... for at least this share of the time after first reaching a spot
    gap_range: tuple[float, float] = (0.45, 1.2)  # m, Follow-Bench's TinT zone: the gap to the target (edge to edge)
    other_close: float = 0.45  # m, Follow-Bench's TinP: another person closer than this (edge to edge)
    personal_space: float = 0.5  # m: an intrusion is the robot coming this near a non-target person (edge to edge)
    # what the follower is told of the target (docs/following.md, "Line of sight"): "oracle" his
    # pose at every step (the thesis); "visible" his pose while he is in line of sight, else the
    # prediction from the last sighting, and the observation appends τ and his last seen velocity
    target_obs: str = "oracle"
    sight_range: float = 5.0  # m: he is seen only this near the laser (Follow-Bench's lidar range), in its 220° view
    predict_horizon: float = 2.0  # s: the belief runs on at his last seen velocity this long past a sighting
    hidden_nav: float | None = None  # s out of sight: then navigation round the walls (integration.hidden_nav; None: off)
    side_widen: float | None = None  # m: beside a walking person the spots lie up to this further out (GeneratorParams)
    visibility_tol: float = 0.01  # m: a beam sees him where its range is at least its entry into his disc less this
    # m: the agent's own observation shows the person at most this far, in the same direction (None: as far as
    # he is): training rooms put him a few metres off, and one 20 m down a corridor no agent there has seen (σ_nav clips alike)
    person_clip: float | None = 8.0
    # m: the sub-policies' domains (GeneratorParams.attend_within, nav_beyond; None: any policy
    # anywhere, the thesis): attending only this near the person, navigation only this far
    attend_within: float | None = None
    nav_beyond: float | None = None
    # m: this near the person only the attending policy of the robot's side (GeneratorParams.own_side_within)
    own_side_within: float | None = None
    # pedestrians added to every world at each episode's start: how many (alongside.sim.crowd.CrowdParams
    # draws them; 0: none), their kind (apf: thesis ch. 6.2; sfm: social force; orca) and the share
    # of them who avoid the robot (the rest walk as if it were not there)
    pedestrians: int = 0
    pedestrian_kind: str = "apf"
    pedestrian_yields: float = 1.0
    # reward per step the robot spends inside a non-target person's personal space (≤ 0; 0: none,
    # the thesis): trades the spot for the others' room among moving people
    intrusion_penalty: float = 0.0
    # the attending reward (side "both": either spot), spots, collision range, starts and step
    attend: AttendParams = field(default_factory=lambda: AttendParams(side="both"))
    nav: NavParams = field(default_factory=NavParams)  # r_nav's APF constants (Table 3.1)
    # where robust sub-policies' waypoints come from (SubPolicies.extras): "planner", a grid
    # planner on the map (as they trained); "straight", the straight line to the spot or the
    # person, as a deployed robot without a map computes them (alongside.deploy.core.DeployExtras)
    carrot: str = "planner"
    k1: tuple[float, float] = (0.3, 0.1)  # the generator's K1 (Eq. 5.11)
    k2: tuple[float, float] = (0.7, 0.9)  # and K2

    def __post_init__(self) -> None:
        if self.interface not in INTERFACES:
            raise ValueError(f"FollowParams.interface={self.interface!r}: unknown. Fix: use one of {list(INTERFACES)}.")
        if self.obs_mode not in OBS_MODES:
            raise ValueError(f"FollowParams.obs_mode={self.obs_mode!r}: unknown. Fix: use one of {list(OBS_MODES)}.")
        if self.interface == "discrete" and self.obs_mode != "attending":
            raise ValueError("FollowParams: the discrete interface observes the union state (obs_mode 'attending'). "
                             "Fix: drop obs_mode, or use interface='continuous'.")
        if self.smoothing not in SMOOTHING_VARIANTS:
            raise ValueError(f"FollowParams.smoothing={self.smoothing!r}: unknown. Fix: use one of "
                             f"{list(SMOOTHING_VARIANTS)}.")
        if self.target_obs not in TARGET_OBS:
            raise ValueError(f"FollowParams.target_obs={self.target_obs!r}: unknown. Fix: use one of {list(TARGET_OBS)}.")
        if not (np.isfinite(self.predict_horizon) and self.predict_horizon >= 0):
            raise ValueError(f"FollowParams.predict_horizon={self.predict_horizon}: must be ≥ 0 s. Fix: use 2.0.")
        if self.hidden_nav is not None and not (np.isfinite(self.hidden_nav) and self.hidden_nav >= 0):
            raise ValueError(f"FollowParams.hidden_nav={self.hidden_nav}: must be ≥ 0 s or None. Fix: e.g. 0.5.")
        if self.carrot not in CARROTS:
            raise ValueError(f"FollowParams.carrot={self.carrot!r}: unknown. Fix: use one of {list(CARROTS)}.")
        _ = self.generator  # validates k1, k2, xi
        if self.person_clip is not None and not (np.isfinite(self.person_clip) and self.person_clip > 0):
            raise ValueError(f"FollowParams.person_clip={self.person_clip}: must be a distance > 0 m or None. "
                             "Fix: use 8.0.")
        for name in ("attend_within", "nav_beyond", "own_side_within"):  # the meta-agent reads them off its clipped view
            v = getattr(self, name)
            if v is not None and self.person_clip is not None and v > self.person_clip:
                raise ValueError(f"FollowParams.{name}={v} > person_clip={self.person_clip}: the meta-agent's view "
                                 "never shows the person farther than person_clip. Fix: lower it, or raise person_clip.")
        if not (isinstance(self.pedestrians, (int, np.integer)) and self.pedestrians >= 0):
            raise ValueError(f"FollowParams.pedestrians={self.pedestrians!r}: must be a whole number ≥ 0. Fix: e.g. 6.")
        for name in ("xi", "max_steps", "k_crash", "hold_radius", "visibility_tol", "other_close", "personal_space",
                     "sight_range"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"FollowParams.{name}={v}: must be finite and > 0.")
        if not (np.isfinite(self.intrusion_penalty) and self.intrusion_penalty <= 0):
            raise ValueError(f"FollowParams.intrusion_penalty={self.intrusion_penalty}: a penalty must be ≤ 0. "
                             "Fix: use e.g. -5, or 0.")
        if not (np.isfinite(self.collision_penalty) and self.collision_penalty <= 0):
            raise ValueError(f"FollowParams.collision_penalty={self.collision_penalty}: a penalty must be ≤ 0. "
                             "Fix: use e.g. -500.")
        if not 0.0 < self.hold_share <= 1.0:
            raise ValueError(f"FollowParams.hold_share={self.hold_share}: must be in (0, 1]. Fix: use 0.75.")
        if not (self.v_min < self.v_max and self.w_min < self.w_max):
            raise ValueError("FollowParams: need v_min < v_max and w_min < w_max. Fix: use v [-0.75, 0.75], "
                             "ω [-1.2, 1.2].")
        if not 0 <= self.gap_range[0] < self.gap_range[1]:
            raise ValueError(f"FollowParams.gap_range={self.gap_range}: need 0 ≤ low < high (m). Fix: (0.45, 1.2).")
        if not isinstance(self.attend, AttendParams) or not isinstance(self.nav, NavParams):
            raise ValueError("FollowParams: 'attend' must be an AttendParams and 'nav' a NavParams.")

    @classmethod
    def for_robot(cls, robot, **overrides) -> "FollowParams":
        """The parameters for a robot profile (``alongside.sim.robots.load_robot``): its action
        range for the continuous interface and every executed command, and the attending and
        navigation parameters for it (``AttendParams.for_robot``, ``NavParams.for_robot``);
        ``overrides`` may set ``attend`` and ``nav`` (then taken as they are)."""
        v_min, v_max, w_min, w_max = (float(x) for x in robot.bounds)
        return cls(**{"v_min": v_min, "v_max": v_max, "w_min": w_min, "w_max": w_max,
                      "attend": AttendParams.for_robot(robot, side="both"), "nav": NavParams.for_robot(robot),
                      **overrides})

    @property
    def generator(self) -> GeneratorParams:
        return GeneratorParams(variant=self.smoothing, k1=tuple(self.k1), k2=tuple(self.k2), xi=self.xi,
                               attend_within=self.attend_within, nav_beyond=self.nav_beyond,
                               own_side_within=self.own_side_within, side_widen=self.side_widen)

    @property
    def bounds(self) -> np.ndarray:
        """(v_min, v_max, ω_min, ω_max) of the continuous interface and of every executed command."""
        return np.array([self.v_min, self.v_max, self.w_min, self.w_max])


class FollowingTask(AttendingTask):
    """B person-following worlds. See ``FollowingEnv`` for the spaces, rewards and episode ends."""

    room_task = "follow"

    def __init__(self, num_worlds: int = 1, map: str | MapSpec = "follow", params: FollowParams | None = None,
                 policies: SubPolicies | None = None, sim_params: sim.SimParams | None = None, **overrides) -> None:
        fp = params or FollowParams()
        if overrides:
            fp = FollowParams(**{**fp.__dict__, **overrides})
        self.follow = fp
        # the attending task carries the episode length, collision range and step of following
        att = dataclasses.replace(fp.attend, max_steps=fp.max_steps, collision_penalty=fp.collision_penalty,
                                  smoothing="none")
        super().__init__(num_worlds, map, att, sim_params, crowd=CrowdParams(n=fp.pedestrians, kind=fp.pedestrian_kind,
                                                                       yields=fp.pedestrian_yields))
        b = self.batch
        # what robust attending sub-policies read beyond the union state: the waypoint toward each
        # side's spot (one planner per side, goals set at the reset) and the person's velocity
        self._att_waypoint = policies.att_waypoint if policies is not None else None
        self._track = self._track or (policies is not None and policies.att_person_velocity)
        self._side_goal = np.full((2, b, 2), np.nan)
        self._side_planners = [GoalFields(self.maps, b, WAYPOINT_MARGIN) for _ in range(2)] \
            if self._att_waypoint is not None else []
        # a navigation policy that reads a planner's waypoint: toward the person where he stood at the reset
        self._nav_waypoint = policies.nav_waypoint if policies is not None else None
        self._nav_goal = np.full((b, 2), np.nan)
        self._nav_planner = GoalFields(self.maps, b, WAYPOINT_MARGIN) if self._nav_waypoint is not None else None
        if fp.interface == "discrete":
            if policies is None:
                raise ValueError("FollowingTask: the discrete interface needs the sub-policies. Fix: pass "
                                 "policies=alongside.tasks.policy_sets.load_subpolicies(...) (or use "
                                 "gym.make('alongside/Following-v0'), which loads the shipped set).")
            self.generator: ActionGenerator | None = ActionGenerator(policies, fp.generator)
            self.action_space = gym.spaces.Discrete(3)
        else:
            self.generator = None
            self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        box = self.observation_space  # the union state (attending layout, 667)
        if fp.obs_mode == "navigation":
            self.observation_space = gym.spaces.Box(box.low[:-1], box.high[:-1], dtype=np.float32)
        elif fp.obs_mode == "sectors":
            view, diag = fp.nav.view, world_diagonal(self.maps, self.rooms)
            low = np.r_[np.zeros(view.n), -diag, -diag, fp.v_min, fp.w_min].astype(np.float32)
            high = np.r_[np.full(view.n, view.l_max), diag, diag, fp.v_max, fp.w_max].astype(np.float32)
            self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        if fp.target_obs == "visible":  # then τ (s) and his last seen velocity (m/s, robot frame)
            box = self.observation_space
            self.observation_space = gym.spaces.Box(np.r_[box.low, 0.0, -VEL_CAP, -VEL_CAP].astype(np.float32),
                                                    np.r_[box.high, TAU_CAP, VEL_CAP, VEL_CAP].astype(np.float32))
        self._beam_angles = sim.beam_angles(self.sim_params.laser)
        self.sighting = Sighting(b, fp.predict_horizon)  # what the follower last saw of him
        on = fp.hidden_nav is not None and fp.target_obs == "visible" and self.generator is not None
        self._hidden_nav = HiddenNav(self.maps, b, fp.hidden_nav) if on else None  # integration.hidden_nav
        self._person_prev = np.zeros((b, 2))  # his position at the last step's end (m), for his velocity
        self._extent = np.zeros((b, 2))  # m, each world's width and height: a belief stays inside
        self.field = FieldMetrics(b)  # Follow-Bench's metrics, running
        # each world's step limit N and SR's lost limit: max_steps and ⌊N/4⌋, or on a field scene its
        # budget (FieldScene.max_steps, capped by max_steps) and lost_steps (docs/following.md)
        self.max_steps = np.full(b, fp.max_steps, np.int64)
        self.lost_steps = np.full(b, lost_limit(fp.max_steps), np.int64)
        self.potential = np.zeros(b)  # Φ of r_nav (Eq. 3.10–3.11), the person as the goal
        self.choice = np.full(b, NAV, np.int64)  # the meta-agent's last choice
        self.candidates = np.zeros((b, 3, 2))  # the sub-policies' last (v, ω)
        self._acc = {k: np.zeros(b) for k in ("t_at", "t_after", "t_held", "prev_t")}
        self._counts = np.zeros((b, 3))
        self._min_d = np.full(b, np.inf)
        self._min_other = np.full(b, np.inf)  # m, nearest edge-to-edge gap to a non-target person
        self._min_gap = np.full(b, np.inf)  # m, a footprint's nearest gap to the target (the disc's: from _min_d)
        self._bench = bench_circle(self.params.footprint, self.params.robot_radius)  # TinT's and TinP's circle
        self._intruding = np.zeros(b, bool)  # inside a non-target person's personal space now
        self._intrusions = np.zeros(b)  # times the robot entered one this episode

    # ---- geometry ---------------------------------------------------------------------------
    def d_person(self) -> np.ndarray:
        """(B,) m: d_tgt of Eq. 5.9, centre to centre."""
        return np.hypot(*(self.person_pose[:, :2] - self.state.robot.pose[:, :2]).T)

    def union_state(self) -> np.ndarray:
        """(B, 667) the union state of Eq. 5.6 (the attending observation's layout), the person
        as the follower knows him (``target_obs``): his pose, or under "visible" the belief, with
        α from his last seen heading."""
        union = AttendingTask.observe(self)
        if self.follow.target_obs == "visible":
            n = self.sim_params.laser.n_beams
            union[:, n + 4] = wrap_angle(self.sighting.heading - self.state.robot.pose[:, 2])
        return union

    def believed_xy(self) -> np.ndarray:
        """(B, 2) m, world: where the follower believes the person is: where he is ("oracle"), or
        the prediction from his last sighting ("visible"; ``Sighting.believed_xy``), inside the world."""
        if self.follow.target_obs == "oracle":
            return self.person_pose[:, :2]
        return np.clip(self.sighting.believed_xy(self.time), 0.0, self._extent)

    def believed_spots(self) -> np.ndarray:
        """(B, 2, 2) the left and the right spot of the person as the follower believes him (``side_widen``: wider)."""
        heading = self.person_pose[:, 2] if self.follow.target_obs == "oracle" else self.sighting.heading
        off = self.params.spot_offset + side_widening(self.person_velocity(), self.follow.side_widen)
        return spot_positions(self.believed_xy(), heading, off)

    def person_in_robot_frame(self) -> np.ndarray:
        """(B, 2) m: the person as the follower knows him (``believed_xy``), in the robot frame:
        what the observation, the shield and its scan memory read. The rewards and the metrics
        read his true pose."""
        return to_frame(self.believed_xy(), self.state.robot.pose)

    def person_velocity(self) -> np.ndarray:
        """(B, 2) m/s, robot frame: his tracked velocity ("oracle"), or the last seen one ("visible")."""
        if self.follow.target_obs == "oracle":
            return super().person_velocity()
        th = self.state.robot.pose[:, 2:]
        return to_frame(self.sighting.vel, np.concatenate([np.zeros_like(th), np.zeros_like(th), th], -1))

    def person_visible(self) -> np.ndarray:
        """(B,) bool: the target is in line of sight (``visibility.line_of_sight``): some beam of
        the laser's 220° first hits his disc, within ``sight_range``."""
        fp, laser = self.follow, self.sim_params.laser
        rel = to_frame(self.person_pose[:, :2], self.state.robot.pose)
        return line_of_sight(sight_scan(self), rel, self.state.humans.radius[:, 0], self._beam_angles,
                             min(fp.sight_range, laser.range_max), fp.visibility_tol)

    # ---- hooks ------------------------------------------------------------------------------
    def reset_worlds(self, worlds: np.ndarray) -> None:
        fp = self.follow
        for b in worlds:
            scene = self.base_maps[b]  # the world as drawn (pedestrians added at the reset are no part of it)
            if isinstance(scene, FieldScene):
                self.max_steps[b], self.lost_steps[b] = min(fp.max_steps, scene.max_steps), scene.lost_steps
            else:
                self.max_steps[b], self.lost_steps[b] = fp.max_steps, lost_limit(fp.max_steps)
        self._extent[worlds] = [(self.maps[b].width, self.maps[b].height) for b in worlds]
        pp = self.person_pose
        self.sighting.reset(worlds, pp[:, :2], pp[:, 2], self.time)
        if self._hidden_nav is not None:
            self._hidden_nav.reset(worlds)
        self._person_prev[worlds] = pp[worlds, :2]
        self.field.reset(worlds)
        super().reset_worlds(worlds)
        d = self.d_person()
        self.potential[worlds] = self._phi(d)[worlds]
        for a in self._acc.values():
            a[worlds] = 0.0
        self._counts[worlds] = 0.0
        self._min_d[worlds] = d[worlds]
        self._min_other[worlds] = np.inf
        self._min_gap[worlds] = np.inf if self.body is None else self.person_gap()[worlds]
        self._intruding[worlds] = False
        self._intrusions[worlds] = 0.0
        self.choice[worlds] = NAV
        self._side_goal[:, worlds] = self.spots()[worlds].transpose(1, 0, 2)
        self._nav_goal[worlds] = self.person_pose[worlds, :2]

    def subpolicy_extras(self) -> dict[str, np.ndarray] | None:
        """What robust sub-policies read beyond the union state: per attending side the planner's
        waypoint toward that side's spot (robot frame) and then the person's velocity (robot
        frame), as ``AttendingTask.observe`` lays them out; for navigation ("nav") where a
        planner's path to the person leads ``nav_waypoint`` m on (on the map without him, toward
        where he stood at the reset; a walking person: that far along the straight line to him).
        The person is as the follower knows him (``believed_spots``, ``person_velocity``).
        None where they read none."""
        gen = self.generator
        if gen is None or not gen.policies.extras:
            return None
        pose = self.state.robot.pose
        out = {}
        if self._nav_waypoint is not None:
            out["nav"] = to_frame(self.nav_waypoint(), pose).astype(np.float32)
        if not gen.policies.att_extras:
            return out
        spots, vel = self.believed_spots(), self.person_velocity()  # once per tick: both sides read them
        for k, side in enumerate(("left", "right")):
            parts = []
            if self._att_waypoint is not None:
                wp = self.carrot(spots[:, k], self._side_planners[k], self._side_goal[k], self._att_waypoint)
                parts.append(to_frame(wp, pose))
            if gen.policies.att_person_velocity:
                parts.append(vel)
            out[side] = np.concatenate(parts, -1).astype(np.float32)
        return out

    def carrot(self, target: np.ndarray, planner, goal: np.ndarray, ahead: float, field_map=None) -> np.ndarray:
        if self.follow.carrot == "straight":  # no map: the straight line, as for a walking person
            return straight_carrot(self.state.robot.pose[:, :2], target, ahead)
        return super().carrot(target, planner, goal, ahead, field_map)

    def nav_waypoint(self) -> np.ndarray:
        """(B, 2) m, world frame: the navigation sub-policy's waypoint (``subpolicy_extras``)."""
        return self.carrot(self.believed_xy(), self._nav_planner, self._nav_goal, self._nav_waypoint,
                           lambda b: self.maps[b])

    def goal_test(self) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros((self.batch, 2)), np.full(self.batch, -1.0)  # no goal ends an action

    def commands(self, actions: np.ndarray) -> np.ndarray:
        fp = self.follow
        if self.generator is None:
            return self.shielded(scale_action(np.asarray(actions, np.float64).reshape(self.batch, 2), fp.bounds),
                                 fp.bounds)
        idx = np.asarray(actions).reshape(self.batch).astype(np.int64)
        if np.any((idx < 0) | (idx > 2)):
            raise ValueError(f"FollowingTask.step: actions {np.unique(idx).tolist()}: the discrete interface takes "
                             "0 (left attending), 1 (navigation) or 2 (right attending).")
        believed, union = self.believed_xy(), self.union_state()
        d_known = np.hypot(*(believed - self.state.robot.pose[:, :2]).T)  # = d_person() under "oracle"
        hidden, nav_union = (None, None) if self._hidden_nav is None else self._hidden_nav(self, union, believed)
        cmd, self.candidates, self.choice = self.generator(union, idx, self.prev_cmd, d_known, self.subpolicy_extras(),
                                                           hidden, nav_union)
        return self.shielded(np.clip(cmd, fp.bounds[[0, 2]], fp.bounds[[1, 3]]), fp.bounds)

    def observe(self) -> np.ndarray:
        """The learner's observation (``obs_mode``), the person clipped to ``person_clip``; under
        ``target_obs="visible"`` followed by τ (s since he was last seen, at most ``TAU_CAP``) and
        his last seen velocity (m/s, robot frame)."""
        union = self.union_state()
        clip = self.follow.person_clip
        mode = self.follow.obs_mode
        if mode == "sectors":
            obs = sigma_nav(union, self.follow.nav.view, clip)
        else:
            obs = clip_person(union, clip)
            obs = obs[:, :-1] if mode == "navigation" else obs
        if self.follow.target_obs == "visible":
            obs = np.concatenate([obs, self.sighting.extra(self.time, self.state.robot.pose)], -1)
        return np.ascontiguousarray(obs, np.float32)

    def _phi(self, d_tgt: np.ndarray) -> np.ndarray:
        nav = self.follow.nav
        return apf_potential(d_tgt, sector_means(self.scan, nav.n_sectors, nav.l_max), nav)

    def evaluate(self, stalled: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        fp, p, acc = self.follow, self.params, self._acc
        self.observe_step()
        d_obs = self.nearest_range(p.eps_obs)
        crash = (d_obs < p.eps_obs) | self.state.robot.contact
        d_tgt = self.d_person()
        hit_person = self.hit_target(crash, d_tgt)
        alpha = self.alpha()
        # Eq. 5.8: the attending reward near the person, the navigation reward (progress toward
        # him, Φ_{t−1} − Φ_t) beyond; Φ is tracked at every step so that leaving ξ and coming
        # back nets nothing
        r_pos, r_ori = self.rewards(alpha)
        phi = self._phi(d_tgt)
        r_nav = self.potential - phi
        self.potential[:] = phi
        near = d_tgt < fp.xi
        reward = np.where(crash, np.where(near, fp.collision_penalty, -fp.k_crash), np.where(near, r_pos + r_ori, r_nav))
        # metrics, weighted by each step's simulated duration
        dt = self.time - acc["prev_t"]
        acc["prev_t"][:] = self.time
        d_spots = self.d_spots(spots := self.spots())
        at = self.at_spots(d_spots, alpha) & ~crash[:, None]
        self.first_at = np.where(np.isnan(self.first_at) & at, self.time[:, None], self.first_at)
        at_any = at.any(-1)
        reached = ~np.isnan(self.first_at).all(-1)
        acc["t_at"] += dt * at_any
        acc["t_after"] += dt * reached
        acc["t_held"] += dt * (reached & (d_spots.min(-1) < fp.hold_radius))
        visible = self._see(dt)
        other = self.other_gap()
        intruding = other < fp.personal_space
        if fp.intrusion_penalty:
            reward = reward + np.where(intruding & ~crash, fp.intrusion_penalty, 0.0)
        self._intrusions += intruding & ~self._intruding
        self._intruding = intruding
        self._min_other = np.minimum(self._min_other, other)
        hit_other = crash & ~hit_person & ((other + p.robot_radius < p.reach + 1e-3) if self.body is None
                                           else self.in_skin(other))
        if self.body is not None:
            self._min_gap = np.minimum(self._min_gap, self.person_gap())
        record_step(self, dt, visible, d_tgt, d_spots, spots)
        self._min_d = np.minimum(self._min_d, d_tgt)
        if self.generator is not None:
            self._counts[np.arange(self.batch), self.choice] += dt > 0
        held = reached & (acc["t_held"] >= fp.hold_share * acc["t_after"])
        flags = {"success": held & ~crash, "crash": crash, "hit_person": hit_person, "hit_other": hit_other,
                 "at_left": at[:, 0],
                 "at_right": at[:, 1], "d_spot_left": d_spots[:, 0], "d_spot_right": d_spots[:, 1], "alpha": alpha,
                 "d_person": d_tgt, "d_obs": d_obs, "near": near, "visible": visible, "choice": self.choice.copy()}
        return reward, crash, flags

    def _see(self, dt: np.ndarray) -> np.ndarray:
        """(B,) bool, after a step of ``dt`` (B,) s: whether the target is in line of sight; where
        he is, the sighting memory takes his pose and velocity (his displacement over the step)."""
        visible = self.person_visible()
        pp, moved = self.person_pose, dt > 0
        vel = (pp[:, :2] - self._person_prev) / np.where(moved, dt, 1.0)[:, None]
        self.sighting.update(visible & moved, pp[:, :2], pp[:, 2], vel, self.time)
        self._person_prev = np.where(moved[:, None], pp[:, :2], self._person_prev)
        return visible

    def episode_metrics(self, done: np.ndarray, flags: dict[str, np.ndarray], stalled: np.ndarray) -> dict[str, np.ndarray]:
        m = super().episode_metrics(done, flags, stalled)
        fp, acc = self.follow, self._acc
        t = np.maximum(self.time, 1e-9)
        first = np.fmin(self.first_at[:, 0], self.first_at[:, 1])
        reached = ~np.isnan(first)
        held = reached & (acc["t_held"] >= fp.hold_share * acc["t_after"])
        counts = self._counts / np.maximum(self._counts.sum(-1, keepdims=True), 1.0)
        m.update({
            "time_to_spot": first, "time_to_goal": first,
            "collision_obstacle": m["crash"] & ~m["hit_person"] & ~(flags["hit_other"] & done),
            "hit_other": flags["hit_other"] & done,
            "intrusions": self._intrusions.copy(),
            "intrusions_per_min": self._intrusions / (t / 60.0),
            "min_gap_other": self._min_other.copy(),
            "reached": reached & done,
            "time_at_spot": acc["t_at"] / t,
            "held": held & done,
            "reached_and_held": held & done & ~m["crash"],
            "min_d_person": self._min_d.copy(),
            "min_gap": self._min_d - self.state.humans.radius[:, 0] - self.params.robot_radius if self.body is None
            else self._min_gap.copy(),
            "choice_left": counts[:, LEFT], "choice_nav": counts[:, NAV], "choice_right": counts[:, RIGHT],
        })
        field = episode_result(self, m["crash"])
        field["sr"] &= done
        m.update(field)
        m.update({old: field[new].copy() for new, old in LEGACY_KEYS.items()})
        m["success"] = m["reached_and_held"].copy()
        return m


class FollowingEnv(SingleEnv):
    """Reach a person among obstacles and walk at his left or right side (thesis ch. 5).

    Map ``follow`` (default): a 16 m room with cylinders and boxes, the person at rest at
    (11, 8) facing +x, the robot starting 6–9 m behind him. Map ``corridor``: a 54 m × 4 m
    corridor; the person walks from x = 25 m to x = 16 m, the robot starts at x = 48 m.

    ## Action Space
    ``interface="discrete"`` (default): ``Discrete(3)``, the frozen sub-policy that acts — 0 left
    attending, 1 navigation, 2 right attending — through the action generator (σ_nav/σ_att, each
    output in its own range, smoothed a = K1 a_t + K2 a_{t−1} with K1 = diag(0.3, 0.1),
    K2 = diag(0.7, 0.9) when an attending policy is chosen or the person is nearer than 2 m;
    ``smoothing="full"``: always; ``"half"``: attending choices only). Needs ``policies``.
    ``interface="continuous"``: ``Box(-1, 1, (2,))`` mapped linearly to v ∈ [−0.75, 0.75] m/s,
    ω ∈ [−1.2, 1.2] rad/s (Table 5.1), no smoothing: the SAC baselines.

    ## Observation Space
    ``Box(667,) float32``, the union state (Eq. 5.6): 662 laser ranges (m), the person (x, y) in
    the robot frame (m), the previous executed (v m/s, ω rad/s), α (rad). Continuous interface
    only: ``obs_mode="navigation"`` drops α (666); ``"sectors"`` gives the navigation policy's
    own 14 values (10 sector means of the laser clipped at 2 m, person (x, y), previous (v, ω)).
    ``target_obs="visible"``: the person (x, y) is where he is only while he is in line of sight
    (some beam of the laser first hits him, within ``sight_range`` = 5 m), else the prediction
    from the last sighting, and α his last seen heading; three values follow: τ, the seconds
    since he was last seen (0: now; at most 30), and his last seen velocity (x, y) in the robot
    frame (m/s) — 670 values in the default mode (docs/following.md, "Line of sight").

    ## Rewards
    Eq. 5.8: within ξ = 2 m of the person the attending reward r_pos + r_ori with both spots
    rewarded (docs/rewards.md), a collision −500; beyond it the navigation reward Φ_{t−1} − Φ_t
    with the person as the goal (Eq. 3.9–3.11), a collision −100.

    ## Episode End
    Terminated on a collision with an obstacle or the person (laser minimum < 0.4 m, or body
    contact; another footprint: a return within 0.1 m of it); truncated after ``max_steps``
    (1,500). ``info["episode"]`` carries the following metrics (docs/following.md): collision
    with obstacles / the person, reached, time to spot,
    time at a spot, reached-and-held, minimum distance, policy choices, smoothness and
    Follow-Bench's metrics, exactly (SR, TVR, TinT, TinP, jerk) with a side-following TinT.

    ## Version History
    * v0: initial version.
    """

    task_cls = FollowingTask


class FollowingVectorEnv(BatchVectorEnv):
    """``num_envs`` following worlds stepped together (see ``FollowingEnv``)."""

    task_cls = FollowingTask
