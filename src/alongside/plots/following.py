"""Table 5.2, Fig. 5.5–5.7 and the claims of the person-following chapter, drawn from a
``reproduce follow`` folder.

Reads only saved files (the summary written by the reproduction, ``runs/*/episodes.csv``,
``runs/*/val/trajectories.json``, ``runs/*/corridor/trajectories.json``), so the report is
redrawn without training. Run folders are named in the summary (``runs``), not derived here.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from alongside.integration.generator import half_is_proposed
from alongside.stats import Sample, all_of, bar_test, compare, observed, untested
from alongside.training.checkpoint import atomic_write_json, atomic_write_text
from alongside.plots._common import (copy_to_docs, fmt_num, fmt_pct, held_key, save_png, seeds_label, source_lines,
                                     training_curves)
from alongside.plots.claims import attach_episodes, claim, claim_lines, decision_counts, episodes_file, sample, \
    split_episodes

__all__ = ["claims", "write_report", "redecide", "curves_figure", "episodes_figure", "LABELS", "normalise"]

LABELS = {"proposed": "Proposed", "full": "Proposed, full smoothing", "half": "Proposed, half smoothing",
          "thesis-setting": "Meta-agent, the thesis' setting (no domains, no clip, no shield)",
          "sac-attending": "SAC from scratch, attending mode", "sac-navigation": "SAC from scratch, navigation mode",
          "sac-transfer": "SAC with transfer", "random": "Random choices (no training)",
          "switch": "Distance switch (hand-written, no training)"}
THESIS_COLLISION = 0.1401  # the proposed method's validation collision rate in the thesis (Table 5.2)
HELD_BAR = 0.9  # the person reached and a side held in ≥ 90 % of the episodes
POLICY_NAMES = ("left", "nav", "right")
FAR_M, NEAR_M = 2.5, 1.5  # Fig. 5.6's distances (alongside.tasks.follow_eval)
RATES = ("val_collision", "val_reached_and_held", "val_reached_and_held_loose", "val_hit_person")


def normalise(summary: dict[str, Any]) -> dict[str, Any]:
    """Bring a summary written before the stricter reached-and-held (``metrics_version`` 2) to
    today's keys, in place: its rows' reached-and-held was the loose one (0.5 m of a spot, no
    heading test, over the episodes without a collision), so it moves to
    ``val_reached_and_held_loose`` and the strict figure is left unmeasured (None)."""
    if summary.get("metrics_version", 1) >= 2:
        return summary
    for r in summary.get("rows", []):
        if "val_reached_and_held" in r and "val_reached_and_held_loose" not in r:
            r["val_reached_and_held_loose"] = r.pop("val_reached_and_held")
            r["val_reached_and_held_loose_std"] = r.pop("val_reached_and_held_std", None)
            r["val_reached_and_held"], r["val_reached_and_held_std"] = None, None
    for c in [summary.get("corridor") or {}, *(summary.get("corridor_per_seed") or {}).values()]:
        if "reached_and_held" in c and "reached_and_held_loose" not in c:
            c["reached_and_held_loose"], c["reached_and_held"] = c.pop("reached_and_held"), None
    summary["metrics_version"] = 2
    return summary


def _row(summary: dict[str, Any], method: str) -> dict[str, Any] | None:
    return next((r for r in summary["rows"] if r["method"] == method), None)


def _pm(r: dict[str, Any], key: str, pct: bool = True) -> str:
    mean, std = r.get(key), r.get(key + "_std")
    f = fmt_pct if pct else fmt_num
    return f(mean) if std is None or len(r.get("seeds") or []) < 2 else f"{f(mean)} ± {f(std)}"


HELD_WORDS = {"val_reached_and_held": "reached and held (0.3 m, |α| < 15° for ≥ 75 % of the time after; over all "
                                      "episodes)",
              "val_reached_and_held_loose": "reached and held, loose (0.5 m, no heading test; over the episodes "
                                            "without a collision: the rows measured before the strict figure)"}


def _choices_by_seed(out: Path | None, summary: dict[str, Any]) -> dict[str, list[float]] | None:
    """Per proposed seed, the shares of Fig. 5.6: from the row (every validation episode) or,
    for runs validated before the row kept them, from the saved trajectories (a few episodes)."""
    p = _row(summary, "proposed")
    per = (p or {}).get("per_seed") or {}
    if per.get("nav_when_far") and per.get("attend_when_near"):
        return {"nav_when_far": per["nav_when_far"], "attend_when_near": per["attend_when_near"], "from": "all"}
    if out is None:
        return None
    shares = {"nav_when_far": [], "attend_when_near": [], "from": "trajectories"}
    for path in summary.get("runs", {}).get("proposed", {}).values():
        f = Path(out) / path / "val" / "trajectories.json"
        if not f.exists():
            continue
        far = near = far_nav = near_att = 0
        for t in json.loads(f.read_text()):
            rows = np.array(t["rows"], float)
            if len(rows) < 2:
                continue
            d, c = rows[:-1, 7], rows[1:, 8]  # the distance before each step, the choice made at it
            far, far_nav = far + int((d >= FAR_M).sum()), far_nav + int(((d >= FAR_M) & (c == 1)).sum())
            near, near_att = near + int((d < NEAR_M).sum()), near_att + int(((d < NEAR_M) & (c != 1)).sum())
        if far and near:
            shares["nav_when_far"].append(far_nav / far)
            shares["attend_when_near"].append(near_att / near)
    return shares if shares["nav_when_far"] else None


def claims(summary: dict[str, Any], out: Path | None = None) -> list[dict[str, Any]]:
    """The chapter's claims, each decided by a test over seeds (``alongside.stats``); evidence
    quotes the numbers. ``out``: the reproduction folder, for what only its runs hold."""
    normalise(summary)
    res: list[dict[str, Any]] = []
    eps = summary.get("val_episodes")

    def smp(r, key):
        return sample(r, key, rate=key in RATES, episodes=eps, label=(r or {}).get("method", key))

    def add(text, evidence, verdict):
        res.append(claim(text, evidence, verdict))

    p = _row(summary, "proposed")
    if p is not None:
        add("The proposed method validates at or below the thesis' 14.01 % collision rate",
            f"{_pm(p, 'val_collision')} % over {seeds_label(p)} × {eps} episodes",
            bar_test(smp(p, "val_collision"), "<=", THESIS_COLLISION))
        key = held_key(p, prefix="val_")
        add(f"With the proposed method the person is {HELD_WORDS[key].split(' (')[0]} in ≥ 90 % of the episodes",
            f"{_pm(p, key)} % ({HELD_WORDS[key]})", bar_test(smp(p, key), ">=", HELD_BAR))
    for other, thesis in (("full", "38.34"), ("half", "78.0")):
        o = _row(summary, other)
        if p is not None and o is not None:
            add(f"The proposed smoothing collides less than {LABELS[other].lower().split(', ')[1]} (thesis: 14.01 "
                f"vs {thesis} %)", f"{_pm(p, 'val_collision')} ({seeds_label(p)}) vs {_pm(o, 'val_collision')} % ({seeds_label(o)})"
                + _half_note(summary, other), compare(smp(p, "val_collision"), "<", smp(o, "val_collision")))
    full, half = _row(summary, "full"), _row(summary, "half")
    if full is not None and half is not None:
        add("Full smoothing collides less than half smoothing (thesis: 38.34 vs 78.0 %)",
            f"{_pm(full, 'val_collision')} ({seeds_label(full)}) vs {_pm(half, 'val_collision')} % ({seeds_label(half)})",
            compare(smp(full, "val_collision"), "<", smp(half, "val_collision")))
    _rule_claims(summary, p, smp, add)
    sacs = [r for r in (_row(summary, m) for m in ("sac-attending", "sac-navigation", "sac-transfer")) if r]
    if p is not None and sacs:
        add("Every SAC baseline collides more than the proposed method (thesis: 80–98 % vs 14 %)",
            ", ".join(f"{r['method']} {_pm(r, 'val_collision')} %" for r in sacs)
            + f" vs proposed {_pm(p, 'val_collision')} %",
            all_of(compare(smp(r, "val_collision"), ">", smp(p, "val_collision")) for r in sacs))
    tr, att, nav = _row(summary, "sac-transfer"), _row(summary, "sac-attending"), _row(summary, "sac-navigation")
    if tr is not None and att is not None and nav is not None:
        add("Transfer from the navigation policy collides less than SAC from scratch in either mode (thesis: 80.34 "
            "vs 85.34 and 98.0 %)",
            f"{_pm(tr, 'val_collision')} vs {_pm(att, 'val_collision')} and {_pm(nav, 'val_collision')} %",
            all_of([compare(smp(tr, "val_collision"), "<", smp(att, "val_collision")),
                    compare(smp(tr, "val_collision"), "<", smp(nav, "val_collision"))]))
    if att is not None and nav is not None:
        add("SAC in attending mode (with α) collides less than in navigation mode (thesis: 85.34 vs 98.0 %)",
            f"{_pm(att, 'val_collision')} vs {_pm(nav, 'val_collision')} %",
            compare(smp(att, "val_collision"), "<", smp(nav, "val_collision")))
    _choice_claim(summary, out, add)
    _corridor_claim(summary, add)
    return res


def _half_note(summary: dict[str, Any], method: str) -> str:
    """Half smoothing differs from the proposed one only where navigation acts within ξ; with
    the navigation domain at ξ or beyond it never does, and the two are one method."""
    reason = _half_reason(summary)
    return f" (by construction {reason})" if method == "half" and reason else ""


def _half_reason(summary: dict[str, Any]) -> str:
    """Why half smoothing is the proposed method under the report's domains ('' where it is not)."""
    nb = ((summary.get("preset_config") or {}).get("follow") or {}).get("nav_beyond")
    if not half_is_proposed(nb):
        return ""
    return (f"the same method here: navigation is admissible only beyond {nb:g} m ≥ ξ = 2 m, so half smoothing's "
            "only difference, navigation within ξ unsmoothed, never acts")


def _half_absent(summary: dict[str, Any]) -> list[str]:
    """A line saying why half smoothing has no row, where it is the proposed method by construction."""
    reason = _half_reason(summary)
    if _row(summary, "half") is not None or not reason:
        return []
    return [f"No half-smoothing row: by construction {reason}; the same actions on random states: "
            "tests/integration/test_generator.py.", ""]


def _rule_claims(summary: dict[str, Any], p: dict[str, Any] | None, smp, add) -> None:
    """What the trained meta-agent gains over random choices and the distance switch (the same
    sub-policies, domains, smoothing and shield, the same episodes), and what the domains, clip
    and shield give over the thesis' setting."""
    if p is None:
        return
    for rule in ("random", "switch"):
        r = _row(summary, rule)
        if r is None:
            continue
        name = "random choices" if rule == "random" else "the distance switch"
        add(f"The trained meta-agent collides less than {name}",
            f"{_pm(p, 'val_collision')} ({seeds_label(p)}) vs {_pm(r, 'val_collision')} % ({seeds_label(r)})",
            compare(smp(p, "val_collision"), "<", smp(r, "val_collision")))
        key = held_key(p, r, prefix="val_")
        add(f"The trained meta-agent reaches and holds a side in more episodes than {name}",
            f"{_pm(p, key)} vs {_pm(r, key)} % ({HELD_WORDS[key]})", compare(smp(p, key), ">", smp(r, key)))
        add(f"The trained meta-agent spends more of the time at a spot than {name}",
            f"{_pm(p, 'val_time_at_spot')} vs {_pm(r, 'val_time_at_spot')} %",
            compare(smp(p, "val_time_at_spot"), ">", smp(r, "val_time_at_spot")))
    ts = _row(summary, "thesis-setting")
    if ts is not None:
        add("The policy domains, the person clip and the shield lower the meta-agent's collisions (proposed vs the "
            "thesis' setting)", f"{_pm(p, 'val_collision')} vs {_pm(ts, 'val_collision')} %",
            compare(smp(p, "val_collision"), "<", smp(ts, "val_collision")))


def _choice_claim(summary: dict[str, Any], out: Path | None, add) -> None:
    text = ("The meta-agent chooses navigation far from the person and an attending policy near him (Fig. 5.6): "
            "≥ 80 % of the steps at ≥ 2.5 m, and within 1.5 m")
    cfg = (summary.get("preset_config") or {}).get("follow") or {}
    forced = cfg.get("nav_beyond") is not None and cfg["nav_beyond"] >= NEAR_M
    by = _choices_by_seed(out, summary)
    if by is None:
        old = next((c for c in summary.get("claims", []) if c["claim"].startswith(text[:40])), None)
        if old is not None:
            add(text, old["evidence"], untested("the shares per seed were not saved (they came from a few saved "
                                                "episodes of the run folders)"))
        return
    far = Sample.from_summary(float(np.mean(by["nav_when_far"])), float(np.std(by["nav_when_far"])),
                              len(by["nav_when_far"]), label="navigation at ≥ 2.5 m")
    near = Sample.from_summary(float(np.mean(by["attend_when_near"])), float(np.std(by["attend_when_near"])),
                               len(by["attend_when_near"]), label="attending within 1.5 m")
    source = "every validation episode" if by["from"] == "all" else "the saved trajectories (a few episodes per seed)"
    evidence = (f"navigation at ≥ 2.5 m: {fmt_pct(far.mean)} % of the steps; attending within 1.5 m: "
                f"{fmt_pct(near.mean)} % (mean over {far.n} seeds, {source})")
    if forced:  # within nav_beyond only attending is admissible: the near half is the mask's, not learned
        add(text, evidence + f"; within 1.5 m forced by the domains (navigation only beyond {cfg['nav_beyond']:g} m), "
            "so only the far half is tested", bar_test(far, ">=", 0.8))
    else:
        add(text, evidence, all_of([bar_test(far, ">=", 0.8), bar_test(near, ">=", 0.8)]))


def _corridor_claim(summary: dict[str, Any], add) -> None:
    per = summary.get("corridor_per_seed") or {}
    if not per:
        return
    c = summary.get("corridor") or {}
    episodes = [v.get("episodes") or c.get("episodes") for v in per.values()]
    key = "reached_and_held" if all(v.get("reached_and_held") is not None for v in per.values()) \
        else "reached_and_held_loose"
    held = [v[key] for v in per.values()]
    rah = Sample.from_summary(float(np.mean(held)), float(np.std(held)), len(held), episodes=episodes[0], rate=True,
                              label="corridor reached and held")
    collisions = sum(round(v["collision"] * (e or 0)) for v, e in zip(per.values(), episodes))
    add("On the corridor the robot reaches the walking person and attends him — a spot reached and then held in "
        "≥ 50 % of the episodes — without a collision (Fig. 5.7)",
        f"every seed, {episodes[0]} episodes each (collision / {'reached and held' if key == 'reached_and_held' else 'reached and held, loose'} "
        f"/ time at a spot): " + ", ".join(f"s{sd} {fmt_pct(v['collision'])} / {fmt_pct(v[key])} / "
                                         f"{fmt_pct(v.get('time_at_spot'))} %" for sd, v in per.items())
        + f"; selected seed {summary.get('selected_seed')}",
        all_of([observed(collisions == 0, f"collisions in every seed's corridor episodes: {collisions}"),
                bar_test(rah, ">=", 0.5)]))


# ---- figures -----------------------------------------------------------------------------------
def curves_figure(out: Path, summary: dict[str, Any]) -> Figure | None:
    """Fig. 5.5: rolling-100 training reward, collision rate and duration, mean over seeds."""
    return training_curves(out, summary.get("runs", {}), LABELS)


def episodes_figure(trajs: list[dict[str, Any]], title: str, map_size: tuple[float, float] | None = None) -> Figure | None:
    """Fig. 5.6 / 5.7: per episode, the robot's path with the person's, the distance to the
    person over time and the policy the meta-agent chose."""
    trajs = [t for t in trajs if len(t["rows"]) > 1]
    if not trajs:
        return None
    fig = Figure(figsize=(13, 2.9 * len(trajs)))
    axes = np.atleast_2d(fig.subplots(len(trajs), 3, gridspec_kw={"width_ratios": [1.4, 1, 1]}))
    for k, t in enumerate(trajs):
        r = np.array(t["rows"], float)
        ax_p, ax_d, ax_c = axes[k]
        ax_p.plot(r[:, 1], r[:, 2], color="tab:red", lw=1.3, label="robot")
        ax_p.plot(r[:, 4], r[:, 5], color="tab:blue", lw=1.0, ls="--", label="person")
        ax_p.plot(r[0, 1], r[0, 2], "o", color="tab:red", mec="0.2")
        ax_p.plot(r[-1, 4], r[-1, 5], "o", color="tab:blue", ms=9, mec="0.2")
        for side in (1.0, -1.0):  # the final attending spots
            ax_p.plot(r[-1, 4] - side * np.sin(r[-1, 6]), r[-1, 5] + side * np.cos(r[-1, 6]), "o", color="tab:green", ms=5)
        ax_p.set_aspect("equal")
        ax_p.set_title(f"{title}: episode {k + 1}" + (" (collision)" if t.get("collision") else ""), fontsize=9)
        if map_size is not None:
            ax_p.set_xlim(0, map_size[0])
            ax_p.set_ylim(0, map_size[1])
        ax_d.plot(r[:, 0], r[:, 7], color="tab:purple")
        ax_d.axhline(1.0, color="0.5", lw=0.8, ls=":")
        ax_d.set_ylabel("distance to the person (m)", fontsize=8)
        ax_c.step(r[1:, 0], r[1:, 8], where="pre", color="tab:orange", lw=0.9)
        ax_c.set_yticks([0, 1, 2], ["0 left", "1 nav", "2 right"])
        ax_c.set_ylim(-0.3, 2.3)
        for ax in (ax_d, ax_c):
            ax.set_xlabel("time (s)", fontsize=8)
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def _trajs(out: Path, path: str | None, name: str) -> list[dict[str, Any]]:
    f = out / path / name / "trajectories.json" if path else None
    return json.loads(f.read_text()) if f is not None and f.exists() else []


# ---- report ------------------------------------------------------------------------------------
def _table(summary: dict[str, Any]) -> str:
    thesis = summary.get("thesis", {})
    head = ("| Method | Seeds | Train reward | Train collision % | Train duration s | Train env steps | Val collision % "
            "| Val duration s | Val steps | Val s at the thesis' pace | Reached and held % | Reached and held, loose % "
            "| Time to spot s | Hit person % | Thesis val collision % | Thesis val duration s |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for r in summary["rows"]:
        # the thesis trained its meta-agent in the thesis' setting: its proposed row stands beside both
        t = thesis.get("proposed" if r["method"] == "thesis-setting" else r["method"])
        dash = lambda key, pct=True: _pm(r, key, pct) if r.get(key) is not None else "–"  # noqa: E731
        lines.append(
            f"| {LABELS.get(r['method'], r['method'])} | {len(r['seeds']) or '–'} | {dash('train_reward', False)} | "
            f"{dash('train_collision')} | {dash('train_duration_s', False)} | "
            f"{fmt_num(r.get('train_env_steps'), ',.0f') if r.get('train_env_steps') is not None else '–'} | "
            f"{_pm(r, 'val_collision')} | {_pm(r, 'val_duration_s', False)} | {fmt_num(r.get('val_episode_steps'), '.0f')} | "
            f"{fmt_num(r.get('val_duration_thesis_s'), '.1f')} | {_pm(r, 'val_reached_and_held')} | "
            f"{_pm(r, 'val_reached_and_held_loose')} | {fmt_num(r.get('val_time_to_spot_s'))} | "
            f"{fmt_pct(r.get('val_hit_person'))} | "
            f"{f'{t[3][0]} ± {t[3][1]}' if t else '–'} | {f'{t[4][0]} ± {t[4][1]}' if t else '–'} |")
    return head + "\n".join(lines) + "\n"


def _metrics_table(summary: dict[str, Any]) -> str:
    head = ("| Method | Choice left / nav / right % | Time at a spot % | Mean abs Δω rad/s | Follow-Bench success % |\n"
            "|---|---|---|---|---|\n")
    lines = [f"| {LABELS.get(r['method'], r['method'])} | "
             f"{' / '.join(fmt_pct(r['choice'][k]) for k in POLICY_NAMES)} | {_pm(r, 'val_time_at_spot')} | "
             f"{fmt_num(r.get('val_mean_abs_dw'), '.3f')} | {fmt_pct(r.get('val_fb_success'))} |"
             for r in summary["rows"]]
    return head + "\n".join(lines) + "\n"


def _budget(summary: dict[str, Any]) -> str:
    pc = summary["preset_config"]
    if pc.get("sac_env_steps") is not None:
        return f"SAC baselines trained for {pc['sac_env_steps']:,} env steps each (the meta-agent's budget)"
    return (f"SAC baselines limited to {fmt_num(pc.get('sac_time_limit'), '.0f')} s each (the meta-agent trained "
            "about 20 min: not the same budget)")


def write_report(out: Path, summary: dict[str, Any], docs: Path | None = None, redraw: bool = True) -> Path:
    """following.md, following.json (the rows' per-episode values beside it, in
    following_episodes.json) and the figures in ``out`` (copies in ``docs``). ``redraw`` False:
    the figures already in ``out`` are kept as they are (a report re-decided from its JSON)."""
    out = Path(out)
    normalise(summary)
    runs = summary.get("runs", {})
    chosen = summary.get("selected_seed")
    proposed = runs.get("proposed", {}).get(str(chosen)) if chosen is not None else None
    names = ("following_fig5_5_curves.png", "following_fig5_6.png", "following_fig5_7_corridor.png")
    drawn = []
    if redraw:
        figs = dict(zip(names, (curves_figure(out, summary),
                                episodes_figure(_trajs(out, proposed, "val")[:4], "follow", (16.0, 16.0)),
                                episodes_figure(_trajs(out, proposed, "corridor")[:2], "corridor"))))
        for name, fig in figs.items():
            if fig is not None:
                save_png(fig, out / name)
                drawn.append(name)
    else:
        drawn = [n for n in names if (out / n).exists()]
    gifs = [g for g in ("following.gif", "following_corridor.gif") if (out / g).exists()]
    cfg = summary["preset_config"]["follow"]
    md = [
        "# Person following by policy integration (thesis Table 5.2, Fig. 5.5–5.7)",
        "",
        f"Produced by `{summary['command']}` (git `{summary['git']}`; runs trained at "
        f"{', '.join(f'`{g}`' for g in summary.get('runs_git', [])) or 'n/a'}; wall time "
        f"{summary['wall_s'] / 60:.1f} min on this machine, all calls into this folder; training alone "
        f"{sum(summary.get('train_wall_s', {}).values()) / 60:.0f} core-minutes over "
        f"{len(summary.get('train_wall_s', {}))} runs, one core each). Preset "
        f"`{summary['preset']}`: {cfg['episodes']} episodes × {cfg['max_steps']} steps per run on map "
        f"`{cfg['map']}`, {cfg['num_envs']} worlds; {_budget(summary)}. Sub-policies: "
        + ", ".join(f"{k} `{v}`" for k, v in summary["subpolicies"].items()) + ".",
        "",
        *source_lines(summary, "method"),
        f"Validation: {summary['val_episodes']} deterministic episodes of {summary.get('val_steps', cfg['max_steps'])} "
        "steps (the task's episode length, whatever the training episodes were) per run on "
        f"`follow`, starts drawn from the map's start region (seeds {summary['val_seed']} + episode; training "
        "and selection never use them); random choices and the distance switch run through the proposed row's "
        "policy domains, smoothing and shield on the same episodes. Collision: with an obstacle or the person; "
        "duration: simulated seconds per episode (an episode ends only on a collision or after its steps). A step "
        "lasts 0.1 s or more here (stc), so 1,500 steps are about 155 s against the thesis' about 31 s: "
        "\"val s at the thesis' pace\" is the steps run × 31 s / 1,500, the column to hold beside the thesis'. "
        "Reached and held: a spot reached (0.3 m, |α| < 15°) and the robot at a spot for ≥ 75 % of the time "
        "after, over all episodes (a collision counts as not held); loose: within 0.5 m of a spot for ≥ 75 % of "
        "that time, no heading test, over the episodes without a collision (the figure earlier reports "
        "quoted; rows measured before the strict one carry only this). Mean ± std over seeds; a deterministic "
        "rule is one evaluation. The thesis' columns are Gazebo, 1,500-step episodes; its proposed row is its "
        "own setting (no domains, no clip, no shield).",
        "",
        _table(summary),
        "",
        *_half_absent(summary),
        "Further metrics (mean over seeds; definitions in docs/following.md):",
        "",
        _metrics_table(summary),
        f"## Claims ({decision_counts(summary['claims'])})",
        "",
        "Each claim is decided by a test over seeds at p < 0.05 (`alongside.stats`): held, not held (the test "
        "the other way rejects it) or undecided (the difference is inside the spread, or one seed gives no "
        "spread to test with); a bar is held by the end of the interval.",
        "",
    ]
    md += claim_lines(summary["claims"])
    md += ["", "## Figures", ""]
    captions = {
        "following_fig5_5_curves.png": "Fig. 5.5: training curves (rolling 100 episodes, mean over seeds).",
        "following_fig5_6.png": f"Fig. 5.6: validation episodes of the proposed method (seed {chosen}): path (red: "
                                "robot, blue dashed: person, green: the spots), distance to the person, chosen policy.",
        "following_fig5_7_corridor.png": "Fig. 5.7: the corridor, the person walking from x = 25 m to x = 16 m.",
    }
    for name in drawn:
        md += [captions[name], "", f"![{name}]({name})", ""]
    for g in gifs:
        md += [f"![{g}]({g})", ""]
    lean, episodes = split_episodes(summary, "method")
    files = ["following.md", "following.json"]
    if episodes:
        atomic_write_json(out / episodes_file("following"), episodes, indent=None)
        files.append(episodes_file("following"))
    atomic_write_text(out / "following.md", "\n".join(md))
    atomic_write_json(out / "following.json", lean)
    copy_to_docs(out, docs, [*files, *drawn, *gifs])
    return out / "following.md"


def redecide(path: Path) -> Path:
    """Re-decide the claims of a saved report from its JSON (and the per-episode values beside
    it) and rewrite its .json and .md in place, the figures as they are."""
    path = Path(path)
    summary = attach_episodes(normalise(json.loads(path.read_text())), path.parent, "following", "method")
    summary["claims"] = claims(summary)
    return write_report(path.parent, summary, redraw=False)
