"""The ROS side of the contract: rclpy QoS profiles and message classes of the topics (for the nodes only)."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .contract import TOPICS


def qos_profile(topic: str) -> QoSProfile:
    """The rclpy QoS profile of a contract topic."""
    qos = TOPICS[topic][1]
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=qos.depth,
        reliability=ReliabilityPolicy.RELIABLE if qos.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if qos.transient_local else DurabilityPolicy.VOLATILE,
    )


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
