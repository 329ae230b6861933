"""Lockstep throughput against a raw DDS ping-pong of the same message sizes, and the real-time mode's
command age distribution at 1 kHz. Both sides are rclpy processes on this machine, in one run.

Four rates, from the bare round trip to the full lockstep, so that the cost of each layer shows:

1. raw ping-pong: one mount-state-sized message out, one command-sized message back, no work;
2. contract ping-pong: the same, plus what the contract asks of every step without any science: the
   state encoded and decoded, the command encoded and decoded, and /clock, /shems/body_accel and
   /shems/excitation published after the state (as the plant does);
3. lockstep with the passive law (the plant's science with a step map that never changes);
4. lockstep with fuzzy9 (the paper's law: the fuzzy engine, and a new step map every period).

Every process uses the executor the nodes use (``shems_msgs_py.node.make_executor``). The machine is
shared and its speed drifts within seconds, so the four alternate ``ROUNDS`` times and the medians
are compared.
"""

import json
import os
import random
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, String

from shems_msgs_py import cdr
from shems_msgs_py.contract import STATUS
from shems_msgs_py.node import init as ros_init
from shems_msgs_py.node import make_executor, qos_profile
from shems_msgs_py.samples import BodyAccel, DampingCommand, ExcitationSample, MountState

BIN = Path(sys.executable).parent
ROUNDS = 3
PING_ROUNDS = 4000
# publishers as in the contract; subscriptions volatile as the controller's and the plant's (a
# transient-local one would replay the previous round's replies to the next round's ping node)
QOS = qos_profile("/shems/mount_state")
SUB_QOS = qos_profile("/shems/mount_state", late_joiner=False)


def _state(k: int) -> MountState:
    return MountState(k, 1e-3 * k, np.zeros(4), np.zeros(4), np.zeros(4))


def pong() -> None:
    """Echo process, until SIGTERM: /bench/raw/ping gets a fixed reply, /bench/contract/ping a decoded
    state answered by an encoded command."""
    stop = ros_init(None)
    node = rclpy.create_node("bench_pong")
    raw = node.create_publisher(Float64MultiArray, "/bench/raw/pong", QOS)
    contract = node.create_publisher(Float64MultiArray, "/bench/contract/pong", QOS)
    reply = DampingCommand(0, 0.0, np.zeros(4)).encode()

    def answer(data: bytes) -> None:
        state = MountState.decode(data)
        contract.publish(DampingCommand(state.step, state.t, np.zeros(4)).encode())

    node.create_subscription(Float64MultiArray, "/bench/raw/ping", lambda data: raw.publish(reply), SUB_QOS, raw=True)
    node.create_subscription(Float64MultiArray, "/bench/contract/ping", answer, SUB_QOS, raw=True)
    executor = make_executor(node)
    while not stop:
        executor.spin_once(timeout_sec=0.1)


def ping_rate(kind: str, rounds: int) -> float:
    """Round trips per second of the ``raw`` or the ``contract`` ping-pong."""
    node = rclpy.create_node(f"bench_ping_{kind}")
    got: list = []
    contract = kind == "contract"
    decode = DampingCommand.decode if contract else len
    publisher = node.create_publisher(Float64MultiArray, f"/bench/{kind}/ping", QOS)
    node.create_subscription(
        Float64MultiArray, f"/bench/{kind}/pong", lambda data: got.append(decode(data)), SUB_QOS, raw=True
    )
    # the three other per-step publishers exist in both kinds (the same entities); only the contract uses them
    clock = node.create_publisher(Clock, f"/bench/{kind}/clock", QOS)
    body = node.create_publisher(Float64MultiArray, f"/bench/{kind}/body_accel", QOS)
    excitation = node.create_publisher(Float64MultiArray, f"/bench/{kind}/excitation", QOS)
    executor = make_executor(node)
    while publisher.get_subscription_count() == 0 or node.count_publishers(f"/bench/{kind}/pong") == 0:
        executor.spin_once(timeout_sec=0.05)
    time.sleep(0.5)
    fixed = _state(0).encode()
    start = time.perf_counter()
    for k in range(rounds):
        if contract:
            publisher.publish(_state(k).encode())
            clock.publish(cdr.encode_clock(k * 1_000_000))
            body.publish(BodyAccel(k, 1e-3 * k, np.zeros(3), np.zeros(3)).encode())
            excitation.publish(ExcitationSample(k, 1e-3 * k, np.zeros(4), np.zeros(3)).encode())
        else:
            publisher.publish(fixed)
        while len(got) <= k:
            executor.spin_once(timeout_sec=0.05)
    rate = rounds / (time.perf_counter() - start)
    executor.remove_node(node)
    node.destroy_node()
    return rate


def plant_run(env: dict, mode: str, duration: float, law: str = "fuzzy9") -> dict:
    """Final status of a plant run against a controller with ``law`` (no recorder)."""
    controller = subprocess.Popen(
        [str(BIN / "shems-controller"), "--ros-args", "-p", f"law:={law}"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        node = rclpy.create_node("bench_status")
        statuses = []
        node.create_subscription(String, STATUS, lambda m: statuses.append(json.loads(m.data)), qos_profile(STATUS))
        plant = subprocess.Popen(
            [str(BIN / "shems-plant"), "--ros-args", "-p", f"mode:={mode}", "-p", f"simulation.duration:={duration}"],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        while plant.poll() is None or not statuses or statuses[-1]["state"] != "finished":
            rclpy.spin_once(node, timeout_sec=0.05)
            if plant.poll() not in (None, 0):
                raise RuntimeError(f"plant exited with {plant.returncode}")
        node.destroy_node()
        return statuses[-1]
    finally:
        controller.terminate()
        controller.wait()


def steps_per_second(status: dict) -> float:
    if status["counters"]["failsafe_steps"]:
        raise RuntimeError(f"lockstep run had fail-safe steps: {status['counters']}")
    return status["counters"]["steps"] / status["wall_s"]


def main() -> None:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(random.randint(101, 230)))
    os.environ.update(env)
    rclpy.init()
    names = ("raw ping-pong", "contract ping-pong", "lockstep passive", "lockstep fuzzy9")
    rates: dict[str, list[float]] = {name: [] for name in names}
    echo = subprocess.Popen([sys.executable, __file__, "pong"], env=env, stderr=subprocess.DEVNULL)
    try:
        for _ in range(ROUNDS):
            rates["raw ping-pong"].append(ping_rate("raw", PING_ROUNDS))
            rates["contract ping-pong"].append(ping_rate("contract", PING_ROUNDS))
            for law in ("passive", "fuzzy9"):
                rates[f"lockstep {law}"].append(steps_per_second(plant_run(env, "lockstep", 4.0, law)))
    finally:
        echo.terminate()
        echo.wait()
    median = {name: float(np.median(values)) for name, values in rates.items()}
    probe = rclpy.create_node("bench_probe")
    print(
        f"executor {type(make_executor(probe)).__name__}; medians of {ROUNDS} alternating rounds; "
        f"messages of {len(_state(0).encode())} and {len(DampingCommand(0, 0.0, np.zeros(4)).encode())} bytes"
    )
    base = median["raw ping-pong"]
    for name in names:
        rounds = ", ".join(f"{r:.0f}" for r in rates[name])
        print(
            f"{name:19s} {median[name]:6.0f} per s  {1e6 / median[name]:5.0f} us  {100 * median[name] / base:4.0f} % "
            f"of raw ping-pong   (rounds: {rounds})"
        )
    realtime = plant_run(env, "realtime", 5.0)
    ages = {int(k): v for k, v in realtime["command_age_steps"].items()}
    sample = np.repeat(list(ages), list(ages.values()))
    p50, p90, p99 = np.percentile(sample, [50, 90, 99])
    print(
        f"real-time mode at 1 kHz, 5 s: command age (steps of 1 ms) 0: {100 * np.mean(sample == 0):.1f} %, "
        f"<= 1: {100 * np.mean(sample <= 1):.1f} %, median {p50:.0f}, p90 {p90:.0f}, p99 {p99:.0f}, "
        f"max {sample.max()}; "
        f"fail-safe steps {realtime['counters']['failsafe_steps']}, wall {realtime['wall_s']:.2f} s"
    )
    rclpy.shutdown()


if __name__ == "__main__":
    pong() if sys.argv[1:] == ["pong"] else main()
