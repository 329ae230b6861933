"""The three nodes as separate processes on real Fast DDS: equivalence with the batch run,
introspection as the ROS tools see it, faults, bad commands, and the shell scripts."""

import json
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from shems_analysis.report import evaluate
from shems_controller.laws import make_law
from shems_msgs_py import cdr
from shems_msgs_py.contract import (
    BODY_ACCEL,
    CLOCK,
    DAMPING_CMD,
    LAW,
    LAW_PARAMETER_NAMES,
    MOUNT_STATE,
    TOPICS,
)
from shems_msgs_py.log import read_log
from shems_msgs_py.samples import DampingCommand, MountState
from shems_sim.runner import simulate
from tests.ros_fixtures import BIN, ROOT, nodes, probe, ros_env, start_seen_run  # noqa: F401
from tests.ros_fixtures import spin_until as _spin_until
from tests.ros_fixtures import watch_clock as _watch_clock


def _batch_figures(params, law: str, duration: float, tmp_path: Path):
    path = tmp_path / f"batch_{law}.mcap"
    simulate(params.replace(simulation={"duration": duration}), make_law(law, 0.0, 2000.0), path)
    return evaluate(path), read_log(path)


def _assert_same_figures(log: Path, reference):
    e = evaluate(log)
    # both weighted from the plant's stationary start, rebuilt from their run_info (not from rest)
    assert not any("start from rest" in w for w in e.warnings + reference.warnings), e.warnings + reference.warnings
    for name in ("a_wb", "a_wphi", "a_wtheta"):
        assert abs(e.metrics[name].rms - reference.metrics[name].rms) <= 1e-9, name


@pytest.mark.parametrize(
    "node,args,message",
    [
        ("plant", ["-p", "simulation.step:=0.0003"], "simulation.step: 0.0003 s does not divide"),
        ("plant", ["-p", "body.m_b:=-3.0"], "body.m_b: -3.0 outside [0.001, 1000000.0]"),
        ("plant", ["-p", "mode:=fast"], "mode: must be 'lockstep' or 'realtime'"),
        ("plant", ["-p", "start_timeout:=-1"], "start_timeout: -1.0 outside [0.0, 86400.0]"),
        ("plant", ["-p", "command_timeout:=0.0"], "command_timeout: 0.0 outside [0.001, 3600.0]"),
        ("plant", ["-p", "on_controller_lost:=retry"], "on_controller_lost: must be 'failsafe' or 'stop'"),
        ("plant", ["-p", "controller_lost_after:=0"], "controller_lost_after: 0 outside [1, "),
        ("plant", ["-p", "wait_for_recorder:=maybe"], "wait_for_recorder: expected true or false"),
        ("controller", ["-p", "law:=fuzzy27"], "unknown law 'fuzzy27'"),
        ("controller", ["-p", "law:=fuzzy9", "-p", "z_scale:=0"], "z_scale: 0.0 outside [1e-09, 1.0]"),
        ("controller", ["-p", "law:=comfort", "-p", "window_damping:=1.5"], "window_damping: 1.5 outside [0.0, 1.0]"),
        ("recorder", ["-p", "output:=/dev/null/run.mcap"], "/dev/null"),
        ("recorder", ["-p", "output:=5"], "output: expected a file path"),
    ],
)
def test_bad_node_parameters_exit_2_with_the_field(ros_env, node, args, message):
    proc = subprocess.run(
        [str(BIN / f"shems-{node}"), "--ros-args", *args], env=ros_env, capture_output=True, text=True, timeout=30
    )
    assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr


def test_bad_params_file_exits_2(ros_env, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("shems_plant:\n  ros__parameters:\n    tyre.k_t: stiff\n")
    proc = subprocess.run(
        [str(BIN / "shems-plant"), "--ros-args", "--params-file", str(path)],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert proc.returncode == 2 and "tyre.k_t: expected a number" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("node", ["plant", "controller", "recorder", "foxglove"])
def test_an_argument_outside_ros_args_exits_2_naming_it(ros_env, node):
    """``shems-plant -p mode:=realtime``, the --ros-args forgotten: once the -p was ignored and the plant ran in
    lockstep; now exit 2 before the node starts, naming the argument."""
    proc = subprocess.run(
        [str(BIN / f"shems-{node}"), "-p", "mode:=realtime"], env=ros_env, capture_output=True, text=True, timeout=30
    )
    assert proc.returncode == 2 and proc.stderr.endswith(
        f"shems-{node}: error: '-p' is not a ROS argument; the node's parameters go after --ros-args "
        "(--ros-args -p NAME:=VALUE)\n"
    ), proc.stderr


@pytest.mark.parametrize("executor", ["events", "single"])
def test_lockstep_equals_batch(nodes, tmp_path, params, executor):
    nodes.env = dict(nodes.env, SHEMS_EXECUTOR=executor)  # rclpy's events executor, or the fallback of Humble
    log = tmp_path / "dist.mcap"
    nodes.start("recorder", "-p", f"output:={log}")
    nodes.start("controller", "-p", "law:=fuzzy3")
    plant = nodes.start("plant", "-p", "simulation.duration:=1.5", "-p", "wait_for_recorder:=true")
    assert plant.wait(timeout=120) == 0, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=20) == 0
    expected = {"events": "executor: EventsExecutor", "single": "executor: SingleThreadedExecutor"}[executor]
    assert expected in nodes.output("plant") and expected in nodes.output("recorder")
    reference, batch = _batch_figures(params, "fuzzy3", 1.5, tmp_path)
    dist = read_log(log)
    for topic in (MOUNT_STATE, BODY_ACCEL, DAMPING_CMD):
        steps = [s.step for s in dist.samples[topic]]
        assert sorted(steps) == list(range(1500)), topic  # every step exactly once
    assert dist.counts[CLOCK] == 1500
    assert dist.run_info["law"]["name"] == "fuzzy3" and dist.run_info["mode"] == "lockstep"
    assert dist.run_info["law"]["settings"]["z_scale"] == pytest.approx(1.8e-3)
    assert dist.statuses[-1]["state"] == "finished" and dist.statuses[-1]["counters"]["failsafe_steps"] == 0
    _assert_same_figures(log, reference)
    ordered = sorted(dist.samples[BODY_ACCEL], key=lambda s: s.step)
    np.testing.assert_array_equal([s.body for s in ordered], [s.body for s in batch.samples[BODY_ACCEL]])


#: a speed at which the tuned comfort law damps the front and rear pairs apart (90 km/h: the front pair on its ramp
#: out of its window, 293 N s/m; the rear pair past its window, at c_max)
SPEED_APART = 90.0


def test_lockstep_comfort_reads_the_speed_from_run_info_and_equals_batch(nodes, tmp_path, params):
    """The comfort law's inputs from the plant (the vehicle speed and the mount layout, in run_info) reach the
    controller node: at a speed whose schedule values differ from the default speed's and between the front and
    rear pairs, every command is those values, and the run equals the batch run number for number."""
    speed = SPEED_APART
    law = make_law("comfort", 0.0, 2000.0)
    law.bind_run(params.replace(road={"speed_kmh": speed}).to_dict())
    expected = law(MountState(0, 0.0, np.zeros(4), np.zeros(4), np.zeros(4)))
    assert expected[0] != expected[1]  # the pairs differ here: the layout reached the law, not a trivial pass
    law.bind_run(params.to_dict())
    assert not np.array_equal(expected, law(MountState(0, 0.0, np.zeros(4), np.zeros(4), np.zeros(4))))
    log = tmp_path / "dist.mcap"
    nodes.start("recorder", "-p", f"output:={log}")
    nodes.start("controller", "-p", "law:=comfort")
    plant = nodes.start(
        "plant", "-p", "simulation.duration:=0.5", "-p", f"road.speed_kmh:={speed}", "-p", "wait_for_recorder:=true"
    )
    assert plant.wait(timeout=120) == 0, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=20) == 0
    dist = read_log(log)
    commands = sorted(dist.samples[DAMPING_CMD], key=lambda s: s.step)
    assert [c.step for c in commands] == list(range(500))
    np.testing.assert_array_equal([c.c_semi for c in commands], np.tile(expected, (500, 1)))
    assert dist.statuses[-1]["counters"]["failsafe_steps"] == 0
    batch_log = tmp_path / "batch.mcap"
    p = params.replace(road={"speed_kmh": speed}, simulation={"duration": 0.5})
    simulate(p, make_law("comfort", 0.0, 2000.0), batch_log)
    _assert_same_figures(log, evaluate(batch_log))
    ordered = sorted(dist.samples[BODY_ACCEL], key=lambda s: s.step)
    np.testing.assert_array_equal([s.body for s in ordered], [s.body for s in read_log(batch_log).samples[BODY_ACCEL]])


def _parameter_client(probe, node: str, service: str, srv_type):
    client = probe.create_client(srv_type, f"/{node}/{service}")
    assert client.wait_for_service(timeout_sec=20), f"{node}/{service}"
    return client


def _call(probe, client, request):
    future = client.call_async(request)
    rclpy.spin_until_future_complete(probe, future, timeout_sec=10)
    assert future.done()
    return future.result()


def test_introspection_graph_and_parameters(nodes, probe, tmp_path):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters

    nodes.start("recorder", "-p", f"output:={tmp_path / 'i.mcap'}")
    nodes.start("controller", "-p", "law:=fuzzy9")
    # a long run that the test ends itself; start_timeout keeps the plant waiting for the controller
    params_file = tmp_path / "plant.yaml"  # the standard ROS layout
    params_file.write_text("shems_plant:\n  ros__parameters:\n    road.road_class: D\n    simulation.duration: 60\n")
    nodes.start("plant", "--params-file", str(params_file), "-p", "wait_for_recorder:=true")
    names = {"shems_plant", "shems_controller", "shems_recorder"}
    assert _spin_until(probe, lambda: names <= set(probe.get_node_names()), 30)
    assert _spin_until(probe, lambda: all(probe.count_publishers(t) >= 1 for t in TOPICS), 30)
    types = dict(probe.get_topic_names_and_types())
    for topic, (type_name, _qos) in TOPICS.items():
        assert types[topic] == [type_name], topic
    # discovery of each endpoint arrives on its own: wait for the whole graph, then check it exactly
    expected = {
        MOUNT_STATE: (1, 2),  # plant; controller, recorder
        DAMPING_CMD: (1, 2),  # controller; plant, recorder
    }

    def graph():
        return {t: (probe.count_publishers(t), probe.count_subscribers(t)) for t in expected}

    _spin_until(probe, lambda: graph() == expected, 30)
    assert graph() == expected
    assert probe.count_subscribers(CLOCK) >= 1

    listed = _call(
        probe, _parameter_client(probe, "shems_plant", "list_parameters", ListParameters), ListParameters.Request()
    )
    assert {"body.m_b", "mounts.x", "road.road_class", "simulation.duration", "mode", "command_timeout"} <= set(
        listed.result.names
    )
    got = _call(
        probe,
        _parameter_client(probe, "shems_plant", "get_parameters", GetParameters),
        GetParameters.Request(names=["suspension.k_sf", "mounts.y", "road.road_class"]),
    )
    assert got.values[0].double_value == 28000.0 and list(got.values[1].double_array_value) == [
        0.25,
        0.25,
        -0.25,
        -0.25,
    ]
    assert got.values[2].string_value == "D"

    controller_params = _call(
        probe, _parameter_client(probe, "shems_controller", "list_parameters", ListParameters), ListParameters.Request()
    )
    assert set(LAW_PARAMETER_NAMES) <= set(controller_params.result.names)
    setter = _parameter_client(probe, "shems_controller", "set_parameters", SetParameters)

    def set_law(value):
        p = Parameter(name="law", value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value))
        return _call(probe, setter, SetParameters.Request(parameters=[p])).results[0]

    refused = set_law("fuzzy27")
    assert not refused.successful and "unknown law" in refused.reason
    assert set_law("skyhook").successful
    law_now = _call(
        probe,
        _parameter_client(probe, "shems_controller", "get_parameters", GetParameters),
        GetParameters.Request(names=["law"]),
    )
    assert law_now.values[0].string_value == "skyhook"
    recorder = _call(
        probe,
        _parameter_client(probe, "shems_recorder", "get_parameters", GetParameters),
        GetParameters.Request(names=["output"]),
    )
    assert recorder.values[0].string_value.endswith("i.mcap")


def test_bad_commands_rejected_counted_and_harmless(nodes, probe, tmp_path, params):
    from std_msgs.msg import Float64MultiArray

    from shems_msgs_py.node import qos_profile

    log = tmp_path / "bad.mcap"
    clock = _watch_clock(probe)
    publisher = probe.create_publisher(Float64MultiArray, DAMPING_CMD, qos_profile(DAMPING_CMD))
    nodes.start("controller", "-p", "law:=fuzzy9")
    plant = start_seen_run(nodes, probe, ("-p", f"output:={log}"), ("-p", "simulation.duration:=2.0"))
    assert _spin_until(probe, lambda: clock[0] >= 0, 60)
    sent = 0
    while plant.poll() is None and sent < 60:
        k = max(clock[0], 0) // 1_000_000
        bad = [
            MountState(k, 0.0, np.zeros(4), np.zeros(4), np.zeros(4)).encode(),  # wrong length and layout
            DampingCommand(k, 0.0, np.array([1.0, np.nan, 1.0, 1.0])).encode(),  # NaN
            DampingCommand(k, 0.0, np.array([1.0, np.inf, 1.0, 1.0])).encode(),  # inf
            DampingCommand(k, 0.0, np.array([-5.0, 1.0, 1.0, 1.0])).encode(),  # negative
            DampingCommand(k, 0.0, np.array([9000.0, 1.0, 1.0, 1.0])).encode(),  # above c_semi_max
            DampingCommand(k + 500, 0.0, np.full(4, 100.0)).encode(),  # from the future
            DampingCommand(max(k - 50, 0), 0.0, np.full(4, 100.0)).encode() if k >= 50 else None,  # from the past
            cdr.encode_string("not an array"),  # not a Float64MultiArray at all
            DampingCommand(-3, 0.0, np.full(4, 100.0)).encode(),  # a negative step (no time for the recorder)
            DampingCommand.codec.encode(np.array([np.inf, 0.0, 1.0, 1.0, 1.0, 1.0])),  # an infinite step
        ]
        for data in filter(None, bad):
            publisher.publish(data)
            sent += 1
        rclpy.spin_once(probe, timeout_sec=0.02)
    assert plant.wait(timeout=120) == 0
    assert nodes.procs["recorder"].wait(timeout=20) == 0
    content = read_log(log)
    final = content.statuses[-1]
    assert final["counters"]["rejected"] >= 50 and final["counters"]["failsafe_steps"] == 0
    assert "rejected" in nodes.output("plant")
    reference, _ = _batch_figures(params, "fuzzy9", 2.0, tmp_path)
    _assert_same_figures(log, reference)


def test_recorder_sigkill_keeps_chunks_sigint_closes_indexed(nodes, probe, tmp_path):
    from mcap.reader import make_reader

    clock = _watch_clock(probe)
    killed_log, stopped_log = tmp_path / "killed.mcap", tmp_path / "stopped.mcap"
    killed = nodes.start("recorder", "-p", f"output:={killed_log}")
    nodes.start("controller", "-p", "law:=passive")
    plant = nodes.start("plant", "-p", "simulation.duration:=30.0", "-p", "wait_for_recorder:=true")
    assert _spin_until(probe, lambda: clock[0] >= 2_000_000_000, 60)
    killed.kill()
    killed.wait()
    at_kill = clock[0] // 1_000_000
    stopped = nodes.start("recorder", "-p", f"output:={stopped_log}")
    # (the killed recorder's reader lingers in discovery until its lease ends, so wait for data instead)
    assert _spin_until(probe, lambda: stopped_log.exists() and stopped_log.stat().st_size > 200_000, 60)
    stopped.send_signal(signal.SIGINT)
    assert stopped.wait(timeout=20) == 0
    plant.send_signal(signal.SIGINT)
    plant.wait(timeout=20)

    proc = subprocess.run([str(BIN / "shems-rms"), str(killed_log), "--json"], capture_output=True, text=True)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert "truncated" in proc.stderr
    row = json.loads(proc.stdout)[0]
    assert row["duration_s"] >= at_kill / 1000 - 1.0  # at most ~1 s lost (64 kB chunks hold ~0.1 s)
    with open(stopped_log, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.chunk_indexes and summary.statistics.message_count > 0
    assert read_log(stopped_log).complete


def test_realtime_mode_records_command_ages(nodes, tmp_path):
    log = tmp_path / "rt.mcap"
    nodes.start("recorder", "-p", f"output:={log}")
    nodes.start("controller", "-p", "law:=fuzzy9")
    plant = nodes.start(
        "plant", "-p", "mode:=realtime", "-p", "simulation.duration:=2.0", "-p", "wait_for_recorder:=true"
    )
    assert plant.wait(timeout=60) == 0, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=20) == 0
    final = read_log(log).statuses[-1]
    ages = {int(k): v for k, v in final["command_age_steps"].items()}
    assert final["mode"] == "realtime" and final["counters"]["steps"] == 2000
    assert sum(ages.values()) == final["counters"]["commands"] > 1000
    assert min(ages) >= 0  # a command never answers a step the plant has not published


def test_realtime_overrun_is_logged_counted_and_marked(nodes, tmp_path):
    """A control period the plant cannot hold in real time (0.1 ms: its four publishes alone take longer): the
    plant says so once in its log, counts the late steps and the worst lag in its status, and shems-rms marks
    the run."""
    log = tmp_path / "late.mcap"
    nodes.start("recorder", "-p", f"output:={log}")
    nodes.start("controller", "-p", "law:=fuzzy9")
    plant = nodes.start(
        "plant",
        "-p",
        "mode:=realtime",
        "-p",
        "simulation.duration:=0.3",
        "-p",
        "simulation.control_period:=0.0001",
        "-p",
        "simulation.step:=0.0001",
        "-p",
        "wait_for_recorder:=true",
    )
    assert plant.wait(timeout=120) == 0, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=30) == 0
    assert nodes.output("plant").count("real time not held") == 1, nodes.output("plant")
    final = read_log(log).statuses[-1]
    assert final["state"] == "finished" and final["counters"]["steps"] == 3000
    assert 0 < final["counters"]["late_steps"] <= 3000 and final["max_lag_s"] > final["lag_tolerance_s"] == 0.01
    marks = evaluate(log).run.marks
    assert any(m.startswith(f"real time not held: {final['counters']['late_steps']} steps") for m in marks), marks


def test_compare_laws_script_prints_table3(ros_env, tmp_path):
    proc = subprocess.run(
        ["bash", str(ROOT / "launch_scripts/compare_laws.sh"), "--duration", "0.5", "--out", str(tmp_path)],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr + proc.stdout
    lines = [line.split("  ")[0] for line in proc.stdout.splitlines()]
    assert lines[2:8] == [
        "SHEMs[11] (Table 1)",
        "Improved SHEMs (Table 2)",
        "Decrease (%)",
        "PHEMs (passive)",
        "Decrease vs passive, Table 1 (%)",
        "Decrease vs passive, Table 2 (%)",
    ], proc.stdout
    assert (tmp_path / "table3.txt").read_text() in proc.stdout
    assert (tmp_path / "rms_bars.png").stat().st_size > 10_000
    assert {p.name for p in tmp_path.glob("*.mcap")} == {
        "passive_lockstep.mcap",
        "fuzzy3_lockstep.mcap",
        "fuzzy9_lockstep.mcap",
    }


def test_run_distributed_interrupted_leaves_a_readable_log(ros_env, tmp_path):
    proc = subprocess.Popen(
        [
            "bash",
            str(ROOT / "launch_scripts/run_distributed.sh"),
            "--law",
            "passive",
            "--duration",
            "120",
            "--out",
            str(tmp_path),
        ],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    log = tmp_path / "passive_lockstep.mcap"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (log.exists() and log.stat().st_size > 300_000):
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)  # what Ctrl-C sends
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 130, out
    content = read_log(log)
    assert content.complete and len(content.samples[BODY_ACCEL]) > 500
    leftovers = subprocess.run(["pgrep", "-f", f"output:={log}"], capture_output=True, text=True).stdout
    assert leftovers == ""  # nothing it started is still running


def test_run_distributed_whose_reader_goes_away_runs_on_and_keeps_every_log(ros_env, tmp_path):
    """``run_distributed.sh | head -1``: the reader of its standard output goes away after the first line. The run
    goes on to its end, the plant's log (which reaches the terminal through tee) is whole, and the script ends
    quietly with 1, as the commands do."""
    proc = subprocess.Popen(
        ["bash", str(ROOT / "launch_scripts/run_distributed.sh"), "--law", "passive", "--duration", "0.3"]
        + ["--out", str(tmp_path)],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    bound = threading.Timer(120, proc.kill)  # the read of the first line is bounded too
    bound.start()
    try:
        first = proc.stdout.readline()
        proc.stdout.close()
        _, err = proc.communicate(timeout=120)
    finally:
        bound.cancel()
        proc.kill()
    assert first.startswith(f"domain {ros_env['ROS_DOMAIN_ID']}, ") and proc.returncode == 1 and err == "", err
    assert "finished: {'steps': 300, 'commands': 300," in (tmp_path / "plant.log").read_text()
    content = read_log(tmp_path / "passive_lockstep.mcap")
    assert content.complete and sorted(s.step for s in content.samples[BODY_ACCEL]) == list(range(300))


def test_run_distributed_namespace_runs_beside_another_car_and_refuses_a_taken_one(nodes, probe, ros_env, tmp_path):
    """``--namespace NS`` in a domain given by ROS_DOMAIN_ID: a namespace that already has a shems node is
    refused (exit 2, naming it); another one runs beside it, its topics under /NS/shems/..., its log and node
    logs under OUT/NS/."""
    nodes.start("controller", "-r", "__ns:=/car7", "-p", "law:=passive")  # another car's node in this domain
    # the other car is in the graph before the script looks (a loaded machine takes seconds to start a node)
    listed = lambda: ("shems_controller", "/car7") in probe.get_node_names_and_namespaces()
    assert _spin_until(probe, listed, 60), nodes.output("controller")
    script = ["bash", str(ROOT / "launch_scripts/run_distributed.sh"), "--law", "fuzzy3", "--duration", "0.3"]
    taken = subprocess.run(
        # (a look of up to 20 s, over as soon as the other car is seen: 3 s once missed it under the full suite)
        [*script, "--namespace", "car7", "--discovery", "20", "--out", str(tmp_path / "car7")],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert taken.returncode == 2 and "already runs /car7/shems_controller" in taken.stderr, taken.stderr
    assert not (tmp_path / "car7").exists()  # refused before any node was started
    proc = subprocess.run(
        [*script, "--namespace", "/car8", "--out", str(tmp_path)],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 0, proc.stderr + proc.stdout
    assert "namespace /car8" in proc.stdout and "SHEMs[11] (Table 1)" in proc.stdout
    # the car's own directory: a second car with the same --out writes beside it, never over it
    assert {p.name for p in (tmp_path / "car8").iterdir()} == {
        "fuzzy3_lockstep.mcap",
        "plant.log",
        "controller.log",
        "recorder.log",
    }
    log = tmp_path / "car8" / "fuzzy3_lockstep.mcap"
    content = read_log(log)
    assert content.run_info["node"] == "/car8/shems_plant" and content.run_info["law"]["name"] == "fuzzy3"
    assert set(content.run_info["topics"].values()) == {"/car8" + t for t in TOPICS if t != LAW}
    assert sorted(s.step for s in content.samples[BODY_ACCEL]) == list(range(300))


def test_sigint_in_lockstep_is_no_failsafe_step(nodes, probe, tmp_path):
    """Ctrl-C of the plant mid-run in lockstep: the log's final status says interrupted, and no status counts a
    fail-safe step (the signal interrupts the wait for a command, which is then no missed command)."""
    log = tmp_path / "sigint.mcap"
    clock = _watch_clock(probe)
    nodes.start("controller", "-p", "law:=fuzzy3")
    plant = start_seen_run(nodes, probe, ("-p", f"output:={log}"), ("-p", "simulation.duration:=60.0"))
    assert _spin_until(probe, lambda: clock[0] >= 1_000_000_000, 60)
    plant.send_signal(signal.SIGINT)
    assert plant.wait(timeout=20) == 130, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=30) == 0
    content = read_log(log)
    final = content.statuses[-1]
    assert final["state"] == "failed" and final["reason"] == "interrupted", final
    assert [s["counters"]["failsafe_steps"] for s in content.statuses] == [0] * len(content.statuses)
    assert final["counters"]["commands"] == final["counters"]["steps"] >= 1000
    assert "fail-safe" not in nodes.output("plant")
