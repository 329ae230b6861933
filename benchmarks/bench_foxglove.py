"""The Foxglove bridge (shems-foxglove): what it costs a lockstep run, and how many messages it forwards.

1. Lockstep fuzzy9, 4 s, with the bridge and one official client (``tests/foxglove_client``, every channel
   subscribed) against the same run without them, alternating ``ROUNDS`` times; steps per second of the plant's
   final status, medians compared. Goal: >= 0.9.
2. Forwarding: a synthetic source of ``FORWARD_N`` BodyAccel messages (the contract's bytes) handed to the bridge's
   core as its ROS callback hands them (``Bridge.on_message``) in this process, through the SDK's server and the
   WebSocket to one official client: messages per second the client received (first to last) and the CPU time of
   this process (the core, the SDK and its WebSocket threads) per message. Goal: >= 20,000/s.
3. End to end through DDS: a synthetic publisher (one rclpy process, BodyAccel messages on /shems/body_accel at
   25,000/s and as fast as it can, each for ``BURST_S``) through the bridge node to one client: offered, received
   (best effort: what the bridge could not take is counted as missed), the client's rate, the bridge process's CPU
   (/proc) per message.

Every process is an rclpy process or Node.js on this machine; the machine may be shared (say so with the numbers).
"""

import json
import os
import random
import re
import socket
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np
import rclpy

sys.path.insert(0, str(Path(__file__).parent))
from bench_lockstep import BIN, plant_run, steps_per_second

ROOT = Path(__file__).resolve().parents[1]
CLIENT = ROOT / "tests" / "foxglove_client" / "client.js"
ROUNDS = int(os.environ.get("BENCH_ROUNDS", "3"))
BURST_S = 5.0
#: Rates of the synthetic publisher, messages/s: 25,000 paced (the goal's 20,000 with a margin: is it carried
#: end to end?) and as fast as one Python process publishes (~30,000-100,000/s: the bridge's saturation, every
#: sample the publisher offers also costs the bridge's DDS threads its receipt, taken or dropped)
PUBLISH_RATES = (25_000.0, 0.0)
FORWARD_N = 100_000

PUBLISHER = """
import sys, time
import numpy as np
import rclpy
from std_msgs.msg import Float64MultiArray
from shems_msgs_py.node import qos_profile
from shems_msgs_py.samples import BodyAccel
rclpy.init()
node = rclpy.create_node("bench_synthetic")
publisher = node.create_publisher(Float64MultiArray, "shems/body_accel", qos_profile("/shems/body_accel"))
while publisher.get_subscription_count() == 0:
    rclpy.spin_once(node, timeout_sec=0.05)
time.sleep(2.0)  # the client subscribes to the channel the bridge advertised
prefix = BodyAccel.codec.encode(np.zeros(8))[: -8 * 8]
duration, rate = float(sys.argv[1]), float(sys.argv[2])  # rate 0: as fast as it can
start = time.perf_counter()
k = 0
while time.perf_counter() - start < duration:
    for _ in range(100):
        publisher.publish(prefix + np.array([k, 1e-3 * k, 0.1, 0.2, 0.3, 0, 0, 0], dtype="<f8").tobytes())
        k += 1
    if rate:  # (asleep, not spinning: the bridge and the client share the two cores)
        time.sleep(max(0.0, start + k / rate - time.perf_counter()))
print(k, time.perf_counter() - start, flush=True)
time.sleep(1.0)
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Bridge:
    """shems-foxglove and one client subscribed to every channel, for the length of a ``with``."""

    def __init__(self, env: dict, directory: Path):
        self.env, self.dir, self.port = env, directory, free_port()

    def __enter__(self):
        self.log = open(self.dir / f"bridge{self.port}.log", "w")
        self.proc = subprocess.Popen(
            [str(BIN / "shems-foxglove"), "--ros-args", "-p", f"port:={self.port}"],
            env=self.env,
            stdout=self.log,
            stderr=subprocess.STDOUT,
        )
        while "serving" not in (self.dir / f"bridge{self.port}.log").read_text():
            time.sleep(0.05)
        self.out = self.dir / f"client{self.port}.json"
        self.client = subprocess.Popen(
            ["node", str(CLIENT), f"ws://127.0.0.1:{self.port}", str(self.out), "--max-seconds", "300"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        assert self.client.stdout.readline().startswith("connected")
        return self

    def received(self) -> dict:
        """The client's record (closes it)."""
        self.client.stdin.close()
        self.client.wait(timeout=60)
        return json.loads(self.out.read_text())["clients"][0]

    def __exit__(self, *_exc) -> None:
        if self.client.poll() is None:
            self.client.kill()
        self.proc.terminate()
        self.proc.wait(timeout=20)
        self.log.close()

    def account(self) -> dict:
        return json.loads(re.search(r"stopped: (\{.*\})", (self.dir / f"bridge{self.port}.log").read_text()).group(1))


def forwarding(directory: Path) -> None:
    """Part 2: the bridge's core and the SDK's server in this process, one client."""
    from shems_foxglove.core import Bridge as Core
    from shems_foxglove.server import FoxgloveServer, SdkLog
    from shems_msgs_py.contract import BODY_ACCEL, TOPICS
    from shems_msgs_py.samples import BodyAccel

    overflows: Counter = Counter()
    server = FoxgloveServer("127.0.0.1", 0, "bench", SdkLog(lambda _level, _text: None, overflows))
    core = Core(server, {topic: topic for topic in TOPICS})
    core.advertise(BODY_ACCEL)
    messages = [BodyAccel(k, 1e-3 * k, np.full(3, 0.1), np.zeros(3)).encode() for k in range(FORWARD_N)]
    out = directory / "forwarding.json"
    client = subprocess.Popen(
        ["node", str(CLIENT), f"ws://127.0.0.1:{server.port}", str(out)], stdin=subprocess.PIPE, stdout=subprocess.PIPE
    )
    while b"advertised /shems/body_accel" not in client.stdout.readline():
        pass
    time.sleep(0.5)  # (the subscription reaches the server)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for data in messages:
        core.on_message(BODY_ACCEL, data)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    time.sleep(1.0)
    cpu_drain = time.process_time() - cpu0
    client.stdin.close()
    client.wait(timeout=60)
    got = json.loads(out.read_text())["clients"][0]["messages"][BODY_ACCEL]
    rate = (got["count"] - 1) / ((got["lastMs"] - got["firstMs"]) / 1e3)
    server.stop()
    print(
        f"forwarding {FORWARD_N} messages: handed over at {FORWARD_N / wall:.0f}/s; the client received {got['count']} "
        f"at {rate:.0f} messages/s (goal >= 20,000; outbox-full notices: {sum(overflows.values())}); CPU "
        f"{1e6 * cpu / FORWARD_N:.1f} us per message (core + SDK + WebSocket threads; "
        f"{1e6 * cpu_drain / FORWARD_N:.1f} us with the second after)"
    )


def end_to_end(env: dict, directory: Path, rate: float) -> None:
    """The synthetic publisher at ``rate`` messages/s (0: as fast as it can) for BURST_S through the bridge node to
    one client: what was offered, taken, missed and forwarded, the client's rate and the bridge's CPU."""
    with Bridge(env, directory) as bridge:
        cpu0 = cpu_s(bridge.proc.pid)
        publisher = subprocess.run(
            [sys.executable, "-c", PUBLISHER, str(BURST_S), str(rate)],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
        published, publish_s = publisher.stdout.split()
        cpu = cpu_s(bridge.proc.pid) - cpu0
        got = bridge.received()["messages"]["/shems/body_accel"]
    account = bridge.account()["channels"].get("/shems/body_accel") or {}
    client_rate = (got["count"] - 1) / ((got["lastMs"] - got["firstMs"]) / 1e3)
    forwarded = account.get("forwarded", 0)
    print(
        f"synthetic publisher ({f'paced at {rate:.0f}/s' if rate else 'as fast as it can'}): "
        f"{int(published) / float(publish_s):.0f} messages/s offered for {float(publish_s):.1f} s; bridge received "
        f"{account.get('received')}, missed {account.get('missed')} (best effort), forwarded {forwarded}; the client "
        f"received {got['count']} at {client_rate:.0f} messages/s (goal >= 20,000); bridge CPU {cpu:.2f} s = "
        f"{1e6 * cpu / max(forwarded, 1):.1f} us per message (its whole process over the burst: ROS intake, SDK, "
        "WebSocket)"
    )


def main() -> None:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.setdefault("ROS_DOMAIN_ID", str(random.randint(101, 230)))
    os.environ.update(env)
    rclpy.init()
    directory = Path(tempfile.mkdtemp(prefix="bench_foxglove_"))
    rates: dict[str, list[float]] = {"without": [], "with bridge + client": []}
    for _ in range(ROUNDS):
        rates["without"].append(steps_per_second(plant_run(env, "lockstep", 4.0)))
        with Bridge(env, directory) as bridge:
            rates["with bridge + client"].append(steps_per_second(plant_run(env, "lockstep", 4.0)))
            got = bridge.received()
        assert got["messages"]["/shems/body_accel"]["count"] > 0
    median = {name: float(np.median(values)) for name, values in rates.items()}
    for name, values in rates.items():
        print(
            f"lockstep fuzzy9 {name:21s} {median[name]:6.0f} steps/s  (rounds: {', '.join(f'{v:.0f}' for v in values)})"
        )
    print(f"ratio with/without: {median['with bridge + client'] / median['without']:.2f} (goal >= 0.9)")
    forwarding(directory)

    for rate in PUBLISH_RATES:
        end_to_end(env, directory, rate)
    rclpy.shutdown()


if __name__ == "__main__":
    main()
