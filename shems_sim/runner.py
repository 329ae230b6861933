"""One batch run: plant core + damping law, every contract topic written to an MCAP log."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from shems_controller.laws import DampingLaw, LawError, make_law
from shems_msgs_py import cdr
from shems_msgs_py.contract import BODY_ACCEL, CLOCK, DAMPING_CMD, EXCITATION, LAW, MOUNT_STATE, STATUS
from shems_msgs_py.log import LogWriter
from shems_msgs_py.run_info import encode_json, law_record, run_info, status
from shems_msgs_py.samples import DampingCommand
from shems_plant.params import VehicleParameters
from shems_plant.plant import DivergenceError, Plant
from shems_plant.plausibility import check_resources

#: Bytes the run keeps per control step: body accelerations (3) and commands (4), float64.
RESULT_BYTES_PER_STEP = 7 * 8


def law_for(params: VehicleParameters, name: str, settings: Mapping[str, Any]) -> DampingLaw:
    """The law ``name`` with ``settings`` for the vehicle ``params``; LawError naming the setting.

    ``c_min`` / ``c_max`` among the settings narrow the law's damping range (default: the vehicle's
    ``mounts.c_semi_min`` / ``mounts.c_semi_max``, also for None); the range must lie within the
    vehicle's, which the plant enforces on every command.
    """
    rest = dict(settings)
    lo, hi = params.mounts.c_semi_min, params.mounts.c_semi_max
    c_min, c_max = rest.pop("c_min", None), rest.pop("c_max", None)
    law = make_law(name, lo if c_min is None else c_min, hi if c_max is None else c_max, **rest)
    if law.c_min < lo or law.c_max > hi:
        raise LawError(
            f"{name}: c_min, c_max: the law's range [{law.c_min:g}, {law.c_max:g}] N s/m must lie within "
            f"the vehicle's [mounts.c_semi_min, mounts.c_semi_max] = [{lo:g}, {hi:g}] N s/m"
        )
    return law


@dataclass(frozen=True)
class RunResult:
    """Summary of a batch run.

    Attributes:
        steps: control steps integrated.
        wall_time: s.
        body_accel: (steps, 3) body z_b'' (m/s^2), phi'', theta'' (rad/s^2) at the steps.
        c_semi: (steps, 4) commands applied, N s/m.
        simulated: simulated time, s.
        log: the MCAP file written, if any.
    """

    steps: int
    wall_time: float
    body_accel: np.ndarray
    c_semi: np.ndarray
    simulated: float
    log: Path | None

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second."""
        return self.simulated / self.wall_time


def simulate(
    params: VehicleParameters,
    law: DampingLaw,
    out: str | Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> RunResult:
    """Run the scenario of ``params`` under ``law``; write the log to ``out`` if given.

    ``progress(k, n)`` is called about once per simulated second, at least every 1 % of the run.

    Raises:
        ParameterError: the run would exceed the step or memory limit (before anything is allocated).
        DivergenceError: the state diverged; the log holds every step before and a failed status.
        OSError: the log cannot be written.
    """
    check_resources(params, RESULT_BYTES_PER_STEP)
    start = time.perf_counter()
    plant = Plant(params)
    n = plant.n_steps
    accel = np.empty((n, 3))
    commands = np.empty((n, 4))
    writer = LogWriter(out) if out is not None else None
    info = run_info(params.to_dict(), {"name": law.name, "settings": law.settings()}, "batch")
    if writer:
        writer.write_run_info(0, info)
        # the law record of the run (revision 0), as the controller node publishes it in a distributed run
        writer.write(LAW, 0, encode_json(law_record(law.name, law.settings(), 0, 0, "start", {}, "batch", None)))
        writer.write(STATUS, 0, encode_json(status("running", 0, {})))
    every = max(1, min(round(1.0 / plant.control_period), n // 100))
    try:
        while not plant.finished:
            k, t_ns = plant.step, plant.time_ns
            mount, body, excitation = plant.observe()
            c_semi = law(mount)
            if writer:
                writer.write(CLOCK, t_ns, cdr.encode_clock(t_ns))
                writer.write(MOUNT_STATE, t_ns, mount.encode())
                writer.write(BODY_ACCEL, t_ns, body.encode())
                writer.write(EXCITATION, t_ns, excitation.encode())
                writer.write(DAMPING_CMD, t_ns, DampingCommand(k, mount.t, c_semi).encode())
            try:
                plant.advance(c_semi)
            except DivergenceError as exc:
                if writer:
                    writer.write(STATUS, t_ns, encode_json(status("failed", k, {"steps": k}, reason=str(exc))))
                raise
            accel[k] = body.body
            commands[k] = c_semi
            if progress and (k + 1) % every == 0:
                progress(k + 1, n)
        if writer:
            writer.write(STATUS, plant.time_ns, encode_json(status("finished", n, {"steps": n})))
    finally:
        if writer:
            writer.close()
    wall = time.perf_counter() - start
    return RunResult(n, wall, accel, commands, n * plant.control_period, writer.path if writer else None)
