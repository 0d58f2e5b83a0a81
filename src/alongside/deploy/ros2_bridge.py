"""The simulator as a ROS 2 robot (``alongside ros2 sim``): one world of a following map on
simulated time, talking ROS 2 like a mobile base with a person tracker.

=============== ============================= ===============================================
``/clock``      rosgraph_msgs/Clock out       every physics tick (nodes with ``use_sim_time``)
``scan``        sensor_msgs/LaserScan out     ``scan_rate`` Hz, 662 beams over 220°, frame ``laser``
``odom``        nav_msgs/Odometry out         ``odom_rate`` Hz, pose and (v, ω) in ``odom``
``target_pose`` geometry_msgs/PoseStamped out the person's pose in ``odom``, ``scan_rate`` Hz
``cmd_vel``     geometry_msgs/Twist in        held until ``cmd_timeout`` s old, then zero
=============== ============================= ===============================================

No ``/tf``: tf2_msgs has no wheel on PyPI. The laser sits at the base centre (frame ``laser``
is ``base_link``), and the odometry message carries the pose that /tf would. Names are
relative: ``--ros-args -r scan:=/base_scan -r __ns:=/robot1``. With ``lockstep`` every topic goes
out at every tick (reliable) and the next tick waits for the follower's reply (``alongside ros2
follow --trigger sync``: cmd_vel transient-local both ways), so a ROS 2 run does what the
simulator's own loop does. ``record``: an MCAP bag of what it sends and the commands it gets,
on simulated time (:mod:`alongside.deploy.ros2_bag`). The loop itself is
:func:`~alongside.deploy.sim_robot.drive`, shared with the ROS 1 bridge.
"""

from __future__ import annotations

import array
import json
import threading
import time
from pathlib import Path

import numpy as np

from alongside.deploy.ros2_node import close, ros_init, time_msg
from alongside.deploy.sim_robot import BridgeParams, CommandInbox, SimRobot, drive, fill_odom, fill_scan, fill_target

__all__ = ["NODE_NAME", "run_bridge"]

NODE_NAME = "alongside_sim"


def run_bridge(map_name: str = "follow", seed: int = 0, speed: float = 1.0, duration: float | None = None,
               params: BridgeParams | None = None, lockstep: bool = False, subscribers: int = 1,
               record: str | Path | None = None, ros_args: list[str] | tuple[str, ...] = ()) -> int:
    """Run the simulated robot until Ctrl-C, SIGTERM or ``duration`` simulated seconds; prints its
    ground-truth summary as one JSON line. ``subscribers``: before the first tick, wait until the
    scan, odometry and target topics each have this many subscribers (and, in lockstep, cmd_vel a
    publisher)."""
    p = params or BridgeParams(map=map_name, seed=seed, speed=speed, duration=duration)
    # a bad map or robot profile fails here, before ROS is involved
    robot = SimRobot(p.map, p.seed, truth=p.duration is not None, robot=p.robot)
    context, stop = ros_init(ros_args)
    try:
        return _run(context, stop, robot, p, lockstep, subscribers, record)
    finally:
        context.try_shutdown()


def _run(context, stop: threading.Event, robot: SimRobot, p: BridgeParams, lockstep: bool, subscribers: int,
         record: str | Path | None) -> int:
    from geometry_msgs.msg import PoseStamped, Twist
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import LaserScan

    from alongside.deploy.ros2_bag import McapRecorder

    node = Node(NODE_NAME, context=context)
    log = node.get_logger()
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub_clock = node.create_publisher(Clock, "/clock", reliable)
    pub_scan = node.create_publisher(LaserScan, "scan", reliable)
    pub_odom = node.create_publisher(Odometry, "odom", reliable)
    pub_target = node.create_publisher(PoseStamped, "target_pose", reliable)
    inbox = CommandInbox()
    recorder = McapRecorder(record) if record else None

    def on_cmd(msg) -> None:
        if recorder is not None:
            recorder.write(sub_cmd.topic_name, msg, round(robot.t * 1e9))
        if not inbox.put(msg.linear.x, msg.angular.z, robot.t):
            log.error(f"cmd_vel ({msg.linear.x}, {msg.angular.z}) is not finite: ignored", throttle_duration_sec=5.0)

    cmd_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if lockstep else DurabilityPolicy.VOLATILE)
    sub_cmd = node.create_subscription(Twist, "cmd_vel", on_cmd, cmd_qos)

    def out(pub, msg) -> None:
        pub.publish(msg)
        if recorder is not None:
            recorder.write(pub.topic_name, msg, round(robot.t * 1e9))

    def publish(t: float, odom: bool, scan: bool, period: float) -> None:
        stamp = time_msg(t)
        pub_clock.publish(Clock(clock=stamp))
        if odom:
            out(pub_odom, fill_odom(Odometry(), robot, p, stamp))
        if scan:  # the scan last: in lockstep the follower has the set when it arrives
            out(pub_target, fill_target(PoseStamped(), robot, p, stamp))
            out(pub_scan, fill_scan(LaserScan(), robot, p, stamp, period,
                                    lambda r: array.array("f", np.asarray(r, np.float32).tobytes())))

    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, name="alongside_sim spin", daemon=True)
    spinner.start()

    def alive() -> bool:
        return context.ok() and not stop.is_set()

    try:
        log.info(f"map {p.map}, seed {p.seed}, robot {robot.profile.name}, "
                 + ("lockstep" if lockstep else f"real time × {p.speed}")
                 + f"; waiting for {subscribers} subscriber(s) on {pub_scan.topic_name}, {pub_odom.topic_name}, "
                 f"{pub_target.topic_name}" + (f" and a publisher on {sub_cmd.topic_name}" if lockstep else ""))
        while alive() and (min(x.get_subscription_count() for x in (pub_scan, pub_odom, pub_target)) < subscribers
                           or (lockstep and sub_cmd.get_publisher_count() < 1)):
            time.sleep(0.05)
        summary = drive(robot, p, lockstep, inbox, publish, alive, log.error,
                        "alongside ros2 follow --trigger sync")
        print(json.dumps(summary), flush=True)
    finally:
        close(node, executor, recorder, spinner)
    return 0
