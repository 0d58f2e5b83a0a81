"""The follower through ROS 1, end to end: a real roscore on 127.0.0.1, the simulator as a ROS
robot (`alongside ros sim`), the node (`alongside ros follow`) and `rosbag record`; the robot
reaches the person in the `follow` room and attends him, and the bag says so."""

import json
import time

import pytest

from tests.deploy.ros_procs import Roscore, roscore_available, stop

pytestmark = pytest.mark.skipif(not roscore_available(),
                                reason="roscore is not installed (scripts/install-ros.sh installs ROS 1 from Debian)")

SEED = 4  # a start 6.2 m from the person; the shipped follower reaches a spot 19.6 s after it
LOCKSTEP_S = 35  # simulated seconds of the lockstep run: to the spot, then more than 8 s there
SCAN = "scan:=/base_scan"  # remapped as on a Fetch
TOPICS = ["/odom", "/target_pose", "/cmd_vel", "/base_scan", "/tf", "/alongside_follower/choice"]


@pytest.fixture
def ros(tmp_path):
    core = Roscore(tmp_path)
    try:
        yield core
    finally:
        core.close()


def run_follow(ros, tmp_path, bridge_args, node_args, timeout):
    """The bridge, `rosbag record` and the node; returns (bag metrics, the bridge's ground truth, the bag)."""
    from alongside.deploy.ros_bridge import bag_metrics

    ros.set_param("/use_sim_time", True)  # before any node starts: all run on the bridge's /clock
    node = ros.alongside("node", "ros", "follow", "--policy", "shipped", *node_args, SCAN)
    ros.wait_publisher("/cmd_vel", "/alongside_follower", 60.0, node)
    ros.node_pid("/alongside_follower")
    bag = tmp_path / "follow.bag"
    recorder = ros.record(bag, TOPICS)
    time.sleep(0.5)  # the recorder's connection to the node's publishers
    bridge = ros.alongside("bridge", "ros", "sim", "--map", "follow", "--seed", str(SEED), *bridge_args, SCAN)
    ros.wait_publisher("/clock", "/alongside_sim", 60.0, bridge)
    ros.node_pid("/alongside_sim")
    bridge.wait(timeout=timeout)
    assert bridge.returncode == 0, ros.log("bridge")
    truth = json.loads(ros.log("bridge").strip().splitlines()[-1])
    for pid in (node.pid, recorder.pid):  # the recorder writes the bag's index on SIGINT
        stop(pid)
    assert "following" in ros.log("node"), ros.log("node")
    wait_for_bag(bag)
    m = bag_metrics(bag)
    print("\nbag:", json.dumps(m), "\nsimulator:", json.dumps(truth))
    assert m["cmd_finite"] and -0.75 <= m["cmd_v_range"][0] and m["cmd_v_range"][1] <= 0.75
    assert -1.2 <= m["cmd_w_range"][0] and m["cmd_w_range"][1] <= 1.2
    assert truth["contact_ticks"] == 0 and m["min_d_person_m"] > 0.25 + 0.30  # never touched him
    assert abs(m["min_d_person_m"] - truth["min_d_person_m"]) < 0.05  # the bag shows the simulator's poses
    return m, truth, bag


def test_follow_through_ros_in_lockstep(ros, tmp_path, shipped):
    """Tick by tick through ROS: the robot reaches a spot as the simulator's own loop does, and
    stays there."""
    import dataclasses

    from alongside.deploy.core import deployed_params
    from alongside.tasks.follow_eval import evaluate_follow
    from alongside.tasks.follow_config import follow_params

    sub, meta, cfg = shipped
    params = dataclasses.replace(deployed_params(follow_params(cfg)), max_steps=300)  # as the node runs it
    sim = evaluate_follow(meta, params, 1, SEED, "follow", sub)
    m, truth, bag = run_follow(ros, tmp_path, ["--lockstep", "--subscribers", "2", "--duration", str(LOCKSTEP_S)],
                               ["--trigger", "sync", "--no-shield"], 240.0)
    # every tick's inputs answered: in lockstep the bridge ticks only on a reply, so reaching the
    # end (35 s) means all 1,750 were. The bag's counts are the recorder's: its connections to the
    # publishers can complete a few messages after the subscriptions the bridge waits for (seen
    # under load: 1,243 of 1,250 scans, 1,248 of 1,251 commands)
    assert truth["sim_s"] == float(LOCKSTEP_S), truth
    assert LOCKSTEP_S * 50 - 25 <= m["messages"]["/base_scan"] <= LOCKSTEP_S * 50
    assert LOCKSTEP_S * 50 - 25 <= m["messages"]["/cmd_vel"] <= LOCKSTEP_S * 50 + 1  # + the zero Twist on shutdown
    assert m["start_s"] <= 0.1  # the first reply moves the robot: the episode began when the node answered
    assert m["time_to_spot_s"] is not None, m  # reached a spot ...
    # ... when the simulator's own loop does (it looks at the end of each action, the bridge every tick)
    assert abs(m["start_s"] + m["time_to_spot_s"] - sim["time_to_spot_s"]) < 0.15, (m, sim)
    assert abs(truth["time_to_spot_s"] - sim["time_to_spot_s"]) < 0.15, (truth, sim)
    assert m["time_at_spot_s"] >= 8.0 and m["share_at_spot_after_reaching"] >= 0.9, m  # ... and attended there
    choices = _choices(bag)
    assert 1 in choices and choices & {0, 2}, choices  # navigated, then attended


def test_follow_through_ros_in_real_time(ros, tmp_path):
    """On the node's own 20 Hz timer with the simulator in real time: messages at their rates,
    and the robot drives toward the person (where it ends up depends on timing and CPU load:
    see the lockstep test and docs/deploy.md)."""
    m, truth, _ = run_follow(ros, tmp_path, ["--speed", "1", "--subscribers", "2", "--duration", "20"], [], 90.0)
    assert 15.0 <= m["cmd_rate_hz"] <= 21.0  # 20 Hz (less when the CPU is short)
    assert 250 - 13 <= m["messages"]["/base_scan"] <= 250  # 12.5 Hz (the recorder may miss the first second)
    assert m["min_d_person_m"] < truth["start_d_person_m"] - 1.0, (m, truth)


def wait_for_bag(bag, timeout=20.0):
    """rosbag writes BAG.active and renames it to BAG when it has closed the file."""
    end = time.monotonic() + timeout
    while time.monotonic() < end and not (bag.exists() and not bag.with_name(bag.name + ".active").exists()):
        time.sleep(0.1)
    assert bag.exists(), f"{bag}: not written"
    log = (bag.parent / "rosbag.log").read_text()
    assert "Disabling recording" not in log, log  # too little free disk: a bag with no messages


def _choices(bag) -> set[int]:
    import rosbag

    with rosbag.Bag(str(bag)) as b:
        return {int(msg.data) for _, msg, _ in b.read_messages(topics=["/alongside_follower/choice"])} - {-1}


def test_node_stops_without_inputs(ros, tmp_path):
    """No robot at all (the node on wall-clock time, an exported follower): it publishes zero
    Twists at its rate and says why."""
    import rosbag

    from alongside.deploy.export import export_onnx

    export_onnx("shipped", tmp_path / "follower.onnx")
    bag = tmp_path / "idle.bag"
    recorder = ros.record(bag, ["/cmd_vel"])
    node = ros.alongside("node", "ros", "follow", "--onnx", str(tmp_path / "follower.onnx"), "--rate", "20")
    ros.wait_publisher("/cmd_vel", "/alongside_follower", 60.0, node)
    ros.node_pid("/alongside_follower")
    time.sleep(1.5)
    for pid in (node.pid, recorder.pid):
        stop(pid)
    wait_for_bag(bag)
    assert "OnnxFollower" in ros.log("node") and "stopped: no scan yet" in ros.log("node"), ros.log("node")
    with rosbag.Bag(str(bag)) as b:
        cmds = [(m.linear.x, m.angular.z) for _, m, _ in b.read_messages(topics=["/cmd_vel"])]
    assert len(cmds) >= 10 and all(c == (0.0, 0.0) for c in cmds), cmds


def test_refusals_before_ros(tmp_path, monkeypatch, capsys):
    """A missing exported file, or no master, is one line at once (rospy would wait forever)."""
    from alongside.cli import main
    from tests.deploy.ros_procs import free_port

    monkeypatch.setenv("ROS_MASTER_URI", f"http://127.0.0.1:{free_port()}")
    assert main(["ros", "follow", "--onnx", str(tmp_path / "missing.onnx")]) == 2
    assert "missing.onnx: no such file. Fix: write it with `alongside export" in capsys.readouterr().err
    assert main(["ros", "sim", "--duration", "1"]) == 2
    assert "no ROS master at http://127.0.0.1:" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["ros", "follow", "scan"])
    assert "is not NAME:=VALUE" in capsys.readouterr().err


def test_a_bag_with_no_messages_is_refused_with_the_recorders_disk_rule(tmp_path):
    """An empty bag (what `rosbag record` writes with under 1 GB free) names that cause."""
    import rosbag

    from alongside.deploy.ros_bridge import bag_metrics

    with rosbag.Bag(str(tmp_path / "empty.bag"), "w"):
        pass
    with pytest.raises(ValueError, match="empty.bag: no messages at all.*less than 1 GB free"):
        bag_metrics(tmp_path / "empty.bag")
