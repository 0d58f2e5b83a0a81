"""The ``alongside`` command: argument parsing and dispatch, nothing else."""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["main"]


def _bench(args: argparse.Namespace) -> int:
    if args.what == "sim":
        from alongside.experiments.bench_sim import run
    elif args.what == "env":
        from alongside.experiments.bench_env import run
    else:
        from alongside.experiments.bench_learn import run
    result = run(quick=args.quick, threads=args.threads)
    if args.json:
        print(json.dumps(result))
    else:
        print(json.dumps(result, indent=2))
    return 0


def _demo(args: argparse.Namespace) -> int:
    from alongside.experiments.demo import run_demo

    run_demo(out=args.out, seed=args.seed, map_name=args.map)
    return 0


def _maps(args: argparse.Namespace) -> int:
    from alongside.sim.maps import available_maps, load_map

    if args.check:
        spec = load_map(args.check)
        print(f"{spec.source}: ok ({spec.name}, {spec.width} m × {spec.height} m, {len(spec.cylinders)} cylinders, "
              f"{len(spec.boxes)} boxes, {len(spec.humans)} humans)")
    else:
        print("\n".join(available_maps()))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="alongside", description=__doc__.split("\n")[0] + " Train a robot to follow a person.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("demo", help="short end-to-end demo on the built-in simulator",
                       description="Drive the robot on a navigation map and write a GIF and a trajectory plot.")
    p.add_argument("--out", default="runs/demo", help="output folder (default: runs/demo)")
    p.add_argument("--seed", type=int, default=0, help="run seed (default: 0)")
    p.add_argument("--map", default="nav-train", help="map name or YAML path (default: nav-train)")
    p.set_defaults(func=_demo)

    p = sub.add_parser("bench", help="throughput benchmarks, printed as JSON",
                       description="Measure throughput and print one JSON object on stdout.")
    p.add_argument("what", choices=["sim", "env", "learn"], help="sim: laser and physics; env: env steps; learn: SAC updates")
    p.add_argument("--json", action="store_true", help="compact one-line JSON (default: indented)")
    p.add_argument("--quick", action="store_true", help="short measurement (sim, env: < 30 s; learn: < 60 s)")
    p.add_argument("--threads", type=int, default=None, help="threads for the multi-threaded rows (default: all cores)")
    p.set_defaults(func=_bench)

    p = sub.add_parser("maps", help="list the shipped maps or check a map file",
                       description="List the shipped maps, or validate a map (name or YAML path) with --check.")
    p.add_argument("--check", metavar="MAP", help="map name or YAML path to validate")
    p.set_defaults(func=_maps)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as exc:  # user errors: one clear line, no traceback
        print(f"alongside: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
