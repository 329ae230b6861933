"""The nodes' Fast DDS writer profile (``shems_msgs_py/fastdds_writer.xml``): loaded unless the user gives a
profile or another rmw, parsed without an error by Fast DDS, and in force: a writer with two readers that hold
its sample in another process is acknowledged within a few heartbeats of 0.1 s (measured 0.105 s each time;
with a profile of the user's, at Fast DDS's own 3 s period, 1.8-1.9 s: three samples 1.2 s apart cannot all
meet their heartbeat within 1 s)."""

import json
import os
import subprocess
import sys

import pytest

from shems_msgs_py import node as ros_node
from tests.ros_fixtures import ros_env  # noqa: F401

#: The readers' process: two readers of the contract's status (two: a writer with one reader piggybacks a
#: heartbeat on every sample; in the writer's own process Fast DDS acknowledges at once), a line per sample taken.
_READERS = """
import sys
import rclpy
from std_msgs.msg import String
from shems_msgs_py.contract import STATUS
from shems_msgs_py.node import make_executor, qos_profile, spin_for
rclpy.init()
node = rclpy.create_node("profile_readers")
for _ in range(2):
    node.create_subscription(String, STATUS, lambda m: print(m.data, flush=True), qos_profile(STATUS))
executor = make_executor(node)
while True:
    spin_for(executor, 0.05)
"""

#: The writer's process: ``init`` (as every node starts) and a reliable transient-local writer of the status; three
#: samples 1.2 s apart, for each the wall s from both readers having it to the writer having their acknowledgements.
_WRITER = """
import json, subprocess, sys, threading, time
import rclpy
from rclpy.duration import Duration
from std_msgs.msg import String
from shems_msgs_py.contract import STATUS
from shems_msgs_py.node import heartbeat_period, init, qos_profile
init([])
writer = rclpy.create_node("profile_writer")
pub = writer.create_publisher(String, STATUS, qos_profile(STATUS))
readers = subprocess.Popen([sys.executable, "-c", sys.argv[1]], stdout=subprocess.PIPE, text=True)
lines = []
threading.Thread(target=lambda: lines.extend(readers.stdout), daemon=True).start()
deadline = time.monotonic() + 30
while pub.get_subscription_count() < 2 and time.monotonic() < deadline:
    time.sleep(0.05)
waits = []
for i in range(3):
    time.sleep(1.2)
    pub.publish(String(data=str(i)))
    while len(lines) < 2 * (i + 1) and time.monotonic() < deadline:
        time.sleep(0.001)
    start = time.monotonic()
    if not pub.wait_for_all_acked(Duration(seconds=10)):
        break
    waits.append(time.monotonic() - start)
readers.kill()
print(json.dumps({"heartbeat": heartbeat_period(), "waits": waits, "got": len(lines)}))
"""


def _acknowledgement(env: dict) -> tuple[dict, str]:
    proc = subprocess.run(
        [sys.executable, "-c", _WRITER, _READERS], env=env, capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout), proc.stderr


@pytest.mark.parametrize(
    "environment,loaded",
    [
        ({}, True),
        ({"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"}, True),
        ({"FASTDDS_DEFAULT_PROFILES_FILE": "/etc/my_profile.xml"}, False),
        ({"FASTRTPS_DEFAULT_PROFILES_FILE": "/etc/my_profile.xml"}, False),
        ({"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}, False),
    ],
)
def test_profile_loaded_unless_the_user_gives_one_or_another_rmw(monkeypatch, environment, loaded):
    for name in (*ros_node.PROFILE_VARIABLES, "RMW_IMPLEMENTATION"):
        monkeypatch.delenv(name, raising=False)
    for name, value in environment.items():
        monkeypatch.setenv(name, value)
    ros_node.use_writer_profile()
    ours = str(ros_node.WRITER_PROFILE)
    if loaded:
        assert os.environ[ros_node.PROFILE_VARIABLES[0]] == ours
        assert ros_node.heartbeat_period() == ros_node.WRITER_HEARTBEAT_PERIOD
    else:
        expected = dict.fromkeys(ros_node.PROFILE_VARIABLES) | environment  # the user's, as given
        assert {name: os.environ.get(name) for name in expected} == expected
        assert ros_node.heartbeat_period() == ros_node.FASTDDS_HEARTBEAT_PERIOD


@pytest.mark.ros
def test_profile_parses_and_its_heartbeats_bring_the_acknowledgements(ros_env):
    env = {k: v for k, v in ros_env.items() if k not in (*ros_node.PROFILE_VARIABLES, "RMW_IMPLEMENTATION")}
    result, stderr = _acknowledgement(env)
    assert "XMLPARSER" not in stderr and "Error" not in stderr, stderr  # Fast DDS names a profile it cannot parse
    assert result["heartbeat"] == ros_node.WRITER_HEARTBEAT_PERIOD and result["got"] == 6, result
    assert len(result["waits"]) == 3 and max(result["waits"]) <= 1.0, result
