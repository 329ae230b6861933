"""The ROS side of the contract: rclpy QoS profiles and message classes of the topics (for the nodes only)."""

from __future__ import annotations

import os
import signal

import rclpy
import rclpy.executors
import rclpy.node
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


#: Environment variable that picks the executor of the nodes: ``events`` (the default where rclpy has
#: it) or ``single``.
EXECUTOR_VARIABLE = "SHEMS_EXECUTOR"


def make_executor(node: rclpy.node.Node) -> rclpy.executors.Executor:
    """An executor that spins ``node``: rclpy's events executor where there is one, else the single-threaded one.

    The events executor (``rclpy.experimental``, written in C++, in Jazzy since rclpy 7.1.4) hands a
    message to its callback in a fraction of the time of the Python executor, which rebuilds its wait
    set from every entity of the node on each wait. Both take ``spin_once(timeout_sec=...)`` and
    ``spin_until_future_complete``. Humble and older Jazzy installs get the single-threaded executor,
    as does ``SHEMS_EXECUTOR=single`` (the events executor is marked experimental by rclpy).
    """
    choice = os.environ.get(EXECUTOR_VARIABLE, "events")
    if choice not in ("events", "single"):
        raise ValueError(f"{EXECUTOR_VARIABLE}: expected 'events' or 'single', got {choice!r}")
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:  # Humble; Jazzy before rclpy 7.1.4
        EventsExecutor = None
    if choice == "events" and EventsExecutor is not None:
        executor = EventsExecutor()
    else:
        executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)
    node.get_logger().info(f"executor: {type(executor).__name__}")
    return executor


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
