"""One batch run: plant core + damping law, every contract topic written to an MCAP log."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from shems_controller.laws import DampingLaw, LawError, make_law
from shems_msgs_py import cdr
from shems_msgs_py.contract import BODY_ACCEL, CLOCK, DAMPING_CMD, EXCITATION, MOUNT_STATE, STATUS
from shems_msgs_py.log import LogWriter
from shems_msgs_py.run_info import encode_json, run_info, status
from shems_msgs_py.samples import BodyAccel, DampingCommand, MountState
from shems_plant.model import BODY, COORDINATES, ENGINE
from shems_plant.params import VehicleParameters
from shems_plant.plausibility import check_resources
from shems_plant.plant import Plant

#: Largest magnitude of an observed quantity (SI units) before the run counts as diverged. No state of a
#: car comes near it (accelerations of a crash are 1e3 m/s^2); below it the squares of 1e8 samples still
#: sum to less than float64's 1.8e308, so r.m.s. figures stay finite. Beyond it the run has diverged.
DIVERGENCE_LIMIT = 1e100

#: Bytes the run keeps per control step: body accelerations (3) and commands (4), float64.
RESULT_BYTES_PER_STEP = 7 * 8


class DivergedError(RuntimeError):
    """The state became non-finite or beyond :data:`DIVERGENCE_LIMIT`: the run stopped at ``step`` (time ``t``, s) where ``quantity`` was
    ``value``; the log (if any) holds every step before it and a ``failed`` status."""

    def __init__(self, step: int, t: float, quantity: str, value: float) -> None:
        super().__init__(f"the run diverged at step {step} (t = {t:g} s): {quantity} = {value!r}")
        self.step, self.t, self.quantity, self.value = step, t, quantity, value


def _observed(mount: MountState, body: BodyAccel) -> list[tuple[str, np.ndarray]]:
    """The observed quantities with their names: accelerations by coordinate, mount states by mount."""
    return [*((f"{c}'' (acceleration)", body.body[i]) for i, c in enumerate(COORDINATES[BODY])),
            *((f"{c}'' (acceleration)", body.engine[i]) for i, c in enumerate(COORDINATES[ENGINE])),
            *((f"mount {i + 1} {name}", getattr(mount, name)[i]) for name in ("z_rel", "zdot_rel", "zdot_engine")
              for i in range(4))]


def check_finite(mount: MountState, body: BodyAccel) -> None:
    """DivergedError naming the first observed quantity of the step that is non-finite or beyond
    :data:`DIVERGENCE_LIMIT`, else nothing.

    One sum of squares per step (~4 us per control step, a few % of the step): non-finite or too large
    values make it non-finite or large.
    """
    observed = np.concatenate((body.body, body.engine, mount.z_rel, mount.zdot_rel, mount.zdot_engine))
    if float(observed @ observed) <= DIVERGENCE_LIMIT**2:  # NaN fails the comparison
        return
    for name, value in _observed(mount, body):
        if not abs(value) <= DIVERGENCE_LIMIT:
            raise DivergedError(mount.step, mount.t, name, float(value))
    raise DivergedError(mount.step, mount.t, "the sum of squares of the observed state", DIVERGENCE_LIMIT**2)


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
        raise LawError(f"{name}: c_min, c_max: the law's range [{law.c_min:g}, {law.c_max:g}] N s/m must lie within "
                       f"the vehicle's [mounts.c_semi_min, mounts.c_semi_max] = [{lo:g}, {hi:g}] N s/m")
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


def simulate(params: VehicleParameters, law: DampingLaw, out: str | Path | None = None,
             progress: Callable[[int, int], None] | None = None) -> RunResult:
    """Run the scenario of ``params`` under ``law``; write the log to ``out`` if given.

    ``progress(k, n)`` is called about once per simulated second, at least every 1 % of the run.

    Raises:
        ParameterError: the run would exceed the step or memory limit (before anything is allocated).
        DivergedError: the state became non-finite; the log holds the steps before and a failed status.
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
        writer.write(STATUS, 0, encode_json(status("running", 0, {})))
    every = max(1, min(round(1.0 / plant.control_period), n // 100))
    try:
        while not plant.finished:
            k, t_ns = plant.step, plant.time_ns
            mount, body, excitation = plant.observe()
            try:
                check_finite(mount, body)
            except DivergedError as exc:
                if writer:
                    writer.write(STATUS, t_ns, encode_json(status("failed", k, {"steps": k}, reason=str(exc))))
                raise
            c_semi = law(mount)
            if writer:
                writer.write(CLOCK, t_ns, cdr.encode_clock(t_ns))
                writer.write(MOUNT_STATE, t_ns, mount.encode())
                writer.write(BODY_ACCEL, t_ns, body.encode())
                writer.write(EXCITATION, t_ns, excitation.encode())
                writer.write(DAMPING_CMD, t_ns, DampingCommand(k, mount.t, c_semi).encode())
            plant.advance(c_semi)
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
