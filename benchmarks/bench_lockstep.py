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

A fifth layer is the run as a user starts it: lockstep fuzzy9 with the recorder (plant with
``wait_for_recorder``), with the CPU time each node spends per simulated step (utime + stime from
``/proc/<pid>/stat`` between the first periodic status and the final one, so start-up is left out).
After the rounds: a 10 s real-time run with the recorder (wall time of the stepping, command ages) and
a controller SIGKILLed 1 s into a 5 s lockstep run (plant exit after the kill, the log complete).

``--before SRC`` runs the node layers a second time per round with the shems sources of another
checkout (``PYTHONPATH=SRC``, e.g. a worktree of the base commit), alternating, so that before and
after are measured in one run.
"""

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, String

from shems_msgs_py import cdr
from shems_msgs_py.contract import BODY_ACCEL, CLOCK, EXCITATION, MOUNT_STATE, STATUS
from shems_msgs_py.log import read_log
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
    stop = ros_init(sys.argv[:1])  # ("pong" is not a ROS argument)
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


def cpu_seconds(pid: int) -> float:
    """CPU time (user + system, s) the process ``pid`` has used so far (``/proc/<pid>/stat``)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime, stime (fields 14, 15)


NODES = ("plant", "controller", "recorder")


def node_run(
    env: dict, mode: str, duration: float, law: str = "fuzzy9", kill_controller_at: float | None = None
) -> dict:
    """A run as ``run_distributed.sh`` starts it: recorder, controller, plant with ``wait_for_recorder``.

    Returns the plant's final status, the CPU ms per simulated step of each node (between the first status
    past step 0 and the final one), whether the log holds the whole run and, with ``kill_controller_at``
    (simulation s), the wall s from the controller's SIGKILL to the plant's exit.
    """
    out = Path(tempfile.mkdtemp(prefix="bench_lockstep_")) / "run.mcap"
    quiet = {"env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = {
        "recorder": subprocess.Popen([str(BIN / "shems-recorder"), "--ros-args", "-p", f"output:={out}"], **quiet),
        "controller": subprocess.Popen([str(BIN / "shems-controller"), "--ros-args", "-p", f"law:={law}"], **quiet),
    }
    node = rclpy.create_node("bench_nodes")
    statuses: list[tuple[dict, dict[str, float]]] = []  # (status, CPU s of every node and wall s when it came in)

    def on_status(message: String) -> None:
        cpu = {name: cpu_seconds(p.pid) for name, p in procs.items() if p.poll() is None}
        statuses.append((json.loads(message.data), cpu | {"wall": time.monotonic()}))

    node.create_subscription(String, STATUS, on_status, qos_profile(STATUS))
    clock = [0]
    if kill_controller_at is not None:
        # a reader of /clock only where the kill needs it, and best effort: a reliable one in this Python process
        # falls behind the fail-safe steps, and the plant waits for every reliable reader's acknowledgements every
        # 1000 steps (up to 1 s each; measured before the liveliness watch: exits 6.1-11.5 s after the kill)
        best_effort = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        node.create_subscription(
            Clock, CLOCK, lambda m: clock.__setitem__(0, m.clock.sec + m.clock.nanosec * 1e-9), best_effort
        )
    plant_args = ["-p", f"mode:={mode}", "-p", f"simulation.duration:={duration}", "-p", "wait_for_recorder:=true"]
    procs["plant"] = subprocess.Popen([str(BIN / "shems-plant"), "--ros-args", *plant_args], **quiet)
    killed = exited = None
    try:
        deadline = time.monotonic() + 60 + 10 * duration  # (start-up, and a run 10 times slower than real time)
        while procs["plant"].poll() is None or not statuses or statuses[-1][0]["state"] == "running":
            rclpy.spin_once(node, timeout_sec=0.01)
            if time.monotonic() > deadline:
                raise RuntimeError(f"no final status within {60 + 10 * duration} s")
            if killed is None and kill_controller_at is not None and clock[0] >= kill_controller_at:
                procs["controller"].kill()
                killed = time.monotonic()
            if exited is None and procs["plant"].poll() is not None:
                exited = time.monotonic()
        if procs["plant"].returncode != 0:
            raise RuntimeError(f"plant exited with {procs['plant'].returncode}")
        procs["recorder"].wait(timeout=30)
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.terminate()
                proc.wait()
        node.destroy_node()
    final, cpu_end = statuses[-1]
    first, cpu_start = next((s, c) for s, c in statuses if s["state"] == "running" and s["step"] > 0)
    steps = final["step"] - first["step"]
    log = read_log(out)
    held = [log.counts.get(topic, 0) for topic in (CLOCK, MOUNT_STATE, BODY_ACCEL, EXCITATION)]
    lost = next(((s, c) for s, c in statuses if s.get("event") == "controller_lost"), None)
    failsafe = {}  # after the loss: CPU ms per fail-safe step of plant and recorder, wall s of the detection
    if lost is not None and killed is not None:
        per_step = {
            name: 1e3 * (cpu_end[name] - lost[1][name]) / (final["step"] - lost[0]["step"])
            for name in ("plant", "recorder")
        }
        failsafe = {"cpu_ms": per_step, "detected_after_kill_s": lost[1]["wall"] - killed}
    return {
        "failsafe": failsafe,
        "status": final,
        "cpu_ms": {name: 1e3 * (cpu_end[name] - cpu_start[name]) / steps for name in NODES if name in cpu_end},
        # every step of the four plant topics and the final status in the log
        "complete": log.complete and held == [final["step"]] * 4 and log.statuses[-1] == final,
        "exit_after_kill_s": None if killed is None else (exited or time.monotonic()) - killed,
    }


def steps_per_second(status: dict) -> float:
    if status["counters"]["failsafe_steps"]:
        raise RuntimeError(f"lockstep run had fail-safe steps: {status['counters']}")
    return status["counters"]["steps"] / status["wall_s"]


def ages_line(status: dict) -> str:
    """The command age distribution of a real-time run's final status, in one line."""
    ages = {int(k): v for k, v in status["command_age_steps"].items()}
    sample = np.repeat(list(ages), list(ages.values()))
    p50, p90, p99 = np.percentile(sample, [50, 90, 99])
    return (
        f"command age (steps of 1 ms) 0: {100 * np.mean(sample == 0):.1f} %, <= 1: {100 * np.mean(sample <= 1):.1f} %, "
        f"median {p50:.0f}, p90 {p90:.0f}, p99 {p99:.0f}, max {sample.max()}; "
        f"fail-safe steps {status['counters']['failsafe_steps']}, wall {status['wall_s']:.2f} s"
        + (
            f", late steps {status['counters']['late_steps']} (worst lag {1e3 * status['max_lag_s']:.0f} ms)"
            if "late_steps" in status["counters"]
            else ""
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=ROUNDS, help="alternating rounds (default %(default)s)")
    parser.add_argument("--before", metavar="SRC", help="also run the nodes with the shems sources in SRC")
    args = parser.parse_args()
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.setdefault("ROS_DOMAIN_ID", str(random.randint(101, 230)))
    os.environ.update(env)
    variants = {"now": env} | ({"before": dict(env, PYTHONPATH=args.before)} if args.before else {})
    rclpy.init()
    names = ("raw ping-pong", "contract ping-pong", "lockstep passive", "lockstep fuzzy9")
    rates: dict[str, list[float]] = {name: [] for name in names}
    recorded: dict[str, list[dict]] = {variant: [] for variant in variants}  # fuzzy9 with the recorder
    echo = subprocess.Popen([sys.executable, __file__, "pong"], env=env, stderr=subprocess.DEVNULL)
    try:
        for _ in range(args.rounds):
            rates["raw ping-pong"].append(ping_rate("raw", PING_ROUNDS))
            rates["contract ping-pong"].append(ping_rate("contract", PING_ROUNDS))
            for law in ("passive", "fuzzy9"):
                rates[f"lockstep {law}"].append(steps_per_second(plant_run(env, "lockstep", 4.0, law)))
            for variant, variant_env in variants.items():
                recorded[variant].append(node_run(variant_env, "lockstep", 4.0))
    finally:
        echo.terminate()
        echo.wait()
    median = {name: float(np.median(values)) for name, values in rates.items()}
    probe = rclpy.create_node("bench_probe")
    print(
        f"executor {type(make_executor(probe)).__name__}; medians of {args.rounds} alternating rounds; "
        f"messages of {len(_state(0).encode())} and {len(DampingCommand(0, 0.0, np.zeros(4)).encode())} bytes"
    )
    base = median["raw ping-pong"]
    for name in names:
        rounds = ", ".join(f"{r:.0f}" for r in rates[name])
        print(
            f"{name:19s} {median[name]:6.0f} per s  {1e6 / median[name]:5.0f} us  {100 * median[name] / base:4.0f} % "
            f"of raw ping-pong   (rounds: {rounds})"
        )
    for variant, runs in recorded.items():
        speeds = [steps_per_second(run["status"]) for run in runs]
        ratios = [speed / raw for speed, raw in zip(speeds, rates["raw ping-pong"])]
        cpu = {name: float(np.median([run["cpu_ms"][name] for run in runs])) for name in runs[0]["cpu_ms"]}
        total = float(np.median([sum(run["cpu_ms"].values()) for run in runs]))
        print(
            f"[{variant}] lockstep fuzzy9 + recorder {np.median(speeds):6.0f} steps/s, {np.median(ratios):.2f} x the "
            f"raw ping-pong (rounds: {', '.join(f'{r:.2f}' for r in ratios)}); CPU per step: "
            + ", ".join(f"{name} {value:.3f} ms" for name, value in cpu.items())
            + f", sum {total:.3f} ms; logs complete: {sum(run['complete'] for run in runs)} of {len(runs)}"
        )
    for variant, variant_env in variants.items():
        realtime = node_run(variant_env, "realtime", 10.0)
        cpu = ", ".join(f"{name} {value:.3f} ms" for name, value in realtime["cpu_ms"].items())
        print(f"[{variant}] real time at 1 kHz, 10 s, recorder: {ages_line(realtime['status'])}; CPU per step {cpu}")
    for variant, variant_env in variants.items():
        dead = node_run(variant_env, "lockstep", 5.0, kill_controller_at=1.0)
        counters = dead["status"]["counters"]
        print(
            f"[{variant}] controller killed at 1 s of a 5 s lockstep run: plant exit {dead['exit_after_kill_s']:.1f} s "
            f"after the kill, {counters['failsafe_steps']} fail-safe steps, log complete: {dead['complete']}; lost "
            f"{dead['failsafe']['detected_after_kill_s']:.1f} s after the kill, then CPU per fail-safe step "
            + ", ".join(f"{name} {value:.3f} ms" for name, value in dead["failsafe"]["cpu_ms"].items())
        )
    rclpy.shutdown()


if __name__ == "__main__":
    pong() if sys.argv[1:] == ["pong"] else main()
