"""Our nodes through the standard Jazzy ``ros2`` CLI (installed into the venv by CI, see .ci/run)."""

import os
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor

import pytest

rclpy = pytest.importorskip("rclpy")

from shems_msgs_py.contract import TOPICS
from tests.ros_fixtures import BIN, nodes, ros_env, spin_until  # noqa: F401

ROS2 = shutil.which("ros2", path=f"{BIN}:{os.environ.get('PATH', '')}")
#: The set-up a user sources (issue 12 item 6): that of the checkout owning the venv the tests run in (ROOT's own,
#: unless a git worktree borrows another checkout's .venv; ros_env.sh finds the venv next to itself)
ROS_ENV_SH = BIN.parent.parent / "launch_scripts" / "ros_env.sh"
pytestmark = pytest.mark.skipif(
    ROS2 is None, reason="the ros2 CLI is not installed (CI installs it into the venv, see .ci/run)"
)


@pytest.fixture(autouse=True)
def _no_daemon_left(ros_env):
    """``ros2 param`` / ``ros2 topic`` start the ros2 daemon of the test's domain: stop it afterwards."""
    yield
    subprocess.run([ROS2, "daemon", "stop"], env=ros_env, capture_output=True, timeout=30)


def _sourced_env(ros_env) -> dict[str, str]:
    """The environment of a clean shell after ``source launch_scripts/ros_env.sh``, with only the test's domain
    variables (and HOME, where ros2 writes its logs) added: nothing set by the test for the ``ros2`` CLI."""
    clean = {"HOME": os.environ["HOME"], "PATH": "/usr/bin:/bin"}
    clean |= {k: ros_env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    dump = subprocess.run(
        ["bash", "-c", f'source "{ROS_ENV_SH}" && env -0'], env=clean, capture_output=True, check=True, timeout=30
    )
    return dict(line.split("=", 1) for line in dump.stdout.decode().split("\0") if "=" in line)


def _ros2(env, *args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    """``ros2 args`` as found on the PATH of ``env`` (the venv's, put there by ros_env.sh)."""
    daemonless = ("--no-daemon",) if args[:2] == ("node", "list") else ()  # no daemon left running by a test
    ros2 = shutil.which("ros2", path=env["PATH"])
    assert ros2 is not None, env["PATH"]
    result = subprocess.run([ros2, *args, *daemonless], env=env, capture_output=True, text=True, timeout=timeout)
    result.text = result.stdout + result.stderr
    return result


def _ros2_at_once(env, *calls: tuple[str, ...], timeout: float = 60) -> list[subprocess.CompletedProcess]:
    """``ros2 args`` for each of ``calls``, all started at once (each CLI process mostly waits for discovery: the
    calls one after the other took most of this module's time), in the order of ``calls``."""
    with ThreadPoolExecutor(len(calls)) as pool:
        return list(pool.map(lambda args: _ros2(env, *args, timeout=timeout), calls))


def _until(env, check, *args: str, attempts: int = 20) -> subprocess.CompletedProcess:
    """Run ``ros2 args`` until ``check(result)`` (discovery of fresh nodes takes a few seconds)."""
    return _until_each(env, check, args, attempts=attempts)[0]


def _until_each(env, check, *calls: tuple[str, ...], attempts: int = 20) -> list[subprocess.CompletedProcess]:
    """Each of ``calls`` as :func:`_until` runs one, all at once: the last result of each, in their order."""
    results: dict[int, subprocess.CompletedProcess] = {}
    pending = list(range(len(calls)))
    for _ in range(attempts):
        for i, result in zip(pending, _ros2_at_once(env, *[calls[i] for i in pending])):
            results[i] = result
        pending = [i for i in pending if not check(results[i])]
        if not pending:
            break
    return [results[i] for i in range(len(calls))]


def test_ros2_cli_sees_two_cars_their_parameters_and_topics(nodes, ros_env, tmp_path):
    env = _sourced_env(ros_env)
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
    refused, refused_duration, accepted = _ros2_at_once(
        env,
        ("param", "set", "/car2/shems_plant", "mode", "realtime"),
        ("param", "set", "/car2/shems_plant", "simulation.duration", "5.0"),
        ("param", "set", "/car2/shems_plant", "command_timeout", "0.25"),
    )
    assert "Setting parameter failed" in refused.text and "read-only parameter: mode" in refused.text, refused.text
    assert "read-only" in refused_duration.text, refused_duration.text
    assert "Set parameter successful" in accepted.text, accepted.text

    # (echo matches our reliable, transient-local publishers; see docs/nodes.md, the ros2 CLI)
    echoes = _ros2_at_once(env, *[("topic", "echo", "--once", f"/car1{topic}") for topic in TOPICS])
    for topic, echoed in zip(TOPICS, echoes):
        assert echoed.returncode == 0 and echoed.stdout.strip(), (topic, echoed.stderr)


def test_ros2_interface_show_in_the_environment_of_ros_env_sh(ros_env):
    """Issue 12 item 6: ``source launch_scripts/ros_env.sh`` alone (no AMENT_PREFIX_PATH of the test's making)
    makes the venv's message packages discoverable to ``ros2 interface show``."""
    env = _sourced_env(ros_env)
    assert "AMENT_PREFIX_PATH" in env and str(BIN.parent) in env["AMENT_PREFIX_PATH"].split(":")
    shown = _ros2(env, "interface", "show", "std_msgs/msg/Float64MultiArray")
    assert shown.returncode == 0 and "MultiArrayLayout" in shown.stdout and "float64[]" in shown.stdout, shown.text
    assert str(BIN) in shown.args[0]  # the venv's ros2, found on the PATH ros_env.sh made


def test_param_set_dump_load_and_params_file_round_trip_for_every_node(nodes, ros_env, tmp_path):
    """Issue 22: ``ros2 param set /shems_controller c_max 1500`` (an integer, as the README shows it) is taken as
    ``-p c_max:=1500`` is; a ``ros2 param dump`` of each node loads back (``ros2 param load``: only the read-only
    parameters are refused, as on every ROS node; the unset c_constant / c_sky stay unset, not the string
    'None') and restarts it (``--params-file``) with the same parameters; after the load, the laws that derive a
    setting still work."""
    import yaml

    env = _sourced_env(ros_env)
    names = {"controller": "/shems_controller", "plant": "/shems_plant", "recorder": "/rec/shems_recorder"}
    args = {
        "controller": (),
        # waits for a recorder in its namespace (there is none): no run, so nothing changes its parameters
        "plant": ("-p", "wait_for_recorder:=true", "-p", "start_timeout:=300.0"),
        "recorder": ("-r", "__ns:=/rec", "-p", f"output:={tmp_path / 'r.mcap'}"),
    }
    for name, extra in args.items():
        nodes.start(name, *extra)
    # the CLI's discovery of a node, or of its parameter services, may lag on a loaded machine: asked again
    found = lambda r: "Node not found" not in r.text and "Wait for service timed out" not in r.text

    changes = (
        ("controller", "c_max", "1500", "Double value is: 1500.0"),
        ("plant", "command_timeout", "1", "Double value is: 1.0"),
    )
    for result in _until_each(env, found, *[("param", "set", names[node], p, value) for node, p, value, _ in changes]):
        assert "Set parameter successful" in result.text, result.text
    shown = _until_each(env, found, *[("param", "get", names[node], p) for node, p, _, _ in changes])
    for (*_, expected), result in zip(changes, shown):
        assert expected in result.text, result.text

    dump_calls = [("param", "dump", name) for name in names.values()]
    dumps = {}
    for node, dumped in zip(names, _until_each(env, found, *dump_calls)):
        dumps[node] = yaml.safe_load(dumped.stdout)
        (tmp_path / f"{node}.yaml").write_text(dumped.stdout)
    loads = _until_each(
        env, found, *[("param", "load", name, str(tmp_path / f"{node}.yaml")) for node, name in names.items()]
    )
    for node, loaded in zip(names, loads):
        lines = [line for line in loaded.text.splitlines() if line.startswith("Set parameter")]
        refused = [line for line in lines if "successful" not in line]
        assert lines and all("read-only" in line for line in refused), loaded.text
        if node == "controller":  # (rclpy's own start_type_description_service is read-only)
            assert [line.split()[2] for line in refused] == ["start_type_description_service"], loaded.text
    assert dumps["controller"]["/shems_controller"]["ros__parameters"]["c_constant"] is None
    for law in ("constant", "skyhook"):
        assert "Set parameter successful" in _until(env, found, "param", "set", names["controller"], "law", law).text
    assert "Parameter not set" in _until(env, found, "param", "get", names["controller"], "c_sky").text

    nodes.stop_all()
    for node, extra in args.items():
        nodes.start(node, *extra, "--params-file", str(tmp_path / f"{node}.yaml"), key=f"{node}_again")
    for node, again in zip(names, _until_each(env, found, *dump_calls)):
        assert yaml.safe_load(again.stdout) == dumps[node], (node, again.text, nodes.output(f"{node}_again"))
