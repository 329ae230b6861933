"""shems-foxglove against real nodes on Fast DDS and the official Foxglove client (``@foxglove/ws-protocol`` 0.8.0
on ``ws``, run by Node.js: tests/foxglove_client, installed by launch_scripts/setup.sh from its lock file).

One shared lockstep run (fuzzy9, 0.5 s) with two bridges: the full-rate one with a reading client, a client that
never reads and clients that send garbage; a decimated one (``max_rate_hz:=50``) with 20 clients at once. Then a
second short run while the bridges run, and meanwhile a burst of law records more than the stalled client can take (it
loses messages, counted). Separately: bad parameters and a port in use exit 2 with one line."""

import base64
import json
import os
import re
import socket
import struct
import subprocess
import threading
import time

import numpy as np
import pytest

from shems_msgs_py.contract import BODY_ACCEL, CLOCK, EXCITATION, LAW, MESSAGE_DEFINITIONS, MOUNT_STATE, TOPICS
from shems_msgs_py.log import iter_raw, read_log
from shems_msgs_py.samples import BodyAccel
from tests.ros_fixtures import _DOMAINS, _HI, _LO, BIN, ROOT, nodes, ros_env  # noqa: F401
from tests.test_distributed import _batch_figures
from tests.test_foxglove import CODECS, plotted

#: every test here starts real nodes (the shared run's fixture builds its own Nodes, without ros_env)
pytestmark = pytest.mark.ros
CLIENT = ROOT / "tests" / "foxglove_client"
SUBPROTOCOL = "foxglove.sdk.v1"
PLANT_DATA = (CLOCK, MOUNT_STATE, BODY_ACCEL, EXCITATION)
STEPS = 500  # 0.5 s at 1 kHz
if not (CLIENT / "node_modules" / "@foxglove" / "ws-protocol").is_dir():
    pytest.skip(
        "the Foxglove test client is not installed (launch_scripts/setup.sh runs npm ci)", allow_module_level=True
    )


BURST = """
import os, sys, time, rclpy, rclpy.duration
from std_msgs.msg import String
from shems_msgs_py.contract import LAW
from shems_msgs_py.node import qos_profile
rclpy.init()
node = rclpy.create_node("shems_test_burst")
publisher = node.create_publisher(String, "shems/law", qos_profile(LAW))
deadline = time.monotonic() + 60
while not os.path.exists(sys.argv[1]) and time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.05)
while publisher.get_subscription_count() < 2 and time.monotonic() < deadline + 30:  # both bridges' readers matched
    rclpy.spin_once(node, timeout_sec=0.05)
message = String(data="x" * 8000)
for i in range(3000):
    publisher.publish(message)
    if i % 50 == 49:  # (the history keeps 100: the bridge takes each one before it is replaced)
        publisher.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class NodeClient:
    """``client.js`` in its own process: its output lines as they come, its record once its stdin closes."""

    def __init__(self, port: int, out, *args: str):
        self.out, self.lines = out, []
        self.proc = subprocess.Popen(
            ["node", str(CLIENT / "client.js"), f"ws://127.0.0.1:{port}", str(out), *args, "--max-seconds", "150"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        threading.Thread(target=lambda: self.lines.extend(self.proc.stdout), daemon=True).start()

    def wait_for(self, line: str, timeout: float, times: int = 1) -> None:
        deadline = time.monotonic() + timeout
        while self.lines.count(line + "\n") < times:
            assert time.monotonic() < deadline, f"client: no {line!r} in {timeout} s: {self.lines}"
            time.sleep(0.05)

    def finish(self) -> list[dict]:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)
        return json.loads(self.out.read_text())["clients"]


class RawClient:
    """A WebSocket client by hand: the upgrade with the SDK's subprotocol, frames masked as a client's must be."""

    def __init__(self, port: int, receive_buffer: int | None = None):
        self.sock = socket.socket()
        if receive_buffer:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, receive_buffer)
        self.sock.settimeout(10)
        self.sock.connect(("127.0.0.1", port))
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(
            f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
            f"Sec-WebSocket-Protocol: {SUBPROTOCOL}\r\n\r\n".encode()
        )
        self.buf = b""
        while b"\r\n\r\n" not in self.buf:
            self.buf += self.sock.recv(4096)
        head, self.buf = self.buf.split(b"\r\n\r\n", 1)
        assert head.startswith(b"HTTP/1.1 101"), head

    @property
    def address(self) -> str:
        host, port = self.sock.getsockname()[:2]
        return f"{host}:{port}"

    def send(self, opcode: int, payload: bytes, mask: bool = True) -> None:
        n = len(payload)
        head = bytes([0x80 | opcode])
        bit = 0x80 if mask else 0
        head += bytes([bit | n]) if n < 126 else bytes([bit | 126]) + struct.pack(">H", n)
        key = os.urandom(4) if mask else b""
        body = bytes(b ^ key[i % 4] for i, b in enumerate(payload)) if mask else payload
        self.sock.sendall(head + key + body)

    def text_frames(self, until, timeout: float = 30) -> list[dict]:
        """The server's text frames (JSON) until ``until(frames)`` holds (binary frames skipped)."""
        frames: list[dict] = []
        deadline = time.monotonic() + timeout
        while not until(frames):
            assert time.monotonic() < deadline, f"no such frames in {timeout} s: {frames}"
            while len(self.buf) < 2 or len(self.buf) < self._frame_length():
                self.buf += self.sock.recv(65536)
            n, start = self._frame_length(), self._header_length()
            opcode, payload, self.buf = self.buf[0] & 0x0F, self.buf[start:n], self.buf[n:]
            if opcode == 1:
                frames.append(json.loads(payload))
        return frames

    def _header_length(self) -> int:
        return {126: 4, 127: 10}.get(self.buf[1] & 0x7F, 2)

    def _frame_length(self) -> int:
        if len(self.buf) < self._header_length():
            return 1 << 30
        code = self.buf[1] & 0x7F
        n = code if code < 126 else struct.unpack_from(">H" if code == 126 else ">Q", self.buf, 2)[0]
        return self._header_length() + n


def closed_by_server(sock: socket.socket, timeout: float) -> bool:
    """True when the server closes (or resets) the connection within ``timeout`` s."""
    sock.settimeout(timeout)
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            if not sock.recv(65536):
                return True
    except ConnectionResetError:
        return True
    except TimeoutError:
        return False
    return False


def subscribe_all(client: RawClient, topics) -> None:
    """Read the advertisements until every topic is there, subscribe to every channel, and stop reading."""
    frames = client.text_frames(
        lambda fs: topics <= {c["topic"] for f in fs if f["op"] == "advertise" for c in f["channels"]}
    )
    channels = [c["id"] for f in frames if f["op"] == "advertise" for c in f["channels"]]
    subscriptions = [{"id": i, "channelId": c} for i, c in enumerate(channels)]
    client.send(1, json.dumps({"op": "subscribe", "subscriptions": subscriptions}).encode())


def send_garbage(port: int) -> list[bool]:
    """Two bad clients; whether the server closed on each."""
    junk = socket.create_connection(("127.0.0.1", port), timeout=10)  # not even HTTP
    junk.sendall(os.urandom(3000))
    closed = [closed_by_server(junk, 10)]
    bad = RawClient(port)
    bad.send(1, b"{not json")
    bad.send(1, json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": 99999}]}).encode())
    bad.send(1, json.dumps({"op": "no such op", "x": [1] * 100}).encode())
    bad.send(2, os.urandom(500))
    bad.send(2, b"\x01" + struct.pack("<I", 7) + os.urandom(40))  # message data on a channel it never advertised
    bad.send(1, b'{"op": "subscribe"}', mask=False)  # an unmasked client frame: a protocol violation
    closed.append(closed_by_server(bad.sock, 10))
    return closed


def removed_counts(text: str, name: str) -> dict:
    match = re.search(rf"{re.escape(name)}: removed \(no publisher\); run \S+: (\{{.*?\}})", text)
    assert match, f"{name}: no removal logged"
    return json.loads(match.group(1))


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    """The shared run: its log, the clients' records, the bridges' logs, the run ids."""
    directory = tmp_path_factory.mktemp("foxglove")
    domain = str(_LO + next(_DOMAINS) % (_HI - _LO + 1))
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=domain)
    env["PATH"] = f"{BIN}:{env['PATH']}"
    from tests.ros_fixtures import Nodes

    n = Nodes(env, directory)
    full, decimated = free_port(), free_port()
    try:
        n.start("foxglove", "-p", f"port:={full}", key="bridge")
        n.start(
            "foxglove", "-p", f"port:={decimated}", "-p", "max_rate_hz:=50.0", "-r", "__node:=fox50", key="bridge50"
        )
        deadline = time.monotonic() + 60
        while not all("serving" in n.output(k) for k in ("bridge", "bridge50")):
            assert time.monotonic() < deadline and all(p.poll() is None for p in n.procs.values()), n.output("bridge")
            time.sleep(0.1)
        reader = NodeClient(full, directory / "reader.json", "--keep", ",".join(CODECS))
        crowd = NodeClient(decimated, directory / "crowd.json", "--clients", "20")
        reader.wait_for("connected 1", 30)
        crowd.wait_for("connected 20", 30)
        log = directory / "run.mcap"
        go = directory / "go"
        burst = subprocess.Popen([str(BIN / "python"), "-c", BURST, str(go)], env=env)
        n.procs["burst"] = burst
        n.start("controller", "-p", "law:=fuzzy9")
        n.start("plant", "-p", f"simulation.duration:={STEPS / 1000}", "-p", "wait_for_recorder:=true")
        for topic in TOPICS:
            reader.wait_for(f"advertised {topic}", 60)
        # the decimating bridge too has seen the plant's publishers (at nice 10 it lags on a loaded machine: once
        # it discovered them after most of the 0.5 s run, and forwarded 10 of its 25 messages)
        deadline = time.monotonic() + 60
        while not all(f"{topic}: advertised" in n.output("bridge50") for topic in PLANT_DATA):
            assert time.monotonic() < deadline, n.output("bridge50")
            time.sleep(0.05)
        stalled = RawClient(full, receive_buffer=4096)
        subscribe_all(stalled, set(TOPICS))
        garbage_closed = send_garbage(full)
        time.sleep(0.5)  # the bridges' subscriptions match the plant's writers (the recorder starts the run)
        n.start("recorder", "-p", f"output:={log}")
        assert n.procs["plant"].wait(timeout=120) == 0, n.output("plant")
        assert n.procs["recorder"].wait(timeout=30) == 0, n.output("recorder")
        for topic in PLANT_DATA:
            reader.wait_for(f"unadvertised {topic}", 30)
        # its publishers up 4 s before its 0.2 s run (discovery_settle): a plant that ends right after its run was
        # gone before the bridge, which looks at the graph every 0.2 s, saw it under the full suite's load; and
        # the burst only once the bridge has it (a bridge at nice 10 flooded by the burst once missed a plant that
        # lived 2.2 s)
        second = n.start("plant", "-p", "simulation.duration:=0.2", "-p", "discovery_settle:=4.0", key="plant2")
        for topic in PLANT_DATA:
            reader.wait_for(f"advertised {topic}", 30, times=2)
        go.touch()  # the burst: 3000 law records of 8 kB, more than the stalled client's socket and outbox hold
        assert second.wait(timeout=60) == 0, n.output("plant2")
        assert burst.wait(timeout=90) == 0
        time.sleep(1.0)  # (acknowledged is not yet taken: the bridge forwards the last ones of its history)
        for topic in PLANT_DATA:  # the channels of the second run came and went
            reader.wait_for(f"unadvertised {topic}", 30, times=2)
        alive = {k: n.procs[k].poll() is None for k in ("bridge", "bridge50")}
        records = {"reader": reader.finish(), "crowd": crowd.finish()}
        stalled_address = stalled.address
        n.stop_all()  # (the stalled client still connected: the bridge's stop is bounded)
        stalled.sock.close()
        yield {
            "log": log,
            "records": records,
            "alive": alive,
            "garbage_closed": garbage_closed,
            "stalled": stalled_address,
            "bridge": n.output("bridge"),
            "bridge50": n.output("bridge50"),
            "exits": {k: n.procs[k].returncode for k in ("bridge", "bridge50")},
        }
    finally:
        n.stop_all()


def final_account(text: str) -> dict:
    """The account a bridge logs when it stops."""
    return json.loads(re.search(r"stopped: (\{.*\})", text).group(1))


def test_every_contract_channel_is_advertised_with_its_log_schema(live):
    for record in (live["records"]["reader"][0], *live["records"]["crowd"]):
        channels = {c["topic"]: c for c in record["advertised"]}
        assert set(channels) == set(TOPICS), record["errors"]
        for topic, (type_name, _qos) in TOPICS.items():
            c = channels[topic]
            assert (c["encoding"], c["schemaName"], c["schemaEncoding"]) == ("cdr", type_name, "ros2msg")
            assert c["schema"] == MESSAGE_DEFINITIONS[type_name]


def test_the_reader_gets_every_message_forwarded_and_body_accel_equals_the_log(live):
    reader = live["records"]["reader"][0]
    assert not reader["errors"] and reader["closed"] is None
    for topic in PLANT_DATA:
        counts = removed_counts(live["bridge"], topic)  # the first run's account, logged when its channel went
        assert counts["received"] + counts["missed"] == STEPS and counts["decimated"] == 0, (topic, counts)
        assert counts["forwarded"] == counts["received"] >= STEPS - 100, (topic, counts)
    first_run = removed_counts(live["bridge"], BODY_ACCEL)["forwarded"]
    received = [BodyAccel.decode(base64.b64decode(d)) for d in reader["messages"][BODY_ACCEL]["data"][:first_run]]
    logged = {s.step: s for s in read_log(live["log"]).samples[BODY_ACCEL]}
    assert len(received) == first_run and len({s.step for s in received}) == first_run
    for sample in received:
        expected = logged[sample.step]
        assert sample.t == expected.t
        np.testing.assert_array_equal(sample.body, expected.body)
        np.testing.assert_array_equal(sample.engine, expected.engine)
    stamps = reader["messages"][BODY_ACCEL]["timestamps"][:first_run]
    assert [int(t) for t in stamps] == [round(s.t * 1e9) for s in received]  # at the log's time: simulation time


def test_the_layout_loads_from_the_live_run_and_from_the_log(live):
    reader = live["records"]["reader"][0]
    sizes = {}
    for topic, _time, data in iter_raw(live["log"]):  # (the channel names as recorded)
        if topic in CODECS:
            sizes.setdefault(topic, len(CODECS[topic].decode(data)))
    for topic, index, label in plotted():
        live_values = CODECS[topic].decode(base64.b64decode(reader["messages"][topic]["data"][0]))
        assert index < len(live_values) and index < sizes[topic], (topic, index, label)


def test_channels_come_and_go_with_their_publishers_and_a_new_run_is_a_new_session(live):
    reader = live["records"]["reader"][0]
    sessions = [info["sessionId"] for info in reader["serverInfo"]]
    first, second = read_log(live["log"]).run_info["run_id"], final_account(live["bridge"])["run_id"]
    assert sessions[1:] == [first, second] and first != second
    assert [s for s in reader["status"] if s.startswith("run ")] == [f"run {first}", f"run {second}"]
    topics = [c["topic"] for c in reader["advertised"]]
    for topic in PLANT_DATA:
        assert topics.count(topic) == 2, topic  # once per run
    assert topics.count("/shems/damping_cmd") == 1  # the controller outlived the first run
    removed = [c["topic"] for c in reader["advertised"] if c["id"] in reader["unadvertised"]]
    assert sorted(removed) == sorted(2 * [*PLANT_DATA, "/shems/run_info", "/shems/status"])  # each run's


def test_twenty_clients_at_once_get_the_decimated_channels(live):
    crowd = live["records"]["crowd"]
    assert len(crowd) == 20
    period = 1e9 / 50
    for record in crowd:
        assert not record["errors"]
        stamps = [int(t) for t in record["messages"][BODY_ACCEL]["timestamps"]]
        back = next((i for i in range(1, len(stamps)) if stamps[i] < stamps[i - 1]), len(stamps))
        first_run = stamps[:back]  # (until the time goes back: the second run)
        assert all(b - a >= period for a, b in zip(first_run, first_run[1:]))  # at most 50 per simulated s
        assert STEPS / 1000 * 50 - 5 <= len(first_run) <= STEPS / 1000 * 50, len(first_run)
    counts = removed_counts(live["bridge50"], BODY_ACCEL)
    assert counts["forwarded"] + counts["decimated"] == counts["received"] and counts["forwarded"] <= 50


def test_bad_and_stalled_clients_change_nothing(live, tmp_path, params):
    assert live["garbage_closed"] == [True, True]
    assert live["alive"] == {"bridge": True, "bridge50": True} and live["exits"] == {"bridge": 0, "bridge50": 0}
    _reference, batch = _batch_figures(params, "fuzzy9", STEPS / 1000, tmp_path)
    log = read_log(live["log"])
    assert log.statuses[-1]["state"] == "finished" and log.statuses[-1]["counters"]["failsafe_steps"] == 0
    for topic in (MOUNT_STATE, BODY_ACCEL, "/shems/damping_cmd"):
        ordered = sorted(log.samples[topic], key=lambda s: s.step)
        assert [s.step for s in ordered] == list(range(STEPS))
        for got, want in zip(ordered, batch.samples[topic]):
            np.testing.assert_array_equal(got.values(), want.values())


@pytest.mark.parametrize(
    "args,message",
    [
        (["-p", "port:=70000"], "port: 70000 outside [0, 65535]"),
        (["-p", "host:=my-laptop"], "host: 'my-laptop' is not an IP address"),
        (["-p", "max_rate_hz:=-5.0"], "max_rate_hz: -5.0 outside [0.0,"),
        (["-p", "prot:=9000"], "unknown parameter prot (host, port, max_rate_hz)"),
    ],
)
def test_bad_parameters_exit_2_with_one_line(ros_env, args, message):
    proc = subprocess.run(
        [str(BIN / "shems-foxglove"), "--ros-args", *args], env=ros_env, capture_output=True, text=True, timeout=60
    )
    errors = [line for line in proc.stderr.splitlines() if "error" in line.lower()]
    assert proc.returncode == 2 and len(errors) == 1, proc.stderr
    assert errors[0].startswith(f"shems-foxglove: error: {message}") and "Traceback" not in proc.stderr


def test_a_port_in_use_exits_2_with_one_line(ros_env):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        proc = subprocess.run(
            [str(BIN / "shems-foxglove"), "--ros-args", "-p", f"port:={port}"],
            env=ros_env,
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == (
        f"shems-foxglove: error: cannot listen on 127.0.0.1:{port}: Address already in use (os error 98)"
    )
    assert "Traceback" not in proc.stderr


def test_run_distributed_with_the_bridge_on_a_port_in_use_exits_2_before_the_run(ros_env, tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        proc = subprocess.run(
            [
                "bash",
                str(ROOT / "launch_scripts" / "run_distributed.sh"),
                "--out",
                str(tmp_path),
                "--foxglove",
                str(port),
            ],
            env=ros_env,
            capture_output=True,
            text=True,
            timeout=120,
        )
    assert proc.returncode == 2 and "live view" not in proc.stdout
    assert proc.stderr.strip() == (
        f"run_distributed.sh: shems-foxglove exited with 2: shems-foxglove: error: cannot listen on "
        f"127.0.0.1:{port}: Address already in use (os error 98)"
    )
    assert not list(tmp_path.glob("*.mcap"))  # nothing was run


def test_without_the_sdk_the_node_says_what_to_install(ros_env):
    code = "import sys; sys.modules['foxglove'] = None; from shems_foxglove.node import main; sys.exit(main([]))"
    proc = subprocess.run([str(BIN / "python"), "-c", code], env=ros_env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().startswith("shems-foxglove: error: the Foxglove SDK is missing")
    assert proc.stderr.strip().endswith("pip install 'shems[live]'")


def test_a_stalled_client_loses_messages_counted_while_the_reader_gets_all(live):
    account = final_account(live["bridge"])
    law = live["records"]["reader"][0]["messages"][LAW]["count"]
    assert account["channels"][LAW]["forwarded"] == law  # (the controller's records and the burst)
    assert live["stalled"] in account["client_outbox_full"], account
    assert f"outbox for client {live['stalled']} full: it loses the oldest" in live["bridge"]
