"""The study engine: many cases (parameter set + law) simulated together, one metrics row per case.

Cases are grouped by ``simulation.step``, ``simulation.control_period`` and ``simulation.duration``
(a :class:`~shems_plant.plant.BatchPlant` needs them shared), each group is cut into batches of at most
``batch_size`` cases in input order, and every batch is advanced as one :class:`BatchPlant` under one
:func:`~shems_controller.laws.stack_laws` evaluation per control step, with the metrics of
:class:`~shems_analysis.streaming.RunMetrics` accumulated as the steps come (memory independent of the
duration; about 1.2 MB per case of a batch, so ~150 MB at the default batch size).

Guarantees:

- a case's row does not depend on the other cases of the call, the batch size or the order of the
  cases: every batched operation is per scenario (tested bit for bit, a case alone and in a mixed
  batch); the study may chunk cases over processes freely, and over hosts that share the NumPy/BLAS
  build and CPU type (another BLAS kernel may round a scenario's own products differently, ~1e-16);
- its body figures equal ``shems-rms`` (:func:`shems_analysis.report.evaluate`, no skip) on the case's
  log to 1e-9, and its states the single-scenario ``shems-sim`` run's to 1e-12 (relative).

Logs (``keep_logs``) hold every contract topic as ``shems-sim`` writes them, run_info mode ``"study"``.

Rows: ``{**case.labels, "law": case.law, "seed": <simulation.seed>, <METRIC_COLUMNS>}`` (labels first,
in their order; floats and ints only in the metric columns). A case whose state diverges stops the call
with :class:`~shems_plant.plant.DivergenceError` whose ``scenario`` is the case's index in ``cases``.
A law setting or damping limit that is invalid raises :class:`~shems_controller.laws.LawError` (a
ValueError) before anything runs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shems_analysis.report import signals
from shems_analysis.streaming import COLUMNS, RunMetrics
from shems_controller.laws import DampingLaw, LawError, make_law, stack_laws
from shems_msgs_py.contract import STATUS
from shems_msgs_py.log import LogWriter
from shems_msgs_py.run_info import encode_json, run_info, status
from shems_plant.params import VehicleParameters
from shems_plant.plant import (
    OBSERVATION_SIZE,
    OBSERVATION_SLICES,
    PLANT_START,
    BatchPlant,
    DivergenceError,
)
from shems_sim.runner import write_steps

#: Metric columns of every row, units in the names: ``_m_s2`` m/s^2, ``_rad_s2`` rad/s^2, ``_s1_75``
#: s^1.75 (VDV), ``_m`` m, ``_N`` N, ``_N_s_m`` N s/m; crest factors and fractions are dimensionless;
#: b / phi / theta = body vertical (ISO 2631-1 Wk), pitch and roll (We); mounts 1..4 as in the contract.
#: See :class:`shems_analysis.streaming.RunMetrics` for each definition.
METRIC_COLUMNS: tuple[str, ...] = COLUMNS

#: Default most cases advanced together (input memory ~1.1 MB per case; wider batches gain little).
BATCH_SIZE = 128

#: Control steps buffered between metric updates and progress calls.
_FLUSH = 256


@dataclass(frozen=True)
class Case:
    """One simulation of a study.

    Attributes:
        params: the full validated parameter set (its ``simulation.seed`` seeds the road).
        law: law name (see :func:`shems_controller.laws.law_names`).
        law_settings: settings passed to ``make_law``; ``c_min`` / ``c_max`` among them set the law's
            damping range (default: ``params.mounts.c_semi_min`` / ``c_semi_max``; the plant refuses
            commands outside the mounts' range).
        labels: the varied keys and their values, copied to the front of the case's row.
        name: file stem of the case's log under ``keep_logs`` (default ``case-<index in cases>``; names
            must be unique within a call, a log of the same name is overwritten).
    """

    params: VehicleParameters
    law: str
    law_settings: Mapping[str, Any] = field(default_factory=dict)
    labels: Mapping[str, Any] = field(default_factory=dict)
    name: str = ""


def make_case_law(case: Case) -> DampingLaw:
    """The case's law with its damping range, bound to the case's run (:meth:`DampingLaw.bind_run`); LawError
    when a setting is invalid or the range exceeds the mounts' (the plant would refuse the commands)."""
    settings = dict(case.law_settings)
    mounts = case.params.mounts
    law = make_law(
        case.law, settings.pop("c_min", mounts.c_semi_min), settings.pop("c_max", mounts.c_semi_max), **settings
    )
    if law.c_min < mounts.c_semi_min or law.c_max > mounts.c_semi_max:
        raise LawError(
            f"{case.law}: damping range [{law.c_min}, {law.c_max}] N s/m outside the mounts' "
            f"[mounts.c_semi_min, mounts.c_semi_max] = [{mounts.c_semi_min}, {mounts.c_semi_max}]"
        )
    law.bind_run(case.params.to_dict())
    return law


def run_cases(
    cases: Sequence[Case],
    keep_logs: Path | None = None,
    progress: Callable[[int], None] | None = None,
    batch_size: int = BATCH_SIZE,
    rotational: str = "We",
) -> list[dict[str, Any]]:
    """Simulate ``cases`` and return one row per case, in input order (see the module docstring).

    Args:
        cases: the cases.
        keep_logs: directory for each case's MCAP log (``<name>.mcap``, the format of ``shems-sim``;
            slower: every sample is encoded); None writes nothing.
        progress: called now and then with the number of case control steps completed since its previous
            call (a batch of 64 cases advanced by 256 steps reports 16384); the total is
            ``sum(case.params.simulation.n_steps)``.
        batch_size: most cases advanced together (does not change any row).
        rotational: weighting of the pitch and roll figures, ``We`` or ``none`` (:func:`shems_analysis.report.signals`).

    Raises:
        LawError: an invalid law or setting. DivergenceError: a case's state became non-finite
        (``scenario`` = its index in ``cases``). ValueError: batch_size < 1.
    """
    if batch_size < 1:
        raise ValueError(f"batch_size must be >= 1, got {batch_size}")
    signals(rotational)  # a bad weighting is refused before anything runs
    laws = [make_case_law(case) for case in cases]  # every setting checked before anything runs
    if keep_logs is not None:
        keep_logs = Path(keep_logs)
        keep_logs.mkdir(parents=True, exist_ok=True)
    groups: dict[tuple[float, float, float], list[int]] = {}
    for i, case in enumerate(cases):
        s = case.params.simulation
        groups.setdefault((s.step, s.control_period, s.duration), []).append(i)
    rows: list[dict[str, Any]] = [{} for _ in cases]
    for indices in groups.values():
        for start in range(0, len(indices), batch_size):
            batch = indices[start : start + batch_size]
            paths = None
            if keep_logs is not None:
                paths = [keep_logs / f"{cases[i].name or f'case-{i}'}.mcap" for i in batch]
            try:
                metrics = _run_batch([cases[i] for i in batch], [laws[i] for i in batch], paths, progress, rotational)
            except DivergenceError as exc:
                raise DivergenceError(batch[exc.scenario], exc.step, exc.coordinate, exc.quantity) from None
            for i, values in zip(batch, metrics):
                case = cases[i]
                rows[i] = {**case.labels, "law": case.law, "seed": case.params.simulation.seed, **values}
    return rows


def _run_batch(
    cases: Sequence[Case],
    laws: Sequence[DampingLaw],
    log_paths: Sequence[Path] | None,
    progress: Callable[[int], None] | None,
    rotational: str = "We",
) -> list[dict[str, Any]]:
    """Metrics of one batch of cases that share step, control period and duration."""
    plant = BatchPlant([case.params for case in cases])
    law = stack_laws(laws)
    n = plant.n_scenarios
    mounts = [case.params.mounts for case in cases]
    metrics = RunMetrics(
        1.0 / plant.control_period,
        np.array([m.k_en for m in mounts]),
        np.array([m.c_en for m in mounts]),
        np.array([w.c_min for w in laws]),
        np.array([w.c_max for w in laws]),
        rotational,
        plant.start_body,  # the filters start where the plant started
    )
    logs = _BatchLogs(cases, laws, log_paths) if log_paths is not None else None
    block_steps = min(_FLUSH, plant.n_steps)
    values = np.empty((block_steps, n, OBSERVATION_SIZE))  # the steps not yet in the metrics (and logs)
    commands = np.empty((block_steps, n, 4))
    done = held = logged = 0  # steps in the metrics / held in values and commands / in the logs

    def log_held() -> None:
        nonlocal logged
        first, logged = logged, held  # marked before writing: a failed write is never repeated (no duplicates)
        if logs and held > first:
            write_steps(
                logs.writers, first, plant, values[first - done : held - done], commands[first - done : held - done]
            )

    def flush() -> None:
        nonlocal done
        log_held()
        if held > done:
            block, c_semi = values[: held - done], commands[: held - done]

            def columns(name: str) -> np.ndarray:  # (N, columns, steps), time last: see shems_analysis.streaming
                return np.ascontiguousarray(block[:, :, OBSERVATION_SLICES[name]].transpose(1, 2, 0))

            metrics.update(
                columns("body"), columns("z_rel"), columns("zdot_rel"), np.ascontiguousarray(c_semi.transpose(1, 2, 0))
            )
            if progress:
                progress((held - done) * n)
        done = held

    try:
        while not plant.finished:
            obs = plant.observe()
            command = law(obs.z_rel, obs.zdot_rel, obs.zdot_engine)
            values[held - done] = obs.values
            try:
                plant.advance(command)  # checks the command first
            except DivergenceError:
                commands[held - done], held = command, held + 1  # the logs keep the command that diverged
                raise
            commands[held - done], held = command, held + 1
            if held - done == block_steps:
                flush()
        flush()
        if logs:
            logs.finish(plant.time_ns, plant.n_steps)
    finally:
        if logs:
            try:
                log_held()  # an error mid-run: the logs keep the steps held so far
            finally:
                logs.close()
    return metrics.rows()


class _BatchLogs:
    """One MCAP log per case of a batch, written in blocks of steps as :func:`shems_sim.runner.simulate` does."""

    def __init__(self, cases: Sequence[Case], laws: Sequence[DampingLaw], paths: Sequence[Path]) -> None:
        self.writers: list[LogWriter] = []
        for case, law, path in zip(cases, laws, paths):
            writer = LogWriter(path)
            self.writers.append(writer)
            info = run_info(
                case.params.to_dict(),
                {"name": law.name, "settings": law.settings()},
                "study",
                plant_start=PLANT_START,
            )
            writer.write_run_info(0, info)
            writer.write(STATUS, 0, encode_json(status("running", 0, {})))

    def finish(self, t_ns: int, steps: int) -> None:
        for writer in self.writers:
            writer.write(STATUS, t_ns, encode_json(status("finished", steps, {"steps": steps})))

    def close(self) -> None:
        for writer in self.writers:
            writer.close()
