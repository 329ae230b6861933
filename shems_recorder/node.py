"""``shems-recorder``: ROS 2 node ``shems_recorder``, writes every contract topic to an MCAP log.

Messages are taken serialized (no decode, no re-encode) and recorded under the names the topics resolve to
in the recorder's namespace, remappings included. log_time is the sample's own simulation time: the ``t``
field of the arrays, the clock's time; run_info and status take the latest time. Small chunks keep a killed
recorder's loss under ~0.1 s.

The recorder ends on the plant's final status (finished or failed), once it holds every sample the status says
the plant published (``last_step`` on the state, body and excitation topics and /clock, ``last_command_step`` on
the commands; not the commands of a controller the plant declared lost with its liveliness lapsed, in practice
its last one: a dead writer repairs nothing, and a controller cut off from the plant as well as from this
recorder, whose link heals within DRAIN_TIMEOUT, has that command marked lost rather than waited for), or
DRAIN_TIMEOUT (10 s) after the status: a reliable writer repairs a loss at its next heartbeat (every 0.1 s from
our nodes, 3 s with Fast DDS's default), so a short link cut at the end is still recorded whole. What it still
misses then is named in its status and metadata record (``missing``: per topic, how many steps and the first one).

The run recorded is the one of the first complete, valid run_info (never a status or law record: one stray
String must not take the recorder over). The recorder never stops on a message: a message whose time cannot be
read is recorded at the latest time, one of another run (another run id) is dropped, and every such case is
counted by reason, logged, published on ``shems/recorder_status`` and stored in the log's ``shems_recorder``
metadata record when it closes.

The output is replaced once the first message is recorded: a recorder that records nothing (the run it was
started for never came: a plant that refused its parameters) leaves an earlier log at its path as it was.
"""

from __future__ import annotations

import functools
import json
import math
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy

from shems_msgs_py import cdr
from shems_msgs_py.contract import (
    BODY_ACCEL,
    CLOCK,
    DAMPING_CMD,
    DRAIN_TIMEOUT,
    EXCITATION,
    LAW,
    MOUNT_STATE,
    RECORDER_NODE,
    RECORDER_STATUS,
    RUN_INFO,
    STATUS,
    TOPICS,
    relative_name,
)
from shems_msgs_py.log import SAMPLE_TYPES, LogWriter
from shems_msgs_py.node import RosArgumentError, make_executor, message_class, qos_profile, spin_for
from shems_msgs_py.node import init as ros_init
from shems_msgs_py.run_info import RECORDER_LOSS, encode_json, parse_run_info
from shems_msgs_py.samples import SampleError

#: Chunk size: ~0.1 s of data at 1 kHz.
CHUNK_BYTES = 64 * 1024
#: Largest log time, ns: MCAP times are uint64; int64 keeps them valid for every ROS time type (292 years).
MAX_TIME_NS = 2**63 - 1
#: Name of the MCAP metadata record with the recorder's own account (key ``json``).
RECORDER_METADATA = "shems_recorder"
#: Longest wait, wall s, after SIGINT / SIGTERM for the plant's final status (or the plant's leaving the graph):
#: a terminal's Ctrl-C stops all three nodes at once, and the plant publishes its "interrupted" status within
#: 0.1 s of its stop (its loops check the stop at every wait) and waits 3 s for its acknowledgement (1 s was seen
#: too short on a loaded 2-core machine); 4 s cover that and stay below the 5 s after which run_distributed.sh
#: kills what is left. A second signal closes at once.
STOP_GRACE = 4.0


class MessageTimeError(ValueError):
    """A message whose simulation time cannot be read."""


def message_stamp(topic: str, data: bytes) -> tuple[float | None, int]:
    """Step and simulation time (ns) of a data message of contract ``topic``: the array's ``step`` and ``t``, or
    None and the clock's time. An array's are read only when it has the topic's layout (labels and sizes): the
    first two values of any other array are no step and time.

    Raises:
        MessageTimeError: the bytes are not the topic's message (type, layout), or ``t`` is not a time (NaN,
            negative, huge).
    """
    try:
        if topic == CLOCK:
            return None, cdr.decode_clock(data)
        step, t = SAMPLE_TYPES[topic].codec.step_time(data)
    except (cdr.CdrError, SampleError) as exc:
        raise MessageTimeError(f"undecodable ({exc})") from None
    if not 0.0 <= t <= MAX_TIME_NS / 1e9:
        raise MessageTimeError(f"t = {t} s is not a time")
    return step, round(t * 1e9)


class StepLedger:
    """Which steps of the run the recorder holds on each data topic: one byte per step and topic, sized by the
    run's step count (from run_info), so that no message, however wrong its step, makes it grow.

    Steps seen before the run_info came in are kept (up to PENDING_LIMIT) and entered when it does.
    """

    #: Topics whose every step the plant publishes (clock by its time), and the command topic (fail-safe steps
    #: have no command, so only the last command the plant received is expected).
    PLANT_TOPICS = (CLOCK, MOUNT_STATE, BODY_ACCEL, EXCITATION)
    PENDING_LIMIT = 100_000

    def __init__(self) -> None:
        self.n_steps: int | None = None
        self.period_ns = 0
        self.seen: dict[str, bytearray] = {}
        self.pending: list[tuple[str, float | None, int]] = []
        self.expected: dict[str, int] | None = None  #: topic -> last step the final status says was published

    def size(self, n_steps: object, period_ns: object) -> None:
        """Take the run's step count and control period (ns) from its run_info (ignored when not integers > 0)."""
        if self.n_steps is not None:
            return
        if not (isinstance(n_steps, int) and n_steps > 0 and isinstance(period_ns, int) and period_ns > 0):
            return
        self.n_steps, self.period_ns = n_steps, period_ns
        self.seen = {topic: bytearray(n_steps) for topic in (*self.PLANT_TOPICS, DAMPING_CMD)}
        pending, self.pending = self.pending, []
        for entry in pending:
            self.mark(*entry)

    def mark(self, topic: str, step: float | None, time_ns: int) -> None:
        """Enter a message of data ``topic`` with its step (None: the clock, by its time)."""
        if self.n_steps is None:
            if len(self.pending) < self.PENDING_LIMIT:
                self.pending.append((topic, step, time_ns))
            return
        k = time_ns / self.period_ns if step is None else step
        if 0 <= k < self.n_steps and k == int(k):  # (NaN compares False, before int() could raise on it)
            self.seen[topic][int(k)] = 1

    def expect(self, final: dict) -> None:
        """Take what the plant's final status says it published (``last_step``, ``last_command_step``)."""
        last, command = final.get("last_step"), final.get("last_command_step")
        self.expected = {t: last for t in self.PLANT_TOPICS if isinstance(last, int)}
        if isinstance(command, int):
            self.expected[DAMPING_CMD] = command

    def missing(self) -> dict[str, dict[str, int]]:
        """Contract topic -> ``{"steps": how many, "first": the first}`` of the expected steps not held (the
        commands: only the last one received by the plant is checked); {} when all are in or nothing is known."""
        if not self.expected or self.n_steps is None:
            return {}
        out = {}
        for topic, last in self.expected.items():
            held = self.seen[topic]
            steps = range(last, last + 1) if topic == DAMPING_CMD else range(min(last + 1, self.n_steps))
            absent = len(steps) - held[steps.start : steps.stop].count(1)
            if absent:
                out[topic] = {"steps": absent, "first": steps.start + held[steps.start : steps.stop].index(0)}
        return out


class QosSwitch:
    """The switch of a topic's subscription from transient-local to volatile, make-before-break: both take
    messages until the volatile one has matched every publisher (for one adapt period, so that the old queue
    is taken), then the old one goes. A publisher matched by both delivers each message twice meanwhile: the
    second copy of identical bytes, on the other subscription, is dropped (a data message's bytes hold its step
    and time, so two different samples never pair). Copies wait for their twins until PAIRING_S after the old
    one went: messages it had queued are still delivered then (seen: two copies of a step written back to
    back after the destroy)."""

    PAIRING_S = 2.0

    def __init__(self, old: Any, new: Any) -> None:
        self.old, self.new = old, new
        #: durable? -> bytes -> copies taken by that subscription with no twin yet
        self.unpaired: dict[bool, Counter] = {True: Counter(), False: Counter()}
        self.matched_at: float | None = None  #: when the new one was first seen matching every publisher
        self.closed_at: float | None = None  #: when the old one was destroyed

    def duplicate(self, durable: bool, data: bytes) -> bool:
        """True when ``data`` is the second copy of a message already taken by the other subscription."""
        other = self.unpaired[not durable]
        if other[data]:
            other[data] -= 1
            if not other[data]:
                del other[data]
            return True
        self.unpaired[durable][data] += 1  # (also after the old one went: its queued messages still come in)
        return False

    def advance(self, node: Node, publishers: int, now: float) -> bool:
        """Destroy the old subscription once the new one has matched ``publishers`` for one adapt period;
        True when the switch is over (PAIRING_S later)."""
        if self.old is None:
            return now - (self.closed_at or now) >= self.PAIRING_S
        if self.new.get_publisher_count() < publishers:
            self.matched_at = None
        elif self.matched_at is None:
            self.matched_at = now
        elif now > self.matched_at:
            node.destroy_subscription(self.old)
            self.old, self.closed_at = None, now
        return False


class RecorderNode(Node):
    #: Documents with a run id held until the run_info is in (a plant publishes run_info before any status)
    HELD_DOCUMENTS_LIMIT = 1000

    def __init__(self) -> None:
        super().__init__(RECORDER_NODE)
        self.declare_parameter(
            "output",
            "shems_run.mcap",
            ParameterDescriptor(
                description="MCAP file to write (parent directories are created)",
                type=ParameterType.PARAMETER_STRING,
                read_only=True,
                dynamic_typing=True,
            ),
        )  # dynamic: `-p output:=5` gets our message, not rcl's
        path = self.get_parameter("output").value
        if not isinstance(path, str) or not path:
            raise ValueError(f"output: expected a file path, got {path!r}")
        #: contract topic -> the name it resolves to here (namespace and remapping applied)
        self.names = {topic: self.resolve_topic_name(relative_name(topic)) for topic in TOPICS}
        self.output = Path(path)
        self.earlier = _claim(self.output)  #: an earlier log is at the path (left as it is until a message comes)
        self._writer: LogWriter | None = None
        self.last_ns = 0
        self.finished_at: float | None = None  #: wall time (monotonic, s) of the plant's final status (None: not yet)
        #: the plant's last word on the controller: lost with its liveliness lapsed (a dead process: its last
        #: command, if the plant had it and this recorder not, can no longer come), not back since
        self.controller_dead = False
        self.ledger = StepLedger()  #: the steps held per data topic, against the plant's final status
        self.run_id: str | None = None  #: run id of the first complete, valid run_info
        #: (contract topic, message) of run_info/status/law documents with a run id, before the run is known
        self.pending: list[tuple[str, bytes]] = []
        self.untimed: Counter = Counter()  #: topic -> messages recorded at the latest time (no time of their own)
        self.dropped: Counter = Counter()  #: "topic: reason" -> messages not recorded
        self.subscriptions_by_topic: dict[str, tuple[Any, bool]] = {}  #: topic -> (subscription, transient-local)
        self.switches: dict[str, QosSwitch] = {}  #: topic -> its switch to volatile, while under way
        self.status_pub = self.create_publisher(
            message_class(STATUS), relative_name(RECORDER_STATUS), qos_profile(RUN_INFO)
        )
        self.spinner = make_executor(self)  #: the executor that runs this node's callbacks
        self.adapt()
        self.get_logger().info(f"recording to {path}: " + ", ".join(self.names.values()))

    @property
    def writer(self) -> LogWriter:
        """The log, opened (an earlier file at the path replaced) when the first message is recorded."""
        if self._writer is None:
            topics = {self.names[t]: TOPICS[t] for t in TOPICS}
            self._writer = LogWriter(self.output, chunk_size=CHUNK_BYTES, topics=topics)
        return self._writer

    @property
    def written(self) -> int:
        """Messages written to the log so far."""
        return self._writer.count if self._writer is not None else 0

    # -- subscriptions --------------------------------------------------------------------------
    def adapt(self) -> None:
        """Subscribe to each topic once it has publishers, with the QoS they offer (called every 0.2 s).

        As rosbag2 does (ros2/rosbag2 jazzy, ``rosbag2_storage/src/rosbag2_storage/qos.cpp``,
        ``Rosbag2QoS::adapt_request_to_offers``): transient-local when every publisher offers it, so that a
        late-joined recorder still gets the stored history; volatile when any publisher is volatile (``ros2
        topic pub``), so that it is matched and recorded too. A volatile publisher that appears later turns a
        transient-local subscription into a volatile one, make-before-break (see :class:`QosSwitch`).
        """
        now = time.monotonic()
        for topic, name in self.names.items():
            offers = self.get_publishers_info_by_topic(name)
            switch = self.switches.get(topic)
            if switch is not None and switch.advance(self, len(offers), now):
                del self.switches[topic]
            if not offers:
                continue
            durable = all(o.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for o in offers)
            current = self.subscriptions_by_topic.get(topic)
            if current is not None and (current[1] == durable or not current[1]):
                continue
            if current is not None:
                self.get_logger().warning(
                    f"{name}: a volatile publisher joined; recording it volatile from now on (the transient-local "
                    f"subscription is kept until the volatile one has matched every publisher)"
                )
            # keep all: a burst never pushes a sample out before it is taken (run_info's contract depth is 1,
            # so a depth-1 history lost messages of a burst unrecorded); writers keep the last samples, so a
            # slow recorder never holds the plant back
            sub = self.create_subscription(
                message_class(topic),
                name,
                functools.partial(self._on_message, topic, durable),
                qos_profile(topic, late_joiner=durable, keep_all=True),
                raw=True,
            )
            if current is not None:
                self.switches[topic] = QosSwitch(current[0], sub)
            self.subscriptions_by_topic[topic] = (sub, durable)

    # -- messages ---------------------------------------------------------------------------------
    def _refuse(self, topic: str, reason: str) -> None:
        key = f"{self.names[topic]}: {reason}"
        self.dropped[key] += 1
        if self.dropped[key] == 1:
            self.get_logger().warning(f"not recorded: {key}")

    def _on_message(self, topic: str, durable: bool, data: bytes) -> None:
        """A message of ``topic`` taken by its transient-local (``durable``) or volatile subscription."""
        switch = self.switches.get(topic)
        if switch is not None and switch.duplicate(durable, data):
            return
        try:
            self._record(topic, data)
        except Exception as exc:
            self._refuse(topic, f"{type(exc).__name__}: {exc}")

    def _record(self, topic: str, data: bytes) -> None:
        name = self.names[topic]
        if topic in (RUN_INFO, STATUS, LAW):
            return self._record_document(topic, data)
        try:
            step, time_ns = message_stamp(topic, data)
        except MessageTimeError as exc:
            self.untimed[f"{name}: {exc}"] += 1
            if sum(self.untimed.values()) == 1:
                self.get_logger().warning(f"{name}: message recorded at the latest time: {exc}")
            step, time_ns = math.nan, self.last_ns
        self.writer.write(name, time_ns, data)
        self.ledger.mark(topic, step, time_ns)
        self.last_ns = max(self.last_ns, time_ns)

    def _record_document(self, topic: str, data: bytes) -> None:
        """Record a run_info, status or law record. The run recorded is set only by a complete, valid run_info
        (:func:`parse_run_info`): a stray String (a status "finished" of run "fake", a bare run_info, the law
        record of a controller's earlier run) must neither end the recording nor make it refuse the real run.
        A document with a run id that comes before the run is known waits (up to HELD_DOCUMENTS_LIMIT) and is
        recorded or refused once it is; the final status (finished or failed) of the run recorded ends it."""
        name = self.names[topic]
        document = _json_object(data)
        if document is None:
            self.untimed[f"{name}: not a JSON object"] += 1
        run_id = document.get("run_id") if document is not None else None
        if topic == RUN_INFO and self.run_id is None and document is not None:
            try:
                run = parse_run_info(document)
            except ValueError:
                pass  # (recorded, or held below when it has a run id: it sets nothing)
            else:
                self.ledger.size(run.n_steps, run.period_ns)
                self.run_id = run.run_id
                self.get_logger().info(f"recording run {run.run_id} ({run.n_steps} steps)")
                self.writer.write_raw_run_info(self.last_ns, data, name)
                pending, self.pending = self.pending, []
                for held_topic, held in pending:
                    self._record_document(held_topic, held)
                return
        if isinstance(run_id, str):
            if self.run_id is None:
                if len(self.pending) < self.HELD_DOCUMENTS_LIMIT:
                    self.pending.append((topic, data))
                else:
                    self._refuse(topic, "run id before any valid run_info, and too many of them held")
                return
            if run_id != self.run_id:
                return self._refuse(topic, f"message of another run (run id {run_id}, recording {self.run_id})")
        ours = self.run_id is not None and run_id == self.run_id
        if topic == RUN_INFO and ours:
            self.writer.write_raw_run_info(self.last_ns, data, name)
        else:
            self.writer.write(name, self.last_ns, data)  # (a run_info that is not the run's: no metadata record)
        if topic == STATUS and document is not None and ours:
            event = document.get("event")
            if event in ("controller_lost", "controller_back"):
                self.controller_dead = event == "controller_lost" and document.get("controller_alive") == 0
            if document.get("state") in ("finished", "failed"):
                self.finished_at = time.monotonic()
                self.ledger.expect(document)

    @property
    def finished(self) -> bool:
        """True once the plant's final status (finished or failed) of this run is recorded."""
        return self.finished_at is not None

    def done(self) -> bool:
        """True once the plant's final status is in and so is every sample it names (but the commands of a dead
        controller, in practice its last: a SIGKILL can land between its reaching the plant and its reaching this
        recorder, and the writer that would repair it is gone), or DRAIN_TIMEOUT has passed. What is missing at
        the close is marked in the log either way."""
        if self.finished_at is None:
            return False
        missing = set(self.ledger.missing()) - ({DAMPING_CMD} if self.controller_dead else set())
        return not missing or time.monotonic() - self.finished_at >= DRAIN_TIMEOUT

    # -- account ----------------------------------------------------------------------------------
    def account(self, state: str) -> dict[str, Any]:
        """The recorder's own status: messages written, recorded at the latest time and dropped, by reason, and
        (after the plant's final status) the steps still missing per topic."""
        return {
            "state": state,
            "node": self.get_fully_qualified_name(),
            "output": str(self.output),
            "run_id": self.run_id,
            "written": self.written,
            "recorded_at_latest_time": dict(self.untimed),
            "dropped": dict(self.dropped),
            "missing": {self.names[t]: v for t, v in self.ledger.missing().items()},
        }

    def may_stop(self) -> bool:
        """True once a stopped recorder may close: the plant's final status is in (its last samples come before
        it), or no node publishes the plant's status any more (the plant is gone, or there never was one)."""
        return self.finished or self.count_publishers(self.names[STATUS]) == 0

    def publish_account(self, state: str = "recording") -> None:
        self.status_pub.publish(encode_json(self.account(state)))

    def close(self) -> None:
        if self._writer is None and not self.pending and self.earlier:
            self.get_logger().warning(f"recorded nothing: the earlier log {self.output} is left as it was")
            self.publish_account("closed")
            return
        for topic, data in self.pending:  # no run_info came: nothing to tell them from the run's, so recorded
            self.writer.write(self.names[topic], self.last_ns, data)
        self.pending = []
        account = self.account("closed")
        try:
            if account["missing"]:  # (the log carries the loss itself: analysis marks the run)
                loss = {key: account[key] for key in ("run_id", "node", "missing")}
                self.writer.write(self.names[STATUS], self.last_ns, encode_json({"state": RECORDER_LOSS, **loss}))
            self.writer.add_metadata(RECORDER_METADATA, {"json": json.dumps(account, sort_keys=True)})
        finally:
            self.writer.close()
        self.publish_account("closed")
        dropped = sum(self.dropped.values())
        if account["missing"]:
            waited = "the dead controller's last command not waited for" if self.controller_dead else ""
            self.get_logger().error(
                f"closed without samples the plant published ({waited or f'after {DRAIN_TIMEOUT} s of draining'}): "
                f"{account['missing']}"
            )
        self.get_logger().info(
            f"wrote {self.written} messages to {self.output}"
            + (f"; dropped {dropped}: {dict(self.dropped)}" if dropped else "")
            + (f"; at the latest time: {dict(self.untimed)}" if self.untimed else "")
        )


def _claim(path: Path) -> bool:
    """Whether a non-empty file is at ``path``, after checking that the path can be written (its parent
    folders created; a missing file is created empty): an OSError names what is wrong, before the node runs."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "ab"):  # (an earlier file is not touched)
        pass
    return path.stat().st_size > 0


def _json_object(data: bytes) -> dict | None:
    """The JSON object in a std_msgs/String, or None when it is not one."""
    try:
        document = json.loads(cdr.decode_string(data))
    except (cdr.CdrError, ValueError, RecursionError):
        return None
    return document if isinstance(document, dict) else None


def main(argv: list[str] | None = None) -> int:
    if argv is None and any(a in ("-h", "--help") for a in sys.argv[1:]):
        print(
            "shems-recorder [--ros-args -p output:=run.mcap]\n"
            "ROS 2 node shems_recorder: records the shems contract topics to MCAP; stops on the plant's\n"
            "finished/failed status, SIGINT or SIGTERM, closing the file cleanly."
        )
        return 0
    try:
        stop = ros_init(argv)
    except RosArgumentError as exc:
        print(f"shems-recorder: error: {exc}", file=sys.stderr)
        return 2
    try:
        node = RecorderNode()
    except (OSError, ValueError) as exc:  # an output that cannot be written, a bad SHEMS_EXECUTOR
        print(f"shems-recorder: error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        next_adapt = next_account = time.monotonic()
        stopped_at: float | None = None  #: wall time (monotonic, s) of SIGINT / SIGTERM
        while not node.done():  # (after the final status: draining, see RecorderNode.done)
            if stop:
                if stopped_at is None:
                    stopped_at = time.monotonic()
                    node.get_logger().info(f"stopping: closing after the plant's final status (at most {STOP_GRACE} s)")
                if node.may_stop() or stop.count > 1 or time.monotonic() - stopped_at >= STOP_GRACE:
                    break
            spin_for(node.spinner, 0.05)
            now = time.monotonic()
            if now >= next_adapt:
                node.adapt()
                next_adapt = now + 0.2
            if now >= next_account:  # 1 Hz of wall time
                node.publish_account("draining" if node.finished else "recording")
                next_account = now + 1.0
    finally:
        node.close()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
