"""The runs of the findings report: the default scenario's batch runs (evaluated from their logs, as
``shems-rms`` does), the study's cases and the input-scale sweep's cases (run by the vectorized engine)."""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from shems_analysis.report import Evaluation, evaluate
from shems_controller.laws import V_SCALE_DEFAULT, Z_SCALE_DEFAULT, DampingLaw, LawError, make_law
from shems_plant.params import ParameterError, VehicleParameters
from shems_sim.runner import simulate

from .. import comfort_study
from ..engine import Case, make_case_law, run_cases
from .config import FUZZY, NAMES, Condition, ReportConfig


def rms_figures(evaluation: Evaluation) -> list[float]:
    """a_wb, a_wphi, a_wtheta of an evaluation."""
    return [evaluation.metrics[n].rms for n in NAMES]


def mean_c_semi(evaluation: Evaluation) -> float:
    """The law's mean c_semi over the run and the four mounts, N s/m (from its diagnostics)."""
    if evaluation.diagnostics is None:
        raise RuntimeError(f"{evaluation.path}: no law diagnostics ({'; '.join(evaluation.warnings)})")
    return float(np.mean(evaluation.diagnostics.c_semi_mean))


def default_runs(params: VehicleParameters, logs: Path) -> dict[str, Evaluation]:
    """Passive, fuzzy3, fuzzy9 on ``params``, then the constant law at each fuzzy law's mean c_semi
    (``constant@fuzzy3``, ``constant@fuzzy9``) on the same road; each written to ``logs/<key>.mcap`` and
    evaluated from the log."""
    lo, hi = params.mounts.c_semi_min, params.mounts.c_semi_max
    out: dict[str, Evaluation] = {}
    for law in ("passive", *FUZZY):
        out[law] = _run(params, make_law(law, lo, hi), logs / f"{law}.mcap")
    for law in FUZZY:
        constant = make_law("constant", lo, hi, c_constant=mean_c_semi(out[law]))
        out[f"constant@{law}"] = _run(params, constant, logs / f"constant_at_{law}_mean.mcap")
    return out


def _run(params: VehicleParameters, law: DampingLaw, path: Path) -> Evaluation:
    simulate(params, law, path)
    return evaluate(path)


def study_cases(params: VehicleParameters, config: ReportConfig) -> list[Case]:
    """Passive, fuzzy3 and fuzzy9 for every condition and seed."""
    cases = []
    for condition in config.conditions:
        for seed in config.seeds:
            p = params.replace(
                **{**condition.overrides, "simulation": {"duration": config.study_duration, "seed": seed}}
            )
            for law in ("passive", *FUZZY):
                settings = condition.fuzzy_settings if law in FUZZY else {}
                cases.append(Case(p, law, dict(settings), {"condition": condition.name}))
    return cases


def run_study(params: VehicleParameters, config: ReportConfig) -> list[dict[str, Any]]:
    """The study rows: the cases of :func:`study_cases`, then the constant law at each fuzzy case's mean
    c_semi on the same road (law ``constant@fuzzy3`` / ``constant@fuzzy9``)."""
    cases = study_cases(params, config)
    rows = run_cases(cases)
    constants = [
        Case(case.params, "constant", {"c_constant": row["c_semi_mean_N_s_m"]}, {"condition": row["condition"]})
        for case, row in zip(cases, rows)
        if case.law in FUZZY
    ]
    sources = [case.law for case in cases if case.law in FUZZY]
    for row, law in zip(run_cases(constants), sources):
        rows.append({**row, "law": f"constant@{law}"})
    return rows


def sweep_rows(params: VehicleParameters, config: ReportConfig) -> list[dict[str, Any]]:
    """The input-scale sweep's rows: fuzzy3 and fuzzy9 on the default scenario with both input scales
    (z_scale, v_scale) times each factor of ``config.scale_factors``, per sweep seed; ``condition`` is the
    factor (``f"{factor:g}"``)."""
    return run_cases(sweep_cases(params, config))


def sweep_cases(params: VehicleParameters, config: ReportConfig) -> list[Case]:
    """The input-scale sweep's cases (see :func:`sweep_rows`)."""
    cases = []
    for factor in config.scale_factors:
        settings = {"z_scale": factor * Z_SCALE_DEFAULT, "v_scale": factor * V_SCALE_DEFAULT}
        for seed in config.sweep_seeds:
            p = params.replace(simulation={"duration": config.study_duration, "seed": seed})
            cases += [Case(p, law, dict(settings), {"condition": f"{factor:g}"}) for law in FUZZY]
    return cases


def check_runs(params: VehicleParameters, config: ReportConfig) -> None:
    """Build every parameter set and law the report runs, before any runs, so that parameters which
    ``shems-sim`` accepts but one of the report's runs cannot use (its durations, speeds, engine speeds or
    input scales: a control period that does not divide 1 s, a step too coarse for 110 km/h) are refused up
    front. ParameterError naming the run and the reason."""

    def default_cases() -> list[Case]:
        p = params.replace(simulation={"duration": config.duration})
        return [Case(p, law, {}, {}) for law in ("passive", *FUZZY)]

    def condition_cases(condition: Condition) -> list[Case]:
        params.replace(**condition.overrides)  # the spectral prediction of the condition
        return study_cases(params, replace(config, conditions=(condition,)))

    runs: list[tuple[str, Callable[[], list[Case]]]] = [(f"default runs ({config.duration:g} s)", default_cases)]
    runs += [
        (f"study condition {c.name!r} ({config.study_duration:g} s)", functools.partial(condition_cases, c))
        for c in config.conditions
    ]
    runs.append((f"input-scale sweep ({config.study_duration:g} s)", lambda: sweep_cases(params, config)))
    runs.append(
        (
            f"comfort test study ({config.comfort.duration:g} s)",
            lambda: comfort_study.study_cases(params, config.comfort, spectral=False)[0],
        )
    )
    for what, build in runs:
        try:
            for case in build():
                make_case_law(case)
        except (ParameterError, LawError) as exc:
            raise ParameterError(f"the report's {what} cannot use these parameters: {exc}") from None
