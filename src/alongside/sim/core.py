"""The simulator's functions: plain calls over a ``SimState`` and ``SimParams``.

Each call advances or reads all B worlds at once through the compiled kernels; there is no
Python loop over worlds or ticks here.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from alongside.sim import kernels
from alongside.sim.world import (
    LaserParams,
    PedestrianParams,
    RealismParams,
    RobotParams,
    SimParams,
    SimState,
    WalkerParams,
    beam_angles,
)

__all__ = ["StepSpec", "beam_tables", "scan", "near_min_range", "tick", "advance", "coast", "STEP_MODES"]

STEP_MODES = {"stc": kernels.STEP_STC, "odometry": kernels.STEP_ODOMETRY, "fixed": kernels.STEP_FIXED}


@functools.lru_cache(maxsize=16)
def beam_tables(laser: LaserParams) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of every beam angle in the robot frame, float32 (n_beams,)."""
    a = beam_angles(laser)
    ca, sa = np.cos(a).astype(np.float32), np.sin(a).astype(np.float32)
    ca.setflags(write=False)
    sa.setflags(write=False)
    return ca, sa


def _geo(state: SimState) -> tuple:
    g, h = state.geometry, state.humans
    return g.circles, g.n_circles, g.boxes, g.n_boxes, g.segments, g.n_segments, h.pose, h.radius, h.n


def scan(state: SimState, params: SimParams, out: np.ndarray | None = None, active: np.ndarray | None = None) -> np.ndarray:
    """Laser ranges of every world, (B, n_beams) float32 in metres. With ``active`` (B,) bool,
    only those rows of ``out`` are written (and only those worlds draw noise)."""
    laser = params.laser
    ca, sa = beam_tables(laser)
    if out is None:
        out = np.empty((state.batch, laser.n_beams), np.float32)
    kernels.scan(state.robot.pose, *_geo(state), ca, sa, laser.range_min, laser.range_max,
                 laser.noise_std, laser.dropout, laser.spurious, state.rng,
                 np.ones(state.batch, bool) if active is None else np.ascontiguousarray(active, bool), out)
    return out


def near_min_range(state: SimState, params: SimParams, eps: float) -> np.ndarray:
    """(B,) float32: the scan's minimum where it is below eps, else some value ≥ eps."""
    laser = params.laser
    ca, sa = beam_tables(laser)
    out = np.empty(state.batch, np.float32)
    kernels.near_min_range(state.robot.pose, *_geo(state), ca, sa, laser.range_min, laser.range_max, float(eps), out)
    return out


@functools.lru_cache(maxsize=16)
def _packed(p: PedestrianParams | WalkerParams | RealismParams) -> np.ndarray:
    """Parameters packed for the kernels, once per parameter set (not per step)."""
    a = p.array()
    a.setflags(write=False)
    return a


_DISC = np.zeros(4)  # the disc's footprint packing (RobotParams.footprint), shared: no hashing per call
_DISC.setflags(write=False)


@functools.lru_cache(maxsize=16)
def _footprint(robot: RobotParams) -> np.ndarray:
    """A rectangle's packing for the kernels, once per parameter set."""
    a = robot.footprint()
    a.setflags(write=False)
    return a


def _dyn(state: SimState, params: SimParams) -> tuple:
    r, h, g = state.robot, state.humans, state.geometry
    rp = params.robot
    return (params.dt, rp.radius, _DISC if rp.length == 0.0 else _footprint(rp), rp.max_accel_v, rp.max_accel_w, rp.odom_noise_v, rp.odom_noise_w,
            r.pose, r.vel, r.cmd, r.odom, r.contact, state.rng,
            g.circles, g.n_circles, g.boxes, g.n_boxes, g.segments, g.n_segments,
            h.pose, h.radius, h.kind, h.speed, h.path, h.path_len, h.path_idx, h.loop, h.dwell, h.wait, h.n,
            _packed(params.pedestrians),
            h.vel, h.yields, h.memory, h.clock, _packed(params.walkers), _packed(params.realism), r.applied, r.est)


def tick(state: SimState, params: SimParams) -> None:
    """Advance every world by one physics tick (params.dt) under its current command."""
    kernels.tick(*_dyn(state, params))


@dataclass(frozen=True)
class StepSpec:
    """How long one agent action lasts (SPEC §2, thesis Algorithm 3.1 and its baselines)."""

    procedure: str = "stc"  # "stc" (ours) | "odometry" (openai_ros) | "fixed" (gym-gazebo)
    xi: float = 0.3  # m/s and rad/s, velocity tolerance of the odometry test (Table 3.1)
    eps_obs: float = 0.4  # m, laser range that counts as a crash (Table 3.1)
    min_duration: float = 0.1  # s, shortest stc/odometry action before the odometry test may end it
    # (Algorithm 3.1's "sleep for some time"); stc still checks terminals every tick
    stall_limit: float = 30.0  # s, an action longer than this marks the world stalled
    fixed_duration: float = 0.1  # s, duration of a "fixed" action (gym-gazebo)

    def __post_init__(self) -> None:
        if self.procedure not in STEP_MODES:
            raise ValueError(f"step procedure {self.procedure!r} is unknown. Fix: use one of {sorted(STEP_MODES)}.")
        for name in ("xi", "eps_obs", "stall_limit", "fixed_duration"):
            if not getattr(self, name) > 0:
                raise ValueError(f"StepSpec.{name}={getattr(self, name)}: must be > 0.")
        if not self.min_duration >= 0:
            raise ValueError(f"StepSpec.min_duration={self.min_duration}: must be ≥ 0.")

    @property
    def mode(self) -> int:
        return STEP_MODES[self.procedure]


def advance(state: SimState, params: SimParams, step: StepSpec, goal: np.ndarray, eps_goal: np.ndarray,
            last: np.ndarray | None = None, active: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Carry out the commands in ``state.robot.cmd`` for one agent action in every active world.

    goal (B, 2) m and eps_goal (B,) m: the goal test of stc (eps_goal < 0 disables it).
    last (B,) bool: this is the episode's last step, stop the robot after it.
    Returns (duration (B,) s, stalled (B,) bool); inactive worlds read 0 s.
    """
    b = state.batch
    laser = params.laser
    ca, sa = beam_tables(laser)
    last = np.zeros(b, bool) if last is None else np.ascontiguousarray(last, bool)
    active = np.ones(b, bool) if active is None else np.ascontiguousarray(active, bool)
    out_time = np.zeros(b)
    out_stalled = np.zeros(b, bool)
    kernels.advance(step.mode, active, last, np.ascontiguousarray(goal, np.float64),
                    np.ascontiguousarray(eps_goal, np.float64), step.eps_obs, step.xi, step.min_duration,
                    step.stall_limit, max(1, int(round(step.fixed_duration / params.dt))), *_dyn(state, params), ca, sa,
                    laser.range_min, laser.range_max, out_time, out_stalled)
    return out_time, out_stalled


def coast(state: SimState, params: SimParams, active: np.ndarray | None = None) -> np.ndarray:
    """The scan-lag model (``RealismParams.scan_lag``): after the scan, every active world moves
    on under its command for a uniform [0, scan_lag] (whole ticks), the time between a real
    laser's scan and the next command. Returns the extra time (B,) s (zeros when scan_lag is 0)."""
    out = np.zeros(state.batch)
    ticks = int(round(params.realism.scan_lag / params.dt))
    if ticks > 0:
        active = np.ones(state.batch, bool) if active is None else np.ascontiguousarray(active, bool)
        kernels.coast(ticks, active, *_dyn(state, params), out)
    return out
