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

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from alongside import sim
from alongside.envs.attending import AttendParams, to_frame, wrap_angle
from alongside.integration.following import FollowingTask

__all__ = ["BridgeParams", "SimRobot", "run_bridge", "bag_metrics", "quaternion"]


@dataclass(frozen=True)
class BridgeParams:
    """Rates and frames of the simulated robot."""

    map: str = "follow"  # map name or YAML path with a person
    seed: int = 0  # seed of the start pose (world seeded as in `alongside follow --seed`)
    speed: float = 1.0  # simulated seconds per wall-clock second
    duration: float | None = None  # simulated s before the bridge exits (None: until shut down)
    scan_rate: float = 12.5  # Hz, laser scans and target poses (multiple of the tick: every 4 ticks of 0.02 s)
    odom_rate: float = 25.0  # Hz, odometry and /tf
    cmd_timeout: float = 0.5  # s: a cmd_vel older than this reads as zero (the base's own watchdog)
    odom_frame: str = "odom"
    base_frame: str = "base_link"
    laser_frame: str = "laser"

    def __post_init__(self) -> None:
        for name in ("speed", "scan_rate", "odom_rate", "cmd_timeout"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"BridgeParams.{name}={v}: must be > 0. Fix: e.g. {BridgeParams.__dict__[name]}.")
        if self.duration is not None and not self.duration > 0:
            raise ValueError(f"--duration {self.duration}: must be > 0 s. Fix: leave it out to run until stopped.")


def quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw`` rad about z."""
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


class SimRobot:
    """One world of the following task stepped tick by tick under a (v, ω) command, with the
    task's own geometry for the ground-truth metrics."""

    def __init__(self, map_name: str = "follow", seed: int = 0) -> None:
        self.task = FollowingTask(num_worlds=1, map=map_name, interface="continuous")
        self.task.seed([seed])
        self.task.reset(np.array([0]))
        self.dt = self.task.sim_params.dt
        self.t = 0.0
        self.first_at: float | None = None
        self.t_at = 0.0
        self.start_d = self.min_d = float(self.task.d_person()[0])
        self.contacts = 0

    def tick(self, v: float, w: float) -> None:
        s = self.task.state
        s.robot.cmd[0] = (v, w)
        sim.tick(s, self.task.sim_params)
        self.t += self.dt
        at = bool(self.task.at_spots()[0].any())
        if at and self.first_at is None:
            self.first_at = self.t
        self.t_at += self.dt * at
        self.min_d = min(self.min_d, float(self.task.d_person()[0]))
        self.contacts += bool(s.robot.contact[0])

    def scan(self) -> np.ndarray:
        sim.scan(self.task.state, self.task.sim_params, self.task.scan)
        return self.task.scan[0]

    def summary(self) -> dict[str, Any]:
        return {"sim_s": round(self.t, 3), "time_to_spot_s": self.first_at, "time_at_spot_s": round(self.t_at, 3),
                "start_d_person_m": round(self.start_d, 4), "min_d_person_m": round(self.min_d, 4),
                "contact_ticks": self.contacts}


def run_bridge(map_name: str = "follow", seed: int = 0, speed: float = 1.0, duration: float | None = None,
               params: BridgeParams | None = None, lockstep: bool = False, subscribers: int = 1,
               ros_args: list[str] | tuple[str, ...] = ()) -> int:
    """Run the simulated robot until ROS shuts down or ``duration`` simulated seconds passed;
    prints its ground-truth summary as one JSON line.

    ``lockstep``: every physics tick publishes scan, odometry and target pose with one stamp
    (latched) and waits for the node's cmd_vel in reply (``alongside ros follow --trigger
    sync``) before the next tick, as fast as the two processes go: the ROS run then does what
    the simulator's own step loop does, independent of CPU load. Otherwise the topics go out at
    their rates, simulated time runs at ``speed`` × wall time and the node runs on its own timer.
    ``subscribers``: before the first tick, wait until each sensor topic and /clock has this
    many subscribers connected (the node, and e.g. a rosbag recorder, so that it
    misses nothing). ``ros_args``: remappings (``scan:=/base_scan``)."""
    import threading

    try:
        import rospy
        from geometry_msgs.msg import PoseStamped, TransformStamped, Twist
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import LaserScan
        from tf2_msgs.msg import TFMessage
    except ImportError as exc:
        raise ValueError(f"ROS 1 is not importable ({exc}). Fix: run scripts/install-ros.sh.") from None
    p = params or BridgeParams(map=map_name, seed=seed, speed=speed, duration=duration)
    robot = SimRobot(p.map, p.seed)
    laser = robot.task.sim_params.laser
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
    cmd = {"v": 0.0, "w": 0.0, "t": -math.inf}
    replied = threading.Event()

    def on_cmd(msg) -> None:
        v, w = float(msg.linear.x), float(msg.angular.z)
        if math.isfinite(v) and math.isfinite(w):
            cmd.update(v=v, w=w, t=robot.t)
        else:
            rospy.logerr_throttle(5.0, f"alongside_sim: cmd_vel ({v}, {w}) is not finite: ignored")
        replied.set()

    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=1)

    def transform(parent: str, child: str, stamp, x: float, y: float, yaw: float) -> TransformStamped:
        tf = TransformStamped()
        tf.header.stamp, tf.header.frame_id, tf.child_frame_id = stamp, parent, child
        tf.transform.translation.x, tf.transform.translation.y = x, y
        (tf.transform.rotation.x, tf.transform.rotation.y, tf.transform.rotation.z,
         tf.transform.rotation.w) = quaternion(yaw)
        return tf

    def publish_odom(stamp) -> None:
        pose, vel = robot.task.state.robot.pose[0], robot.task.state.robot.odom[0]
        od = Odometry()
        od.header.stamp, od.header.frame_id, od.child_frame_id = stamp, p.odom_frame, p.base_frame
        pp = od.pose.pose
        pp.position.x, pp.position.y = float(pose[0]), float(pose[1])
        pp.orientation.x, pp.orientation.y, pp.orientation.z, pp.orientation.w = quaternion(float(pose[2]))
        od.twist.twist.linear.x, od.twist.twist.angular.z = float(vel[0]), float(vel[1])
        pub_odom.publish(od)
        pub_tf.publish(TFMessage([transform(p.odom_frame, p.base_frame, stamp, *map(float, pose))]))

    def publish_scan(stamp, period: float) -> None:
        person = robot.task.person_pose[0]
        ps = PoseStamped()
        ps.header.stamp, ps.header.frame_id = stamp, p.odom_frame
        ps.pose.position.x, ps.pose.position.y = float(person[0]), float(person[1])
        o = ps.pose.orientation
        o.x, o.y, o.z, o.w = quaternion(float(person[2]))
        pub_target.publish(ps)
        sc = LaserScan()
        sc.header.stamp, sc.header.frame_id = stamp, p.laser_frame
        sc.angle_min, sc.angle_max = -laser.fov / 2, laser.fov / 2
        sc.angle_increment = laser.fov / (laser.n_beams - 1)
        sc.scan_time = period
        sc.range_min, sc.range_max = laser.range_min, laser.range_max
        sc.ranges = robot.scan().tolist()
        pub_scan.publish(sc)

    pub_static.publish(TFMessage([transform(p.base_frame, p.laser_frame, rospy.Time(0), 0.0, 0.0, 0.0)]))
    scan_every = max(1, round(1.0 / (p.scan_rate * robot.dt)))
    odom_every = max(1, round(1.0 / (p.odom_rate * robot.dt)))
    base_sim, k, resets = 0.0, 0, 0

    def running() -> bool:
        return not rospy.is_shutdown() and (p.duration is None or robot.t < p.duration - 1e-9)

    pubs = (pub_clock, pub_scan, pub_odom, pub_target)
    while not rospy.is_shutdown() and min(q.get_num_connections() for q in pubs) < subscribers:
        time.sleep(0.05)
    start = base_wall = time.monotonic()
    if lockstep:
        wait = 300.0  # s of wall time for the first reply (the node loading its policies)
        while running():
            stamp = rospy.Time.from_sec(robot.t)
            replied.clear()
            pub_clock.publish(Clock(stamp))
            publish_odom(stamp)
            publish_scan(stamp, robot.dt)  # the scan last: the node has the set when it arrives
            if not replied.wait(wait):
                rospy.logerr(f"alongside_sim: no cmd_vel within {wait} s of the inputs at t = {robot.t:.2f} s: is "
                             "`alongside ros follow --trigger sync` running?")
                break
            wait = 10.0
            robot.tick(cmd["v"], cmd["w"])
    else:
        while running():
            fresh = robot.t - cmd["t"] <= p.cmd_timeout
            robot.tick(cmd["v"] if fresh else 0.0, cmd["w"] if fresh else 0.0)
            k += 1
            stamp = rospy.Time.from_sec(robot.t)
            pub_clock.publish(Clock(stamp))
            if k % odom_every == 0:
                publish_odom(stamp)
            if k % scan_every == 0:
                publish_scan(stamp, scan_every * robot.dt)
            # keep simulated time at `speed` × wall time; after a stall, carry on from now (no burst)
            lag = base_wall + (robot.t - base_sim) / p.speed - time.monotonic()
            if lag > 0:
                time.sleep(lag)
            elif lag < -0.1:
                base_wall, base_sim, resets = time.monotonic(), robot.t, resets + 1
    print(json.dumps({**robot.summary(), "wall_s": round(time.monotonic() - start, 3), "lag_resets": resets}),
          flush=True)
    return 0


def bag_metrics(path: str | Path, odom: str = "/odom", target: str = "/target_pose", cmd: str = "/cmd_vel",
                params: AttendParams = AttendParams()) -> dict[str, Any]:
    """A recorded following run measured like the simulator: from the first non-zero command,
    the time to reach an attending spot (within ``success_radius`` of it and |α| <
    ``success_alpha``), the time spent at a spot, the minimum centre distance to the person,
    and the commands' rate, range and finiteness. Times are the bag's (simulated under
    ``/use_sim_time``)."""
    try:
        import rosbag
    except ImportError as exc:
        raise ValueError(f"{path}: reading a bag needs rosbag ({exc}). Fix: run scripts/install-ros.sh.") from None
    from alongside.deploy.ros_node import yaw_of

    if not Path(path).is_file():
        raise ValueError(f"bag {path}: no such file. Fix: record one with `rosbag record -O {path} ...`.")
    rows, cmds, person = [], [], None
    with rosbag.Bag(str(path)) as bag:
        counts = {t: bag.get_message_count(t) for t in bag.get_type_and_topic_info().topics}
        for topic, msg, t in bag.read_messages(topics=[odom, target, cmd]):
            if topic == target:
                q = msg.pose
                person = np.array([q.position.x, q.position.y, yaw_of(q.orientation)])
            elif topic == cmd:
                cmds.append((t.to_sec(), msg.linear.x, msg.angular.z))
            elif person is not None:
                q = msg.pose.pose
                rows.append((msg.header.stamp.to_sec(), q.position.x, q.position.y, yaw_of(q.orientation), *person))
    if not rows or not cmds:
        raise ValueError(f"bag {path}: messages per topic {counts}; need odometry after a target pose, and commands. "
                         "Fix: record odom, target_pose and cmd_vel while the node runs.")
    r, c = np.array(rows), np.array(cmds)
    moving = np.nonzero((c[:, 1] != 0) | (c[:, 2] != 0))[0]
    t0 = float(c[moving[0], 0]) if moving.size else float(c[0, 0])
    rel = to_frame(r[:, 1:3], r[:, 4:7])  # the robot in the person frame
    d = np.hypot(rel[:, 0], rel[:, 1])
    d_spot = np.minimum(np.hypot(rel[:, 0], rel[:, 1] - params.spot_offset),
                        np.hypot(rel[:, 0], rel[:, 1] + params.spot_offset))
    alpha = wrap_angle(r[:, 6] - r[:, 3])
    at = (d_spot < params.success_radius) & (np.abs(alpha) < params.success_alpha) & (r[:, 0] >= t0)
    dt = np.diff(r[:, 0], append=r[-1, 0])
    first = float(r[np.argmax(at), 0]) if at.any() else None
    after = r[:, 0] >= (first if first is not None else math.inf)
    side = None
    if first is not None:
        side = "left" if rel[np.argmax(at), 1] > 0 else "right"
    span = float(c[-1, 0] - c[0, 0])
    return {"messages": counts, "start_s": t0, "end_s": float(r[-1, 0]),
            "time_to_spot_s": None if first is None else first - t0, "side": side,
            "time_at_spot_s": float((dt * at).sum()),
            "share_at_spot_after_reaching": float((dt * at).sum() / max((dt * after).sum(), 1e-9)) if first else 0.0,
            "min_d_person_m": float(d[r[:, 0] >= t0].min()), "final_d_spot_m": float(d_spot[-1]),
            "cmd_rate_hz": (len(c) - 1) / span if span > 0 else 0.0,
            "cmd_finite": bool(np.all(np.isfinite(c[:, 1:]))),
            "cmd_v_range": [float(c[:, 1].min()), float(c[:, 1].max())],
            "cmd_w_range": [float(c[:, 2].min()), float(c[:, 2].max())]}
