"""Policy sets: the frozen sub-policies and the meta-agent of a follower, loaded and checked,
written for shipping, and the registered ``alongside/Following-v0`` env that loads them by name.

A *policy set* is a folder with the four run folders of a follower, each holding its
``policy.pt``::

    nav/    navigation SAC (thesis ch. 3)        left/   left attending SAC (ch. 4)
    right/  right attending (e.g. a mirror)      meta/   the Double-DQN meta-agent (ch. 5)
    manifest.json   the command, revision and validation figures that made it, and the
                    following options (``follow_options``) the set is driven with

A manifest's ``follow_options`` (config fields of ``FOLLOW_OPTIONS``, chosen on the selection
scenes after training: ``reproduce field --ship`` with them) are set on the meta-agent's config
whenever the set is loaded; a command line's own value of one overrides it.

The package ships several (``alongside/policies/<name>/``), each selectable by its name:
``follow`` (also ``shipped``, the default), made by ``alongside reproduce follow``, and ``crowd``,
by ``alongside reproduce dynamic``. Any other name is a folder's path. A set's four runs drive one
robot (config field ``robot``): a set of mixed robots is refused.
"""

from __future__ import annotations

import dataclasses
import json
from importlib import resources
from pathlib import Path
from typing import Any


from alongside.agents import DoubleDQN
from alongside.envs.mirror import MirroredPolicy
from alongside.integration.following import FollowingVectorEnv, FollowParams, FollowingEnv
from alongside.integration.generator import SubPolicies
from alongside.training.checkpoint import atomic_write_json, load_checkpoint, save_checkpoint
from alongside.training.config import check_robot
from alongside.training.policies import load_policy, policy_file, policy_kind
from alongside.tasks.attend import attend_params
from alongside.tasks.nav import nav_params

__all__ = ["FOLLOW_OPTIONS", "SHIPPED", "set_options", "shipped_policy_set", "shipped_sets", "policy_set_folder", "load_subpolicies", "load_policy_set",
           "write_policy_set", "FollowEnv", "FollowVectorEnv", "resolve_run", "check_run"]



SHIPPED = "shipped"  # the name of the default policy set inside the package ("follow")
# following config fields chosen after training, for every follower (docs/following.md)
FOLLOW_OPTIONS = ("predict_horizon", "hidden_nav", "shield", "shield_clear", "shield_person",
                  "shield_spread", "side_widen")


def shipped_policy_set(name: str = "follow") -> Path:
    """The folder of a policy set shipped in the package (default: ``follow``, the follower)."""
    return Path(str(resources.files("alongside") / "policies" / name))


def shipped_sets() -> list[str]:
    """The names of the policy sets shipped in the package (folders with a meta-agent)."""
    root = Path(str(resources.files("alongside") / "policies"))
    return sorted(p.name for p in root.iterdir() if (p / "meta" / "policy.pt").exists()) if root.is_dir() else []


def policy_set_folder(name: str | Path) -> Path:
    """A policy set's folder: ``shipped`` or a shipped set's name (``follow``, ``crowd``) → the
    package's; anything else is a folder's path."""
    if str(name) == SHIPPED:
        return shipped_policy_set()
    if isinstance(name, str) and name in shipped_sets():
        return shipped_policy_set(name)
    return Path(name)


def resolve_run(run: str | Path | None, part: str) -> Path:
    return shipped_policy_set() / part if run is None or str(run) == SHIPPED else Path(run)


def check_run(path: Path, want: str, flag: str) -> None:
    if not (path / "policy.pt").exists():
        raise ValueError(f"{flag} {path}: no policy.pt there. Fix: give a finished run folder (`alongside train "
                         f"{want} --out ...`), or leave {flag} out to use the shipped policy.")
    kind = policy_kind(path)
    if kind != want:
        raise ValueError(f"{flag} {path}: holds a policy of kind '{kind or 'unknown'}', not '{want}'. Fix: pass a "
                         f"`alongside train {want}` run folder as {flag}.")


def load_subpolicies(nav: str | Path | None = None, left: str | Path | None = None,
                     right: str | Path | None = None, robot: str | None = None) -> SubPolicies:
    """The three frozen sub-policies from their run folders (None: the shipped ones), checked:
    a navigation run as ``nav``, attending runs of the left and the right side, observations of
    the layouts the action generator feeds them, all three trained for one robot (``robot``:
    this one; None: the navigation run's). Each run's best.pt where it kept one (its best
    periodic evaluation round), else its policy.pt; ``sources`` names the files."""
    paths = {"nav": resolve_run(nav, "nav"), "left": resolve_run(left, "left"), "right": resolve_run(right, "right")}
    check_run(paths["nav"], "nav", "--nav")
    nav_agent, nav_cfg = load_policy(paths["nav"], "nav", "auto")
    robot = nav_cfg.robot if robot is None else robot
    check_robot(f"--nav {paths['nav']}", nav_cfg.robot, robot,
                f"give sub-policies trained with --robot {robot}, or drive robot {nav_cfg.robot!r} (--robot {nav_cfg.robot})")
    nav = nav_params(nav_cfg, final_speed=True)
    view = nav.view
    agents, cfgs = {}, {}
    for side in ("left", "right"):
        flag = f"--{side}"
        check_run(paths[side], "attend", flag)
        agent, cfg = load_policy(paths[side], "attend", "auto")
        check_robot(f"{flag} {paths[side]}", cfg.robot, robot,
                    f"give a {side} attending run trained with --robot {robot} (sub-policies of one robot)")
        if cfg.side != side:
            raise ValueError(f"{flag} {paths[side]}: attends the {cfg.side} side, not the {side}. Fix: pass a "
                             f"{side} run, or make one with `alongside mirror {paths[side]} --out RUN`.")
        if cfg.net == "mlp":
            raise ValueError(f"{flag} {paths[side]}: an 'mlp' attending policy reads the whole observation as one "
                             "vector; the action generator feeds the laser layout (662 beams + 5). Fix: train it with "
                             "--net cnn or --net sectors.")
        agents[side], cfgs[side] = agent, cfg
    # what each attending policy reads beyond the union state, and its velocity range: both sides alike
    reads = {side: (c.obs_waypoint, c.obs_person_velocity, c.v_min) for side, c in cfgs.items()}
    if reads["left"] != reads["right"]:
        raise ValueError(f"--left {paths['left']} and --right {paths['right']}: the attending policies read different "
                         "observations or speeds (obs_waypoint, obs_person_velocity, v_min: "
                         f"{reads['left']} vs {reads['right']}). Fix: pass two runs of one preset, or a run and its mirror.")
    left_cfg = cfgs["left"]
    att = attend_params(left_cfg)
    return SubPolicies(left=agents["left"], nav=nav_agent, right=agents["right"],
                       nav_bounds=nav.speed_range(nav.speed).as_array(), att_bounds=att.bounds,
                       nav_view=view, sources={k: str(policy_file(v, "auto")) for k, v in paths.items()},
                       att_waypoint=left_cfg.obs_waypoint, att_person_velocity=left_cfg.obs_person_velocity,
                       nav_waypoint=nav_cfg.obs_waypoint)


def set_options(root: Path) -> dict[str, float]:
    """The following options a policy set's manifest gives (``follow_options``; none: {}),
    checked: fields of ``FOLLOW_OPTIONS``, each a number."""
    path = Path(root) / "manifest.json"
    if not path.exists():
        return {}
    try:
        opts = json.loads(path.read_text()).get("follow_options") or {}
    except (json.JSONDecodeError, AttributeError) as e:
        raise ValueError(f"{path}: not a JSON object ({e}). Fix: restore the set's manifest.json.") from None
    if not isinstance(opts, dict):
        raise ValueError(f"{path}: field 'follow_options' must map option names to numbers, not {opts!r}. Fix: e.g. "
                         '{"hidden_nav": 0.5}, or drop the field.')
    for k, v in opts.items():
        if k not in FOLLOW_OPTIONS or isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"{path}: field 'follow_options.{k}'={v!r}: not an option of {list(FOLLOW_OPTIONS)} with "
                             "a number. Fix: correct or drop it.")
    return {k: float(v) for k, v in opts.items()}


def load_policy_set(folder: str | Path = SHIPPED, robot: str | None = None) -> tuple[SubPolicies, DoubleDQN, Any]:
    """A policy set (folder with nav/, left/, right/, meta/; ``"shipped"`` or a shipped set's
    name: the package's): the sub-policies, the meta-agent and its training config with the
    manifest's ``follow_options`` set, all for one robot (``robot``: this one, else refused;
    None: the set's own)."""
    root = policy_set_folder(folder)
    if not root.is_dir():
        raise ValueError(f"policy set {root}: no such folder. Fix: give a folder with nav/, left/, right/ and meta/ "
                         f"(made by `alongside reproduce follow`), or a shipped set: {', '.join([SHIPPED, *shipped_sets()])}.")
    check_run(root / "meta", "follow", "meta")
    meta, cfg = load_policy(root / "meta", "follow")
    opts = set_options(root)
    try:
        cfg = dataclasses.replace(cfg, **opts) if opts else cfg
    except ValueError as e:
        raise ValueError(f"{root / 'manifest.json'}: follow_options {opts}: {e}") from None
    if robot is not None:
        check_robot(f"policy set {folder}", cfg.robot, robot,
                    f"drive it with --robot {cfg.robot}, or give a set trained with --robot {robot}")
    sub = load_subpolicies(root / "nav", root / "left", root / "right", robot=cfg.robot)
    if not cfg.meta:
        raise ValueError(f"policy set {root}: meta/ holds a '{cfg.method}' policy, not a meta-agent. Fix: put a "
                         "proposed/full/half run there.")
    return sub, meta, cfg


def write_policy_set(folder: str | Path, nav: Path, left: Path, right: Path, meta: Path, manifest: dict[str, Any]) -> Path:
    """Gather four run folders into a policy set with its manifest: each policy.pt rewritten
    acting-only (networks that act, no critics or optimizer state: small enough to ship), and
    atomically."""
    folder = Path(folder)
    for part, src in (("nav", nav), ("left", left), ("right", right), ("meta", meta)):
        path = policy_file(src, "auto")  # best.pt where the run kept one
        ck = load_checkpoint(path)
        kind = str(ck.get("kind", "")).removesuffix("-policy")
        agent, _ = load_policy(src, kind, "auto")
        inner = agent.policy if isinstance(agent, MirroredPolicy) else agent
        (folder / part).mkdir(parents=True, exist_ok=True)
        save_checkpoint(folder / part / "policy.pt", {**{k: v for k, v in ck.items() if k not in ("format", "version")},
                                                       "agent": inner.state_dict(acting_only=True)})
    atomic_write_json(folder / "manifest.json", manifest)
    return folder


def _policies_arg(kwargs: dict[str, Any]) -> dict[str, Any]:
    params = kwargs.get("params")
    interface = kwargs.get("interface", params.interface if isinstance(params, FollowParams) else "discrete")
    if interface == "discrete" and not isinstance(kwargs.get("policies"), SubPolicies):
        ps = kwargs.get("policies") or SHIPPED
        kwargs["policies"] = load_subpolicies(*(_resolve_set(ps) / part for part in ("nav", "left", "right")))
    return kwargs


def _resolve_set(ps: str | Path) -> Path:
    return policy_set_folder(ps)


class FollowEnv(FollowingEnv):
    """``alongside/Following-v0``: :class:`~alongside.integration.following.FollowingEnv` whose
    ``policies`` may also be ``"shipped"`` (default) or a policy-set folder."""

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        super().__init__(render_mode=render_mode, **_policies_arg(kwargs))


class FollowVectorEnv(FollowingVectorEnv):
    """The vector form of :class:`FollowEnv`."""

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        super().__init__(num_envs=num_envs, **_policies_arg(kwargs))
