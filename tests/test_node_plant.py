"""The plant node on its own, with real processes (or, for the divergence handler, in this process): the
periodic status and the step a live change applies from while it waits for a mute controller, what it names
when the recorder is missing, a second plant in the namespace refused (or stopped mid-run), parameter names
and files refused, the ranges of the vehicle parameters."""

import subprocess

import pytest

rclpy = pytest.importorskip("rclpy")

from shems_msgs_py.contract import DAMPING_CMD, MOUNT_STATE, PLANT_NODE
from shems_msgs_py.node import message_class, qos_profile
from shems_plant.plausibility import ENVELOPES
from tests.ros_fixtures import BIN, nodes, probe, ros_env, spin_until, watch_status  # noqa: F401


def _mute_controller(probe):
    """A node named as the controller that subscribes to the mount state and publishes damping commands (so
    the plant's start check passes) and never answers."""
    mute = rclpy.create_node("shems_controller")
    mute.create_subscription(message_class(MOUNT_STATE), MOUNT_STATE, lambda m: None, qos_profile(MOUNT_STATE, False))
    mute.create_publisher(message_class(DAMPING_CMD), DAMPING_CMD, qos_profile(DAMPING_CMD))
    return mute


def _set_parameter(probe, node: str, name: str, value: float):
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    client = probe.create_client(SetParameters, f"{node}/set_parameters")
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()]))
    assert spin_until(probe, future.done, 10)
    return future.result().results[0]


def test_waiting_plant_publishes_status_at_1hz_and_a_live_change_applies_from_the_next_step(nodes, probe):
    """The plant waits start_timeout (8 s) for the mute controller's answer to step 0: a status each second
    meanwhile (before: none for the whole wait). A command_timeout change during that wait is used from
    step 1's wait on, and the parameters_changed status says so (before: step 0, whose wait it was not)."""
    statuses = watch_status(probe)
    mute = _mute_controller(probe)
    try:
        plant = nodes.start("plant", "-p", "start_timeout:=8.0", "-p", "simulation.duration:=0.01")
        assert spin_until(probe, lambda: any(s["state"] == "running" for s in statuses), 40), nodes.output("plant")
        first = next(i for i, s in enumerate(statuses) if s["state"] == "running")
        spin_until(probe, lambda: False, 4.5)
        periodic = statuses[first + 1 :]
        # 1 Hz of wall time: 4 in 4.5 s; 3..6 leaves room for a loaded machine's delays either way
        assert 3 <= len(periodic) <= 6 and all(s["state"] == "running" and s["step"] == 0 for s in periodic), periodic
        assert _set_parameter(probe, "/shems_plant", "command_timeout", 0.05).successful
        changed = lambda: next((s for s in statuses if s.get("event") == "parameters_changed"), None)
        assert spin_until(probe, lambda: changed() is not None, 20), nodes.output("plant")
        assert changed()["applies_from_step"] == 1 and changed()["step"] == 1
        assert changed()["changes"] == {"command_timeout": 0.05}
        assert plant.wait(timeout=60) == 0, nodes.output("plant")
        assert spin_until(probe, lambda: statuses[-1]["state"] == "finished", 10)
        assert statuses[-1]["counters"]["failsafe_steps"] == 10
    finally:
        mute.destroy_node()


def test_missing_recorder_is_named(nodes, probe):
    """wait_for_recorder with a running controller and no recorder: the plant says the recorder is missing
    (before: 'no controller /shems_controller ...'). A best-effort reader of every topic (a live view such as
    the Foxglove bridge, which may lose samples) is no recorder: it started the run before the recorder came."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from shems_msgs_py.contract import BODY_ACCEL, CLOCK, DAMPING_CMD, EXCITATION, STATUS
    from shems_msgs_py.node import message_class

    view = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    for topic in (CLOCK, BODY_ACCEL, EXCITATION, STATUS, DAMPING_CMD):
        probe.create_subscription(message_class(topic), topic, lambda _: None, view, raw=True)
    nodes.start("controller", "-p", "law:=fuzzy3")
    plant = nodes.start("plant", "-p", "wait_for_recorder:=true", "-p", "start_timeout:=6.0")
    assert spin_until(probe, lambda: plant.poll() is not None, 60) and plant.returncode == 1
    out = nodes.output("plant")
    assert "no recorder (wait_for_recorder): no reliable subscriber of /clock" in out and "no controller" not in out, (
        out
    )


def test_second_plant_in_the_namespace_is_refused(nodes, probe):
    """A plant started while another plant is on its topics exits 2 naming it, whatever its node name: the
    guard looks for a process playing the plant's part (issue 22: ``-r __node:=shems_plant2`` took over the
    controller and merged its samples into the first run's log); the first goes on. (The later ones look for
    20 s: under the full suite on 2 cores the default 3 s once did not see the first.)"""
    first = nodes.start("plant", "-p", "start_timeout:=60.0", "-p", "discovery_settle:=1.0", key="first")
    assert spin_until(probe, lambda: (PLANT_NODE, "/") in probe.get_node_names_and_namespaces(), 40)
    # the first has settled (it looks for other plants only in its first discovery_settle s): it is the earlier one
    spin_until(probe, lambda: False, 1.0)
    later = {
        key: nodes.start("plant", "-p", "start_timeout:=60.0", "-p", "discovery_settle:=20.0", *args, key=key)
        for key, args in (("renamed", ("-r", "__node:=shems_plant2")), ("namesake", ()))
    }
    for key, proc in later.items():
        assert proc.wait(timeout=40) == 2, nodes.output(key)
        assert "another plant is on these topics: " in nodes.output(key), nodes.output(key)
    assert first.poll() is None, nodes.output("first")


def test_another_run_on_the_topics_mid_run_stops_the_plant(nodes, probe, params):
    """A plant whose run is on when a complete run_info of another run comes (a plant that did not see this one
    start: too short a discovery_settle) stops, failed with reason "another plant" (exit 1): neither run is
    whole. (The run waits 8 s for the mute controller's answer to step 0; the run_info comes meanwhile.)"""
    import json

    from std_msgs.msg import String

    from tests.test_ros_names import _run_info_document

    mute = _mute_controller(probe)
    try:
        statuses = watch_status(probe)
        plant = nodes.start("plant", "-p", "start_timeout:=8.0", "-p", "command_timeout:=8.0")
        assert spin_until(probe, lambda: any(s.get("state") == "running" for s in statuses), 60)
        other = probe.create_publisher(String, "/shems/run_info", qos_profile("/shems/run_info"))
        other.publish(String(data=json.dumps(_run_info_document(params, "other-run", 10))))
        assert plant.wait(timeout=60) == 1, nodes.output("plant")
        assert spin_until(probe, lambda: statuses[-1].get("state") == "failed", 10)
        assert statuses[-1]["reason"] == "another plant" and statuses[-1]["step"] <= 1, statuses[-1]
        assert "another plant is on these topics: run 'other-run' of node '/x'" in nodes.output("plant")
    finally:
        mute.destroy_node()


def _plant(env, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(BIN / "shems-plant"), "--ros-args", *args], env=env, capture_output=True, text=True, timeout=60
    )


@pytest.mark.parametrize(
    "args,message",
    [
        (("-p", "bogus.param:=5"), "unknown parameter bogus.param"),
        (("-p", "body.mb:=1000.0", "-p", "comand_timeout:=1.0"), "unknown parameters body.mb, comand_timeout"),
    ],
)
def test_unknown_parameter_names_exit_2(ros_env, args, message):
    proc = _plant(ros_env, *args)
    assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr


def test_params_file_with_a_duplicate_key_exits_2(ros_env, tmp_path):
    """rcl keeps the last of two equal keys; the plant refuses the file naming the key and both lines."""
    path = tmp_path / "dup.yaml"
    path.write_text("shems_plant:\n  ros__parameters:\n    body.m_b: 1000.0\n    body.m_b: 1100.0\n")
    proc = _plant(ros_env, "--params-file", str(path))
    assert proc.returncode == 2 and "line 4, column 5: duplicate key 'body.m_b' (first at line 3)" in proc.stderr


def test_params_file_with_an_unknown_name_exits_2(ros_env, tmp_path):
    path = tmp_path / "unknown.yaml"
    path.write_text("shems_plant:\n  ros__parameters:\n    body.m_b: 1000.0\n    tyre.k_tyre: 2.0e5\n")
    proc = _plant(ros_env, "--params-file", str(path))
    assert proc.returncode == 2 and "unknown parameter tyre.k_tyre" in proc.stderr, proc.stderr


def test_vehicle_parameters_have_the_ranges_of_their_envelopes(nodes, probe):
    """Every scalar vehicle parameter's descriptor carries its physical envelope (shems_plant.plausibility) as
    its FloatingPointRange; the arrays carry none (ROS ranges are for numbers)."""
    from rcl_interfaces.srv import DescribeParameters, ListParameters

    nodes.start("plant", "-p", "start_timeout:=60.0")
    lister = probe.create_client(ListParameters, f"/{PLANT_NODE}/list_parameters")
    describer = probe.create_client(DescribeParameters, f"/{PLANT_NODE}/describe_parameters")
    assert lister.wait_for_service(timeout_sec=40.0) and describer.wait_for_service(timeout_sec=10.0)
    listed = lister.call_async(ListParameters.Request())
    assert spin_until(probe, listed.done, 10)
    names = [n for n in listed.result().result.names if n.partition(".")[0] in ENVELOPES]
    described = describer.call_async(DescribeParameters.Request(names=names))
    assert spin_until(probe, described.done, 10)
    ranged = 0
    for d in described.result().descriptors:
        group, _, key = d.name.partition(".")
        envelope = ENVELOPES[group].get(key)
        if envelope is None or d.type != 3:  # 3: double (arrays are 8)
            assert list(d.floating_point_range) == [], d
            continue
        (r,) = d.floating_point_range
        assert (r.from_value, r.to_value) == (envelope.low, envelope.high) and d.read_only, d
        ranged += 1
    assert ranged >= 30  # the scalar quantities of the 10 groups (body.m_b, tyre.k_t, road.speed_kmh, ...)


def test_divergence_ends_the_run_with_a_failed_status_and_exit_3(probe):
    """Unit level, in this process: no parameter set that passes the plant's validation diverges (the Newmark
    average-acceleration step is unconditionally stable for the validated positive-definite matrices), so the
    handler is called with the error the plant raises: a failed status naming step and coordinate, exit 3."""
    from shems_plant.node import EXIT_DIVERGED, PlantNode
    from shems_plant.plant import DivergenceError

    statuses = watch_status(probe)

    class NoStop:
        def __bool__(self) -> bool:
            return False

    node = PlantNode(NoStop())  # type: ignore[arg-type]
    try:
        assert node._diverged(DivergenceError(0, 17, "z_b", "q''")) == EXIT_DIVERGED == 3
        assert spin_until(probe, lambda: any(s["state"] == "failed" for s in statuses), 10)
    finally:
        node.destroy_node()
    failed = next(s for s in statuses if s["state"] == "failed")
    assert failed["reason"] == "diverged" and failed["diverged_step"] == 17 and failed["coordinate"] == "z_b"
    assert failed["quantity"] == "q''" and "diverged at step 17: q'' of z_b" in failed["message"]
