"""Attending a person at rest (thesis ch. 4): reach the attending spot at the person's left or
right side and face his way. The U-shaped position reward and the orientation reward (Fig. 4.2),
the 667-value observation (§4.2.1.3), the stc step (§4.2.1.4) and weight-scheduled action
smoothing (WSAS, Eq. 4.1, in ``alongside.envs.smoothing``).

The thesis shows the rewards only as a figure; the formulas below are ours, built to the shape
SPEC §3 asks for and written out, with plots, in docs/rewards.md. Person frame: x along the
person's heading, y to his left; the robot's position there in polar form is (ρ, φ), φ = 0 in
front of him, φ = +π/2 at his left, φ = ±π directly behind.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np

from alongside import sim
from alongside.envs.attend_maths import (SIDES, angular_profile, mask_person, orientation_reward, position_reward,
                                        point_clearance, radial_profile, spot_positions, straight_carrot, to_frame, wrap_angle)
from alongside.envs.core import EPISODE_KEYS, BatchTask, BatchVectorEnv, SingleEnv, resolve_maps, scale_action, world_diagonal
from alongside.envs.attend_params import AttendParams, shield_params
from alongside.envs.clearance import Clearance, step_eps
from alongside.envs.shield import ScanMemory, scan_points, shield_commands, world_to_frame
from alongside.envs.smoothing import smooth, smoothing_weights
from alongside.sim.build import sample_start
from alongside.envs.navigation import WAYPOINT_MARGIN, GoalFields
from alongside.sim.maps import HumanSpec, MapSpec
from alongside.sim.procgen import path_waypoints

__all__ = ["SIDES", "ATTEND_EPISODE_KEYS", "AttendParams", "wrap_angle", "to_frame", "straight_carrot", "spot_positions",
           "mask_person", "angular_profile",
           "radial_profile", "position_reward", "orientation_reward", "AttendingTask", "AttendingEnv",
           "AttendingVectorEnv"]

# info["episode"] of the attending task: the common keys and these.
ATTEND_EPISODE_KEYS = EPISODE_KEYS + ("success_left", "success_right", "time_to_spot", "collision", "hit_person",
                                      "d_spot", "smoothing_dv", "smoothing_dw")

_MAX_START_DRAWS = 1000  # start poses drawn before giving up on a too-crowded start region


# ---- the task ---------------------------------------------------------------------------------
class AttendingTask(BatchTask):
    """B attending worlds. See ``AttendingEnv`` for the spaces, rewards and episode ends."""

    room_task = "attend"  # what procedural rooms (map="random") hold for this task

    def __init__(self, num_worlds: int = 1, map: str | MapSpec = "attend", params: AttendParams | None = None,
                 sim_params: sim.SimParams | None = None, crowd=None, **overrides) -> None:
        params = params or AttendParams()
        if overrides:
            params = AttendParams(**{**params.__dict__, **overrides})
        self.params = p = params
        self._spot = 0 if p.side == "left" else 1  # index of the rewarded spot (one side)
        maps, rooms = resolve_maps(map, num_worlds, self.room_task)
        if any(m.person is None for m in maps):
            raise ValueError(f"{maps[0].source}: field 'person': the attending task needs a target person. "
                             "Fix: add person: {x: 10, y: 10, heading_deg: 0}.")
        sim_params = sim_params or sim.SimParams()
        r_person = maps[0].person.radius
        if p.spot_offset - r_person <= p.eps_obs:
            raise ValueError(f"AttendParams.spot_offset={p.spot_offset}: a robot at the spot would see the person "
                             f"(r = {r_person} m) at {p.spot_offset - r_person:.2f} m, within eps_obs = {p.eps_obs} m: "
                             "attending would be a collision. Fix: raise spot_offset or lower eps_obs.")
        if p.spot_offset - r_person <= p.robot_radius:
            raise ValueError(f"AttendParams.spot_offset={p.spot_offset}: a robot of radius {p.robot_radius} m at the "
                             f"spot would overlap the person (r = {r_person} m). Fix: raise spot_offset above "
                             f"{r_person + p.robot_radius:.2f} m.")
        body = None if p.footprint is None else Clearance(p.footprint, p.laser_x, sim.beam_angles(sim_params.laser),
                                                          p.eps_obs)
        step = sim.StepSpec(p.step, xi=p.xi, eps_obs=step_eps(p.eps_obs, body), min_duration=p.min_duration)
        super().__init__(maps, sim_params, step, p.max_steps, rooms, crowd)
        self.body = body
        b = num_worlds
        # k_progress: the field's goal per world (the rewarded spot at the reset) and Φ of the last step
        self.goal = np.full((b, 2), np.nan)
        self.phi = np.zeros(b)
        self._fields = GoalFields(maps, b, 0.0) if p.k_progress > 0 else None
        # obs_waypoint: the planner's field, keeping away from bodies where the room lets it
        self._planner = GoalFields(maps, b, WAYPOINT_MARGIN) if p.obs_waypoint is not None else None
        if p.mask_person or p.shield is not None:  # (beams, 2) unit vectors of the beams in the robot frame
            a = sim.beam_angles(sim_params.laser)
            self._beam_angles = a
            self._beam_dirs = np.stack([np.cos(a), np.sin(a)], -1)
        self._shield = None
        if p.shield is not None:
            self._shield = shield_params(p)
            self._memory = ScanMemory(b, sim_params.laser.n_beams, self._shield)
        self.smooth_w = np.zeros((b, 2))  # (Δ_v, Δ_ω) of each world's episode (Eq. 4.1)
        self.first_at = np.full((b, 2), np.nan)  # s, first time at the left / right spot this episode
        laser = sim_params.laser
        diag = world_diagonal(maps, rooms)
        low = np.r_[np.full(laser.n_beams, laser.range_min), -diag, -diag, p.v_min, p.w_min, -np.pi]
        high = np.r_[np.full(laser.n_beams, laser.range_max), diag, diag, p.v_max, p.w_max, np.pi]
        if p.obs_waypoint is not None:
            low, high = np.r_[low, -diag, -diag], np.r_[high, diag, diag]
        self.person_vel = np.zeros((b, 2))  # m/s, world frame (obs_person_velocity, shield)
        self._track = p.obs_person_velocity or p.shield is not None
        self._person_last = np.zeros((b, 2))  # his position and the world's time at the last step
        self._time_last = np.zeros(b)
        if p.obs_person_velocity:
            vmax = 2.0  # m/s: above any walking speed the maps allow
            low, high = np.r_[low, -vmax, -vmax], np.r_[high, vmax, vmax]
        self.observation_space = gym.spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

    # ---- geometry of the person and the spots ---------------------------------------------------
    @property
    def person_pose(self) -> np.ndarray:
        """(B, 3) the target person (human 0): x, y (m), heading (rad)."""
        return self.state.humans.pose[:, 0]

    def spots(self) -> np.ndarray:
        """(B, 2, 2) world positions (m) of the left [:, 0] and the right [:, 1] attending spot."""
        return spot_positions(self.person_pose[:, :2], self.person_pose[:, 2], self.params.spot_offset)

    def robot_in_person_frame(self) -> np.ndarray:
        return to_frame(self.state.robot.pose[:, :2], self.person_pose)

    def person_in_robot_frame(self) -> np.ndarray:
        return to_frame(self.person_pose[:, :2], self.state.robot.pose)

    def person_gap(self) -> np.ndarray:
        """(B,) m: edge-to-edge gap from the robot's body to the target person: his centre
        distance less his radius and ``robot_radius`` (the thesis' disc), or his distance to the
        footprint less his radius (``footprint``)."""
        r_h = self.state.humans.radius[:, 0]
        if self.body is None:
            return np.hypot(*(self.person_pose[:, :2] - self.state.robot.pose[:, :2]).T) - r_h - self.params.robot_radius
        return self.body.gap(to_frame(self.person_pose[:, :2], self.state.robot.pose), r_h)

    def human_gaps(self) -> np.ndarray:
        """(B, H) m: edge-to-edge gaps from the robot's body to every human slot (as
        ``person_gap``; slots beyond a world's humans hold meaningless values)."""
        h, pose = self.state.humans, self.state.robot.pose
        if self.body is None:
            d = np.hypot(*(h.pose[:, :, :2] - pose[:, None, :2]).transpose(2, 0, 1))
            return d - h.radius - self.params.robot_radius
        return self.body.gap(world_to_frame(h.pose[:, :, :2], pose), h.radius)

    def nearest_other(self, xy: np.ndarray | None = None) -> np.ndarray:
        """(B,) m: centre distance from the robot (``xy`` (B, 2): from these points) to the nearest
        human other than the target (inf: none)."""
        h = self.state.humans
        if h.pose.shape[1] < 2:
            return np.full(self.batch, np.inf)
        xy = self.state.robot.pose[:, :2] if xy is None else xy
        d = np.hypot(*(h.pose[:, 1:, :2] - xy[:, None]).transpose(2, 0, 1))
        real = np.arange(1, h.pose.shape[1])[None, :] < h.n[:, None]
        return np.where(real, d, np.inf).min(-1)

    def other_gap(self) -> np.ndarray:
        """(B,) m: edge-to-edge gap from the robot's body (``human_gaps``) to the nearest human other
        than the target (inf: none)."""
        h = self.state.humans
        if h.pose.shape[1] < 2:
            return np.full(self.batch, np.inf)
        real = np.arange(1, h.pose.shape[1])[None, :] < h.n[:, None]
        return np.where(real, self.human_gaps()[:, 1:], np.inf).min(-1)

    def hit_target(self, crash: np.ndarray, d_person: np.ndarray) -> np.ndarray:
        """(B,) bool: a ``crash`` (B,) that met the target person (``d_person`` (B,) m, centre to
        centre): his surface within ε_obs of the laser (seen) or touching the body (behind the
        laser), ``reach``; a footprint: his gap to it within the skin (``in_skin``)."""
        if self.body is None:
            return crash & (d_person - self.state.humans.radius[:, 0] < self.params.reach + 1e-3)
        return crash & self.in_skin(self.person_gap())

    def in_skin(self, gap: np.ndarray) -> np.ndarray:
        """A footprint's crash test for a human ``gap`` (m) from it: within the skin ε_obs − 0.30 m."""
        return gap < self.body.skin + 1e-3

    def alpha(self) -> np.ndarray:
        """(B,) the person's heading relative to the robot's, rad in (−π, π]."""
        return wrap_angle(self.person_pose[:, 2] - self.state.robot.pose[:, 2])

    def d_spots(self, spots: np.ndarray | None = None) -> np.ndarray:
        """(B, 2) distance (m) from the robot to the left and the right spot (``spots``: those
        already computed this step)."""
        spots = self.spots() if spots is None else spots
        return np.linalg.norm(spots - self.state.robot.pose[:, None, :2], axis=-1)

    def at_spots(self, d_spots: np.ndarray | None = None, alpha: np.ndarray | None = None) -> np.ndarray:
        """(B, 2) bool: the robot is at the left / right spot (the metrics' success test);
        ``d_spots``, ``alpha``: those already computed this step."""
        p = self.params
        d_spots = self.d_spots() if d_spots is None else d_spots
        alpha = self.alpha() if alpha is None else alpha
        return (d_spots < p.success_radius) & (np.abs(alpha) < p.success_alpha)[:, None]

    def _target(self, at: np.ndarray) -> np.ndarray:
        side = self.params.side
        return at[:, 0] if side == "left" else at[:, 1] if side == "right" else at[:, 0] | at[:, 1]

    # ---- hooks ---------------------------------------------------------------------------------
    def start_pose(self, b: int) -> np.ndarray:
        """A start from the map's start region (or fixed starts), redrawn while the robot's body
        would come within ``start_clearance`` of a body or wall, or its laser would read a
        collision at once."""
        for _ in range(_MAX_START_DRAWS):
            pose = sample_start(self.maps[b], self.gens[b])
            if self.start_clear(b, pose[:2]):
                return pose
        raise RuntimeError(f"{self.maps[b].source}: no start with {self.params.start_clearance} m clearance in "
                           f"{_MAX_START_DRAWS} draws from the robot start region/starts. Fix: move the start "
                           "region away from the bodies, or lower AttendParams.start_clearance.")

    def start_clear(self, b: int, xy: np.ndarray) -> bool:
        """A robot at xy (m) in world b keeps ``start_clearance`` from every body and wall (and its
        laser reads no collision): the rule every start obeys, drawn or given."""
        need = max(self.params.robot_radius + self.params.start_clearance, self.params.eps_obs)
        return point_clearance(self.state, b, xy) >= need

    def reset_worlds(self, worlds: np.ndarray) -> None:
        for i, b in enumerate(worlds):
            # Eq. 4.1: the weights are fixed for an episode, from its index in the run
            self.smooth_w[b] = smoothing_weights(self.params.smoothing, self.episode_count + i)
        self.first_at[worlds] = np.nan
        if self._shield is not None:
            self.look_round(worlds)
        if self._track:
            self.person_vel[worlds] = 0.0
            self._person_last[worlds] = self.person_pose[worlds, :2]
            self._time_last[worlds] = self.time[worlds]
        if self._fields is not None or self._planner is not None:
            self.goal[worlds] = self.spots()[worlds, self._spot]
        if self._fields is not None:
            self.phi[worlds] = self.spot_distance()[worlds]

    def place(self, worlds: np.ndarray, poses: np.ndarray) -> None:
        super().place(worlds, poses)
        if self._shield is not None:  # the scans remembered were taken elsewhere
            self.look_round(worlds)
        if self._fields is not None:  # Φ from the placed start
            self.phi[worlds] = self.spot_distance()[worlds]

    def field_map(self, b: int) -> MapSpec:
        """World b's map with the target person as a body (the path to his spot goes round him)."""
        m, pp = self.maps[b], self.person_pose[b]
        return dataclasses.replace(m, humans=m.humans + (HumanSpec(float(pp[0]), float(pp[1]), float(pp[2])),))

    def spot_distance(self, d_spots: np.ndarray | None = None) -> np.ndarray:
        """(B,) m: Φ of ``k_progress``, the shortest-path distance from each robot to its rewarded
        spot round the bodies (a walking person's spot: the straight line); ``d_spots``: those
        already computed this step."""
        straight = (self.d_spots() if d_spots is None else d_spots)[:, self._spot]
        walking = np.isin(self.state.humans.kind[:, 0], (sim.HUMAN_PATH, sim.HUMAN_SFM, sim.HUMAN_ORCA))
        if walking.all():
            return straight
        geo = self._fields.refresh(self).at(self.state.robot.pose[:, :2])
        return np.where(walking, straight, geo)

    def render_goal(self, b: int) -> tuple[float, float]:
        """The rewarded spot (side "both": the nearer one)."""
        side = self.params.side
        k = 0 if side == "left" else 1 if side == "right" else int(np.argmin(self.d_spots()[b]))
        return float(self.spots()[b, k, 0]), float(self.spots()[b, k, 1])

    def commands(self, actions: np.ndarray) -> np.ndarray:
        """[−1, 1]² → [v_min, v_max] × [ω_min, ω_max] linearly, then Eq. 4.1 smoothing with the
        previous executed command, clipped to the bounds."""
        p = self.params
        a_pi = scale_action(np.asarray(actions, np.float64).reshape(self.batch, 2), p.bounds)
        cmd = np.clip(smooth(a_pi, self.prev_cmd, self.smooth_w), p.bounds[[0, 2]], p.bounds[[1, 3]])
        return self.shielded(cmd, p.bounds)

    def shielded(self, cmd: np.ndarray, bounds: np.ndarray) -> np.ndarray:
        """The commands (B, 2) as the safety shield lets them through (``shield``; its grid over
        ``bounds`` (v_min, v_max, ω_min, ω_max)); unchanged without a shield."""
        if self._shield is None:
            return cmd
        sp, rp = self._shield, self.sim_params.robot
        k = slice(None, None, sp.scan_stride)
        now = self.returns(self.scan[:, k], self._beam_dirs[k])
        points = np.concatenate([now, self._memory.in_frame(self.odometry_pose())], 1)
        return shield_commands(cmd, self.state.robot.vel, points, self.person_in_robot_frame(),
                               self.person_velocity(), bounds, sp, rp.max_accel_v, rp.max_accel_w)

    def person_velocity(self) -> np.ndarray:
        """(B, 2) m/s: the person's tracked velocity (his displacement over the last step ÷ its
        duration; 0 after a reset) in the robot frame."""
        th = self.state.robot.pose[:, 2]
        c, s = np.cos(th), np.sin(th)
        vx, vy = self.person_vel[:, 0], self.person_vel[:, 1]
        return np.stack([c * vx + s * vy, -s * vx + c * vy], -1)

    def odometry_pose(self) -> np.ndarray:
        """(B, 3) the pose the robot believes it has: the odometry's estimate where the realism
        models have it read (``odom_pose``, as navigation's goal), the true pose otherwise."""
        r = self.state.robot
        return r.est if self.sim_params.realism.odom_pose else r.pose

    def look_round(self, worlds: np.ndarray) -> None:
        """The shield's memory starts afresh for ``worlds`` from a scan ahead and one behind the
        robot where it stands (his returns left out), which it keeps all episode."""
        worlds = np.asarray(worlds, np.int64)
        r = self.state.robot
        active = np.zeros(self.batch, bool)
        active[worlds] = True
        pose = r.pose.copy()
        views = []
        for turn in (0.0, np.pi):
            r.pose[worlds, 2] = pose[worlds, 2] + turn
            scan = sim.scan(self.state, self.sim_params, self.scan.copy(), active=active)
            masked = self.masked_scan(to_frame(self.person_pose[:, :2], r.pose), scan)
            views.append(self.returns(masked))
        r.pose[:] = pose
        self._memory.clear(worlds)
        self._memory.set_base(worlds, views[0], views[1], self.odometry_pose())

    def remember(self, worlds: np.ndarray) -> None:
        """The shield's memory takes the current scan of ``worlds``, the target person's returns
        left out (he moves on; the current scan still holds them), after forgetting what that
        scan sees past (``shield_clear``)."""
        pose = self.odometry_pose()
        self._memory.forget_seen(self.scan, pose, self._beam_angles, self.params.laser_x)  # shield_clear
        pts = self.returns(self.masked_scan(self.person_in_robot_frame()))
        self._memory.add(np.asarray(worlds), pts, pose)

    def returns(self, scan: np.ndarray, dirs: np.ndarray | None = None) -> np.ndarray:
        """(B, n, 2) m: the returns of ``scan`` (B, n) along the beams ``dirs`` (n, 2) (default all)
        in the robot frame, the turning point's (the laser ``laser_x`` ahead of it); beams that hit
        nothing lie at ``shield.FAR``."""
        dirs = self._beam_dirs if dirs is None else dirs
        pts = scan_points(scan, dirs[:, 0], dirs[:, 1], self.sim_params.laser.range_max)
        if self.params.laser_x != 0.0:
            pts[..., 0] += self.params.laser_x
        return pts

    def observe(self) -> np.ndarray:
        """(B, 667): 662 ranges (m), person (x, y) in the robot frame (m), previous (v, ω), α (rad);
        then, with ``obs_waypoint``, the waypoint (x, y) and, with ``obs_person_velocity``, his
        velocity (x, y), both in the robot frame (m, m/s)."""
        person = self.person_in_robot_frame()
        scan = self.masked_scan(person) if self.params.mask_person else self.scan
        parts = [scan, person, self.prev_cmd, self.alpha()[:, None]]
        if self._planner is not None:
            parts.append(to_frame(self.waypoint(), self.state.robot.pose))
        if self.params.obs_person_velocity:
            parts.append(self.person_velocity())
        return np.concatenate(parts, -1).astype(np.float32)

    def waypoint(self, spot: int | None = None, planner: GoalFields | None = None, goal: np.ndarray | None = None,
                 ahead: float | None = None) -> np.ndarray:
        """(B, 2) m, world frame: where the planned path from each robot to its rewarded spot leads
        after ``obs_waypoint`` m (over a distance field made at the reset on the map with the
        person as a body, costing steps near bodies as navigation's planner does), or the spot
        itself once the path reaches it; for a walking person (whose spot moves) the point that
        far along the straight line to his spot, or the spot if nearer. ``spot`` (0 left, 1
        right), ``planner`` with its ``goal`` (B, 2) (the spot at the reset) and ``ahead`` (m): another
        spot's (the following task's sub-policies)."""
        spot_i = self._spot if spot is None else spot
        planner, goal = (self._planner, self.goal) if planner is None else (planner, goal)
        ahead = self.params.obs_waypoint if ahead is None else ahead
        return self.carrot(self.spots()[:, spot_i], planner, goal, ahead)

    def carrot(self, target: np.ndarray, planner: GoalFields, goal: np.ndarray, ahead: float,
               field_map=None) -> np.ndarray:
        """(B, 2) m, world frame: where ``planner``'s path to ``goal`` (B, 2) leads after ``ahead``
        m (``goal`` once the path reaches it; fields made on ``field_map(b)``, default the task's
        ``field_map``); where the person walks (his ``target`` (B, 2) moves), that far along the
        straight line to ``target``, or ``target`` if nearer."""
        robot = self.state.robot.pose[:, :2]
        straight = straight_carrot(robot, target, ahead)
        walking = np.isin(self.state.humans.kind[:, 0], (sim.HUMAN_PATH, sim.HUMAN_SFM, sim.HUMAN_ORCA))
        if walking.all():
            return straight
        f = planner.refresh(self, goal, field_map)
        pts, arrived = path_waypoints(f.values, f.shape, f.cell, np.ascontiguousarray(robot), ahead)
        return np.where(walking[:, None], straight, np.where(arrived[:, None], goal, pts))

    def masked_scan(self, person: np.ndarray, scan: np.ndarray | None = None) -> np.ndarray:
        """(B, beams) the scan (``scan``: another one, taken from the robot's position) with the
        beams that meet the target person's disc (person (B, 2) in the scan's frame) set to the
        laser's range_max."""
        scan = self.scan if scan is None else scan
        return mask_person(scan, person, self._beam_dirs, self.state.humans.radius[:, :1], self.sim_params.laser.range_max)

    def rewards(self, alpha: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(r_pos (B,), r_ori (B,)) at the robots' current poses; ``alpha``: α if already computed."""
        alpha = self.alpha() if alpha is None else alpha
        return (position_reward(self.robot_in_person_frame(), self.params),
                orientation_reward(alpha, self.params.eps_orient))

    def observe_step(self) -> None:
        """After each step's scan: the person's tracked velocity and the shield's memory."""
        if self._track:
            dt = self.time - self._time_last  # 0 in worlds that did not step
            moved = dt > 0
            xy = self.person_pose[:, :2]
            self.person_vel[moved] = (xy[moved] - self._person_last[moved]) / dt[moved, None]
            self._person_last[moved], self._time_last[moved] = xy[moved], self.time[moved]
        if self._shield is not None:
            self.remember(np.arange(self.batch))

    def evaluate(self, stalled: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        p = self.params
        self.observe_step()
        d_obs = self.nearest_range(p.eps_obs)
        crash = (d_obs < p.eps_obs) | self.state.robot.contact
        d_person = np.hypot(*(self.person_pose[:, :2] - self.state.robot.pose[:, :2]).T)
        hit_person = self.hit_target(crash, d_person)
        alpha = self.alpha()
        r_pos, r_ori = self.rewards(alpha)
        d_spots = self.d_spots()
        r = r_pos + r_ori
        if p.reward_radius is not None:
            r = np.where(d_spots[:, self._spot] < p.reward_radius, r, 0.0)
        if p.obstacle_cost > 0:
            r = r - p.obstacle_cost * np.clip((p.obstacle_margin - d_obs) / (p.obstacle_margin - p.eps_obs), 0.0, 1.0)
        if self._fields is not None:
            phi = self.spot_distance(d_spots)
            r = r + p.k_progress * (self.phi - phi)
            self.phi = phi
        at = self.at_spots(d_spots, alpha) & ~crash[:, None]
        if p.spot_bonus > 0:
            r = r + p.spot_bonus * self._target(at)
        reward = np.where(crash, p.collision_penalty, r)
        self.first_at = np.where(np.isnan(self.first_at) & at, self.time[:, None], self.first_at)
        flags = {"success": self._target(at), "crash": crash, "hit_person": hit_person, "at_left": at[:, 0],
                 "at_right": at[:, 1], "d_spot_left": d_spots[:, 0], "d_spot_right": d_spots[:, 1],
                 "alpha": alpha, "d_person": d_person, "d_obs": d_obs, "r_pos": r_pos, "r_ori": r_ori}
        return reward, crash, flags

    def episode_metrics(self, done: np.ndarray, flags: dict[str, np.ndarray], stalled: np.ndarray) -> dict[str, np.ndarray]:
        m = super().episode_metrics(done, flags, stalled)
        side = self.params.side
        t_left, t_right = self.first_at[:, 0], self.first_at[:, 1]
        time_to_spot = t_left if side == "left" else t_right if side == "right" else np.fmin(t_left, t_right)
        d = flags["d_spot_left"] if side == "left" else flags["d_spot_right"] if side == "right" else \
            np.minimum(flags["d_spot_left"], flags["d_spot_right"])
        m.update({
            "success_left": flags["at_left"] & done,
            "success_right": flags["at_right"] & done,
            "time_to_spot": time_to_spot.copy(),
            "time_to_goal": time_to_spot.copy(),  # for attending: first time at the rewarded spot
            "collision": m["crash"].copy(),
            "hit_person": flags["hit_person"] & done,
            "d_spot": d.copy(),
            "smoothing_dv": self.smooth_w[:, 0].copy(),
            "smoothing_dw": self.smooth_w[:, 1].copy(),
        })
        return m


class AttendingEnv(SingleEnv):
    """Reach the attending spot at a resting person's left or right side (thesis ch. 4).

    A 20 m open world (map ``attend``) with the target person at rest in the middle, facing +x;
    the robot starts 1.5–4 m behind him, up to 2 m to either side, heading roughly his way.

    ## Action Space
    ``Box(-1, 1, (2,), float32)``: (v, ω) normalised, mapped linearly to v ∈ [−0.75, 0.75] m/s
    and ω ∈ [−1.2, 1.2] rad/s (another robot: ``AttendParams.for_robot``, its profile's range), then smoothed with the previous executed command by Eq. 4.1
    (``smoothing``: ``"none"`` by default; ``"wsas"``, the thesis' weight scheduling — no
    smoothing in episode 0, Δ = (0.7, 0.9) from episode N = ``SmoothingParams.episodes`` on;
    ``"fixed"``).

    ## Observation Space
    ``Box(667,) float32``: the 662 laser ranges (m, −110°…+110°), the person (x, y) in the robot
    frame (m), the previous executed command (v m/s, ω rad/s; 0 at reset), and α, the person's
    heading relative to the robot's (rad, (−π, π]). ``obs_waypoint`` adds the planner's waypoint
    (x, y) and then ``obs_person_velocity`` his velocity (x, y), both in the robot frame, after α.

    ## Rewards
    Per step r = r_pos + r_ori ∈ [−2, 2]. Position, in the person frame (ρ, φ):
    r_pos = ¾ h(φ) + ¼ k(ρ), with h = 1 at a rewarded spot (1 m to his left/right), −0.5 directly
    behind, −0.75 at the unrewarded spot (side "left"/"right"), −1 from 45° ahead of the spots to
    straight ahead, linear in between; k = 1 on the 1 m ring, 0 at 0.5 m beyond it, −1 at 4 m
    beyond it and at 0.35 m inside it (where the laser reads a collision), linear in between. Orientation: r_ori = 1 while |α| ≤ ε = 10°, then linear to −1 at |α| = 180°.
    A collision (laser minimum < ε_obs = 0.4 m, or body contact; another ``footprint``: a
    return within ε_obs − 0.30 m of it, ``alongside.envs.clearance``) or hitting the person:
    −500 instead. ``obstacle_cost`` > 0 (off by default) subtracts a cost growing linearly from 0
    at ``obstacle_margin`` m of the nearest laser range to ``obstacle_cost`` at ε_obs; ``k_progress``,
    ``spot_bonus``, ``reward_radius`` and the safety ``shield`` (off by default) are described on ``AttendParams``. Formulas and plots: docs/rewards.md.

    ## Episode End
    Terminated on a collision or hitting the person; truncated after ``max_steps`` (1,000) steps
    (the last step stops the robot), or at a stalled action (``info["stall"]``). Reaching a spot
    does not end the episode: the robot must stay there. ``info["episode"]`` adds
    success_left / success_right (final pose within 0.3 m of that spot and |α| < 15°),
    time_to_spot (s, first time at the rewarded spot, NaN if never), collision, hit_person,
    d_spot (final distance to the rewarded spot) and the episode's smoothing weights.

    ## Version History
    * v0: initial version.
    """

    task_cls = AttendingTask


class AttendingVectorEnv(BatchVectorEnv):
    """``num_envs`` attending worlds stepped together (see ``AttendingEnv``)."""

    task_cls = AttendingTask
