"""The attending task's parameters (thesis ch. 4; the reward's shape constants are ours,
docs/rewards.md) and the safety shield they set up: what ``alongside.envs.attending`` runs."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from alongside import sim
from alongside.envs.attend_maths import SIDES
from alongside.envs.clearance import check_footprint, profile_body, skin
from alongside.envs.shield import ShieldParams
from alongside.envs.smoothing import SMOOTHING_KINDS, SmoothingParams
from alongside.sim.robots import Footprint

__all__ = ["AttendParams", "shield_params", "without_shield"]


@dataclass(frozen=True)
class AttendParams:
    """Attending task parameters. Thesis values where the thesis gives them (ch. 4.3: 1,000
    steps, v ∈ [−0.75, 0.75], ω ∈ [−1.2, 1.2], ε = 10°, Eq. 4.1 constants); the reward's shape
    constants are ours (docs/rewards.md)."""

    side: str = "both"  # "left" | "right": reward that spot only; "both": the thesis' symmetric reward
    spot_offset: float = 1.0  # m, the attending spots lie this far to the person's left/right, level with him
    eps_orient: float = float(np.deg2rad(10.0))  # rad, ε: |α| below this earns the full orientation reward
    collision_penalty: float = -500.0  # reward of the step that collides or hits the person (replaces the step reward)
    max_steps: int = 1000  # N, steps per episode (thesis ch. 4.3)
    # m, laser range counting as a collision. 0.4 (Table 3.1): 0.10 m between the robot's body
    # (r = 0.30 m) and any surface, the same margin navigation keeps; at a spot the person's
    # surface is 1.0 − 0.25 = 0.75 m away, so attending is never a collision.
    eps_obs: float = 0.4
    xi: float = 0.3  # m/s and rad/s, velocity tolerance of the step procedures (Table 3.1)
    v_min: float = -0.75  # m/s, linear velocity of action −1 (the attending robot may back up)
    v_max: float = 0.75  # m/s, of action +1
    w_min: float = -1.2  # rad/s, angular velocity of action −1
    w_max: float = 1.2  # rad/s, of action +1
    # m: the circle about the turning point that holds the robot's footprint (a robot profile's
    # ``footprint.circumscribed``; the Fetch base: its 0.30 m disc): the clearance of starts and,
    # for the thesis' disc (footprint None), the reach of the shield and of a contact with a
    # person and the gaps of the following metrics
    robot_radius: float = 0.30
    # the robot's footprint and its laser, m ahead of the turning point (alongside.envs.clearance):
    # None, the thesis' disc of robot_radius on its laser (the crash: the nearest range below
    # eps_obs); another footprint crashes, is reached by the shield and meets a person where a
    # surface comes within eps_obs − 0.30 m (0.10 m) of the footprint itself
    footprint: Footprint | None = None
    laser_x: float = 0.0
    step: str = "stc"  # step procedure: "stc" | "odometry" | "fixed"
    min_duration: float = 0.1  # s, shortest stc/odometry action before the velocity test may end it
    # Eq. 4.1 smoothing: "wsas" (the thesis' method), "none" or "fixed"; a string is taken as
    # SmoothingParams(kind=that). Off by default, like VIS in navigation: WSAS is a curriculum
    # over the task's episode counter, so with it two episodes reset with the same seed differ
    # (and Gymnasium's determinism check fails); training runs switch it on by name.
    smoothing: SmoothingParams | str = "none"
    # --- metrics (not the reward): "at a spot" means both of these hold
    success_radius: float = 0.3  # m, distance from the spot
    success_alpha: float = float(np.deg2rad(15.0))  # rad, |α| bound
    # --- starts
    start_clearance: float = 0.2  # m, a start is redrawn when the robot's body is closer than this to any body or wall
    # --- shape of the position reward r_pos = w_angle·h(φ) + (1 − w_angle)·k(ρ) (docs/rewards.md)
    w_angle: float = 0.75  # weight of the angular profile h; the radial profile k gets the rest
    behind_reward: float = -0.5  # h directly behind the person (h = 1 at a rewarded spot)
    other_side_reward: float = -0.75  # h at the unrewarded spot (side "left"/"right"); ≤ behind_reward
    front_band: float = float(np.deg2rad(45.0))  # rad, h falls from 1 to −1 over this angle ahead of a spot
    ring_near: float = 0.5  # m, beyond the spot ring k falls steeply from 1 to 0 over this distance ...
    ring_out: float = 4.0  # m, ... and on to −1 at this distance from the ring
    # m, inside the spot ring k falls linearly from 1 to −1 over this distance: 0.35 puts −1 where
    # the laser would read a collision with the person (ρ = 0.25 + eps_obs = 0.65 m)
    ring_in: float = 0.35
    # --- keeping clear of bodies (ours, off by default: the thesis' reward has no such term). Each
    # step costs ``obstacle_cost``·u, u rising linearly from 0 where the nearest laser range is
    # ``obstacle_margin`` m to 1 where it reaches eps_obs (the collision): a gradient before the
    # cliff of the collision penalty, so that rooms with walls and pillars near the person do not
    # teach the robot to keep still (docs/attending.md). A margin below 0.75 m never charges a
    # robot at a spot (the person's surface 0.75 m away).
    obstacle_cost: float = 0.0
    obstacle_margin: float = 0.7
    # --- progress toward the rewarded spot round the obstacles (ours, off by default): each step
    # earns k_progress × (Φ_before − Φ_after), Φ the shortest-path distance (m) from the robot to
    # the spot round every body, the person included (a grid distance field made at the reset; a
    # walking person's moving spot: the straight-line distance), as the navigation geodesic reward
    # does; potential-based, so it leaves the best policy as it was (docs/attending.md)
    k_progress: float = 0.0
    # the observation's laser without the target person: beams that would hit his disc read what a
    # beam reads when it hits nothing (the robot knows where he is, so his returns need not look like
    # an obstacle's); the collision test still reads the real scan (ours, off by default)
    mask_person: bool = False
    # m: the observation also holds where the planned path to the rewarded spot (a grid planner on
    # the room's map, the person a body, as navigation's ``obs_waypoint``) leads after this much
    # path, in the robot frame: a global planner's carrot; a walking person's spot: this far along
    # the straight line to it. None: none (the thesis' 667 values; ours, docs/attending.md)
    obs_waypoint: float | None = None
    # the observation also holds the person's velocity (m/s) in the robot frame, as a tracker
    # estimates it: his displacement over the last step ÷ its duration (0 after a reset); a walking
    # person's spot moves, and his pose alone does not say where to (ours, off by default)
    obs_person_velocity: bool = False
    # reward of each step at the rewarded spot (side both: at either; the metrics' test: within
    # success_radius, |α| < success_alpha) on top of r_pos + r_ori: the reward's peak is a kink the
    # critic resolves late, and near bodies the U's last 0.3 m are worth too little against the risk
    # of a collision, so policies settle short of the spot (ours, off by default; attend-fast: 2)
    spot_bonus: float = 0.0
    # m: r_pos + r_ori are paid only within this distance of the rewarded spot (0 beyond it), so
    # that keeping back earns nothing and, far from the person, only the progress toward the spot
    # (k_progress) and the costs count, as in navigation; None: everywhere (the thesis; ours)
    reward_radius: float | None = None
    # s: a safety shield (alongside.envs.shield) checks each command's roll-out over this horizon
    # against the scan, a memory of past scans, a look round at the start (what lies behind) and the
    # person along his tracked velocity, and replaces an unsafe command by the nearest clear one of
    # a grid; None: none (the thesis; ours, docs/attending.md)
    shield: float | None = None
    # m: the shield forgets a remembered return (a past scan's, the start's look round) as soon as
    # the current scan sees this far past it, so people who walked on leave no trail of phantom
    # returns (ShieldParams.clear); None: kept while their scan is remembered (the attending runs')
    shield_clear: float | None = None
    # s, with a shield: the target person alone is checked over this longer horizon
    # (ShieldParams.person_horizon); None: the shield's own for him too (the attending runs')
    shield_person: float | None = None
    # m per m walked, with a shield: the person's margin grows by this share of the way he walks
    # over the roll-out (ShieldParams.person_spread); None: the same margin all of it (the attending runs')
    shield_spread: float | None = None

    def __post_init__(self) -> None:
        if isinstance(self.smoothing, str):
            if self.smoothing not in SMOOTHING_KINDS:
                raise ValueError(f"AttendParams.smoothing={self.smoothing!r}: unknown. "
                                 f"Fix: use one of {list(SMOOTHING_KINDS)} or a SmoothingParams.")
            object.__setattr__(self, "smoothing", SmoothingParams(kind=self.smoothing))
        elif not isinstance(self.smoothing, SmoothingParams):
            raise ValueError(f"AttendParams.smoothing={self.smoothing!r}: need a SmoothingParams or one of "
                             f"{list(SMOOTHING_KINDS)}. Fix: e.g. SmoothingParams('wsas', episodes=5000).")
        if self.side not in SIDES:
            raise ValueError(f"AttendParams.side={self.side!r}: unknown. Fix: use one of {list(SIDES)}.")
        if self.step not in sim.STEP_MODES:
            raise ValueError(f"AttendParams.step={self.step!r}: unknown. Fix: use one of {sorted(sim.STEP_MODES)}.")
        for name in ("spot_offset", "eps_orient", "max_steps", "eps_obs", "xi", "success_radius", "success_alpha",
                     "ring_out", "ring_in", "ring_near"):
            if not getattr(self, name) > 0:
                raise ValueError(f"AttendParams.{name}={getattr(self, name)}: must be > 0.")
        if not self.eps_orient < np.pi:
            raise ValueError(f"AttendParams.eps_orient={self.eps_orient}: must be < π rad. Fix: use np.deg2rad(10).")
        if not self.collision_penalty <= 0:
            raise ValueError(f"AttendParams.collision_penalty={self.collision_penalty}: a penalty must be ≤ 0. "
                             "Fix: use e.g. -500.")
        if not (self.v_min < self.v_max and self.w_min < self.w_max):
            raise ValueError(f"AttendParams: need v_min < v_max and w_min < w_max, got v [{self.v_min}, {self.v_max}], "
                             f"ω [{self.w_min}, {self.w_max}]. Fix: use v [-0.75, 0.75], ω [-1.2, 1.2].")
        if not self.ring_near < self.ring_out:
            raise ValueError(f"AttendParams: need ring_near ({self.ring_near}) < ring_out ({self.ring_out}). "
                             "Fix: use ring_near=0.5, ring_out=4.0.")
        if not self.obstacle_cost >= 0:
            raise ValueError(f"AttendParams.obstacle_cost={self.obstacle_cost}: a cost must be ≥ 0. Fix: use 0 "
                             "(the thesis' reward) or e.g. 1.")
        if self.obstacle_cost > 0 and not self.obstacle_margin > self.eps_obs:
            raise ValueError(f"AttendParams.obstacle_margin={self.obstacle_margin}: must exceed eps_obs "
                             f"({self.eps_obs} m), where the cost reaches its full value. Fix: use e.g. 0.7.")
        if not self.k_progress >= 0:
            raise ValueError(f"AttendParams.k_progress={self.k_progress}: must be ≥ 0. Fix: use 0 or e.g. 10.")
        if self.obs_waypoint is not None:
            if not (isinstance(self.obs_waypoint, (int, float)) and self.obs_waypoint > 0):
                raise ValueError(f"AttendParams.obs_waypoint={self.obs_waypoint}: must be > 0 m or None. Fix: use e.g. 1.5.")
        if self.reward_radius is not None:
            if not (isinstance(self.reward_radius, (int, float)) and self.reward_radius > 0):
                raise ValueError(f"AttendParams.reward_radius={self.reward_radius}: must be > 0 m or None. Fix: use e.g. 1.0.")
        if self.shield is not None:
            if not (isinstance(self.shield, (int, float)) and self.shield > 0):
                raise ValueError(f"AttendParams.shield={self.shield}: must be > 0 s or None. Fix: use e.g. 1.0.")
        if self.shield_clear is not None and not (np.isfinite(self.shield_clear) and self.shield_clear > 0):
            raise ValueError(f"AttendParams.shield_clear={self.shield_clear}: must be > 0 m or None. Fix: use e.g. 0.3.")
        if self.shield_person is not None and not (self.shield is not None and np.isfinite(self.shield_person)
                                                   and self.shield_person >= self.shield):
            raise ValueError(f"AttendParams.shield_person={self.shield_person}: the person's horizon needs a shield "
                             f"and must be ≥ its horizon ({self.shield} s). Fix: use e.g. 2.5 with shield=1.5, or None.")
        if self.shield_spread is not None and not (self.shield is not None and np.isfinite(self.shield_spread)
                                                   and 0.0 < self.shield_spread <= 1.0):
            raise ValueError(f"AttendParams.shield_spread={self.shield_spread}: the person's margin's growth needs a "
                             "shield and must be in (0, 1]. Fix: use e.g. 0.25 with shield=1.5, or None.")
        if not self.spot_bonus >= 0:
            raise ValueError(f"AttendParams.spot_bonus={self.spot_bonus}: must be ≥ 0. Fix: use 0 or e.g. 2.")
        one_spot = {"k_progress": self.k_progress > 0, "obs_waypoint": self.obs_waypoint is not None,
                    "reward_radius": self.reward_radius is not None}
        for name, on in one_spot.items():
            if on and self.side == "both":
                raise ValueError(f"AttendParams.{name}={getattr(self, name)} needs one rewarded spot. "
                                 "Fix: side='left' or 'right'.")
        if not (np.isfinite(self.robot_radius) and self.robot_radius > 0):
            raise ValueError(f"AttendParams.robot_radius={self.robot_radius}: must be > 0 m. Fix: use 0.30 (the Fetch "
                             "base) or AttendParams.for_robot(load_robot(NAME)).")
        check_footprint("AttendParams", self.footprint, self.laser_x, self.eps_obs)
        if not self.start_clearance >= 0:
            raise ValueError(f"AttendParams.start_clearance={self.start_clearance}: must be ≥ 0.")
        if not 0.0 <= self.w_angle <= 1.0:
            raise ValueError(f"AttendParams.w_angle={self.w_angle}: must be in [0, 1]. Fix: use 0.75.")
        if not -1.0 <= self.other_side_reward <= self.behind_reward < 1.0:
            raise ValueError(f"AttendParams: need −1 ≤ other_side_reward ({self.other_side_reward}) ≤ behind_reward "
                             f"({self.behind_reward}) < 1, so that the U rises toward the rewarded spot. "
                             "Fix: use behind_reward=-0.5, other_side_reward=-0.75.")
        if not 0.0 < self.front_band < np.pi / 2:
            raise ValueError(f"AttendParams.front_band={self.front_band}: must be in (0, π/2) rad. "
                             "Fix: use np.deg2rad(45).")

    @classmethod
    def for_robot(cls, robot, **overrides) -> "AttendParams":
        """The parameters for a robot profile (``alongside.sim.robots.load_robot``): its action
        range (``RobotProfile.bounds``), its footprint's circle (``robot_radius``) and, unless it is
        the thesis' disc on its laser, the footprint and the laser (``footprint``, ``laser_x``)."""
        v_min, v_max, w_min, w_max = (float(x) for x in robot.bounds)
        return cls(**{"v_min": v_min, "v_max": v_max, "w_min": w_min, "w_max": w_max,
                      "robot_radius": float(robot.footprint.circumscribed), **profile_body(robot), **overrides})

    @property
    def bounds(self) -> np.ndarray:
        """(v_min, v_max, ω_min, ω_max)."""
        return np.array([self.v_min, self.v_max, self.w_min, self.w_max])

    @property
    def reach(self) -> float:
        """m from the robot's centre within which a surface counts as touched: the laser's
        collision range ε_obs, or the robot's own circle where that is larger (a big base)."""
        return max(self.eps_obs, self.robot_radius)


def without_shield(p: AttendParams) -> AttendParams:
    """``p`` with no safety shield, and none of the options that need one (the person's own
    horizon, his margin's growth): what a follower that drives without the shield runs with."""
    return replace(p, shield=None, shield_person=None, shield_spread=None)


def shield_params(p: "AttendParams") -> ShieldParams:
    """The safety shield of an attending task with ``p.shield`` set: its horizon, a return within
    the robot's reach (ε_obs, or its circle where larger) + 0.05 m a hit, the person's centre
    within his 0.25 m + that. Another footprint (``p.footprint``): the footprint itself at every
    predicted pose, a return within its skin (ε_obs − 0.30 m) + 0.05 m of the footprint's edge a
    hit, the person's centre within his 0.25 m + that; ``p.shield_clear`` its memory's clearing,
    ``p.shield_person`` the person's own horizon, ``p.shield_spread`` his margin's growth."""
    spread = 0.0 if p.shield_spread is None else float(p.shield_spread)
    if p.footprint is None:
        return ShieldParams(horizon=float(p.shield), radius=p.reach + 0.05, person_radius=0.25 + p.reach + 0.05,
                            clear=p.shield_clear, person_horizon=p.shield_person, person_spread=spread)
    fp, margin = p.footprint, skin(p.eps_obs) + 0.05
    return ShieldParams(horizon=float(p.shield), radius=margin, person_radius=0.25 + margin, footprint=fp,
                        clear=p.shield_clear, person_horizon=p.shield_person, person_spread=spread)
