"""Training a follower for the field's scenes, per robot (``alongside reproduce field --train``).

The thesis' protocol, moved to where people walk: the sub-policies are trained once per robot
(navigation in procedural rooms, the left attending policy beside standing and walking persons
behind the safety shield, the right one its mirror), then the Double-DQN meta-agent over them
on ``random:field`` — the suite's training scenes, every family, the target seen only in line
of sight — over several seeds, each keeping as ``best.pt`` its best round on the selection
scenes (``suite:field-select``). Each seed becomes a policy set ``OUT/train/<robot>/set_s<k>``
that :mod:`alongside.reproduce.field` validates on scenes none of them saw.

Attending policies trained alike are not alike in the field: two seeds of one training, each
near-perfect in its own rooms, may be far apart beside a person walking among boxes and people.
So the preset trains ``attend_seeds`` left policies, scores each as a follower — the distance
switch over the navigation policy and it (and its mirror), no meta-agent needed — on the
selection scenes of every family, and keeps the one of the most SR minus collisions
(``OUT/train/<robot>/attend_choice.json``, made once: a re-run keeps its choice).
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

from alongside.tasks.attend import AttendTrainConfig
from alongside.tasks.follow_config import FollowTrainConfig
from alongside.tasks.nav import NavTrainConfig
from alongside.training.pool import check_run_folder, run_tasks

__all__ = ["FieldTraining", "TRAINING", "train_sets", "set_dir", "meta_dir", "selection_scores", "training_wall",
           "choose_attending"]


@dataclass(frozen=True)
class FieldTraining:
    """What one robot's follower is trained with (the robot and seed filled in per run)."""

    nav: NavTrainConfig
    attend: AttendTrainConfig  # the left policy; the right one is its mirror
    follow: FollowTrainConfig  # the meta-agent
    attend_seeds: int = 1  # left attending policies trained; the best follower of them is kept
    choose_episodes: int = 50  # selection scenes per family each of them is scored on (attend_seeds > 1)
    choose_steps: int | None = None  # steps per scoring episode (None: each scene's own budget)


def _training() -> dict[str, FieldTraining]:
    from alongside.tasks.attend import ATTEND_PRESETS
    from alongside.tasks.follow_config import FOLLOW_PRESETS
    from alongside.tasks.nav import PRESETS as NAV_PRESETS

    one = dict(threads=1)
    tiny = dict(hidden=16, batch_size=16, buffer_size=2_000, checkpoint_every=1e9, eval_every=0, **one)
    field = dict(map="random:field", target_obs="visible", eval_map="suite:field-select", shield=1.5)
    return {
        # navigation as the shipped crowd follower's (procedural rooms, 20 sectors of the nearest
        # range, the geodesic reward), attending as the shipped follower's (robust rooms, walking
        # persons, behind the shield), the meta-agent as follow-quick's on the field's scenes but
        # for 400 episodes (≤ 240,000 env steps)
        "quick": FieldTraining(
            nav=dataclasses.replace(NAV_PRESETS["nav-robust"], episodes=2_000, vis_episodes=1_000,
                                    clutter_episodes=1_000, lr=1e-3, eval_every=0, **one),
            attend=dataclasses.replace(ATTEND_PRESETS["attend-robust"], side="left", eval_every=0, **one),
            follow=dataclasses.replace(FOLLOW_PRESETS["follow-quick"], episodes=400, eval_every=100,
                                       eval_episodes=28, **field, **one),
            attend_seeds=2),
        # seconds: the pipeline runs (tests); numbers mean nothing
        "smoke": FieldTraining(
            nav=NavTrainConfig(speed="D", episodes=2, num_envs=2, max_steps=15, learning_starts=20, **tiny),
            attend=AttendTrainConfig(episodes=2, num_envs=2, max_steps=15, learning_starts=20, **tiny),
            follow=FollowTrainConfig(episodes=2, num_envs=2, max_steps=20, learning_starts=20, target_update_every=5,
                                     attend_within=4.0, nav_beyond=2.0, own_side_within=2.0, net="sectors",
                                     **{**tiny, **field}),
            attend_seeds=2, choose_episodes=1, choose_steps=20),
    }


TRAINING = _training()


def set_dir(out: Path, robot: str, seed: int) -> Path:
    """The policy set of ``robot``'s meta-agent of ``seed``."""
    return Path(out) / "train" / robot / f"set_s{seed}"


def meta_dir(out: Path, robot: str, seed: int) -> Path:
    """The run folder of ``robot``'s meta-agent of ``seed``."""
    return Path(out) / "train" / robot / "runs" / f"meta_s{seed}"


def _csv_rows(path: Path) -> list[dict[str, str]]:
    """A run's CSV log as rows ([] where the run wrote none)."""
    import csv

    with path.open() if path.exists() else open(os.devnull) as fh:
        return list(csv.DictReader(fh))


def selection_scores(out: Path, robot: str, seeds: int) -> list[float | None]:
    """Per seed, the score its ``best.pt`` was kept for: the most SR minus collisions of its
    evaluation rounds on ``suite:field-select`` (None: a run without rounds, e.g. the smoke
    preset's)."""
    rows = [_csv_rows(meta_dir(out, robot, s) / "eval.csv") for s in range(seeds)]
    return [max(float(r["success"]) - float(r["collision"]) for r in rs) if rs else None for rs in rows]


def training_wall(out: Path, robot: str, seeds: int) -> dict:
    """``robot``'s training time by part, in s: each run's own clock (its last episode's
    ``wall_s``, added up over every call that trained it; ``left_s`` per left attending run, of
    which ``left_chosen`` was kept after ``choose_s`` of scoring), each run's revision, ``wall_s``, the
    wall time of the one call that trained it from nothing (else None), and ``wall_seeds``, the
    meta-agents that call trained (a later call may add seeds: their runs' clocks count, not
    that wall time)."""
    import json

    root = Path(out) / "train" / robot / "runs"

    def wall(folder: Path) -> float | None:
        rows = _csv_rows(folder / "episodes.csv")
        return float(rows[-1]["wall_s"]) if rows else None

    def git(folder: Path) -> str | None:
        path = folder / "meta.json"
        return json.loads(path.read_text()).get("git") if path.exists() else None

    metas = [meta_dir(out, robot, s) for s in range(seeds)]
    lefts = sorted(root.glob("left_s*"), key=lambda f: int(f.name.removeprefix("left_s"))) or [root / "left_s0"]
    whole, choice = root.parent / "wall.json", root.parent / "attend_choice.json"
    first = json.loads(whole.read_text()) if whole.exists() else {}
    chose = json.loads(choice.read_text()) if choice.exists() else {}
    return {"wall_s": first.get("wall_s"), "wall_seeds": first.get("seeds"),
            "nav_s": wall(root / "nav_s0"), "left_s": [wall(f) for f in lefts], "meta_s": [wall(m) for m in metas],
            "left_chosen": chose.get("chosen", 0), "choose_s": chose.get("wall_s"),
            "git": {"nav": git(root / "nav_s0"), "left": [git(f) for f in lefts], "meta": [git(m) for m in metas]}}


def _moved_sources(folder: Path, cfg) -> tuple[str, ...]:
    """The sub-policy fields (nav, left, right) of a meta-agent run whose saved paths name the same
    runs of a results folder since copied or moved (``…/train/<robot>/runs/<run>`` alike): a
    copied results folder resumes."""
    path = Path(folder) / "config.json"
    have = json.loads(path.read_text()) if path.exists() else {}
    return tuple(k for k in ("nav", "left", "right") if isinstance(have.get(k), str) and getattr(cfg, k, None)
                 and Path(have[k]).parts[-4:] == Path(getattr(cfg, k)).parts[-4:])


def _meta_run(args: tuple) -> str:
    """Train one meta-agent run unless finished (a worker)."""
    cfg, folder = args
    from alongside.tasks.follow import train_follow

    done = (folder / "policy.pt").exists()
    # a finished run made in another meta_layout (before the field: shifted) is reused as it was
    # trained, as its saved config loads it; an unfinished one cannot resume in another layout
    check_run_folder(folder, cfg, ignore=("threads", *_moved_sources(folder, cfg), *(("meta_layout",) if done else ())))
    if done:
        return f"{folder.name}: done before"
    start = time.perf_counter()
    train_follow(cfg, folder, progress=False, tensorboard=False)
    return f"{folder.name}: {time.perf_counter() - start:.0f} s"


def _choose_path(root: Path, k: int, family: str) -> Path:
    return Path(root) / "choose" / f"left_s{k}" / f"{family}.json"


def _choose_cell(args: tuple) -> str:
    """The distance switch over one candidate's sub-policies on one family's selection scenes:
    its SR and collision rate, saved (a re-run reuses it). A worker."""
    robot, follow_cfg, folders, family, episodes, max_steps, options, path = args
    from alongside.reproduce.field_eval import run_follower
    from alongside.tasks.policy_sets import load_subpolicies
    from alongside.training.checkpoint import atomic_write_json
    from alongside.training.process import use_threads

    if path.exists():
        return f"{path.parent.name} {family}: done before"
    use_threads(1)
    start = time.perf_counter()
    r = run_follower("switch", robot, family, episodes, "select", load_subpolicies(*folders, robot=robot), follow_cfg,
                     options, max_steps)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(path, {"family": family, "episodes": episodes, "sr": r["field"]["sr"],
                             "collision": r["collision"], "wall_s": time.perf_counter() - start})
    return f"{path.parent.name} {family}: SR {r['field']['sr']:.2f}, collisions {r['collision']:.2f}"


def choose_attending(root: Path, robot: str, t: FieldTraining, nav: Path, lefts: list[Path], rights: list[Path],
                     jobs: int, follow: dict | None = None) -> int:
    """The index of the left attending run (of ``lefts``, with its mirror of ``rights``) whose
    follower — the distance switch over ``nav`` and it, ``follow``'s options set — scores the most
    SR minus collisions on ``t.choose_episodes`` selection scenes of every family (ties: the
    first). Made once: ``root/attend_choice.json`` holds the scores and the choice, and a
    re-run keeps it; one candidate is chosen without scoring."""
    from alongside.sim.field import FAMILIES
    from alongside.training.checkpoint import atomic_write_json

    path = Path(root) / "attend_choice.json"
    if path.exists():
        return int(json.loads(path.read_text())["chosen"])
    if len(lefts) == 1:
        return 0
    start, options = time.perf_counter(), tuple(sorted((follow or {}).items()))
    cfg = dataclasses.replace(t.follow, robot=robot)
    tasks = [(robot, cfg, (str(nav), str(left), str(right)), f, t.choose_episodes, t.choose_steps, options,
              _choose_path(root, k, f)) for k, (left, right) in enumerate(zip(lefts, rights)) for f in FAMILIES]
    run_tasks(_choose_cell, [task for task in tasks if not task[-1].exists()], jobs)
    candidates = []
    for k, left in enumerate(lefts):
        missing = [f for f in FAMILIES if not _choose_path(root, k, f).exists()]
        if missing:
            raise RuntimeError(f"{root / 'choose'}: {left.name} was not scored on {missing} (see FAILED above). "
                               "Fix: run the same command again (finished parts are kept).")
        cells = [json.loads(_choose_path(root, k, f).read_text()) for f in FAMILIES]
        sr, coll = (sum(c[m] for c in cells) / len(cells) for m in ("sr", "collision"))
        candidates.append({"left": left.name, "sr": sr, "collision": coll, "score": sr - coll,
                           "by_family": {c["family"]: {"sr": c["sr"], "collision": c["collision"]} for c in cells}})
    chosen = max(range(len(lefts)), key=lambda k: (candidates[k]["score"], -k))
    atomic_write_json(path, {"chosen": chosen, "follower": "switch", "split": "select",
                             "episodes_per_family": t.choose_episodes, "follow_options": dict(options),
                             "score": "SR minus collisions over every family", "candidates": candidates,
                             "wall_s": time.perf_counter() - start})
    return chosen


def _subpolicies(root: Path, t: FieldTraining, robot: str, jobs: int, follow: dict | None) -> dict[str, Path]:
    """The navigation run, ``t.attend_seeds`` left attending runs (seeds on from the preset's)
    and their mirrors, trained unless finished; the left one chosen (:func:`choose_attending`)."""
    from alongside.reproduce.follow import run_dir, train_subruns
    from alongside.tasks.mirror import mirror_run

    nav = run_dir(root, "nav", 0)
    lefts = [run_dir(root, "left", k) for k in range(t.attend_seeds)]
    rights = [run_dir(root, "right", k) for k in range(t.attend_seeds)]
    left = [("left", dataclasses.replace(t.attend, robot=robot, seed=t.attend.seed + k), folder)
            for k, folder in enumerate(lefts)]
    # the first left run beside navigation, the next taking navigation's core when it ends (the shorter)
    train_subruns([left[0], ("nav", dataclasses.replace(t.nav, robot=robot), nav), *left[1:]], jobs)
    for left, right in zip(lefts, rights):
        if not (right / "policy.pt").exists():
            mirror_run(left, right)
    k = choose_attending(root, robot, t, nav, lefts, rights, jobs, follow)
    return {"nav": nav, "left": lefts[k], "right": rights[k]}


def train_sets(out: Path, robot: str, preset: str, seeds: int, jobs: int, follow: dict | None = None) -> list[Path]:
    """``robot``'s sub-policies (once; the left attending policy chosen among the preset's
    ``attend_seeds`` by its follower on the selection scenes, ``follow``'s options set), its
    meta-agents (``seeds``) and a policy set per seed; finished runs are kept (a re-run
    resumes). A call that trains all of it from nothing writes its wall time to
    ``OUT/train/<robot>/wall.json`` (``training_wall``'s ``wall_s``)."""
    from alongside.tasks.policy_sets import write_policy_set
    from alongside.training.checkpoint import atomic_write_json
    from alongside.training.process import git_revision

    if preset not in TRAINING:
        raise ValueError(f"--preset {preset!r}: no field training for it. Fix: use one of {list(TRAINING)}.")
    t = TRAINING[preset]
    root = Path(out) / "train" / robot
    from_scratch, start = not (root / "runs").exists(), time.perf_counter()
    sub = _subpolicies(root, t, robot, jobs, follow)
    paths = {k: str(v) for k, v in sub.items()}
    runs = [(dataclasses.replace(t.follow, robot=robot, seed=s, **paths), meta_dir(out, robot, s)) for s in range(seeds)]
    run_tasks(_meta_run, runs, jobs)
    choice = root / "attend_choice.json"
    c = json.loads(choice.read_text()) if choice.exists() else None
    chosen_on = c and {"follower": c["follower"], "split": c["split"], "score": c["score"],
                       "scores": {x["left"]: x["score"] for x in c["candidates"]}}
    sets = []
    for cfg, folder in runs:
        manifest = {"command": f"alongside reproduce field --train --preset {preset} --seeds {seeds}",
                    "git": git_revision(), "robot": robot, "seed": cfg.seed,
                    "selected_on": f"best.pt: its best evaluation round on {cfg.eval_map}", "sources": paths}
        if chosen_on:
            manifest["left_chosen_on"] = chosen_on
        sets.append(write_policy_set(set_dir(out, robot, cfg.seed), sub["nav"], sub["left"], sub["right"], folder,
                                     manifest))
    if from_scratch:  # a resumed training has no one wall time (its runs' own clocks still add up)
        atomic_write_json(root / "wall.json", {"wall_s": time.perf_counter() - start, "jobs": jobs, "seeds": seeds,
                                               "cpus": os.cpu_count(), "git": git_revision()})
    return sets
