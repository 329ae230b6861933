"""Random messages into every node's input topics during a lockstep run (seeded, bounded in time): each is
rejected and counted, the run completes, and the figures equal the batch run's; a burst of bad commands
causes no fail-safe step."""

import json
import random
import time
from collections import Counter

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from mcap.reader import make_reader

from shems_analysis.report import evaluate
from shems_controller.laws import make_law
from shems_msgs_py import cdr
from shems_msgs_py.contract import (
    BODY_ACCEL,
    CLOCK,
    DAMPING_CMD,
    EXCITATION,
    MOUNT_STATE,
    RUN_INFO,
    STATUS,
)
from shems_msgs_py.log import read_log
from shems_msgs_py.node import qos_profile
from shems_msgs_py.samples import DampingCommand, MountState
from shems_sim.runner import simulate
from tests.ros_fixtures import nodes, probe, ros_env, spin_until  # noqa: F401

#: Steps no lockstep answer can have: negative, fractional, NaN, infinite, beyond any run (1e15, 2^63).
_BAD_STEPS = (-1.0, -1e9, 0.5, 17.25, np.nan, np.inf, -np.inf, 1e15, 2.0**63)
_LABELS = ("step", "t", "c_semi:1,2,3,4", "z_rel:1,2,3,4", "", "x" * 300, "étape")


def random_array(rng: random.Random) -> bytes:
    """A Float64MultiArray that no node may take: a random layout and length, or the contract's layout with a
    step from _BAD_STEPS, NaN/inf values or a damping outside [0, 2000] N s/m."""
    kind = rng.randrange(4)
    if kind == 0:  # random layout and length
        n = rng.randrange(0, 40)
        dims = [(rng.choice(_LABELS), rng.randrange(0, 20), rng.randrange(0, 20)) for _ in range(rng.randrange(0, 5))]
        values = np.array([rng.choice((rng.uniform(-1e300, 1e300), np.nan, 0.0, rng.random())) for _ in range(n)])
        return cdr.encode_float64_array(cdr.float64_array_prefix(dims, n), values)
    if kind == 1:  # a command or state for a step that cannot be answered
        c = np.full(4, rng.uniform(0.0, 2000.0))
        step = rng.choice(_BAD_STEPS)
        codec = DampingCommand.codec if rng.random() < 0.5 else MountState.codec
        return codec.encode(np.concatenate(([step, rng.uniform(0, 10)], c, np.zeros(codec.size - 6))))
    if kind == 2:  # NaN / inf / huge values in the fields
        codec = DampingCommand.codec if rng.random() < 0.5 else MountState.codec
        values = np.array([rng.choice((np.nan, np.inf, -np.inf, 1e308)) for _ in range(codec.size)])
        return codec.encode(values)
    # damping outside the mounts' range, for a step from the past or the future
    c = np.array([rng.choice((-1.0, 2000.1, 1e12, -1e-9)) for _ in range(4)])
    return DampingCommand(rng.choice((0, 10**9)), 0.0, c).encode()


def random_json_value(rng: random.Random, depth: int = 0):
    kinds = ["int", "float", "str", "null", "bool"] + (["list", "object"] if depth < 4 else [])
    kind = rng.choice(kinds)
    if kind == "list":
        return [random_json_value(rng, depth + 1) for _ in range(rng.randrange(4))]
    if kind == "object":
        keys = ("state", "run_id", "step", "counters", "parameters", "mounts", "c_semi_max", "law", "n_steps")
        return {
            rng.choice(keys) if rng.random() < 0.7 else f"k{rng.randrange(99)}": random_json_value(rng, depth + 1)
            for _ in range(rng.randrange(5))
        }
    return {
        "int": lambda: rng.randrange(-(2**70), 2**70),
        "float": lambda: rng.uniform(-1e308, 1e308),
        "str": lambda: "".join(rng.choice('ab{["\\é ') for _ in range(rng.randrange(12))),
        "null": lambda: None,
        "bool": lambda: rng.random() < 0.5,
    }[kind]()


def random_string(rng: random.Random) -> tuple[str, str]:
    """A std_msgs/String and what the recorder makes of it: "other run" (a JSON object with a run id: not the
    plant's, so refused), "object" (recorded), or "no object" (not JSON, or JSON that is not an object)."""
    if rng.random() < 0.3:
        text = "".join(rng.choice('{}[]",:0123456789abc\\ nulltrue\n') for _ in range(rng.randrange(40)))
    else:
        value = random_json_value(rng)
        if isinstance(value, dict) and rng.random() < 0.5:
            value["run_id"] = f"fuzz-{rng.randrange(10**6)}"  # another run
            value["state"] = rng.choice(("finished", "failed", "running"))  # which must end nothing
        text = json.dumps(value)
    try:
        value = json.loads(text)
    except (ValueError, RecursionError):
        return text, "no object"
    if not isinstance(value, dict):
        return text, "no object"
    return text, "other run" if isinstance(value.get("run_id"), str) else "object"


def _account(log) -> dict:
    with open(log, "rb") as f:
        return json.loads(
            next(m.metadata["json"] for m in make_reader(f).iter_metadata() if m.name == "shems_recorder")
        )


#: Simulated s of the fuzzed run: long enough at ~1,000-2,000 lockstep steps/s that the 1500 messages are all
#: sent, and taken, before it ends.
FUZZ_RUN_S = 5.0


def _start_run(
    nodes,
    probe,
    log,
    duration: float,
    matched=lambda: True,
    plant_args: tuple[str, ...] = (),
    plant_first: bool = False,
):
    """Recorder, controller and the plant (lockstep, waiting for the recorder); returns the plant once the run
    is on. ``matched()`` (the probe's publishers have discovered their readers: each endpoint's discovery comes
    on its own) is waited for before the plant starts, so that the recorder records the probe's topics
    volatile from the start, with no QoS switch mid-run; or, with ``plant_first``, before the recorder starts
    (the plant waits for it), so that the probe reaches the plant from the run's first step: a probe that
    discovered the plant late once found a 3 s run over before its burst went out.

    The start is seen on the plant's latched status: a probe that discovers the plant late still gets it,
    where it could miss every /clock of a short run."""
    from std_msgs.msg import String

    started = []  # (watched before the plant starts: a run can end, and its plant exit, before a late reader matches)
    watch = probe.create_subscription(
        String, STATUS, lambda m: started.append('"running"' in m.data or '"finished"' in m.data), qos_profile(STATUS)
    )
    plant_cmd = ("plant", "-p", f"simulation.duration:={duration}", "-p", "wait_for_recorder:=true", *plant_args)
    recorder_cmd = ("recorder", "-p", f"output:={log}")
    first, last = (plant_cmd, recorder_cmd) if plant_first else (recorder_cmd, plant_cmd)
    nodes.start(*first)
    nodes.start("controller", "-p", "law:=fuzzy3")
    assert spin_until(probe, matched, 30)
    nodes.start(*last)
    assert spin_until(probe, lambda: any(started), 60)
    probe.destroy_subscription(watch)  # the fuzz publishes statuses of its own
    return nodes.procs["plant"]


def _assert_equals_batch(log, params, duration: float, tmp_path) -> dict:
    batch = tmp_path / "batch.mcap"
    simulate(params.replace(simulation={"duration": duration}), make_law("fuzzy3", 0.0, 2000.0), batch)
    content = read_log(log)
    final = content.statuses[-1]
    assert final["state"] == "finished" and final["counters"]["failsafe_steps"] == 0
    assert final["counters"]["commands"] == round(duration * 1000)
    body = sorted((s for s in content.samples[BODY_ACCEL]), key=lambda s: s.step)
    np.testing.assert_array_equal([s.body for s in body], [s.body for s in read_log(batch).samples[BODY_ACCEL]])
    expected, got = evaluate(batch), evaluate(log)
    for name in ("a_wb", "a_wphi", "a_wtheta"):
        assert got.metrics[name].rms == expected.metrics[name].rms, name
    return final


def test_random_messages_into_every_input_are_rejected_and_counted(nodes, probe, tmp_path, params):
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64MultiArray, String

    rng = random.Random(20240611)
    log = tmp_path / "fuzz.mcap"
    # reliable, volatile, deep enough that the probe's own writer drops nothing it sends
    qos = qos_profile(DAMPING_CMD, late_joiner=False, depth=5000)
    arrays = {
        topic: probe.create_publisher(Float64MultiArray, topic, qos)
        for topic in (DAMPING_CMD, MOUNT_STATE, BODY_ACCEL, EXCITATION)
    }
    strings = {topic: probe.create_publisher(String, topic, qos) for topic in (STATUS, RUN_INFO)}
    clocks = probe.create_publisher(Clock, CLOCK, qos)
    # controller and recorder take mount states; the recorder every topic (the controller's run_info
    # subscription is transient local, so the probe's volatile one does not match it)
    readers = {MOUNT_STATE: 2, DAMPING_CMD: 1, BODY_ACCEL: 1, EXCITATION: 1}
    publishers = [(arrays[topic], count) for topic, count in readers.items()]
    publishers += [(strings[STATUS], 1), (strings[RUN_INFO], 1), (clocks, 1)]
    plant = _start_run(
        nodes, probe, log, FUZZ_RUN_S, lambda: all(pub.get_subscription_count() >= count for pub, count in publishers)
    )
    assert spin_until(probe, lambda: arrays[DAMPING_CMD].get_subscription_count() >= 2, 30)  # and the plant
    sent: Counter = Counter()
    deadline = time.monotonic() + 20
    while plant.poll() is None and time.monotonic() < deadline and sum(sent.values()) < 1500:
        topic = rng.choice((DAMPING_CMD, MOUNT_STATE, BODY_ACCEL, EXCITATION, STATUS, RUN_INFO, CLOCK))
        if topic in strings:
            text, what = random_string(rng)
            strings[topic].publish(String(data=text))
            sent[topic, what] += 1
        elif topic == CLOCK:
            message = Clock()
            message.clock.sec, message.clock.nanosec = rng.randrange(2**31), rng.randrange(10**9)
            clocks.publish(message)  # a time of no step: recorded at it, in no step of the ledger
        else:
            arrays[topic].publish(random_array(rng))  # (serialized bytes, as rclpy publishes them)
            sent[topic] += 1
        if rng.random() < 0.2:
            rclpy.spin_once(probe, timeout_sec=0.001)
    # every message sent while the run goes on, so that the plant takes (and counts) every one of them: a
    # command that comes after the last step is never taken (a 2 s run once ended first: 131 of 250 counted)
    assert plant.poll() is None and sum(sent.values()) == 1500, "the run ended before the fuzz was sent"
    assert plant.wait(timeout=60) == 0, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=30) == 0, nodes.output("recorder")
    other_run = sent[STATUS, "other run"] + sent[RUN_INFO, "other run"]
    assert sent[DAMPING_CMD] > 100 and sent[MOUNT_STATE] > 100 and other_run > 10 and sent[STATUS, "no object"] > 10
    final = _assert_equals_batch(log, params, FUZZ_RUN_S, tmp_path)
    # the plant: every probe command is one it must refuse, and the controller's answers to the probe's
    # states that it could decode (steps no run has) are refused too
    assert final["counters"]["rejected"] >= sent[DAMPING_CMD]
    account = _account(log)
    assert account["missing"] == {} and account["state"] == "closed"
    refused = sum(v for k, v in account["dropped"].items() if "another run" in k)
    assert refused == other_run, account["dropped"]
    untimed = account["recorded_at_latest_time"]
    for topic in (STATUS, RUN_INFO):
        assert untimed.get(f"{topic}: not a JSON object", 0) == sent[topic, "no object"], untimed
    nodes.procs["controller"].send_signal(2)
    nodes.procs["controller"].wait(timeout=20)
    assert "mount state rejected" in nodes.output("controller") and "stopped: rejected" in nodes.output("controller")


def test_burst_of_bad_commands_causes_no_failsafe_step(nodes, probe, tmp_path, params):
    """20,000 bad commands as fast as the probe can publish (issue 11's burst), during a lockstep run: the plant
    works through them (each rejected and counted) and never misses the controller's answer (before, at the
    default command_timeout: 2999 fail-safe steps of 3000, the answer queued behind the burst declared missing,
    then the controller lost). command_timeout 5 s: on 2 cores the probe, plant and recorder busy with the
    burst can starve the controller itself, whose answer to one step once came 1.5 s after the burst's last
    message (2 fail-safe steps under the full suite at 1 s) and once over 2 s (1 fail-safe step in a fresh
    clone's CI run at 2 s), a late controller and no fault of the plant's."""
    from std_msgs.msg import Float64MultiArray

    rng = random.Random(7)
    log = tmp_path / "burst.mcap"
    n = 20_000
    publisher = probe.create_publisher(
        Float64MultiArray, DAMPING_CMD, qos_profile(DAMPING_CMD, late_joiner=False, depth=n)
    )
    messages = [random_array(rng) for _ in range(n)]
    # the plant's reader is the only one to match before the recorder starts; start_timeout 90 s: the plant waits
    # for the recorder while the probe discovers it (up to 30 s on a loaded machine) and the recorder starts
    plant_args = ("-p", "command_timeout:=5.0", "-p", "start_timeout:=90.0")
    plant = _start_run(nodes, probe, log, 3.0, lambda: publisher.get_subscription_count() >= 1, plant_args, True)
    for message in messages:
        publisher.publish(message)
    assert plant.poll() is None, "the run ended before the burst was sent"
    assert plant.wait(timeout=120) == 0, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=30) == 0
    final = _assert_equals_batch(log, params, 3.0, tmp_path)
    assert final["counters"]["rejected"] >= n
