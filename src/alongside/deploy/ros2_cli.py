"""``alongside ros2``: the follower as a ROS 2 node, the simulator as a ROS 2 robot, and the check
of an MCAP bag. ROS 2's own arguments follow ``--ros-args`` as with any ROS 2 program:
remappings (``-r scan:=/base_scan``, ``-r __ns:=/robot1``), parameters (``-p rate:=15.0``,
``--params-file follower.yaml``), ``--log-level``."""

from __future__ import annotations

import argparse

from alongside.options import count_arg, path_arg, positive_arg, seed_arg

__all__ = ["add_parser", "add_follower_options", "add_robot_options"]

ROS_ARGS_HELP = ("ROS 2 arguments, to the end of the line: remappings -r scan:=/base_scan, a namespace -r __ns:=/robot1, "
                 "parameters -p NAME:=VALUE or --params-file FILE")


def _follow(args: argparse.Namespace) -> int:
    from alongside.deploy.ros2_node import run_node

    return run_node(policy=args.policy, onnx=args.onnx, rate=args.rate, trigger=args.trigger, step=args.step,
                    shield=not args.no_shield, record=args.record, ros_args=args.ros_args)


def _sim(args: argparse.Namespace) -> int:
    from alongside.deploy.ros2_bridge import run_bridge
    from alongside.deploy.sim_robot import BridgeParams

    params = BridgeParams(map=args.map, seed=args.seed, speed=args.speed, duration=args.duration, robot=args.robot)
    return run_bridge(params=params, lockstep=args.lockstep, subscribers=args.subscribers, record=args.record,
                      ros_args=args.ros_args)


def _bag(args: argparse.Namespace) -> int:
    from alongside.deploy.ros2_bag import write_metrics

    m = write_metrics(args.bag, args.out, odom=args.odom, target=args.target, cmd=args.cmd, scan=args.scan,
                      choice=args.choice)
    spot = "not reached" if m["time_to_spot_s"] is None else f"{m['side']} spot after {m['time_to_spot_s']:.2f} s"
    print(f"{args.bag}: {m['duration_s']:.1f} s from the first command, {spot}, {m['time_at_spot']:.0%} of the time "
          f"at a spot, closest {m['min_d_person_m']:.2f} m, commands at {m['cmd_rate_hz']:.1f} Hz; "
          f"wrote {args.out}/metrics.json and {args.out}/trajectories.json")
    return 0


def add_follower_options(r: argparse.ArgumentParser, sim: str) -> None:
    """The options of a follower node (ROS 1 or ROS 2): ``sim`` names the matching simulator command."""
    r.add_argument("--policy", default="shipped", help="policy set folder, or 'shipped' (default)")
    r.add_argument("--onnx", type=path_arg, default=None, help="run this exported follower (alongside export) instead "
                                                               "of the torch policy set")
    r.add_argument("--rate", type=positive_arg, default=20.0, help="control rate in Hz: Twists sent, a held command "
                                                                   "looked at (default: 20)")
    r.add_argument("--trigger", choices=["timer", "sync"], default="timer",
                   help="timer: a Twist every 1/rate s (a robot; default); sync: one Twist per stamped set of inputs "
                        f"(with `{sim} --lockstep`)")
    r.add_argument("--step", choices=["stc", "fixed"], default="stc",
                   help="how long a decision lasts: stc (default: at least 0.1 s, until the base's velocity is within "
                        "0.3 of the command, as in training) or fixed (a decision every control tick)")
    r.add_argument("--no-shield", action="store_true",
                   help="do not run the safety shield of a set that trained behind one (default: run it)")


def add_robot_options(r: argparse.ArgumentParser, follow: str) -> None:
    """The options of the simulated robot (ROS 1 or ROS 2): ``follow`` names the follower command.
    ``--robot`` is the config field's option, as ``train`` defines it (``args.robot``: fetch where
    left out)."""
    from alongside.training.config import LearnerConfig, add_field_options

    r.add_argument("--map", default="follow", help="map name or YAML path with a person (default: follow)")
    add_field_options(r, LearnerConfig, robot=f"default: fetch; give the robot of the set `{follow}` runs")
    r.set_defaults(robot="fetch")
    r.add_argument("--seed", type=seed_arg, default=0, help="seed of the start pose (default: 0)")
    r.add_argument("--speed", type=positive_arg, default=1.0, help="simulated seconds per wall-clock second "
                                                                   "(default: 1)")
    r.add_argument("--duration", type=positive_arg, default=None,
                   help="simulated seconds before it exits (default: run until stopped)")
    r.add_argument("--lockstep", action="store_true", help="tick by tick, each tick waiting for the node's reply "
                                                           f"(`{follow} --trigger sync`): the simulator's own step "
                                                           "loop through ROS, whatever the CPU load")
    r.add_argument("--subscribers", type=count_arg, default=1, help="start once each sensor topic has this many "
                                                                    "subscribers (default: 1)")


def _ros2_tail(r: argparse.ArgumentParser, func, record: str) -> None:
    r.add_argument("--record", metavar="FILE.mcap", type=path_arg, default=None, help=record)
    r.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=[], metavar="ARG",
                   help=ROS_ARGS_HELP)
    r.set_defaults(func=func)


def add_parser(subparsers) -> None:
    """Register ``ros2`` with ``follow``, ``sim`` and ``bag`` on the CLI's subparsers."""
    p = subparsers.add_parser("ros2", help="ROS 2: the follower node, the simulator as a ROS 2 robot, MCAP bags",
                              description="Run the follower as a ROS 2 node, or the simulator as a ROS 2 robot to "
                                          "test it, or measure a recorded MCAP bag (docs/deploy.md). The nodes need "
                                          "ROS 2 Jazzy's wheels: scripts/install-ros2.sh makes .venv/ros2.")
    rsub = p.add_subparsers(dest="what", required=True)
    r = rsub.add_parser("follow", help="the follower node: LaserScan, Odometry, target PoseStamped in, Twist out",
                        description="Subscribe to scan (sensor_msgs/LaserScan), odom (nav_msgs/Odometry) and "
                                    "target_pose (geometry_msgs/PoseStamped); publish cmd_vel (geometry_msgs/Twist), "
                                    "~/choice and ~/markers. Stale, missing or NaN inputs stop the robot with a zero "
                                    "Twist. The options set the parameters' defaults; -p after --ros-args overrides "
                                    "them (`ros2 param describe /alongside_follower rate`).")
    add_follower_options(r, "ros2 sim")
    _ros2_tail(r, _follow, "record every input and output into this MCAP bag (closed on Ctrl-C)")
    r = rsub.add_parser("sim", help="the simulator as a ROS 2 robot (scan, odom, target_pose, /clock; cmd_vel in)",
                        description="Run one world of a following map as a ROS 2 robot on simulated time (/clock): "
                                    "publishes scan, odom and target_pose, drives the robot by cmd_vel.")
    add_robot_options(r, "ros2 follow")
    _ros2_tail(r, _sim, "record what it publishes and the commands it gets into this MCAP bag (simulated time)")
    r = rsub.add_parser("bag", help="measure an MCAP bag as `alongside follow` measures an episode",
                        description="Read a recorded run (odometry, target pose, cmd_vel; scans and choices where "
                                    "recorded) and write metrics.json and trajectories.json as `alongside follow` "
                                    "does. Each topic is found by its type; name it where the bag has two.")
    r.add_argument("bag", help="the .mcap file")
    r.add_argument("--out", type=path_arg, required=True, help="folder for metrics.json and trajectories.json")
    for name, kind in (("odom", "nav_msgs/Odometry"), ("target", "geometry_msgs/PoseStamped"),
                       ("cmd", "geometry_msgs/Twist"), ("scan", "sensor_msgs/LaserScan"), ("choice", "std_msgs/Int8")):
        r.add_argument(f"--{name}", metavar="TOPIC", default=None, help=f"the {kind} topic")
    r.set_defaults(func=_bag)
