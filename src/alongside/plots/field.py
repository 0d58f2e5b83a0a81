"""The field report (``alongside reproduce field``): tables per robot, a per-family bar chart
of SR, and the claims, drawn from the summary the reproduction writes.

Claims follow what the field asks of a follower (docs/following.md, "Field metrics"): for the
``fast`` base, SR ≥ 85 % over all families and ≥ 70 % in each, collisions and TinP ≤ 3 %, and
≥ 15 SR points over each rule-based follower; the learned meta-agent ≥ 10 points over the
distance switch and random choices, family by family (the report says where it is not); for
``fetch`` SR ≥ 80 % over all families; and, with no margin, what the learning adds: the
meta-agent's SR over all families against the switch's and random choices', the proposed
follower's collisions against DWA's. Each is decided by a test over seeds (``alongside.stats``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from alongside.plots._common import copy_to_docs, fmt_num, fmt_pct, save_png
from alongside.plots.claims import claim, claim_lines, decision_counts, episodes_file, sample, split_episodes
from alongside.stats import all_of, bar_test, compare
from alongside.training.checkpoint import atomic_write_json, atomic_write_text

__all__ = ["claims", "write_report", "bar_figure", "LABELS", "BARS"]

LABELS = {"proposed": "proposed (learned meta-agent)", "switch": "distance switch", "random": "random choices",
          "dwa": "DWA follower", "sfm": "social-force follower"}
# (robot, metric, op, bar, family scope): the field's bars
BARS = (("fast", "sr", ">=", 0.85, "all"), ("fast", "sr", ">=", 0.70, "each"), ("fast", "collision", "<=", 0.03, "all"),
        ("fast", "tinp", "<=", 0.03, "all"), ("fetch", "sr", ">=", 0.80, "all"))
RULE_MARGIN = 0.15  # SR points the shipped follower must gain over each rule-based follower
META_MARGIN = 0.10  # ... the learned meta-agent over the switch and random choices, per family
_NAMES = {"sr": "SR", "collision": "collision rate", "tinp": "TinP"}
_OF = {"dwa": "the DWA follower's", "sfm": "the social-force follower's", "switch": "the distance switch's",
       "random": "random choices'"}


def _row(summary: dict[str, Any], method: str, robot: str, family: str) -> dict[str, Any] | None:
    return next((r for r in summary["rows"] if (r["method"], r["robot"], r["family"]) == (method, robot, family)), None)


def _pm(r: dict[str, Any] | None, key: str, pct: bool = True) -> str:
    if r is None:
        return "–"
    f = fmt_pct if pct else (lambda x: fmt_num(x, ".2f"))
    std = r.get(key + "_std")
    return f(r[key]) if std is None else f"{f(r[key])} ± {f(std)}"


def _smp(r: dict[str, Any] | None, key: str) -> Any:
    rate = key in ("sr", "collision")
    return sample(r, key, rate=rate, episodes=r["episodes"] if r else None,
                  label=f"{r['method']} {r['robot']} {r['family']}" if r else key)


def claims(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The field's claims (module docstring), for the robots the summary holds."""
    out = []
    robots = sorted({r["robot"] for r in summary["rows"]})
    families = summary["families"]
    for robot, key, op, bar, scope in BARS:
        if robot not in robots:
            continue
        words = "at least" if op == ">=" else "at most"
        if scope == "all":
            r = _row(summary, "proposed", robot, "all")
            out.append(claim(f"{robot}: the proposed follower's {_NAMES[key]} over all families is {words} "
                             f"{100 * bar:.0f} %", f"{_pm(r, key)} %", bar_test(_smp(r, key), op, bar)))
        else:
            rows = [_row(summary, "proposed", robot, f) for f in families]
            out.append(claim(f"{robot}: the proposed follower's {_NAMES[key]} is {words} {100 * bar:.0f} % in every "
                             "family", ", ".join(f"{f} {_pm(r, key)} %" for f, r in zip(families, rows)),
                             all_of(bar_test(_smp(r, key), op, bar) for r in rows)))
    for robot in robots:
        prop = _row(summary, "proposed", robot, "all")
        for rule in ("dwa", "sfm", "switch"):
            r = _row(summary, rule, robot, "all")
            if r is None or prop is None:
                continue
            out.append(claim(f"{robot}: the proposed follower's SR over all families beats {_OF[rule]} by "
                             f"≥ {100 * RULE_MARGIN:.0f} points", f"{_pm(prop, 'sr')} vs {_pm(r, 'sr')} %",
                             compare(_smp(prop, "sr"), ">", _smp(r, "sr"), margin=-RULE_MARGIN)))
        # what the learning adds, with no margin: the meta-agent against the rule and random
        # choices over the same sub-policies, and the collisions against the best rule follower's
        for rule in ("switch", "random"):
            r = _row(summary, rule, robot, "all")
            if r is not None and prop is not None:
                out.append(claim(f"{robot}: the learned meta-agent's SR over all families beats {_OF[rule]}",
                                 f"{_pm(prop, 'sr')} vs {_pm(r, 'sr')} %", compare(_smp(prop, "sr"), ">", _smp(r, "sr"))))
        r = _row(summary, "dwa", robot, "all")
        if r is not None and prop is not None:
            out.append(claim(f"{robot}: the proposed follower collides less than the DWA follower over all families",
                             f"{_pm(prop, 'collision')} vs {_pm(r, 'collision')} %",
                             compare(_smp(prop, "collision"), "<", _smp(r, "collision"))))
        for family in families:
            prop_f = _row(summary, "proposed", robot, family)
            for rule in ("switch", "random"):
                r = _row(summary, rule, robot, family)
                if r is None or prop_f is None:
                    continue
                out.append(claim(f"{robot}, {family}: the learned meta-agent's SR beats {_OF[rule]} by ≥ "
                                 f"{100 * META_MARGIN:.0f} points", f"{_pm(prop_f, 'sr')} vs {_pm(r, 'sr')} %",
                                 compare(_smp(prop_f, "sr"), ">", _smp(r, "sr"), margin=-META_MARGIN)))
    return out


def bar_figure(summary: dict[str, Any], robot: str) -> Figure | None:
    """SR per family (and over all), one bar per method, for ``robot``; error bars: std over seeds."""
    rows = [r for r in summary["rows"] if r["robot"] == robot]
    if not rows:
        return None
    families = [*summary["families"], "all"]
    methods = [m for m in LABELS if any(r["method"] == m for r in rows)]
    fig = Figure(figsize=(10, 3.6))
    ax = fig.add_subplot(1, 1, 1)
    width = 0.8 / len(methods)
    for i, m in enumerate(methods):
        vals, errs = [], []
        for f in families:
            r = _row(summary, m, robot, f)
            vals.append(100 * r["sr"] if r else 0.0)
            errs.append(100 * (r.get("sr_std") or 0.0) if r else 0.0)
        ax.bar([j + (i - (len(methods) - 1) / 2) * width for j in range(len(families))], vals, width, yerr=errs,
               label=LABELS[m], capsize=2)
    ax.set_xticks(range(len(families)), families)
    ax.set_ylabel("SR %")
    ax.set_ylim(0, 100)
    split = summary.get("split", "validation")
    ax.set_title(f"Follow-Bench SR on the {split} scenes of suite:field, robot {robot}, target in line of sight")
    ax.legend(fontsize=7, ncol=len(methods), loc="upper center", bbox_to_anchor=(0.5, -0.12))
    fig.tight_layout()
    return fig


def _kinds(r: dict[str, Any]) -> str:
    """The collision rate by what was hit, as % of episodes: the target / other people / the rest."""
    if "hit_person" not in r:
        return "–"
    return " / ".join(f"{100 * r[k]:.1f}" for k in ("hit_person", "hit_other", "collision_obstacle"))


def _table(summary: dict[str, Any], robot: str) -> list[str]:
    """The robot's rows; TinP at the side spot (``tinp_spot``) and the collisions by kind as
    columns where a row has them."""
    rows = [r for r in summary["rows"] if r["robot"] == robot]
    spot = any("tinp_spot" in r for r in rows)
    kinds = any("hit_person" in r for r in rows)
    head = ("| method | family | SR % | TVR % | TinT % | side TinT % | TinP % |" + (" TinP at his side % |" if spot else "")
            + " jerk m/s³ | collision % |" + (" hit: target / others / obstacles % |" if kinds else "")
            + " reached and held % |")
    lines = [head, "|---" * (10 + spot + kinds) + "|"]
    for r in rows:
        lines.append(f"| {LABELS.get(r['method'], r['method'])} | {r['family']} | {_pm(r, 'sr')} | {_pm(r, 'tvr')} | "
                     f"{_pm(r, 'tint')} | {_pm(r, 'tint_side')} | {_pm(r, 'tinp')} | "
                     + (f"{_pm(r, 'tinp_spot') if 'tinp_spot' in r else '–'} | " if spot else "")
                     + f"{_pm(r, 'jerk', False)} | {_pm(r, 'collision')} | "
                     + (f"{_kinds(r)} | " if kinds else "") + f"{_pm(r, 'reached_and_held')} |")
    return lines


def _training_line(t: dict[str, Any]) -> str:
    """The robot's training time by part (each run's own clock, over every call that trained it)."""
    def mins(v):
        return "–" if v is None else f"{v / 60:.1f}"

    metas = ", ".join(mins(v) for v in t["meta_s"])
    k = t.get("wall_seeds")
    what = "All of it" if k in (None, len(t["meta_s"])) else \
        f"The sub-policies and the first {'meta-agent' if k == 1 else f'{k} meta-agents'} (a later call trained the rest)"
    whole = f" {what} took {mins(t['wall_s'])} min of wall time, in one call from nothing." \
        if t.get("wall_s") is not None else ""
    lefts = t["left_s"] if isinstance(t["left_s"], list) else [t["left_s"]]
    if len(lefts) > 1:
        chosen = t.get("left_chosen", 0)
        left = (f"left attending {' and '.join(mins(v) for v in lefts)} ({len(lefts)} seeds; seed {chosen}, whose "
                f"follower scored best on the selection scenes, kept after {mins(t.get('choose_s'))} min of scoring; "
                f"the right one is its mirror)")
    else:
        left = f"left attending {mins(lefts[0])} (the right one is its mirror)"
    return (f"Trained here (each run's own clock, added up over the calls that trained it, in min): navigation "
            f"{mins(t['nav_s'])}, {left}, the meta-agent{'s' if len(t['meta_s']) > 1 else ''} {metas}.{whole}")


def report_stem(split: str = "validation") -> str:
    """The report's file names: field.* on the validation scenes, field_<split>.* on others."""
    return "field" if split == "validation" else f"field_{split}"


def write_report(out: Path, summary: dict[str, Any], docs: Path | None = None) -> Path:
    """field.md, field.json (per-episode values beside it), a bar chart per robot and the
    family GIFs already in ``out``; copies in ``docs``. On the selection scenes (``split``
    "select", design choices) the files are field_select.*, and no GIF."""
    out = Path(out)
    split = summary.get("split", "validation")
    stem = report_stem(split)
    robots = sorted({r["robot"] for r in summary["rows"]})
    drawn = []
    for robot in robots:
        fig = bar_figure(summary, robot)
        if fig is not None:
            save_png(fig, out / f"{stem}_sr_{robot}.png")
            drawn.append(f"{stem}_sr_{robot}.png")
    gifs = sorted(g.name for g in out.glob("field_*.gif")) if split == "validation" else []
    scenes = ("validation scenes per family (seeds 200,000 on: never trained or selected on)" if split == "validation"
              else "selection scenes per family (seeds 100,000 on: apart from training and validation; for design "
                   "choices, never a reported figure)")
    options = summary.get("follow_options") or {}
    settings = ("" if not options else " Following options for every follower: "
                + ", ".join(f"{k} = " + (", ".join(f"{x} ({r})" for r, x in v.items()) if isinstance(v, dict) else f"{v}")
                            for k, v in options.items()) + " (docs/following.md; a robot's own value: for its "
                                                           "followers only).")
    md = ["# Following in the field's scenes (suite:field, Follow-Bench's metrics)", "",
          f"Produced by `{summary['command']}` (git `{summary['git']}`; the evaluation took "
          f"{summary.get('cells_core_s', summary['wall_s']) / 60:.1f} core-minutes on this machine, cells run one "
          f"core each in any call). {summary['episodes_per_family']} {scenes}, the target seen only in line of "
          f"sight.{settings} Mean ± std over seeds "
          "(proposed: its training seeds; random choices: three generator seeds; the distance switch, DWA and SFM "
          "are deterministic). Metrics: docs/following.md, \"Field metrics\" (SR, TVR, TinT, TinP, jerk as "
          "Follow-Bench defines them; side TinT is TinT's counterpart for a robot at the person's side)."
          + (" TinP at his side: TinP's circle put at the side spot the robot is nearer, each step — what a robot "
             "standing exactly there would score, the crowd's own density beside him." if any(
              "tinp_spot" in r for r in summary["rows"]) else ""), ""]
    for robot in robots:
        md += [f"## Robot `{robot}`", "", *_table(summary, robot), ""]
        if robot in summary.get("training", {}):
            md += [_training_line(summary["training"][robot]), ""]
        if f"{stem}_sr_{robot}.png" in drawn:
            md += [f"![{stem}_sr_{robot}.png]({stem}_sr_{robot}.png)", ""]
    md += [f"## Claims ({decision_counts(summary['claims'])})", "",
           "Each claim is decided by a test over seeds at p < 0.05 (`alongside.stats`): held, not held or undecided.",
           "", *claim_lines(summary["claims"]), ""]
    if gifs:
        md += ["## One validation episode per family", ""]
        md += [f"![{g}]({g})" for g in gifs] + [""]
    lean, episodes = split_episodes(summary, "id")
    files = [f"{stem}.md", f"{stem}.json"]
    if episodes:
        atomic_write_json(out / episodes_file(stem), episodes, indent=None)
        files.append(episodes_file(stem))
    atomic_write_text(out / f"{stem}.md", "\n".join(md))
    atomic_write_json(out / f"{stem}.json", lean)
    copy_to_docs(out, docs, [*files, *drawn, *gifs])
    return out / f"{stem}.md"
