"""Fixtures and helpers of the tests that start real node processes on Fast DDS: a fresh domain per test,
the test's own rclpy node (``probe``), spawned nodes that the test ends itself."""

import itertools
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")

BIN = Path(sys.executable).parent
ROOT = Path(__file__).resolve().parents[1]


def worker_range(lo: int, hi: int, worker: str | None, count: int) -> tuple[int, int]:
    """The domains [lo, hi] of one of ``count`` pytest-xdist workers (``worker`` "gw0", "gw1", ...; None: not
    under xdist, the whole range): disjoint consecutive slices, so that workers never share a domain."""
    if worker is None or count <= 1:
        return lo, hi
    index, size = int(worker.removeprefix("gw")), (hi - lo + 1) // count
    if size < 1:
        raise ValueError(f"SHEMS_TEST_DOMAINS {lo}-{hi}: fewer domains than the {count} test workers")
    return lo + index * size, lo + (index + 1) * size - 1


# one domain per test, not reused before the range is used up: a killed node's endpoints linger in discovery.
# SHEMS_TEST_DOMAINS=LO-HI confines the tests to a range (two suites on one machine never share one); under
# pytest-xdist each worker takes its own slice of it.
_LO, _HI = worker_range(
    *(int(v) for v in os.environ.get("SHEMS_TEST_DOMAINS", "101-230").split("-")),
    os.environ.get("PYTEST_XDIST_WORKER"),
    int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")),
)
_DOMAINS = itertools.count(random.randrange(_HI - _LO + 1))


def next_domain() -> str:
    """The next domain id of this test process's range."""
    return str(_LO + next(_DOMAINS) % (_HI - _LO + 1))


@pytest.fixture()
def ros_env(monkeypatch):
    """A fresh domain for this test, for the spawned nodes and for this process's own rclpy."""
    domain = next_domain()
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.setenv("ROS_DOMAIN_ID", domain)
    env = dict(os.environ, PATH=f"{BIN}:{os.environ['PATH']}")
    return env


@pytest.fixture()
def probe(ros_env):
    """An rclpy node of the test itself, on the test's domain."""
    rclpy.init()
    node = rclpy.create_node("shems_test_probe")
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


#: The plants' discovery_settle in the tests that start nodes themselves, s.
TEST_DISCOVERY_SETTLE = 0.5


class Nodes:
    """Spawned node processes with their output in files; every one is ended by the test."""

    def __init__(self, env, directory: Path):
        self.env, self.dir, self.procs = env, directory, {}

    def start(self, name: str, *ros_args: str, key: str | None = None) -> subprocess.Popen:
        """Start ``shems-<name>``; ``key`` (default ``name``) names it in ``procs`` and its output file."""
        key = key or name
        if name == "plant" and not any(a.startswith("discovery_settle:=") for a in ros_args):
            # a fresh domain holds no namesake: the plant's look for one (3 s by default) would only delay the
            # start; the namesake tests give their own
            ros_args = (*ros_args, "-p", f"discovery_settle:={TEST_DISCOVERY_SETTLE}")
        out = open(self.dir / f"{key}.out", "a")  # noqa: SIM115 (the process writes to it; closed by the OS)
        proc = subprocess.Popen(
            [str(BIN / f"shems-{name}"), "--ros-args", *ros_args],
            env=self.env,
            stdout=out,
            stderr=subprocess.STDOUT,
            text=True,
        )
        self.procs[key] = proc
        return proc

    def output(self, name: str) -> str:
        return (self.dir / f"{name}.out").read_text()

    def stop_all(self):
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in self.procs.values():
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


@pytest.fixture()
def nodes(ros_env, tmp_path):
    n = Nodes(ros_env, tmp_path)
    yield n
    n.stop_all()


def spin_until(node, condition, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        rclpy.spin_once(node, timeout_sec=0.05)
    return condition()


def watch_clock(probe, topic: str = "/clock"):
    """The latest simulation time on /clock, in ns, as a one-element list updated by spinning."""
    from rosgraph_msgs.msg import Clock

    latest = [-1]
    probe.create_subscription(Clock, topic, lambda m: latest.__setitem__(0, m.clock.sec * 10**9 + m.clock.nanosec), 100)
    return latest


def start_seen_run(nodes, probe, recorder_args: tuple[str, ...], plant_args: tuple[str, ...]):
    """Start the plant waiting for the recorder and, once this probe has discovered the plant's /clock, the
    recorder: the run starts only then, so the probe sees /clock from the first step (a short run can end
    before a probe that discovers the plant late sees any of it; seen on a loaded machine). Returns the plant."""
    plant = nodes.start("plant", *plant_args, "-p", "wait_for_recorder:=true")
    others = lambda: [i for i in probe.get_publishers_info_by_topic("/clock") if i.node_name != probe.get_name()]
    assert spin_until(probe, lambda: len(others()) > 0, 60)  # (the probe may publish on /clock itself)
    spin_until(probe, lambda: False, 0.3)  # the match of the probe's subscription follows the discovery
    nodes.start("recorder", *recorder_args)
    return plant


def watch_status(probe, topic: str = "/shems/status") -> list[dict]:
    """Every /shems/status received (decoded JSON), the latched last one first, updated by spinning."""
    from std_msgs.msg import String

    from shems_msgs_py.node import qos_profile

    seen: list[dict] = []
    probe.create_subscription(String, topic, lambda m: seen.append(json.loads(m.data)), qos_profile("/shems/status"))
    return seen
