"""``shems-foxglove``: ROS 2 node ``shems_foxglove``, serves the contract topics live to Foxglove.

Every contract topic of the node's namespace (under the name it resolves to, remappings applied, as the
recorder records it) and /clock becomes a channel of a Foxglove WebSocket server (``shems_foxglove.server``)
once it has a publisher, and is removed when its last publisher goes. Messages are taken serialized and
forwarded unchanged (``cdr``, with the ``ros2msg`` schema), at the sample's simulation time as in the log.

It never slows the plant: the data topics are taken best-effort (the plant's reliable writers never wait for
the bridge, nor does its final wait for acknowledgements), the documents (run_info, status, law) reliable and
transient-local as the recorder takes them, and a client that does not keep up loses the oldest messages of its
own outbox in the server. What the bridge received, forwarded, decimated and missed per channel, and the
clients' outbox-full notices, are published on ``shems/foxglove_status`` (JSON, 1 Hz) and logged at the end.
"""

from __future__ import annotations

import functools
import json
import os
import sys
import time
from collections import Counter
from typing import Any

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from shems_foxglove.core import DOCUMENTS, Bridge, check_address
from shems_msgs_py.contract import RUN_INFO, STATUS, TOPICS, relative_name
from shems_msgs_py.node import (
    RosArgumentError,
    declare_typed,
    descriptor,
    make_executor,
    message_class,
    qos_profile,
    spin_for,
    undeclared_parameters,
)
from shems_msgs_py.node import init as ros_init
from shems_msgs_py.run_info import encode_json

NODE = "shems_foxglove"
#: The bridge's scheduling priority (nice): below the plant, controller and recorder, so that on a busy machine it
#: is the bridge that falls behind (and loses messages, counted) and not the lockstep run that waits for a core.
NICE = 10
#: The bridge's own account (JSON), not a contract topic: not recorded, not forwarded.
BRIDGE_STATUS = "/shems/foxglove_status"
#: Depth of a best-effort data subscription: 0.5 s at 1 kHz waiting to be taken before the oldest is lost
#: (counted as missed steps).
DATA_DEPTH = 500
DATA_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=DATA_DEPTH,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)


class FoxgloveNode(Node):
    def __init__(self) -> None:
        super().__init__(NODE)
        host = declare_typed(
            self,
            "host",
            "127.0.0.1",
            descriptor(
                "host",
                "127.0.0.1",
                "address to listen on; a non-loopback one (0.0.0.0: every interface) lets every machine that "
                "reaches this one read every contract topic, without authentication",
                read_only=True,
            ),
        )
        port = declare_typed(
            self,
            "port",
            8765,
            descriptor("port", 8765, "TCP port of the WebSocket server (0: any free port)", 0, 65535, read_only=True),
        )
        max_rate_hz = declare_typed(
            self,
            "max_rate_hz",
            0.0,
            descriptor(
                "max_rate_hz",
                0.0,
                "most messages per second of simulation time forwarded on each data channel (0: every message; "
                "run_info, status and law records are never decimated)",
                0.0,
                None,
                read_only=True,
            ),
        )
        unknown = undeclared_parameters(self)
        if unknown:  # (a mistyped name would leave the default in force without a word)
            raise ValueError(
                f"unknown parameter{'s' * (len(unknown) > 1)} {', '.join(unknown)} (host, port, max_rate_hz)"
            )
        loopback = check_address(host, port)
        #: contract topic -> the name it resolves to here (namespace and remapping applied)
        self.names = {topic: self.resolve_topic_name(relative_name(topic)) for topic in TOPICS}
        from shems_foxglove.server import FoxgloveServer, SdkLog

        overflows: Counter = Counter()
        self.server = FoxgloveServer(host, port, NODE, SdkLog(self._sdk_log, overflows))
        self.bridge = Bridge(self.server, self.names, max_rate_hz, client_overflows=overflows)
        self.url = f"ws://{'127.0.0.1' if host == 'localhost' else host}:{self.server.port}"
        self.subscriptions_by_topic: dict[str, Any] = {}
        self.refused: set[str] = set()  #: reasons of messages the bridge could not take (each logged once)
        self.status_pub = self.create_publisher(
            message_class(STATUS), relative_name(BRIDGE_STATUS), qos_profile(RUN_INFO)
        )
        self.spinner = make_executor(self)
        if not loopback:
            self.get_logger().warning(
                f"listening on {host}, not a loopback address: every machine that reaches this one can connect "
                f"and read every contract topic of {self.get_namespace()} (no authentication, no TLS)"
            )
        self.get_logger().info(
            f"serving {', '.join(self.names.values())} on {self.url} (Foxglove: Open connection > Foxglove "
            f"WebSocket > {self.url}); max_rate_hz {max_rate_hz or 'every message'}"
        )
        self.adapt()

    def _sdk_log(self, level: int, text: str) -> None:
        (self.get_logger().warning if level >= 30 else self.get_logger().info)(text)

    def adapt(self) -> None:
        """Open a topic's channel and subscription once it has a publisher, close both once it has none (every
        0.2 s). Documents are taken as the recorder takes them (transient-local when every publisher offers it,
        so a bridge started after the plant still shows the run); data best-effort and volatile (live values)."""
        for topic, name in self.names.items():
            offers = self.get_publishers_info_by_topic(name)
            current = self.subscriptions_by_topic.get(topic)
            if offers and current is None:
                if topic in DOCUMENTS:
                    durable = all(o.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for o in offers)
                    qos = qos_profile(topic, late_joiner=durable)
                else:
                    qos = DATA_QOS
                self.bridge.advertise(topic)
                self.subscriptions_by_topic[topic] = self.create_subscription(
                    message_class(topic), name, functools.partial(self._forward, topic), qos, raw=True
                )
                self.get_logger().info(f"{name}: advertised ({len(offers)} publisher(s))")
            elif not offers and current is not None:
                self.destroy_subscription(self.subscriptions_by_topic.pop(topic))
                self.bridge.unadvertise(topic)
                counts = json.dumps(self.bridge.accounts[topic].as_dict())
                self.get_logger().info(f"{name}: removed (no publisher); run {self.bridge.run_id}: {counts}")

    def _forward(self, topic: str, data: bytes) -> None:
        """Hand one message to the bridge; one that it cannot take is logged (once per reason), never the end of
        the node (a /clock of negative time once ended it with the SDK's OverflowError)."""
        try:
            self.bridge.on_message(topic, data)
        except Exception as exc:
            reason = f"{self.names[topic]}: {type(exc).__name__}: {exc}"
            if reason not in self.refused:
                self.refused.add(reason)
                self.get_logger().warning(f"not forwarded: {reason}")

    def account(self, state: str) -> dict[str, Any]:
        return {
            **self.bridge.account(state, self.server.subscribed_clients),
            "node": self.get_fully_qualified_name(),
            "url": self.url,
        }

    def publish_account(self, state: str = "serving") -> None:
        self.status_pub.publish(encode_json(self.account(state)))

    def close(self) -> None:
        account = self.account("closed")
        self.publish_account("closed")
        if not self.server.stop():
            self.get_logger().warning("a client that does not read holds up the server's stop; ending without it")
        self.get_logger().info(f"stopped: {json.dumps(account, sort_keys=True)}")


def main(argv: list[str] | None = None) -> int:
    if argv is None and any(a in ("-h", "--help") for a in sys.argv[1:]):
        print(
            "shems-foxglove [--ros-args -p host:=127.0.0.1 -p port:=8765 -p max_rate_hz:=0.0]\n"
            "ROS 2 node shems_foxglove: serves the shems contract topics of its namespace to Foxglove (WebSocket,\n"
            "ros2msg/cdr channels); open ws://HOST:PORT in Foxglove. Stops on SIGINT or SIGTERM."
        )
        return 0
    os.nice(NICE)  # (before rclpy and the SDK start their threads, which inherit it)
    try:
        stop = ros_init(argv)
    except RosArgumentError as exc:
        print(f"shems-foxglove: error: {exc}", file=sys.stderr)
        return 2
    try:
        node = FoxgloveNode()
    except ImportError as exc:
        print(f"shems-foxglove: error: the Foxglove SDK is missing ({exc}): pip install 'shems[live]'", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    except (OSError, ValueError) as exc:  # a port in use, a bad host or rate (BridgeError), a bad SHEMS_EXECUTOR
        print(f"shems-foxglove: error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        next_adapt = next_account = time.monotonic()
        while not stop:
            spin_for(node.spinner, 0.05)  # (every message of 50 ms in one call: less CPU per message than spin_once)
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
