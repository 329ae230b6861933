"""Faults of the distributed run with real node processes: a dead controller, a failing node under
run_distributed.sh, parameter files rcl cannot take."""

import subprocess
import time

import pytest

rclpy = pytest.importorskip("rclpy")

from shems_msgs_py.contract import DAMPING_CMD
from shems_msgs_py.log import read_log
from shems_msgs_py.run_info import RECORDER_LOSS
from tests.ros_fixtures import (  # noqa: F401
    BIN,
    ROOT,
    nodes,
    probe,
    ros_env,
    spin_until,
    start_seen_run,
    watch_clock,
    watch_status,
)


def _event(statuses: list[dict], name: str) -> dict | None:
    return next((s for s in statuses if s.get("event") == name), None)


@pytest.mark.parametrize("on_lost", ["failsafe", "stop"])
def test_dead_controller_detected_and_run_completes(nodes, probe, tmp_path, on_lost):
    """SIGKILL the controller at 1 s of a 5 s lockstep run: the plant declares it lost once, goes on with
    fail-safe damping at full speed (or stops), and the plant exits within 30 s of wall time after the kill."""
    log = tmp_path / "dead.mcap"
    clock = watch_clock(probe)
    nodes.start("controller", "-p", "law:=fuzzy9")
    plant_args = ("-p", "simulation.duration:=5.0", "-p", f"on_controller_lost:={on_lost}")
    plant = start_seen_run(nodes, probe, ("-p", f"output:={log}"), plant_args)
    assert spin_until(probe, lambda: clock[0] >= 1_000_000_000, 60)
    nodes.procs["controller"].kill()
    killed = time.monotonic()
    # waiting command_timeout (0.5 s) per step, as before the controller-lost detection, the remaining ~4000
    # steps would take 2000 s. Now: lost after 3 waits (1.5 s; the killed controller is still listed, but its
    # liveliness lease has lapsed), the rest at full speed, then up to a heartbeat period (0.1 s, the nodes'
    # writer profile) for the dead reader's acknowledgement at the end.
    # Measured from the kill to the plant's exit, before the liveliness watch, with the load average at 6 on 2
    # cores: 13.9 and 14.4 s (failsafe), 9.3 and 7.2 s (stop); 30 s leaves twice that (the quiet machine's
    # benchmark, with the watch and the profile: 4.1-4.8 s)
    code = plant.wait(timeout=90)
    assert time.monotonic() - killed < 30.0, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=20) == 0
    content = read_log(log)
    final = next(s for s in reversed(content.statuses) if s.get("state") in ("finished", "failed"))
    counters = final["counters"]
    # SIGKILL can land between the controller's last command reaching the plant and reaching the recorder
    # (reliable delivery dies with the writer): the recorder marks the log with that one loss, and nothing else
    # (seen once in the full suite: the loss record was the last status), and does not wait DRAIN_TIMEOUT for it
    # (the plant said the controller was lost with its liveliness lapsed: a dead writer repairs nothing)
    losses = [s["missing"] for s in content.statuses if s.get("state") == RECORDER_LOSS]
    assert losses in ([], [{DAMPING_CMD: {"steps": 1, "first": final["last_command_step"]}}]), losses
    if losses:
        assert "the dead controller's last command not waited for" in nodes.output("recorder")
    lost = [s for s in content.statuses if s.get("event") == "controller_lost"]
    assert len(lost) == 1 and nodes.output("plant").count("controller lost") == 1 + (on_lost == "stop")
    # a SIGKILLed controller stays listed in the graph until its discovery lease ends (20 s), but its law
    # record's liveliness lease (0.5 s) lapses within about a second: declared lost after controller_lost_after
    # (3) silent waits, or the next one or two if the lapse comes later, not the 2 x 3 of a listed controller
    assert lost[0]["controller_in_graph"] and lost[0]["controller_alive"] == 0, lost[0]
    assert 3 <= lost[0]["missed_steps"] < 6 and lost[0]["step"] > 1000, lost[0]
    if on_lost == "failsafe":
        assert code == 0 and final["state"] == "finished" and counters["steps"] == 5000
        assert counters["commands"] + counters["failsafe_steps"] == 5000
        assert counters["failsafe_steps"] >= 5000 - lost[0]["step"]
        # (the command SIGKILL may take from the log, as above)
        assert counters["commands"] - 1 <= len(content.samples[DAMPING_CMD]) <= counters["commands"]
    else:
        assert code == 1 and final["state"] == "failed" and final["reason"] == "controller lost"
        assert counters["steps"] == lost[0]["step"]


def test_restarted_controller_resumes_lockstep(nodes, probe, tmp_path):
    statuses = watch_status(probe)
    clock = watch_clock(probe)
    nodes.start("controller", "-p", "law:=fuzzy3")
    plant = nodes.start("plant", "-p", "simulation.duration:=60.0")
    assert spin_until(probe, lambda: clock[0] >= 300_000_000, 60)
    nodes.procs["controller"].kill()
    assert spin_until(probe, lambda: _event(statuses, "controller_lost") is not None, 30)
    nodes.start("controller", "-p", "law:=fuzzy3")
    assert spin_until(probe, lambda: _event(statuses, "controller_back") is not None, 60), nodes.output("plant")
    back = _event(statuses, "controller_back")
    assert spin_until(probe, lambda: clock[0] >= back["step"] * 1_000_000 + 500_000_000, 60)  # 500 steps on
    plant.send_signal(2)
    assert plant.wait(timeout=20) == 130
    assert spin_until(probe, lambda: statuses[-1]["state"] == "failed", 10)
    final = statuses[-1]
    assert final["reason"] == "interrupted"
    resumed = final["counters"]["commands"] - back["counters"]["commands"]
    assert resumed >= 450 and final["counters"]["failsafe_steps"] - back["counters"]["failsafe_steps"] <= 1
    assert final["counters"]["steps"] < 60_000  # the run was interrupted in lockstep, not raced to its end


@pytest.mark.parametrize(
    "law_args,failing,message",
    [
        (["--law", "nonsense"], "controller", "unknown law 'nonsense'"),
        (["--params", "/nonexistent/plant.yaml"], "plant", "cannot read parameter file (No such file or directory)"),
    ],
)
def test_run_distributed_fails_fast_with_the_nodes_error(ros_env, tmp_path, law_args, failing, message):
    """The node's error within seconds. A plant that refuses its parameters starts no run: an earlier log at the
    run's path is left as it was (the recorder, started before the plant failed, replaces it only with a message
    to record). (A controller fails once the plant may have started its run, whose log then replaces an earlier
    one: not checked.)"""
    earlier = tmp_path / "fuzzy9_lockstep.mcap"
    earlier.write_bytes(b"an earlier run's log")
    start = time.monotonic()
    proc = subprocess.run(
        [
            "bash",
            str(ROOT / "launch_scripts/run_distributed.sh"),
            "--duration",
            "60",
            *law_args,
            "--out",
            str(tmp_path),
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    elapsed = time.monotonic() - start
    assert proc.returncode == 2, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith(f"run_distributed.sh: {failing} exited with 2: ") and message in last, proc.stderr
    # the node's own start-up (imports, rclpy) is a few seconds; the script adds its 0.1 s poll and the clean stop
    # of the others (SIGTERM), never the plant's 30 s start_timeout. Measured from the node's error to the script's
    # exit on a 2-core machine: 0.7-1.5 s at load 3.7, up to 4.1 s at load 5.8. The old stop with SIGINT, ignored by
    # a node still importing, could not end before its 5 s grace (5.6-6.5 s measured): the bound is that grace
    node_log = (tmp_path / f"{failing}.log").stat().st_mtime
    assert elapsed < 20 and time.time() - node_log < 5.0, (elapsed, time.time() - node_log)
    if failing == "plant":
        assert earlier.read_bytes() == b"an earlier run's log"


@pytest.mark.parametrize(
    "content,message",
    [
        (None, "cannot read"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", "not UTF-8 text"),
        (b"simulation:\n  duration: 2.0\nbody:\n  m_b: 1200.0\n", "not a ROS parameter file"),
        (b"shems_plant: [1, 2\n", "not valid YAML"),
    ],
)
def test_plant_params_file_that_rcl_refuses_exits_2(ros_env, tmp_path, content, message):
    path = tmp_path / "p.yaml"
    if content is not None:
        path.write_bytes(content)
    proc = subprocess.run(
        [str(BIN / "shems-plant"), "--ros-args", "--params-file", str(path)],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
