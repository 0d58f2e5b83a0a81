"""The deployed follower without a transport: sensor inputs in, a velocity command out.

A ROS 1 node (:mod:`alongside.deploy.ros_node`), a ROS 2 node or a test feeds
:class:`FollowerCore` with what the robot senses, each with the time it arrived:

- a laser scan: ranges (m) with their first angle and increment (rad, robot frame), any beam
  count and field of view that covers the policy's −110°…+110° (resampled to its 662 beams by
  :class:`LaserResampler`);
- the robot's odometry pose (x, y m, yaw rad) in a fixed frame ("odom");
- the target person's pose, in that fixed frame or in the robot frame.

and asks :meth:`FollowerCore.step` for the command at the control rate. The core builds the
union state of thesis Eq. 5.6 exactly as the simulator's ``FollowingTask`` does (beams, the
person in the robot frame, the previous command, α) and hands it to a backend: the torch policy
set (:class:`TorchFollower`, the simulator's own ``ActionGenerator`` path) or an exported ONNX
file (:class:`OnnxFollower`). A missing or stale input (no scan for ``scan_timeout`` s, a NaN
pose, ...) gives a zero command with the reason; no command is ever NaN or outside the
following range.

The robot is the policy set's own (config field ``robot``; an exported file's ``alongside.robot``,
``fetch`` where it names none): its profile (:func:`alongside.sim.robots.load_robot`) bounds every
command and gives the safety shield its footprint and accelerations.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from alongside.deploy.extras import DeployExtras, DeploySighting, in_robot_frame, meta_view
from alongside.deploy.shield import DeployShield, shield_fields, shield_options
from alongside.envs.attend_params import without_shield
from alongside.envs.attending import to_frame, wrap_angle
from alongside.integration.generator import UNION_EXTRA
from alongside.sim.robots import RobotProfile, load_robot
from alongside.sim.world import LaserParams, beam_angles

__all__ = ["CoreParams", "Command", "LaserMount", "LaserResampler", "Backend", "DeployExtras", "DeployShield",
           "TorchFollower", "OnnxFollower", "FollowerCore", "deployed_params", "load_backend", "meta_view",
           "robot_bounds"]



@dataclass(frozen=True)
class CoreParams:
    """How old an input may be, and how much of a scan may be invalid, before the robot stops."""

    scan_timeout: float = 0.5  # s: no scan for this long stops the robot
    odom_timeout: float = 0.5  # s: no odometry for this long stops it
    target_timeout: float = 1.0  # s: no target pose for this long stops it
    max_invalid_beams: float = 0.5  # share of NaN / below-range beams above which a scan is refused
    # how long a decision lasts. "stc" (as in training, thesis Algorithm 3.1): the command is held
    # until the odometry's (v, ω) is within xi of it on both, and at least min_duration s; "fixed":
    # a new decision at every step() call (the control rate)
    step: str = "stc"
    xi: float = 0.3  # m/s and rad/s, the velocity tolerance of stc (Table 3.1)
    min_duration: float = 0.1  # s, the shortest stc action
    max_duration: float = 1.0  # s: decide again after this even if the base never matched (blocked, slow)
    # run the safety shield a policy set trained behind (its config's shield horizon; DeployShield)
    shield: bool = True

    def __post_init__(self) -> None:
        if self.step not in ("stc", "fixed"):
            raise ValueError(f"CoreParams.step={self.step!r}: unknown. Fix: use 'stc' (as in training) or 'fixed'.")
        if not (0 <= self.min_duration < self.max_duration and self.xi > 0):
            raise ValueError(f"CoreParams: need xi > 0 and 0 ≤ min_duration ({self.min_duration}) < max_duration "
                             f"({self.max_duration}). Fix: use xi=0.3, min_duration=0.1, max_duration=1.0.")
        for name in ("scan_timeout", "odom_timeout", "target_timeout"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"CoreParams.{name}={v}: must be a time > 0 s. Fix: use e.g. 0.5.")
        if not 0.0 <= self.max_invalid_beams < 1.0:
            raise ValueError(f"CoreParams.max_invalid_beams={self.max_invalid_beams}: must be in [0, 1). Fix: use 0.5.")


@dataclass(frozen=True)
class Command:
    """One control decision: (v m/s, ω rad/s); ``ok`` False means a stop, ``reason`` why."""

    v: float
    w: float
    ok: bool
    reason: str = ""
    choice: int = -1  # the meta-agent's choice: 0 left attending, 1 navigation, 2 right attending (−1: stopped)


STOP_CHOICE = -1


@dataclass(frozen=True)
class LaserMount:
    """Where the laser sits on the base (base frame: x forward, y left). The policies were trained
    with the laser at the centre; a mounted-off-centre laser's points are re-read from the centre."""

    x: float = 0.0  # m
    y: float = 0.0  # m
    yaw: float = 0.0  # rad

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"LaserMount.{name}={getattr(self, name)}: must be finite. Fix: measure the laser's "
                                 "pose in the base frame (e.g. `rosrun tf tf_echo base_link laser`).")

    @property
    def centred(self) -> bool:
        return self.x == 0.0 and self.y == 0.0 and self.yaw == 0.0


class LaserResampler:
    """A scan of any beam layout → the policy's beams (``laser.n_beams`` evenly over
    ``laser.fov``), float32 m.

    Each policy beam reads the nearest range among the input beams inside its own angular cell
    (a finer laser keeps thin obstacles), or the nearest input beam (a coarser one). A 360°
    scan may start anywhere (−π or 0). Raises ``ValueError`` where the input does not cover the
    policy's field of view. Invalid readings (REP 117): NaN, +inf, and readings above the
    message's ``range_max`` or below its ``range_min`` read as the policy's ``range_max`` (what
    the simulator's laser reads where a beam hits nothing); −inf (too close) as its ``range_min``.
    """

    def __init__(self, angle_min: float, angle_increment: float, n: int, laser: LaserParams = LaserParams(),
                 source: str = "LaserScan", mount: LaserMount = LaserMount()) -> None:
        if not (math.isfinite(angle_min) and math.isfinite(angle_increment) and angle_increment != 0 and n >= 2):
            raise ValueError(f"{source}: angle_min={angle_min}, angle_increment={angle_increment}, {n} ranges: need "
                             "finite angles, a non-zero increment and ≥ 2 ranges. Fix: check the laser driver.")
        self.key = (float(angle_min), float(angle_increment), int(n))
        self.laser, self.mount = laser, mount
        self.angles = float(angle_min) + float(angle_increment) * np.arange(n)  # rad, laser frame
        theta = beam_angles(laser) - mount.yaw  # the policy's beams, as the laser sees them (coverage test)
        inc = abs(angle_increment)
        first = angle_min if angle_increment > 0 else angle_min + (n - 1) * angle_increment
        last = first + (n - 1) * inc
        full = n * inc >= 2 * math.pi - 1e-6
        tol = inc / 2 + 1e-9
        frac = np.empty_like(theta)
        for j, t in enumerate(theta):
            for k in (0, 1, -1):
                u = t + 2 * math.pi * k
                if first - tol <= u <= last + tol or full:
                    frac[j] = (u - first) / inc
                    break
            else:
                raise ValueError(
                    f"{source}: beams cover [{math.degrees(first):.1f}°, {math.degrees(last):.1f}°], narrower than the "
                    f"policy's [{math.degrees(theta[0]):.1f}°, {math.degrees(theta[-1]):.1f}°] (beam at "
                    f"{math.degrees(t):.1f}° missing). Fix: use a laser with a ≥ {math.degrees(laser.fov):.0f}° field "
                    "of view (or merge two scans into one that covers it).")
        spacing = laser.fov / (laser.n_beams - 1)
        h = int(math.floor(spacing / (2 * inc) + 1e-9))  # input beams each side inside a policy beam's cell
        idx = np.rint(frac).astype(np.int64)[:, None] + np.arange(-h, h + 1)[None, :]
        idx = np.mod(idx, n) if full else np.clip(idx, 0, n - 1)
        if angle_increment < 0:  # the message lists its beams clockwise
            idx = n - 1 - idx
        self.index = idx  # (n_beams, 2h + 1) input beam of each policy beam's cell

    def __call__(self, ranges: np.ndarray, range_min: float, range_max: float) -> tuple[np.ndarray, float]:
        """(policy beams (n_beams,) float32 m, share of invalid input beams)."""
        r = np.asarray(ranges, np.float64)
        if r.shape != (self.key[2],):
            raise ValueError(f"LaserScan: {r.size} ranges, but the scan's angles were set up for {self.key[2]}. "
                             "Fix: build a new LaserResampler for the new layout.")
        lp = self.laser
        with np.errstate(invalid="ignore"):
            invalid = np.isnan(r) | (np.isfinite(r) & (r < range_min))
            far = invalid | (r > range_max)
        out = np.where(far, lp.range_max, np.where(r == -np.inf, lp.range_min, r))
        if self.mount.centred:
            beams = out[self.index].min(-1)
        else:
            beams = self._from_centre(out)
        return np.clip(beams, lp.range_min, lp.range_max).astype(np.float32), float(invalid.mean())

    def _from_centre(self, r: np.ndarray) -> np.ndarray:
        """Ranges of an off-centre laser re-read from the base centre: each hit point (no-return
        beams at range_max) is binned by its bearing from the centre; a policy beam reads the
        nearest point in its cell, or where none fell, the nearest beam's value by angle."""
        m, lp = self.mount, self.laser
        a = self.angles + m.yaw
        px, py = m.x + r * np.cos(a), m.y + r * np.sin(a)
        rho, phi = np.hypot(px, py), np.arctan2(py, px)
        spacing = lp.fov / (lp.n_beams - 1)
        j = np.rint((phi + lp.fov / 2) / spacing).astype(np.int64)
        inside = (j >= 0) & (j < lp.n_beams)
        beams = np.full(lp.n_beams, np.inf)
        np.minimum.at(beams, j[inside], rho[inside])
        empty = ~np.isfinite(beams)
        if empty.all():
            return np.full(lp.n_beams, lp.range_max)
        if empty.any():
            k = np.nonzero(~empty)[0]
            beams[empty] = beams[k[np.abs(k[None, :] - np.nonzero(empty)[0][:, None]).argmin(-1)]]
        return beams


class Backend(Protocol):
    """A policy set's decision: ``decide(union (1, n_beams + 5) float32[, extras])`` → (cmd (2,)
    float64 (v m/s, ω rad/s), choice int); ``bounds`` (v_min, v_max, ω_min, ω_max); ``robot``
    (optional, ``fetch`` where absent): the robot profile it drives, a name or a file; ``extras``
    (optional): the :class:`DeployExtras` its sub-policies read, handed in as ``extras``."""

    bounds: np.ndarray

    def decide(self, union: np.ndarray) -> tuple[np.ndarray, int]: ...


def deployed_params(fp):
    """The following task as deployment decides in it: waypoints along straight lines (a
    deployed robot has no map to plan on) and no safety shield (the deployed one,
    :class:`DeployShield`, has no look round and remembers per decision; ``CoreParams(shield=False)``
    turns it off to compare a decision with the simulator's)."""
    return dataclasses.replace(fp, carrot="straight", hidden_nav=None, attend=without_shield(fp.attend))


class TorchFollower:
    """The policy set in torch through the simulator's own path: the meta-agent's greedy
    choice, then ``ActionGenerator`` (σ_nav/σ_att, sub-policies, Fig. 5.3 smoothing), clipped
    to the following range as ``FollowingTask.commands`` does."""

    def __init__(self, policies: str | Path = "shipped") -> None:
        from alongside.tasks.follow_config import follow_params
        from alongside.tasks.policy_sets import load_policy_set
        from alongside.integration.generator import ActionGenerator

        self.sub, self.meta, cfg = load_policy_set(policies)
        self.robot = cfg.robot  # the profile its four runs were trained for (load_policy_set checks they agree)
        self.params = follow_params(cfg)
        self.extras = DeployExtras.of(self.sub, self.params.generator.side_widen)
        # the person always known ("oracle"), or in line of sight only ("visible": the meta-agent
        # reads DeploySighting.extra after the union state, his belief runs on predict_horizon s)
        self.target_obs, self.predict_horizon = self.params.target_obs, self.params.predict_horizon
        self.shield = self.params.attend.shield  # s: the horizon of the shield it trained behind (None: none)
        self.shield_options = shield_options(self.params.attend)  # its options (DeployShield runs them)
        self.generator = ActionGenerator(self.sub, self.params.generator)
        self.bounds = self.params.bounds

    def decide(self, union: np.ndarray, extras: dict[str, np.ndarray] | None = None) -> tuple[np.ndarray, int]:
        n = union.shape[1] - UNION_EXTRA
        extras = dict(extras or {})
        obs = meta_view(union, self.params.person_clip)
        if self.target_obs == "visible":
            obs = np.concatenate([obs, _sighting(extras.pop("sighting", None), type(self).__name__)], -1)
        idx = self.meta.act(obs, deterministic=True)
        prev = np.asarray(union[:, n + 2:n + 4], np.float64)
        d = np.hypot(union[:, n].astype(np.float64), union[:, n + 1].astype(np.float64))
        cmd, _, acted = self.generator(union, idx, prev, d, extras or None)
        b = self.bounds
        return np.clip(cmd, b[[0, 2]], b[[1, 3]])[0], int(acted[0])


def _sighting(value: np.ndarray | None, who: str) -> np.ndarray:
    if value is None:
        raise ValueError(f"{who}.decide: this follower sees the person in line of sight only; extras['sighting'] "
                         "is missing. Fix: pass DeploySighting.extra(t, yaw) (FollowerCore does).")
    return np.asarray(value, np.float32)


class OnnxFollower:
    """An exported follower (``alongside export POLICY_SET --onnx F.onnx``) in onnxruntime."""

    def __init__(self, path: str | Path) -> None:
        from alongside.deploy.onnx_runtime import OnnxPolicy

        self.policy = OnnxPolicy(path)
        md = self.policy.metadata
        if md.get("kind") != "follower":
            raise ValueError(f"--onnx {path}: holds a '{md.get('kind')}' graph, not a follower. Fix: export a policy "
                             "set (a folder with nav/, left/, right/, meta/, or 'shipped').")
        b = md["bounds"]
        self.bounds = np.array([b["v_min_mps"], b["v_max_mps"], b["w_min_radps"], b["w_max_radps"]])
        self.robot = self.policy.robot  # "fetch" for a file exported before the metadata named its robot
        self.extras = DeployExtras.from_meta(md.get("extras"))
        self.shield = md.get("shield_s")
        self.target_obs = md.get("target_obs", "oracle")  # a file exported before it recorded it: oracle
        self.predict_horizon = float(md.get("predict_horizon_s", 2.0))
        self.shield_options = md.get("shield_options")  # None in a file exported before it recorded them
        try:
            shield_fields(self.shield_options)
        except ValueError as e:
            raise ValueError(f"--onnx {path}: metadata field 'alongside.shield_options': {e}") from None

    def decide(self, union: np.ndarray, extras: dict[str, np.ndarray] | None = None) -> tuple[np.ndarray, int]:
        feed = {"union": union}
        if self.target_obs == "visible":
            feed["sighting"] = _sighting((extras or {}).get("sighting"), type(self).__name__)
        if self.extras is not None:
            if extras is None:
                raise ValueError("OnnxFollower.decide: this follower's sub-policies read waypoints or the person's "
                                 "velocity; extras= is missing. Fix: pass DeployExtras.compute(union, velocity).")
            feed["extras"] = self.extras.pack(extras)
        out = self.policy(**feed)
        return np.asarray(out["cmd"][0], np.float64), int(out["choice"][0])


def load_backend(policy: str | Path = "shipped", onnx: str | Path | None = None) -> Backend:
    """An ONNX file's backend where ``onnx`` is given, else the torch policy set ``policy``."""
    return OnnxFollower(onnx) if onnx is not None else TorchFollower(policy)


TRACK_DT = 0.1  # s: the person's velocity is his displacement over at least this long
TRACK_KEEP = 1.0  # s of target poses kept for it


@dataclass
class _Stamped:
    value: np.ndarray | None = None
    t: float = -math.inf
    error: str = ""  # why the last message was refused ("" when it was taken)


def robot_bounds(bounds: np.ndarray, profile: RobotProfile, source: str = "the policy") -> np.ndarray:
    """(v_min, v_max, ω_min, ω_max): a backend's range within the robot's own
    (``RobotProfile.bounds``); a range that leaves the robot no command is refused."""
    b, r = np.asarray(bounds, np.float64), np.asarray(profile.bounds, np.float64)
    out = np.array([max(b[0], r[0]), min(b[1], r[1]), max(b[2], r[2]), min(b[3], r[3])])
    if not (out[0] < out[1] and out[2] < out[3]):
        raise ValueError(f"{source}: its range v [{b[0]:g}, {b[1]:g}] m/s, ω [{b[2]:g}, {b[3]:g}] rad/s lies outside "
                         f"robot {profile.name!r}'s (v [{r[0]:g}, {r[1]:g}], ω [{r[2]:g}, {r[3]:g}]). Fix: run a "
                         "policy set trained for this robot (alongside train ... --robot).")
    return out


class FollowerCore:
    """Inputs → command, with stale-input handling (see the module docstring). Times are in
    seconds on one clock (the node's, ROS time or simulated time). The robot is the backend's
    (``backend.robot``, ``fetch`` where it names none): ``profile``, whose range bounds every
    command (``bounds``) and whose footprint and accelerations the shield uses."""

    def __init__(self, backend: Backend, params: CoreParams = CoreParams(), laser: LaserParams = LaserParams(),
                 mount: LaserMount = LaserMount()) -> None:
        self.backend, self.params, self.laser, self.mount = backend, params, laser, mount
        self.profile = load_robot(getattr(backend, "robot", "fetch"))
        self.bounds = robot_bounds(backend.bounds, self.profile, type(backend).__name__)
        self._resampler: LaserResampler | None = None
        self._scan, self._odom, self._target = _Stamped(), _Stamped(), _Stamped()
        self.prev_cmd = np.zeros(2)  # the last command sent (0 after a stop): part of the union state
        self.last: Command = Command(0.0, 0.0, False, "no command yet")
        self._vel = np.full(2, np.nan)  # measured (v, ω) of the last odometry
        self._decided_at: float | None = None  # when the held command was decided (stc)
        self._track: list[tuple[float, np.ndarray]] = []  # the target's recent (t, fixed-frame x, y)
        # a set that sees the person in line of sight only: the tracker's poses are its sightings
        visible = getattr(backend, "target_obs", "oracle") == "visible"
        self.sighting = DeploySighting(getattr(backend, "predict_horizon", 2.0)) if visible else None
        horizon = getattr(backend, "shield", None)
        self.shield = (DeployShield(horizon, laser, self.profile, getattr(backend, "shield_options", None))
                       if params.shield and horizon else None)

    # ---- inputs ---------------------------------------------------------------------------
    def on_scan(self, ranges: np.ndarray, angle_min: float, angle_increment: float, range_min: float,
                range_max: float, t: float) -> None:
        """A laser scan (ranges m, angles rad in the robot frame). Raises ``ValueError`` where its
        layout cannot be resampled to the policy's beams (e.g. a narrower field of view)."""
        key = (float(angle_min), float(angle_increment), len(ranges))
        if self._resampler is None or self._resampler.key != key:
            self._resampler = None
            try:
                self._resampler = LaserResampler(angle_min, angle_increment, len(ranges), self.laser,
                                                 mount=self.mount)
            except ValueError as exc:
                self._scan = _Stamped(None, t, str(exc))
                raise
        beams, bad = self._resampler(ranges, range_min, range_max)
        if bad > self.params.max_invalid_beams:
            self._scan = _Stamped(None, t, f"scan has {bad:.0%} invalid beams (NaN or below range_min)")
        else:
            self._scan = _Stamped(beams, t)

    def on_odom(self, x: float, y: float, yaw: float, t: float, v: float = math.nan, w: float = math.nan) -> None:
        """The robot's pose (m, m, rad) in the fixed frame and its measured (v m/s, ω rad/s)
        (NaN: unknown; stc then holds each command for max_duration)."""
        pose = np.array([x, y, yaw], np.float64)
        ok = np.all(np.isfinite(pose))
        self._odom = _Stamped(pose if ok else None, t, "" if ok else "odometry pose is not finite (NaN/inf)")
        self._vel = np.array([v, w], np.float64)

    def on_target(self, x: float, y: float, yaw: float, t: float, robot_frame: bool = False) -> None:
        """The target person's pose (m, m, rad) in the fixed frame, or with ``robot_frame`` in the
        robot's frame at time t (it is then put in the fixed frame with the latest odometry)."""
        pose = np.array([x, y, yaw], np.float64)
        if not np.all(np.isfinite(pose)):
            self._target = _Stamped(None, t, "target pose is not finite (NaN/inf)")
            self._track = []
            return
        if robot_frame:
            r = self._odom.value
            if r is None:
                self._target = _Stamped(None, t, "target given in the robot frame before any odometry")
                return
            c, s = math.cos(r[2]), math.sin(r[2])
            pose = np.array([r[0] + c * x - s * y, r[1] + s * x + c * y, r[2] + yaw])
        self._target = _Stamped(pose, t)
        if self._track and t <= self._track[-1][0]:  # not newer (a repeat, or the clock went back): start afresh
            self._track = []
        self._track = [e for e in self._track if t - e[0] <= TRACK_KEEP] + [(t, pose[:2].copy())]
        if self.sighting is not None:
            self.sighting.seen(pose[:2], pose[2], self._tracked_velocity(), t)

    def _tracked_velocity(self) -> np.ndarray:
        """(2,) m/s, fixed frame: the target's displacement since the newest pose at least
        ``TRACK_DT`` s older than the latest (the simulator's step; the oldest kept where none
        is), 0 with a single pose — as the simulator tracks it."""
        if len(self._track) < 2:
            return np.zeros(2)
        t1, p1 = self._track[-1]
        older = [e for e in self._track[:-1] if t1 - e[0] >= TRACK_DT - 1e-6]
        t0, p0 = older[-1] if older else self._track[0]
        return (p1 - p0) / (t1 - t0)

    def person_velocity(self) -> np.ndarray:
        """(2,) m/s: the target's velocity in the robot frame: his tracked velocity, or for a set
        that sees him in line of sight only his velocity when last seen (``DeploySighting``)."""
        if self._odom.value is None:
            return np.zeros(2)
        return in_robot_frame(self._tracked_velocity() if self.sighting is None else self.sighting.vel,
                              self._odom.value[2])

    def person(self, t: float) -> np.ndarray:
        """(3,) the target's pose as the follower knows him at time t (fixed frame): the latest
        pose, or for a set that sees him in line of sight only the belief from his last sighting
        and his heading then."""
        if self.sighting is None:
            return self._target.value
        return np.r_[self.sighting.believed(t), self.sighting.heading]

    def refuse(self, which: str, reason: str, t: float) -> None:
        """Mark an input ("scan", "odom" or "target") as refused at time t: the robot stops with
        ``reason`` until a good one arrives."""
        slots = {"scan": "_scan", "odom": "_odom", "target": "_target"}
        if which not in slots:
            raise ValueError(f"FollowerCore.refuse: input {which!r} is unknown. Fix: use one of {list(slots)}.")
        setattr(self, slots[which], _Stamped(None, t, reason))

    # ---- the decision ---------------------------------------------------------------------
    def _stale(self, t: float) -> str:
        p = self.params
        # a set that sees the person in line of sight only goes on from its belief while he is hidden
        target_timeout = math.inf if self.sighting is not None else p.target_timeout
        for name, s, limit in (("scan", self._scan, p.scan_timeout), ("odometry", self._odom, p.odom_timeout),
                               ("target pose", self._target, target_timeout)):
            if s.error:
                return s.error
            if s.t == -math.inf:
                return f"no {name} yet"
            age = t - s.t
            if age > limit:
                return f"no {name} for {age:.2f} s (limit {limit} s)"
            if age < -limit:
                return f"{name} is {-age:.2f} s in the future (clock jumped back?)"
        return ""

    def union(self, t: float | None = None) -> np.ndarray:
        """(1, n_beams + 5) float32: the union state of Eq. 5.6 from the latest inputs (which
        must all be there): beams, the person in the robot frame (as known at time t, ``person``;
        None: his latest pose's time), the previous command, α."""
        robot, person = self._odom.value, self.person(self._target.t if t is None else t)
        rel = to_frame(person[:2], robot)
        alpha = wrap_angle(person[2] - robot[2])
        return np.concatenate([self._scan.value, rel, self.prev_cmd, [alpha]]).astype(np.float32)[None, :]

    def step(self, t: float) -> Command:
        """The command to send at time t (s); a stop (zero) with its reason when an input is
        missing, stale or invalid, or the policy gave a non-finite value."""
        reason = self._stale(t)
        if not reason and self._holding(t):
            return self.last
        if not reason:
            union = self.union(t)
            spec = getattr(self.backend, "extras", None)
            person_vel = self.person_velocity()
            extras = {} if spec is None else spec.compute(union, person_vel[None, :])  # robust sub-policies
            if self.sighting is not None:  # τ and his last seen velocity
                extras["sighting"] = self.sighting.extra(t, self._odom.value[2])
            cmd, choice = self.backend.decide(union, extras) if extras else self.backend.decide(union)
            if not np.all(np.isfinite(cmd)):
                reason = f"policy gave a non-finite command {cmd.tolist()}"
        if reason:
            self.prev_cmd = np.zeros(2)
            self._decided_at = None
            self.last = Command(0.0, 0.0, False, reason, STOP_CHOICE)
            return self.last
        b = self.bounds
        cmd = np.clip(cmd, b[[0, 2]], b[[1, 3]])
        if self.shield is not None:
            robot, person = self._odom.value, self.person(t)
            vel = np.where(np.isfinite(self._vel), self._vel, self.prev_cmd)  # unknown: as last commanded
            cmd = np.clip(self.shield(cmd, vel, self._scan.value, robot, to_frame(person[:2], robot), person_vel, b),
                          b[[0, 2]], b[[1, 3]])
        self.prev_cmd = cmd.copy()
        self._decided_at = t
        self.last = Command(float(cmd[0]), float(cmd[1]), True, "", choice)
        return self.last

    def _holding(self, t: float) -> bool:
        """stc: the held command goes on (younger than min_duration, or the base's velocity not
        yet within xi of it, and younger than max_duration)."""
        p = self.params
        if p.step == "fixed" or self._decided_at is None:
            return False
        age = t - self._decided_at
        if age < 0 or age >= p.max_duration:
            return False
        matched = bool(np.all(np.abs(self._vel - self.prev_cmd) < p.xi))  # NaN: never matched
        return age < p.min_duration - 1e-6 or not matched  # 1 µs: stamps carry whole nanoseconds
