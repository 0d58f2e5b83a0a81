"""The follower as a ROS 2 node (rclpy, Jazzy): ``alongside ros2 follow --policy DIR``.

Topics (relative names: remap them the ROS 2 way, ``--ros-args -r scan:=/base_scan``, and put
the node in a namespace with ``-r __ns:=/robot1``):

=================== ================================ =============================================
``scan``            sensor_msgs/LaserScan in         any beam count and field of view ≥ 220°
``odom``            nav_msgs/Odometry in             the base's pose in ``fixed_frame``
``target_pose``     geometry_msgs/PoseStamped in     the person, in ``fixed_frame`` or ``base_frame``
``cmd_vel``         geometry_msgs/Twist out          every 1/``rate`` s, zero when stopped
``~/choice``        std_msgs/Int8 out                0 left attending, 1 navigation, 2 right, −1 stopped
``~/markers``       visualization_msgs/MarkerArray   the person, his two spots (the chosen side
                    out                              filled), the sub-policy acting, in ``base_frame``
=================== ================================ =============================================

Every setting is a declared parameter with a descriptor (``ros2 param describe``), set with
``-p name:=value`` or a ``--params-file``: :data:`PARAMETERS`. Ranges are enforced (a value out
of range is refused with the reason, at the start or by ``ros2 param set``); what shapes the node
(rate, trigger, step, shield, policy, the laser's mount) is read-only, the timeouts and frames
change while it runs. The inputs' QoS: with ``trigger`` "timer" the sensor-data profile (best
effort: it matches reliable and best-effort publishers alike), with "sync" (lockstep with
``alongside ros2 sim --lockstep``) reliable, and ``cmd_vel`` transient-local so that a reply sent
before the simulator's subscription matched still reaches it. Input times are the node's clock
when a message arrives (``use_sim_time`` puts it on ``/clock``); in sync mode, their stamps. The
decision is :class:`~alongside.deploy.core.FollowerCore`, fed by
:class:`~alongside.deploy.relay.FollowerRelay` as the ROS 1 node feeds it.
"""

from __future__ import annotations

import dataclasses
import math
import signal
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from alongside.deploy.core import CoreParams, FollowerCore, LaserMount, load_backend
from alongside.deploy.relay import STOPPED, TRIGGERS, FollowerRelay
from alongside.envs.attending import AttendParams, spot_positions
from alongside.integration.generator import UNION_EXTRA

__all__ = ["NODE_NAME", "PARAMETERS", "Param", "run_node", "ros_init", "import_rclpy", "time_msg", "close"]

NODE_NAME = "alongside_follower"
MARKER_PERIOD = 0.1  # s of node time between two marker arrays
CHOICE_NAMES = {0: "left attending", 1: "navigation", 2: "right attending"}


@dataclass(frozen=True)
class Param:
    """One declared parameter: its default, a description, a closed range (numbers) or the
    allowed values (strings), and whether it may change while the node runs."""

    name: str
    default: float | str | bool
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    read_only: bool = False


PARAMETERS = (
    Param("policy", "shipped", "policy set folder, or 'shipped' (ignored where onnx is set)", read_only=True),
    Param("onnx", "", "an exported follower (alongside export) to run in onnxruntime instead; '' for none",
          read_only=True),
    Param("rate", 20.0, "Hz: Twists sent, a held stc command looked at (trigger timer)", 1.0, 100.0, read_only=True),
    Param("trigger", "timer", "timer: a Twist every 1/rate s; sync: one per stamped set of inputs (lockstep)",
          choices=TRIGGERS, read_only=True),
    Param("step", "stc", "how long a decision lasts: stc (as in training) or fixed (every control tick)",
          choices=("stc", "fixed"), read_only=True),
    Param("shield", True, "run the safety shield of a set that trained behind one", read_only=True),
    Param("scan_timeout", CoreParams.scan_timeout, "s without a scan before the robot stops", 0.05, 10.0),
    Param("odom_timeout", CoreParams.odom_timeout, "s without odometry before the robot stops", 0.05, 10.0),
    Param("target_timeout", CoreParams.target_timeout, "s without a target pose before the robot stops", 0.05, 10.0),
    Param("max_invalid_beams", CoreParams.max_invalid_beams, "share of NaN or below-range beams above which a scan "
          "is refused", 0.0, 0.95),
    Param("fixed_frame", "odom", "the frame of odometry poses (and of target poses not in base_frame)"),
    Param("base_frame", "base_link", "the robot's frame: target poses in it are put in fixed_frame"),
    Param("laser_x", 0.0, "m: the laser ahead of the base centre", -2.0, 2.0, read_only=True),
    Param("laser_y", 0.0, "m: the laser left of the base centre", -2.0, 2.0, read_only=True),
    Param("laser_yaw", 0.0, "rad: the laser's yaw on the base", -math.pi, math.pi, read_only=True),
)
DYNAMIC = ("scan_timeout", "odom_timeout", "target_timeout", "max_invalid_beams", "fixed_frame", "base_frame")


def import_rclpy():
    """rclpy, or one line saying how to install it."""
    try:
        import rclpy
    except ImportError as exc:
        raise ValueError(f"ROS 2 is not importable ({exc}). Fix: run scripts/install-ros2.sh and use its venv "
                         "(.venv/ros2/bin/alongside ros2 ...), or pip install -e '.[ros2]' in a venv without ROS 1; "
                         "docs/deploy.md.") from None
    return rclpy


def ros_init(ros_args: list[str] | tuple[str, ...]):
    """rclpy initialised on ``--ros-args ros_args``; returns (context, stop): Ctrl-C and SIGTERM
    set the event ``stop`` instead of ending the process, so that the robot gets its zero Twist
    and a bag is closed."""
    import threading

    rclpy = import_rclpy()
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    context = Context()
    try:
        rclpy.init(args=["alongside", "--ros-args", *ros_args], context=context,
                   signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # rclpy's RCLError for a malformed rule
        raise ValueError(f"--ros-args {' '.join(ros_args)}: {str(exc).splitlines()[0]}. Fix: e.g. --ros-args -r "
                         "scan:=/base_scan -p rate:=15.0 (a remapping is -r FROM:=TO, a parameter -p NAME:=VALUE).") \
            from None
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    return context, stop


def declare(node, params: tuple[Param, ...], defaults: dict) -> dict:
    """Declare ``params`` on ``node`` (``defaults`` replacing their own defaults) with their
    descriptors; returns {name: value}. A value refused at the start raises ``ValueError``
    naming it, the reason and the fix."""
    from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    values = {}
    for p in params:
        value = defaults.get(p.name, p.default)
        constraints = f"one of: {', '.join(p.choices)}" if p.choices else ""
        desc = ParameterDescriptor(name=p.name, description=p.description, read_only=p.read_only,
                                   additional_constraints=constraints)
        if p.low is not None:
            desc.floating_point_range = [FloatingPointRange(from_value=float(p.low), to_value=float(p.high))]
            value = float(value)
        try:
            values[p.name] = node.declare_parameter(p.name, value, desc).value
        except InvalidParameterValueException as exc:
            span = f"a value in [{p.low:g}, {p.high:g}]" if p.low is not None else "another value"
            reason = str(exc).split("Reason: ")[-1].removesuffix(f": {p.name}")
            raise ValueError(f"parameter {p.name}: refused: {reason}. Fix: {span} "
                             f"({p.description}).") from None
        except InvalidParameterTypeException:
            kind = {bool: "true or false", float: "a number with a decimal point", str: "a string"}[type(p.default)]
            example = {True: "true", False: "false"}.get(p.default, p.default)
            raise ValueError(f"parameter {p.name}: of the wrong type. Fix: give {kind}, e.g. -p "
                             f"{p.name}:={example}.") from None
        if p.choices and values[p.name] not in p.choices:
            raise ValueError(f"parameter {p.name}:={values[p.name]!r}: unknown. Fix: use one of {list(p.choices)}.")
    return values


def _markers(cmd, union: np.ndarray | None, frame: str, stamp, MarkerArray, Marker):
    """The person (a cylinder), his left and right spots (spheres, the chosen side opaque) and a
    text with the acting sub-policy or the reason of a stop, in the robot frame."""
    out = MarkerArray()
    if union is None:
        out.markers.append(Marker(action=Marker.DELETEALL))
    text = CHOICE_NAMES.get(cmd.choice, f"stopped: {cmd.reason}")

    def marker(mid: int, kind: int, x: float, y: float, z: float, size: tuple, rgba: tuple) -> None:
        m = Marker(id=mid, type=kind, action=Marker.ADD, ns="alongside")
        m.header.frame_id, m.header.stamp = frame, stamp
        m.pose.position.x, m.pose.position.y, m.pose.position.z = float(x), float(y), float(z)
        m.pose.orientation.w = 1.0
        m.scale.x, m.scale.y, m.scale.z = size
        m.color.r, m.color.g, m.color.b, m.color.a = rgba
        if kind == Marker.TEXT_VIEW_FACING:
            m.text = text
        out.markers.append(m)

    marker(3, Marker.TEXT_VIEW_FACING, 0.0, 0.0, 1.2, (0.0, 0.0, 0.25), (1.0, 1.0, 1.0, 1.0))
    if union is not None:
        n = union.shape[1] - UNION_EXTRA
        person, alpha = union[0, n:n + 2].astype(np.float64), float(union[0, n + 4])
        marker(0, Marker.CYLINDER, person[0], person[1], 0.85, (0.5, 0.5, 1.7), (0.2, 0.4, 1.0, 0.8))
        spots = spot_positions(person[None], np.array([alpha]), AttendParams().spot_offset)[0]
        for side, (x, y) in enumerate(spots):  # 0 left, 1 right; choices 0 and 2
            chosen = cmd.choice == 2 * side
            marker(1 + side, Marker.SPHERE, x, y, 0.1, (0.6, 0.6, 0.2), (0.1, 0.9, 0.2, 0.9 if chosen else 0.25))
    return out


def run_node(policy: str | Path = "shipped", onnx: str | Path | None = None, rate: float = 20.0,
             trigger: str = "timer", step: str = "stc", shield: bool = True, record: str | Path | None = None,
             ros_args: list[str] | tuple[str, ...] = ()) -> int:
    """Run the node until Ctrl-C or SIGTERM; the robot gets a zero Twist on the way out and the
    bag (``record``: FILE.mcap of every input and output) is closed. The arguments are the
    parameters' defaults; ``-p`` in ``ros_args`` overrides them."""
    context, stop = ros_init(ros_args)
    try:
        return _spin(context, stop, {"policy": str(policy), "onnx": str(onnx or ""), "rate": rate, "trigger": trigger,
                               "step": step, "shield": bool(shield)}, record)
    finally:
        context.try_shutdown()


def _spin(context, stop, defaults: dict, record: str | Path | None) -> int:
    from geometry_msgs.msg import PoseStamped, Twist
    from nav_msgs.msg import Odometry
    from rcl_interfaces.msg import SetParametersResult
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Int8
    from visualization_msgs.msg import Marker, MarkerArray

    from alongside.deploy.ros2_bag import McapRecorder

    node = Node(NODE_NAME, context=context)
    log = node.get_logger()
    v = declare(node, PARAMETERS, defaults)
    backend = load_backend(v["policy"], v["onnx"] or None)
    params = CoreParams(scan_timeout=v["scan_timeout"], odom_timeout=v["odom_timeout"],
                        target_timeout=v["target_timeout"], max_invalid_beams=v["max_invalid_beams"], step=v["step"],
                        shield=v["shield"])
    mount = LaserMount(v["laser_x"], v["laser_y"], v["laser_yaw"])
    core = FollowerCore(backend, params, mount=mount)
    sync = v["trigger"] == "sync"
    inputs = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE) if sync else qos_profile_sensor_data
    outputs = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if sync else DurabilityPolicy.VOLATILE)
    pub_cmd = node.create_publisher(Twist, "cmd_vel", outputs)
    pub_choice = node.create_publisher(Int8, "~/choice", outputs)
    pub_markers = node.create_publisher(MarkerArray, "~/markers", 1)
    recorder = McapRecorder(record) if record else None
    last_markers = [-math.inf, None]  # when the last markers went out, and whether it was following then

    def clock_ns() -> int:
        return node.get_clock().now().nanoseconds

    def recorded(pub_or_sub, msg, t: float) -> None:
        if recorder is not None:
            recorder.write(pub_or_sub.topic_name, msg, round(t * 1e9))

    def send(cmd, t: float) -> None:
        twist = Twist()
        twist.linear.x, twist.angular.z = cmd.v, cmd.w
        choice = Int8(data=cmd.choice)
        pub_cmd.publish(twist)
        pub_choice.publish(choice)
        recorded(pub_cmd, twist, t)
        recorded(pub_choice, choice, t)
        if t - last_markers[0] >= MARKER_PERIOD - 1e-9 or cmd.ok != last_markers[1]:  # 10 Hz, and each change
            last_markers[:] = t, cmd.ok
            arr = _markers(cmd, core.union(t) if cmd.ok else None, relay.base_frame, time_msg(t), MarkerArray, Marker)
            pub_markers.publish(arr)
            recorded(pub_markers, arr, t)

    def say(level: str, text: str) -> None:  # one call site per severity: rclpy's logger asks for that
        if level == "info":
            log.info(text)
        elif level == "warn":
            log.warning(text)
        else:
            log.error(text)

    relay = FollowerRelay(core, v["trigger"], send, say, v["fixed_frame"], v["base_frame"])

    def on_set(changes) -> SetParametersResult:
        """The dynamic parameters take effect at once (ranges and read-only are rclpy's checks)."""
        updates = {p.name: p.value for p in changes if p.name in DYNAMIC}
        frames = {k: updates.pop(k) for k in ("fixed_frame", "base_frame") if k in updates}
        try:
            new = dataclasses.replace(core.params, **updates)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        core.params = new
        for k, val in frames.items():
            setattr(relay, k, val)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)

    def subscribe(kind, topic: str, handler):
        def callback(msg) -> None:
            arrival = clock_ns() * 1e-9
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            recorded(sub, msg, stamp if sync else arrival)
            handler(msg, arrival, stamp)

        sub = node.create_subscription(kind, topic, callback, inputs)
        return sub

    subs = [subscribe(LaserScan, "scan", relay.on_scan), subscribe(Odometry, "odom", relay.on_odom),
            subscribe(PoseStamped, "target_pose", relay.on_target)]
    if not sync:
        node.create_timer(1.0 / v["rate"], lambda: relay.tick(clock_ns() * 1e-9))
    b = core.bounds
    log.info(f"{type(backend).__name__} from {v['onnx'] or v['policy']} for robot {core.profile.name} "
             f"(v {b[0]:g}…{b[1]:g} m/s, ω {b[2]:g}…{b[3]:g} rad/s), trigger {v['trigger']}"
             + ("" if sync else f" at {v['rate']} Hz") + f", {params.step} steps, inputs "
             f"{', '.join(s.topic_name for s in subs)}, commands on {pub_cmd.topic_name}, laser at {mount}"
             + (f", recording {recorder.path}" if recorder else ""))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        while context.ok() and not stop.is_set():
            executor.spin_once(timeout_sec=0.1)  # back in Python every 0.1 s: a stop is seen
    finally:
        with relay.lock:  # the robot stops; in lockstep at the last stamp, so that a bag keeps one clock
            send(STOPPED, relay.last_t if sync and math.isfinite(relay.last_t) else clock_ns() * 1e-9)
        close(node, executor, recorder)
    return 0


def close(node, executor, recorder, spinner=None) -> None:
    """A node's way out: its bag closed (and said where), its executor shut down, the thread
    spinning it (``spinner``) joined, then the node destroyed. Joined first: a spinning thread
    still inside rclpy when the interpreter exits aborts the process ("terminate called without
    an active exception"), which a busy machine's slow wake-up made happen."""
    if recorder is not None:
        recorder.close()
        node.get_logger().info(f"wrote {recorder.path} ({recorder.count} messages)")
    executor.shutdown(timeout_sec=5.0)
    if spinner is not None:
        spinner.join(timeout=10.0)
    node.destroy_node()


def time_msg(t: float):
    """builtin_interfaces/Time of t s (whole nanoseconds)."""
    from builtin_interfaces.msg import Time

    ns = round(t * 1e9)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
