"""The follower as a ROS 1 node: ``alongside ros follow --policy DIR``.

Topics (relative names: remap them, e.g. ``scan:=/base_scan``):

=============== ============================ ==========================================
``scan``        sensor_msgs/LaserScan in     any beam count and field of view ≥ 220°
``odom``        nav_msgs/Odometry in         the base's pose in ``~fixed_frame``
``target_pose`` geometry_msgs/PoseStamped in the person, in ``~fixed_frame`` or ``~base_frame``
``cmd_vel``     geometry_msgs/Twist out      at ``~rate`` Hz, zero when stopped
``~choice``     std_msgs/Int8 out            0 left attending, 1 navigation, 2 right, −1 stopped
=============== ============================ ==========================================

Private parameters (``_name:=value`` on the command line, or a launch file): ``~rate`` (Hz),
``~scan_timeout``, ``~odom_timeout``, ``~target_timeout`` (s), ``~step``, ``~trigger``, ``~fixed_frame`` ("odom"),
``~base_frame`` ("base_link"), ``~laser_x``, ``~laser_y`` (m), ``~laser_yaw`` (rad): the laser's
pose on the base (:class:`~alongside.deploy.core.LaserMount`); the command-line options set the
defaults of the first two. Input times are
the node's clock when a message arrives (ROS time: simulated time under ``/use_sim_time``), so
clocks of other machines do not matter. The decision itself is :class:`FollowerCore`; this
module only moves messages.
"""

from __future__ import annotations

import math
from pathlib import Path

from alongside.deploy.core import CoreParams, FollowerCore, LaserMount, load_backend
from alongside.deploy.relay import STOPPED, TRIGGERS, FollowerRelay, yaw_of

__all__ = ["NODE_NAME", "TRIGGERS", "run_node", "require_master", "yaw_of"]

NODE_NAME = "alongside_follower"


def require_master() -> None:
    """Refuse, in one line, to start where no ROS master answers (rospy would wait forever)."""
    import os

    import rosgraph

    if not rosgraph.is_master_online():
        uri = os.environ.get("ROS_MASTER_URI", "http://localhost:11311 (ROS_MASTER_URI unset)")
        raise ValueError(f"no ROS master at {uri}. Fix: start `roscore`, or set ROS_MASTER_URI (and ROS_IP or "
                         "ROS_HOSTNAME) to the robot's master.")


def _import_rospy():
    try:
        import rospy
        from geometry_msgs.msg import PoseStamped, Twist
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import LaserScan
        from std_msgs.msg import Int8
    except ImportError as exc:
        raise ValueError(f"ROS 1 is not importable ({exc}). Fix: run scripts/install-ros.sh (Debian's ros-core and "
                         "python3-rospy, reached by the venv through a .pth file).") from None
    return rospy, PoseStamped, Twist, Odometry, LaserScan, Int8


def run_node(policy: str | Path = "shipped", onnx: str | Path | None = None, rate: float = 20.0,
             scan_timeout: float = 0.5, trigger: str = "timer", step: str = "stc", shield: bool = True,
             ros_args: list[str] | tuple[str, ...] = ()) -> int:
    """Run the node until ROS shuts down; the robot gets a zero Twist on the way out.

    ``trigger="timer"`` (a robot): a Twist every 1/``rate`` s, inputs timed by their arrival.
    ``trigger="sync"`` (a lockstep simulator, ``alongside ros sim --lockstep``): one Twist per
    set of scan, odometry and target pose carrying the same stamp, timed by that stamp, so
    the run does what the simulator's own step loop does. ``step``: how long a decision lasts
    (:class:`~alongside.deploy.core.CoreParams`): "stc" as in training (a held command is
    looked at every 1/``rate`` s), or "fixed" (a decision per tick). ``shield``: run the safety
    shield the set trained behind, where it has one (:class:`~alongside.deploy.core.DeployShield`).
    ``ros_args``: remappings
    and private parameters (``scan:=/base_scan``, ``_rate:=15``)."""
    rospy, PoseStamped, Twist, Odometry, LaserScan, Int8 = _import_rospy()
    backend = load_backend(policy, onnx)  # a wrong policy or file fails here, before ROS is involved
    require_master()
    rospy.init_node(NODE_NAME, argv=[NODE_NAME, *ros_args], disable_signals=False)
    rate = float(rospy.get_param("~rate", rate))
    trigger = str(rospy.get_param("~trigger", trigger))
    if trigger not in TRIGGERS:
        raise ValueError(f"~trigger={trigger!r}: unknown. Fix: use one of {list(TRIGGERS)}.")
    params = CoreParams(scan_timeout=float(rospy.get_param("~scan_timeout", scan_timeout)),
                        odom_timeout=float(rospy.get_param("~odom_timeout", CoreParams.odom_timeout)),
                        target_timeout=float(rospy.get_param("~target_timeout", CoreParams.target_timeout)),
                        step=str(rospy.get_param("~step", step)), shield=bool(rospy.get_param("~shield", shield)))
    fixed, base = rospy.get_param("~fixed_frame", "odom"), rospy.get_param("~base_frame", "base_link")
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"~rate={rate}: must be > 0 Hz. Fix: e.g. _rate:=20.")
    mount = LaserMount(*(float(rospy.get_param(f"~laser_{k}", 0.0)) for k in ("x", "y", "yaw")))
    core = FollowerCore(backend, params, mount=mount)
    # sync: latched, so that a reply sent before the simulator's subscription is connected still reaches it
    pub = rospy.Publisher("cmd_vel", Twist, queue_size=1, latch=trigger == "sync")
    pub_choice = rospy.Publisher("~choice", Int8, queue_size=1, latch=trigger == "sync")

    def send(cmd, t: float | None = None) -> None:
        msg = Twist()
        msg.linear.x, msg.angular.z = cmd.v, cmd.w
        pub.publish(msg)
        pub_choice.publish(Int8(cmd.choice))

    logs = {"info": rospy.loginfo, "warn": rospy.logwarn, "error": rospy.logerr}
    relay = FollowerRelay(core, trigger, send, lambda level, text: logs[level](f"{NODE_NAME}: {text}"), fixed, base)

    def stamped(handler):
        return lambda msg: handler(msg, rospy.get_time(), msg.header.stamp.to_sec())

    rospy.Subscriber("scan", LaserScan, stamped(relay.on_scan), queue_size=1)
    rospy.Subscriber("odom", Odometry, stamped(relay.on_odom), queue_size=1)
    rospy.Subscriber("target_pose", PoseStamped, stamped(relay.on_target), queue_size=1)
    rospy.loginfo(f"{NODE_NAME}: {type(core.backend).__name__} from {onnx or policy} for robot {core.profile.name} "
                  f"(v {core.bounds[0]:g}…{core.bounds[1]:g} m/s, ω {core.bounds[2]:g}…{core.bounds[3]:g} rad/s), "
                  f"trigger {trigger}"
                  + (f" at {rate} Hz" if trigger == "timer" else "") + f", {params.step} steps, stop after "
                  f"{params.scan_timeout} s without a scan, laser at {mount}")
    rospy.on_shutdown(lambda: send(STOPPED))
    if trigger == "sync":
        rospy.spin()
        return 0
    timer = rospy.Rate(rate)
    while not rospy.is_shutdown():
        relay.tick(rospy.get_time())
        try:
            timer.sleep()
        except rospy.ROSTimeMovedBackwardsException:
            timer = rospy.Rate(rate)
        except rospy.ROSInterruptException:
            break
    return 0
