"""``alongside reproduce follow``: thesis Table 5.2 and Figures 5.5–5.7 from one command.

1. The sub-policies (unless given): a navigation run and a left attending run, the right one
   made from it by mirroring (thesis ch. 6.1). 2. Every method of Table 5.2 over ``seeds``: the
   Double-DQN meta-agent with the proposed, full and half smoothing, the meta-agent in the
   thesis' setting (``thesis-setting``: no policy domains, no person clip, no shield), and the
   SAC baselines (attending mode, navigation mode, transfer from the navigation policy), each
   trained for the meta-agent's budget in env steps. 3. Each run validated by 100
   deterministic episodes on ``follow`` from seeded starts never trained on; beside them, with
   no training, random choices (one row per seed of their generator) and the hand-written
   distance switch, under the proposed row's domains, smoothing and shield and on the same
   episodes. 4. The proposed meta-agent of
   the seed that does best on a selection set (other starts, same map) is run on ``corridor``
   with the walking person (Fig. 5.7) and gathered with its sub-policies into a policy set
   (``OUT/policy-set``, which ``--ship`` copies into the package).

Runs are folders under ``OUT/runs/``; a finished one is not redone. The report, tables, figures
and claims are drawn from the saved results only (``alongside.plots.following``).
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any


from alongside.integration.generator import half_is_proposed as _half_is_proposed
from alongside.training.checkpoint import atomic_write_json, replace_tree
from alongside.tasks.attend import AttendTrainConfig
# validation starts (world b seeded VAL_SEED + b) and the selection set (choosing the shipped
# seed, design checks): other starts of the same map
from alongside.tasks.follow_eval import SELECT_SEED, VAL_SEED
from alongside.tasks.follow_config import FollowTrainConfig
from alongside.tasks.nav import NavTrainConfig
from alongside.training.pool import check_preset, check_run_folder, run_tasks, runs_git, wall_clock
from alongside.reproduce.all import register
from alongside.reproduce.rows import metrics, rule_row, train_stats, val_row
from alongside.training.process import git_revision

__all__ = ["FollowPreset", "PRESETS", "METHODS", "RULES", "THESIS_TABLE_5_2", "reproduce_follow", "collect_rows", "run_dir",
           "method_config", "half_is_proposed", "sac_budget", "evaluate_rules", "rule_folder", "subpolicies",
           "train_subruns"]

METHODS = ("proposed", "full", "half", "thesis-setting", "sac-attending", "sac-navigation", "sac-transfer")
RULES = ("random", "switch")  # evaluated, not trained: random choices and the distance switch

# Thesis Table 5.2 (Gazebo, 3 trials): training reward, collision %, duration s; validation
# collision %, duration s — each (mean, std).
THESIS_TABLE_5_2 = {
    "proposed": ((462.49, 573.4), (26.14, 5.26), (40.29, 16.3), (14.01, 6.0), (30.78, 7.71)),
    "full": ((127.42, 629.33), (46.37, 11.52), (29.45, 16.82), (38.34, 8.39), (21.41, 11.45)),
    "half": ((-210.86, 345.23), (85.54, 1.88), (30.57, 24.5), (78.0, 6.09), (29.0, 16.98)),
    "sac-attending": ((-533.72, 294.69), (99.7, 0.52), (21.76, 34.63), (85.34, 18.91), (13.13, 9.86)),
    "sac-navigation": ((-523.45, 340.38), (99.67, 0.58), (20.45, 35.8), (98.0, 3.47), (12.88, 5.25)),
    "sac-transfer": ((-509.45, 398.09), (99.64, 0.56), (20.9, 47.19), (80.34, 23.03), (16.27, 17.97)),
}



@dataclass(frozen=True)
class FollowPreset:
    """How much to train each run of the reproduction."""

    nav: NavTrainConfig  # the navigation sub-policy's run
    attend: AttendTrainConfig  # the left attending sub-policy's run (the right one is its mirror)
    follow: FollowTrainConfig  # every method's run (method and seed replaced)
    # env steps per SAC baseline run (None: the meta-agent's budget, follow.episodes ×
    # follow.max_steps; a meta-agent run takes at most that, less by its collisions)
    sac_env_steps: int | None
    val_episodes: int  # validation episodes per run (thesis: 100)
    val_steps: int  # steps of a validation or selection episode (the task's 1,500, whatever training used)
    select_episodes: int  # selection-set episodes per proposed seed
    corridor_episodes: int  # episodes on the corridor (Fig. 5.7)
    corridor_steps: int  # steps of a corridor episode


def _presets() -> dict[str, FollowPreset]:
    from alongside.tasks.attend import ATTEND_PRESETS
    from alongside.tasks.follow_config import FOLLOW_PRESETS
    from alongside.tasks.nav import PRESETS as NAV_PRESETS

    one = dict(threads=1)  # one torch thread per run whatever --jobs is (docs/agents.md)
    tiny = dict(hidden=16, batch_size=16, buffer_size=2_000, checkpoint_every=1e9, eval_every=0, **one)
    return {
        # ≈ 100 min on 2 cores: navigation trained on procedural rooms (its best round on the
        # selection suite), left attending with the laser CNN (attend-quick: with the sector
        # encoder the walking person of the corridor is hit), then 6 methods × seeds
        "quick": FollowPreset(
            nav=dataclasses.replace(NAV_PRESETS["nav-robust"], **one),
            attend=dataclasses.replace(ATTEND_PRESETS["attend-quick"], side="left", eval_every=0, **one),
            follow=dataclasses.replace(FOLLOW_PRESETS["follow-quick"], **one),
            sac_env_steps=None, val_episodes=100, val_steps=1500, select_episodes=50, corridor_episodes=4, corridor_steps=1500),
        # The shipped follower: the sub-policies that work in rooms they never saw (nav-planner:
        # a planner's waypoint; attend-robust: trained behind the safety shield in procedural
        # rooms, its waypoint and the person's velocity), the meta-agent trained on `follow` as
        # in quick, every executed command behind the same 1.5 s shield (docs/following.md)
        "robust": FollowPreset(
            nav=dataclasses.replace(NAV_PRESETS["nav-planner"], **one),
            attend=dataclasses.replace(ATTEND_PRESETS["attend-robust"], side="left", **one),
            follow=dataclasses.replace(FOLLOW_PRESETS["follow-quick"], shield=1.5, **one),
            sac_env_steps=None, val_episodes=100, val_steps=1500, select_episodes=50, corridor_episodes=4, corridor_steps=1500),
        # Seconds: checks that the pipeline runs (tests); its numbers mean nothing.
        "smoke": FollowPreset(
            nav=NavTrainConfig(speed="D", episodes=2, num_envs=2, max_steps=15, learning_starts=20, **tiny),
            attend=AttendTrainConfig(episodes=2, num_envs=2, max_steps=15, learning_starts=20, **tiny),
            follow=FollowTrainConfig(episodes=2, num_envs=2, max_steps=20, learning_starts=20, target_update_every=5,
                                     **tiny),
            sac_env_steps=None, val_episodes=3, val_steps=30, select_episodes=2, corridor_episodes=1, corridor_steps=30),
        # The thesis' episode counts: 1,000 × 1,500 steps per method.
        "full": FollowPreset(
            nav=dataclasses.replace(NAV_PRESETS["nav-robust"], **one),
            attend=dataclasses.replace(ATTEND_PRESETS["attend-thesis"], side="left", eval_every=500, **one),
            follow=dataclasses.replace(FOLLOW_PRESETS["follow-thesis"], eval_every=0, **one),
            sac_env_steps=None, val_episodes=100, val_steps=1500, select_episodes=100, corridor_episodes=4, corridor_steps=1500),
    }


PRESETS = _presets()


def run_dir(out: Path, name: str, seed: int) -> Path:
    return Path(out) / "runs" / f"{name}_s{seed}"


def _train_sub(args: tuple) -> str:
    """Train one sub-policy run (nav or left attending) unless finished. Runs in a worker."""
    kind, cfg, folder = args
    from alongside.tasks.attend import train_attend
    from alongside.tasks.nav import train_nav

    check_run_folder(folder, cfg, ignore=("threads",))  # resumable under another --jobs
    if (folder / "policy.pt").exists():
        return f"{folder.name}: done before"
    start = time.perf_counter()
    (train_nav if kind == "nav" else train_attend)(cfg, folder, progress=False, tensorboard=False)
    return f"{folder.name}: {time.perf_counter() - start:.0f} s"


def train_subruns(tasks: list[tuple[str, Any, Path]], jobs: int) -> None:
    """Train (kind, config, folder) sub-policy runs (nav or left attending) unless finished,
    ``jobs`` at once, in order; one run alone takes two threads for its learner (1.7× the
    updates/s, docs/agents.md)."""
    if len(tasks) == 1 and jobs > 1 and tasks[0][1].threads == 1:
        kind, cfg, folder = tasks[0]
        tasks = [(kind, dataclasses.replace(cfg, threads=min(2, os.cpu_count() or 1)), folder)]
    run_tasks(_train_sub, tasks, jobs)


def half_is_proposed(cfg: FollowTrainConfig) -> bool:
    """Half smoothing differs from the proposed one only where navigation acts within ξ
    (Fig. 5.3); with navigation admissible only at ξ or beyond it never does, and the two are
    one method (tests/integration/test_generator.py checks it on random states)."""
    return _half_is_proposed(cfg.nav_beyond)


def sac_budget(p: FollowPreset) -> int:
    """Env steps of a SAC baseline run: the preset's, else the meta-agent's (episodes × steps)."""
    return int(p.sac_env_steps if p.sac_env_steps is not None else p.follow.episodes * p.follow.max_steps)


def method_config(p: FollowPreset, method: str, seed: int, sub: dict[str, Path]) -> FollowTrainConfig:
    """A method's run config. ``thesis-setting``: the meta-agent as the thesis trained it — no
    policy domains, the person unclipped, no shield. A SAC baseline: no domains (it drives
    itself), and as many episodes as env steps, so that its env-step budget ends it (each
    episode lasts a step at least; ``_run_one`` stops it at :func:`sac_budget`)."""
    off = dict(attend_within=None, nav_beyond=None, own_side_within=None)
    paths = dict(nav=str(sub["nav"]), left=str(sub["left"]), right=str(sub["right"]))
    if method == "thesis-setting":
        return dataclasses.replace(p.follow, method="proposed", seed=seed, time_limit=None, person_clip=None,
                                   shield=None, **off, **paths)
    if method.startswith("sac"):
        return dataclasses.replace(p.follow, method=method, seed=seed, time_limit=None, episodes=sac_budget(p),
                                   **off, **paths)
    return dataclasses.replace(p.follow, method=method, seed=seed, time_limit=None, **paths)


def _validate(folder: Path, cfg: FollowTrainConfig, episodes: int, seed: int, name: str = "val",
              map_name: str = "follow", max_steps: int | None = None, trajectories: int = 6) -> dict[str, Any]:
    """Deterministic episodes of the run's policy; writes <name>/metrics.json and trajectories."""
    from alongside.tasks.follow_eval import evaluate_follow
    from alongside.tasks.follow_config import follow_params
    from alongside.tasks.policy_sets import load_subpolicies
    from alongside.training.policies import load_policy

    agent, _ = load_policy(folder, "follow", "auto")  # its best round on the training-time rounds, if kept
    params = follow_params(cfg)
    if max_steps:
        params = dataclasses.replace(params, max_steps=max_steps)
    sub = load_subpolicies(cfg.nav, cfg.left, cfg.right) if cfg.meta else None
    result = evaluate_follow(agent, params, episodes, seed, map_name, sub, trajectories=True)
    trajs = result.pop("trajectories")[:trajectories]
    (folder / name).mkdir(exist_ok=True)
    atomic_write_json(folder / name / "trajectories.json", trajs, indent=None)
    atomic_write_json(folder / name / "metrics.json", result)
    return result


def _run_one(args: tuple) -> str:
    """Train and validate one (method, seed); skipped when its results exist. Runs in a worker."""
    method, p, seed, out, sub = args
    from alongside.tasks.follow import train_follow

    folder = run_dir(out, method, seed)
    cfg = method_config(p, method, seed, sub)
    check_run_folder(folder, cfg)
    if (folder / "val" / "metrics.json").exists():
        return f"{folder.name}: done before"
    start = time.perf_counter()
    probe = None
    if method.startswith("sac"):  # the meta-agent's budget in env steps, checked at every vector step
        from alongside.training.loop import Probe

        budget = sac_budget(p)
        probe = Probe(every_s=0.0, check=lambda agent, counters: counters["env_steps"] >= budget)
    train_follow(cfg, folder, progress=False, tensorboard=False, probe=probe)
    _validate(folder, cfg, p.val_episodes, VAL_SEED, max_steps=p.val_steps)
    if method == "proposed":
        _validate(folder, cfg, p.select_episodes, SELECT_SEED, name="select", max_steps=p.val_steps, trajectories=0)
    return f"{folder.name}: {time.perf_counter() - start:.0f} s"


def rule_folder(out: Path, rule: str, seed: int) -> Path:
    """runs/switch (deterministic: one evaluation) or runs/random_s<seed>."""
    return Path(out) / "runs" / ("switch" if rule == "switch" else f"{rule}_s{seed}")


def evaluate_rules(out: Path, cfg: FollowTrainConfig, seeds: int, episodes: int, steps: int,
                   map_name: str = "follow") -> None:
    """Random choices (one evaluation per seed of their generator) and the distance switch (one:
    it is deterministic) through the generator of ``cfg`` — its domains, smoothing and shield —
    on the validation episodes; each writes <run>/val/metrics.json unless there."""
    from alongside.tasks.follow_config import follow_params
    from alongside.tasks.follow_eval import DistanceSwitch, RandomChoices, evaluate_follow
    from alongside.tasks.policy_sets import load_subpolicies
    from alongside.training.process import use_threads

    todo = [(r, s) for r in RULES for s in (range(seeds) if r == "random" else [0])
            if not (rule_folder(out, r, s) / "val" / "metrics.json").exists()]
    if not todo:
        return
    use_threads(1)  # one torch and numba thread, as the runs (numba's idle workers slow torch's passes)
    params = dataclasses.replace(follow_params(cfg), max_steps=steps)
    sub = load_subpolicies(cfg.nav, cfg.left, cfg.right)
    for rule, seed in todo:
        start = time.perf_counter()
        agent = DistanceSwitch(xi=params.xi) if rule == "switch" else RandomChoices(seed)
        result = evaluate_follow(agent, params, episodes, VAL_SEED, map_name, sub, trajectories=True)
        print(f"{rule_folder(out, rule, seed).name}: {episodes} episodes on {map_name}, "
              f"{time.perf_counter() - start:.0f} s", flush=True)
        trajs = result.pop("trajectories")[:6]
        folder = rule_folder(out, rule, seed) / "val"
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_json(folder / "trajectories.json", trajs, indent=None)
        atomic_write_json(folder / "metrics.json", {**result, "rule": rule, "rule_seed": seed, "git": git_revision()})


def _selected_seed(out: Path, seeds: int) -> int | None:
    """The proposed seed that does best on the selection set (fewest collisions, then most
    reached-and-held): never the set the report quotes."""
    scores = []
    for s in range(seeds):
        path = run_dir(out, "proposed", s) / "select" / "metrics.json"
        if path.exists():
            m = json.loads(path.read_text())
            scores.append((m["collision"], -m["reached_and_held"], s))
    return min(scores)[2] if scores else None


def _corridor(out: Path, p: FollowPreset, seed: int, sub: dict[str, Path]) -> None:
    folder = run_dir(out, "proposed", seed)
    if (folder / "corridor" / "metrics.json").exists():
        return
    cfg = method_config(p, "proposed", seed, sub)
    _validate(folder, cfg, p.corridor_episodes, VAL_SEED, name="corridor", map_name="corridor",
              max_steps=p.corridor_steps, trajectories=p.corridor_episodes)


def _gifs(out: Path, p: FollowPreset, seed: int, sub: dict[str, Path]) -> None:
    """GIFs of the selected proposed policy following on ``follow`` and on ``corridor``."""
    from alongside.tasks.follow_config import follow_params
    from alongside.tasks.policy_sets import load_subpolicies
    from alongside.tasks.follow_eval import render_episode
    from alongside.training.policies import load_policy
    from alongside.sim.maps import load_map
    from alongside.sim.render import save_gif

    cfg = method_config(p, "proposed", seed, sub)
    meta, _ = load_policy(run_dir(out, "proposed", seed), "follow", "auto")
    policies = load_subpolicies(cfg.nav, cfg.left, cfg.right)
    for name, map_name, steps in (("following.gif", "follow", cfg.max_steps),
                                  ("following_corridor.gif", "corridor", p.corridor_steps)):
        if not (out / name).exists():
            params = dataclasses.replace(follow_params(cfg), max_steps=steps)
            save_gif(render_episode(meta, policies, params, load_map(map_name), VAL_SEED, every=4), out / name, fps=12)


def _policy_set(out: Path, p: FollowPreset, preset: str, seed: int, sub: dict[str, Path], seeds: int) -> Path:
    from alongside.tasks.policy_sets import write_policy_set

    meta = run_dir(out, "proposed", seed)
    val = json.loads((meta / "val" / "metrics.json").read_text())
    corridor = json.loads((meta / "corridor" / "metrics.json").read_text())
    keys = ("collision", "reached_and_held", "duration_s", "time_to_spot_s", "time_at_spot")
    manifest = {
        "command": f"alongside reproduce follow --preset {preset} --seeds {seeds}",
        "git": git_revision(), "runs_git": runs_git(out),
        "selected_seed": seed, "selected_on": f"{p.select_episodes} episodes on follow seeded from {SELECT_SEED}",
        "validation": {"map": "follow", "episodes": val["episodes"], **{k: val[k] for k in keys}},
        "corridor": {"episodes": corridor["episodes"], **{k: corridor[k] for k in keys}},
        "sources": {k: str(v) for k, v in sub.items()},
    }
    return write_policy_set(out / "policy-set", sub["nav"], sub["left"], sub["right"], meta, manifest)


def _train_walls(out: Path) -> dict[str, float]:
    """s of training per run folder, from each run's summary.json (the compute behind the report,
    whichever calls trained it)."""
    walls = {}
    for path in sorted((out / "runs").glob("*/summary.json")):
        wall = json.loads(path.read_text()).get("wall_s")
        if wall is not None:
            walls[path.parent.name] = round(float(wall), 1)
    return walls


def collect_rows(out: Path, seeds: int) -> list[dict[str, Any]]:
    """One row per method (mean ± std over the seeds that are validated), then the rules:
    random choices (a row over their generator's seeds) and the distance switch."""
    out = Path(out)
    rows = []
    for method in METHODS:
        per = [(s, v, train_stats(run_dir(out, method, s))) for s in range(seeds)
               if (v := metrics(run_dir(out, method, s))) is not None]
        if per:
            rows.append({"method": method, **val_row(per)})
    rand = [(s, v) for s in range(seeds) if (v := metrics(rule_folder(out, "random", s))) is not None]
    if rand:
        rows.append(rule_row("random", rand, deterministic=False, key="method"))
    switch = metrics(rule_folder(out, "switch", 0))
    if switch is not None:
        rows.append(rule_row("switch", [(0, switch)], deterministic=True, key="method"))
    return rows


def subpolicies(out: Path, p: FollowPreset, jobs: int, nav: str | None = None, left: str | None = None,
                right: str | None = None) -> dict[str, Path]:
    """The sub-policies' run folders: given ones, else trained (nav, left) and mirrored (right)."""
    from alongside.tasks.mirror import mirror_run

    folders = {"nav": Path(nav) if nav else run_dir(out, "nav", 0), "left": Path(left) if left else run_dir(out, "left", 0)}
    train_subruns([(k, cfg, folders[k]) for k, cfg, given in (("nav", p.nav, nav), ("left", p.attend, left))
                   if not given], jobs)
    if right:
        folders["right"] = Path(right)
    else:
        folders["right"] = run_dir(out, "right", 0)
        if not (folders["right"] / "policy.pt").exists():
            mirror_run(folders["left"], folders["right"])
    return folders


def reproduce_follow(preset: str = "quick", seeds: int = 3, out: str | Path = "results/follow", jobs: int = 2,
                     docs: str | Path | None = None, nav: str | None = None, left: str | None = None,
                     right: str | None = None, ship: bool = False, methods: tuple[str, ...] | None = None) -> dict[str, Any]:
    """Train, validate and report Table 5.2 and Fig. 5.5–5.7; ``ship`` copies the policy set of
    the selected proposed seed into the package (``alongside/policies/follow``). ``methods``
    None: all of :data:`METHODS` but half smoothing where it is the proposed method by
    construction (:func:`half_is_proposed`; the report says so)."""
    p = check_preset(PRESETS, preset, seeds, jobs)
    if methods is None:
        methods = tuple(m for m in METHODS if not (m == "half" and half_is_proposed(p.follow)))
    unknown = sorted(set(methods) - set(METHODS))
    if unknown:
        raise ValueError(f"--methods {unknown}: unknown. Fix: use some of {list(METHODS)}.")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: is a file. Fix: choose a folder.")
    out.mkdir(parents=True, exist_ok=True)
    with wall_clock(out / f"wall-{preset}.json") as clock:
        sub = subpolicies(out, p, jobs, nav, left, right)
        order = [m for m in METHODS if m in methods]
        run_tasks(_run_one, [(m, p, s, out, sub) for s in range(seeds) for m in order], jobs)
        evaluate_rules(out, method_config(p, "proposed", 0, sub), seeds, p.val_episodes, p.val_steps)
        chosen = _selected_seed(out, seeds) if "proposed" in order else None
        if chosen is not None:
            for sd in range(seeds):  # every seed on the corridor: the selected one is reported, the others beside it
                if (run_dir(out, "proposed", sd) / "val" / "metrics.json").exists():
                    _corridor(out, p, sd, sub)
            _gifs(out, p, chosen, sub)
            ps = _policy_set(out, p, preset, chosen, sub, seeds)
            if ship:
                from alongside.tasks.policy_sets import shipped_policy_set

                replace_tree(ps, shipped_policy_set())
    wall = clock.total
    return _report(out, preset, p, seeds, wall, docs, chosen, sub)


def _report(out: Path, preset: str, p: FollowPreset, seeds: int, wall: float, docs, chosen: int | None,
            sub: dict[str, Path]) -> dict[str, Any]:
    from alongside.plots.following import claims, write_report

    if docs is not None and Path(docs).exists() and not Path(docs).is_dir():
        raise ValueError(f"--docs {docs}: is a file. Fix: choose a folder.")
    rows = collect_rows(out, seeds)
    corridor = metrics(run_dir(out, "proposed", chosen), "corridor") if chosen is not None else None
    if corridor is not None:
        corridor = {k: v for k, v in corridor.items() if k != "per_episode"}
    keys = ("episodes", "collision", "reached", "reached_and_held", "reached_and_held_loose", "time_to_spot_s",
            "time_at_spot")
    corridor_seeds = {str(sd): {k: c.get(k) for k in keys} for sd in range(seeds)
                      if (c := metrics(run_dir(out, "proposed", sd), "corridor")) is not None}
    summary = {"preset": preset, "command": f"alongside reproduce follow --preset {preset} --seeds {seeds}",
               "git": git_revision(), "runs_git": runs_git(out), "wall_s": wall, "seeds": list(range(seeds)),
               "selected_seed": chosen, "val_episodes": p.val_episodes, "val_steps": p.val_steps, "val_seed": VAL_SEED,
               "metrics_version": 2, "train_wall_s": _train_walls(out),
               "subpolicies": {k: str(v) for k, v in sub.items()},
               "preset_config": {"follow": dataclasses.asdict(p.follow), "sac_env_steps": sac_budget(p)},
               "rules": {"config": "proposed", "seeds": seeds, "episodes": p.val_episodes},
               "rows": rows, "corridor": corridor, "corridor_per_seed": corridor_seeds,
               "thesis": {k: list(map(list, v)) for k, v in THESIS_TABLE_5_2.items()}}
    summary["runs"] = {m: {str(sd): f"runs/{m}_s{sd}" for sd in range(seeds) if run_dir(out, m, sd).exists()}
                       for m in METHODS}
    summary["claims"] = claims(summary, out)
    atomic_write_json(out / "summary.json", summary)
    write_report(out, summary, docs=Path(docs) if docs else None)
    return summary


def _in_all(preset: str, seeds: int, out: Path, jobs: int, docs, deps: dict[str, Path]) -> dict[str, Any]:
    """In ``reproduce all`` the attending sub-policies are those of ch. 4 and 6.1, as in the
    thesis: ``reproduce attend``'s WSAS left run and its mirror (the navigation one is trained
    here: the ch. 3 policies know one room)."""
    from alongside.reproduce.attend import run_dir as attend_dir

    return reproduce_follow(preset, max(seeds, 1), out, jobs, docs, left=str(attend_dir(deps["attend"], "wsas-left", 0)),
                            right=str(attend_dir(deps["attend"], "mirrored-right", 0)))


# joins `alongside reproduce all`
register("follow", "Person following (Table 5.2, Fig. 5.5–5.7)", "following.md", after=("attend",), order=40)(_in_all)
