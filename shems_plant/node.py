"""``shems-plant``: ROS 2 node ``shems_plant``, the vehicle plant in lockstep or real-time mode.

Every vehicle and scenario parameter is a declared ROS parameter named ``group.key`` (as in
defaults.yaml), so ``--ros-args --params-file`` takes the standard ROS YAML layout.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
import uuid
from collections import Counter

import numpy as np
import rclpy
from rcl_interfaces.msg import SetParametersResult
from rcl_interfaces.srv import GetParameters
from rclpy.node import Node
from rclpy.qos import ReliabilityPolicy

try:
    from rclpy.event_handler import SubscriptionEventCallbacks, UnsupportedEventTypeError
except ImportError:  # Humble
    from rclpy.qos_event import SubscriptionEventCallbacks, UnsupportedEventTypeError

from shems_msgs_py import cdr
from shems_msgs_py.contract import (
    BODY_ACCEL,
    CLOCK,
    CONTROLLER_NODE,
    DAMPING_CMD,
    DRAIN_TIMEOUT,
    EXCITATION,
    LAW,
    LAW_PARAMETER_NAMES,
    MOUNT_STATE,
    PLANT_NODE,
    RECORDER_STATUS,
    RUN_INFO,
    STATUS,
    TOPICS,
    relative_name,
)
from shems_msgs_py.node import (
    RosArgumentError,
    StopRequest,
    declare_typed,
    descriptor,
    heartbeat_period,
    make_executor,
    message_class,
    qos_profile,
    spin_for,
    take_values_as_declared,
    undeclared_parameters,
)
from shems_msgs_py.node import init as ros_init
from shems_msgs_py.run_info import encode_json, parse_run_info, run_info, status
from shems_msgs_py.samples import DampingCommand, SampleError
from shems_msgs_py.values import show

from .params import ParameterError, default_dict, flatten, from_dict, unflatten
from .plant import PLANT_START, DivergenceError, Plant, check_damping
from .plausibility import ENVELOPES

#: Node parameters: (default, description, minimum, maximum, changeable while running).
NODE_PARAMETERS: dict[str, tuple] = {
    "mode": (
        "lockstep",
        "lockstep: wait for each step's command; realtime: paced by the wall clock, latest command",
        None,
        None,
        False,
    ),
    # at least 1 ms: lockstep waits for each command by spinning the node's executor, which also answers the
    # parameter services; 0 never waited, so nearly every step went fail-safe and, with a large
    # controller_lost_after, `ros2 param set` found no answer for the rest of the run (real time: any value up
    # to one control period keeps the newest command only, as 0 did)
    "command_timeout": (
        0.5,
        "wall s: lockstep wait for a step's command; real time: oldest usable command",
        0.001,
        3600.0,
        True,
    ),
    "failsafe_damping": (
        0.0,
        "N s/m applied when no valid command comes: the mount falls back to passive",
        0.0,
        None,
        True,
    ),
    "start_timeout": (30.0, "wall s to wait for the controller (and the recorder) at the start", 0.0, 86400.0, False),
    "wait_for_recorder": (
        False,
        "also wait until a recorder (a reliable subscriber) reads every data topic",
        None,
        None,
        False,
    ),
    "discovery_settle": (
        3.0,
        "wall s from the start during which the plant looks for another plant on its topics and starts no run",
        0.0,
        600.0,
        False,
    ),
    # lockstep: consecutive steps without a command after which the controller counts as lost and the plant
    # stops waiting command_timeout per step. 3: a working controller answers within milliseconds, so three
    # timeouts in a row (1.5 s at the default command_timeout) are not a hiccup of a loaded machine, and the
    # run loses at most three waits to a dead controller
    "controller_lost_after": (
        3,
        "lockstep: consecutive steps without a command after which the controller is lost",
        1,
        None,
        True,
    ),
    "on_controller_lost": (
        "failsafe",
        "failsafe: go on at full speed with fail-safe damping | stop: end the run",
        None,
        None,
        True,
    ),
}
NODE_CHOICES = {"mode": ("lockstep", "realtime"), "on_controller_lost": ("failsafe", "stop")}

#: A controller still listed in the ROS graph, and not known dead by its liveliness lease, counts as lost only
#: after this many times ``controller_lost_after`` missed steps. A SIGKILLed process stays listed until its DDS
#: participant lease ends (20 s with Fast DDS), so waiting for it to leave would cost 40 command timeouts; our
#: controller's law record offers a lease of 0.5 s (LAW_QOS), which lapses within about a second of a kill, so
#: it is lost after ``controller_lost_after`` timeouts as one gone from the graph is (1.5 s at the defaults). A
#: controller that publishes no law record (another make) and is still listed: silent for 2 x 3 timeouts in a
#: row (3 s at the default), twice as far from a hiccup as one gone from the graph needs to be.
LISTED_FACTOR = 2

#: Longest wait for one step's command, in command timeouts, while messages keep coming (a burst being worked
#: through): 40 (20 s at the default 0.5 s) is four times the 20,000-command burst's 5 s on a loaded 2-core
#: machine (about 4000 rejections per second), and bounds the hold of an endless stream of bad messages.
MAX_WAIT_FACTOR = 40

#: Steps run at once, without waiting per step, while a lost controller leaves the plant on fail-safe damping
#: (``on_controller_lost:=failsafe``): every step's state, clock, accelerations and excitation are published as
#: ever; after each block the plant looks for the controller's return. 200 steps: a returning controller is
#: answered within 0.2 s of simulation, and the look (one spin of the executor) costs nothing per step.
FAILSAFE_BLOCK = 200
#: Steps between waits, in fail-safe blocks, for the readers of the clock, accelerations and excitation to
#: acknowledge what was published (the lost controller's reader of the state may be a killed process that never
#: does). A keep-last writer drops its oldest sample, taken by every reader or not, once its history (2000 samples)
#: is full, so a reader slower than the plant must not fall 2000 steps behind: 1000 is half the history. Before the
#: history is full nothing is dropped, and no wait is needed (Fast DDS acknowledges only at its heartbeats then,
#: every 3 s, measured: 0.8-1.1 s per wait); once it is full, each write carries a heartbeat and the acknowledgement
#: takes milliseconds (measured: 1-21 ms).
ACK_EVERY = 1000
#: Longest wait, wall s, for one such acknowledgement: a reader that takes longer is left behind (reliable delivery
#: goes on; what it still misses 2000 samples later is lost to it, and its final account names it).
BLOCK_ACK_TIMEOUT = 1.0

#: Real time: a step is late when the plant reaches its wall-clock tick more than this many wall s after it (the
#: plant has fallen behind the wall clock). 10 ms is 10 steps at 1 kHz: a plant that far behind no longer runs in
#: real time in any sense a user of the timing means; below it, the scheduling jitter of a loaded non-real-time
#: kernel (single steps a few ms late, measured on the 2-core VM: p99 command ages of 6-8 steps) would mark most
#: runs. The first late step is logged once; late steps and the worst lag are in every real-time status.
REALTIME_TOLERANCE = 0.010

#: Exit status of a run whose state diverged (as shems-sim's).
EXIT_DIVERGED = 3


def _descriptions() -> dict[str, str]:
    """``group.key`` -> the comment of its line in defaults.yaml (what it is, its unit, why that value)."""
    from importlib import resources

    out, group = {}, ""
    for line in resources.files("shems_plant").joinpath("defaults.yaml").read_text().splitlines():
        body, _, comment = line.partition("#")
        if not body.strip():
            continue
        key = body.split(":")[0].strip()
        if not line.startswith(" "):
            group = key
        else:
            out[f"{group}.{key}"] = comment.strip()
    return out


class AnotherPlantError(RuntimeError):
    """Another plant works on this plant's topics (a second plant in the namespace, whatever its node name)."""

    def __init__(self, other: str) -> None:
        super().__init__(
            f"another plant is on these topics: {other} (domain {os.environ.get('ROS_DOMAIN_ID', '0')}): two plants "
            "on one set of topics would take each other's commands and merge their runs in the log; start this "
            "one in another namespace (--ros-args -r __ns:=/car2) or ROS domain (a plant that was killed stays "
            "listed for about 20 s, until its DDS lease ends)"
        )


class PlantNode(Node):
    def __init__(self, stop: StopRequest) -> None:
        super().__init__(PLANT_NODE)
        self.started = time.monotonic()  #: wall time (monotonic, s) at which the node joined the graph
        self.stop = stop  #: set by SIGINT / SIGTERM
        flat = flatten(default_dict())
        # vehicle and scenario parameters: read-only (a change mid-run would make the run two runs); the
        # parameter set validates their values itself and names the field when one is wrong
        descriptions = _descriptions()
        values = {}
        for name, value in flat.items():
            value = [float(v) for v in value] if isinstance(value, list) else value
            group, _, key = name.partition(".")
            envelope = ENVELOPES.get(group, {}).get(key)
            # a range on the scalar parameters only: ROS defines ranges for numbers, not for arrays
            low, high = (envelope.low, envelope.high) if envelope and isinstance(value, float) else (None, None)
            text = descriptions.get(name, name)
            found = declare_typed(self, name, value, descriptor(name, value, text, low, high, read_only=True))
            values[name] = found if isinstance(found, (str, int, float, bool)) else list(found)
        node_values = {}
        for name, (value, text, low, high, live) in NODE_PARAMETERS.items():
            node_values[name] = declare_typed(
                self,
                name,
                value,
                descriptor(name, value, text, low, high, read_only=not live, choices=NODE_CHOICES.get(name, ())),
            )
        take_values_as_declared(self, {n: type(v) for n, v in (flat | node_values).items()}, frozenset())
        unknown = undeclared_parameters(self)
        if unknown:
            raise ParameterError(
                f"unknown parameter{'s' * (len(unknown) > 1)} {', '.join(unknown)} (shems-plant --help lists them)"
            )
        self.params = from_dict(unflatten(values))
        self.mode = node_values["mode"]
        self.start_timeout = node_values["start_timeout"]
        self.wait_for_recorder = node_values["wait_for_recorder"]
        #: wall s from the node's start during which it looks for another plant on its topics (a second plant in
        #: the namespace, which would merge both runs) and starts no run. The default 3 s: on a loaded 2-core
        #: machine (Fast DDS, one host) the graph listed an existing plant 0.5-2.5 s after the start (measured
        #: with the node names, which come after the endpoints' discovery), but once more than 3 s under the
        #: full test suite; the controller, discovered the same way, is waited for anyway, so a start costs at
        #: most the difference. A slower network wants more.
        self.discovery_settle = node_values["discovery_settle"]
        self._apply(node_values)
        self.plant = Plant(self.params)
        self.counters = Counter(steps=0, commands=0, failsafe_steps=0, rejected=0, dropped=0)
        #: reason -> commands rejected (invalid), and valid commands dropped (never applied), each one counted
        self.rejections: Counter = Counter()
        self.drops: Counter = Counter()
        self.max_lag = 0.0  #: real time: the furthest the plant fell behind its wall-clock tick, wall s
        if self.mode == "realtime":
            self.counters["late_steps"] = 0  # steps reached more than REALTIME_TOLERANCE after their tick
        self.ages: Counter = Counter()
        self.latest: DampingCommand | None = None  #: newest valid command received
        self._latest_used = True  #: the newest valid command was applied (or counted as dropped)
        self._in_failsafe = False
        self._missed = 0  #: consecutive lockstep steps without a command
        self._lost_at: int | None = None  #: step at which the controller was declared lost (None: not lost)
        self._acknowledged_step = 0  #: the step up to which fail-safe blocks were last acknowledged (ACK_EVERY)
        self._heard = False  #: a valid command for a step at or after _lost_at came in (the controller is back)
        self.run_id = str(uuid.uuid4())  #: identifies this run in run_info and every status
        self._status_due = 0.0  #: wall time (monotonic, s) at which the periodic status is due
        self._last_step: int | None = None  #: the last step whose state, clock, body and excitation were published
        self._last_time_ns: int | None = None  #: its simulation time, ns
        self.pub = {
            topic: self.create_publisher(message_class(topic), relative_name(topic), qos_profile(topic))
            for topic in (CLOCK, MOUNT_STATE, BODY_ACCEL, EXCITATION, RUN_INFO, STATUS)
        }
        # keep all: no burst of bad messages can push the answer of the current step out of the history, and
        # every command is taken and counted (real time holds only the newest, but a depth-1 history replaced
        # the others unseen, so they were neither rejected nor dropped in the counts)
        self.command_sub = self.create_subscription(
            message_class(DAMPING_CMD),
            relative_name(DAMPING_CMD),
            self._on_command,
            qos_profile(DAMPING_CMD, late_joiner=False, keep_all=True),
            raw=True,
        )
        self._recorder_closed = False  #: a recorder of this run said it closed (it takes nothing more)
        self.create_subscription(
            message_class(STATUS),
            relative_name(RECORDER_STATUS),
            self._on_recorder_account,
            qos_profile(RUN_INFO),
            raw=True,
        )
        #: writers of the controller's law record alive by their liveliness lease (None: none seen yet, e.g. a
        #: controller of another make that publishes no law record; then only the ROS graph tells)
        self._controller_alive: int | None = None
        try:
            self.create_subscription(
                message_class(LAW),
                relative_name(LAW),
                lambda _data: None,  # (watched for its writer's liveliness only; the recorder keeps the records)
                qos_profile(LAW, late_joiner=False, depth=1, liveliness=True),
                raw=True,
                event_callbacks=SubscriptionEventCallbacks(liveliness=self._on_controller_liveliness),
            )
        except UnsupportedEventTypeError:  # (an rmw without liveliness events)
            self.get_logger().info("no liveliness events in this rmw: a killed controller is told by the ROS graph")
        self._rejection_logged = -math.inf  #: wall time (monotonic, s) of the last rejection logged
        self._arrived_at: float | None = None  #: wall time (monotonic, s) of the newest message (None: none since)
        self._pending: dict = {}  #: accepted live parameter changes, applied at the start of the next step
        #: "run <id> of <node>": a complete, valid run_info of another run on this plant's run_info topic (a
        #: running plant's is latched, so it comes as soon as the two match), whatever that plant's node name
        self.other_run: str | None = None
        self.create_subscription(
            message_class(RUN_INFO), relative_name(RUN_INFO), self._on_run_info, qos_profile(RUN_INFO), raw=True
        )
        self.spinner = make_executor(self)  #: the executor that runs this node's callbacks
        self.add_on_set_parameters_callback(self._on_set)

    # -- parameters -------------------------------------------------------------------------------
    def _check(self, values: dict) -> np.ndarray:
        """The fail-safe damping of the node parameters ``values`` (all of them), after checking them:
        ParameterError or ValueError names the field."""
        for name, choices in NODE_CHOICES.items():
            if values[name] not in choices:
                raise ParameterError(f"{name}: must be {' or '.join(map(repr, choices))}, got {values[name]!r}")
        failsafe = np.full(4, float(values["failsafe_damping"]))
        check_damping(failsafe, self.params.mounts.c_semi_min, self.params.mounts.c_semi_max)
        return failsafe

    def _apply(self, values: dict) -> None:
        """Check and take the node parameters (ParameterError names the field); ``values`` holds them all."""
        self.failsafe = self._check(values)
        self.command_timeout = float(values["command_timeout"])
        self.lost_after = int(values["controller_lost_after"])
        self.on_lost = values["on_controller_lost"]

    def _on_set(self, parameters) -> SetParametersResult:
        """A live change of a changeable node parameter: checked now, applied at the start of the next step (a
        wait in progress keeps the value it started with) and logged there, in the node's log and as a
        ``parameters_changed`` status with that step as ``applies_from_step``. A change to the values in force
        (``ros2 param load`` of a dump) changes nothing and is not logged."""
        current = {name: self.get_parameter(name).value for name in NODE_PARAMETERS} | self._pending
        changes = {p.name: p.value for p in parameters if p.name in NODE_PARAMETERS and p.value != current[p.name]}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            self._check(current | changes)
        except (ParameterError, ValueError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._pending |= changes
        return SetParametersResult(successful=True)

    def _apply_pending(self) -> None:
        """Take the live changes accepted since the last step: they apply from the current step on."""
        if not self._pending:
            return
        changes, self._pending = self._pending, {}
        self._apply({name: self.get_parameter(name).value for name in NODE_PARAMETERS} | changes)
        step = self.plant.step
        self.get_logger().info(f"from step {step}: {changes}")
        self._status("running", event="parameters_changed", applies_from_step=step, changes=changes)

    # -- commands ---------------------------------------------------------------------------------
    def _reject(self, kind: str, reason: str) -> None:
        """Count a rejected command under ``kind``; log at most one a second. (Throttled here, not by rclpy's
        ``throttle_duration_sec``: rclpy looks up the caller's frame on every call, 0.6 ms of CPU against
        0.01 ms for the rejection itself, so a burst would be worked through 70 times slower.)"""
        self.counters["rejected"] += 1
        self.rejections[kind] += 1
        now = time.monotonic()
        if now >= self._rejection_logged + 1.0:
            self._rejection_logged = now
            self.get_logger().warning(f"damping command rejected: {reason} ({self.counters['rejected']} so far)")

    def _on_command(self, data: bytes) -> None:
        self._arrived_at = time.monotonic()
        try:
            command = DampingCommand.decode(data)
        except SampleError as exc:
            return self._reject("undecodable", str(exc))
        try:
            check_damping(command.c_semi, self.params.mounts.c_semi_min, self.params.mounts.c_semi_max)
        except ValueError as exc:
            return self._reject("damping out of range", str(exc))
        k = self.plant.step
        if command.step > k:
            return self._reject("step from the future", f"step {command.step} is from the future (plant at {k})")
        if self.mode == "lockstep" and command.step < k:
            if self._lost_at is not None and command.step >= self._lost_at:
                self._heard = True  # a late answer to a state published while lost: proof of life, not an error
                return None
            return self._reject("step from the past", f"step {command.step} is from the past (plant at {k})")
        if self.latest is not None and command.step < self.latest.step:
            return self._drop("older than the newest held")  # (real time: it came after a newer one)
        if not self._latest_used:
            self._drop("superseded before it was applied")  # (real time: two commands within one period)
        self.latest, self._latest_used = command, False

    def _drop(self, reason: str) -> None:
        """Count a valid command that is never applied (real time holds the newest command only)."""
        self.counters["dropped"] += 1
        self.drops[reason] += 1

    def _on_run_info(self, data: bytes) -> None:
        """Note a complete, valid run_info of another run (a stray String or this run's own is no plant)."""
        try:
            document = json.loads(cdr.decode_string(data))
            run = parse_run_info(document)
        except (cdr.CdrError, ValueError, RecursionError):
            return
        if run.run_id != self.run_id and self.other_run is None:
            self.other_run = f"run {show(run.run_id)} of node {show(document['node'])}"

    # -- run --------------------------------------------------------------------------------------
    def _status(self, state: str, **extra) -> None:
        """Publish the status (on every change of state or event, and at 1 Hz of wall time by ``_tick``)."""
        if self.mode == "realtime":
            extra = {"max_lag_s": round(self.max_lag, 6), "lag_tolerance_s": REALTIME_TOLERANCE} | extra
        self.pub[STATUS].publish(
            encode_json(
                status(
                    state,
                    self.plant.step,
                    self.counters,
                    mode=self.mode,
                    run_id=self.run_id,
                    rejected_by_reason=dict(self.rejections),
                    dropped_by_reason=dict(self.drops),
                    **extra,
                )
            )
        )
        self._status_due = time.monotonic() + 1.0

    def _final(self, state: str, **extra) -> None:
        """The run's last status (finished or failed), with what a recorder must have to hold the whole run:
        ``last_step`` / ``last_time_ns`` (the last step published on the data topics and /clock, None when
        none was) and ``last_command_step`` (the newest valid command received, None when none was)."""
        self._status(
            state,
            last_step=self._last_step,
            last_time_ns=self._last_time_ns,
            last_command_step=None if self.latest is None else self.latest.step,
            **extra,
        )

    def wait_for_acknowledgements(self, timeout: float) -> bool:
        """Wait until every reader has acknowledged every sample this node wrote, or ``timeout`` wall s pass:
        a reliable writer repairs losses only while it exists. True when all are acknowledged. (A reader
        acknowledges when a heartbeat asks: within one heartbeat period, :func:`~shems_msgs_py.node.heartbeat_period`.)

        Once the controller is lost, its reader of the mount state may be a killed process, matched until its
        discovery lease ends (20 s): the mount state then gets at most one heartbeat period after the other
        topics are acknowledged, time enough for the recorder's reader, whose link the others show up, and no
        wait at all once a recorder of this run says it closed (``shems/recorder_status``): it takes nothing more.
        """
        deadline = time.monotonic() + timeout
        lost = self._lost_at is not None
        waiting = self._wait_acknowledged(
            [pub for topic, pub in self.pub.items() if not (lost and topic == MOUNT_STATE)], timeout
        )
        if lost:
            until = min(deadline, time.monotonic() + heartbeat_period())
            state = [self.pub[MOUNT_STATE]]
            while state and not self._recorder_closed and time.monotonic() < until:
                state = self._wait_acknowledged(state, 0.05)
                spin_for(self.spinner, 0.01)  # (a recorder's account)
            waiting += [] if self._recorder_closed else state
        if waiting:
            self.get_logger().warning(
                f"not acknowledged by every reader within {timeout} s: {[pub.topic_name for pub in waiting]}"
            )
        return not waiting

    @staticmethod
    def _wait_acknowledged(publishers: list, timeout: float) -> list:
        """Wait until every reader of each of ``publishers`` has acknowledged all its samples, at most ``timeout``
        wall s: the publishers still waiting then."""
        from rclpy.duration import Duration

        until = time.monotonic() + timeout
        while publishers and time.monotonic() < until:
            publishers = [pub for pub in publishers if not pub.wait_for_all_acked(Duration(seconds=0.05))]
        return publishers

    def _on_recorder_account(self, data: bytes) -> None:
        """A recorder's account (``shems/recorder_status``): one that closed while recording this run ends the
        final wait for a lost controller's reader (see :meth:`wait_for_acknowledgements`)."""
        try:
            account = json.loads(cdr.decode_string(data))
        except (cdr.CdrError, ValueError, RecursionError):
            return
        if isinstance(account, dict) and account.get("state") == "closed" and account.get("run_id") == self.run_id:
            self._recorder_closed = True

    def _on_controller_liveliness(self, info) -> None:
        """The law record's writers alive (``alive_count``): 0 once a controller's liveliness lease has lapsed; None
        again once no writer is known at all (a dead one is unmatched when its discovery lease ends, and a
        controller of another make that replaces it publishes no law record: the ROS graph tells then)."""
        self._controller_alive = info.alive_count if info.alive_count or info.not_alive_count else None

    def _tick(self, state: str) -> None:
        """The periodic status: the counters as they are now, once a second of wall time."""
        if time.monotonic() >= self._status_due:
            self._status(state)

    def _law_info(self) -> dict:
        client = self.create_client(GetParameters, f"{self.controller_name()}/get_parameters")
        try:
            if not client.wait_for_service(timeout_sec=2.0):
                return {"name": "unknown", "settings": {}}
            future = client.call_async(GetParameters.Request(names=list(LAW_PARAMETER_NAMES)))
            self.spinner.spin_until_future_complete(future, timeout_sec=2.0)
            if not future.done() or future.result() is None:
                return {"name": "unknown", "settings": {}}
        finally:
            self.destroy_client(client)  # out of the wait set of every later step
        values = {}
        for name, value in zip(LAW_PARAMETER_NAMES, future.result().values):
            values[name] = {
                1: value.bool_value,
                2: value.integer_value,
                3: value.double_value,
                4: value.string_value,
            }.get(value.type)
        # (an unset setting, one the law derives from its range, is not in the settings)
        return {"name": values.pop("law", "unknown"), "settings": {k: v for k, v in values.items() if v is not None}}

    def controller_name(self) -> str:
        """Fully qualified name of the controller this plant works with: ``shems_controller`` in its namespace."""
        return f"{self.get_namespace().rstrip('/')}/{CONTROLLER_NODE}"

    def controller_in_graph(self) -> bool:
        """True when the controller node (by name, in this node's namespace) is in the ROS graph."""
        return (CONTROLLER_NODE, self.get_namespace()) in self.get_node_names_and_namespaces()

    def controller_connected(self) -> bool:
        """True when the controller node subscribes to the mount state and publishes damping commands, and both
        endpoints are matched with this node's (not merely any node on those topics)."""

        def of_controller(infos) -> bool:
            return any(i.node_name == CONTROLLER_NODE and i.node_namespace == self.get_namespace() for i in infos)

        readers = self.get_subscriptions_info_by_topic(self.pub[MOUNT_STATE].topic_name)
        writers = self.get_publishers_info_by_topic(self.command_sub.topic_name)
        # every listed reader of the mount state matched with our writer, so the controller's is among them
        return (
            of_controller(readers)
            and self.pub[MOUNT_STATE].get_subscription_count() >= len(readers)
            and of_controller(writers)
            and self.command_sub.get_publisher_count() >= len(writers)
        )

    def other_plant(self) -> str | None:
        """Another plant on this plant's topics, named, or None: the run_info of another run (see
        :meth:`_on_run_info`), or a node in the ROS graph that plays the plant's part, publishing the mount
        state and taking the damping commands (by role, not name: ``-r __node:=shems_plant2`` is a plant too; a
        ``ros2 topic pub`` or a recorder is not).

        The part is looked up per DDS participant (a process), by the first 12 bytes of the endpoints' GIDs, its
        GUID prefix (DDSI-RTPS 9.3.1): the graph lists an endpoint before its node's name (as
        ``_NODE_NAME_UNKNOWN_``), so names would pair the endpoints of unrelated nodes."""
        if self.other_run is not None:
            return self.other_run

        def participant(info) -> bytes:
            return bytes(info.endpoint_gid[:12])

        readers = {participant(i) for i in self.get_subscriptions_info_by_topic(self.command_sub.topic_name)}
        writers = self.get_publishers_info_by_topic(self.pub[MOUNT_STATE].topic_name)
        plants = {participant(i): i for i in writers if participant(i) in readers}  # this one among them
        if len(plants) < 2:
            return None
        names = sorted(
            "a node whose name is not discovered yet"
            if i.node_name == "_NODE_NAME_UNKNOWN_"  # (rmw's placeholder)
            else f"node {i.node_namespace.rstrip('/')}/{i.node_name}"
            for i in plants.values()
        )
        if (mine := f"node {self.get_fully_qualified_name()}") in names:
            names.remove(mine)  # (one of them: a namesake's is the other)
        return ", ".join(names)

    def reliably_read(self, topic: str) -> bool:
        """True when a node other than this plant subscribes to ``topic`` with reliable delivery: a recorder
        (ours, ``ros2 bag record``). A best-effort reader, such as the Foxglove bridge, is a live view that may
        lose samples: it does not hold the run, so it does not count."""
        me = (self.get_name(), self.get_namespace())
        return any(
            (r.node_name, r.node_namespace) != me and r.qos_profile.reliability == ReliabilityPolicy.RELIABLE
            for r in self.get_subscriptions_info_by_topic(topic)
        )

    def wait_for_controller(self, timeout: float) -> str | None:
        """Wait until the controller (and, with ``wait_for_recorder``, a recorder) is connected, at least
        ``discovery_settle`` s, and at most ``timeout`` s: None when they are, else what is missing.

        Raises:
            AnotherPlantError: another plant is on this plant's topics.
        """
        deadline = time.monotonic() + timeout
        while True:
            # a plant that comes later sees this one and refuses itself; the run_info of another run (that
            # plant runs) is refused whenever it comes
            other = self.other_plant() if time.monotonic() - self.started <= self.discovery_settle else self.other_run
            if other is not None:
                raise AnotherPlantError(other)
            missing = []
            if not self.controller_connected():
                missing.append(
                    f"no controller {self.controller_name()} on {self.pub[MOUNT_STATE].topic_name} / "
                    f"{self.command_sub.topic_name}"
                )
            if self.wait_for_recorder:
                recorded = [self.pub[t] for t in (CLOCK, BODY_ACCEL, EXCITATION, STATUS)]
                unread = [
                    p.topic_name
                    for p in recorded
                    if not (p.get_subscription_count() and self.reliably_read(p.topic_name))
                ]
                if not self.reliably_read(self.command_sub.topic_name):  # (the plant's own subscription is no recorder)
                    unread.append(self.command_sub.topic_name)
                if unread:
                    missing.append(f"no recorder (wait_for_recorder): no reliable subscriber of {', '.join(unread)}")
            settled = time.monotonic() - self.started >= self.discovery_settle
            if settled and not missing:
                return None
            if (missing and time.monotonic() >= deadline) or self.stop:
                return "; ".join(missing)
            self._tick("waiting")
            self.spinner.spin_once(timeout_sec=0.05)

    def run(self) -> int:
        try:
            missing = self.wait_for_controller(self.start_timeout)
        except AnotherPlantError as exc:
            self.get_logger().error(str(exc))
            return 2
        if missing is not None:
            if self.stop:
                return 130
            self.get_logger().error(f"{missing} within {self.start_timeout} s")
            self._final("failed", reason="no controller" if missing.startswith("no controller") else "no recorder")
            return 1
        info = run_info(
            self.params.to_dict(),
            self._law_info(),
            self.mode,
            plant_start=PLANT_START,
            node=self.get_fully_qualified_name(),
            run_id=self.run_id,
            n_steps=self.plant.n_steps,
            period_ns=self.plant.period_ns,
            topics={t: pub.topic_name for t, pub in self.pub.items()} | {DAMPING_CMD: self.command_sub.topic_name},
        )
        self.pub[RUN_INFO].publish(encode_json(info))
        self._status("running")
        period = self.plant.control_period
        wall_start = time.monotonic()  # reset by the handshake of step 0
        while not self.plant.finished:
            if self.stop:
                self.get_logger().info(f"stopped at step {self.plant.step}: {dict(self.counters)}")
                self._final("failed", reason="interrupted")
                return 130
            if self.other_run is not None:  # (a plant that did not see this one start: both runs are void)
                self.get_logger().error(f"stopped at step {self.plant.step}: {AnotherPlantError(self.other_run)}")
                self._final("failed", reason="another plant", other_run=self.other_run)
                return 1
            self._apply_pending()
            self._tick("running")
            if self._lost_at is not None and self.on_lost == "failsafe" and self.mode == "lockstep":
                try:
                    self._failsafe_block()
                except DivergenceError as exc:
                    return self._diverged(exc)
                continue
            k, t_ns = self.plant.step, self.plant.time_ns
            mount, body, excitation = self.plant.observe_encoded()
            self.pub[MOUNT_STATE].publish(mount)  # first: the controller works while we publish on
            self.pub[CLOCK].publish(cdr.encode_clock(t_ns))
            self.pub[BODY_ACCEL].publish(body)
            self.pub[EXCITATION].publish(excitation)
            self._last_step, self._last_time_ns = k, t_ns
            if k == 0:
                # the handshake: the loop is closed once the first answer is back (the command path is
                # discovered separately from the state path); real-time pacing starts from here
                command = self._await_command(0, self.start_timeout)
                wall_start = time.monotonic() - period
            elif self.mode == "lockstep":
                command = self._lockstep_command(k) if self._lost_at is None else None
                if command is None and self._lost_at is not None and self.on_lost == "stop":
                    self._final("failed", reason="controller lost")
                    self.get_logger().error(f"stopped at step {k}: controller lost ({dict(self.counters)})")
                    return 1
            else:
                command = self._latest_command(wall_start + (k + 1) * period)
            if self.stop:
                continue  # an interrupted wait is no fail-safe step: the loop's top ends the run
            try:
                self.plant.advance(self._damping(k, command))
            except DivergenceError as exc:
                return self._diverged(exc)
            self.counters["steps"] += 1
        extra = {"command_age_steps": dict(sorted(self.ages.items()))} if self.mode == "realtime" else {}
        self._final("finished", wall_s=round(time.monotonic() - wall_start, 6), **extra)
        self.get_logger().info(f"finished: {dict(self.counters)}")
        return 0

    def _diverged(self, exc: DivergenceError) -> int:
        """End a run whose state diverged: a failed status naming the step and the coordinate (DOF), and the
        exit status of shems-sim for it. The data of the steps before are published already."""
        self.get_logger().error(f"stopped: {exc}")
        self._final(
            "failed",
            reason="diverged",
            message=str(exc),
            diverged_step=exc.step,
            coordinate=exc.coordinate,
            quantity=exc.quantity,
        )
        return EXIT_DIVERGED

    def _damping(self, k: int, command: DampingCommand | None) -> np.ndarray:
        """c_semi to apply at step k: the command's, or the fail-safe one (counted, and marked in the
        status at the start and end of each fail-safe stretch)."""
        if command is None:
            self.counters["failsafe_steps"] += 1
            if not self._in_failsafe:
                self.get_logger().warning(f"step {k}: no valid command, fail-safe damping {self.failsafe[0]} N s/m")
                self._status("running", event="failsafe_start")
            self._in_failsafe = True
            return self.failsafe
        self.counters["commands"] += 1
        self._latest_used = True  # (a command applied is self.latest)
        if self.mode == "realtime":
            self.ages[k - command.step] += 1
        if self._in_failsafe:
            self.get_logger().info(f"step {k}: commands back")
            self._status("running", event="failsafe_end")
        self._in_failsafe = False
        return command.c_semi

    def _lockstep_command(self, k: int) -> DampingCommand | None:
        """The command answering step k in lockstep, waited for while the controller answers (once it is lost,
        see :meth:`_controller_lost`, the steps run in :meth:`_failsafe_block` until it is back)."""
        command = self._await_command(k, self.command_timeout)
        self._missed = 0 if command is not None else self._missed + 1
        if self._missed >= self.lost_after:
            in_graph = self.controller_in_graph()
            if not in_graph or self._controller_alive == 0 or self._missed >= LISTED_FACTOR * self.lost_after:
                self._controller_lost(k, in_graph)
        return command

    def _failsafe_block(self) -> None:
        """Up to FAILSAFE_BLOCK steps with the fail-safe damping while the controller is lost, at the batch
        engine's speed: each step published as in lockstep (state, clock, accelerations, excitation) and counted
        as a fail-safe step, no wait per step. Then, every ACK_EVERY steps once past the history depth, a wait
        for the readers of the clock, accelerations and excitation to acknowledge (the lost controller's reader
        of the state may be a killed process that never does), and a look for the controller: a valid answer
        to any step since it was lost resumes lockstep from the next step (``controller_back``)."""
        publish = [self.pub[topic].publish for topic in (MOUNT_STATE, CLOCK, BODY_ACCEL, EXCITATION)]
        for _ in range(min(FAILSAFE_BLOCK, self.plant.n_steps - self.plant.step)):
            k, t_ns = self.plant.step, self.plant.time_ns
            mount, body, excitation = self.plant.observe_encoded()
            for send, message in zip(publish, (mount, cdr.encode_clock(t_ns), body, excitation)):
                send(message)
            self._last_step, self._last_time_ns = k, t_ns
            self.plant.advance(self._damping(k, None))
            self.counters["steps"] += 1
        k = self.plant.step
        # a keep-last writer drops its oldest sample, acknowledged or not, once its history is full: past the
        # depth, every ACK_EVERY steps wait for the readers to have taken what came before
        if k - self._acknowledged_step >= ACK_EVERY and k > TOPICS[CLOCK][1].depth:
            self._wait_acknowledged([self.pub[topic] for topic in (CLOCK, BODY_ACCEL, EXCITATION)], BLOCK_ACK_TIMEOUT)
            self._acknowledged_step = k
        spin_for(self.spinner, 0.001)  # the commands that came in meanwhile
        if self._heard:
            self.get_logger().info(f"step {k}: controller back, lockstep resumed")
            self._status("running", event="controller_back")
            self._lost_at, self._heard, self._missed = None, False, 0

    def _controller_lost(self, k: int, in_graph: bool) -> None:
        """Declare the controller lost at step k: ``controller_lost_after`` steps in a row without a command and
        the controller gone from the ROS graph or its liveliness lease lapsed (the writer of its law record,
        ``/shems/law``), or LISTED_FACTOR times as many steps while it is still listed and alive or not watched
        (a killed process stays listed until its discovery lease ends). Logged and in the status, once."""
        if not in_graph:
            where = "gone from the ROS graph"
        elif self._controller_alive == 0:
            where = "its liveliness lease lapsed (a killed process stays listed in the ROS graph a while)"
        else:
            where = "still listed in the ROS graph (a killed process stays listed until its discovery lease ends)"
        action = "stopping" if self.on_lost == "stop" else "fail-safe damping without waiting per step"
        self.get_logger().error(f"step {k}: controller lost: no command for {self._missed} steps, {where}; {action}")
        self._status(
            "running",
            event="controller_lost",
            controller_in_graph=in_graph,
            controller_alive=self._controller_alive,
            missed_steps=self._missed,
        )
        self._lost_at = k - self._missed + 1  # an answer to any missed step shows the controller is back
        self._acknowledged_step = k

    def _await_command(self, k: int, timeout: float) -> DampingCommand | None:
        """The command answering step k, or None once ``timeout`` wall s have passed with no command message
        coming in (counted from the start of the wait, or from the newest message taken).

        While messages keep coming, the plant is working through a queue (a burst of bad commands, each
        rejected) that may hold the answer, so it does not give up however long that takes; only silence runs
        the timeout out. (A grace of 0.1 s after each message instead lost the answer in 1 of 3 runs of the
        20,000-message burst at a load of 4 on 2 cores: the burst's delivery pauses, and the controller's answer
        lags, by a fair part of a second there.) A stream of bad messages, more than one per ``timeout``, holds
        a wait open for at most MAX_WAIT_FACTOR timeouts; then the step is a missed one.
        """
        start = time.monotonic()
        deadline, limit = start + timeout, start + MAX_WAIT_FACTOR * timeout
        while True:
            if self.latest is not None and self.latest.step == k:
                return self.latest
            if self._arrived_at is not None:  # a message came in: busy, not waiting for a silent controller
                deadline = min(max(deadline, self._arrived_at + timeout), limit)
            now = time.monotonic()
            if now >= deadline or self.stop:
                return None
            self._tick("running")
            self._arrived_at = None
            self.spinner.spin_once(timeout_sec=min(deadline - now, 0.05))

    def _latest_command(self, tick: float) -> DampingCommand | None:
        """Real time: the newest valid command at the wall-clock ``tick`` (monotonic s) of the current step, or None
        when it is older than ``command_timeout``. A step reached more than REALTIME_TOLERANCE after its tick is
        counted late (``late_steps``), the worst lag kept (``max_lag_s``), the first one logged."""
        lag = time.monotonic() - tick
        if lag > REALTIME_TOLERANCE:
            self.counters["late_steps"] += 1
            if self.counters["late_steps"] == 1:
                self.get_logger().warning(
                    f"step {self.plant.step}: real time not held: {1e3 * lag:.1f} ms behind the wall clock (tolerance "
                    f"{1e3 * REALTIME_TOLERANCE:g} ms); late steps and the worst lag are counted in the status"
                )
        self.max_lag = max(self.max_lag, lag)
        while True:
            remaining = tick - time.monotonic()
            self.spinner.spin_once(timeout_sec=max(0.0, min(remaining, 0.01)))
            if remaining <= 0 or self.stop:
                break
        if self.latest is None:
            return None
        if self.plant.step - self.latest.step > max(1, math.ceil(self.command_timeout / self.plant.control_period)):
            if not self._latest_used:  # (a command that came too late to be of use)
                self._latest_used = True
                self._drop("older than command_timeout")
            return None
        return self.latest


def main(argv: list[str] | None = None) -> int:
    if argv is None and any(a in ("-h", "--help") for a in sys.argv[1:]):
        print(
            "shems-plant [--ros-args -p mode:=lockstep|realtime -p simulation.duration:=10.0 "
            "--params-file FILE]\nROS 2 node shems_plant: the 10-DOF vehicle; parameters are those of "
            "defaults.yaml as group.key,\nplus " + ", ".join(NODE_PARAMETERS) + "."
        )
        return 0
    try:
        stop = ros_init(argv)
    except RosArgumentError as exc:
        print(f"shems-plant: error: {exc}", file=sys.stderr)
        return 2
    try:
        node = PlantNode(stop)
    except (ParameterError, ValueError) as exc:
        print(f"shems-plant: error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        code = node.run()
        # an interrupted run (Ctrl-C, a launcher's stop) waits at most 3 s, not the full drain: it was asked to
        # end (1 s was seen too short for the recorder to take the final status on a loaded 2-core machine)
        node.wait_for_acknowledgements(DRAIN_TIMEOUT if code != 130 else 3.0)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
