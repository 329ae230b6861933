"""One real-time run of the three node processes, ended by Ctrl-C on all three at once, checked for what issue 22
found: commands counted by reason, the recorder's stamp of a message it cannot decode, no-op parameter loads,
the run id of every law record and the log of an interrupted run."""

import json
import signal

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from shems_analysis.report import evaluate
from shems_msgs_py import cdr
from shems_msgs_py.contract import BODY_ACCEL, DAMPING_CMD, LAW
from shems_msgs_py.log import iter_raw, read_log
from shems_msgs_py.node import qos_profile
from shems_msgs_py.samples import ArrayCodec, DampingCommand
from tests.ros_fixtures import nodes, probe, ros_env, spin_until, start_seen_run, watch_clock  # noqa: F401
from tests.test_node_fuzz import _account


def _set(probe, node: str, values: dict) -> list:
    """Set parameters of ``node`` through its SetParameters service (as ``ros2 param load`` does); the results."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(probe, node)
    assert client.wait_for_services(timeout_sec=30)
    future = client.set_parameters([Parameter(name, value=value) for name, value in values.items()])
    rclpy.spin_until_future_complete(probe, future, timeout_sec=20)
    assert future.done(), node
    return future.result().results


def test_interrupted_realtime_run_counts_every_command_and_its_log_says_interrupted(nodes, probe, tmp_path):
    from std_msgs.msg import Float64MultiArray

    log = tmp_path / "rt.mcap"
    clock = watch_clock(probe)
    nodes.start("controller", "-p", "law:=constant")
    plant = start_seen_run(
        nodes, probe, ("-p", f"output:={log}"), ("-p", "mode:=realtime", "-p", "simulation.duration:=60.0")
    )
    commands = probe.create_publisher(Float64MultiArray, DAMPING_CMD, qos_profile(DAMPING_CMD, False, depth=100))
    body = probe.create_publisher(Float64MultiArray, BODY_ACCEL, qos_profile(BODY_ACCEL))  # (as the plant's)
    assert spin_until(probe, lambda: clock[0] >= 1_000_000_000, 60)
    assert spin_until(probe, lambda: commands.get_subscription_count() >= 2 and body.get_subscription_count(), 30)

    # no-op loads (the values in force; integers for doubles, as `ros2 param load` of a dump may send them)
    for node, values in (
        ("shems_controller", {"law": "constant", "c_max": 2000, "c_min": 0.0}),
        ("shems_plant", {"command_timeout": 0.5, "failsafe_damping": 0}),
    ):
        results = _set(probe, node, values)
        assert all(r.successful for r in results), (node, [r.reason for r in results])

    # commands the plant must count: undecodable, from the future, and well-formed but older than the newest
    sent = {"undecodable": 3, "step from the future": 2, "older than the newest held": 4}
    for _ in range(sent["undecodable"]):
        commands.publish(cdr.encode_string("not an array"))
    for _ in range(sent["step from the future"]):
        commands.publish(DampingCommand(10**6, 1000.0, np.full(4, 500.0)).encode())
    for _ in range(sent["older than the newest held"]):
        commands.publish(DampingCommand(0, 0.0, np.full(4, 500.0)).encode())
    # an array that is not a body sample, whose second value would read as t = 0.25 s
    alien = ArrayCodec((("x", 2),)).encode(np.array([7.0, 0.25]))
    body.publish(alien)
    spin_until(probe, lambda: False, 1.0)

    for proc in nodes.procs.values():  # Ctrl-C in the terminal: SIGINT to all three at once
        proc.send_signal(signal.SIGINT)
    assert plant.wait(timeout=30) == 130, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=30) == 0, nodes.output("recorder")
    assert nodes.procs["controller"].wait(timeout=30) == 0, nodes.output("controller")

    content = read_log(log)
    final = content.statuses[-1]
    # the recorder outlived the plant's final status (it once closed first: "unfinished")
    assert final["state"] == "failed" and final["reason"] == "interrupted", final
    assert evaluate(log).run.state == "interrupted"
    # every command counted by reason (the depth-1 queue of real time replaced most unseen; the stale one was
    # dropped silently)
    assert final["rejected_by_reason"] == {k: sent[k] for k in ("undecodable", "step from the future")}, final
    assert final["dropped_by_reason"].get("older than the newest held") == sent["older than the newest held"]
    counters = final["counters"]
    assert counters["rejected"] == sum(final["rejected_by_reason"].values())
    assert counters["dropped"] == sum(final["dropped_by_reason"].values())
    # the no-op loads published nothing; the one law record (the start) names the run
    records = [json.loads(cdr.decode_string(d)) for t, _, d in iter_raw(log) if t == LAW]
    assert [(r["reason"], r["run_id"]) for r in records] == [("start", content.run_info["run_id"])], records
    assert not [s for s in content.statuses if s.get("event") == "parameters_changed"]
    # the alien array: recorded at the latest time (not at its own 0.25 s) and counted
    (stamp,) = [time_ns for t, time_ns, d in iter_raw(log) if t == BODY_ACCEL and bytes(d) == alien]
    assert stamp >= 500_000_000, stamp  # (sent at 1 s or later; the recorder may lag the probe a little)
    untimed = _account(log)["recorded_at_latest_time"]
    assert [v for k, v in untimed.items() if k.startswith(f"{BODY_ACCEL}: undecodable (wrong length")] == [1], untimed
