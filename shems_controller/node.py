"""``shems-controller``: ROS 2 node ``shems_controller``, answers each mount state with a damping command."""

from __future__ import annotations

import sys

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node

from shems_msgs_py.contract import CONTROLLER_NODE, DAMPING_CMD, MOUNT_STATE
from shems_msgs_py.node import RosArgumentError
from shems_msgs_py.node import init as ros_init
from shems_msgs_py.node import make_executor, message_class, qos_profile
from shems_msgs_py.samples import DampingCommand, MountState, SampleError
from shems_plant.params import defaults

from .laws import LawError, Setting, law_names, law_settings, law_values, make_law


def law_parameters() -> dict[str, Setting]:
    """The controller's law parameters: ``law``'s choice and the settings of every available law by name.

    Raises:
        LawError: two laws give one setting name different kinds (one ROS parameter cannot be both).
    """
    found: dict[str, Setting] = {}
    for name in law_names():
        for setting in law_settings(name):
            other = found.setdefault(setting.name, setting)
            if other.kind is not setting.kind:
                raise LawError(f"law {name!r}: setting {setting.name!r} is a {setting.kind.__name__}, "
                               f"another law's is a {other.kind.__name__}")
    return found


def law_from(values: dict):
    """Build the law named by ``values['law']`` from the flat ROS parameter values."""
    name = values["law"]
    return make_law(name, values["c_min"], values["c_max"], **law_values(name, values))


class ControllerNode(Node):
    def __init__(self) -> None:
        super().__init__(CONTROLLER_NODE)
        mounts = defaults().mounts
        self.parameters = law_parameters()
        any_type = ParameterDescriptor(dynamic_typing=True)  # `-p z_scale:=1` is a number too; laws validate
        self.declare_parameter("law", "fuzzy9", any_type)
        # a setting whose default the law derives is declared with the value the law derives for the
        # vehicle's damping range (e.g. c_constant: the middle of it)
        derived = {name: value for law in law_names()
                   for name, value in make_law(law, mounts.c_semi_min, mounts.c_semi_max).settings().items()}
        for name, setting in self.parameters.items():
            self.declare_parameter(name, setting.default if setting.default is not None else derived[name], any_type)
        self.law = law_from(self._values())
        self.add_on_set_parameters_callback(self._on_set)
        self.rejected = 0
        self.publisher = self.create_publisher(message_class(DAMPING_CMD), DAMPING_CMD, qos_profile(DAMPING_CMD))
        # history depth 1: the controller answers the newest state. Lockstep has one state outstanding at
        # a time, so nothing is lost; in real time a controller that falls behind skips stale states
        # instead of working through a growing queue (commands would age without bound).
        self.create_subscription(message_class(MOUNT_STATE), MOUNT_STATE, self._on_state,
                                 qos_profile(MOUNT_STATE, late_joiner=False, depth=1), raw=True)
        self.spinner = make_executor(self)  #: the executor that runs this node's callbacks
        self.get_logger().info(f"law {self.law.name} {self.law.settings()}")

    def _values(self, changes: dict | None = None) -> dict:
        values = {name: self.get_parameter(name).value for name in ("law", *self.parameters)}
        values.update(changes or {})
        return values

    def _on_set(self, parameters) -> SetParametersResult:
        changes = {p.name: p.value for p in parameters if p.name == "law" or p.name in self.parameters}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            law = law_from(self._values(changes))
        except (LawError, TypeError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.law = law
        self.get_logger().info(f"law now {law.name} {law.settings()}")
        return SetParametersResult(successful=True)

    def _on_state(self, data: bytes) -> None:
        try:
            state = MountState.decode(data)
            c_semi = self.law(state)
        except (SampleError, ValueError) as exc:
            self.rejected += 1
            self.get_logger().warning(f"mount state rejected ({exc}); {self.rejected} so far",
                                      throttle_duration_sec=1.0)
            return
        self.publisher.publish(DampingCommand(state.step, state.t, c_semi).encode())


def main(argv: list[str] | None = None) -> int:
    if argv is None and any(a in ("-h", "--help") for a in sys.argv[1:]):
        print("shems-controller [--ros-args -p law:=fuzzy9 -p z_scale:=1.8e-3 ...]\n"
              "ROS 2 node shems_controller: answers /shems/mount_state with /shems/damping_cmd.\n"
              f"Parameters: law (one of {', '.join(law_names())}) and the laws' settings: "
              f"{', '.join(law_parameters())}.")
        return 0
    try:
        stop = ros_init(argv)
    except RosArgumentError as exc:
        print(f"shems-controller: error: {exc}", file=sys.stderr)
        return 2
    try:
        node = ControllerNode()
    except (LawError, TypeError, ValueError) as exc:
        print(f"shems-controller: error: {exc}", file=sys.stderr)
        rclpy.shutdown()
        return 2
    try:
        while not stop:
            node.spinner.spin_once(timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
