"""One follower on one family of the field's scenes: what every field evaluation shares — the
report's cells (:mod:`alongside.reproduce.field`) and the training's choice of its attending
policy (:mod:`alongside.reproduce.field_train`)."""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

__all__ = ["field_scenes", "with_options", "field_params", "run_follower"]


@functools.lru_cache(maxsize=32)
def field_scenes(robot: str, family: str, n: int, split: str = "validation") -> tuple:
    """The first ``n`` scenes of ``family`` of ``split``, the target's speed capped for ``robot``
    (drawn once: every follower of a robot runs the same ones)."""
    from alongside.sim.field import FieldParams, field_suite
    from alongside.sim.robots import load_robot

    return tuple(field_suite(n, split, (family,), FieldParams.for_robot(load_robot(robot))))


def with_options(cfg, follow: dict[str, Any]):
    """A following config as a field evaluation runs it: the target in line of sight, ``follow``
    (``FOLLOW_OPTIONS``) set."""
    return dataclasses.replace(cfg, target_obs="visible", **follow)


def field_params(cfg, follow, max_steps: int):
    """The ``FollowParams`` a field evaluation runs ``cfg`` with: ``with_options``'s config (the
    target in line of sight, ``follow``'s options, a dict or its items), at most ``max_steps``."""
    from alongside.tasks.follow_config import follow_params

    return dataclasses.replace(follow_params(with_options(cfg, dict(follow))), max_steps=max_steps)


def run_follower(method: str, robot: str, family: str, episodes: int, split: str, sub, cfg,
                 follow: tuple[tuple[str, Any], ...] = (), max_steps: int | None = None, meta=None,
                 seed: int = 0) -> dict[str, Any]:
    """``evaluate_follow``'s result for ``method`` (``proposed``: the meta-agent ``meta`` over the
    sub-policies ``sub``; a rule follower of ``make_follower`` otherwise, ``seed`` its generator's
    offset) on ``episodes`` scenes of ``family`` of ``split`` (validation or select), with the
    following config ``cfg`` and ``follow``'s options, each scene's own step budget unless
    ``max_steps`` caps it."""
    from alongside.integration.followers import UnionView, make_follower
    from alongside.tasks.follow_eval import SELECT_SEED, VAL_SEED, evaluate_follow
    from alongside.tasks.robot import robot_sim_params

    sp = robot_sim_params(robot)
    scenes = field_scenes(robot, family, episodes, split)
    base = field_params(cfg, follow, max_steps or max(sc.max_steps for sc in scenes))
    if method == "proposed":
        policy, params, policies = UnionView(meta), base, sub
    else:
        policy, params = make_follower(method, base, seed=VAL_SEED + seed, sim_params=sp)
        policies = sub if params.interface == "discrete" else None
    return evaluate_follow(policy, params, episodes, VAL_SEED if split == "validation" else SELECT_SEED, scenes,
                           policies, sim_params=sp)
