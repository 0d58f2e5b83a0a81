"""The ``alongside reproduce`` command: its parser (one subcommand per report) and dispatch.

``alongside.cli`` adds this parser to its own; each reproduction's function is imported only
when it runs.
"""

from __future__ import annotations

import argparse
import sys

from alongside.options import count_arg, jobs_arg, names_arg, path_arg, retries_arg, seeds_arg

__all__ = ["add_parser"]


def _reproduce(args: argparse.Namespace) -> int:
    from alongside.training import pool

    from alongside.training.lock import folder_lock

    pool.FAILED.clear()
    with pool.use_executor(args.executor, args.ray_address, args.retries), folder_lock(args.out, f"reproduce {args.what}"):
        code = _reproduce_one(args)
    if pool.FAILED:
        print(f"alongside: {len(pool.FAILED)} run(s) failed after {args.retries} retr{'y' if args.retries == 1 else 'ies'} "
              "(the report lacks them): " + "; ".join(pool.FAILED) + ". Fix: see the messages above; run the same "
              "command again to resume.", file=sys.stderr)
        return 1
    return code


def _reproduce_one(args: argparse.Namespace) -> int:
    if args.what == "all":
        from alongside.reproduce.all import reproduce_all

        only = tuple(m.strip() for m in args.only.split(",")) if args.only else None
        result = reproduce_all(args.preset, args.seeds, args.out, args.jobs, args.docs, only)
        print(f"wrote {args.out}/report.md and report.html ({len(result['parts'])} reproductions, "
              f"{result['wall_s'] / 60:.1f} min)")
        return 0
    if args.what == "robustness":
        from alongside.reproduce.robustness import reproduce_robustness

        summary = reproduce_robustness(args.preset, args.seeds, args.out, args.jobs, args.docs, args.nav,
                                       None if args.no_attend else args.attend)
        report = "robustness.md"
    elif args.what == "generalise":
        from alongside.reproduce.generalise import reproduce_generalise

        summary = reproduce_generalise(args.preset, args.out, args.jobs, args.docs, args.nav_thesis, args.nav_robust,
                                       args.seeds, args.tasks, args.attend_thesis, args.attend_robust,
                                       args.attend_shield)
        report = "generalisation.md"
    elif args.what == "follow":
        from alongside.reproduce.follow import reproduce_follow

        methods = tuple(m.strip() for m in args.methods.split(",")) if args.methods else None
        summary = reproduce_follow(args.preset, args.seeds, args.out, args.jobs, args.docs, args.nav, args.left,
                                   args.right, args.ship, **({"methods": methods} if methods else {}))
        report = "following.md"
    elif args.what == "dynamic":
        from alongside.reproduce.dynamic import SCENARIOS, reproduce_dynamic

        scenarios = tuple(m.strip() for m in args.scenarios.split(",")) if args.scenarios else SCENARIOS
        summary = reproduce_dynamic(args.preset, args.seeds, args.out, args.jobs, args.docs, args.follow, scenarios,
                                    args.ship)
        report = "dynamic.md"
    elif args.what == "field":
        from alongside.plots.field import report_stem
        from alongside.reproduce.field import METHODS, reproduce_field
        from alongside.tasks.policy_sets import FOLLOW_OPTIONS

        methods = tuple(m.strip() for m in args.methods.split(",")) if args.methods else METHODS
        train = tuple(r.strip() for r in args.train.split(",")) if args.train else ()
        follow = {k: v for k in FOLLOW_OPTIONS if (v := getattr(args, k)) is not None}
        summary = reproduce_field(args.preset, args.out, args.docs, args.policies, methods, train, args.seeds, args.jobs,
                                  args.ship, args.split, follow)
        report = f"{report_stem(args.split)}.md"
    elif args.what in ("attend", "mirror"):
        from alongside.reproduce.attend import reproduce_attend, reproduce_mirror

        run = reproduce_attend if args.what == "attend" else reproduce_mirror
        summary = run(args.preset, args.seeds, args.out, args.jobs, args.docs)
        report = "attending.md"
    else:
        from alongside.reproduce.nav import reproduce_nav

        realism = [r.strip() for r in args.realism.split(",") if r.strip()]
        summary = reproduce_nav(args.preset, args.seeds, args.out, args.jobs, args.docs, realism, args.stack)
        report = "navigation.md"
    print(f"wrote {args.out}/summary.json and {args.out}/{report} ({len(summary['rows'])} rows, "
          f"{sum(c['held'] for c in summary['claims'])}/{len(summary['claims'])} claims held, "
          f"{summary['wall_s'] / 60:.1f} min)")
    return 0



def add_parser(sub) -> None:
    """``reproduce`` and its subcommands, on the ``alongside`` command's subparsers ``sub``."""
    from alongside.tasks.follow_config import FollowTrainConfig
    from alongside.tasks.policy_sets import FOLLOW_OPTIONS
    from alongside.training.config import add_field_options

    def common(r, out: str, preset: str, seeds: tuple[int, str] | None = (1, "seeds per row (default: 1)"),
               jobs: str = "runs trained at once, one thread each (default: 2)",
               docs: str = "also copy the report to this folder (e.g. docs/results)") -> None:
        """The flags every reproduction takes: --preset, --seeds (unless None), --out, --jobs, --docs."""
        r.add_argument("--preset", default="quick", help=preset)
        if seeds is not None:
            r.add_argument("--seeds", type=seeds_arg, default=seeds[0], help=seeds[1])
        r.add_argument("--out", type=path_arg, default=out, help=f"results folder (default: {out})")
        r.add_argument("--jobs", type=jobs_arg, default=2, help=jobs)
        r.add_argument("--docs", default=None, help=docs)
        r.set_defaults(func=_reproduce)

    p = sub.add_parser("reproduce", help="reproduce a thesis table/figure set (see `reproduce nav --help`)",
                       description="Train and evaluate every row of a thesis table; finished runs are not redone.")
    rsub = p.add_subparsers(dest="what", required=True)
    r = rsub.add_parser("nav", help="Table 3.2 and Figures 3.7–3.9 (navigation)",
                        description="Every row of Table 3.2 on nav-train, validated on nav-val, with curves, "
                                    "trajectories and the chapter's claims.")
    common(r, "results/nav", "quick (≈ 30 min on 2 cores) or full (10,000 episodes per run)",
           (1, "seeds per row (default: 1; the thesis ran one)"))
    r.add_argument("--realism", default="ideal",
                   help="comma-separated realism profiles, a table each: ideal (default), gazebo, or YAML files "
                        "(docs/simulator.md); e.g. ideal,gazebo")
    from alongside.reproduce.nav import PRESETS as NAV_REPRO

    r.add_argument("--stack", type=count_arg, default=None,
                   help="runs of one architecture trained as one stacked learner per worker, a row's seeds first "
                        "(default: the preset's, " + ", ".join(f"{k} {p.stack}" for k, p in NAV_REPRO.items())
                        + "; 1: every run alone; docs/agents.md)")
    for what, title, desc in (
        ("attend", "Fig. 4.5 (attending) and Fig. 6.2–6.3 (mirroring)",
         "Train the laser-CNN SAC on the attending task with WSAS (left, right, symmetric reward over several "
         "seeds), no smoothing and fixed smoothing; mirror the WSAS policies (full and pose-only inversion); "
         "validate all from one grid of starts and check the chapters' claims."),
        ("mirror", "Fig. 6.2–6.3 (mirroring attending policies)",
         "The WSAS left and right runs (trained if missing) and their full and pose-only mirrors, validated "
         "from one grid of starts; shares the results folder of `reproduce attend`."),
    ):
        r = rsub.add_parser(what, help=title, description=desc)
        common(r, "results/attend", "quick (≈ 75 min on 2 cores), smoke (seconds, numbers meaningless) or full "
                                    "(5,000 × 1,000 steps per run)",
               (1, "seeds per run (default: 1; side 'both' uses at least the preset's both_seeds)"))

    r = rsub.add_parser("follow", help="Table 5.2 and Fig. 5.5–5.7 (person following by policy integration)",
                        description="Train the sub-policies (navigation, left attending; right by mirroring) unless "
                                    "given, then every method of Table 5.2 over --seeds: the Double-DQN meta-agent "
                                    "with the proposed, full and half smoothing and the SAC baselines; validate each "
                                    "on follow, run the best proposed seed on the corridor, and write the report and "
                                    "a policy set.")
    common(r, "results/follow", "quick (≈ 100 min on 2 cores), robust (the shipped follower: sub-policies "
                                "that work in unseen rooms, behind the safety shield), smoke (seconds, numbers "
                                "meaningless) or full (1,000 × 1,500 steps per method)",
           (3, "seeds per method (default: 3, as the thesis' trials)"))
    r.add_argument("--nav", default=None, help="navigation run folder to use instead of training one")
    r.add_argument("--left", default=None, help="left attending run folder to use instead of training one")
    r.add_argument("--right", default=None, help="right attending run folder (default: the left one mirrored)")
    r.add_argument("--methods", type=names_arg, default=None, help="comma-separated subset of the methods (default: all seven "
                   "but half smoothing where navigation acts only beyond ξ: then it is the proposed method)")
    r.add_argument("--ship", action="store_true", help="copy the policy set into the package (alongside/policies/follow)")

    r = rsub.add_parser("dynamic", help="Table 6.1 and Fig. 6.7–6.8 (person following among APF pedestrians)",
                        description="On follow-crowd (six APF pedestrians): the meta-agent trained from scratch, with "
                                    "transfer from the static meta-agent, and ours (transfer + a personal-space "
                                    "penalty), over --seeds; validated there with the social metrics, beside the "
                                    "thesis' Table 6.1. Needs a `reproduce follow` folder (--follow).")
    common(r, "results/dynamic", "quick (≈ 25 min on 2 cores), smoke (seconds, numbers meaningless) or full "
                                 "(3,000 × 1,500 steps per run)",
           (3, "seeds per scenario (default: 3, as the thesis' trials)"))
    r.add_argument("--follow", type=path_arg, default="results/follow",
                   help="the `reproduce follow` folder whose sub-policies and static meta-agents are used")
    r.add_argument("--scenarios", type=names_arg, default=None, help="comma-separated subset of scratch, transfer, social (default: all)")
    r.add_argument("--ship", action="store_true", help="copy the best scenario's policy set into the package "
                                                       "(alongside/policies/crowd)")

    r = rsub.add_parser("field", help="following in the field's scenes (suite:field) beside rule-based followers",
                        description="Every follower — the policy sets given per robot (one per training seed), the "
                                    "distance switch, random choices, DWA and SFM — on the validation scenes of "
                                    "suite:field, family by family, the target seen only in line of sight; "
                                    "Follow-Bench's metrics with their spread over seeds, a chart, a GIF per family "
                                    "and the claims (docs/following.md).")
    r.add_argument("--preset", default="quick", help="quick (50 scenes per family), full (100) or smoke (seconds, "
                                                     "numbers meaningless)")
    r.add_argument("--out", type=path_arg, default="results/field", help="results folder (default: results/field)")
    r.add_argument("--docs", default=None, help="also copy the report to this folder (e.g. docs/results)")
    r.add_argument("--policies", default=None,
                   help="policy sets per robot: ROBOT=DIR, several training seeds as ROBOT=DIR+DIR, robots "
                        "comma-separated (e.g. fetch=src/alongside/policies/crowd)")
    r.add_argument("--train", type=names_arg, default=None,
                   help="robots whose followers are trained first on the suite's training scenes (e.g. fast,fetch; "
                        "sub-policies once per robot, --seeds meta-agents), unless --policies names theirs")
    r.add_argument("--seeds", type=seeds_arg, default=3, help="meta-agent seeds per trained robot (default: 3)")
    r.add_argument("--jobs", type=jobs_arg, default=2, help="runs trained, or followers evaluated on a family, at "
                                                            "once, one thread each (default: 2)")
    r.add_argument("--methods", type=names_arg, default=None,
                   help="comma-separated subset of proposed, switch, random, dwa, sfm (default: all)")
    r.add_argument("--ship", action="store_true", help="copy each trained robot's policy set of the seed chosen on "
                                                       "the selection scenes into the package "
                                                       "(alongside/policies/field-ROBOT)")
    r.add_argument("--split", choices=("validation", "select"), default="validation",
                   help="the scenes: validation (the report's, default) or select (suite:field-select, for design "
                        "choices: field_select.*)")
    add_field_options(r, FollowTrainConfig, per_robot=FOLLOW_OPTIONS,
                      predict_horizon="for every follower; default: the sets' own",
                      hidden_nav="for the meta-agents and the switch and random choices; default: off",
                      shield="for the meta-agents and the switch and random choices (dwa and sfm have none); "
                             "default: the sets' own",
                      shield_clear="for every follower; default: the sets' own",
                      shield_person="for the meta-agents and the switch and random choices; default: the sets' own",
                      shield_spread="for the meta-agents and the switch and random choices; default: the sets' own",
                      side_widen="for the meta-agents and the switch and random choices; default: the sets' own")
    r.set_defaults(func=_reproduce)

    r = rsub.add_parser("generalise", help="skills in rooms they were not trained in (thesis protocol vs robust)",
                        description="Train (unless given) a thesis-protocol and a robust navigation policy, evaluate "
                                    "both on nav-train, nav-val and the fixed generated validation suite (per "
                                    "category); likewise an open-world and a robust attending policy on the open "
                                    "world and the attending suite; write the report.")
    common(r, "results/generalise", "quick (≈ 1.5 h on 2 cores: two navigation and two attending runs per seed) or smoke (seconds, numbers meaningless)",
           (1, "seeds per policy (default: 1)"))
    r.add_argument("--nav-thesis", default=None, help="a finished nav-quick run to use as seed 0 instead of training one")
    r.add_argument("--nav-robust", default=None,
                   help="a finished nav-planner (or nav-robust) run to use as seed 0 instead of training one")
    r.add_argument("--attend-thesis", default=None,
                   help="a finished attend-sectors run (open world) to use as seed 0 instead of training one")
    r.add_argument("--attend-robust", default=None,
                   help="a finished attend-robust run to use as seed 0 instead of training one")
    r.add_argument("--attend-shield", type=float, default=None,
                   help="s: evaluate the robust attending policy behind the velocity shield of this horizon, "
                        "whatever it trained with (default: as it trained; docs/attending.md)")
    r.add_argument("--tasks", type=names_arg, default="nav,attend",
                   help="skills to train and evaluate: nav, attend or both (the rows of a skill left out are kept "
                        "from the --out folder's earlier summary.json)")

    r = rsub.add_parser("robustness", help="navigation and attending trained ideal vs under the realism models, at "
                                           "rising latency, laser noise and slip",
                        description="Train (where missing) the proposed navigation row under ideal, gazebo and "
                                    "randomised realism (in the reproduce nav folder --nav) and the WSAS left attending "
                                    "policy ideal and randomised (in the reproduce attend folder --attend), validate "
                                    "each at every level of latency, laser noise and slip and under the gazebo "
                                    "profile, and write the report.")
    common(r, "results/robustness", "the reproduce nav preset: quick, smoke (seconds) or full",
           (1, "seeds per policy (default: 1)"))
    r.add_argument("--nav", type=path_arg, default="results/nav",
                   help="the reproduce nav folder whose runs it uses and trains into (default: results/nav)")
    r.add_argument("--attend", type=path_arg, default="results/attend",
                   help="the reproduce attend folder whose runs it uses and trains into (default: results/attend)")
    r.add_argument("--no-attend", action="store_true", help="navigation only (no attending policies)")

    r = rsub.add_parser("all", help="every reproduction in dependency order, one report (Markdown and HTML)",
                        description="nav → attend → robustness → generalise → follow → dynamic (every registered reproduction), "
                                    "each into OUT/<name>, reusing finished runs; then OUT/report.md and report.html "
                                    "with every table beside the thesis' numbers, the claims, wall time, machine and "
                                    "revision.")
    common(r, "results/all", "quick, smoke (seconds, numbers meaningless) or full",
           jobs="runs trained at once by the local executor (default: 2)", docs="also copy the report to this folder")
    r.add_argument("--only", type=names_arg, default=None, help="comma-separated subset (and what they need), e.g. follow,dynamic")
    for r in rsub.choices.values():  # where every reproduction's runs train
        r.add_argument("--executor", default="local", choices=("local", "ray"),
                       help="local: a process pool of --jobs workers; ray: one Ray task per run (pip install "
                            "'alongside[ray]')")
        r.add_argument("--ray-address", default=None,
                       help="a running Ray cluster (e.g. ray://head:10001 or auto); default: a local Ray instance")
        r.add_argument("--retries", type=retries_arg, default=1, help="times a failed run is retried before it is "
                                                                 "reported (default: 1)")

