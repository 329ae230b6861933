"""Lockstep throughput against a raw DDS ping-pong of the same message sizes, and the real-time mode's
command age distribution at 1 kHz. Both sides are rclpy processes on this machine, in one run."""

import json
import os
import random
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from std_msgs.msg import Float64MultiArray, String

from shems_msgs_py import cdr
from shems_msgs_py.contract import STATUS
from shems_msgs_py.node import qos_profile
from shems_msgs_py.samples import DampingCommand, MountState

BIN = Path(sys.executable).parent
PING, PONG = "/bench/ping", "/bench/pong"
QOS = qos_profile("/shems/mount_state")


def pong() -> None:
    """Echo process: answers every ping with a damping-command-sized message."""
    rclpy.init()
    node = rclpy.create_node("bench_pong")
    publisher = node.create_publisher(Float64MultiArray, PONG, QOS)
    reply = DampingCommand(0, 0.0, np.zeros(4)).encode()
    node.create_subscription(Float64MultiArray, PING, lambda data: publisher.publish(reply), QOS, raw=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


def ping_rate(rounds: int) -> float:
    """Round trips per second, each one mount-state-sized message out and one command back."""
    node = rclpy.create_node("bench_ping")
    got = []
    publisher = node.create_publisher(Float64MultiArray, PING, QOS)
    node.create_subscription(Float64MultiArray, PONG, lambda data: got.append(1), QOS, raw=True)
    message = MountState(0, 0.0, np.zeros(4), np.zeros(4), np.zeros(4)).encode()
    while publisher.get_subscription_count() == 0 or node.count_publishers(PONG) == 0:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.5)
    start = time.perf_counter()
    for i in range(rounds):
        publisher.publish(message)
        while len(got) <= i:
            rclpy.spin_once(node, timeout_sec=0.05)
    rate = rounds / (time.perf_counter() - start)
    node.destroy_node()
    return rate


def plant_run(env: dict, mode: str, duration: float) -> dict:
    """Final status of a plant run against a fuzzy9 controller (no recorder)."""
    controller = subprocess.Popen([str(BIN / "shems-controller"), "--ros-args", "-p", "law:=fuzzy9"], env=env,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        node = rclpy.create_node("bench_status")
        statuses = []
        node.create_subscription(String, STATUS, lambda m: statuses.append(json.loads(m.data)), qos_profile(STATUS))
        plant = subprocess.Popen([str(BIN / "shems-plant"), "--ros-args", "-p", f"mode:={mode}",
                                  "-p", f"simulation.duration:={duration}"], env=env,
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        while plant.poll() is None or not statuses or statuses[-1]["state"] != "finished":
            rclpy.spin_once(node, timeout_sec=0.05)
            if plant.poll() not in (None, 0):
                raise RuntimeError(f"plant exited with {plant.returncode}")
        node.destroy_node()
        return statuses[-1]
    finally:
        controller.terminate()
        controller.wait()


def main() -> None:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(random.randint(101, 230)))
    os.environ.update(env)
    rclpy.init()
    echo = subprocess.Popen([sys.executable, __file__, "pong"], env=env)
    try:
        rate = ping_rate(5000)
    finally:
        echo.terminate()
        echo.wait()
    lockstep = plant_run(env, "lockstep", 5.0)
    steps_per_s = lockstep["counters"]["steps"] / lockstep["wall_s"]
    print(f"raw DDS ping-pong (rclpy, {len(MountState.codec._prefix)}+ byte messages): {rate:.0f} round trips/s")
    print(f"lockstep plant + fuzzy9 controller: {steps_per_s:.0f} steps/s -> {100 * steps_per_s / rate:.0f} % of ping-pong "
          f"(fail-safe steps: {lockstep['counters']['failsafe_steps']})")
    realtime = plant_run(env, "realtime", 5.0)
    ages = {int(k): v for k, v in realtime["command_age_steps"].items()}
    sample = np.repeat(list(ages), list(ages.values()))
    p50, p90, p99 = np.percentile(sample, [50, 90, 99])
    print(f"real-time mode at 1 kHz, 5 s: command age (steps of 1 ms) 0: {100 * np.mean(sample == 0):.1f} %, "
          f"<= 1: {100 * np.mean(sample <= 1):.1f} %, median {p50:.0f}, p90 {p90:.0f}, p99 {p99:.0f}, max {sample.max()}; "
          f"fail-safe steps {realtime['counters']['failsafe_steps']}, wall {realtime['wall_s']:.2f} s")
    rclpy.shutdown()


if __name__ == "__main__":
    pong() if sys.argv[1:] == ["pong"] else main()
