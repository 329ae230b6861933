"""One batch run: plant core + damping law, every contract topic written to an MCAP log."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from shems_controller.laws import DampingLaw, LawError, make_law
from shems_msgs_py import cdr
from shems_msgs_py.contract import BODY_ACCEL, CLOCK, DAMPING_CMD, EXCITATION, LAW, MOUNT_STATE, STATUS
from shems_msgs_py.log import LogWriter
from shems_msgs_py.run_info import encode_json, law_record, run_info, status
from shems_msgs_py.samples import BodyAccel, DampingCommand, ExcitationSample, MountState
from shems_plant.params import VehicleParameters
from shems_plant.plant import OBSERVATION_SIZE, OBSERVATION_SLICES, PLANT_START, BatchPlant, DivergenceError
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


#: Control steps whose messages are written together (one ``LogWriter.write_rows`` call).
BLOCK_STEPS = 1024

#: The topics of every control step of a batch run, in the order they are written.
STEP_TOPICS = (CLOCK, MOUNT_STATE, BODY_ACCEL, EXCITATION, DAMPING_CMD)

#: The observation columns of each sample message (the rows of BatchObservation hold them in message order).
_SAMPLES = (
    (MountState, slice(OBSERVATION_SLICES["z_rel"].start, OBSERVATION_SLICES["zdot_engine"].stop)),
    (BodyAccel, slice(OBSERVATION_SLICES["body"].start, OBSERVATION_SLICES["engine_accel"].stop)),
    (ExcitationSample, slice(OBSERVATION_SLICES["road"].start, OBSERVATION_SLICES["engine_load"].stop)),
)


def write_steps(
    writers: Sequence[LogWriter], first_step: int, plant: BatchPlant, observations: np.ndarray, commands: np.ndarray
) -> None:
    """The messages of the K control steps from ``first_step`` of the scenarios of ``plant``, one log each
    (``writers[i]`` for scenario i): /clock and the four sample topics, from the observation rows
    (K, N, OBSERVATION_SIZE) and commands c_semi (K, N, 4), N s/m; the same messages as ``Plant.observe()``
    and ``DampingCommand(...).encode()`` give step by step. The clock and the step/time columns are shared."""
    steps = np.arange(first_step, first_step + len(observations))
    times_ns = steps * plant.period_ns
    clock = cdr.encode_clocks(times_ns)
    head = np.empty((len(steps), 2))
    head[:, 0], head[:, 1] = steps, steps * plant.control_period  # step k and t = k * control_period, s
    for i, writer in enumerate(writers):
        payloads = [clock]
        payloads += [sample.codec.encode_rows(np.hstack([head, observations[:, i, part]])) for sample, part in _SAMPLES]
        payloads.append(DampingCommand.codec.encode_rows(np.hstack([head, commands[:, i]])))
        writer.write_rows(STEP_TOPICS, times_ns, payloads)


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
        KeyboardInterrupt: Ctrl-C; the log holds every step before and an "interrupted" status.
        LawError: the law cannot take what it reads from the run (:meth:`DampingLaw.bind_run`).
        OSError: the log cannot be written.
    """
    check_resources(params, RESULT_BYTES_PER_STEP)
    law.bind_run(params.to_dict())
    start = time.perf_counter()
    plant = BatchPlant([params])  # one scenario: the study engine's plant with N = 1
    n = plant.n_steps
    accel = np.empty((n, 3))
    commands = np.empty((n, 4))
    observations = np.empty((min(BLOCK_STEPS, n), OBSERVATION_SIZE))  # the steps not yet in the log
    body = OBSERVATION_SLICES["body"]
    writer = LogWriter(out) if out is not None else None
    info = run_info(params.to_dict(), {"name": law.name, "settings": law.settings()}, "batch", plant_start=PLANT_START)
    if writer:
        writer.write_run_info(0, info)
        # the law record of the run (revision 0), as the controller node publishes it in a distributed run
        writer.write(LAW, 0, encode_json(law_record(law.name, law.settings(), 0, 0, "start", {}, "batch", None)))
        writer.write(STATUS, 0, encode_json(status("running", 0, {})))
    every = max(1, min(round(1.0 / plant.control_period), n // 100))
    logged = recorded = 0  # steps whose messages are written / held in observations and commands

    def log_steps(stop: int) -> None:
        nonlocal logged
        first, logged = logged, stop  # logged before writing: a failed write is never repeated (no duplicates)
        accel[first:stop] = observations[: stop - first, body]
        if writer and stop > first:
            write_steps([writer], first, plant, observations[: stop - first, None], commands[first:stop, None])

    try:
        while not plant.finished:
            k = plant.step
            obs = plant.observe()
            c_semi = law.damping_batch(obs.z_rel, obs.zdot_rel, obs.zdot_engine)
            observations[k - logged] = obs.values[0]
            try:
                plant.advance(c_semi)  # checks the command first
            except DivergenceError as exc:
                commands[k], recorded = c_semi[0], k + 1
                log_steps(recorded)  # every step before, and the command that diverged
                if writer:
                    failed = status("failed", k, {"steps": k}, reason=str(exc))
                    writer.write(STATUS, k * plant.period_ns, encode_json(failed))
                raise
            commands[k], recorded = c_semi[0], k + 1
            if recorded - logged == len(observations):
                log_steps(recorded)
            if progress and recorded % every == 0:
                progress(recorded, n)
        log_steps(n)
        if writer:
            writer.write(STATUS, plant.time_ns, encode_json(status("finished", n, {"steps": n})))
    except KeyboardInterrupt:
        if writer:  # Ctrl-C: the steps so far, then a final status that says so, as the plant node's does
            log_steps(recorded)
            stopped = status("failed", recorded, {"steps": recorded}, reason="interrupted")
            writer.write(STATUS, recorded * plant.period_ns, encode_json(stopped))
        raise
    finally:
        try:
            log_steps(recorded)  # an error mid-run: the steps held so far are not lost
        finally:
            if writer:
                writer.close()
    wall = time.perf_counter() - start
    return RunResult(n, wall, accel, commands, n * plant.control_period, writer.path if writer else None)
