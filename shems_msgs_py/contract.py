"""Topic names, message types and QoS profiles of the contract (see ARCHITECTURE.md)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Qos:
    """A QoS profile in plain terms (mapped to rclpy in the nodes, to rosbag2 YAML in the log)."""

    depth: int
    reliable: bool = True
    transient_local: bool = False


#: Data topics: reliable so that lockstep and the recorder lose nothing; transient-local with 2 s of
#: history at 1 kHz, so a recorder whose reader is matched a little after the run starts still gets
#: the first samples. Volatile subscribers (``ros2 topic echo`` by default) match these publishers too.
DATA_QOS = Qos(depth=2000, transient_local=True)
#: Run information: late joiners such as the recorder get the last value.
LATCHED_QOS = Qos(depth=1, transient_local=True)
#: Status: events come in bursts (controller lost, then failed), and a reliable writer of depth 1 may replace
#: a sample before a busy reader has taken it; 100 holds every event of a run and gives a late joiner the
#: recent history (the last one is the current state).
STATUS_QOS = Qos(depth=100, transient_local=True)

CLOCK = "/clock"
MOUNT_STATE = "/shems/mount_state"
BODY_ACCEL = "/shems/body_accel"
EXCITATION = "/shems/excitation"
DAMPING_CMD = "/shems/damping_cmd"
RUN_INFO = "/shems/run_info"
STATUS = "/shems/status"

FLOAT64_MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"
STRING = "std_msgs/msg/String"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"

#: Node names, and the controller parameters that describe its law (the plant reads them through the
#: controller's standard get_parameters service for the run information).
PLANT_NODE = "shems_plant"
CONTROLLER_NODE = "shems_controller"
RECORDER_NODE = "shems_recorder"
LAW_PARAMETER_NAMES = ("law", "c_min", "c_max", "c_constant", "z_scale", "v_scale", "skyhook_mode", "c_sky",
                       "resolution")

#: topic -> (ROS type name, QoS)
TOPICS: dict[str, tuple[str, Qos]] = {
    CLOCK: (CLOCK_TYPE, DATA_QOS),
    MOUNT_STATE: (FLOAT64_MULTI_ARRAY, DATA_QOS),
    BODY_ACCEL: (FLOAT64_MULTI_ARRAY, DATA_QOS),
    EXCITATION: (FLOAT64_MULTI_ARRAY, DATA_QOS),
    DAMPING_CMD: (FLOAT64_MULTI_ARRAY, DATA_QOS),
    RUN_INFO: (STRING, LATCHED_QOS),
    STATUS: (STRING, STATUS_QOS),
}

#: Full ros2msg definitions (dependencies appended the way rosbag2 stores them).
_SEPARATOR = "=" * 80 + "\n"
MESSAGE_DEFINITIONS: dict[str, str] = {
    FLOAT64_MULTI_ARRAY: (
        "# Please look at the MultiArrayLayout message definition for\n"
        "# documentation on all multiarrays.\n\n"
        "MultiArrayLayout  layout        # specification of data layout\n"
        "float64[]         data          # array of data\n"
        + _SEPARATOR + "MSG: std_msgs/MultiArrayLayout\n"
        "MultiArrayDimension[] dim # Array of dimension properties\n"
        "uint32 data_offset        # padding elements at front of data\n"
        + _SEPARATOR + "MSG: std_msgs/MultiArrayDimension\n"
        "string label   # label of given dimension\n"
        "uint32 size    # size of given dimension (in type units)\n"
        "uint32 stride  # stride of given dimension\n"
    ),
    STRING: "string data\n",
    CLOCK_TYPE: (
        "# This message communicates the current time.\n"
        "builtin_interfaces/Time clock\n"
        + _SEPARATOR + "MSG: builtin_interfaces/Time\n"
        "int32 sec\n"
        "uint32 nanosec\n"
    ),
}


def rosbag2_qos_yaml(qos: Qos) -> str:
    """``offered_qos_profiles`` channel metadata in rosbag2's YAML layout (numeric enums)."""
    zero = "{sec: 0, nsec: 0}"
    return (
        f"- history: 1\n  depth: {qos.depth}\n  reliability: {1 if qos.reliable else 2}\n"
        f"  durability: {1 if qos.transient_local else 2}\n  deadline: {zero}\n  lifespan: {zero}\n"
        f"  liveliness: 1\n  liveliness_lease_duration: {zero}\n  avoid_ros_namespace_conventions: false\n"
    )
