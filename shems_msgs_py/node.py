"""The ROS side of the contract: rclpy QoS profiles and message classes of the topics (for the nodes only)."""

from __future__ import annotations

import copy
import itertools
import os
import signal
import sys
from pathlib import Path
from typing import Any

import rclpy
import rclpy.executors
import rclpy.node
import rclpy.task
import rclpy.utilities
from rclpy.duration import Duration
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from .contract import TOPICS
from .yaml_file import ParameterError, read_yaml


def qos_profile(
    topic: str, late_joiner: bool = True, depth: int | None = None, keep_all: bool = False, liveliness: bool = False
) -> QoSProfile:
    """The rclpy QoS profile of a contract topic: what publishers offer and the recorder asks for.

    ``late_joiner=False`` gives the volatile profile of a subscriber that wants only new samples
    (the controller, the plant). ``depth`` overrides the history depth of a subscriber; ``keep_all`` makes
    it keep every sample until taken (reliable delivery then holds the sender back instead of dropping).
    ``liveliness`` adds the topic's liveliness lease (``Qos.liveliness_lease``): what its writer offers, and
    what a reader that watches the writer's liveliness asks for (a reader with a finite lease gets liveliness
    events; one that asks for less than a writer offers does not match it).
    """
    qos = TOPICS[topic][1]
    durable = qos.transient_local and late_joiner
    profile = QoSProfile(
        history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
        depth=qos.depth if depth is None else depth,
        reliability=ReliabilityPolicy.RELIABLE if qos.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if durable else DurabilityPolicy.VOLATILE,
    )
    if liveliness and qos.liveliness_lease is not None:
        profile.liveliness_lease_duration = Duration(seconds=qos.liveliness_lease)
    return profile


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
    executor: rclpy.executors.Executor | None = None
    if choice == "events":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:  # Humble; Jazzy before rclpy 7.1.4
            pass
        else:
            executor = EventsExecutor()
    if executor is None:
        executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)
    node.get_logger().info(f"executor: {type(executor).__name__}")
    return executor


def spin_for(executor: rclpy.executors.Executor, seconds: float) -> None:
    """Let ``executor`` handle every event that comes within ``seconds`` wall s, in one call: with the events
    executor about 5 us of CPU less per message than a ``spin_once`` per message (measured on the 2-core VM:
    18-20 against 23 us for a 260-byte message, the process's threads together)."""
    executor.spin_until_future_complete(rclpy.task.Future(), timeout_sec=seconds)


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
        self.count = 0  #: signals received (a second one: stop now, without waiting for anything)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._request)

    def _request(self, signum: int, _frame: object) -> None:
        self.signal = signum
        self.count += 1

    def __bool__(self) -> bool:
        return self.signal is not None


class RosArgumentError(ValueError):
    """A ``--ros-args`` argument that rcl cannot take (a parameter file that is missing or not ROS YAML)."""


def check_params_file(path: str) -> None:
    """Raise RosArgumentError naming the problem of a ``--params-file`` that rcl would refuse with a traceback
    or take with a silent surprise: the checks of :func:`shems_msgs_py.yaml_file.read_yaml` (size, UTF-8, YAML,
    depth, aliases, duplicate keys: rcl keeps the last of two), then the ROS layout."""
    try:
        document = read_yaml(path)
    except ParameterError as exc:
        raise RosArgumentError(f"--params-file {exc}") from None
    if not isinstance(document, dict) or not all(
        isinstance(v, dict) and "ros__parameters" in v for v in document.values()
    ):
        found = ", ".join(map(str, document)) if isinstance(document, dict) else type(document).__name__
        raise RosArgumentError(
            f"--params-file {path}: not a ROS parameter file: expected '<node name>: {{ros__parameters: "
            f"{{name: value}}}}' at the top, found {found} (a shems-sim file goes to shems-sim --params; for "
            f"the plant, put its values under 'shems_plant: ros__parameters:' as group.key)"
        )


def undeclared_parameters(node: rclpy.node.Node) -> list[str]:
    """Names of the parameters given to ``node`` (``-p``, ``--params-file``) that it has not declared: rclpy
    keeps them unused and silent, so a mistyped name would leave its default in force."""
    return sorted(set(node._parameter_overrides) - set(node._parameters))


#: The nodes' Fast DDS writer profile: a reliable writer's heartbeat every WRITER_HEARTBEAT_PERIOD (see the file)
WRITER_PROFILE = Path(__file__).with_name("fastdds_writer.xml")
#: The variables by which a user gives Fast DDS a profile file of their own (then ours is not loaded)
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
#: Wall s between the heartbeats of a reliable writer: ours (WRITER_PROFILE), and Fast DDS's own default
#: (``WriterTimes::heartbeatPeriod``). Once the last sample is written, a reader that missed some gets them
#: repaired, and a reader that has them all acknowledges, within one period.
WRITER_HEARTBEAT_PERIOD, FASTDDS_HEARTBEAT_PERIOD = 0.1, 3.0


def use_writer_profile() -> None:
    """Have Fast DDS load WRITER_PROFILE for this process's writers, unless the user gives a profile file of their
    own or the rmw is not Fast DDS (the ROS default, also when RMW_IMPLEMENTATION is unset). Before rclpy.init."""
    rmw = os.environ.get("RMW_IMPLEMENTATION") or "rmw_fastrtps_cpp"
    if rmw.startswith("rmw_fastrtps") and not any(os.environ.get(name) for name in PROFILE_VARIABLES):
        os.environ[PROFILE_VARIABLES[0]] = str(WRITER_PROFILE)


def heartbeat_period() -> float:
    """Wall s between the heartbeats of this process's reliable writers (after :func:`init`): WRITER_HEARTBEAT_PERIOD
    with our profile, else Fast DDS's default (a user's profile may set another: the default is the safe guess)."""
    ours = os.environ.get(PROFILE_VARIABLES[0]) == str(WRITER_PROFILE)
    return WRITER_HEARTBEAT_PERIOD if ours else FASTDDS_HEARTBEAT_PERIOD


def init(argv: list[str] | None) -> StopRequest:
    """``rclpy.init`` without rclpy's own signal handlers, and the stop flag that replaces them; the nodes'
    writer profile in force (:func:`use_writer_profile`).

    Raises:
        RosArgumentError: a parameter file or another ROS argument that rcl refuses, or an argument outside
            ``--ros-args`` (the nodes take none: ``shems-plant -p mode:=realtime`` without ``--ros-args`` once ran
            in lockstep, the -p ignored).
    """
    args = sys.argv if argv is None else argv
    for flag, value in itertools.pairwise(args):
        if flag == "--params-file":
            check_params_file(value)
    use_writer_profile()
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except _rclpy.RCLError as exc:
        raise RosArgumentError(str(exc).split(", at ")[0]) from None
    outside = rclpy.utilities.remove_ros_args(args)[1:]  # (the first is the program's name)
    if outside:
        rclpy.try_shutdown()
        raise RosArgumentError(
            f"{outside[0]!r} is not a ROS argument; the node's parameters go after --ros-args "
            "(--ros-args -p NAME:=VALUE)"
        )
    return StopRequest()


def descriptor(
    name: str,
    value: object,
    description: str,
    minimum: float | None = None,
    maximum: float | None = None,
    read_only: bool = False,
    choices: tuple[str, ...] = (),
):
    """A parameter's own ParameterDescriptor: its description, the type of ``value``, its range, read_only."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.parameter import Parameter

    kind = Parameter.Type.from_parameter_value(value).value
    text = description + (f" (one of: {', '.join(choices)})" if choices else "")
    d = ParameterDescriptor(name=name, type=kind, description=text, read_only=read_only)
    if isinstance(value, float) and (minimum is not None or maximum is not None):
        d.floating_point_range = [
            FloatingPointRange(
                from_value=float(minimum) if minimum is not None else -sys.float_info.max,
                to_value=float(maximum) if maximum is not None else sys.float_info.max,
                step=0.0,
            )
        ]
    elif isinstance(value, int) and not isinstance(value, bool) and (minimum is not None or maximum is not None):
        d.integer_range = [
            IntegerRange(
                from_value=int(minimum) if minimum is not None else -(2**63),
                to_value=int(maximum) if maximum is not None else 2**63 - 1,
                step=1,
            )
        ]
    return d


#: The strings that stand for "not set" in a parameter given as text: ``ros2 param dump`` writes an unset
#: parameter as YAML ``null``, which ``ros2 param load`` sends as the string 'None' and rcl's parameter-file
#: parser gives as 'null'. (Only read for a number that may be unset, which no string can be.)
UNSET_WORDS = frozenset({"none", "null", "~", ""})


def as_declared(param, kind: type | None, unset_allowed: bool = False):
    """``param`` (an rclpy Parameter) as a parameter of Python kind ``kind`` takes it, the way ``-p`` and
    ``--params-file`` give values: an integer for a float (``c_max:=1500``), a list of integers for a list of
    floats, and, where ``unset_allowed`` for a number, the unset words for "not set" (``ros2 param dump``'s
    ``null``, read back). Any other value is returned unchanged, for rclpy or the node to refuse."""
    from rclpy.parameter import Parameter

    t = Parameter.Type
    if kind is float and param.type_ == t.INTEGER:
        return Parameter(param.name, t.DOUBLE, float(param.value))
    if kind is list and param.type_ == t.INTEGER_ARRAY:
        return Parameter(param.name, t.DOUBLE_ARRAY, [float(v) for v in param.value])
    unset_word = param.type_ == t.STRING and param.value.strip().lower() in UNSET_WORDS
    if unset_allowed and kind in (int, float) and unset_word:
        return Parameter(param.name)  # (type NOT_SET)
    return param


def take_values_as_declared(node: rclpy.node.Node, kinds: dict[str, type], unset: frozenset[str]) -> None:
    """Make ``ros2 param set`` and ``ros2 param load`` take what ``-p`` and ``--params-file`` take at the start
    (:func:`as_declared`): ``kinds`` maps parameter names to their Python kind, ``unset`` names the parameters
    that may be unset (declared NOT_SET with dynamic typing: the law derives them).

    rclpy deletes a parameter set to NOT_SET (an unset one loaded back would vanish from the node); the
    parameter stays declared and unset here instead. Needs rclpy's pre- and post-set callbacks (Iron and later);
    on Humble a live change must have the declared type (``1500.0``), as before.
    """
    from rclpy.parameter import Parameter

    if not hasattr(node, "add_pre_set_parameters_callback"):  # Humble
        return
    # (copies: rclpy sets a dynamically typed parameter's descriptor type to each value's, in place)
    descriptors = {name: copy.deepcopy(node.describe_parameter(name)) for name in unset}

    def convert(parameters: list) -> list:
        return [as_declared(p, kinds.get(p.name), p.name in unset) for p in parameters]

    def keep_declared(parameters: list) -> None:
        for p in parameters:
            if p.name in unset and p.type_ == Parameter.Type.NOT_SET:
                node._parameters[p.name] = Parameter(p.name)
                node._descriptors[p.name] = copy.deepcopy(descriptors[p.name])

    node.add_pre_set_parameters_callback(convert)
    node.add_post_set_parameters_callback(keep_declared)


def declare_typed(node: rclpy.node.Node, name: str, value: object, d, kind: type | None = None) -> Any:
    """Declare parameter ``name`` with descriptor ``d`` and return its value.

    The value has the type of ``value`` (rclpy refuses any other; a list of floats comes back as an
    ``array.array``), or any parameter type when ``value`` is None: typed ``Any`` as rclpy's
    ``Parameter.value`` is, the caller knows which it declared. A parameter declared unset (``value`` None)
    that may take a number of Python kind ``kind`` gets an integer as a float and the unset words as unset.

    An integer given for a float parameter (``-p c_max:=3000``) is taken as that float; any other value of
    the wrong type raises ValueError naming the parameter (rclpy would raise its own exception).
    """
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    override = node._parameter_overrides.get(name)  # rclpy keeps the --ros-args values here until declared
    if override is not None:
        taken = as_declared(override, type(value) if value is not None else kind, value is None)
        if taken.value is None:
            del node._parameter_overrides[name]  # "not set" given for a parameter declared unset
        else:
            node._parameter_overrides[name] = taken
    try:
        return node.declare_parameter(name, value, d).value
    except InvalidParameterTypeException:
        got = node._parameter_overrides[name].value
        raise ValueError(
            f"{name}: expected {_KIND_WORDS.get(type(value), type(value).__name__)}, got {got!r}"
        ) from None
    except InvalidParameterValueException:
        got = node._parameter_overrides[name].value
        bounds = (d.floating_point_range or d.integer_range)[0]
        raise ValueError(f"{name}: {got!r} outside [{bounds.from_value}, {bounds.to_value}]") from None


_KIND_WORDS = {float: "a number", int: "an integer", str: "a string", bool: "true or false", list: "a list of numbers"}
