"""The ``alongside`` command: argument parsing and dispatch, nothing else."""

from __future__ import annotations

import argparse
import os
import sys

from alongside.limits import os_error_line
from alongside.options import (count_arg, jobs_arg, names_arg, path_arg, positive_arg, ros_arg, seed_arg, seeds_arg,
                               steps_arg, threads_arg)
from alongside.reproduce.commands import add_parser as add_reproduce_parser

__all__ = ["main"]


def dumps_json(tree, indent=2) -> str:
    from alongside.training.checkpoint import dumps_json as dump

    return dump(tree, indent)


def _bench(args: argparse.Namespace) -> int:
    if args.what == "sim":
        from alongside.bench.sim import run
    elif args.what == "env":
        from alongside.bench.env import run
    elif args.what == "train":
        from alongside.bench.train import run as run_train

        tasks = tuple(t.strip() for t in args.tasks.split(",") if t.strip())
        result = run_train(quick=args.quick, seeds=args.seeds, tasks=tasks, jobs=args.jobs,
                           attend_shield=args.attend_shield, sb3_ours_hp=args.sb3_ours_hp,
                           attend_budget=args.attend_budget)
        print(dumps_json(result, indent=None if args.json else 2))
        return 0
    else:
        from alongside.bench.learn import run
    # The learner is fastest with one torch thread here (docs/agents.md); sim and env rows add
    # a multi-threaded row of their own.
    threads = args.threads if args.threads is not None or args.what != "learn" else 1
    result = run(quick=args.quick, threads=threads)
    if args.json:
        print(dumps_json(result, indent=None))
    else:
        print(dumps_json(result))
    return 0


def _demo(args: argparse.Namespace) -> int:
    from alongside.reproduce.demo import run_demo

    run_demo(out=args.out, seed=args.seed, train_steps=args.train_steps, policies=args.policies)
    return 0


def _train(args: argparse.Namespace) -> int:
    from alongside.tasks.attend import ATTEND_PRESETS
    from alongside.tasks.follow_config import FOLLOW_PRESETS
    from alongside.tasks.nav import PRESETS
    from alongside.training.config import config_from_args
    from alongside.tasks.attend import train_attend
    from alongside.tasks.nav import train_nav

    if args.task == "follow":
        from alongside.tasks.follow import train_follow

        presets, run = FOLLOW_PRESETS, train_follow
    else:
        presets, run = (PRESETS, train_nav) if args.task == "nav" else (ATTEND_PRESETS, train_attend)
    if args.preset not in presets:
        raise ValueError(f"--preset {args.preset!r} is unknown. Fix: use one of {sorted(presets)}.")
    cfg = config_from_args(args, presets[args.preset])
    if args.task == "attend" and args.preset == "attend-finetune" and cfg.init is None:
        raise ValueError("--preset attend-finetune trains on from an open-world policy: --init is missing. Fix: train "
                         "one first (`alongside train attend --preset attend-sectors --out runs/open`), then give "
                         "--init runs/open (docs/attending.md).")
    summary = run(cfg, args.out, progress=not args.no_progress)
    print(dumps_json(summary))
    return 0


def _eval(args: argparse.Namespace) -> int:
    from alongside.tasks.runs import eval_run

    result = eval_run(args.run, args.map, args.episodes, args.seed, realism=args.realism, robot=args.robot)
    print(dumps_json(result))
    return 0


def _render(args: argparse.Namespace) -> int:
    from alongside.tasks.runs import render_run

    print(render_run(args.run, args.map, args.seed, args.out))
    return 0


def _mirror(args: argparse.Namespace) -> int:
    from alongside.tasks.mirror import mirror_run

    meta = mirror_run(args.run, args.out, args.variant)
    print(f"wrote {args.out}/policy.pt: the {meta['source_side']} policy of {args.run} mirrored "
          f"({'+'.join(meta['variants'])}) into a {meta['side']} one")
    return 0


def _follow(args: argparse.Namespace) -> int:
    from alongside.tasks.follow_eval import follow_run
    from alongside.tasks.policy_sets import FOLLOW_OPTIONS

    result = follow_run(args.map, args.policies, args.out, args.episodes, args.seed, gif=not args.no_gif,
                        max_steps=args.max_steps, target_obs=args.target_obs, robot=args.robot, realism=args.realism,
                        pedestrians=args.pedestrians, **{k: getattr(args, k) for k in FOLLOW_OPTIONS})
    fm = result["field"]
    tts = result["time_to_spot_s"]
    print(f"{result['map']}: {result['episodes']} episodes ({args.policies}, target {result['target_obs']}), collision "
          f"{result['collision']:.0%}, reached and held {result['reached_and_held']:.0%}, time to a spot "
          f"{'-' if tts is None else round(tts, 1)} s; Follow-Bench SR {fm['sr']:.0%}, TVR {fm['tvr']:.0%}, TinT "
          f"{fm['tint']:.0%} (beside him {fm['tint_side']:.0%}), TinP {fm['tinp']:.0%} (at his side spot "
          f"{fm['tinp_spot']:.0%}), jerk {fm['jerk']:.2f} m/s³; "
          f"wrote {args.out}/metrics.json" + (f" and {result['gif']}" if "gif" in result else ""))
    return 0


def _report(args: argparse.Namespace) -> int:
    from alongside.plots.report import main as report

    return report(args.reports)


def _export(args: argparse.Namespace) -> int:
    from alongside.deploy.export import export_onnx

    md = export_onnx(args.run, args.onnx)
    print(f"wrote {args.onnx}: the {md['kind']} graph of {md['source']} (opset {md['opset']}; inputs "
          f"{', '.join(md['inputs'])}; layout and units in its metadata)")
    return 0


def _ros(args: argparse.Namespace) -> int:
    if args.what == "follow":
        from alongside.deploy.ros_node import run_node

        return run_node(policy=args.policy, onnx=args.onnx, rate=args.rate, scan_timeout=args.scan_timeout,
                        trigger=args.trigger, step=args.step, shield=not args.no_shield, ros_args=args.ros_args)
    from alongside.deploy.ros_bridge import run_bridge

    return run_bridge(map_name=args.map, seed=args.seed, speed=args.speed, duration=args.duration,
                      lockstep=args.lockstep, subscribers=args.subscribers, ros_args=args.ros_args, robot=args.robot)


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

    p = sub.add_parser("demo", help="short end-to-end demo: the robot follows a person",
                       description="Run the shipped follower (navigation, left and right attending, and the meta-agent "
                                   "choosing among them) on the follow room and the corridor with a walking person, "
                                   "writing GIFs and metrics, and on a field doorway; then train a navigation policy "
                                   "from scratch for about a minute and run it beside random actions.")
    p.add_argument("--out", type=path_arg, default="runs/demo", help="output folder (default: runs/demo)")
    p.add_argument("--seed", type=seed_arg, default=0, help="seed of the starts and of the training run (default: 0)")
    p.add_argument("--policies", default="shipped", help="policy set folder, or 'shipped' (default)")
    p.add_argument("--train-steps", type=steps_arg, default=30_000,
                   help="most env steps of the demo's navigation training; it stops sooner at its bar (default: 30,000; "
                        "0: no training)")
    p.set_defaults(func=_demo)

    p = sub.add_parser("bench", help="throughput benchmarks, printed as JSON",
                       description="Measure throughput and print one JSON object on stdout.")
    p.add_argument("what", choices=["sim", "env", "learn", "train"],
                   help="sim: laser and physics; env: env steps; learn: SAC updates; train: wall time until a policy "
                        "passes its bar, ours vs Stable-Baselines3")
    p.add_argument("--json", action="store_true", help="compact one-line JSON (default: indented)")
    p.add_argument("--quick", action="store_true", help="short measurement (sim, env: < 30 s; learn: < 60 s)")
    p.add_argument("--threads", type=threads_arg, default=None, help="sim/env: threads of the multi-threaded rows (default: all cores); learn: torch threads (default: 1)")
    p.add_argument("--seeds", type=seeds_arg, default=3, help="train: seeds per task and implementation (default: 3)")
    p.add_argument("--tasks", type=names_arg, default="nav,attend", help="train: nav, attend or both (default: nav,attend)")
    p.add_argument("--jobs", type=jobs_arg, default=2, help="train: cases at once, one thread each; ours and SB3 of a "
                                                          "seed side by side (default: 2)")
    p.add_argument("--attend-shield", type=float, default=None,
                   help="train: the attending cases (ours and SB3's) train behind the safety shield of this horizon "
                        "in s (default: none, as the thesis)")
    p.add_argument("--attend-budget", type=float, default=None,
                   help="train: training seconds per attending case before it counts as missed (default: 2400; "
                        "a missed SB3 case counts as this budget, so the ratio is then a lower bound)")
    p.add_argument("--sb3-ours-hp", action="store_true",
                   help="train: also run SB3 with ours' net width and learning rate (rows sb3-ours-hp, "
                        "ratio_vs_sb3_ours_hp): what of the ratio is the settings")
    p.set_defaults(func=_bench)

    from alongside.tasks.attend import ATTEND_PRESETS, AttendTrainConfig
    from alongside.tasks.follow_config import FOLLOW_PRESETS
    from alongside.tasks.nav import PRESETS, NavTrainConfig
    from alongside.training.config import add_config_arguments, add_field_options

    p = sub.add_parser("train", help="train an agent (see `train nav --help`)",
                       description="Train an agent; a run folder resumes where it stopped when run again.")
    tsub = p.add_subparsers(dest="task", required=True)
    t = tsub.add_parser("nav", help="navigation (thesis ch. 3): SAC with stc/odometry/fixed steps and VIS",
                        description="Train SAC on the navigation task. Every option overrides a field of the preset.")
    t.add_argument("--out", type=path_arg, required=True, help="run folder (resumed if it holds a checkpoint)")
    t.add_argument("--preset", default="nav-quick", help="starting config: nav-quick (2,000 episodes, VIS over 1,500; ≈ 15 min on 2 cores) , nav-thesis (10,000 episodes) nav-robust (procedural rooms, docs/navigation.md) or nav-planner (nav-robust with a planner's waypoint)")
    t.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_config_arguments(t, NavTrainConfig, preset=PRESETS["nav-quick"], preset_name="nav-quick")
    t.set_defaults(func=_train)
    t = tsub.add_parser("attend", help="attending (thesis ch. 4): laser-CNN SAC to the left/right spot with WSAS",
                        description="Train SAC with the 1D laser CNN on the attending task. Every option overrides "
                                    "a field of the preset.")
    t.add_argument("--out", type=path_arg, required=True, help="run folder (resumed if it holds a checkpoint)")
    t.add_argument("--preset", default="attend-quick", help="starting config: attend-quick (900 × 300 steps), attend-sectors (the same with the sector encoder), "
                                                             "attend-fast (attend-quick with a bonus at the spot, lr 1e-3 and 3-step returns: the "
                                                             "quickest to a working policy), attend-robust "
                                                             "(procedural rooms, docs/attending.md), attend-finetune (attend-sectors' policy, "
                                                             "given by --init, trained on in procedural rooms) or "
                                                             "attend-thesis (5,000 × 1,000 steps)")
    t.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_config_arguments(t, AttendTrainConfig, preset=ATTEND_PRESETS["attend-quick"], preset_name="attend-quick")
    t.set_defaults(func=_train)

    from alongside.tasks.follow_config import FollowTrainConfig

    t = tsub.add_parser("follow", help="person following (thesis ch. 5): Double-DQN meta-agent over frozen "
                                       "sub-policies, or a SAC baseline",
                        description="Train the person-following agent: the Double-DQN meta-agent that picks the "
                                    "left attending, navigation or right attending policy each step (--method "
                                    "proposed|full|half), or a SAC baseline of Table 5.2. --nav/--left/--right "
                                    "name the sub-policies' run folders (default: the shipped ones). Every option "
                                    "overrides a field of the preset.")
    t.add_argument("--out", type=path_arg, required=True, help="run folder (resumed if it holds a checkpoint)")
    t.add_argument("--preset", default="follow-quick", help="starting config: follow-quick (1,000 × 600 steps) or "
                                                             "follow-thesis (1,000 × 1,500 steps)")
    t.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_config_arguments(t, FollowTrainConfig, preset=FOLLOW_PRESETS["follow-quick"], preset_name="follow-quick")
    t.set_defaults(func=_train)

    p = sub.add_parser("follow", help="run a follower (policy set) on a map: GIF and metrics",
                       description="Run a person-following policy set (the shipped one, or a folder with nav/, "
                                   "left/, right/ and meta/) on any map with a target person; writes metrics.json, "
                                   "trajectories.json and a GIF of the first episode.")
    p.add_argument("--map", default="follow", help="map name or YAML path with a person, suite:generated (a room "
                                                   "of the following suite per episode: open, clutter, doorways, "
                                                   "walking; metrics per category too) or suite:field[/family] (the "
                                                   "field's scenes, docs/maps.md) (default: follow)")
    p.add_argument("--policies", default="shipped", help="policy set folder, 'shipped' (default), a shipped set's name "
                                                          "(follow, crowd), or a rule-based follower: dwa, sfm, switch "
                                                          "(the distance switch), random")
    add_field_options(p, FollowTrainConfig, robot="default: the set's own; dwa and sfm drive any",
                      realism="default: the set's own", pedestrians="default: the set's own",
                      predict_horizon="default: the set's own (its manifest's, else its config's)",
                      hidden_nav="default: the set's own (its manifest's, else off)",
                      shield="default: the set's own (its manifest's, else its config's)",
                      shield_clear="default: the set's own (its manifest's, else off)",
                      shield_person="default: the set's own (its manifest's, else the shield's)",
                      shield_spread="default: the set's own (its manifest's, else none)",
                      side_widen="default: the set's own (its manifest's, else off)")
    p.add_argument("--target-obs", choices=("oracle", "visible"), default=None,
                   help="what the follower knows of the person: oracle (always, the thesis' setting) or visible "
                        "(only while he is in the laser's line of sight, else where it last saw him) (default: the "
                        "set's own; oracle for the shipped set and the rule-based followers)")
    p.add_argument("--out", type=path_arg, default="runs/follow", help="output folder (default: runs/follow)")
    p.add_argument("--episodes", type=count_arg, default=20, help="episodes from the map's starts (default: 20)")
    p.add_argument("--max-steps", type=count_arg, default=None, help="steps per episode (default: the policy's "
                                                                     "training length; on a field scene its budget, "
                                                                     "which this caps)")
    p.add_argument("--seed", type=seed_arg, default=0, help="seed of the starts (default: 0)")
    p.add_argument("--no-gif", action="store_true", help="no GIF")
    p.set_defaults(func=_follow)

    p = sub.add_parser("eval", help="evaluate a run's final policy on a map",
                       description="Deterministic episodes of a run's policy; writes eval-<map>/metrics.json and trajectories.png.")
    p.add_argument("run", help="run folder (holds policy.pt)")
    p.add_argument("--map", default=None, help="map name or YAML path (default: the run's eval map)")
    p.add_argument("--episodes", type=count_arg, default=100, help="episodes, goals cycling over the map's candidates (default: 100)")
    p.add_argument("--seed", type=seed_arg, default=0, help="evaluation seed (default: 0)")
    add_field_options(p, FollowTrainConfig, realism="default: the run's own, ideal for most",
                      robot="default: the run's own; another is refused")
    p.set_defaults(func=_eval)

    p = sub.add_parser("render", help="GIF of a run's policy driving to each goal",
                       description="Write a GIF of one deterministic episode to each goal of the map.")
    p.add_argument("run", help="run folder (holds policy.pt)")
    p.add_argument("--gif", action="store_true", help="write a GIF (the only format for now)")
    p.add_argument("--map", default=None, help="map name or YAML path (default: the run's eval map)")
    p.add_argument("--seed", type=seed_arg, default=0, help="seed (default: 0)")
    p.add_argument("--out", type=path_arg, default=None, help="GIF path (default: RUN/render-<map>.gif)")
    p.set_defaults(func=_render)

    p = sub.add_parser("mirror", help="make a right attending policy from a left one (and back)",
                       description="Mirror an attending run's policy into the other side's by inverting its input "
                                   "(beams reversed; person y, α and the previous ω negated) and output (ω negated), "
                                   "thesis ch. 6.1. Writes a run folder that eval and render load.")
    p.add_argument("run", help="attending run folder (holds policy.pt)")
    p.add_argument("--out", type=path_arg, required=True, help="folder of the mirrored run")
    p.add_argument("--variant", default="full", choices=["full", "pose"],
                   help="full: the thesis' method (default); pose: invert only the person's pose (y, α) and the "
                        "output ω, the variant the thesis shows to be insufficient")
    p.set_defaults(func=_mirror)

    add_reproduce_parser(sub)

    p = sub.add_parser("export", help="export a trained policy or a whole follower to ONNX",
                       description="Write the ONNX graph of a run (navigation, attending, mirrored, meta-agent) or of "
                                   "a policy set (the whole follower: meta-agent, state conversions, sub-policies, "
                                   "smoothing). The file carries its observation layout and units as metadata "
                                   "(docs/deploy.md).")
    p.add_argument("run", help="run folder (holds policy.pt), policy set folder (nav/, left/, right/, meta/) or 'shipped'")
    p.add_argument("--onnx", type=path_arg, required=True, help="output file, ending in .onnx")
    p.set_defaults(func=_export)

    from alongside.deploy.ros2_cli import add_follower_options, add_robot_options

    p = sub.add_parser("ros", help="ROS 1: the follower node, and the simulator as a ROS robot",
                       description="Run the follower as a ROS 1 node, or the simulator as a ROS robot to test it "
                                   "(docs/deploy.md). Needs rospy (scripts/install-ros.sh) and a roscore.")
    rsub = p.add_subparsers(dest="what", required=True)
    r = rsub.add_parser("follow", help="the follower node: LaserScan, Odometry, target PoseStamped in, Twist out",
                        description="Subscribe to scan (sensor_msgs/LaserScan), odom (nav_msgs/Odometry) and "
                                    "target_pose (geometry_msgs/PoseStamped); publish cmd_vel (geometry_msgs/Twist) "
                                    "at --rate. Stale or invalid inputs stop the robot with a zero Twist.")
    add_follower_options(r, "ros sim")
    r.add_argument("--scan-timeout", type=positive_arg, default=0.5, help="s without a scan before the robot stops (default: 0.5)")
    r.add_argument("ros_args", nargs="*", type=ros_arg, metavar="NAME:=VALUE",
                   help="ROS remappings and private parameters, e.g. scan:=/base_scan _laser_x:=0.235")
    r.set_defaults(func=_ros)
    r = rsub.add_parser("sim", help="the simulator as a ROS robot (scan, odom, target_pose, tf, clock; cmd_vel in)",
                        description="Run one world of a following map as a ROS robot on simulated time (/clock): "
                                    "publishes scan, odom, target_pose and tf, drives the robot by cmd_vel.")
    add_robot_options(r, "ros follow")
    r.add_argument("ros_args", nargs="*", type=ros_arg, metavar="NAME:=VALUE", help="ROS remappings, e.g. scan:=/base_scan")
    r.set_defaults(func=_ros)

    from alongside.deploy.ros2_cli import add_parser as add_ros2_parser
    add_ros2_parser(sub)
    p = sub.add_parser("report", help="re-decide the claims of saved reports from their JSON",
                       description="Re-decide every claim of saved reports (docs/results/*.json) by its test over "
                                   "seeds, and rewrite their .json and .md; the figures stay as they are.")
    p.add_argument("reports", nargs="+", type=path_arg, help="report JSON files, e.g. docs/results/*.json")
    p.set_defaults(func=_report)

    p = sub.add_parser("maps", help="list the shipped maps or check a map file",
                       description="List the shipped maps, or validate a map (name or YAML path) with --check.")
    p.add_argument("--check", type=path_arg, metavar="MAP", help="map name or YAML path to validate")
    p.set_defaults(func=_maps)
    return parser


INTERRUPTED = ("alongside: SIGINT (Ctrl-C): interrupted, no run was training, nothing half-written is kept. Fix: run "
               "the same command again to start over.")


def _interrupted(signum, frame) -> None:
    """Ctrl-C outside a training loop (a loop takes it itself: checkpoint, then stop): results are
    written atomically, so nothing is lost by ending at once. A KeyboardInterrupt raised here
    could land inside an import of torch or numba and leave the process unable to exit (or
    re-raised at exit, killed by the signal instead of exiting 130)."""
    os.write(2, (INTERRUPTED + "\n").encode())
    os._exit(130)


def main(argv: list[str] | None = None) -> int:
    import signal
    import threading

    from alongside.training.process import Stopped, TrainingInterrupted, stop_on_signals

    old = stop_on_signals()  # SIGTERM, SIGHUP: one line, even while the imports below run
    if threading.current_thread() is threading.main_thread():
        old.setdefault(signal.SIGINT, signal.signal(signal.SIGINT, _interrupted))
    command = None
    try:
        args = build_parser().parse_args(argv)
        command = args.command
        return args.func(args)
    except TrainingInterrupted as exc:  # the checkpoint is written: say so, exit as the signal asks
        print(f"alongside: {exc}", file=sys.stderr)
        return 128 + int(exc.signum)
    except Stopped as exc:
        print(f"alongside: {exc}", file=sys.stderr)
        return 128 + int(exc.signum)
    except KeyboardInterrupt:
        print(INTERRUPTED, file=sys.stderr)
        return 130
    except (ValueError, FileNotFoundError) as exc:  # user errors: one clear line, no traceback
        print(f"alongside: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:  # the file system said no: name the path and what to do
        print(f"alongside: error: {os_error_line(exc, command)}", file=sys.stderr)
        return 2
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def _one_line(exc: BaseException) -> str:
    """An error's message as one line of at most 600 characters."""
    from alongside.limits import one_line

    return one_line(str(exc), 600)


if __name__ == "__main__":
    sys.exit(main())
