"""``shems-recorder``: ROS 2 node ``shems_recorder``, writes every contract topic to an MCAP log.

Messages are taken serialized (no decode, no re-encode) and recorded under the names the topics resolve to
in the recorder's namespace, remappings included. log_time is the sample's own simulation time: the ``t``
field of the arrays, the clock's time; run_info and status take the latest time. Small chunks keep a killed
recorder's loss under ~0.1 s.

The recorder never stops on a message: a message whose time cannot be read is recorded at the latest time,
one of another run (a second run id) is dropped, and every such case is counted by reason, logged, published
on ``shems/recorder_status`` and stored in the log's ``shems_recorder`` metadata record when it closes.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections import Counter
from typing import Any

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy

from shems_msgs_py import cdr
from shems_msgs_py.contract import CLOCK, RECORDER_NODE, RECORDER_STATUS, RUN_INFO, STATUS, TOPICS, relative_name
from shems_msgs_py.log import LogWriter
from shems_msgs_py.node import RosArgumentError, make_executor, message_class, qos_profile
from shems_msgs_py.node import init as ros_init
from shems_msgs_py.run_info import encode_json

#: Chunk size: ~0.1 s of data at 1 kHz.
CHUNK_BYTES = 64 * 1024
#: Largest log time, ns: MCAP times are uint64; int64 keeps them valid for every ROS time type (292 years).
MAX_TIME_NS = 2**63 - 1
#: Name of the MCAP metadata record with the recorder's own account (key ``json``).
RECORDER_METADATA = "shems_recorder"


class MessageTimeError(ValueError):
    """A message whose simulation time cannot be read."""


def message_time_ns(topic: str, data: bytes) -> int:
    """Simulation time of a data message of contract ``topic``, ns: the clock's time, or the array's ``t``.

    Raises:
        MessageTimeError: the bytes are not the topic's type, or ``t`` is not a time (NaN, negative, huge).
    """
    try:
        if topic == CLOCK:
            return cdr.decode_clock(data)
        _dims, values = cdr.decode_float64_array(data)  # (step, t, ...) in every contract array
        t = float(values[1])
    except (cdr.CdrError, IndexError, ValueError) as exc:
        raise MessageTimeError(f"undecodable ({exc})") from None
    if not 0.0 <= t <= MAX_TIME_NS / 1e9:
        raise MessageTimeError(f"t = {t} s is not a time")
    return round(t * 1e9)


class RecorderNode(Node):
    def __init__(self) -> None:
        super().__init__(RECORDER_NODE)
        self.declare_parameter("output", "shems_run.mcap", ParameterDescriptor(
            description="MCAP file to write (parent directories are created)", type=ParameterType.PARAMETER_STRING,
            read_only=True, dynamic_typing=True))  # dynamic: `-p output:=5` gets our message, not rcl's
        path = self.get_parameter("output").value
        if not isinstance(path, str) or not path:
            raise ValueError(f"output: expected a file path, got {path!r}")
        #: contract topic -> the name it resolves to here (namespace and remapping applied)
        self.names = {topic: self.resolve_topic_name(relative_name(topic)) for topic in TOPICS}
        self.writer = LogWriter(path, chunk_size=CHUNK_BYTES, topics={self.names[t]: TOPICS[t] for t in TOPICS})
        self.last_ns = 0
        self.finished = False
        self.run_id: str | None = None  #: run id of the first run_info or status seen
        self.untimed: Counter = Counter()  #: topic -> messages recorded at the latest time (no time of their own)
        self.dropped: Counter = Counter()  #: "topic: reason" -> messages not recorded
        self.last_wall = time.monotonic()  #: wall time of the last message, s
        self.subscriptions_by_topic: dict[str, tuple[Any, bool]] = {}  #: topic -> (subscription, transient-local)
        self.status_pub = self.create_publisher(message_class(STATUS), relative_name(RECORDER_STATUS),
                                                qos_profile(RUN_INFO))
        self.spinner = make_executor(self)  #: the executor that runs this node's callbacks
        self.adapt()
        self.get_logger().info(f"recording to {path}: " + ", ".join(self.names.values()))

    # -- subscriptions --------------------------------------------------------------------------
    def adapt(self) -> None:
        """Subscribe to each topic once it has publishers, with the QoS they offer (called every 0.2 s).

        As rosbag2 does (ros2/rosbag2 jazzy, ``rosbag2_storage/src/rosbag2_storage/qos.cpp``,
        ``Rosbag2QoS::adapt_request_to_offers``): transient-local when every publisher offers it, so that a
        late-joined recorder still gets the stored history; volatile when any publisher is volatile (``ros2
        topic pub``), so that it is matched and recorded too. A volatile publisher that appears later turns a
        transient-local subscription into a volatile one (history is then no longer needed).
        """
        for topic, name in self.names.items():
            offers = self.get_publishers_info_by_topic(name)
            if not offers:
                continue
            durable = all(o.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for o in offers)
            current = self.subscriptions_by_topic.get(topic)
            if current is not None and (current[1] == durable or not current[1]):
                continue
            if current is not None:
                self.get_logger().warning(f"{name}: a volatile publisher joined; recording it volatile from now on "
                                          f"(messages published while switching may be missed)")
                self.destroy_subscription(current[0])
            sub = self.create_subscription(message_class(topic), name,
                                           lambda data, t=topic: self._on_message(t, data),
                                           qos_profile(topic, late_joiner=durable), raw=True)
            self.subscriptions_by_topic[topic] = (sub, durable)

    # -- messages ---------------------------------------------------------------------------------
    def _refuse(self, topic: str, reason: str) -> None:
        key = f"{self.names[topic]}: {reason}"
        self.dropped[key] += 1
        if self.dropped[key] == 1:
            self.get_logger().warning(f"not recorded: {key}")

    def _on_message(self, topic: str, data: bytes) -> None:
        self.last_wall = time.monotonic()
        try:
            self._record(topic, data)
        except Exception as exc:  # noqa: BLE001 - the recorder outlives any one message, and says why it dropped it
            self._refuse(topic, f"{type(exc).__name__}: {exc}")

    def _record(self, topic: str, data: bytes) -> None:
        name = self.names[topic]
        if topic in (RUN_INFO, STATUS):
            document = _json_object(data)
            run_id = document.get("run_id") if document is not None else None
            if isinstance(run_id, str):
                self.run_id = self.run_id or run_id
                if run_id != self.run_id:
                    return self._refuse(topic, f"message of another run (run id {run_id}, recording {self.run_id})")
            if topic == RUN_INFO:
                self.writer.write_raw_run_info(self.last_ns, data, name)
            else:
                self.writer.write(name, self.last_ns, data)
            if topic == STATUS and document is not None and document.get("state") in ("finished", "failed"):
                self.finished = True
            elif document is None:
                self.untimed[f"{name}: not a JSON object"] += 1
            return
        try:
            time_ns = message_time_ns(topic, data)
        except MessageTimeError as exc:
            self.untimed[f"{name}: {exc}"] += 1
            if sum(self.untimed.values()) == 1:
                self.get_logger().warning(f"{name}: message recorded at the latest time: {exc}")
            time_ns = self.last_ns
        self.writer.write(name, time_ns, data)
        self.last_ns = max(self.last_ns, time_ns)

    # -- account ----------------------------------------------------------------------------------
    def account(self, state: str) -> dict[str, Any]:
        """The recorder's own status: messages written, recorded at the latest time and dropped, by reason."""
        return {"state": state, "node": self.get_fully_qualified_name(), "output": str(self.writer.path),
                "run_id": self.run_id, "written": self.writer.count, "recorded_at_latest_time": dict(self.untimed),
                "dropped": dict(self.dropped)}

    def publish_account(self, state: str = "recording") -> None:
        self.status_pub.publish(encode_json(self.account(state)))

    def close(self) -> None:
        account = self.account("closed")
        try:
            self.writer.add_metadata(RECORDER_METADATA, {"json": json.dumps(account, sort_keys=True)})
        finally:
            self.writer.close()
        self.publish_account("closed")
        dropped = sum(self.dropped.values())
        self.get_logger().info(f"wrote {self.writer.count} messages to {self.writer.path}"
                               + (f"; dropped {dropped}: {dict(self.dropped)}" if dropped else "")
                               + (f"; at the latest time: {dict(self.untimed)}" if self.untimed else ""))


def _json_object(data: bytes) -> dict | None:
    """The JSON object in a std_msgs/String, or None when it is not one."""
    try:
        document = json.loads(cdr.decode_string(data))
    except (cdr.CdrError, ValueError, RecursionError):
        return None
    return document if isinstance(document, dict) else None


def main(argv: list[str] | None = None) -> int:
    if argv is None and any(a in ("-h", "--help") for a in sys.argv[1:]):
        print("shems-recorder [--ros-args -p output:=run.mcap]\n"
              "ROS 2 node shems_recorder: records the shems contract topics to MCAP; stops on the plant's\n"
              "finished/failed status, SIGINT or SIGTERM, closing the file cleanly.")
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
        while not stop and not (node.finished and time.monotonic() - node.last_wall >= 0.5):
            # after the final status, drain what other topics still hold: until 0.5 s pass without a message
            node.spinner.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if now >= next_adapt:
                node.adapt()
                next_adapt = now + 0.2
            if now >= next_account:  # 1 Hz of wall time
                node.publish_account()
                next_account = now + 1.0
    finally:
        node.close()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
