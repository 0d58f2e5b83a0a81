"""Starting and stopping real ROS processes for the tests: a roscore on 127.0.0.1 with a free
port, nodes as subprocesses, each stopped by its pid (SIGINT, then SIGTERM, then SIGKILL)."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import xmlrpc.client
from pathlib import Path

CALLER = "/alongside_test"


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def stop(pid: int, grace: float = 5.0) -> None:
    """Stop one process by its pid: SIGINT (a ROS node shuts down cleanly), then SIGTERM, then SIGKILL."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            return
        end = time.monotonic() + grace
        while time.monotonic() < end:
            try:
                done, _ = os.waitpid(pid, os.WNOHANG)
            except ChildProcessError:  # not our child: poll for its existence
                try:
                    os.kill(pid, 0)
                    done = 0
                except ProcessLookupError:
                    return
            if done:
                return
            time.sleep(0.05)


class Roscore:
    """A roscore of its own on 127.0.0.1 and the processes started against it."""

    def __init__(self, root: Path) -> None:
        self.port = free_port()
        self.uri = f"http://127.0.0.1:{self.port}"
        self.env = {**os.environ, "ROS_MASTER_URI": self.uri, "ROS_HOSTNAME": "127.0.0.1", "ROS_HOME": str(root),
                    "ROS_LOG_DIR": str(root / "log"), "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1",
                    "NUMBA_NUM_THREADS": "1"}
        self.env.pop("ROS_IP", None)
        self.root = root
        self.procs: list[subprocess.Popen] = []
        self.pids: set[int] = set()  # every pid to stop: ours and the ones roscore started (rosmaster, rosout)
        self.master = xmlrpc.client.ServerProxy(self.uri)
        self.core = self.start("roscore", ["roscore", "-p", str(self.port)])
        self._wait(lambda: self.master.getPid(CALLER)[0] == 1, 20.0, "roscore")
        self.pids.add(self.master.getPid(CALLER)[2])  # rosmaster
        self._wait(lambda: self.master.lookupNode(CALLER, "/rosout")[0] == 1, 20.0, "rosout")
        self.node_pid("/rosout")

    def set_param(self, name: str, value) -> None:
        code, msg, _ = self.master.setParam(CALLER, name, value)
        if code != 1:
            raise RuntimeError(f"setParam {name}: {msg}")

    def start(self, name: str, argv: list[str]) -> subprocess.Popen:
        log = open(self.root / f"{name}.log", "w")
        p = subprocess.Popen(argv, env=self.env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        self.procs.append(p)
        self.pids.add(p.pid)
        return p

    def record(self, bag: Path, topics: list[str]) -> subprocess.Popen:
        """rosbag's own recorder (the executable `rosbag record` runs) writing ``bag``, subscribed
        to ``topics`` when this returns; stop it with :func:`stop` (SIGINT: it closes the bag).
        ``--min-space``: under its default 1G free on the disk it writes a bag with no messages."""
        import roslib.packages

        found = roslib.packages.find_node("rosbag", "record")
        if not found:
            raise RuntimeError("rosbag's record executable not found. Fix: run scripts/install-ros.sh.")
        proc = self.start("rosbag", [found[0], "--min-space", "16M", "-O", str(bag), *topics])
        self.node_pid(self.wait_subscriber(topics[0], "/record", 30.0, proc))
        return proc

    def alongside(self, name: str, *args: str) -> subprocess.Popen:
        return self.start(name, [sys.executable, "-m", "alongside.cli", *args])

    def node_pid(self, node: str) -> int:
        """The pid of a registered node (asked through its own XML-RPC API), remembered for stopping."""
        code, _, uri = self.master.lookupNode(CALLER, node)
        pid = xmlrpc.client.ServerProxy(uri).getPid(CALLER)[2] if code == 1 else -1
        if pid > 0:
            self.pids.add(pid)
        return pid

    def state(self) -> tuple[dict[str, list[str]], dict[str, list[str]]]:
        """(publishers, subscribers) by topic."""
        pubs, subs, _ = self.master.getSystemState(CALLER)[2]
        return dict(pubs), dict(subs)

    def wait_publisher(self, topic: str, node: str, timeout: float, proc: subprocess.Popen | None = None) -> None:
        self._wait(lambda: node in self.state()[0].get(topic, []), timeout, f"{node} publishing {topic}", proc)

    def wait_subscriber(self, topic: str, prefix: str, timeout: float, proc: subprocess.Popen | None = None) -> str:
        def found():
            return any(n.startswith(prefix) for n in self.state()[1].get(topic, []))

        self._wait(found, timeout, f"{prefix}* subscribing to {topic}", proc)
        return next(n for n in self.state()[1][topic] if n.startswith(prefix))

    def _wait(self, ok, timeout: float, what: str, proc: subprocess.Popen | None = None) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if proc is not None and proc.poll() is not None:
                raise RuntimeError(f"{what}: the process exited ({proc.returncode}) first; see its log in {self.root}")
            try:
                if ok():
                    return
            except (ConnectionError, OSError, xmlrpc.client.Fault):
                pass
            time.sleep(0.1)
        raise TimeoutError(f"{what}: not there after {timeout} s; logs in {self.root}")

    def log(self, name: str) -> str:
        return (self.root / f"{name}.log").read_text()

    def close(self) -> None:
        """Stop everything started here, newest first, each by its pid; roscore's own children last."""
        for p in reversed(self.procs[1:]):
            stop(p.pid)
        stop(self.core.pid)
        for pid in self.pids:
            stop(pid)


def roscore_available() -> bool:
    return shutil.which("roscore") is not None
