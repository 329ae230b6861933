"""``shems-recorder``: ROS 2 node ``shems_recorder``, writes every contract topic to an MCAP log.

Messages are taken serialized (no decode, no re-encode); log_time is the sample's simulation time
(read from the array's ``t`` or the clock). Small chunks keep a killed recorder's loss under ~0.1 s.
"""

from __future__ import annotations

import json
import math
import struct
import sys
import time

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from shems_msgs_py import cdr
from shems_msgs_py.contract import CLOCK, RECORDER_NODE, RUN_INFO, STATUS, TOPICS
from shems_msgs_py.log import LogWriter
from shems_msgs_py.node import RosArgumentError
from shems_msgs_py.node import init as ros_init
from shems_msgs_py.node import make_executor, message_class, qos_profile

#: Chunk size: ~0.1 s of data at 1 kHz.
CHUNK_BYTES = 64 * 1024


class RecorderNode(Node):
    def __init__(self) -> None:
        super().__init__(RECORDER_NODE)
        any_type = ParameterDescriptor(dynamic_typing=True)  # `-p control_period:=1` is a number too; checked below
        self.declare_parameter("output", "shems_run.mcap", any_type)
        self.declare_parameter("control_period", 0.001, any_type)
        path = self.get_parameter("output").value
        if not isinstance(path, str) or not path:
            raise ValueError(f"output: expected a file path, got {path!r}")
        period = self.get_parameter("control_period").value
        if isinstance(period, bool) or not isinstance(period, (int, float)) or not 0 < period < math.inf:
            raise ValueError(f"control_period: expected a number of seconds > 0, got {period!r}")
        self.period_ns = round(period * 1e9)
        self.writer = LogWriter(path, chunk_size=CHUNK_BYTES)
        self.last_ns = 0
        self.finished = False
        self.last_wall = time.monotonic()  #: wall time of the last message, s
        for topic in TOPICS:
            self.create_subscription(message_class(topic), topic, lambda data, t=topic: self._on_message(t, data),
                                     qos_profile(topic), raw=True)
        self.spinner = make_executor(self)  #: the executor that runs this node's callbacks
        self.get_logger().info(f"recording to {path}")

    def _time_ns(self, topic: str, data: bytes) -> int:
        if topic == CLOCK:
            return cdr.decode_clock(data)
        if topic in (RUN_INFO, STATUS):
            return self.last_ns
        _dims, values = cdr.decode_float64_array(data)  # step is the first value of every contract array
        step = float(values[0])
        if not 0 <= step < math.inf:  # an MCAP time is unsigned
            raise ValueError(f"step {step} is not a time")
        return int(step) * self.period_ns

    def _on_message(self, topic: str, data: bytes) -> None:
        try:
            time_ns = self._time_ns(topic, data)
        except (cdr.CdrError, struct.error, IndexError, ValueError) as exc:
            self.get_logger().warning(f"{topic}: undecodable message recorded at the last time ({exc})",
                                      throttle_duration_sec=1.0)
            time_ns = self.last_ns
        self.last_ns = max(self.last_ns, time_ns)
        self.last_wall = time.monotonic()
        if topic == RUN_INFO:
            self.writer.write_raw_run_info(time_ns, data)
        else:
            self.writer.write(topic, time_ns, data)
        if topic == STATUS:
            try:
                state = json.loads(cdr.decode_string(data)).get("state")
            except (cdr.CdrError, ValueError):
                state = None
            if state in ("finished", "failed"):
                self.finished = True

    def close(self) -> None:
        self.writer.close()
        self.get_logger().info(f"wrote {self.writer.count} messages to {self.writer.path}")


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
        while not node.finished and not stop:
            node.spinner.spin_once(timeout_sec=0.1)
        # drain what other topics still hold after the final status: until 0.5 s pass without a message
        while not stop and time.monotonic() - node.last_wall < 0.5:
            node.spinner.spin_once(timeout_sec=0.05)
    finally:
        node.close()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
