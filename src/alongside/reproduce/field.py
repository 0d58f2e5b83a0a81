"""``alongside reproduce field``: following where people really walk, in Follow-Bench's metrics.

Every follower runs on the validation scenes of ``suite:field`` (seeds 200,000 on, never trained
or selected on), family by family, the target seen only in line of sight (``target_obs:
visible``), for each robot profile:

- ``proposed``: a policy set trained for that robot (one per training seed: the row's spread is
  over those seeds), given as ``--policies ROBOT=DIR[+DIR...]``;
- ``switch`` (the distance switch) and ``random`` (uniform choices, one row over three seeds of
  their generator), over the first proposed set's sub-policies, domains, smoothing and shield;
- ``dwa`` and ``sfm``, the rule-based followers of the kind Follow-Bench ships
  (``alongside.integration.rule_followers``), needing no sub-policies.

Each row holds SR, TVR, TinT, side TinT, TinP, jerk and the collision rate (docs/following.md,
"Field metrics") per family and over all families (``all``: every episode of every family), with
the standard deviation over seeds; the claims are decided by tests over seeds
(``alongside.stats``). Reports are drawn from the saved results (``alongside.plots.field``).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from alongside.reproduce.field_eval import field_params, field_scenes, run_follower, with_options
from alongside.sim.field import FAMILIES
from alongside.training.checkpoint import atomic_write_json
from alongside.training.pool import run_tasks
from alongside.training.process import git_revision, use_threads

__all__ = ["FieldPreset", "PRESETS", "METHODS", "RULES", "METRICS", "parse_policies", "evaluate_cell",
           "family_gif", "collect_rows", "robot_options", "ship_field_set", "reproduce_field"]

METHODS = ("proposed", "switch", "random", "dwa", "sfm")
RULES = ("switch", "random", "dwa", "sfm")
KINDS = ("hit_person", "hit_other", "collision_obstacle")  # the collision rate by what was hit: the target, others, the rest
METRICS = ("sr", "tvr", "tint", "tint_side", "tinp", "tinp_spot", "jerk", "collision", *KINDS, "reached_and_held")
OPTIONAL = ("tinp_spot", *KINDS)  # metrics cells saved before them lack: a row has one only where all its cells do
RANDOM_SEEDS = 3  # generator seeds of the random choices' row
SPLITS = ("validation", "select")  # the report's scenes, or the selection scenes design choices are made on


@dataclass(frozen=True)
class FieldPreset:
    episodes: int  # validation scenes per family (the first of the family's validation seeds)
    families: tuple[str, ...] = FAMILIES
    gifs: bool = True  # one validation episode per family and robot, of the first proposed set
    max_steps: int | None = None  # steps per episode (None: each scene's own budget, 2m with people)


PRESETS = {
    "quick": FieldPreset(episodes=50),
    "full": FieldPreset(episodes=100),
    # seconds: the pipeline runs (tests); numbers mean nothing
    "smoke": FieldPreset(episodes=1, families=("doorway", "circular"), gifs=False, max_steps=20),
}


def parse_policies(text: str | None) -> dict[str, list[Path]]:
    """``--policies fast=DIR+DIR,fetch=DIR`` → {robot: [policy-set folders]} (one per training
    seed; a shipped set by its name, e.g. ``fetch=crowd``), each checked to be a policy set."""
    from alongside.tasks.policy_sets import policy_set_folder

    out: dict[str, list[Path]] = {}
    if not text:
        return out
    for part in text.split(","):
        robot, eq, dirs = part.partition("=")
        if not eq or not robot.strip() or not dirs.strip():
            raise ValueError(f"--policies {part!r}: write ROBOT=DIR (several seeds: ROBOT=DIR+DIR). "
                             "Fix: e.g. --policies fast=results/field/fast/s0+results/field/fast/s1")
        folders = [policy_set_folder(d.strip()) for d in dirs.split("+")]  # a folder, or a shipped set's name
        for f in folders:
            if not all((f / p).is_dir() for p in ("nav", "left", "right", "meta")):
                raise ValueError(f"--policies {robot}={f}: not a policy set (nav/, left/, right/ and meta/). "
                                 "Fix: give a folder made by `alongside reproduce follow` or a shipped set.")
        out.setdefault(robot.strip(), []).extend(folders)
    return out


def _cell_path(out: Path, robot: str, method: str, seed: int, family: str) -> Path:
    return Path(out) / "cells" / robot / f"{method}_s{seed}" / f"{family}.json"


def evaluate_cell(out: Path, robot: str, method: str, seed: int, family: str, policy_set: Path,
                  episodes: int, max_steps: int | None = None, split: str = "validation",
                  follow: tuple[tuple[str, float], ...] = ()) -> dict[str, Any]:
    """One follower (``method``; ``seed``: the proposed set's index, or the random choices'
    generator seed) on ``episodes`` scenes of ``family`` (``split``: validation, or select),
    ``follow``'s options (``FOLLOW_OPTIONS``) set for it: its metrics and the per-episode
    values, saved in ``OUT/cells`` (a re-run reuses them)."""
    from alongside.tasks.policy_sets import load_policy_set

    path = _cell_path(out, robot, method, seed, family)
    if path.exists():
        return json.loads(path.read_text())
    sub, meta, cfg = load_policy_set(policy_set, robot=robot)  # a set of another robot: refused
    start = time.perf_counter()
    r = run_follower(method, robot, family, episodes, split, sub, cfg, follow, max_steps, meta=meta, seed=seed)
    per = r["per_episode"]
    cell = {"robot": robot, "method": method, "seed": seed, "family": family, "episodes": episodes,
            "policy_set": str(policy_set), "wall_s": time.perf_counter() - start,
            **{k: r["field"][k] for k in ("sr", "tvr", "tint", "tint_side", "tinp", "tinp_spot", "jerk")},
            **{k: r[k] for k in ("collision", *KINDS, "reached_and_held")},
            "per_episode": {k: per[k] for k in METRICS if k in per}}
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(path, cell)
    return cell


def robot_options(follow: dict[str, Any], robot: str) -> dict[str, Any]:
    """``robot``'s following options of ``follow``, whose values are one for every robot or a
    {robot: value} of some (``--side-widen fast=0.8``)."""
    return {k: v[robot] if isinstance(v, dict) else v for k, v in follow.items()
            if not isinstance(v, dict) or robot in v}


def _check_options(sets: dict[str, list[Path]], follow: dict[str, Any]) -> None:
    """Each set's config takes the following options (e.g. ``shield_clear`` needs a shield), and
    a per-robot value names robots of the report, or one clear line naming the set or the
    option, before any cell runs."""
    from alongside.tasks.policy_sets import load_policy_set

    for k, v in follow.items():
        if isinstance(v, dict) and set(v) - set(sets):
            raise ValueError(f"--{k.replace('_', '-')} {_shown(v)}: robot {sorted(set(v) - set(sets))} is not in this "
                             f"report (robots: {sorted(sets)}). Fix: name those of --train / --policies.")
    for robot, folders in sets.items():
        mine = robot_options(follow, robot)
        for folder in folders if mine else ():
            cfg = load_policy_set(folder, robot=robot)[2]
            try:
                with_options(cfg, mine)
            except ValueError as e:
                raise ValueError(f"policy set {folder} ({robot}): {e}") from None


def _shown(value: Any) -> str:
    """An option's value as the command line gives it: ``0.8``, or ``fast=0.8,fetch=0.5``."""
    return ",".join(f"{r}={x}" for r, x in value.items()) if isinstance(value, dict) else str(value)


def _check_settings(out: Path, settings: dict[str, Any]) -> None:
    """``OUT/cells`` holds cells of one split and one set of following options: refuse another."""
    path = Path(out) / "cells" / "settings.json"
    have = json.loads(path.read_text()) if path.exists() else {"split": "validation"}  # as before this file
    if have != settings and (path.exists() or any((Path(out) / "cells").glob("*/*/*.json"))):
        raise ValueError(f"--out {out}: its cells were evaluated with {have}, not {settings}. Fix: use a new --out "
                         "for another split or other options (--policies ROBOT=DIR names the trained sets).")
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(path, settings)


def _check_cells(out: Path, preset: str, p: FieldPreset, cells: list[tuple]) -> None:
    """A saved cell is reused only where it holds the preset's episodes per family: one of
    another preset's (``quick``'s 50 in a ``full`` report of 100) is refused, naming it."""
    for c in cells:
        q = _cell_path(*c[:5])
        if q.exists() and (n := json.loads(q.read_text())["episodes"]) != p.episodes:
            raise ValueError(f"--out {out}: {q} holds {n} episodes, not preset {preset}'s {p.episodes} per family. "
                             "Fix: use a new --out for another preset.")


def _cell_task(args: tuple) -> str:
    """:func:`evaluate_cell` on one (out, robot, method, seed, family, set, episodes, max_steps, split,
    follow) (a worker)."""
    use_threads(1)
    cell = evaluate_cell(*args)
    return f"{cell['robot']} {cell['method']}_s{cell['seed']} {cell['family']}: SR {cell['sr']:.2f}, {cell['wall_s']:.0f} s"


def family_gif(out: Path, robot: str, family: str, policy_set: Path, follow: dict[str, Any] | None = None) -> Path:
    """``OUT/field_<robot>_<family>.gif``: the first validation episode of ``family`` with the
    policy set, ``follow``'s options set (kept when it exists)."""
    from alongside.integration.followers import UnionView
    from alongside.sim.render import save_gif
    from alongside.tasks.follow_eval import VAL_SEED, render_episode
    from alongside.tasks.policy_sets import load_policy_set
    from alongside.tasks.robot import robot_sim_params

    path = Path(out) / f"field_{robot}_{family}.gif"
    if not path.exists():
        sub, meta, cfg = load_policy_set(policy_set, robot=robot)
        scene = field_scenes(robot, family, 1)[0]
        params = field_params(cfg, follow or {}, min(scene.max_steps, 900))
        frames = render_episode(UnionView(meta), sub, params, scene, VAL_SEED, every=6, size_px=240,
                                sim_params=robot_sim_params(robot))
        save_gif(frames, path, fps=10)
    return path


def _seeds_of(method: str, sets: list[Path]) -> list[int]:
    if method == "proposed":
        return list(range(len(sets)))
    return list(range(RANDOM_SEEDS)) if method == "random" else [0]


def _metrics_of(cells: list[dict[str, Any]]) -> tuple[str, ...]:
    """``METRICS`` that every one of ``cells`` holds (an ``OPTIONAL`` one may be missing)."""
    return tuple(k for k in METRICS if k not in OPTIONAL or all(k in c for c in cells))


def _row(method: str, robot: str, family: str, cells: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean over seeds of the seed means, the population std over seeds (ddof 0, as every
    report's rows), each seed's value (``per_seed``) and the per-episode values by seed."""
    row: dict[str, Any] = {"id": f"{method}/{robot}/{family}", "method": method, "robot": robot, "family": family,
                           "episodes": int(sum(c["episodes"] for c in cells) // len(cells)),
                           "seeds": [c["seed"] for c in cells] if method in ("proposed", "random") else [],
                           "deterministic": method not in ("proposed", "random")}
    metrics = _metrics_of(cells)
    for k in metrics:
        vals = [c[k] for c in cells]
        row[k] = float(np.mean(vals))
        row[k + "_std"] = float(np.std(vals)) if len(vals) > 1 else None
    row["per_seed"] = {k: [c[k] for c in cells] for k in metrics}
    groups = {k: [c["per_episode"][k] for c in cells] for k in ("sr", "collision", "tinp") if
              all(k in c["per_episode"] for c in cells)}
    if groups:
        row["episodes_by_seed"] = groups
    return row


def _pooled(cells_by_family: list[list[dict[str, Any]]]) -> list[dict[str, Any]]:
    """Per seed, one cell over every family (each family the same number of episodes: the
    mean of the family means)."""
    out = []
    for per_seed in zip(*cells_by_family):
        c = {"seed": per_seed[0]["seed"], "episodes": sum(x["episodes"] for x in per_seed),
             **{k: float(np.mean([x[k] for x in per_seed])) for k in _metrics_of(per_seed)}, "per_episode": {}}
        for k in ("sr", "collision", "tinp"):
            if all(k in x["per_episode"] for x in per_seed):
                c["per_episode"][k] = [v for x in per_seed for v in x["per_episode"][k]]
        out.append(c)
    return out


def collect_rows(out: Path, p: FieldPreset, policies: dict[str, list[Path]]) -> list[dict[str, Any]]:
    """Every (method, robot) over each family and ``all``, from the saved cells."""
    rows = []
    for robot, sets in policies.items():
        for method in METHODS:
            by_family = []
            for family in p.families:
                cells = [json.loads(q.read_text()) for s in _seeds_of(method, sets)
                         if (q := _cell_path(out, robot, method, s, family)).exists()]
                if cells:
                    rows.append(_row(method, robot, family, cells))
                    by_family.append(cells)
            if len(by_family) == len(p.families) and len({len(c) for c in by_family}) == 1:
                rows.append(_row(method, robot, "all", _pooled(by_family)))
    return rows


def ship_field_set(out: Path, robot: str, sets: list[Path], summary: dict[str, Any],
                   dest: Path | None = None) -> Path:
    """Copy ``robot``'s trained policy set of the seed chosen on the selection scenes (its
    meta-agent's best round on ``suite:field-select``; seed 0 where no run has rounds) into the
    package as ``policies/field-<robot>`` (or ``dest``), its manifest saying how it was chosen,
    what it scored on the validation scenes and the following options it was scored with
    (``follow_options``, which every load of the set then applies)."""
    from alongside.reproduce.field_train import selection_scores
    from alongside.tasks.policy_sets import shipped_policy_set
    from alongside.training.checkpoint import replace_tree

    scores = selection_scores(out, robot, len(sets))
    seed = max(range(len(sets)), key=lambda s: (scores[s] if scores[s] is not None else -np.inf, -s))
    dest = Path(dest) if dest is not None else shipped_policy_set(f"field-{robot}")
    cells = [json.loads(q.read_text()) for f in summary["families"]
             if (q := _cell_path(out, robot, "proposed", seed, f)).exists()]
    manifest = json.loads((sets[seed] / "manifest.json").read_text())
    # a run of this results folder named as OUT/...
    manifest["sources"] = {k: str(Path("OUT") / Path(v).relative_to(out)) if Path(v).is_relative_to(out) else v
                           for k, v in manifest.get("sources", {}).items()}
    opts = robot_options(summary["follow_options"], robot)
    if opts:  # chosen on the selection scenes; every load of the set applies them
        manifest["follow_options"] = opts
    manifest.update({"command": summary["command"] + " --ship", "selected_seed": seed,
                     "selection_scores": scores,
                     "selected_on": "its meta-agent's best evaluation round on suite:field-select (SR minus "
                                    "collisions), of the training seeds",
                     "validation": {"suite": "suite:field", "target_obs": "visible",
                                    "episodes_per_family": summary["episodes_per_family"],
                                    "families": [c["family"] for c in cells],
                                    **{k: float(np.mean([c[k] for c in cells])) if cells else None
                                       for k in ("sr", "collision", "tinp", "tvr", "tint")}}})
    replace_tree(sets[seed], dest)
    atomic_write_json(dest / "manifest.json", manifest)
    return dest


def reproduce_field(preset: str = "quick", out: str | Path = "results/field", docs: str | Path | None = None,
                    policies: str | dict[str, list[Path]] | None = None,
                    methods: tuple[str, ...] = METHODS, train: tuple[str, ...] = (), seeds: int = 3,
                    jobs: int = 2, ship: bool = False, split: str = "validation",
                    follow: dict[str, float] | None = None) -> dict[str, Any]:
    """Evaluate every method × robot × family (see the module docstring) and write the report;
    ``train``: robots whose followers are trained first (``alongside.reproduce.field_train``,
    ``seeds`` meta-agents each) unless ``policies`` names theirs; ``jobs`` runs (or evaluation
    cells) at once;
    ``ship``: each trained robot's set of the seed chosen on the selection scenes goes into the
    package (:func:`ship_field_set`). ``split`` "select": on the selection scenes instead, for
    design choices (field_select.*); ``follow``: ``FOLLOW_OPTIONS`` set for every follower, each
    value one for every robot or a {robot: value} of some (:func:`robot_options`). An ``out``
    keeps one split and one set of options (``OUT/cells/settings.json``)."""
    from alongside.plots.field import claims, write_report
    from alongside.reproduce.field_train import train_sets
    from alongside.tasks.policy_sets import FOLLOW_OPTIONS

    if preset not in PRESETS:
        raise ValueError(f"--preset {preset!r}: unknown. Fix: use one of {list(PRESETS)}.")
    unknown = sorted(set(methods) - set(METHODS))
    if unknown:
        raise ValueError(f"--methods {unknown}: unknown. Fix: use some of {list(METHODS)}.")
    follow = dict(follow or {})
    if split not in SPLITS or set(follow) - set(FOLLOW_OPTIONS):
        raise ValueError(f"--split {split!r} / options {sorted(follow)}: unknown. Fix: use a split of {list(SPLITS)} "
                         f"and options of {list(FOLLOW_OPTIONS)}.")
    if ship and split != "validation":
        raise ValueError("--ship: a shipped set is reported on the validation scenes. Fix: drop --split, or --ship.")
    sets = parse_policies(policies) if isinstance(policies, (str, type(None))) else dict(policies)
    trained = [r for r in train if r not in sets]
    if ship and not trained:
        raise ValueError("--ship: ships a follower trained here (its seed is chosen on the selection scenes). "
                         "Fix: add --train ROBOT (a finished training resumes as done).")
    for robot in trained:
        sets[robot] = train_sets(Path(out), robot, "smoke" if preset == "smoke" else "quick", seeds, jobs,
                                 robot_options(follow, robot))
    if not sets:
        raise ValueError("--policies: none given. Fix: train some (--train fast) or name a policy set per robot, "
                         "e.g. --policies fetch=crowd (several training seeds: fetch=DIR+DIR+DIR).")
    _check_options(sets, follow)
    p, out = PRESETS[preset], Path(out)
    _check_settings(out, {"split": split, **follow})
    use_threads(1)
    start = time.perf_counter()
    opts = {robot: tuple(sorted(robot_options(follow, robot).items())) for robot in sets}
    cells = [(out, robot, method, s, family, folders[s] if method == "proposed" else folders[0], p.episodes,
              p.max_steps, split, opts[robot]) for robot, folders in sets.items() for method in METHODS
             if method in methods for s in _seeds_of(method, folders) for family in p.families]
    _check_cells(out, preset, p, cells)
    run_tasks(_cell_task, [c for c in cells if not _cell_path(*c[:5]).exists()], jobs)
    for robot, folders in sets.items():
        if p.gifs and "proposed" in methods and split == "validation":
            for family in p.families:
                family_gif(out, robot, family, folders[0], dict(opts[robot]))
    rows = collect_rows(out, p, sets)
    command = (f"alongside reproduce field --preset {preset}" + (f" --train {','.join(trained)} --seeds {seeds}"
                                                                  if trained else "")
               + (f" --methods {','.join(m for m in METHODS if m in methods)}" if set(METHODS) - set(methods) else "")
               + (f" --split {split}" if split != "validation" else "")
               + "".join(f" --{k.replace('_', '-')} {_shown(v)}" for k, v in sorted(follow.items())))
    summary = {"preset": preset, "command": command, "git": git_revision(),
               "wall_s": time.perf_counter() - start,
               # the evaluation's own time: every cell's, one core each, whichever call ran it
               "cells_core_s": sum(json.loads(q.read_text())["wall_s"] for c in cells if (q := _cell_path(*c[:5])).exists()),
               "episodes_per_family": p.episodes, "families": list(p.families),
               "target_obs": "visible", "split": split, "follow_options": follow,
               "policies": {r: [str(f) for f in fs] for r, fs in sets.items()}, "rows": rows}
    if trained:  # each part's own clock (docs/field.md, "Training")
        from alongside.reproduce.field_train import training_wall

        summary["training"] = {r: training_wall(out, r, seeds) for r in trained}
    summary["claims"] = claims(summary)
    atomic_write_json(out / "summary.json", summary)
    write_report(out, summary, docs=Path(docs) if docs else None)
    if ship:
        for robot in trained:
            print(f"shipped {robot}: {ship_field_set(out, robot, sets[robot], summary)}", flush=True)
    return summary
