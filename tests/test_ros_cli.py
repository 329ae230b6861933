"""Our nodes through the standard Jazzy ``ros2`` CLI (installed into the venv by CI, see .ci/run)."""

import os
import shutil
import subprocess

import pytest

rclpy = pytest.importorskip("rclpy")

from shems_msgs_py.contract import TOPICS
from tests.ros_fixtures import BIN, nodes, ros_env, spin_until  # noqa: F401

ROS2 = shutil.which("ros2", path=f"{BIN}:{os.environ.get('PATH', '')}")
pytestmark = pytest.mark.skipif(
    ROS2 is None, reason="the ros2 CLI is not installed (CI installs it into the venv, see .ci/run)"
)


@pytest.fixture(autouse=True)
def _no_daemon_left(ros_env):
    """``ros2 param`` / ``ros2 topic`` start the ros2 daemon of the test's domain: stop it afterwards."""
    yield
    subprocess.run([ROS2, "daemon", "stop"], env=ros_env, capture_output=True, timeout=30)


def _ros2(env, *args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    daemonless = ("--no-daemon",) if args[:2] == ("node", "list") else ()  # no daemon left running by a test
    result = subprocess.run([ROS2, *args, *daemonless], env=env, capture_output=True, text=True, timeout=timeout)
    result.text = result.stdout + result.stderr
    return result


def _until(env, check, *args: str, attempts: int = 20) -> subprocess.CompletedProcess:
    """Run ``ros2 args`` until ``check(result)`` (discovery of fresh nodes takes a few seconds)."""
    for _ in range(attempts):
        result = _ros2(env, *args)
        if check(result):
            return result
    return result


def test_ros2_cli_sees_two_cars_their_parameters_and_topics(nodes, ros_env, tmp_path):
    env = dict(ros_env, AMENT_PREFIX_PATH=str(BIN.parent))
    for ns in ("/car1", "/car2"):
        nodes.start("controller", "-r", f"__ns:={ns}", "-p", "law:=fuzzy9", key=f"{ns[1:]}_controller")
        nodes.start("plant", "-r", f"__ns:={ns}", "-p", "simulation.duration:=600.0", key=f"{ns[1:]}_plant")
    expected = {f"{ns}/{n}" for ns in ("/car1", "/car2") for n in ("shems_plant", "shems_controller")}
    listed = _until(env, lambda r: expected <= set(r.stdout.split()), "node", "list")
    assert expected <= set(listed.stdout.split()), listed.stdout + listed.stderr

    # the parameter services are discovered after the node itself: ask until they answer
    described = _until(
        env,
        lambda r: "Parameter name: c_max" in r.stdout,
        "param",
        "describe",
        "/car1/shems_controller",
        "c_max",
        "law",
        "z_scale",
    )
    text = described.stdout
    assert "Parameter name: c_max" in text and "Parameter name: law" in text and "Type: double" in text, described.text
    assert "Type: string" in text and "Min value: 1e-09" in text and "Max value: 1.0" in text, text
    refused = _ros2(env, "param", "set", "/car2/shems_plant", "mode", "realtime")
    assert "Setting parameter failed" in refused.text and "read-only parameter: mode" in refused.text, refused.text
    refused = _ros2(env, "param", "set", "/car2/shems_plant", "simulation.duration", "5.0")
    assert "read-only" in refused.text, refused.text
    accepted = _ros2(env, "param", "set", "/car2/shems_plant", "command_timeout", "0.25")
    assert "Set parameter successful" in accepted.text, accepted.text

    for topic in TOPICS:  # `ros2 topic echo` adapts to the transient-local publishers: the stored history first
        echoed = _ros2(env, "topic", "echo", "--once", f"/car1{topic}", timeout=60)
        assert echoed.returncode == 0 and echoed.stdout.strip(), (topic, echoed.stderr)
    shown = _ros2(env, "interface", "show", "std_msgs/msg/Float64MultiArray")
    assert shown.returncode == 0 and "MultiArrayLayout" in shown.stdout, shown.stderr
