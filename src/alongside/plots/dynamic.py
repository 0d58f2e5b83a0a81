"""Table 6.1, Fig. 6.7–6.8 and the claims of person following among pedestrians (thesis ch. 6.2),
drawn from a ``reproduce dynamic`` folder.

Reads only saved files (the summary the reproduction writes, ``runs/*/episodes.csv``); run
folders are named in the summary (``runs``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from alongside.stats import bar_test, compare
from alongside.training.checkpoint import atomic_write_json, atomic_write_text
from alongside.plots._common import (copy_to_docs, fmt_num, fmt_pct, held_key, save_png, seeds_label, source_lines,
                                     training_curves)
from alongside.plots.claims import attach_episodes, claim, claim_lines, decision_counts, episodes_file, sample, \
    split_episodes

__all__ = ["claims", "write_report", "redecide", "curves_figure", "LABELS", "COLLISION_BAR", "normalise"]

LABELS = {"static": "Static meta-agent, no training among pedestrians",
          "scratch": "Training from scratch", "transfer": "Training with transfer (from the static meta-agent)",
          "social": "Ours: transfer + personal-space penalty", "random": "Random choices (no training)",
          "switch": "Distance switch (hand-written, no training)"}
COLLISION_BAR = 0.30  # the best scenario collides in at most 30 % of the episodes (thesis: 67.59 %)
RATES = ("collision", "hit_other", "hit_person", "reached_and_held", "reached_and_held_loose")
TRAINED = ("scratch", "transfer", "social")


def normalise(summary: dict[str, Any]) -> dict[str, Any]:
    """A summary written before the stricter reached-and-held (``metrics_version`` 2), brought to
    today's keys in place: its rows' figure was the loose one (``reached_and_held_loose``)."""
    if summary.get("metrics_version", 1) >= 2:
        return summary
    for r in summary.get("rows", []):
        if "reached_and_held" in r and "reached_and_held_loose" not in r:
            r["reached_and_held_loose"] = r.pop("reached_and_held")
            r["reached_and_held_loose_std"] = r.pop("reached_and_held_std", None)
            r["reached_and_held"], r["reached_and_held_std"] = None, None
    summary["metrics_version"] = 2
    return summary


def _row(summary: dict[str, Any], scenario: str) -> dict[str, Any] | None:
    return next((r for r in summary["rows"] if r["scenario"] == scenario), None)


def _pm(r: dict[str, Any], key: str, pct: bool = True) -> str:
    mean, std = r.get(key), r.get(key + "_std")
    f = fmt_pct if pct else (lambda x: fmt_num(x, ".1f"))
    return f(mean) if std is None or len(r.get("seeds", [])) < 2 else f"{f(mean)} ± {f(std)}"


def _best(summary: dict[str, Any]) -> dict[str, Any] | None:
    """The scenario the reproduction named best (else the one with the fewest collisions)."""
    trained = [r for r in summary["rows"] if r["scenario"] in TRAINED]
    named = _row(summary, summary["best"]) if summary.get("best") else None
    return named or min(trained, key=lambda r: r["collision"], default=None)


def claims(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The chapter's claims, each decided by a test over seeds (``alongside.stats``)."""
    normalise(summary)
    res: list[dict[str, Any]] = []
    eps = summary.get("val_episodes")

    def smp(r, key):
        return sample(r, key, rate=key in RATES, episodes=eps, label=(r or {}).get("scenario", key))

    def add(text, evidence, verdict):
        res.append(claim(text, evidence, verdict))

    best = _best(summary)
    if best is not None:
        add(f"The best scenario validates at ≤ {100 * COLLISION_BAR:.0f} % collision among the pedestrians (thesis: "
            "67.59 % for its best, training)",
            f"{best['scenario']}: {_pm(best, 'collision')} % over {seeds_label(best)} × {eps} episodes (training episodes: "
            f"{_pm(best, 'train_collision')} %)", bar_test(smp(best, "collision"), "<=", COLLISION_BAR))
    sc, tr = _row(summary, "scratch"), _row(summary, "transfer")
    if sc is not None and tr is not None:
        add("Transfer from the static meta-agent collides less than training from scratch (thesis: 67.59 vs 71.39 %, "
            "training)", f"training {_pm(tr, 'train_collision')} vs {_pm(sc, 'train_collision')} %; validation "
            f"{_pm(tr, 'collision')} vs {_pm(sc, 'collision')} %",
            compare(smp(tr, "train_collision"), "<", smp(sc, "train_collision")))
    so = _row(summary, "social")
    if so is not None and tr is not None:
        add("The personal-space penalty intrudes on the other people less often than plain transfer",
            f"{_pm(so, 'intrusions_per_min', False)} vs {_pm(tr, 'intrusions_per_min', False)} intrusions per minute; "
            f"collision {_pm(so, 'collision')} vs {_pm(tr, 'collision')} %",
            compare(smp(so, "intrusions_per_min"), "<", smp(tr, "intrusions_per_min")))
    st = _row(summary, "static")
    if st is not None and best is not None:
        add("Training among the pedestrians collides less than the static meta-agent run there unchanged",
            f"{best['scenario']} {_pm(best, 'collision')} vs static {_pm(st, 'collision')} %",
            compare(smp(best, "collision"), "<", smp(st, "collision")))
    for rule in ("random", "switch"):
        r = _row(summary, rule)
        if r is None or best is None:
            continue
        name = "random choices" if rule == "random" else "the distance switch"
        who = f"The {best['scenario']} meta-agent (the best scenario)"
        add(f"{who} collides less than {name} among the pedestrians",
            f"{_pm(best, 'collision')} ({seeds_label(best)}) vs {_pm(r, 'collision')} % ({seeds_label(r)})",
            compare(smp(best, "collision"), "<", smp(r, "collision")))
        key = held_key(best, r)
        add(f"{who} reaches and holds a side in more episodes than {name}",
            f"{_pm(best, key)} vs {_pm(r, key)} % ({'strict' if key == 'reached_and_held' else 'loose: 0.5 m, no heading test, over the episodes without a collision'})",
            compare(smp(best, key), ">", smp(r, key)))
        add(f"{who} intrudes on the other people less often than {name}",
            f"{_pm(best, 'intrusions_per_min', False)} vs {_pm(r, 'intrusions_per_min', False)} per minute",
            compare(smp(best, "intrusions_per_min"), "<", smp(r, "intrusions_per_min")))
    return res


def curves_figure(out: Path, summary: dict[str, Any]) -> Figure | None:
    """Fig. 6.7: rolling-100 training reward, collision rate and duration, mean over seeds."""
    return training_curves(out, summary.get("runs", {}), LABELS)


def _table(summary: dict[str, Any]) -> str:
    thesis = summary.get("thesis", {})
    lines = ["| scenario | seeds | val collision % | with other people % | intrusions / min | reached and held % | "
             "reached and held, loose % | time at a spot % | val duration s | val s at the thesis' pace | "
             "train collision % | train reward | thesis train collision % | thesis reward |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in summary["rows"]:
        t = thesis.get(r["scenario"])
        lines.append(
            f"| {LABELS.get(r['scenario'], r['scenario'])} | {len(r['seeds']) or '–'} | {_pm(r, 'collision')} | "
            f"{_pm(r, 'hit_other')} | {_pm(r, 'intrusions_per_min', False)} | {_pm(r, 'reached_and_held')} | "
            f"{_pm(r, 'reached_and_held_loose')} | {_pm(r, 'time_at_spot')} | {_pm(r, 'duration_s', pct=False)} | "
            f"{fmt_num(r.get('duration_thesis_s'), '.1f')} | {_pm(r, 'train_collision')} | "
            f"{_pm(r, 'train_reward', pct=False)} | " + (f"{t[1][0]} ± {t[1][1]} | {t[0][0]} ± {t[0][1]} |" if t else "— | — |"))
    return "\n".join(lines)


def _selection_lines(summary: dict[str, Any]) -> list[str]:
    """How the best scenario and the shipped crowd set were chosen (reports from before the
    selection set have none)."""
    sel = summary.get("selection")
    if not sel or summary.get("best") is None:
        return []
    scores = "; ".join(f"{sc} {fmt_pct(e['collision'])} % collisions, {fmt_pct(e['reached_and_held'])} % reached and "
                       f"held ({len(e['per_seed'])} seeds)" for sc, e in sel["scores"].items())
    verdict = (f"it beats the static meta-agents there, so the crowd set is {summary['best']} seed "
               f"{summary['shipped_seed']}" if summary.get("beats_static") else
               f"it does not beat the static meta-agents there, so the crowd set keeps the static meta-agent (seed "
               f"{summary['shipped_seed']})")
    return [f"Selection (config `{summary.get('config_hash', 'n/a')}`): {sel['episodes']} episodes per seed on "
            f"`{summary['map']}` seeded from {sel['seed']}, apart from validation ({sel['rule']}): {scores}. Best "
            f"scenario: {summary['best']}; {verdict}.", ""]


def write_report(out: Path, summary: dict[str, Any], docs: Path | None = None, redraw: bool = True) -> Path:
    """dynamic.md, dynamic.json (per-episode values beside it) and the figure in ``out``
    (copies in ``docs``); ``redraw`` False keeps the figure already there."""
    out = Path(out)
    normalise(summary)
    drawn = []
    fig = curves_figure(out, summary) if redraw else None
    if fig is not None:
        save_png(fig, out / "dynamic_fig6_7_curves.png")
    if (out / "dynamic_fig6_7_curves.png").exists() and (redraw is False or fig is not None):
        drawn.append("dynamic_fig6_7_curves.png")
    gifs = [g for g in ("dynamic.gif",) if (out / g).exists()]
    p = summary["preset_config"]
    md = [
        "# Person following among pedestrians (thesis Table 6.1, Fig. 6.7–6.8)",
        "",
        f"Produced by `{summary['command']}` (git `{summary['git']}`; runs trained at "
        f"{', '.join(f'`{g}`' for g in summary.get('runs_git', [])) or 'n/a'}; wall time "
        f"{summary['wall_s'] / 60:.1f} min on this machine, all calls into this folder). Preset "
        f"`{summary['preset']}`: {p['episodes']} episodes × {p['max_steps']} steps per run on `{summary['map']}` "
        "(the follow room with six APF pedestrians), the sub-policies and static meta-agents of "
        f"`{summary['follow']}`.",
        "",
        *source_lines(summary, "scenario"),
        *_selection_lines(summary),
        f"Validation: {summary['val_episodes']} deterministic episodes of {summary['val_steps']} steps per run on "
        f"`{summary['map']}` from the map's start region (seeds {summary['val_seed']} + episode; training never "
        "uses them); random choices and the distance switch run through the transfer scenario's domains and "
        "smoothing on the same episodes. Collision: with an obstacle, the target or another person; with other "
        "people: the share of episodes ending against a non-target person; intrusions: entries into a non-target "
        "person's personal space (0.5 m, edge to edge) per minute; reached and held: a spot reached (0.3 m, "
        "|α| < 15°) and the robot at a spot ≥ 75 % of the time after, over all episodes; loose: within 0.5 m, "
        "no heading test, over the episodes without a collision (rows measured before the strict figure carry "
        "only this). A step lasts 0.1 s or more (1,500 steps ≈ 155 s; the thesis' ≈ 31 s): \"val s at the "
        "thesis' pace\" is the steps run × 31 s / 1,500. Training columns: every training episode, as the "
        "thesis' Table 6.1 (its numbers are Gazebo, training, 3 trials). Mean ± std over seeds.",
        "",
        _table(summary),
        "",
        f"## Claims ({decision_counts(summary['claims'])})",
        "",
        "Each claim is decided by a test over seeds at p < 0.05 (`alongside.stats`): held, not held or undecided.",
        "",
        *claim_lines(summary["claims"]),
        "",
        "## Figures",
        "",
    ]
    if drawn:
        md += ["Fig. 6.7: training curves (rolling 100 episodes, mean over seeds).", "",
               "![dynamic_fig6_7_curves.png](dynamic_fig6_7_curves.png)", ""]
    for g in gifs:
        md += [f"Fig. 6.8 as an episode: the best scenario ({summary.get('best')}) among the pedestrians.", "",
               f"![{g}]({g})", ""]
    lean, episodes = split_episodes(summary, "scenario")
    files = ["dynamic.md", "dynamic.json"]
    if episodes:
        atomic_write_json(out / episodes_file("dynamic"), episodes, indent=None)
        files.append(episodes_file("dynamic"))
    atomic_write_text(out / "dynamic.md", "\n".join(md))
    atomic_write_json(out / "dynamic.json", lean)
    copy_to_docs(out, docs, [*files, *drawn, *gifs])
    return out / "dynamic.md"


def redecide(path: Path) -> Path:
    """Re-decide a saved report's claims from its JSON (and the per-episode values beside it);
    rewrite its .json and .md in place, the figure as it is."""
    path = Path(path)
    summary = attach_episodes(normalise(json.loads(path.read_text())), path.parent, "dynamic", "scenario")
    summary["claims"] = claims(summary)
    return write_report(path.parent, summary, redraw=False)
