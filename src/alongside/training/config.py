"""The fields every training config shares (:class:`LearnerConfig`), their checks, saved configs
read back, and one command-line option per field (their docs become ``--help``).

Each task's own config and its named presets live in its module of ``alongside.tasks``, so
values can be grepped; the CLI starts from a preset and overrides the fields given.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from alongside.agents._common import check_network_memory, field  # field: the one documented-field helper
from alongside.envs.core import WORLD_BYTES
from alongside.limits import check_count, read_file, shown

MAX_PEDESTRIANS = 200  # APF pedestrians a world may hold: the kernel weighs every pair at every tick
MAX_CONFIG_BYTES = 1_000_000  # a run's config.json holds a few dozen fields

__all__ = ["LearnerConfig", "field", "check_common", "check_laser_cover", "LEGACY", "legacy_value", "with_legacy", "config_from_json",
           "add_config_arguments", "add_field_options", "config_from_args", "NONE", "same_robot", "check_robot"]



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
    robot: str = field("fetch", "robot profile: fetch (the thesis' Fetch base, Table 5.1) | fast (1.8 m/s, 2.0 rad/s, "
                                "a 0.7 × 0.55 m base) | a profile YAML file (docs/simulator.md, 'Robot profiles'): "
                                "its speed and turn limits, accelerations and footprint")


def check_laser_cover(cfg) -> None:
    """``laser_cover`` is read by the CNN only: other nets record ``stride``, the layout their runs
    made before the field had, so those runs stay valid."""
    if cfg.net != "cnn":
        object.__setattr__(cfg, "laser_cover", "stride")
    if cfg.laser_cover not in ("all", "stride"):
        raise ValueError(f"config field 'laser_cover'={cfg.laser_cover!r}: unknown. Fix: use all or stride.")


def check_common(cfg) -> None:
    # every number finite: NaN compares false with every bound (a NaN time limit was "no limit")
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"config field '{f.name}'={v}: must be a finite number. Fix: give a number"
                             + (" or none" if "None" in str(f.type) else "") + ".")
    _check_types(cfg)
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
    if not isinstance(cfg.robot, str) or not cfg.robot.strip():
        raise ValueError(f"config field 'robot'={cfg.robot!r}: must be a profile name or a file. Fix: use fetch, fast "
                         "or a YAML path.")
    from alongside.sim.robots import load_robot

    load_robot(cfg.robot)  # a bad name, file, field or value: the loader's one line, naming it
    if cfg.algo not in ("sac-v1", "sac-v2"):
        raise ValueError(f"config field 'algo'={cfg.algo!r}: unknown. Fix: use sac-v1 or sac-v2.")
    if cfg.schedule not in ("episode", "steps"):
        raise ValueError(f"config field 'schedule'={cfg.schedule!r}: unknown. Fix: use episode or steps.")
    if not isinstance(cfg.n_step, int) or isinstance(cfg.n_step, bool):
        raise ValueError(f"config field 'n_step'={cfg.n_step!r}: must be a whole number. Fix: use 1 (one-step) or e.g. 3.")
    for name in ("episodes", "num_envs", "max_steps", "hidden", "batch_size", "buffer_size", "update_every", "eval_episodes",
                 "n_step"):
        if not getattr(cfg, name) >= 1:
            raise ValueError(f"config field '{name}'={getattr(cfg, name)}: must be ≥ 1. Fix: e.g. "
                             f"--{name.replace('_', '-')} {_default(cfg, name)}.")
    for name in ("lr", "utd", "alpha", "checkpoint_every"):
        if not getattr(cfg, name) > 0:
            raise ValueError(f"config field '{name}'={getattr(cfg, name)}: must be > 0. Fix: e.g. "
                             f"--{name.replace('_', '-')} {_default(cfg, name)}.")
    for name in ("gamma", "tau"):
        if not 0 < getattr(cfg, name) <= 1:
            raise ValueError(f"config field '{name}'={getattr(cfg, name)}: must be in (0, 1]. Fix: e.g. --{name} "
                             f"{_default(cfg, name)} (Table 3.1).")
    for name in ("learning_starts", "eval_every"):
        if getattr(cfg, name) < 0:
            raise ValueError(f"config field '{name}'={getattr(cfg, name)}: must be ≥ 0. Fix: e.g. "
                             f"--{name.replace('_', '-')} {_default(cfg, name)}.")
    if cfg.seed < 0:
        raise ValueError(f"config field 'seed'={cfg.seed}: must be a whole number ≥ 0. Fix: e.g. --seed 0.")
    # counts bounded by the memory they would take, before anything is built
    check_count("--num-envs", cfg.num_envs, per_item=WORLD_BYTES, what="worlds", example=8)
    check_count("--eval-episodes", cfg.eval_episodes, per_item=WORLD_BYTES, what="worlds", example=100)
    check_network_memory("--hidden", cfg.hidden, 700, 4, cfg.batch_size, 14)
    peds = getattr(cfg, "pedestrians", 0)
    if isinstance(peds, int) and peds > MAX_PEDESTRIANS:
        raise ValueError(f"config field 'pedestrians'={peds:,}: at most {MAX_PEDESTRIANS} (the APF kernel weighs every "
                         f"pair at every tick, and a room holds far fewer). Fix: e.g. --pedestrians 6.")


def _default(cfg, name: str) -> Any:
    """A field's default in the config's class (what a fix suggests)."""
    f = next(f for f in dataclasses.fields(cfg) if f.name == name)
    return f.default if f.default is not dataclasses.MISSING else "VALUE"


def _allowed(annotation: str) -> tuple[type, ...] | None:
    """The Python types a field of this (string) annotation may hold; None: not checked here."""
    kinds = {"int": (int,), "float": (int, float), "str": (str,), "bool": (bool,)}
    parts = [p.strip() for p in annotation.split("|")]
    if not all(p in kinds or p == "None" for p in parts):
        return None
    return tuple(t for p in parts if p != "None" for t in kinds[p]) + ((type(None),) if "None" in parts else ())


def _check_types(cfg) -> None:
    """Every field of a plain type holds a value of that type ("hidden": "sixteen" in a config
    file is refused here, not as a TypeError deep in a comparison)."""
    for f in dataclasses.fields(cfg):
        allowed = _allowed(str(f.type))
        v = getattr(cfg, f.name)
        if allowed is None or (isinstance(v, allowed) and not (isinstance(v, bool) and bool not in allowed)):
            continue
        want = " or ".join(sorted({"a whole number" if t is int else "a number" if t is float else "text" if t is str
                                   else "true or false" if t is bool else "none" for t in allowed}))
        raise ValueError(f"config field '{f.name}'={shown(v)}: must be {want}. Fix: e.g. "
                         f"--{f.name.replace('_', '-')} {_show(f.default) if not callable(f.default) else 'VALUE'}.")


def same_robot(a: str, b: str) -> bool:
    """Whether two robot settings (profile names or files) name the same base: the same name, or
    profiles of equal fields wherever they were read from."""
    if a == b:
        return True
    from alongside.sim.robots import load_robot

    return dataclasses.replace(load_robot(a), source="") == dataclasses.replace(load_robot(b), source="")


def check_robot(what: str, trained: str, wanted: str, fix: str) -> None:
    """Refuse a policy trained for robot ``trained`` where robot ``wanted`` drives (its speeds,
    footprint and dynamics are another's): one line naming ``what`` (the run folder and flag),
    both robots and ``fix``."""
    if not same_robot(trained, wanted):
        raise ValueError(f"{what}: its policy was trained for robot {trained!r}, not {wanted!r}. Fix: {fix}.")


# Fields added after runs were saved whose default for new runs differs from what those runs had:
# a saved config without the field gets this value (it describes the run as it was trained).
# A value may be a function of the saved fields (the old runs differed only in some settings).
LEGACY: dict[str, Any] = {
    "laser_cover": "stride",
    # a meta-agent (or SAC baseline) with the person in line of sight read τ and his last seen
    # velocity in a layout shifted by their three values (FollowTrainConfig.meta_layout)
    "meta_layout": lambda data: "shifted" if data.get("target_obs") == "visible" else "union",
}


def legacy_value(name: str, data: dict[str, Any]) -> Any:
    """``LEGACY``'s value of field ``name`` for a saved config ``data`` that lacks it."""
    v = LEGACY[name]
    return v(data) if callable(v) else v


def with_legacy(data: dict[str, Any], cls: type) -> dict[str, Any]:
    """A saved config's fields with ``LEGACY`` values for the fields it lacks."""
    names = {f.name for f in dataclasses.fields(cls)}
    return {**{k: legacy_value(k, data) for k in LEGACY if k in names and k not in data}, **data}


def config_from_json(path: str | Path, cls: type) -> Any:
    """Load a config saved by a run, with a clear error for unknown or bad fields."""
    path = Path(path)
    text = read_file(path, what="run config (config.json)", max_bytes=MAX_CONFIG_BYTES)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc}). Fix: restore the file from the run or start a new run.") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: holds {type(data).__name__}, not the run's settings (a mapping of fields). "
                         "Fix: restore the file from the run, or start a new run in another --out.")
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ValueError(f"{path}: unknown config field(s) {unknown}. Fix: remove them (known: {sorted(names)}).")
    for f in dataclasses.fields(cls):
        allowed = _allowed(str(f.type))
        if f.name in data and allowed is not None and (not isinstance(data[f.name], allowed) or (
                isinstance(data[f.name], bool) and bool not in allowed)):
            raise ValueError(f"{path}: field '{f.name}' is {shown(data[f.name])}, not a value of type {f.type}. Fix: "
                             "restore the file from the run, or start a new run in another --out.")
    try:
        return cls(**with_legacy(data, cls))
    except (TypeError, ValueError) as exc:
        text = str(exc).split(" Fix:")[0].rstrip(".")
        raise ValueError(f"{path}: {text}. Fix: restore the file from the run, or start a new run in another "
                         "--out.") from None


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


def add_config_arguments(parser, cls: type, skip: tuple[str, ...] = (), preset: Any = None,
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
        parser.add_argument(flag, type=_parse_optional(_kind(f), "None" in str(f.type)), default=None,
                            help=f"{doc} ({shown})")


def _kind(f: dataclasses.Field) -> type:
    """A config field's value type on the command line: its default's, or for an optional
    number (default None) the number's."""
    return {"int | None": int, "float | None": float}.get(str(f.type), {int: int, float: float}.get(type(f.default), str))


def add_field_options(parser, cls: type, per_robot: tuple[str, ...] = (), **notes: str) -> None:
    """The ``--name`` options of config fields, as ``train`` defines them (each field's doc as its
    help), for a command that is no training run (``eval``, ``follow``): one per keyword, its
    value saying in the help what the option is when left out (None in the parsed arguments).
    A field named in ``per_robot`` also takes ``ROBOT=V[,ROBOT=V]`` (:func:`per_robot_value`)."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for name, note in notes.items():
        f = fields[name]
        kind = _kind(f)
        parser.add_argument("--" + name.replace("_", "-"), default=None,
                            type=functools.partial(per_robot_value, kind=kind) if name in per_robot else kind,
                            help=f"{f.metadata.get('help', '')} ({note}"
                                 + ("; per robot: ROBOT=V,ROBOT=V" if name in per_robot else "") + ")")


def per_robot_value(text: str, kind: type = float) -> Any:
    """An option's value for every robot (``0.8``) or per robot (``fast=0.8,fetch=0.5`` → a
    dict), each read as ``kind``; an unreadable one: argparse's error, naming the fix."""
    fix = f"Fix: a {kind.__name__} for every robot, or ROBOT=V once per robot, e.g. fast=0.8,fetch=0.5"
    try:
        if "=" not in text:
            return kind(text)
        out = {}
        for part in text.split(","):
            robot, _, value = (x.strip() for x in part.partition("="))
            if not robot or robot in out:
                raise ValueError(part)
            out[robot] = kind(value)
        return out
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: unreadable. {fix}") from None


def _show(value: Any) -> str:
    return "none" if value is None else str(value)


def config_from_args(args, base: Any) -> Any:
    """The base config with every option given on the command line applied (``--x none``:
    the field set to None)."""
    changes = {f.name: (None if getattr(args, f.name) is NONE else getattr(args, f.name))
               for f in dataclasses.fields(base) if getattr(args, f.name, None) is not None}
    return dataclasses.replace(base, **changes)
