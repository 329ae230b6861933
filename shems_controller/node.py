"""``shems-controller``: ROS 2 node ``shems_controller``, answers each mount state with a damping command."""

from __future__ import annotations

import sys

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node

from shems_msgs_py.contract import CONTROLLER_NODE, DAMPING_CMD, MOUNT_STATE
from shems_msgs_py.node import init as ros_init
from shems_msgs_py.node import make_executor, message_class, qos_profile
from shems_msgs_py.samples import DampingCommand, MountState, SampleError
from shems_plant.params import defaults

from .laws import V_SCALE_DEFAULT, Z_SCALE_DEFAULT, LawError, make_law

#: ROS parameters of the law and their defaults (names shared with the plant through the contract).
LAW_PARAMETERS = {
    "law": "fuzzy9",
    "c_min": None,  # from the vehicle defaults
    "c_max": None,
    "c_constant": 1000.0,
    "z_scale": Z_SCALE_DEFAULT,
    "v_scale": V_SCALE_DEFAULT,
    "skyhook_mode": "continuous",
    "c_sky": 2000.0,
}


def law_from(values: dict):
    """Build the law named by ``values['law']`` from the flat ROS parameter values."""
    name = values["law"]
    extra = {"constant": {"c_constant": values["c_constant"]},
             "skyhook": {"mode": values["skyhook_mode"], "c_sky": values["c_sky"]},
             "fuzzy3": {"z_scale": values["z_scale"], "v_scale": values["v_scale"]},
             "fuzzy9": {"z_scale": values["z_scale"], "v_scale": values["v_scale"]}}.get(name, {})
    return make_law(name, values["c_min"], values["c_max"], **extra)


class ControllerNode(Node):
    def __init__(self) -> None:
        super().__init__(CONTROLLER_NODE)
        mounts = defaults().mounts
        any_type = ParameterDescriptor(dynamic_typing=True)  # `-p z_scale:=1` is a number too; laws validate
        for name, value in LAW_PARAMETERS.items():
            self.declare_parameter(name, value if value is not None else
                                   (mounts.c_semi_min if name == "c_min" else mounts.c_semi_max), any_type)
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
        values = {name: self.get_parameter(name).value for name in LAW_PARAMETERS}
        values.update(changes or {})
        return values

    def _on_set(self, parameters) -> SetParametersResult:
        changes = {p.name: p.value for p in parameters if p.name in LAW_PARAMETERS}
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
              f"Parameters: {', '.join(LAW_PARAMETERS)}; law is one of passive, constant, skyhook, fuzzy3, fuzzy9.")
        return 0
    stop = ros_init(argv)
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
