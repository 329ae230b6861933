"""The three nodes as separate processes on real Fast DDS, against the batch run."""

import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from shems_analysis.report import evaluate  # noqa: E402
from shems_controller.laws import make_law  # noqa: E402
from shems_msgs_py.contract import BODY_ACCEL, DAMPING_CMD, MOUNT_STATE  # noqa: E402
from shems_msgs_py.log import read_log  # noqa: E402
from shems_sim.runner import simulate  # noqa: E402

BIN = Path(sys.executable).parent
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture()
def ros_env():
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(random.randint(120, 230)))
    env["PATH"] = f"{BIN}:{env['PATH']}"
    return env


def _start(env, *args):
    return subprocess.Popen([str(BIN / args[0]), *args[1:]], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _stop(*procs):
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()


def test_lockstep_equals_batch(ros_env, tmp_path, params):
    log = tmp_path / "dist.mcap"
    recorder = _start(ros_env, "shems-recorder", "--ros-args", "-p", f"output:={log}")
    controller = _start(ros_env, "shems-controller", "--ros-args", "-p", "law:=fuzzy3")
    try:
        plant = subprocess.run([str(BIN / "shems-plant"), "--ros-args", "-p", "simulation.duration:=1.5", "-p", "wait_for_recorder:=true"],
                               env=ros_env, capture_output=True, text=True, timeout=120)
        assert plant.returncode == 0, plant.stderr
        recorder.wait(timeout=20)
    finally:
        _stop(recorder, controller)
    short = params.replace(simulation={"duration": 1.5})
    batch_log = tmp_path / "batch.mcap"
    simulate(short, make_law("fuzzy3", 0.0, 2000.0), batch_log)
    dist, batch = read_log(log), read_log(batch_log)
    for topic in (MOUNT_STATE, BODY_ACCEL, DAMPING_CMD):
        steps = [s.step for s in dist.samples[topic]]
        assert sorted(steps) == list(range(1500)), topic  # every step exactly once
    assert dist.run_info["law"]["name"] == "fuzzy3" and dist.run_info["mode"] == "lockstep"
    assert dist.statuses[-1]["state"] == "finished" and dist.statuses[-1]["counters"]["failsafe_steps"] == 0
    e_dist, e_batch = evaluate(log), evaluate(batch_log)
    for name in ("a_wb", "a_wphi", "a_wtheta"):
        assert abs(e_dist.metrics[name].rms - e_batch.metrics[name].rms) <= 1e-9
    ordered = sorted(dist.samples[BODY_ACCEL], key=lambda s: s.step)
    np.testing.assert_array_equal(np.array([s.body for s in ordered]), np.array([s.body for s in batch.samples[BODY_ACCEL]]))


def test_run_distributed_script_prints_the_table(ros_env, tmp_path):
    proc = subprocess.run(["bash", str(ROOT / "launch_scripts/run_distributed.sh"), "--law", "fuzzy9", "--duration", "0.5",
                           "--out", str(tmp_path)], env=ros_env, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    assert "improved SHEMs (Table 2)" in proc.stdout and "a_wb" in proc.stdout
