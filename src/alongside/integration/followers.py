"""Every follower the following evaluations compare, by name (``alongside follow --policies``):
the rule-based ``dwa`` and ``sfm`` (``rule_followers``: (v, ω) on the continuous interface), and
the hand-written meta-policies ``switch`` (the distance switch) and ``random`` (random choices),
which pick a frozen sub-policy on the discrete interface as a trained meta-agent does.

The two meta-policies choose among sub-policies, whose robust kinds read what only the task can
compute (a planner's waypoints, the tracked person: ``FollowingTask.subpolicy_extras``), so they
run on the discrete interface, where the env's action generator turns a choice into (v, ω); the
env, its metrics and the episodes are the same for all four.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from alongside.envs.attend_params import without_shield
from alongside.integration.following import FollowParams
from alongside.integration.generator import NAV, UNION_EXTRA, robot_side
from alongside.integration.rule_followers import DwaFollower, RuleParams, SfmFollower

__all__ = ["FOLLOWERS", "DistanceSwitch", "RandomChoices", "UnionView", "make_follower", "rule_params_for"]

FOLLOWERS = ("dwa", "sfm", "switch", "random")


class DistanceSwitch:
    """A hand-written meta-policy over the union state: navigation while the person (as the
    follower knows him) is ξ or farther away, else the attending policy of the side the robot is
    on. What the thesis' Fig. 5.6 shows the trained agent doing; a reference row and a test of
    the generator. Reads the first n_beams + 5 values of any following observation."""

    def __init__(self, xi: float = 2.0, n_beams: int = 662) -> None:
        self.xi, self.n = float(xi), int(n_beams)

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        o = np.asarray(obs, np.float64)[:, :self.n + UNION_EXTRA]
        return np.where(np.hypot(o[:, self.n], o[:, self.n + 1]) >= self.xi, NAV, robot_side(o)).astype(np.int64)


class RandomChoices:
    """An untrained meta-agent: each step one of the three sub-policies at random. World b's
    t-th choice is drawn from a counter-based generator keyed by (seed, b, t) — a SplitMix64
    hash of the three — so it does not depend on how many worlds run together."""

    def __init__(self, seed: int = 0) -> None:
        self.seed, self.calls = int(seed), 0

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        b = np.asarray(obs).shape[0]
        with np.errstate(over="ignore"):
            x = (np.uint64(self.seed) * np.uint64(0x9E3779B97F4A7C15) + np.arange(b, dtype=np.uint64)
                 * np.uint64(0xBF58476D1CE4E5B9) + np.uint64(self.calls) * np.uint64(0x94D049BB133111EB))
            for shift, mul in ((30, 0xBF58476D1CE4E5B9), (27, 0x94D049BB133111EB)):
                x = (x ^ (x >> np.uint64(shift))) * np.uint64(mul)
            x ^= x >> np.uint64(31)
        self.calls += 1
        return (x % np.uint64(3)).astype(np.int64)


class UnionView:
    """A policy trained on a shorter observation (a meta-agent trained under ``target_obs="oracle"``
    reads 667 values) acting on a longer one: it reads the first ``width`` values — under
    ``"visible"`` the union state with the person as believed — and not what follows (τ, his
    last seen velocity)."""

    def __init__(self, agent, width: int | None = None) -> None:
        self.agent = agent
        self.width = int(width if width is not None else agent.obs_dim)

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        return self.agent.act(np.asarray(obs)[:, :self.width], deterministic=deterministic)


def rule_params_for(params: FollowParams, sim_params=None) -> RuleParams:
    """The rule-based followers' robot: the simulator's acceleration limits, and its body. The
    Fetch (``AttendParams.footprint`` None): the disc kept clear of every return, at least the
    robot's circle + 0.05 m (the default 0.45 m holds its 0.30 m). Another footprint (a robot
    profile's box) is judged as itself, at every predicted pose, kept as far clear of every return
    as the Fetch's disc keeps beyond its body (0.45 − 0.30 = 0.15 m; at least the env's collision
    skin + 0.05 m), its laser ``AttendParams.laser_x`` ahead of the turning point."""
    from alongside import sim
    from alongside.envs.clearance import THESIS_RADIUS, skin

    rp, base, att = (sim_params or sim.SimParams()).robot, RuleParams(), params.attend
    body = {} if att.footprint is None else {
        "footprint": att.footprint, "laser_x": float(att.laser_x),
        "margin": max(base.clearance - THESIS_RADIUS, skin(att.eps_obs) + 0.05)}
    return dataclasses.replace(base, accel_v=rp.max_accel_v, accel_w=rp.max_accel_w,
                               clearance=max(base.clearance, att.robot_radius + 0.05), **body)


def make_follower(name: str, params: FollowParams, seed: int = 0, rule: RuleParams | None = None,
                  sim_params=None) -> tuple[object, FollowParams]:
    """(the policy, the FollowParams to run it with) for ``name`` in ``FOLLOWERS``, from the
    following params of an evaluation (``params``: map-independent settings, ``target_obs``, the
    episode length). ``dwa`` / ``sfm``: the continuous interface with the attending observation,
    no safety shield (their own clearance replaces it; the options of a shield go with it); ``switch`` / ``random``: the discrete
    interface (the env then needs sub-policies). ``rule`` None: ``rule_params_for`` the robot of
    ``params`` and ``sim_params``."""
    if name in ("dwa", "sfm"):
        fp = dataclasses.replace(params, interface="continuous", obs_mode="attending",
                                 attend=without_shield(params.attend))
        cls = DwaFollower if name == "dwa" else SfmFollower
        return cls(fp, rule or rule_params_for(params, sim_params), sim_params), fp
    if name == "switch":
        return DistanceSwitch(params.xi), dataclasses.replace(params, interface="discrete", obs_mode="attending")
    if name == "random":
        return RandomChoices(seed), dataclasses.replace(params, interface="discrete", obs_mode="attending")
    raise ValueError(f"follower {name!r}: unknown. Fix: use one of {list(FOLLOWERS)} (or a policy-set folder).")
