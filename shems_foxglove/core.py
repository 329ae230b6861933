"""The bridge's core: which channels it serves, what it forwards and what it counts. No rclpy, no Foxglove SDK.

A channel is a contract topic under the name it resolves to in the bridge's namespace, with the ``ros2msg``
schema the MCAP log writer stores (:data:`shems_msgs_py.contract.MESSAGE_DEFINITIONS`) and ``cdr`` encoding:
Foxglove decodes the bytes itself, so the bridge forwards them as they come. It reads only the time of a data
message (``t`` of an array, the clock's time: the log time it is given, as in the recorder's log, so one layout
serves both) and its ``step`` (to count the steps that never reached the bridge), and the run id of a run_info.
"""

from __future__ import annotations

import ipaddress
import json
import math
import struct
from collections import Counter
from dataclasses import dataclass, field
from typing import Protocol

from shems_msgs_py import cdr
from shems_msgs_py.contract import CLOCK, LAW, MESSAGE_DEFINITIONS, RUN_INFO, STATUS, TOPICS
from shems_msgs_py.log import SAMPLE_TYPES
from shems_msgs_py.run_info import parse_run_info

#: Topics whose messages are documents (JSON in std_msgs/String): never decimated, every one is an event.
DOCUMENTS = (RUN_INFO, STATUS, LAW)
#: The sample codec of each array topic: its fixed prefix gives the offset of ``step`` and ``t``.
_CODECS = {topic: sample.codec for topic, sample in SAMPLE_TYPES.items()}
_STEP_T = struct.Struct("<2d")


class BridgeError(ValueError):
    """A bridge setting that cannot be used (host, port, rate)."""


def check_address(host: str, port: int) -> bool:
    """Validate the listening address; True when it is a loopback address (only this machine can connect).

    ``host`` is an IPv4 or IPv6 address or ``localhost``; ``port`` 0 (any free port, told in the log) to 65535.
    """
    if not 0 <= port <= 65535:
        raise BridgeError(f"port: {port} is not a TCP port (0-65535)")
    if host == "localhost":
        return True
    try:
        address = ipaddress.ip_address(host)
    except ValueError:
        raise BridgeError(f"host: {host!r} is not an IP address (127.0.0.1; 0.0.0.0: every interface)") from None
    return address.is_loopback


def schema(topic: str) -> tuple[str, bytes]:
    """The schema name and ``ros2msg`` definition of contract ``topic`` (dependencies appended as rosbag2 does)."""
    type_name = TOPICS[topic][0]
    return type_name, MESSAGE_DEFINITIONS[type_name].encode()


def stamp(topic: str, data: bytes) -> tuple[int | None, int | None]:
    """``(step, time ns)`` of a data message of contract ``topic``: (None, clock time) for /clock, (None, None) for
    a document or bytes whose time cannot be read (forwarded all the same, at the latest time)."""
    if topic == CLOCK:
        try:
            time_ns = cdr.decode_clock(data)
        except cdr.CdrError:
            return None, None
        return None, time_ns if time_ns >= 0 else None  # (a negative time, no log time: it killed the server's log)
    codec = _CODECS.get(topic)
    if codec is None:
        return None, None
    prefix = codec._prefix
    if len(data) == codec._length and data.startswith(prefix):  # the bytes the plant and controller write
        step, t = _STEP_T.unpack_from(data, len(prefix))
    else:
        try:
            _dims, values = cdr.decode_float64_array(data)
            step, t = float(values[0]), float(values[1])
        except (cdr.CdrError, IndexError):
            return None, None
    if not (0.0 <= t < 9.2e9 and 0 <= step < 2**53 and step == math.floor(step)):
        return None, None
    return int(step), round(t * 1e9)


def run_of(data: bytes) -> tuple[str, int] | None:
    """The run id and control period (ns) of a complete, valid run_info (:func:`shems_msgs_py.run_info.parse_run_info`),
    else None."""
    try:
        document = json.loads(cdr.decode_string(data))
        run = parse_run_info(document) if isinstance(document, dict) else None
    except (cdr.CdrError, ValueError, RecursionError):
        return None
    return None if run is None else (run.run_id, run.period_ns)


class Sink(Protocol):
    """Where the bridge's channels go: the Foxglove WebSocket server (``shems_foxglove.server``) or a test's."""

    def advertise(self, name: str, schema_name: str, definition: bytes) -> None: ...
    def unadvertise(self, name: str) -> None: ...
    def log(self, name: str, data: bytes, time_ns: int) -> None: ...
    def new_session(self, run_id: str) -> None: ...


@dataclass
class ChannelAccount:
    """What happened to the messages of one channel in the current run (since its time last went back)."""

    received: int = 0  #: messages taken from ROS
    forwarded: int = 0  #: handed to the server (each subscribed client gets a copy, or loses it when too slow)
    decimated: int = 0  #: skipped by ``max_rate_hz``
    #: steps before the latest received one that never reached the bridge (best-effort subscription; from step 0 of
    #: the run, so a bridge that matched late counts the start; on the command topic also the fail-safe steps)
    missed: int = 0
    last_step: int | None = None
    last_ns: int = 0  #: simulation time of the latest message, ns
    next_ns: int = 0  #: simulation time of the next message to forward under decimation

    def as_dict(self) -> dict[str, int]:
        return {k: getattr(self, k) for k in ("received", "forwarded", "decimated", "missed")}


@dataclass
class Bridge:
    """Forwards the messages of the contract topics to a :class:`Sink`, decimated per channel to at most
    ``max_rate_hz`` messages per second of simulation time (0: every message). ``names`` maps each contract
    topic to the name it resolves to in the bridge's namespace (remaps applied)."""

    sink: Sink
    names: dict[str, str]
    max_rate_hz: float = 0.0
    run_id: str | None = None
    runs: int = 0  #: runs seen (new run ids)
    latest_ns: int = 0  #: the latest simulation time of the run, ns: the time of documents
    period_ns: int = 0  #: the run's control period, ns (from its run_info; 0: not known yet)
    open: set[str] = field(default_factory=set)  #: contract topics advertised now
    accounts: dict[str, ChannelAccount] = field(default_factory=dict)
    client_overflows: Counter = field(default_factory=Counter)  #: client address -> outbox-full notices

    def __post_init__(self) -> None:
        if not (math.isfinite(self.max_rate_hz) and self.max_rate_hz >= 0):
            raise BridgeError(f"max_rate_hz: {self.max_rate_hz} is not a rate >= 0 (0: every message)")
        self.interval_ns = round(1e9 / self.max_rate_hz) if self.max_rate_hz > 0 else 0
        self.accounts = {topic: ChannelAccount() for topic in self.names}

    def advertise(self, topic: str) -> None:
        """Open the channel of ``topic`` (its publisher appeared)."""
        if topic not in self.open:
            self.sink.advertise(self.names[topic], *schema(topic))
            self.open.add(topic)

    def unadvertise(self, topic: str) -> None:
        """Close the channel of ``topic`` (its last publisher went)."""
        if topic in self.open:
            self.sink.unadvertise(self.names[topic])
            self.open.discard(topic)

    def on_message(self, topic: str, data: bytes) -> None:
        """A message of contract ``topic``, serialized as it came from ROS."""
        if topic == RUN_INFO:
            run = run_of(data)
            if run is not None and run[0] != self.run_id:
                self.start_run(*run)
        step, time_ns = stamp(topic, data)
        if topic == CLOCK and time_ns is not None and self.period_ns:
            step = time_ns // self.period_ns  # (the clock's step, by the run's control period)
        account = self.accounts[topic]
        if time_ns is not None and time_ns < account.last_ns:  # time went back: the next run on this channel
            account = self.accounts[topic] = ChannelAccount()
        account.received += 1
        if step is not None:  # (a run starts at step 0: the steps before the channel's first message are missed too)
            last = -1 if account.received == 1 else account.last_step
            if last is not None:
                account.missed += max(step - last - 1, 0)
            account.last_step = step if last is None else max(step, last)
        if time_ns is None:  # a document (or a message without a time of its own): at the latest time, as in the log
            time_ns = self.latest_ns
        else:
            account.last_ns = time_ns
            self.latest_ns = max(self.latest_ns, time_ns)
        if self.interval_ns and topic not in DOCUMENTS:
            if time_ns < account.next_ns:
                account.decimated += 1
                return
            account.next_ns = time_ns + self.interval_ns
        self.sink.log(self.names[topic], data, time_ns)
        account.forwarded += 1

    def start_run(self, run_id: str, period_ns: int) -> None:
        """A run_info of another run id: the clients start a new session (Foxglove clears what it holds). (Each
        channel's counts start again when its time goes back.)"""
        self.run_id, self.period_ns = run_id, period_ns
        self.runs += 1
        self.latest_ns = 0
        self.sink.new_session(run_id)

    def account(self, state: str, clients: int) -> dict:
        """The bridge's status: per channel (open now or with messages in this run) what was received, forwarded,
        decimated and missed in this run, and the server's outbox-full notices per client address (a client too
        slow to take what it subscribed to)."""
        return {
            "state": state,
            "run_id": self.run_id,
            "runs": self.runs,
            "clients": clients,
            "max_rate_hz": self.max_rate_hz,
            "channels": {
                name: self.accounts[t].as_dict()
                for t, name in self.names.items()
                if t in self.open or self.accounts[t].received
            },
            "missed": sum(a.missed for a in self.accounts.values()),
            "client_outbox_full": dict(self.client_overflows),
        }
