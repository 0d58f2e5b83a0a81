"""``alongside reproduce dynamic``: thesis Table 6.1 and Fig. 6.7–6.8 from one command.

Person following among APF pedestrians (thesis ch. 6.2) on ``follow-crowd``: the Double-DQN
meta-agent over the same frozen sub-policies, trained in the dynamic world

- ``scratch``: from scratch (thesis row 1);
- ``transfer``: starting from the static world's meta-agent of the same seed (thesis row 2);
- ``social`` (ours, beyond the thesis): transfer, with a reward that trades the spot for the
  others' room — every step inside a non-target person's personal space (0.5 m) costs
  ``intrusion_penalty``.

The static meta-agents and the sub-policies come from a ``reproduce follow`` folder (``--follow``,
default ``results/follow``); its policy domains and preset are reused. Each run is validated on
100 deterministic episodes of ``follow-crowd`` from seeded starts never trained on (the crowd's
starts and goals drawn by the map itself); training rows are over every training episode, as the
thesis' Table 6.1. The best scenario and its seed are chosen on a selection set (50 other
follow-crowd episodes per seed), and the crowd policy set is that seed's only if the scenario
beats the static meta-agents there too; otherwise the static meta-agent is the set's. The
report records a hash of the configuration it ran (``config_hash``), so that a saved report made
by another configuration is detected. Reports are drawn from the saved results only
(``alongside.plots.dynamic``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any


from alongside.training.checkpoint import atomic_write_json, replace_tree
from alongside.tasks.follow_config import FollowTrainConfig
from alongside.training.pool import check_preset, check_run_folder, run_tasks, runs_git, wall_clock
from alongside.reproduce.follow import PRESETS as FOLLOW_PRESETS, SELECT_SEED, VAL_SEED, _validate
from alongside.reproduce.follow import evaluate_rules, rule_folder, run_dir
from alongside.reproduce.rows import metrics, rule_row, train_stats, val_row
from alongside.reproduce.all import register
from alongside.training.process import git_revision

__all__ = ["DynamicPreset", "PRESETS", "SCENARIOS", "THESIS_TABLE_6_1", "reproduce_dynamic", "collect_rows",
           "config_hash", "selection", "choose"]

SCENARIOS = ("scratch", "transfer", "social")
MAP = "follow-crowd"

# Thesis Table 6.1 (Gazebo, 3 trials, training): reward, collision %, duration s — (mean, std).
THESIS_TABLE_6_1 = {
    "scratch": ((-155.12, 264.7), (71.39, 6.92), (38.35, 22.4)),
    "transfer": ((-179.2, 282.06), (67.59, 3.87), (40.07, 22.79)),
}


@dataclass(frozen=True)
class DynamicPreset:
    follow_preset: str  # the reproduce-follow preset whose runs (sub-policies, static meta-agents) are used
    episodes: int  # training episodes per run (thesis: 3,000)
    max_steps: int  # steps per training episode (thesis: 1,500)
    intrusion_penalty: float  # the social scenario's reward per step inside another's personal space
    val_episodes: int
    val_steps: int
    eval_episodes: int  # per periodic evaluation round (best.pt), on follow-crowd starts apart from validation
    select_episodes: int = 50  # selection-set episodes per seed of the best scenario (the shipped seed)


PRESETS = {
    # ≈ 25 min on 2 cores after `reproduce follow --preset quick`: 400 × 600 steps per run
    "quick": DynamicPreset("quick", episodes=400, max_steps=600, intrusion_penalty=-5.0, val_episodes=100,
                           val_steps=1500, eval_episodes=64),
    # seconds: the pipeline runs (tests); numbers mean nothing
    "smoke": DynamicPreset("smoke", episodes=2, max_steps=20, intrusion_penalty=-5.0, val_episodes=2, val_steps=20,
                           eval_episodes=2, select_episodes=2),
    # the thesis' counts: 3,000 × 1,500 steps
    "full": DynamicPreset("full", episodes=3000, max_steps=1500, intrusion_penalty=-5.0, val_episodes=100,
                          val_steps=1500, eval_episodes=64),
}


def _follow_summary(follow_out: Path) -> dict[str, Any]:
    path = Path(follow_out) / "summary.json"
    if not path.exists():
        raise ValueError(f"--follow {follow_out}: no summary.json there. Fix: run `alongside reproduce follow "
                         f"--out {follow_out}` first (its sub-policies and static meta-agents are this one's start).")
    return json.loads(path.read_text())


def _scenario_fields(p: DynamicPreset, scenario: str, seed: int = 0) -> FollowTrainConfig:
    """A scenario's run config before the paths (sub-policies, static meta-agent) are filled in:
    the follow reproduction's proposed config on follow-crowd."""
    base_preset = FOLLOW_PRESETS[p.follow_preset]
    cfg = dataclasses.replace(base_preset.follow, method="proposed", seed=seed, map=MAP, episodes=p.episodes,
                              max_steps=p.max_steps, eval_episodes=min(base_preset.follow.eval_episodes, p.eval_episodes))
    if scenario == "social":
        cfg = dataclasses.replace(cfg, intrusion_penalty=p.intrusion_penalty)
    return cfg


_PATHS = ("nav", "left", "right", "init_meta", "seed")  # where a run's inputs lie: not part of its configuration
# config fields added later, at the value that runs as before (a report made before them hashes the same)
_ADDED = (("robot", "fetch"), ("eval_map", None), ("target_obs", "oracle"), ("predict_horizon", 2.0),
          ("hidden_nav", None), ("shield_clear", None), ("side_widen", None),
          ("shield_person", None), ("shield_spread", None), ("meta_layout", "union"))


def config_hash(p: DynamicPreset, scenarios: tuple[str, ...] = SCENARIOS) -> str:
    """sha256 (16 hex digits) of what ``reproduce dynamic`` runs under preset ``p``: the preset
    and every scenario's run config, less the paths of its inputs and its seed. A saved report
    whose hash differs from today's was made by another configuration (``tests`` check the
    committed one)."""
    configs = {sc: {k: v for k, v in dataclasses.asdict(_scenario_fields(p, sc)).items()
                    if k not in _PATHS and (k, v) not in _ADDED} for sc in scenarios}
    blob = json.dumps({"preset": dataclasses.asdict(p), "scenarios": configs}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def scenario_config(p: DynamicPreset, scenario: str, seed: int, follow_out: Path) -> FollowTrainConfig:
    """A scenario's run: the follow reproduction's proposed config on follow-crowd, over its
    sub-policies (and, for transfer and social, its static meta-agent of the same seed)."""
    sub = _follow_summary(follow_out)["subpolicies"]
    cfg = dataclasses.replace(_scenario_fields(p, scenario, seed), nav=sub["nav"], left=sub["left"], right=sub["right"])
    if scenario in ("transfer", "social"):
        static = run_dir(follow_out, "proposed", seed)
        if not (static / "policy.pt").exists():
            raise ValueError(f"{static}: no static meta-agent for seed {seed}. Fix: run `alongside reproduce follow "
                             f"--seeds {seed + 1} --out {follow_out}`.")
        cfg = dataclasses.replace(cfg, init_meta=str(static))
    return cfg


def _run_one(args: tuple) -> str:
    scenario, p, seed, out, follow_out = args
    from alongside.tasks.follow import train_follow

    folder = run_dir(out, scenario, seed)
    cfg = scenario_config(p, scenario, seed, follow_out)
    check_run_folder(folder, cfg)
    if (folder / "val" / "metrics.json").exists():
        return f"{folder.name}: done before"
    start = time.perf_counter()
    train_follow(cfg, folder, progress=False, tensorboard=False)
    _validate(folder, cfg, p.val_episodes, VAL_SEED, map_name=MAP, max_steps=p.val_steps)
    return f"{folder.name}: {time.perf_counter() - start:.0f} s"


def _static_eval(follow_out: Path, p: DynamicPreset, seed: int, out: Path, name: str, episodes: int,
                 eval_seed: int) -> dict[str, Any]:
    """The static world's meta-agent of ``seed``, unchanged, on ``episodes`` follow-crowd
    episodes (``name``: val or select); saved in ``runs/static_s<seed>/<name>``."""
    from alongside.tasks.follow_eval import evaluate_follow
    from alongside.tasks.follow_config import follow_params
    from alongside.tasks.policy_sets import load_subpolicies
    from alongside.training.policies import load_policy

    path = run_dir(out, "static", seed) / name / "metrics.json"
    if path.exists():
        return json.loads(path.read_text())
    cfg = scenario_config(p, "transfer", seed, follow_out)
    agent, _ = load_policy(run_dir(follow_out, "proposed", seed), "follow", "auto")
    params = dataclasses.replace(follow_params(cfg), max_steps=p.val_steps)
    res = evaluate_follow(agent, params, episodes, eval_seed, MAP, load_subpolicies(cfg.nav, cfg.left, cfg.right),
                          trajectories=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(path, res)
    return res


def _static_row(follow_out: Path, p: DynamicPreset, seeds: int, out: Path) -> None:
    """The static world's meta-agents, unchanged, validated in the dynamic world (what the thesis'
    transfer starts from)."""
    for seed in range(seeds):
        _static_eval(follow_out, p, seed, out, "val", p.val_episodes, VAL_SEED)


def collect_rows(out: Path, seeds: int) -> list[dict[str, Any]]:
    """One row per scenario (and the static meta-agents): mean ± std over the validated seeds;
    then random choices and the distance switch on the same episodes."""
    rows = []
    for scenario in ("static", *SCENARIOS):
        per = [(s, v, train_stats(run_dir(out, scenario, s))) for s in range(seeds)
               if (v := metrics(run_dir(out, scenario, s))) is not None]
        if per:
            rows.append({"scenario": scenario, **val_row(per, prefix="")})
    rand = [(s, v) for s in range(seeds) if (v := metrics(rule_folder(out, "random", s))) is not None]
    if rand:
        rows.append(rule_row("random", rand, deterministic=False, key="scenario", prefix=""))
    switch = metrics(rule_folder(out, "switch", 0))
    if switch is not None:
        rows.append(rule_row("switch", [(0, switch)], deterministic=True, key="scenario", prefix=""))
    return rows


def selection(out: Path, p: DynamicPreset, scenarios: tuple[str, ...], seeds: int,
              follow_out: Path) -> dict[str, dict[str, Any]]:
    """Every scenario's validated seeds, and the static meta-agents, on the selection set (other
    starts of follow-crowd, seeded from ``SELECT_SEED``, never the reported ones): per seed its
    collision rate and reached-and-held, and their means. The best scenario, its shipped seed
    and whether it beats the static meta-agent are decided on these alone."""
    table = {}
    for scenario in ("static", *scenarios):
        per = {}
        for seed in range(seeds):
            folder = run_dir(out, scenario, seed)
            if scenario == "static":
                if not (run_dir(follow_out, "proposed", seed) / "policy.pt").exists():
                    continue
                m = _static_eval(follow_out, p, seed, out, "select", p.select_episodes, SELECT_SEED)
            elif (folder / "val" / "metrics.json").exists():
                path = folder / "select" / "metrics.json"
                if not path.exists():
                    _validate(folder, scenario_config(p, scenario, seed, follow_out), p.select_episodes, SELECT_SEED,
                              name="select", map_name=MAP, max_steps=p.val_steps, trajectories=0)
                m = json.loads(path.read_text())
            else:
                continue
            per[str(seed)] = {"collision": m["collision"], "reached_and_held": m["reached_and_held"]}
        if per:
            table[scenario] = {"episodes": p.select_episodes, "per_seed": per,
                               **{k: sum(v[k] for v in per.values()) / len(per) for k in ("collision", "reached_and_held")}}
    return table


def _score(entry: dict[str, Any]) -> tuple[float, float]:
    """Fewest collisions, then most reached-and-held (a selection entry or one seed's)."""
    return entry["collision"], -entry["reached_and_held"]


def choose(table: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """From :func:`selection`'s table: the best trained scenario (its seed means), its seed, the
    static meta-agents' best seed, and which of the two is shipped: the trained scenario only if
    it beats the static meta-agents' mean on the selection set."""
    trained = {sc: e for sc, e in table.items() if sc in SCENARIOS}
    if not trained:
        return {"best": None, "selected_seed": None, "beats_static": None, "shipped": None, "shipped_seed": None}
    best = min(trained, key=lambda sc: (*_score(trained[sc]), SCENARIOS.index(sc)))
    static = table.get("static")
    beats = static is None or _score(trained[best]) < _score(static)
    return {"best": best, "selected_seed": _best_seed(trained[best]), "beats_static": beats,
            "shipped": best if beats else "static", "shipped_seed": _best_seed(trained[best] if beats else static)}


def _best_seed(entry: dict[str, Any]) -> int:
    return int(min(entry["per_seed"], key=lambda s: (*_score(entry["per_seed"][s]), int(s))))


def _policy_set(out: Path, p: DynamicPreset, preset: str, seeds: int, scenario: str, seed: int,
                follow_out: Path) -> Path:
    """OUT/policy-set: the sub-policies and the shipped meta-agent (a trained scenario's, or the
    static one's from the follow reproduction when no scenario beats it on the selection set)."""
    from alongside.tasks.policy_sets import write_policy_set

    cfg = scenario_config(p, "transfer" if scenario == "static" else scenario, seed, follow_out)
    meta = run_dir(follow_out, "proposed", seed) if scenario == "static" else run_dir(out, scenario, seed)
    val = json.loads((run_dir(out, scenario, seed) / "val" / "metrics.json").read_text())
    keys = ("collision", "hit_other", "intrusions_per_min", "reached_and_held", "duration_s")
    manifest = {"command": f"alongside reproduce dynamic --preset {preset} --seeds {seeds}", "git": git_revision(),
                "runs_git": runs_git(out), "scenario": scenario, "selected_seed": seed,
                "selected_on": f"{p.select_episodes} episodes on {MAP} seeded from the selection seed",
                "validation": {"map": MAP, "episodes": val["episodes"], **{k: val[k] for k in keys}},
                "sources": {"nav": cfg.nav, "left": cfg.left, "right": cfg.right}}
    return write_policy_set(out / "policy-set", Path(cfg.nav), Path(cfg.left), Path(cfg.right), meta, manifest)


def shipped_crowd_set() -> Path:
    """The crowd policy set shipped in the package (``--ship``)."""
    from importlib import resources

    return Path(str(resources.files("alongside") / "policies" / "crowd"))


def _gif(out: Path, p: DynamicPreset, scenario: str, seed: int, follow_out: Path) -> None:
    """Fig. 6.8 as a GIF: one validation episode of a scenario's policy among the pedestrians."""
    from alongside.tasks.follow_config import follow_params
    from alongside.tasks.policy_sets import load_subpolicies
    from alongside.tasks.follow_eval import render_episode
    from alongside.training.policies import load_policy
    from alongside.sim.maps import load_map
    from alongside.sim.render import save_gif

    if (out / "dynamic.gif").exists():
        return
    cfg = scenario_config(p, scenario, seed, follow_out)
    meta, _ = load_policy(run_dir(out, scenario, seed), "follow", "auto")
    params = dataclasses.replace(follow_params(cfg), max_steps=min(p.val_steps, 900))
    frames = render_episode(meta, load_subpolicies(cfg.nav, cfg.left, cfg.right), params, load_map(MAP), VAL_SEED,
                            every=4)
    save_gif(frames, out / "dynamic.gif", fps=12)


def reproduce_dynamic(preset: str = "quick", seeds: int = 3, out: str | Path = "results/dynamic", jobs: int = 2,
                      docs: str | Path | None = None, follow: str | Path = "results/follow",
                      scenarios: tuple[str, ...] = SCENARIOS, ship: bool = False) -> dict[str, Any]:
    """Train, validate and report Table 6.1 and Fig. 6.7–6.8 (see the module docstring); the
    best scenario's seed chosen on a selection set becomes ``OUT/policy-set`` (``ship``: copied
    into the package, ``alongside/policies/crowd``)."""
    p = check_preset(PRESETS, preset, seeds, jobs)
    unknown = sorted(set(scenarios) - set(SCENARIOS))
    if unknown:
        raise ValueError(f"--scenarios {unknown}: unknown. Fix: use some of {list(SCENARIOS)}.")
    out, follow_out = Path(out), Path(follow)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: is a file. Fix: choose a folder.")
    _follow_summary(follow_out)  # fails early, with the fix, when the static reproduction is missing
    out.mkdir(parents=True, exist_ok=True)
    with wall_clock(out / f"wall-{preset}.json") as clock:
        order = [s for s in SCENARIOS if s in scenarios]
        run_tasks(_run_one, [(sc, p, s, out, follow_out) for s in range(seeds) for sc in order], jobs)
        _static_row(follow_out, p, seeds, out)
        evaluate_rules(out, scenario_config(p, "transfer", 0, follow_out), seeds, p.val_episodes, p.val_steps, MAP)
        rows = collect_rows(out, seeds)
        selected = selection(out, p, order, seeds, follow_out)
        chosen = choose(selected)
        if chosen["best"] is not None:
            _gif(out, p, chosen["best"], chosen["selected_seed"], follow_out)
            ps = _policy_set(out, p, preset, seeds, chosen["shipped"], chosen["shipped_seed"], follow_out)
            if ship:
                replace_tree(ps, shipped_crowd_set())
    wall = clock.total
    from alongside.plots.dynamic import claims, write_report

    summary = {"preset": preset, "command": f"alongside reproduce dynamic --preset {preset} --seeds {seeds}",
               "git": git_revision(), "runs_git": runs_git(out), "wall_s": wall, "seeds": list(range(seeds)),
               "map": MAP, "follow": str(follow_out), "val_episodes": p.val_episodes, "val_steps": p.val_steps,
               "val_seed": VAL_SEED, "metrics_version": 2, "preset_config": dataclasses.asdict(p),
               "rules": {"config": "transfer", "seeds": seeds, "episodes": p.val_episodes},
               "train_config": {sc: dataclasses.asdict(scenario_config(p, sc, 0, follow_out)) for sc in order},
               "config_hash": config_hash(p, tuple(order)), "rows": rows, "best": chosen["best"],
               "selected_seed": chosen["selected_seed"], "beats_static": chosen["beats_static"],
               "shipped": chosen["shipped"], "shipped_seed": chosen["shipped_seed"],
               "selection": {"seed": SELECT_SEED, "episodes": p.select_episodes, "rule": "fewest collisions, then "
                             "most reached-and-held, seed means; a trained scenario is shipped only if it beats the "
                             "static meta-agents' means", "scores": selected},
               "thesis": {k: list(map(list, v)) for k, v in THESIS_TABLE_6_1.items()},
               "runs": {sc: {str(s): f"runs/{sc}_s{s}" for s in range(seeds) if run_dir(out, sc, s).exists()}
                        for sc in order}}
    summary["claims"] = claims(summary)
    atomic_write_json(out / "summary.json", summary)
    write_report(out, summary, docs=Path(docs) if docs else None)
    return summary


# joins `alongside reproduce all`
register("dynamic", "Following among pedestrians (Table 6.1, Fig. 6.7–6.8)", "dynamic.md", after=("follow",),
         order=50)(lambda preset, seeds, out, jobs, docs, deps: reproduce_dynamic(preset, seeds, out, jobs, docs, follow=deps["follow"]))
