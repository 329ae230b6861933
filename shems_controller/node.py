"""``shems-controller``: ROS 2 node ``shems_controller``, answers each mount state with a damping command."""

from __future__ import annotations

import json
import sys
from collections import Counter

import rclpy
import rclpy.parameter
from rcl_interfaces.msg import ParameterType, SetParametersResult
from rclpy.node import Node

from shems_msgs_py import cdr
from shems_msgs_py.contract import CONTROLLER_NODE, DAMPING_CMD, LAW, MOUNT_STATE, RUN_INFO, relative_name
from shems_msgs_py.node import (
    RosArgumentError,
    declare_typed,
    descriptor,
    make_executor,
    message_class,
    qos_profile,
    spin_for,
    take_values_as_declared,
)
from shems_msgs_py.node import init as ros_init
from shems_msgs_py.run_info import encode_json, law_record, parse_run_info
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
                raise LawError(
                    f"law {name!r}: setting {setting.name!r} is a {setting.kind.__name__}, "
                    f"another law's is a {other.kind.__name__}"
                )
    return found


def law_from(values: dict, run_parameters: dict | None = None):
    """Build the law named by ``values['law']`` from the flat ROS parameter values, bound to the run's
    parameters (the plant's run_info ``parameters``) once they are known."""
    name = values["law"]
    law = make_law(name, values["c_min"], values["c_max"], **law_values(name, values))
    if run_parameters is not None:
        law.bind_run(run_parameters)
    return law


class ControllerNode(Node):
    def __init__(self) -> None:
        super().__init__(CONTROLLER_NODE)
        self.parameters = law_parameters()
        names = law_names()
        declare_typed(self, "law", "fuzzy9", descriptor("law", "fuzzy9", "damping law", choices=tuple(names)))
        # the damping range defaults to the vehicle's (shems-sim's default too); clipped to the running plant's
        # limits once its run_info is in
        mounts = defaults().mounts
        range_defaults = {"c_min": mounts.c_semi_min, "c_max": mounts.c_semi_max}
        for name, setting in self.parameters.items():
            if setting.default is None and name not in range_defaults:
                # a setting the law derives (c_constant: the middle of [c_min, c_max]; c_sky: c_max) is declared
                # unset, with dynamic typing, so that the law derives it from the range actually used, as
                # shems-sim does: a value computed here from the vehicle's default range would contradict a
                # user's c_max. Its descriptor still gives its kind's range and says how the law derives it.
                d = descriptor(
                    name,
                    setting.kind(),
                    f"{setting.description} [not set: the law derives it]",
                    setting.minimum,
                    setting.maximum,
                    choices=setting.choices,
                )
                d.type, d.dynamic_typing = ParameterType.PARAMETER_NOT_SET, True
                declare_typed(self, name, None, d, setting.kind)
                continue
            value = setting.kind(range_defaults.get(name, setting.default))
            declare_typed(
                self,
                name,
                value,
                descriptor(name, value, setting.description, setting.minimum, setting.maximum, choices=setting.choices),
            )
        unset = frozenset(n for n, s in self.parameters.items() if s.default is None and n not in range_defaults)
        take_values_as_declared(self, {n: s.kind for n, s in self.parameters.items()}, unset)
        #: the plant's damping limits (c_semi_min, c_semi_max), N s/m, once its run_info is in
        self.plant_limits: tuple[float, float] | None = None
        #: the parameters of the plant's run (its run_info), once it is in; a law that reads the run
        #: (``RUN_VALUES``, e.g. comfort's vehicle speed) is bound to them and answers no state before
        self.run_parameters: dict | None = None
        self.held: MountState | None = None  #: a state that came before the run_info such a law needs
        self.law = law_from(self._values())
        self.rejected: Counter = Counter()  #: input -> messages rejected (mount_state, run_info)
        self.answered: int | None = None  #: step of the last mount state answered
        self.revision = 0  #: law revisions published so far (0: the law of the start)
        self.run_id: str | None = None  #: the run id of the plant's run_info, once it is in
        self.change_reason = "parameter change"  #: the law record's reason for an accepted parameter change
        # the law record of the start is published once the plant's run_info is in, with its run id
        self.law_pub = self.create_publisher(message_class(LAW), relative_name(LAW), qos_profile(LAW, liveliness=True))
        self.add_on_set_parameters_callback(self._on_set)
        self.publisher = self.create_publisher(
            message_class(DAMPING_CMD), relative_name(DAMPING_CMD), qos_profile(DAMPING_CMD)
        )
        self.create_subscription(
            message_class(RUN_INFO), relative_name(RUN_INFO), self._on_run_info, qos_profile(RUN_INFO), raw=True
        )
        # the step count of the plant's run (from its run_info): a state beyond it is no state of the run
        self.n_steps: int | None = None
        # keep all: no burst of bad messages can push a real state out of the history (a depth-1 history held
        # only the last arrival, so a bad state just after the real state k replaced it and lockstep lost step
        # k to a fail-safe step). _newest takes the whole queue each time and answers the newest valid state,
        # so a controller that falls behind (real time, or lockstep after the plant went on without it) skips
        # the stale states instead of working through them (its commands would age without bound)
        self.state_sub = self.create_subscription(
            message_class(MOUNT_STATE),
            relative_name(MOUNT_STATE),
            self._on_state,
            qos_profile(MOUNT_STATE, late_joiner=False, keep_all=True),
            raw=True,
        )
        self.skipped = 0  #: valid states not answered because a newer one was queued behind them
        self.spinner = make_executor(self)  #: the executor that runs this node's callbacks

    def _publish_law(self, reason: str, changes: dict | None = None, first: bool = False) -> None:
        """Publish the law on the law record: every command answering a step >= ``from_step`` is computed with
        it (in lockstep, exactly from that step: the next state to answer is the one after the last answered).
        The ``first`` record of a run is from step 0 (states answered before its run_info came in were answered
        with this law too). Only with a run: a record names its run id; before any run there is nothing to
        record (the start record carries the law in force then)."""
        if self.run_id is None:
            self.get_logger().info(f"law {self.law.name} {self.law.settings()} (no run yet)")
            return
        from_step = 0 if first or self.answered is None else self.answered + 1
        record = law_record(
            self.law.name,
            self.law.settings(),
            from_step,
            self.revision,
            reason,
            changes or {},
            self.get_fully_qualified_name(),
            self.run_id,
        )
        self.law_pub.publish(encode_json(record))
        self.get_logger().info(f"law {self.law.name} {self.law.settings()} from step {from_step} ({reason})")
        self.revision += 1

    def _values(self, changes: dict | None = None) -> dict:
        values = {name: self.get_parameter(name).value for name in ("law", *self.parameters)}
        values.update(changes or {})
        return values

    def _on_set(self, parameters) -> SetParametersResult:
        """A live change of the law or its settings: checked, taken and published on the law record. A change
        to the values in force (``ros2 param load`` of a dump) changes nothing and publishes nothing."""
        changes = {
            p.name: p.value
            for p in parameters
            if (p.name == "law" or p.name in self.parameters) and p.value != self.get_parameter(p.name).value
        }
        if not changes:
            return SetParametersResult(successful=True)
        try:
            law = law_from(self._values(changes), self.run_parameters)
            self._check_limits(law.c_min, law.c_max)
        except (LawError, TypeError, ValueError) as exc:
            self.get_logger().warning(f"parameter change refused: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        self.law = law
        self._publish_law(self.change_reason, changes)
        return SetParametersResult(successful=True)

    def _check_limits(self, c_min: float, c_max: float) -> None:
        """Raise LawError when the damping range leaves the plant's limits (known from its run_info)."""
        if self.plant_limits is None:
            return
        low, high = self.plant_limits
        if c_min < low:
            raise LawError(f"c_min: {c_min} N s/m below the plant's limit c_semi_min = {low} N s/m")
        if c_max > high:
            raise LawError(f"c_max: {c_max} N s/m above the plant's limit c_semi_max = {high} N s/m")

    def _on_run_info(self, data: bytes) -> None:
        """:meth:`_adopt_run`, then answer a state held for it (a law that reads the run answers none before)."""
        self._adopt_run(data)
        if self.held is not None and self.run_parameters is not None:
            state, self.held = self.held, None
            self._answer(state)

    def _adopt_run(self, data: bytes) -> None:
        """Learn the run answered: its id, step count and damping limits, from a complete, valid run_info (any
        other is rejected and counted). A run_info of a new run id is the plant of the next run (a controller
        may outlive a run): the controller answers that run from then on, with its step count and limits. The
        law record of a run's start (from step 0, with its run id) is published then. A law outside the limits
        is clipped to them, both ends in one change, and the law record says so."""
        try:
            document = json.loads(cdr.decode_string(data))
            run = parse_run_info(document)
            if run.run_id != self.run_id:
                self.law.bind_run(document["parameters"])  # (LawError: a ValueError)
        except (cdr.CdrError, ValueError, RecursionError) as exc:
            self.rejected["run_info"] += 1
            self.get_logger().warning(f"run_info ignored: {exc}", throttle_duration_sec=1.0)
            return
        if run.run_id == self.run_id:
            return
        self.run_parameters = document["parameters"]
        new_run = self.run_id is not None
        if new_run:
            self.get_logger().info(
                f"new run {run.run_id} ({run.n_steps} steps, damping limits [{run.c_semi_min}, {run.c_semi_max}] "
                f"N s/m) after run {self.run_id}: answering it from now on"
            )
            self.answered, self.revision = None, 0  # (the law record of a run counts its revisions from 0)
        self.plant_limits, self.run_id, self.n_steps = (run.c_semi_min, run.c_semi_max), run.run_id, run.n_steps
        self._publish_law("new run" if new_run else "start", first=True)
        c_min, c_max = max(self.law.c_min, run.c_semi_min), min(self.law.c_max, run.c_semi_max)
        if (c_min, c_max) == (self.law.c_min, self.law.c_max) or c_min > c_max:
            if c_min > c_max:  # (review: this was refused by _on_set after "clipped" had been logged)
                self.get_logger().error(
                    f"damping range [{self.law.c_min}, {self.law.c_max}] N s/m lies outside the plant's limits "
                    f"[{run.c_semi_min}, {run.c_semi_max}]: not clipped; the plant rejects the commands"
                )
            return
        self.get_logger().warning(
            f"damping range [{self.law.c_min}, {self.law.c_max}] N s/m clipped to the "
            f"plant's limits: c_min {c_min}, c_max {c_max}"
        )
        # atomically: _on_set checks the two as one range (one at a time, each was checked against the other's
        # old value, and clipping both ends was refused)
        self.change_reason = "clipped to the plant's limits"
        try:
            self.set_parameters_atomically(
                [
                    rclpy.parameter.Parameter(name, value=value)
                    for name, value, old in (("c_min", c_min, self.law.c_min), ("c_max", c_max, self.law.c_max))
                    if value != old
                ]
            )
        finally:
            self.change_reason = "parameter change"

    def _reject(self, exc: ValueError) -> None:
        """Count a rejected mount state and say why (logged at most once a second)."""
        self.rejected["mount_state"] += 1
        self.get_logger().warning(
            f"mount state rejected ({exc}); {self.rejected['mount_state']} so far", throttle_duration_sec=1.0
        )

    def _decode(self, data: bytes) -> MountState | None:
        """The mount state in ``data``, or None when it is rejected (also a step beyond the run's steps)."""
        try:
            state = MountState.decode(data)
        except SampleError as exc:
            self._reject(exc)
            return None
        if self.n_steps is not None and state.step >= self.n_steps:
            self._reject(ValueError(f"step {state.step} beyond the run's {self.n_steps} steps"))
            return None
        return state

    def _newest(self, state: MountState | None) -> MountState | None:
        """The newest valid state among ``state`` and every state queued behind it (all taken now; the older
        valid ones are counted in ``skipped``). In lockstep the plant waits for one state's answer, so the queue
        holds that state and whatever else arrived: invalid states are rejected, never answered instead of it.
        In real time, and after the plant went on without a lost controller, the newest state wins, so a
        controller that falls behind does not work through a backlog."""
        sub = self.state_sub
        with sub.handle:
            while (taken := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                newer = self._decode(taken[0])
                if newer is not None:
                    self.skipped += state is not None
                    state = newer
        return state

    def _on_state(self, data: bytes) -> None:
        state = self._newest(self._decode(data))
        if state is None:
            return
        if type(self.law).RUN_VALUES and self.run_parameters is None:
            self.held = state  # answered once the run_info is in (_on_run_info)
            return
        self._answer(state)

    def _answer(self, state: MountState) -> None:
        """Publish the law's command answering ``state``."""
        try:
            c_semi = self.law(state)
        except ValueError as exc:  # (a law of a plugin may refuse a state)
            return self._reject(exc)
        self.publisher.publish(DampingCommand(state.step, state.t, c_semi).encode())
        self.answered = state.step


def main(argv: list[str] | None = None) -> int:
    if argv is None and any(a in ("-h", "--help") for a in sys.argv[1:]):
        print(
            "shems-controller [--ros-args -p law:=fuzzy9 -p z_scale:=1.8e-3 ...]\n"
            "ROS 2 node shems_controller: answers /shems/mount_state with /shems/damping_cmd.\n"
            f"Parameters: law (one of {', '.join(law_names())}) and the laws' settings: "
            f"{', '.join(law_parameters())}."
        )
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
            spin_for(node.spinner, 0.1)
        node.get_logger().info(f"stopped: rejected {dict(node.rejected)}, skipped {node.skipped} stale states")
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
