"""Topic names, message types and QoS profiles of the contract (see ARCHITECTURE.md)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Qos:
    """A QoS profile in plain terms (mapped to rclpy in the nodes, to rosbag2 YAML in the log)."""

    depth: int
    reliable: bool = True
    transient_local: bool = False
    #: wall s within which the writer's participant asserts that it is alive (DDS automatic liveliness);
    #: None: infinite, the rmw default
    liveliness_lease: float | None = None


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
#: The controller's law record: one message per accepted law (at the start and at each live change); 100 keep
#: every revision of a run for a late-joined recorder. Its writer offers a liveliness lease of 0.5 s, which DDS's
#: own threads assert for a running process, busy Python or not: a
#: plant that watches it learns of a killed controller about a lease later (measured with Fast DDS on one host:
#: 0.84-0.91 s after SIGKILL), where the ROS graph lists a killed process until its discovery lease ends (20 s).
#: A controller process starved of all CPU (or stopped) for longer than the lease reads as dead too: if it then
#: also misses controller_lost_after commands it is lost sooner than before, and resumes lockstep when it
#: answers (controller_back). Readers that do not watch ask for the infinite default, which any writer matches;
#: a writer offering that default (a replay of a log made before the lease) does not match the plant's watch
#: (rclpy warns of the incompatible QoS; the plant then goes by the graph).
LAW_QOS = Qos(depth=100, transient_local=True, liveliness_lease=0.5)

CLOCK = "/clock"
MOUNT_STATE = "/shems/mount_state"
BODY_ACCEL = "/shems/body_accel"
EXCITATION = "/shems/excitation"
DAMPING_CMD = "/shems/damping_cmd"
RUN_INFO = "/shems/run_info"
STATUS = "/shems/status"
#: The law the controller answers with, from which step (JSON: law, settings, from_step, revision, reason).
LAW = "/shems/law"
#: The recorder's own account (written, recorded at the latest time, dropped by reason); not recorded.
RECORDER_STATUS = "/shems/recorder_status"

#: Wall s a node waits after the run's end for its reliable data: the plant until the readers have acknowledged
#: every sample it wrote, the recorder until it has the final step's samples on every data topic. 10 s outlasts
#: three heartbeats of Fast DDS's default period (3 s; the nodes' own writers beat every 0.1 s, see
#: ``shems_msgs_py.node.heartbeat_period``): a reader that still misses samples then is cut off, not slow.
DRAIN_TIMEOUT = 10.0

FLOAT64_MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"
STRING = "std_msgs/msg/String"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"

#: Node names, and the controller parameters that describe its law (the plant reads them through the
#: controller's standard get_parameters service for the run information).
PLANT_NODE = "shems_plant"
CONTROLLER_NODE = "shems_controller"
RECORDER_NODE = "shems_recorder"
LAW_PARAMETER_NAMES = (
    "law",
    "c_min",
    "c_max",
    "c_constant",
    "z_scale",
    "v_scale",
    "skyhook_mode",
    "c_sky",
    "resolution",
)

#: topic -> (ROS type name, QoS)
TOPICS: dict[str, tuple[str, Qos]] = {
    CLOCK: (CLOCK_TYPE, DATA_QOS),
    MOUNT_STATE: (FLOAT64_MULTI_ARRAY, DATA_QOS),
    BODY_ACCEL: (FLOAT64_MULTI_ARRAY, DATA_QOS),
    EXCITATION: (FLOAT64_MULTI_ARRAY, DATA_QOS),
    DAMPING_CMD: (FLOAT64_MULTI_ARRAY, DATA_QOS),
    RUN_INFO: (STRING, LATCHED_QOS),
    STATUS: (STRING, STATUS_QOS),
    LAW: (STRING, LAW_QOS),
}

#: Full ros2msg definitions (dependencies appended the way rosbag2 stores them).
_SEPARATOR = "=" * 80 + "\n"
MESSAGE_DEFINITIONS: dict[str, str] = {
    FLOAT64_MULTI_ARRAY: (
        "# Please look at the MultiArrayLayout message definition for\n"
        "# documentation on all multiarrays.\n\n"
        "MultiArrayLayout  layout        # specification of data layout\n"
        "float64[]         data          # array of data\n" + _SEPARATOR + "MSG: std_msgs/MultiArrayLayout\n"
        "MultiArrayDimension[] dim # Array of dimension properties\n"
        "uint32 data_offset        # padding elements at front of data\n"
        + _SEPARATOR
        + "MSG: std_msgs/MultiArrayDimension\n"
        "string label   # label of given dimension\n"
        "uint32 size    # size of given dimension (in type units)\n"
        "uint32 stride  # stride of given dimension\n"
    ),
    STRING: "string data\n",
    CLOCK_TYPE: (
        "# This message communicates the current time.\n"
        "builtin_interfaces/Time clock\n" + _SEPARATOR + "MSG: builtin_interfaces/Time\n"
        "int32 sec\n"
        "uint32 nanosec\n"
    ),
}


#: RIHS01 type hashes (REP-2011: SHA-256 of the type description) of the contract types on Jazzy, as the ROS graph
#: reports them (``TopicEndpointInfo.topic_type_hash``; tests/test_ros_names.py checks them against it).
TYPE_HASHES: dict[str, str] = {
    FLOAT64_MULTI_ARRAY: "RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f",
    STRING: "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
    CLOCK_TYPE: "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
}


def relative_name(topic: str) -> str:
    """The name a node gives its endpoint of contract ``topic``: relative, so that it resolves in the node's
    namespace (``shems/mount_state`` under ``/car1`` is ``/car1/shems/mount_state``; under ``/`` today's name)."""
    return topic.lstrip("/")


def contract_topic(name: str) -> str | None:
    """The contract topic of a resolved topic name (``/car1/shems/body_accel`` -> ``/shems/body_accel``), or None."""
    for topic in TOPICS:
        if name == topic or name.endswith(topic):
            return topic
    return None


#: rmw's infinite duration (RMW_DURATION_INFINITE) as rosbag2 writes it: what a publisher with the default
#: deadline, lifespan and liveliness lease offers.
_INFINITE = "{sec: 9223372036, nsec: 854775807}"


def rosbag2_qos_yaml(qos: Qos) -> str:
    """``offered_qos_profiles`` channel metadata as Jazzy's rosbag2 writes it (policy names as strings).

    Follows ros2/rosbag2 (jazzy) ``rosbag2_storage/src/rosbag2_storage/qos.cpp``:
    ``YAML::convert<Rosbag2QoS>::encode`` writes history, depth, reliability, durability, deadline, lifespan,
    liveliness, liveliness_lease_duration, avoid_ros_namespace_conventions, with the policies as
    ``rmw_qos_*_policy_to_str`` strings from storage version 9 on, and durations as ``{sec, nsec}``.
    """
    lease = qos.liveliness_lease
    lease_text = _INFINITE if lease is None else f"{{sec: {int(lease)}, nsec: {round((lease % 1) * 1e9)}}}"
    return (
        f"- history: keep_last\n  depth: {qos.depth}\n  reliability: {'reliable' if qos.reliable else 'best_effort'}\n"
        f"  durability: {'transient_local' if qos.transient_local else 'volatile'}\n  deadline: {_INFINITE}\n"
        f"  lifespan: {_INFINITE}\n  liveliness: automatic\n  liveliness_lease_duration: {lease_text}\n"
        f"  avoid_ros_namespace_conventions: false\n"
    )


def channel_metadata(type_name: str, qos: Qos) -> dict[str, str]:
    """MCAP channel metadata of a topic as rosbag2's MCAP storage writes it (jazzy
    ``rosbag2_storage_mcap/src/mcap_storage.cpp``: ``offered_qos_profiles`` and ``topic_type_hash``)."""
    return {"offered_qos_profiles": rosbag2_qos_yaml(qos), "topic_type_hash": TYPE_HASHES[type_name]}
