"""The ROS side of the contract: rclpy QoS profiles and message classes of the topics (for the nodes only)."""

from __future__ import annotations

import signal

import rclpy
import rclpy.node
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.signals import SignalHandlerOptions
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .contract import TOPICS


def qos_profile(topic: str, late_joiner: bool = True, depth: int | None = None) -> QoSProfile:
    """The rclpy QoS profile of a contract topic: what publishers offer and the recorder asks for.

    ``late_joiner=False`` gives the volatile profile of a subscriber that wants only new samples
    (the controller, the plant), and that ``ros2 topic echo`` uses by default. ``depth`` overrides the
    history depth of a subscriber.
    """
    qos = TOPICS[topic][1]
    durable = qos.transient_local and late_joiner
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=qos.depth if depth is None else depth,
        reliability=ReliabilityPolicy.RELIABLE if qos.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if durable else DurabilityPolicy.VOLATILE,
    )


def create_publisher(node: rclpy.node.Node, topic: str):
    """A publisher of a contract topic with its contract QoS, and without rclpy's default event handlers.

    The contract publishers offer reliable (and mostly transient-local) delivery, which every
    reliability and durability request is compatible with, so the default "incompatible QoS" handler
    could never fire; a subscriber of another type is reported on the subscriber's side. Each handler
    is one more entity the executor polls on every wait, which is on the lockstep's critical path.
    """
    return node.create_publisher(message_class(topic), topic, qos_profile(topic),
                                 event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))


def add_wake_timer(node: rclpy.node.Node, period: float = 0.05) -> None:
    """A no-op timer that bounds a blocking ``rclpy.spin_once(node)`` to ``period`` seconds.

    The node loops wait without a timeout argument (rclpy builds a timer object for every wait that has
    one) and still see a stop request or a deadline at least every ``period``.
    """
    node.create_timer(period, lambda: None)


def message_class(topic: str):
    """The rclpy message class of a contract topic."""
    type_name = TOPICS[topic][0]
    if type_name.endswith("Float64MultiArray"):
        from std_msgs.msg import Float64MultiArray

        return Float64MultiArray
    if type_name.endswith("String"):
        from std_msgs.msg import String

        return String
    from rosgraph_msgs.msg import Clock

    return Clock


class StopRequest:
    """SIGINT and SIGTERM as a flag the node loops check between waits (``if stop: ...``).

    The nodes take over the signals from rclpy so that a stop is seen at the next wait (at most
    0.1 s later) whatever rclpy was doing, and so that the nodes end the same way under Ctrl-C,
    ``kill`` and a launcher.
    """

    def __init__(self) -> None:
        self.signal: int | None = None
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._request)

    def _request(self, signum: int, _frame: object) -> None:
        self.signal = signum

    def __bool__(self) -> bool:
        return self.signal is not None


def init(argv: list[str] | None) -> StopRequest:
    """``rclpy.init`` without rclpy's own signal handlers, and the stop flag that replaces them."""
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    return StopRequest()
