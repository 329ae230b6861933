"""The Foxglove bridge's core (no ROS, no SDK) and the Foxglove layout against the contract.

The bridge against real nodes and the official client: tests/test_foxglove_live.py."""

import ast
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from shems_foxglove.core import Bridge, BridgeError, check_address, schema, stamp
from shems_msgs_py import cdr
from shems_msgs_py.contract import BODY_ACCEL, CLOCK, LAW, MESSAGE_DEFINITIONS, RUN_INFO, STATUS, TOPICS
from shems_msgs_py.log import SAMPLE_TYPES
from shems_msgs_py.run_info import encode_json
from shems_msgs_py.samples import BodyAccel, DampingCommand

ROOT = Path(__file__).resolve().parents[1]
LAYOUT = json.loads((ROOT / "docs" / "foxglove" / "shems-layout.json").read_text())
CODECS = {topic: sample.codec for topic, sample in SAMPLE_TYPES.items()}
PATH = re.compile(r"^(/[\w/]+)\.data\[(\d+)\]$")


def element_names(topic: str) -> list[str]:
    """``field element`` of every value of a contract array, from its layout labels (``z_rel:1,2,3,4`` gives
    ``z_rel 1`` .. ``z_rel 4``; ``step`` and ``t`` themselves)."""
    names = []
    for label, size in CODECS[topic].fields:
        field, _, elements = label.partition(":")
        names += [f"{field} {e}" for e in elements.split(",")] if elements else [field] * size
    return names


def plotted() -> list[tuple[str, int, str]]:
    """(topic, index, label) of every series of every plot of the layout."""
    out = []
    for panel, config in LAYOUT["configById"].items():
        if panel.startswith("Plot!"):
            for series in config["paths"]:
                match = PATH.match(series["value"])
                assert match, f"{panel}: {series['value']} is not a path into a contract array"
                out.append((match.group(1), int(match.group(2)), series["label"]))
    return out


def test_every_plotted_path_exists_in_its_message_and_is_labelled_by_its_field():
    for topic, index, label in plotted():
        assert topic in CODECS, f"{topic}: not a contract array topic"
        names = element_names(topic)
        assert index < len(names), f"{topic}.data[{index}]: the message has {len(names)} values"
        assert label.startswith((names[index] + " ", names[index] + ",")), (topic, index, label)


def test_layout_shows_what_the_issue_names():
    series = {(topic, index) for topic, index, _ in plotted()}
    wanted = {
        BODY_ACCEL: ["body z_b", "body phi", "body theta"],
        "/shems/mount_state": [f"{q} {m}" for q in ("z_rel", "zdot_rel") for m in "1234"],
        "/shems/damping_cmd": [f"c_semi {m}" for m in "1234"],
        "/shems/excitation": ["road fl", "road fr", "road rl", "road rr", "engine F_ez", "engine M_ex", "engine M_ey"],
    }
    for topic, names in wanted.items():
        for name in names:
            assert (topic, element_names(topic).index(name)) in series, f"{topic} {name} is not plotted"
    tables = {c["topicPath"] for p, c in LAYOUT["configById"].items() if p.startswith("Table!")}
    assert tables == {STATUS, LAW}


def test_layout_panels_are_placed_once():
    def leaves(node) -> list[str]:
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    placed = leaves(LAYOUT["layout"])
    assert sorted(placed) == sorted(LAYOUT["configById"]) and len(set(placed)) == len(placed)


class Sink:
    """What the bridge hands the server, kept."""

    def __init__(self):
        self.channels, self.logged, self.sessions = {}, [], []

    def advertise(self, name, schema_name, definition):
        self.channels[name] = (schema_name, definition)

    def unadvertise(self, name):
        del self.channels[name]

    def log(self, name, data, time_ns):
        assert 0 <= time_ns < 2**64, time_ns  # the SDK's log_time is a u64 (a negative one raised OverflowError)
        self.logged.append((name, data, time_ns))

    def new_session(self, run_id):
        self.sessions.append(run_id)


def body(step: int) -> bytes:
    return BodyAccel(step, 1e-3 * step, np.array([0.1, -0.2, 0.3]) * step, np.zeros(3)).encode()


def run_info(run_id: str) -> bytes:
    document = {
        "run_id": run_id,
        "mode": "lockstep",
        "n_steps": 100,
        "period_ns": 1_000_000,
        "parameters": {"mounts": {"c_semi_min": 0.0, "c_semi_max": 2000.0}},
        "law": {"name": "passive"},
        "node": "/shems_plant",
    }
    return encode_json(document)


def bridge(rate: float = 0.0) -> tuple[Bridge, Sink]:
    sink = Sink()
    b = Bridge(sink, {topic: "/car1" + topic for topic in TOPICS}, rate)
    for topic in TOPICS:
        b.advertise(topic)
    return b, sink


def test_channels_carry_the_logs_schemas_under_the_resolved_names():
    b, sink = bridge()
    assert set(sink.channels) == {"/car1" + t for t in TOPICS}
    assert sink.channels["/car1/clock"] == ("rosgraph_msgs/msg/Clock", MESSAGE_DEFINITIONS[TOPICS[CLOCK][0]].encode())
    assert schema(BODY_ACCEL)[1].startswith(b"# Please look at the MultiArrayLayout")
    b.unadvertise(CLOCK)
    assert "/car1/clock" not in sink.channels and CLOCK not in b.open


def test_bytes_forwarded_unchanged_at_the_sample_time_documents_at_the_latest():
    b, sink = bridge()
    b.on_message(RUN_INFO, run_info("r1"))
    for k in range(3):
        b.on_message(BODY_ACCEL, body(k))
    b.on_message(STATUS, encode_json({"state": "running"}))
    b.on_message(CLOCK, cdr.encode_clock(5_000_000))
    assert [(n, t) for n, _, t in sink.logged] == [
        ("/car1/shems/run_info", 0),
        ("/car1/shems/body_accel", 0),
        ("/car1/shems/body_accel", 1_000_000),
        ("/car1/shems/body_accel", 2_000_000),
        ("/car1/shems/status", 2_000_000),
        ("/car1/clock", 5_000_000),
    ]
    assert sink.logged[2][1] == body(1)
    assert stamp(BODY_ACCEL, body(7)) == (7, 7_000_000)


def test_decimation_per_channel_by_simulation_time_documents_never():
    b, sink = bridge(rate=100.0)
    for k in range(100):  # 0.1 s at 1 kHz
        b.on_message(BODY_ACCEL, body(k))
        b.on_message(CLOCK, cdr.encode_clock(k * 1_000_000))
        b.on_message(STATUS, encode_json({"k": k}))
    steps = [BodyAccel.decode(d).step for n, d, _ in sink.logged if n.endswith("body_accel")]
    assert steps == list(range(0, 100, 10))
    assert sum(n.endswith("clock") for n, _, _ in sink.logged) == 10
    assert sum(n.endswith("status") for n, _, _ in sink.logged) == 100
    assert b.accounts[BODY_ACCEL].as_dict() == {"received": 100, "forwarded": 10, "decimated": 90, "missed": 0}


def test_missed_steps_counted_from_step_0_and_a_new_run_starts_a_session_and_the_counts():
    b, sink = bridge()
    b.on_message(RUN_INFO, run_info("r1"))
    for k in [*range(3, 50), *range(60, 100)]:  # matched at step 3, lost 50..59
        b.on_message(BODY_ACCEL, body(k))
        b.on_message(CLOCK, cdr.encode_clock(k * 1_000_000))
    assert b.accounts[BODY_ACCEL].missed == 13 and b.accounts[CLOCK].missed == 13
    account = b.account("serving", clients=2)
    assert account["missed"] == 26 and account["run_id"] == "r1" and account["clients"] == 2
    b.on_message(RUN_INFO, run_info("r1"))  # the same run again: no new session
    assert sink.sessions == ["r1"]
    b.on_message(RUN_INFO, run_info("r2"))
    b.on_message(BODY_ACCEL, body(0))
    assert sink.sessions == ["r1", "r2"] and b.runs == 2
    assert b.accounts[BODY_ACCEL].as_dict() == {"received": 1, "forwarded": 1, "decimated": 0, "missed": 0}


def test_bad_bytes_are_forwarded_at_the_latest_time_and_not_counted_as_steps():
    b, sink = bridge()
    b.on_message(BODY_ACCEL, body(4))
    for junk in (b"", b"\x00\x01\x00\x00garbage", DampingCommand(2, float("nan"), np.zeros(4)).encode()):
        b.on_message(BODY_ACCEL, junk)
    b.on_message(RUN_INFO, encode_json({"run_id": "incomplete"}))  # not a run_info: no session
    b.on_message(CLOCK, cdr.encode_clock(-5_000_000_000))  # `ros2 topic pub /clock ... {clock: {sec: -5}}`
    assert [t for _, _, t in sink.logged] == [4_000_000] * 6 and sink.sessions == []
    assert b.accounts[BODY_ACCEL].missed == 4


@pytest.mark.parametrize(
    "host,port,loopback,error",
    [
        ("127.0.0.1", 8765, True, None),
        ("localhost", 0, True, None),
        ("::1", 8765, True, None),
        ("0.0.0.0", 8765, False, None),
        ("127.0.0.1", 70000, None, "port: 70000 is not a TCP port"),
        ("my-laptop", 8765, None, "host: 'my-laptop' is not an IP address"),
    ],
)
def test_address(host, port, loopback, error):
    if error:
        with pytest.raises(BridgeError, match=re.escape(error)):
            check_address(host, port)
    else:
        assert check_address(host, port) is loopback


@pytest.mark.parametrize("rate", [-1.0, float("nan"), float("inf")])
def test_bad_rate(rate):
    with pytest.raises(BridgeError, match="max_rate_hz"):
        Bridge(Sink(), {}, rate)


def test_the_core_imports_without_the_sdk():
    code = "import sys; sys.modules['foxglove'] = None; import shems_foxglove.core; assert 'rclpy' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def test_the_sdk_only_in_server_py():
    """The Foxglove SDK is imported by shems_foxglove/server.py alone (docs/architecture.md), anywhere in shems."""
    offenders = []
    for path in ROOT.glob("shems_*/**/*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            names += [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            if any(n.split(".")[0] == "foxglove" for n in names) and path.relative_to(ROOT).as_posix() != (
                "shems_foxglove/server.py"
            ):
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not offenders
