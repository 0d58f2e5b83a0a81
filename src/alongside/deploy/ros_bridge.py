"""The simulator as a ROS 1 robot (``alongside ros sim``), and the check of a recorded run.

One world of a following map runs on simulated time and talks ROS like a Fetch base with a
person tracker:

=============== ============================= ===============================================
``/clock``      rosgraph_msgs/Clock out       every physics tick (sets ``/use_sim_time``)
``scan``        sensor_msgs/LaserScan out     ``scan_rate`` Hz, 662 beams over 220°, frame ``laser``
``odom``        nav_msgs/Odometry out         ``odom_rate`` Hz, pose and (v, ω) in ``odom``
``target_pose`` geometry_msgs/PoseStamped out the person's pose in ``odom``, ``scan_rate`` Hz
``/tf``         tf2_msgs/TFMessage out        odom → base_link (``/tf_static``: base_link → laser)
``cmd_vel``     geometry_msgs/Twist in        held until ``cmd_timeout`` s old, then zero
=============== ============================= ===============================================

It sets ``/use_sim_time``, which a node reads when it starts: start the bridge first, or set
the parameter yourself. With ``lockstep`` every topic goes out at every tick, latched, and the
next tick waits for the node's reply (``--trigger sync``), so a ROS run does what the
simulator's own loop does. The robot's pose in ``odom`` is the simulator's ground truth (no
odometry drift). :func:`bag_metrics` reads a rosbag of such a run (or of a real one with the
same topics) and measures it like the simulator's following metrics.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from alongside.deploy.measure import Recording, run_metrics
from alongside.deploy.relay import quaternion, yaw_of
from alongside.deploy.sim_robot import BridgeParams, CommandInbox, SimRobot, drive, fill_odom, fill_scan, fill_target
from alongside.integration.following import FollowParams

__all__ = ["BridgeParams", "SimRobot", "run_bridge", "bag_metrics", "quaternion"]


def run_bridge(map_name: str = "follow", seed: int = 0, speed: float = 1.0, duration: float | None = None,
               params: BridgeParams | None = None, lockstep: bool = False, subscribers: int = 1,
               ros_args: list[str] | tuple[str, ...] = (), robot: str = "fetch") -> int:
    """Run the simulated robot until ROS shuts down or ``duration`` simulated seconds passed;
    prints its ground-truth summary as one JSON line.

    ``lockstep``: every physics tick publishes scan, odometry and target pose with one stamp
    (latched) and waits for the node's cmd_vel in reply (``alongside ros follow --trigger
    sync``) before the next tick, as fast as the two processes go: the ROS run then does what
    the simulator's own step loop does, independent of CPU load. Otherwise the topics go out at
    their rates, simulated time runs at ``speed`` × wall time and the node runs on its own timer.
    ``subscribers``: before the first tick, wait until each sensor topic and /clock has this
    many subscribers connected (the node, and e.g. a rosbag recorder, so that it
    misses nothing). ``ros_args``: remappings (``scan:=/base_scan``). ``robot``: the base's
    profile (name or file; give the policy set's), where ``params`` is not given."""
    import json
    import time

    try:
        import rospy
        from geometry_msgs.msg import PoseStamped, TransformStamped, Twist
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import LaserScan
        from tf2_msgs.msg import TFMessage
    except ImportError as exc:
        raise ValueError(f"ROS 1 is not importable ({exc}). Fix: run scripts/install-ros.sh.") from None
    p = params or BridgeParams(map=map_name, seed=seed, speed=speed, duration=duration, robot=robot)
    # a bad map or robot profile fails here, before ROS is involved
    robot = SimRobot(p.map, p.seed, truth=p.duration is not None, robot=p.robot)
    from alongside.deploy.ros_node import require_master

    require_master()
    rospy.init_node("alongside_sim", argv=["alongside_sim", *ros_args], disable_signals=False)
    rospy.set_param("/use_sim_time", True)  # for the nodes started after this one
    q = 200  # messages kept per connection: a recorder slower than the node (a busy CPU) still gets them all
    pub_clock = rospy.Publisher("/clock", Clock, queue_size=q)
    pub_scan = rospy.Publisher("scan", LaserScan, queue_size=q, latch=lockstep)
    pub_odom = rospy.Publisher("odom", Odometry, queue_size=q, latch=lockstep)
    pub_target = rospy.Publisher("target_pose", PoseStamped, queue_size=q, latch=lockstep)
    pub_tf = rospy.Publisher("/tf", TFMessage, queue_size=q)
    pub_static = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
    inbox = CommandInbox()

    def on_cmd(msg) -> None:
        if not inbox.put(msg.linear.x, msg.angular.z, robot.t):
            rospy.logerr_throttle(5.0, f"alongside_sim: cmd_vel ({msg.linear.x}, {msg.angular.z}) is not finite: "
                                       "ignored")

    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=1)

    def transform(parent: str, child: str, stamp, x: float, y: float, yaw: float) -> TransformStamped:
        tf = TransformStamped()
        tf.header.stamp, tf.header.frame_id, tf.child_frame_id = stamp, parent, child
        tf.transform.translation.x, tf.transform.translation.y = x, y
        (tf.transform.rotation.x, tf.transform.rotation.y, tf.transform.rotation.z,
         tf.transform.rotation.w) = quaternion(yaw)
        return tf

    def publish(t: float, odom: bool, scan: bool, period: float) -> None:
        stamp = rospy.Time.from_sec(t)
        pub_clock.publish(Clock(stamp))
        if odom:
            pub_odom.publish(fill_odom(Odometry(), robot, p, stamp))
            pose = robot.task.state.robot.pose[0]
            pub_tf.publish(TFMessage([transform(p.odom_frame, p.base_frame, stamp, *map(float, pose))]))
        if scan:  # the scan last: in lockstep the node has the set when it arrives
            pub_target.publish(fill_target(PoseStamped(), robot, p, stamp))
            pub_scan.publish(fill_scan(LaserScan(), robot, p, stamp, period, lambda r: r.tolist()))

    pub_static.publish(TFMessage([transform(p.base_frame, p.laser_frame, rospy.Time(0), 0.0, 0.0, 0.0)]))
    pubs = (pub_clock, pub_scan, pub_odom, pub_target)
    while not rospy.is_shutdown() and min(q.get_num_connections() for q in pubs) < subscribers:
        time.sleep(0.05)
    rospy.loginfo(f"alongside_sim: map {p.map}, seed {p.seed}, robot {robot.profile.name}, "
                  + ("lockstep" if lockstep else f"real time × {p.speed}"))
    summary = drive(robot, p, lockstep, inbox, publish, lambda: not rospy.is_shutdown(),
                    lambda text: rospy.logerr(f"alongside_sim: {text}"), "alongside ros follow --trigger sync")
    print(json.dumps(summary), flush=True)
    return 0


def bag_metrics(path: str | Path, odom: str = "/odom", target: str = "/target_pose", cmd: str = "/cmd_vel",
                fp: FollowParams = FollowParams()) -> dict[str, Any]:
    """A rosbag of a following run measured like the simulator (:func:`~alongside.deploy.measure.run_metrics`:
    ``alongside follow``'s metrics from the first non-zero command, the time to reach an
    attending spot and the time there, the closest approach, and the commands' rate, range
    and finiteness). Times are the bag's (simulated under ``/use_sim_time``)."""
    try:
        import rosbag
    except ImportError as exc:
        raise ValueError(f"{path}: reading a bag needs rosbag ({exc}). Fix: run scripts/install-ros.sh.") from None
    if not Path(path).is_file():
        raise ValueError(f"bag {path}: no such file. Fix: record one with `rosbag record -O {path} ...`.")
    rec = Recording()
    with rosbag.Bag(str(path)) as bag:
        rec.messages = {t: bag.get_message_count(t) for t in bag.get_type_and_topic_info().topics}
        for topic, msg, t in bag.read_messages(topics=[odom, target, cmd]):
            if topic == cmd:
                rec.cmd.append((t.to_sec(), msg.linear.x, msg.angular.z))
            else:
                q = msg.pose.pose if topic == odom else msg.pose
                rows = rec.odom if topic == odom else rec.target
                rows.append((msg.header.stamp.to_sec(), q.position.x, q.position.y, yaw_of(q.orientation)))
    if not rec.messages:
        raise ValueError(f"bag {path}: no messages at all. Fix: check the recorder's output: `rosbag record` "
                         "writes none when its disk has less than 1 GB free (\"Disabling recording\"; free space, "
                         "or run rosbag's record executable with --min-space).")
    return run_metrics(rec, f"bag {path}", fp)[0]
