"""``shems-report``: the findings report, every number computed by the command.

Writes ``FINDINGS.md`` (and ``findings.json`` with the same numbers, ``study.csv`` with the study rows,
the default runs' MCAP logs under ``logs/`` and the figures as PNGs) into the output directory:

1. **Table 3, default scenario**: passive, fuzzy3 (Table 1) and fuzzy9 (Table 2) batch runs
   (:func:`shems_sim.runner.simulate`, evaluated from their logs by :func:`shems_analysis.report.evaluate`,
   as ``shems-rms`` does) beside the paper's values, with the decreases in the paper's layout;
2. **spectral prediction** per constant c_semi (:func:`shems_analysis.spectral.predict_ride`, the ISO 8608
   integral) and the check of the "a fuzzy law acts like its mean damping" explanation: constant-law
   runs at each fuzzy law's mean c_semi on the same road;
3. **where in frequency mount damping helps or hurts**: the 1/3-octave band contributions to a_wb at
   c_min and their change at the higher dampings (:func:`shems_analysis.spectral.band_comparison`),
   with the undamped modes (:func:`shems_plant.modes.modes`) placed in their bands;
4. **law diagnostics** of the default runs (:mod:`shems_analysis.diagnostics`);
5. **study**: a one-factor-at-a-time grid around the default scenario (road class, speed, rpm, the
   fuzzy laws' input scales) over several seeds (:func:`shems_study.engine.run_cases`), passive, fuzzy3,
   fuzzy9 and the constant law at each fuzzy run's mean c_semi, with the paired decreases and their
   95 % Student-t intervals of :mod:`shems_study.summary`.

6. **input scales**: Table 2 vs Table 1 with both fuzzy input scales times 1/6 .. 2 (:func:`scale_sweep`).

At the top of the report, two short texts, their wording chosen by the signs of the computed effects:
the summary (:func:`summary`, from the study's seed-averaged numbers; ``summary`` in the JSON, quoted
verbatim by the README) and the main finding (:func:`main_finding`, with the frequency-domain reason;
``main_finding`` in the JSON, printed on stdout).

Run time of the full report: one to two minutes on two cores (10 s default runs; the study: 11 conditions x
6 seeds x 5 laws of 10 s; the sweep: 5 factors x 3 seeds x 2 laws); the report states its own. ``--quick``
(1 s runs, 2 seeds, two study conditions, two sweep factors, three dampings) takes seconds and is what the
tests run.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shems_analysis.report import SIGNALS, Evaluation, decrease_percent, evaluate
from shems_analysis.spectral import RidePrediction, band_comparison, predict_ride, track_responses, weighting_response
from shems_controller.laws import V_SCALE_DEFAULT, Z_SCALE_DEFAULT, make_law
from shems_plant.frequency import frequency_response
from shems_plant.model import assemble
from shems_plant.modes import Mode, modes
from shems_plant.params import ParameterError, VehicleParameters, load
from shems_sim.runner import simulate

from .calibration_report import findings_lines
from .engine import Case, run_cases
from .summary import Estimate, estimate, paired_decrease

#: The paper's Table 3 (reference data, quoted from N. D. Tan, L. V. Quynh, V. T. Hien, "Fuzzy control for a
#: semi-active hydraulic engine mounting system of a passenger car", Table 3):
#: a_wb (m/s^2), a_wphi, a_wtheta (rad/s^2) with SHEMs[11] (Table 1) and improved SHEMs (Table 2), and
#: its printed "Decrease (%)".
PAPER_TABLE1 = (0.4525, 0.6816, 0.6013)
PAPER_TABLE2 = (0.4163, 0.6339, 0.5592)
PAPER_DECREASE = (8.69, 7.52, 7.54)
PAPER_CITATION = (
    'Table 3 of N. D. Tan, L. V. Quynh, V. T. Hien, "Fuzzy control for a semi-active hydraulic engine mounting '
    'system of a passenger car" (a_wb, a_wphi, a_wtheta with SHEMs[11] and improved SHEMs, 1780 rpm, 76.6 km/h)'
)

NAMES = tuple(name for name, *_ in SIGNALS)  # a_wb, a_wphi, a_wtheta
UNITS = tuple(unit for *_, unit in SIGNALS)
#: Study metric columns of :data:`NAMES` (shems_study.engine.METRIC_COLUMNS).
STUDY_COLUMNS = ("a_wb_m_s2", "a_wphi_rad_s2", "a_wtheta_rad_s2")
FUZZY = ("fuzzy3", "fuzzy9")
LAW_LABELS = {"passive": "PHEMs (passive)", "fuzzy3": "SHEMs[11] (Table 1)", "fuzzy9": "Improved SHEMs (Table 2)"}
#: Modes by the coordinate that dominates their kinetic energy.
ENGINE_COORDINATES = ("z_e", "phi_e", "theta_e")
WHEEL_COORDINATES = ("z_fl", "z_fr", "z_rl", "z_rr")
#: A band is listed in the band table when it carries or changes at least this share of a_wb's mean
#: square at c_min (0.5 %: the rest together stays a few %, listed as one line).
BAND_LISTED = 0.5
#: A fuzzy law "acts like its mean damping" when its a_wb is within this many % of the constant law's at its
#: mean c_semi on the same road: 0.5 % is half the Table 2 vs Table 1 difference of the default scenario, so
#: a larger gap would be as large as the effect it is meant to explain.
MEAN_DAMPING_TOLERANCE = 0.5
#: A difference counts as shown (lower / higher) when its 95 % interval excludes zero.
CONFIDENCE = "95 %"


@dataclass(frozen=True)
class Condition:
    """One condition of the study: a name, dotted parameter overrides, fuzzy-law settings."""

    name: str
    overrides: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    fuzzy_settings: Mapping[str, float] = field(default_factory=dict)


def one_at_a_time(quick: bool) -> tuple[Condition, ...]:
    """The study's conditions: the default scenario and one factor varied at a time around it.

    One factor at a time rather than the full product: each line of the table then answers one
    question (does the paper's claim hold on a smoother/rougher road, at another speed, another engine
    order, with other input scales) at a cost that fits one to two minutes on two cores. The values bracket
    the default: road classes B and D (half and twice the class C amplitude), 40, 60, 90 and 110 km/h,
    900 and 3000 rpm (engine line at 30 and 100 Hz instead of 59 Hz), and the
    fuzzy input scales halved and doubled (more / less saturation). Speed gets four values, because it
    moves the wheelbase filter (the rear wheel repeats the front's input (a + b) / v later) across the
    engine-mode and wheel-hop bands, which decides the sign of the damping effect.
    """
    default = Condition("default")
    road_d = Condition("road class D", {"road": {"road_class": "D"}})
    if quick:
        return default, road_d
    half = {"z_scale": 0.5 * Z_SCALE_DEFAULT, "v_scale": 0.5 * V_SCALE_DEFAULT}
    double = {"z_scale": 2.0 * Z_SCALE_DEFAULT, "v_scale": 2.0 * V_SCALE_DEFAULT}
    return (
        default,
        Condition("road class B", {"road": {"road_class": "B"}}),
        road_d,
        *(Condition(f"{v:g} km/h", {"road": {"speed_kmh": v}}) for v in (40.0, 60.0, 90.0, 110.0)),
        Condition("900 rpm", {"excitation": {"rpm": 900.0}}),
        Condition("3000 rpm", {"excitation": {"rpm": 3000.0}}),
        Condition("fuzzy scales x 0.5", fuzzy_settings=half),
        Condition("fuzzy scales x 2", fuzzy_settings=double),
    )


@dataclass(frozen=True)
class ReportConfig:
    """What the report runs.

    Attributes:
        duration: simulated time of the default runs (Table 3, diagnostics), s.
        study_duration: simulated time of each study case, s.
        seeds: road seeds of the study.
        dampings: quarters of the damping range predicted (0 = c_min .. 4 = c_max).
        conditions: the study's conditions.
        scale_factors: factors on both fuzzy input scales (z_scale, v_scale) of the input-scale sweep.
        sweep_seeds: road seeds of the input-scale sweep.
    """

    duration: float
    study_duration: float
    seeds: tuple[int, ...]
    dampings: tuple[int, ...]
    conditions: tuple[Condition, ...]
    scale_factors: tuple[float, ...]
    sweep_seeds: tuple[int, ...]

    @classmethod
    def full(cls) -> ReportConfig:
        # 10 s runs as the paper's scenario, 6 seeds per study case: one to two minutes on two cores for the
        # 330 study cases; pairing by seed makes the decreases' intervals far narrower than the
        # seed-to-seed spread of the figures themselves.
        # the input-scale sweep: 3 seeds (its paired intervals are ~0.2 %, well below the effects it shows),
        # 5 factors x 2 laws = 30 cases more, a few s of CPU
        return cls(
            10.0,
            10.0,
            (1, 2, 3, 4, 5, 6),
            (0, 1, 2, 3, 4),
            one_at_a_time(False),
            (1 / 6, 1 / 3, 1 / 2, 1, 2),
            (1, 2, 3),
        )

    @classmethod
    def quick(cls) -> ReportConfig:
        return cls(1.0, 1.0, (1, 2), (0, 2, 4), one_at_a_time(True), (1 / 6, 1), (1, 2))


# ----------------------------------------------------------------------------------------------------
# computations


def damping_values(params: VehicleParameters, quarters: Sequence[int]) -> list[float]:
    """c_min + q (c_max - c_min) / 4 for each quarter q, N s/m (the sweep of shems-frf)."""
    lo, hi = params.mounts.c_semi_min, params.mounts.c_semi_max
    return [lo + q * (hi - lo) / 4 for q in quarters]


def figures(evaluation: Evaluation) -> list[float]:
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


def _run(params: VehicleParameters, law, path: Path) -> Evaluation:
    simulate(params, law, path)
    return evaluate(path)


def table3(runs: Mapping[str, Evaluation]) -> dict[str, Any]:
    """The paper's Table 3 layout of the default runs, with the paper's values and decreases."""
    t1, t2, passive = (figures(runs[k]) for k in ("fuzzy3", "fuzzy9", "passive"))
    return {
        "fuzzy3": t1,
        "fuzzy9": t2,
        "passive": passive,
        "decrease_t2_vs_t1": [decrease_percent(a, b) for a, b in zip(t1, t2)],
        "decrease_t1_vs_passive": [decrease_percent(p, a) for p, a in zip(passive, t1)],
        "decrease_t2_vs_passive": [decrease_percent(p, b) for p, b in zip(passive, t2)],
        "paper": {
            "table1": list(PAPER_TABLE1),
            "table2": list(PAPER_TABLE2),
            "decrease": list(PAPER_DECREASE),
            # the paper's printed decrease is (Table 1 - Table 2) / Table 2 of its own values
            "decrease_over_table1": [decrease_percent(a, b) for a, b in zip(PAPER_TABLE1, PAPER_TABLE2)],
            "decrease_over_table2": [100 * (a - b) / b for a, b in zip(PAPER_TABLE1, PAPER_TABLE2)],
        },
    }


def spectral(params: VehicleParameters, dampings: Sequence[float]) -> list[RidePrediction]:
    """The spectral prediction (continuous ISO 8608 integral) for each constant c_semi, N s/m."""
    return [predict_ride(params, c) for c in dampings]


def prediction_row(p: RidePrediction, reference: RidePrediction) -> dict[str, Any]:
    """Figures of one prediction, the change of a_wb against ``reference`` and the engine line's share."""
    return {
        "c_semi": float(p.c_semi[0]),
        **p.rms,
        "a_v": p.a_v,
        "a_wb_change_percent": 100 * (p.rms["a_wb"] - reference.rms["a_wb"]) / reference.rms["a_wb"],
        "engine_share_percent": 100 * float(p.engine_mean_square[0] / p.mean_square[0]),
    }


def mode_bands(params: VehicleParameters, bands: Sequence[Mapping[str, Any]]) -> dict[float, list[Mode]]:
    """The undamped modes in each band, keyed by the band centre (Hz)."""
    out: dict[float, list[Mode]] = {}
    for m in modes(assemble(params)):
        for b in bands:
            if b["lo_hz"] <= m.frequency < b["hi_hz"]:
                out.setdefault(b["centre_hz"], []).append(m)
    return out


def band_section(params: VehicleParameters, predictions: Sequence[RidePrediction]) -> dict[str, Any]:
    """Per 1/3-octave band of a_wb: share at c_min, change at each damping; which bands the damping
    hurts (adds to a_wb) and helps; the shares of the bands holding the engine modes and wheel hop."""
    rows = band_comparison(predictions, "a_wb")
    in_band = mode_bands(params, rows)
    change = np.array([r["change_percent"][-1] for r in rows])  # at the highest damping, % of c_min total
    share = np.array([r["share_percent"][0] for r in rows])
    listed = [i for i, r in enumerate(rows) if share[i] >= BAND_LISTED or abs(change[i]) >= BAND_LISTED]

    def holding(coordinates: Sequence[str]) -> list[int]:
        return [
            i for i, r in enumerate(rows) if any(m.dominant in coordinates for m in in_band.get(r["centre_hz"], []))
        ]

    engine_bands, wheel_bands = holding(ENGINE_COORDINATES), holding(WHEEL_COORDINATES)
    engine_modes = [m.frequency for m in modes(assemble(params)) if m.dominant in ENGINE_COORDINATES]
    wheel_modes = [m.frequency for m in modes(assemble(params)) if m.dominant in WHEEL_COORDINATES]
    return {
        "c_semi": [float(p.c_semi[0]) for p in predictions],
        "bands": [
            {**rows[i], "modes": [f"{m.dominant} {m.frequency:.2f} Hz" for m in in_band.get(rows[i]["centre_hz"], [])]}
            for i in listed
        ],
        "rest_share_percent": float(share.sum() - share[listed].sum()),
        "rest_change_percent": float(change.sum() - change[listed].sum()),
        "hurt_change_percent": float(change[change > 0].sum()),
        "help_change_percent": float(change[change < 0].sum()),
        "hurt_bands_hz": [rows[i]["centre_hz"] for i in np.flatnonzero(change >= BAND_LISTED)],
        "help_bands_hz": [rows[i]["centre_hz"] for i in np.flatnonzero(change <= -BAND_LISTED)],
        "largest_hurt_hz": rows[int(np.argmax(change))]["centre_hz"],
        "largest_help_hz": rows[int(np.argmin(change))]["centre_hz"],
        "engine_mode_hz": [min(engine_modes), max(engine_modes)],
        "wheel_hop_hz": [min(wheel_modes), max(wheel_modes)],
        "engine_bands_hz": [rows[i]["centre_hz"] for i in engine_bands],
        "engine_bands_share_percent": float(share[engine_bands].sum()),
        "engine_bands_change_percent": float(change[engine_bands].sum()),
        "wheel_bands_hz": [rows[i]["centre_hz"] for i in wheel_bands],
        "wheel_bands_share_percent": float(share[wheel_bands].sum()),
        "wheel_bands_change_percent": float(change[wheel_bands].sum()),
        # the band just below the engine modes (the road's content on their flank)
        "below_engine_band_hz": rows[min(engine_bands) - 1]["centre_hz"]
        if engine_bands and min(engine_bands) > 0
        else None,
        "below_engine_band_share_percent": float(share[min(engine_bands) - 1])
        if engine_bands and min(engine_bands) > 0
        else 0.0,
        "below_engine_band_change_percent": float(change[min(engine_bands) - 1])
        if engine_bands and min(engine_bands) > 0
        else 0.0,
    }


def absorber(params: VehicleParameters, c_lo: float, c_hi: float) -> dict[str, Any]:
    """The engine on its mounts as a vibration absorber of the body.

    ``f_engine``: uncoupled engine bounce frequency sqrt(4 k_en / m_e) / 2 pi (Hz), near which an undamped
    absorber holds its host still (a notch of the host's response). ``f_notch``: the local minimum of the
    body's response at c_lo nearest f_engine within 0.5 .. 1.5 f_engine (None when there is none, and the
    figures are then taken at f_engine). The body's (z_b'') and engine's (z_e'') vertical accelerations per
    m of one track's profile (FL with RL delayed), m/s^2 per m, there at c_lo and c_hi, and the Wk gain there
    against its peak.
    """
    f_engine = math.sqrt(4 * params.mounts.k_en / params.engine.m_e) / (2 * math.pi)
    f = np.geomspace(0.5 * f_engine, 1.5 * f_engine, 401)
    body, engine = [], []
    for c in (c_lo, c_hi):
        h = track_responses(params, frequency_response(params, c, f))[:, :, 0]  # left track
        body.append(np.abs(h[:, 0]))
        engine.append(np.abs(h[:, 3]))
    b = body[0]
    minima = np.flatnonzero((b[1:-1] < b[:-2]) & (b[1:-1] < b[2:])) + 1
    i = (
        int(minima[np.argmin(np.abs(np.log(f[minima] / f_engine)))])
        if minima.size
        else int(np.argmin(np.abs(f - f_engine)))
    )
    wk = np.abs(weighting_response("Wk", np.geomspace(0.5, 80.0, 2000)))
    return {
        "f_engine_hz": f_engine,
        "f_notch_hz": float(f[i]) if minima.size else None,
        "f_hz": float(f[i]),
        "body_lo": float(body[0][i]),
        "body_hi": float(body[1][i]),
        "engine_lo": float(engine[0][i]),
        "engine_hi": float(engine[1][i]),
        "c_lo": c_lo,
        "c_hi": c_hi,
        "wk_relative": float(np.abs(weighting_response("Wk", np.array([f[i]])))[0] / wk.max()),
    }


def wheelbase_nulls(params: VehicleParameters, f_max: float = 20.0) -> list[float]:
    """Frequencies (Hz, up to f_max) where the rear wheel's input is in antiphase with the front's:
    (k + 1/2) v / (a + b), where a track's bounce input (front + delayed rear) is weakest."""
    tau = (params.geometry.a + params.geometry.b) / params.road.speed
    return [(k + 0.5) / tau for k in range(int(f_max * tau + 0.5)) if (k + 0.5) / tau <= f_max]


def road_repeat(params: VehicleParameters) -> dict[str, float]:
    """How soon the eq. (12) road repeats itself: with N uniform intervals of width dn, every harmonic's
    spatial frequency is ``n_min + (k + 1/2) dn``, so after ``L = 1 / dn`` all phases advance by the same
    angle ``theta = 2 pi (n_min / dn + 1/2)`` (mod 2 pi) and ``h(x + L) = cos(theta) h(x) - sin(theta) h~(x)``
    with h~ the profile of the same harmonics a quarter turn on: the correlation of the road with itself
    L later is cos(theta). Returns L (m), its time at the speed (s) and cos(theta)."""
    road = params.road
    dn = (road.n_max - road.n_min) / road.n_harmonics
    turns = road.n_min / dn + 0.5
    return {
        "length_m": 1.0 / dn,
        "time_s": 1.0 / dn / road.speed,
        "correlation": math.cos(2.0 * math.pi * (turns - math.floor(turns))),
    }


def mean_damping_check(params: VehicleParameters, runs: Mapping[str, Evaluation]) -> list[dict[str, Any]]:
    """Per fuzzy law: its mean c_semi, its figures, those of the constant law at that mean on the same
    road, the difference in %, and the spectral expectation at that constant damping."""
    out = []
    for law in FUZZY:
        c = mean_c_semi(runs[law])
        fuzzy, constant = figures(runs[law]), figures(runs[f"constant@{law}"])
        expected = predict_ride(params, c).rms
        out.append(
            {
                "law": law,
                "c_semi_mean": c,
                "fuzzy": fuzzy,
                "constant": constant,
                "difference_percent": [100 * (f - k) / k for f, k in zip(fuzzy, constant)],
                "spectral": [expected[n] for n in NAMES],
            }
        )
    return out


def diagnostics_section(runs: Mapping[str, Evaluation]) -> list[dict[str, Any]]:
    """The law diagnostics of the default runs (passive and the fuzzy laws)."""
    out = []
    for law in ("passive", *FUZZY):
        d = runs[law].diagnostics
        if d is None:
            raise RuntimeError(f"{runs[law].path}: no law diagnostics")
        entry = {
            "law": law,
            **d.summary(),
            "fraction_at_c_min_per_mount": d.at_min.tolist(),
            "fraction_at_c_max_per_mount": d.at_max.tolist(),
            "c_semi_mean_per_mount": d.c_semi_mean.tolist(),
        }
        if d.rules is not None:
            entry["rules_total"] = len(d.rules.rulebase.input_labels) ** 2
            entry["top_rules"] = [{"rule": name, "share": share} for name, share in d.rules.acting()[:5]]
        out.append(entry)
    return out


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


def scale_sweep(params: VehicleParameters, config: ReportConfig) -> list[dict[str, Any]]:
    """Table 2 vs Table 1 on the default scenario with both fuzzy input scales times each factor of
    ``config.scale_factors``: per factor the paired a_wb decrease (mean and 95 % interval over the sweep's
    seeds), the laws' mean c_semi and the decrease the spectral prediction expects from those mean
    dampings alone (where the two differ, the rules' timing matters)."""
    cases = []
    for factor in config.scale_factors:
        settings = {"z_scale": factor * Z_SCALE_DEFAULT, "v_scale": factor * V_SCALE_DEFAULT}
        for seed in config.sweep_seeds:
            p = params.replace(simulation={"duration": config.study_duration, "seed": seed})
            cases += [Case(p, law, dict(settings), {"condition": f"{factor:g}"}) for law in FUZZY]
    rows = run_cases(cases)
    out = []
    for factor in config.scale_factors:
        members = [r for r in rows if r["condition"] == f"{factor:g}"]
        means = {law: estimate([r["c_semi_mean_N_s_m"] for r in members if r["law"] == law]).mean for law in FUZZY}
        expected = [predict_ride(params, means[law]).rms["a_wb"] for law in FUZZY]
        d21 = paired_decrease(members, "fuzzy3", "fuzzy9", STUDY_COLUMNS[0])
        out.append(
            {
                "factor": factor,
                "z_scale": factor * Z_SCALE_DEFAULT,
                "v_scale": factor * V_SCALE_DEFAULT,
                "c_semi_mean": means,
                "t2_vs_t1": _estimate_dict(d21),
                "t2_vs_t1_verdict": verdict(d21),
                "t2_vs_t1_spectral": decrease_percent(*expected),
            }
        )
    return out


def _factor(f: float) -> str:
    """A sweep factor as written in the report: 1/6, 1/3, 1/2, 1, 2."""
    return f"1/{round(1 / f)}" if f < 1 and abs(1 / f - round(1 / f)) < 1e-9 else f"{f:g}"


def _sweep_text(sweep: Sequence[Mapping[str, Any]]) -> list[str]:
    """The sweep's table and its reading, counted from it."""
    lines = _table(
        [
            "scales x",
            "z_scale (mm) / v_scale (m/s)",
            "mean c_semi fuzzy3 / fuzzy9 (N s/m)",
            "Table 2 vs Table 1 (%)",
            "Table 2 is",
            "spectral T2 vs T1 (%)",
        ],
        [
            [
                _factor(e["factor"]),
                f"{1e3 * e['z_scale']:.2g} / {e['v_scale']:.2g}",
                f"{e['c_semi_mean']['fuzzy3']:.0f} / {e['c_semi_mean']['fuzzy9']:.0f}",
                _ci(e["t2_vs_t1"]),
                e["t2_vs_t1_verdict"],
                _f(e["t2_vs_t1_spectral"], 2),
            ]
            for e in sweep
        ],
    )
    # apart: the gap to the mean dampings' prediction exceeds the tolerance and the seeds' 95 % interval
    apart = [
        e
        for e in sweep
        if abs(e["t2_vs_t1"]["mean"] - e["t2_vs_t1_spectral"])
        > max(MEAN_DAMPING_TOLERANCE, e["t2_vs_t1"]["half_width"] if math.isfinite(e["t2_vs_t1"]["half_width"]) else 0)
    ]
    best = max(sweep, key=lambda e: e["t2_vs_t1"]["mean"])
    reading = (
        f"Table 2's decrease against Table 1 is largest at scales x {_factor(best['factor'])} "
        f"({_ci(best['t2_vs_t1'])} %). "
    )
    if apart:
        reading += (
            f"At x {', '.join(_factor(e['factor']) for e in apart)} of the default scales it departs from "
            f"what the two mean dampings predict by more than {MEAN_DAMPING_TOLERANCE:g} % and the seeds' 95 % "
            "interval: there the rules' timing, "
            "not the mean damping, decides, so the finding that the fuzzy laws act like a constant at their mean "
            "damping holds for our input scales, not for every choice of them."
        )
    else:
        reading += (
            f"At every factor it stays within {MEAN_DAMPING_TOLERANCE:g} % of what the two mean dampings predict: "
            "the finding that the fuzzy laws act like a constant at their mean damping does not hinge on the scales."
        )
    return lines + ["", reading]


def _estimate_dict(e: Estimate) -> dict[str, float]:
    return {"mean": e.mean, "half_width": e.half_width, "n": e.n}


def verdict(e: Estimate) -> str:
    """'lower' when the decrease's interval lies above zero, 'higher' below, 'open' when it spans zero
    (or one seed gives no interval)."""
    if e.n < 2 or not math.isfinite(e.half_width):
        return "open"
    if e.mean - e.half_width > 0:
        return "lower"
    if e.mean + e.half_width < 0:
        return "higher"
    return "open"


def study_summary(
    params: VehicleParameters, rows: Sequence[Mapping[str, Any]], conditions: Sequence[Condition]
) -> list[dict[str, Any]]:
    """Per condition: mean c_semi of the fuzzy laws, the paired decreases (mean and 95 % interval over
    seeds) of Table 2 vs Table 1, each fuzzy law vs passive and vs the constant at its mean c_semi, and
    the Table 2 vs Table 1 decrease that the spectral prediction expects from the mean dampings alone."""
    out = []
    for condition in conditions:
        members = [r for r in rows if r["condition"] == condition.name]
        means = {law: estimate([r["c_semi_mean_N_s_m"] for r in members if r["law"] == law]) for law in FUZZY}
        p = params.replace(**condition.overrides)
        expected = {law: predict_ride(p, means[law].mean).rms for law in FUZZY}
        entry: dict[str, Any] = {
            "condition": condition.name,
            "seeds": len({r["seed"] for r in members}),
            "c_semi_mean": {law: _estimate_dict(means[law]) for law in FUZZY},
        }
        for key, reference, law in (
            ("t2_vs_t1", "fuzzy3", "fuzzy9"),
            ("t1_vs_passive", "passive", "fuzzy3"),
            ("t2_vs_passive", "passive", "fuzzy9"),
            ("t1_vs_constant", "constant@fuzzy3", "fuzzy3"),
            ("t2_vs_constant", "constant@fuzzy9", "fuzzy9"),
        ):
            estimates = [paired_decrease(members, reference, law, column) for column in STUDY_COLUMNS]
            entry[key] = [_estimate_dict(e) for e in estimates]
            entry[f"{key}_verdict"] = [verdict(e) for e in estimates]
        entry["t2_vs_t1_spectral"] = [decrease_percent(expected["fuzzy3"][n], expected["fuzzy9"][n]) for n in NAMES]
        lo, hi = (predict_ride(p, c).rms["a_wb"] for c in (p.mounts.c_semi_min, p.mounts.c_semi_max))
        entry["damping_effect_spectral"] = 100 * (hi - lo) / lo  # a_wb change from c_min to c_max, %
        entry["t1_vs_passive_spectral"] = decrease_percent(lo, expected["fuzzy3"]["a_wb"])
        entry["wheelbase_nulls_hz"] = wheelbase_nulls(p)
        out.append(entry)
    return out


# ----------------------------------------------------------------------------------------------------
# the main finding


def _verb(decrease: float, plural: bool = False) -> str:
    """'lowers' for a positive decrease, 'raises' otherwise (without the s for a plural subject)."""
    word = "lowers" if decrease > 0 else "raises"
    return word[:-1] if plural else word


def main_finding(numbers: Mapping[str, Any]) -> str:
    """Two sentences from the computed numbers; the signs of the effects choose the words.

    Sentence 1: Table 2 vs Table 1 on the default scenario against the paper's decrease, both fuzzy laws
    against passive there, and in how many study conditions Table 2 beats passive. Sentence 2: the
    frequency-domain reason: the fuzzy laws act like their mean damping, the constant-damping trend of the
    expected a_wb and the bands that carry it, the conditions where the trend turns, how often the spectral
    trend gives the sign of the effect against passive, and whether the mean dampings explain the winner.
    """
    s, t3, bands, check = numbers["scenario"], numbers["table3"], numbers["bands"], numbers["mean_damping"]
    study = numbers["study"]
    d21, d1p, d2p = t3["decrease_t2_vs_t1"][0], t3["decrease_t1_vs_passive"][0], t3["decrease_t2_vs_passive"][0]
    if (d1p > 0) == (d2p > 0):
        versus = (
            f"both fuzzy laws {_verb(d1p, True)} it against passive mounts (by {abs(d1p):.1f} % and {abs(d2p):.1f} %)"
        )
    else:
        versus = (
            f"against passive mounts Table 1 {_verb(d1p)} it by {abs(d1p):.1f} % and Table 2 "
            f"{_verb(d2p)} it by {abs(d2p):.1f} %"
        )
    beats = [e for e in study if verdict(_estimate(e["t2_vs_passive"][0])) == "lower"]
    if beats:
        best = max(beats, key=lambda e: e["t2_vs_passive"][0]["mean"])
        over = (
            f"over the study Table 2 beats passive in {len(beats)} of {len(study)} conditions "
            f"({', '.join(e['condition'] for e in beats)}), by up to {best['t2_vs_passive'][0]['mean']:.1f} %"
        )
    else:
        over = f"over the study Table 2 beats passive in none of the {len(study)} conditions"
    first = (
        f"On the default scenario (our assumed vehicle data; class {s['road_class']} road, {s['speed_kmh']:g} km/h, "
        f"{s['rpm']:g} rpm) the improved law of Table 2 {_verb(d21)} a_wb by {abs(d21):.1f} % against Table 1, "
        f"where the paper reports {PAPER_DECREASE[0]:.2f} % lower, and {versus}; {over}."
    )
    lo, hi = numbers["spectral"][0], numbers["spectral"][-1]
    rises = hi["a_wb"] > lo["a_wb"]
    near = bands["engine_bands_change_percent"] + bands["below_engine_band_change_percent"]
    c3, c9 = (next(c for c in check if c["law"] == law) for law in FUZZY)
    better, other = (c9, c3) if d21 > 0 else (c3, c9)
    # the trend of a_wb with damping favours the law with the lower mean c_semi when a_wb rises with it
    explained = (better["c_semi_mean"] < other["c_semi_mean"]) == rises
    d_const = decrease_percent(c3["constant"][0], c9["constant"][0])
    how = "less" if better["c_semi_mean"] < other["c_semi_mean"] else "more"
    if explained:
        tail = (
            f"so at the default {better['law']} comes out ahead because it damps {how} on average (constant "
            f"dampings at the two means differ by {d_const:.2f} %, the fuzzy laws by {d21:.2f} %)"
        )
    else:
        tail = (
            f"which would favour {other['law']} at the default, yet {better['law']} comes out ahead: the laws' "
            f"timing, not their mean damping, decides there (constant dampings at the two means differ by "
            f"{d_const:.2f} %)"
        )
    turned = [e for e in study if (e["damping_effect_spectral"] > 0) != rises]
    turn = (
        f", while at {', '.join(e['condition'] for e in turned)} the wheelbase filter shifts the road input between "
        f"these bands and the trend turns ({min(e['damping_effect_spectral'] for e in turned):+.1f} to "
        f"{max(e['damping_effect_spectral'] for e in turned):+.1f} %)"
        if turned
        else ""
    )
    agree = sum((e["damping_effect_spectral"] > 0) == (e["t1_vs_passive"][0]["mean"] < 0) for e in study)
    second = (
        f"The frequency domain says why: a fuzzy law acts almost like a constant damping at its mean c_semi "
        f"({c3['c_semi_mean']:.0f} N s/m for Table 1, {c9['c_semi_mean']:.0f} for Table 2), and with a constant "
        f"damping the expected a_wb {'rises' if rises else 'falls'} from {lo['a_wb']:.3f} (c_semi = {lo['c_semi']:g}) "
        f"to {hi['a_wb']:.3f} m/s^2 ({hi['c_semi']:g} N s/m) at the default speed, because the engine on its mounts "
        f"is a vibration absorber for the body and the {' and '.join(f'{nominal(c):g}' for c in _band_pair(bands))} Hz "
        f"bands around its modes carry "
        f"{bands['engine_bands_share_percent'] + bands['below_engine_band_share_percent']:.0f} % "
        f"of a_wb's mean square, where damping {'spoils the absorber' if near > 0 else 'helps'}{turn}; this trend "
        f"gives the sign of the fuzzy laws' effect against passive in {agree} of {len(study)} conditions, {tail}."
    )
    return first + " " + second


def _by(e: Mapping[str, float], decimals: int = 2) -> str:
    """``|mean| ± half-width`` of a decrease estimate, for a sentence whose verb carries the sign."""
    return _ci({**e, "mean": abs(e["mean"])}, decimals)


def summary(numbers: Mapping[str, Any]) -> str:
    """Two sentences for the README, from the study's seed-averaged numbers; the signs choose the words.

    Sentence 1: Table 2 vs Table 1 and each fuzzy law vs passive on the default condition (mean ± 95 %
    interval over the seeds) beside the paper's decrease, and the conditions where Table 2 beats passive
    (whether they are those where a constant damping is expected to help). Sentence 2: the fuzzy laws act
    almost like a constant at their mean c_semi; where Table 2 vs Table 1 is shown (interval excluding
    zero), how often its sign is the one the spectral prediction expects from the two mean dampings, and
    the exceptions, where the rules' timing decides.
    """
    s, study = numbers["scenario"], numbers["study"]
    paper = numbers["table3"]["paper"]["decrease_over_table1"][0]
    default = next(e for e in study if e["condition"] == "default")
    d21, t1p, t2p = (default[k][0] for k in ("t2_vs_t1", "t1_vs_passive", "t2_vs_passive"))
    if (t1p["mean"] > 0) == (t2p["mean"] > 0):
        versus = f"both fuzzy laws {_verb(t1p['mean'], True)} it against passive mounts (Table 1 by {_by(t1p)} %, "
        versus += f"Table 2 by {_by(t2p)} %)"
    else:
        versus = f"against passive mounts Table 1 {_verb(t1p['mean'])} it by {_by(t1p)} % and Table 2 "
        versus += f"{_verb(t2p['mean'])} it by {_by(t2p)} %"
    beats = [e for e in study if verdict(_estimate(e["t2_vs_passive"][0])) == "lower"]
    helps = [e["condition"] for e in study if e["damping_effect_spectral"] < 0]
    if beats:
        gains = [e["t2_vs_passive"][0]["mean"] for e in beats]
        where = [e["condition"] for e in beats]
        over = f"Table 2 beats passive in {len(beats)} of {len(study)} study conditions ({', '.join(where)}; by " + (
            f"{gains[0]:.1f} %)" if len(gains) == 1 else f"{min(gains):.1f} to {max(gains):.1f} %)"
        )
        over += (
            ", exactly those where the spectral prediction expects a constant mount damping to help"
            if where == helps
            else f", while the spectral prediction expects a constant mount damping to help in {len(helps)}"
            + (f" ({', '.join(helps)})" if helps else "")
        )
    else:
        over = f"Table 2 beats passive in none of the {len(study)} study conditions"
    first = (
        f"Over {default['seeds']} road seeds of the default scenario (our assumed vehicle data; class "
        f"{s['road_class']} road, {s['speed_kmh']:g} km/h, {s['rpm']:g} rpm) Table 2 "
        + (
            f"{_verb(d21['mean'])} a_wb by {_by(d21)} % against Table 1"
            if verdict(_estimate(d21)) != "open"
            else f"changes a_wb by {_ci(d21)} % against Table 1 (no difference shown)"
        )
        + f", where the paper reports {paper:.2f} % lower ({PAPER_DECREASE[0]:.2f} % as printed), and {versus}; "
        f"{over}."
    )
    shown = [e for e in study if e["t2_vs_t1_verdict"][0] != "open"]
    # an exception: Table 2 shown lower (higher) than Table 1 while the mean dampings predict it higher (lower)
    exceptions = [e for e in shown if (e["t2_vs_t1_verdict"][0] == "lower") != (e["t2_vs_t1_spectral"][0] > 0)]
    c3, c9 = (default["c_semi_mean"][law]["mean"] for law in FUZZY)
    close = sum(
        max(abs(e[k][0]["mean"]) for k in ("t1_vs_constant", "t2_vs_constant")) <= MEAN_DAMPING_TOLERANCE for e in study
    )
    second = (
        f"Both fuzzy laws act almost like a constant damping at their mean c_semi (within "
        f"{MEAN_DAMPING_TOLERANCE:g} % of it in {close} of {len(study)} conditions; Table 2 damps "
        f"{'less' if c9 < c3 else 'more'}, {c9:.0f} against {c3:.0f} N s/m at the default), and where Table 2 vs "
        f"Table 1 is shown ({len(shown)} of {len(study)} conditions) its sign is the one the spectral prediction "
        f"expects from the two mean dampings in {len(shown) - len(exceptions)}"
    )
    if exceptions:
        second += (
            f", the exception{'s' if len(exceptions) > 1 else ''} being "
            + "; ".join(
                f"{e['condition']}, where Table 2 {'beats' if e['t2_vs_t1'][0]['mean'] > 0 else 'loses to'} Table 1 "
                f"by {_by(e['t2_vs_t1'][0])} % while the mean dampings predict {e['t2_vs_t1_spectral'][0]:+.2f} %"
                for e in exceptions
            )
            + ": there the rules' timing wins."
        )
    else:
        second += ": the mean damping, not the rules' timing, decides which table wins."
    return first + " " + second


def _band_pair(bands: Mapping[str, Any]) -> list[float]:
    """The band below the engine modes (if any) and the bands that hold them, Hz."""
    below = [bands["below_engine_band_hz"]] if bands["below_engine_band_hz"] is not None else []
    return below + list(bands["engine_bands_hz"])


# ----------------------------------------------------------------------------------------------------
# figures


def write_figures(
    out: Path,
    params: VehicleParameters,
    numbers: Mapping[str, Any],
    predictions: Sequence[RidePrediction],
    runs: Mapping[str, Evaluation],
) -> list[Path]:
    """All figures of the report into ``out``: the report's own (decrease_vs_paper, damping_sweep,
    band_change, study_decrease), shems-frf's (frf_road, frf_engine, cumulative_rms) and shems-rms's
    (time histories, bars, weighted PSDs, diagnostics per law)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shems_analysis.frf_plots import write_plots as frf_plots
    from shems_analysis.plots import write_plots as rms_plots

    paths = [
        _decrease_figure(plt, numbers["table3"], out / "decrease_vs_paper.png"),
        _sweep_figure(plt, params, numbers, out / "damping_sweep.png"),
        _band_figure(plt, numbers["bands"], out / "band_change.png"),
        _study_figure(
            plt, numbers["study"], numbers["table3"]["paper"]["decrease_over_table1"][0], out / "study_decrease.png"
        ),
    ]
    paths += frf_plots(params, [float(p.c_semi[0]) for p in predictions], predictions, out)
    paths += rms_plots([runs[k] for k in ("passive", *FUZZY)], out)
    return paths


def _decrease_figure(plt, t3: Mapping[str, Any], path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7.5, 4))
    x = np.arange(len(NAMES))
    series = (
        ("this model: Table 2 vs Table 1", t3["decrease_t2_vs_t1"]),
        ("this model: Table 1 vs passive", t3["decrease_t1_vs_passive"]),
        ("this model: Table 2 vs passive", t3["decrease_t2_vs_passive"]),
        ("paper: Table 2 vs Table 1 (printed)", t3["paper"]["decrease"]),
    )
    width = 0.8 / len(series)
    for k, (label, values) in enumerate(series):
        bars = ax.bar(x + (k - 1.5) * width, values, width, label=label)
        ax.bar_label(bars, fmt="%.2f", fontsize=7)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xticks(x, NAMES)
    ax.set_ylabel("decrease (%)  (positive = lower = better)")
    ax.set_title("default scenario: decreases against the paper's Table 3", fontsize=10)
    ax.legend(fontsize=7)
    return _save(plt, fig, path)


def _sweep_figure(plt, params: VehicleParameters, numbers: Mapping[str, Any], path: Path) -> Path:
    lo, hi = params.mounts.c_semi_min, params.mounts.c_semi_max
    grid = np.linspace(lo, hi, 21)
    curves = np.array([[p.rms[n] for n in NAMES] for p in (predict_ride(params, c) for c in grid)])
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for k, (ax, name, unit) in enumerate(zip(axes, NAMES, UNITS)):
        ax.plot(grid, curves[:, k], color="0.3", label="spectral expectation, constant c_semi")
        for check, colour in zip(numbers["mean_damping"], ("C1", "C2")):
            ax.plot(
                check["c_semi_mean"],
                check["fuzzy"][k],
                "o",
                color=colour,
                label=f"{check['law']} run, at its mean c_semi",
            )
            ax.plot(
                check["c_semi_mean"],
                check["constant"][k],
                "x",
                color=colour,
                ms=8,
                label=f"constant run at {check['law']}'s mean",
            )
        passive = numbers["table3"]["passive"][k]
        ax.plot(lo, passive, "s", color="C0", label="passive run (c_semi = c_min)")
        ax.set_xlabel("c_semi (N s/m)")
        ax.set_ylabel(f"{name} ({unit})")
        ax.grid(True, lw=0.3)
    axes[0].legend(fontsize=7)
    s = numbers["scenario"]
    fig.suptitle(
        f"weighted r.m.s. against mount damping (runs: seed {s['seed']}, {s['duration_s']:g} s; "
        "the line is the expectation over roads)",
        fontsize=10,
    )
    return _save(plt, fig, path)


def _band_figure(plt, bands: Mapping[str, Any], path: Path) -> Path:
    rows = bands["bands"]
    centres = [r["centre_hz"] for r in rows]
    labels = [f"{nominal(c):g}" for c in centres]
    x = np.arange(len(rows))
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    top.bar(x, [r["share_percent"][0] for r in rows], color="0.6")
    top.set_ylabel(f"share of a_wb^2 at c_semi = {bands['c_semi'][0]:g} (%)")
    for i, r in enumerate(rows):
        if r["modes"]:
            top.annotate(
                "\n".join(m.split()[0] for m in r["modes"]),
                (i, r["share_percent"][0]),
                fontsize=6,
                ha="center",
                va="bottom",
            )
    width = 0.8 / (len(bands["c_semi"]) - 1)
    for k, c in enumerate(bands["c_semi"][1:], 1):
        bottom.bar(
            x + (k - 0.5 - (len(bands["c_semi"]) - 1) / 2) * width,
            [r["change_percent"][k] for r in rows],
            width,
            label=f"c_semi = {c:g} N s/m",
        )
    bottom.axhline(0, color="k", lw=0.6)
    bottom.set_ylabel("change of a_wb^2 against c_min\n(% of its total; > 0: damping hurts)")
    bottom.set_xticks(x, labels, rotation=60, fontsize=7)
    bottom.set_xlabel("1/3-octave band centre (Hz); modes in the band above the bars")
    bottom.legend(fontsize=7)
    fig.suptitle("where mount damping adds to or removes from a_wb (spectral prediction)", fontsize=10)
    return _save(plt, fig, path)


def _study_figure(plt, study: Sequence[Mapping[str, Any]], paper: float, path: Path) -> Path:
    """Decreases of a_wb per condition with their intervals; ``paper``: the paper's decrease on the same basis."""
    fig, ax = plt.subplots(figsize=(13, max(3.5, 1.5 + 0.6 * len(study))))
    y = np.arange(len(study))
    series = (
        ("t2_vs_t1", "Table 2 vs Table 1"),
        ("t1_vs_passive", "Table 1 vs passive"),
        ("t2_vs_passive", "Table 2 vs passive"),
        ("t2_vs_constant", "Table 2 vs constant at its mean"),
    )
    for k, (key, label) in enumerate(series):
        means = [s[key][0]["mean"] for s in study]
        half = [s[key][0]["half_width"] if math.isfinite(s[key][0]["half_width"]) else 0.0 for s in study]
        ax.errorbar(means, y + (k - 1.5) * 0.18, xerr=half, fmt="o", ms=4, capsize=2, label=label)
    ax.plot(
        [s["t2_vs_t1_spectral"][0] for s in study],
        y - 1.5 * 0.18,
        "k+",
        ms=8,
        label="Table 2 vs Table 1 expected from the mean dampings (spectral)",
    )
    ax.axvline(0, color="k", lw=0.6)
    ax.axvline(
        paper,
        color="C3",
        lw=0.8,
        ls="--",
        label=f"paper: Table 2 vs Table 1, {paper:.2f} % ({PAPER_DECREASE[0]:.2f} % as printed, see Table 3)",
    )
    ax.set_yticks(y, [s["condition"] for s in study])
    ax.invert_yaxis()
    ax.set_xlabel(f"decrease of a_wb (%), mean and {CONFIDENCE} interval over seeds (positive = better)")
    ax.grid(True, axis="x", lw=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _save(plt, fig, path)


def _save(plt, fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")  # keeps a legend placed below the axes
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------------------------------
# the report text


def _f(value: float, decimals: int) -> str:
    return f"{value:.{decimals}f}"


def _ci(e: Mapping[str, float], decimals: int = 2) -> str:
    if e["n"] < 2 or not math.isfinite(e["half_width"]):
        return _f(e["mean"], decimals)
    return f"{e['mean']:.{decimals}f} ± {e['half_width']:.{decimals}f}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def _why(numbers: Mapping[str, Any]) -> list[str]:
    """The frequency-domain explanation, with the absorber's numbers."""
    a = numbers["absorber"]
    where = (
        f"here a notch at {a['f_notch_hz']:.2f} Hz"
        if a["f_notch_hz"] is not None
        else f"here no notch, figures at {a['f_hz']:.2f} Hz"
    )
    change = 100 * (a["body_hi"] / a["body_lo"] - 1)
    return [
        f"Why: the engine ({numbers['engine_mass_kg']:g} kg on four mounts of {numbers['k_en_n_m'] / 1e3:g} kN/m) is a "
        f"vibration absorber for the body. Uncoupled it bounces at {a['f_engine_hz']:.2f} Hz; near there an undamped "
        f"absorber holds its host still ({where}: the body's z_b'' is {a['body_lo']:.0f} m/s^2 per m of one track's "
        f"profile at c_semi = {a['c_lo']:g}, the engine's {a['engine_lo']:.0f}). Mount damping couples the engine to "
        f"the body and {'fills' if change > 0 else 'deepens'} the notch: at c_semi = {a['c_hi']:g} N s/m the body "
        f"sees {a['body_hi']:.0f} ({change:+.0f} %) and the engine {a['engine_hi']:.0f}. Wk passes "
        f"{a['wk_relative']:.2f} of its peak gain there. Above the engine modes, around wheel hop, the same damping "
        "takes energy out of the coupled resonances, which is where it helps. Which of the two wins depends on "
        "how much road input reaches each band, and that depends on the speed: on each track the rear wheel "
        "repeats the front's input after (a + b) / v, so the bounce input is weakest where the two are in "
        "antiphase (the wheelbase nulls listed with the study)."
    ]


def _study_text(numbers: Mapping[str, Any], paper_basis: float) -> list[str]:
    """The study's reading, counted from its table."""
    study = numbers["study"]
    verdicts = [e["t2_vs_t1_verdict"][0] for e in study]
    worse_than_passive = [e["condition"] for e in study if verdict(_estimate(e["t2_vs_passive"][0])) == "higher"]
    better_than_passive = [e["condition"] for e in study if verdict(_estimate(e["t2_vs_passive"][0])) == "lower"]
    best = max(study, key=lambda e: e["t2_vs_t1"][0]["mean"])
    reach = [
        e["condition"] for e in study if abs(e["t2_vs_t1"][0]["mean"] - paper_basis) <= e["t2_vs_t1"][0]["half_width"]
    ]
    beyond = max(study, key=lambda e: abs(e["t2_vs_constant"][0]["mean"]))
    timing = [
        e["condition"]
        for e in study
        if max(abs(e[k][0]["mean"]) for k in ("t1_vs_constant", "t2_vs_constant")) > MEAN_DAMPING_TOLERANCE
    ]
    # the spectral constant-damping effect predicts the sign of the fuzzy laws' effect against passive
    agree = sum((e["damping_effect_spectral"] > 0) == (e["t1_vs_passive"][0]["mean"] < 0) for e in study)
    pitch_roll = max(abs(e["t2_vs_t1"][k]["mean"]) for e in study for k in (1, 2))
    nulls = "; ".join(
        f"{e['condition']}: {', '.join(f'{f:.1f}' for f in e['wheelbase_nulls_hz'])} Hz"
        for e in study
        if e["condition"] in ("default",) or "km/h" in e["condition"]
    )
    return [
        f"- On a_wb Table 2 is lower than Table 1 in {verdicts.count('lower')} of {len(verdicts)} conditions, "
        f"higher in "
        f"{verdicts.count('higher')}, open in {verdicts.count('open')}. The largest decrease is "
        f"{best['t2_vs_t1'][0]['mean']:.2f} % ({best['condition']}); the paper's {paper_basis:.2f} % (Table 1 basis; "
        f"{PAPER_DECREASE[0]:.2f} % as printed) lies within the interval of {len(reach)} condition(s)"
        f"{': ' + ', '.join(reach) if reach else ''}. On pitch and roll the two tables differ by at most "
        f"{pitch_roll:.2f} % (mean over seeds).",
        f"- Against passive mounts Table 2 is worse in {len(worse_than_passive)} condition(s)"
        f"{' (' + ', '.join(worse_than_passive) + ')' if worse_than_passive else ''} and better in "
        f"{len(better_than_passive)}{' (' + ', '.join(better_than_passive) + ')' if better_than_passive else ''}. "
        f"The sign of the spectral constant-damping effect matches the sign of Table 1's effect against passive in "
        f"{agree} of {len(study)} conditions"
        + (
            ": whether semi-active damping helps at all is decided by the linear model's band balance, before any "
            "rule table."
            if agree == len(study)
            else "; where it does not, the rules' timing outweighs the mean damping."
        )
        + f" Wheelbase nulls of the bounce input: {nulls}. The road's temporal PSD Gd(f / v) / v = Gd(n0) n0^w "
        "v^(w-1) f^-w (eq. 12) has the same shape in f at every speed, only its level changes: within the road band "
        "the wheelbase delay is what reshapes the input with speed.",
        f"- Both fuzzy laws stay within {MEAN_DAMPING_TOLERANCE:g} % of the constant damping at their own mean c_semi "
        f"in {len(study) - len(timing)} of {len(study)} conditions: there Table 2 vs Table 1 is the difference "
        f"of their "
        "mean dampings (compare 'Table 2 vs Table 1' with 'spectral T2 vs T1'). "
        + (
            f"Where not ({', '.join(timing)}; largest {beyond['t2_vs_constant'][0]['mean']:+.2f} % for Table 2 at "
            f"{beyond['condition']}), the rules' timing matters."
            if timing
            else ""
        ),
    ]


def _estimate(e: Mapping[str, float]) -> Estimate:
    return Estimate(e["mean"], e["half_width"], int(e["n"]))


def markdown(numbers: Mapping[str, Any], config: ReportConfig, figure_names: Sequence[str]) -> str:
    """FINDINGS.md from the computed numbers."""
    s, t3, bands = numbers["scenario"], numbers["table3"], numbers["bands"]
    paper = t3["paper"]
    lines = [
        "# Findings: fuzzy-controlled semi-active engine mounts and ride comfort",
        "",
        f"Generated by `shems-report{' --quick' if numbers['quick'] else ''}` in {numbers['wall_time_s']:.0f} s; "
        "every number below is computed by that command (the paper's values are quoted from "
        f"{PAPER_CITATION}). Machine-readable: `findings.json`, study rows: `study.csv`.",
        "",
        "## Summary",
        "",
        numbers["summary"],
        "",
        "## Main finding",
        "",
        numbers["main_finding"],
        "",
        "## What we did",
        "",
        f"- Model: the paper's 10-DOF vehicle (eqs. 1-11) with **our assumed vehicle data** "
        "(`shems_plant/defaults.yaml`: the paper's parameter source is not public), ISO 8608 class "
        f"{s['road_class']} road at {s['speed_kmh']:g} km/h (eq. 12), engine excitation at {s['rpm']:g} rpm "
        f"(eqs. 13-15, second order at {numbers['engine_line_hz']:.1f} Hz), mount damping c_semi in "
        f"[{s['c_min']:g}, {s['c_max']:g}] N s/m.",
        f"- Default runs: passive, Table 1 (fuzzy3), Table 2 (fuzzy9), {config.duration:g} s, seed "
        f"{s['seed']}, batch simulator, evaluated from their MCAP logs (`logs/`) as `shems-rms` does "
        "(ISO 2631-1 Wk on z_b'', We on pitch and roll, eq. 16).",
        "- Spectral prediction: for a constant c_semi the model is linear, so its frequency responses times "
        "the ISO 8608 PSD and the ISO 2631-1 weightings give the expected weighted r.m.s. without a time "
        "simulation (`shems-frf --predict`).",
        f"- Study: {len(config.conditions)} conditions (one factor varied at a time around the default), "
        f"{len(config.seeds)} road seeds, {config.study_duration:g} s per case, laws passive, fuzzy3, fuzzy9 and "
        "the constant law at each fuzzy run's own mean c_semi on the same road; decreases paired by seed, "
        f"mean ± half-width of the {CONFIDENCE} Student-t interval over the seeds."
        + (
            " (Shorter than the default runs to keep the report to one to two minutes on two cores.)"
            if config.study_duration < config.duration
            else ""
        ),
        f"- Input-scale sweep: Table 2 vs Table 1 with both fuzzy input scales times "
        f"{', '.join(_factor(f) for f in config.scale_factors)}, {len(config.sweep_seeds)} seeds.",
        "",
        "## Table 3, default scenario",
        "",
        "Decrease (%) = (Table 1 - Table 2) / Table 1 x 100; against passive (passive - law) / passive x 100; "
        "positive = lower = better.",
        "",
    ]
    head = [
        "Change control law",
        "a_wb (m/s^2)",
        "a_wphi (rad/s^2)",
        "a_wtheta (rad/s^2)",
        "paper a_wb",
        "paper a_wphi",
        "paper a_wtheta",
    ]
    lines += _table(
        head,
        [
            [LAW_LABELS["fuzzy3"], *(_f(v, 4) for v in t3["fuzzy3"]), *(_f(v, 4) for v in paper["table1"])],
            [LAW_LABELS["fuzzy9"], *(_f(v, 4) for v in t3["fuzzy9"]), *(_f(v, 4) for v in paper["table2"])],
            ["Decrease (%)", *(_f(v, 2) for v in t3["decrease_t2_vs_t1"]), *(_f(v, 2) for v in paper["decrease"])],
            [LAW_LABELS["passive"], *(_f(v, 4) for v in t3["passive"]), "-", "-", "-"],
            ["Decrease vs passive, Table 1 (%)", *(_f(v, 2) for v in t3["decrease_t1_vs_passive"]), "-", "-", "-"],
            ["Decrease vs passive, Table 2 (%)", *(_f(v, 2) for v in t3["decrease_t2_vs_passive"]), "-", "-", "-"],
        ],
    )
    lines += [
        "",
        "The paper's printed decreases are (Table 1 - Table 2) / Table 2 of its own values "
        f"({', '.join(_f(v, 2) for v in paper['decrease_over_table2'])} %); on the Table 1 basis it defines "
        f"they are {', '.join(_f(v, 2) for v in paper['decrease_over_table1'])} %. Our Table 1 figures are "
        + ", ".join(f"{ours / theirs:.2f}" for ours, theirs in zip(t3["fuzzy3"], paper["table1"]))
        + " times the paper's (a_wb, a_wphi, a_wtheta): the vehicle data are our assumptions, so absolute values "
        "are not comparable, only the signs and sizes of the decreases.",
        "",
        "![decreases against the paper](decrease_vs_paper.png)",
        "",
        "## Spectral prediction per constant damping",
        "",
        "Expected weighted r.m.s. over the ISO 8608 road (continuous spectrum) plus the engine line; "
        "change of a_wb against c_min; the engine line's share of a_wb's mean square.",
        "",
    ]
    lines += _table(
        [
            "c_semi (N s/m)",
            "a_wb (m/s^2)",
            "a_wphi (rad/s^2)",
            "a_wtheta (rad/s^2)",
            "a_v (m/s^2)",
            "a_wb change (%)",
            "engine line share of a_wb^2 (%)",
        ],
        [
            [
                f"{r['c_semi']:g}",
                *(_f(r[n], 4) for n in NAMES),
                _f(r["a_v"], 4),
                _f(r["a_wb_change_percent"], 2),
                _f(r["engine_share_percent"], 3),
            ]
            for r in numbers["spectral"]
        ],
    )
    lines += [
        "",
        "Does a fuzzy law act like a constant damping at its mean c_semi? The constant law at the fuzzy "
        "run's mean c_semi, on the same road (seed), and the spectral expectation at that damping:",
        "",
    ]
    rows = []
    for c in numbers["mean_damping"]:
        for k, n in enumerate(NAMES):
            rows.append(
                [
                    c["law"] if k == 0 else "",
                    _f(c["c_semi_mean"], 1) if k == 0 else "",
                    n,
                    _f(c["fuzzy"][k], 4),
                    _f(c["constant"][k], 4),
                    _f(c["difference_percent"][k], 2),
                    _f(c["spectral"][k], 4),
                ]
            )
    lines += _table(
        [
            "law",
            "mean c_semi (N s/m)",
            "figure",
            "fuzzy run",
            "constant at its mean",
            "fuzzy - constant (%)",
            "spectral at that c_semi",
        ],
        rows,
    )
    d_fuzzy = numbers["table3"]["decrease_t2_vs_t1"][0]
    c3, c9 = numbers["mean_damping"]
    d_const = decrease_percent(c3["constant"][0], c9["constant"][0])
    lines += [
        "",
        f"Table 2 vs Table 1 on a_wb: {d_fuzzy:.2f} % between the fuzzy runs, {d_const:.2f} % between the "
        "constant runs at their mean dampings.",
        "",
        "![weighted r.m.s. against damping](damping_sweep.png)",
        "",
        "## Where in frequency mount damping helps or hurts",
        "",
        f"1/3-octave bands of a_wb (spectral prediction): share of a_wb's mean square at c_semi = "
        f"{bands['c_semi'][0]:g} "
        "and the change at each higher damping, in % of that total (positive = the damping adds to a_wb there); "
        f"bands below {BAND_LISTED:g} % in both are summed in the last line. Undamped modes in each band.",
        "",
    ]
    head = [
        "band (Hz)",
        f"share at {bands['c_semi'][0]:g} (%)",
        *(f"change at {c:g} (%)" for c in bands["c_semi"][1:]),
        "modes",
    ]
    rows = [
        [
            f"{nominal(r['centre_hz']):g}",
            _f(r["share_percent"][0], 2),
            *(_f(v, 2) for v in r["change_percent"][1:]),
            ", ".join(r["modes"]),
        ]
        for r in bands["bands"]
    ]
    rows.append(
        [
            "other bands",
            _f(bands["rest_share_percent"], 2),
            *([""] * (len(bands["c_semi"]) - 2)),
            _f(bands["rest_change_percent"], 2),
            "",
        ]
    )
    lines += _table(head, rows)
    lines += [
        "",
        f"- From c_semi = {bands['c_semi'][0]:g} to {bands['c_semi'][-1]:g} N s/m the damping adds "
        f"{bands['hurt_change_percent']:.2f} % of a_wb's mean square, mainly in the bands "
        f"{_hz(bands['hurt_bands_hz'])} "
        f"(most at {nominal(bands['largest_hurt_hz']):g} Hz) and removes {-bands['help_change_percent']:.2f} % in "
        f"mainly {_hz(bands['help_bands_hz'])} (bands changing by >= {BAND_LISTED:g} %; most at "
        f"{nominal(bands['largest_help_hz']):g} Hz).",
        f"- The engine bounce/pitch/roll modes ({bands['engine_mode_hz'][0]:.2f}-{bands['engine_mode_hz'][1]:.2f} Hz) "
        f"lie in the {_hz(bands['engine_bands_hz'])} band(s): {bands['engine_bands_share_percent']:.1f} % of a_wb's "
        f"mean square (with the band below, {nominal(bands['below_engine_band_hz']):g} Hz: "
        f"{bands['engine_bands_share_percent'] + bands['below_engine_band_share_percent']:.1f} %), change at the "
        f"highest damping {bands['engine_bands_change_percent'] + bands['below_engine_band_change_percent']:+.2f} %.",
        f"- Wheel hop ({bands['wheel_hop_hz'][0]:.2f}-{bands['wheel_hop_hz'][1]:.2f} Hz) lies in the "
        f"{_hz(bands['wheel_bands_hz'])} band(s): {bands['wheel_bands_share_percent']:.1f} %, change "
        f"{bands['wheel_bands_change_percent']:+.2f} %.",
        f"- The engine line ({numbers['engine_line_hz']:.1f} Hz) carries "
        f"{numbers['spectral'][0]['engine_share_percent']:.3f} % of a_wb's mean square at c_semi = "
        f"{numbers['spectral'][0]['c_semi']:g}: at {s['rpm']:g} rpm the ride figures are a road response.",
        "",
        *_why(numbers),
        "",
        "![band contributions](band_change.png)",
        "",
        "![cumulative weighted r.m.s.](cumulative_rms.png)",
        "",
        "## Law diagnostics, default runs",
        "",
    ]
    diag = numbers["diagnostics"]
    lines += _table(
        [
            "law",
            "mean c_semi (N s/m)",
            "time at c_min",
            "time at c_max",
            "stroke r.m.s. (mm)",
            "stroke peak (mm)",
            "force r.m.s. (N)",
            "rules acting",
            "inputs beyond the scales",
        ],
        [
            [
                d["law"],
                _f(d["c_semi_mean"], 1),
                _f(d["fraction_at_c_min"], 3),
                _f(d["fraction_at_c_max"], 3),
                _f(1e3 * d["stroke_rms"], 4),
                _f(1e3 * d["stroke_peak"], 4),
                _f(d.get("force_rms", float("nan")), 1),
                f"{d['rules_acting']} of {d['rules_total']}" if "rules_acting" in d else "-",
                _f(d["fraction_beyond_either"], 3) if "fraction_beyond_either" in d else "-",
            ]
            for d in diag
        ],
    )
    for d in diag:
        if "top_rules" in d:
            lines += [
                "",
                f"{d['law']}: rules with the largest share of the firing strength: "
                + "; ".join(f"{r['rule']} ({100 * r['share']:.1f} %)" for r in d["top_rules"])
                + ".",
            ]
    lines += [
        "",
        "Averages over the four mounts (time fractions at a limit within 0.1 % of the range; "
        "the fuzzy output sets never reach the limits exactly). Figures per law: "
        + ", ".join(f"`{n}`" for n in figure_names if n.startswith("diagnostics_"))
        + "; "
        "time histories, bars and weighted PSDs: `time_histories.png`, `rms_bars.png`, `weighted_psd.png`.",
        "",
        "## Where the paper's claim holds: the study",
        "",
        f"Decrease (%), mean ± {CONFIDENCE} interval over {len(config.seeds)} seeds (positive = lower = better). "
        "'Table 2 is' says whether Table 2's a_wb is lower or higher than Table 1's with that confidence, 'open' "
        "when the interval spans zero. 'vs constant': each fuzzy law against the constant law at its own mean "
        "c_semi on the same road. 'spectral T2 vs T1': the decrease the spectral prediction expects from the two "
        "mean dampings alone, 'spectral T1 vs passive' likewise for Table 1 against c_min; 'spectral damping "
        "effect': the expected a_wb change from c_min to c_max with a "
        "constant damping (> 0: damping hurts).",
        "",
    ]
    lines += _table(
        [
            "condition",
            "mean c_semi fuzzy3 / fuzzy9 (N s/m)",
            "Table 2 vs Table 1",
            "Table 2 is",
            "spectral T2 vs T1",
            "Table 1 vs passive",
            "spectral T1 vs passive",
            "Table 2 vs passive",
            "Table 1 vs constant",
            "Table 2 vs constant",
            "spectral damping effect (%)",
        ],
        [
            [
                e["condition"],
                f"{e['c_semi_mean']['fuzzy3']['mean']:.0f} / {e['c_semi_mean']['fuzzy9']['mean']:.0f}",
                _ci(e["t2_vs_t1"][0]),
                e["t2_vs_t1_verdict"][0],
                _f(e["t2_vs_t1_spectral"][0], 2),
                _ci(e["t1_vs_passive"][0]),
                _f(e["t1_vs_passive_spectral"], 2),
                _ci(e["t2_vs_passive"][0]),
                _ci(e["t1_vs_constant"][0]),
                _ci(e["t2_vs_constant"][0]),
                _f(e["damping_effect_spectral"], 2),
            ]
            for e in numbers["study"]
        ],
    )
    lines += ["", "Table 2 vs Table 1 on the pitch and roll figures:", ""]
    lines += _table(
        ["condition", "a_wphi decrease (%)", "Table 2 is", "a_wtheta decrease (%)", "Table 2 is"],
        [
            [
                e["condition"],
                _ci(e["t2_vs_t1"][1]),
                e["t2_vs_t1_verdict"][1],
                _ci(e["t2_vs_t1"][2]),
                e["t2_vs_t1_verdict"][2],
            ]
            for e in numbers["study"]
        ],
    )
    lines += ["", *_study_text(numbers, paper["decrease_over_table1"][0]), ""]
    lines += [
        "![study decreases](study_decrease.png)",
        "",
        "## Input scales of the fuzzy laws",
        "",
        f"Table 2 vs Table 1 on a_wb, default scenario, both input scales (z_scale, v_scale) times a factor "
        f"(default {1e3 * Z_SCALE_DEFAULT:g} mm, {V_SCALE_DEFAULT:g} m/s: 3 x the passive r.m.s.), "
        f"{len(config.sweep_seeds)} seeds of {config.study_duration:g} s, mean ± {CONFIDENCE} interval; "
        "'spectral T2 vs T1' is the decrease the spectral prediction expects from the two laws' mean dampings.",
        "",
        *_sweep_text(numbers["scale_sweep"]),
        "",
        "## Limits",
        "",
        "- The vehicle and mount data are our assumptions (`shems_plant/defaults.yaml`), not the paper's "
        "(its ref. [12] is not public). The mechanism above depends on where the engine modes sit relative to "
        "the road's energy and the wheel hop: another engine mass, mount stiffness or tyre moves the bands.",
        "- The fuzzy input scales (z_scale, v_scale) are ours (3 x the passive r.m.s.); the paper gives none. "
        "The study's 'fuzzy scales' lines show how much they matter.",
        f"- Single runs are {config.duration:g} s on one road seed: the passive run's a_wb differs from the "
        f"expectation at c_min by {100 * (t3['passive'][0] / numbers['spectral'][0]['a_wb'] - 1):+.1f} % "
        "(see the sweep "
        "figure); the decreases between laws on the same road are much more precise than that, since the road is "
        "shared (the study's intervals).",
        "- Modelling assumptions: the left and right tracks are fully incoherent (independent phases; a real "
        "road's tracks are partly coherent at long wavelengths, which would shift input from roll to bounce and "
        f"pitch below a few Hz); the engine's rigid-body modes are bunched at {bands['engine_mode_hz'][0]:.1f}-"
        f"{bands['engine_mode_hz'][1]:.1f} Hz, just below wheel hop ({bands['wheel_hop_hz'][0]:.1f}-"
        f"{bands['wheel_hop_hz'][1]:.1f} Hz), which is what makes the absorber effect and its interplay with wheel "
        f"hop decisive; the engine line ({numbers['engine_line_hz']:.1f} Hz) carries "
        f"{numbers['spectral'][0]['engine_share_percent']:.3f} % of a_wb's mean square, so the laws' handling of "
        "engine vibration, the paper's purpose for the mounts, is not what these figures measure.",
        "- The spectral prediction holds for constant damping only; for the fuzzy laws it is used through their "
        "mean c_semi, which the 'vs constant' columns test.",
        f"- The eq. (12) road repeats itself: with uniform intervals all harmonics return after 1 / dn = "
        f"{numbers['road_repeat']['length_m']:.0f} m with one common phase shift, so the road "
        f"{numbers['road_repeat']['time_s']:.1f} s later (at {s['speed_kmh']:g} km/h) correlates with itself "
        f"by {numbers['road_repeat']['correlation']:.2f}; a {config.duration:g} s run holds less than "
        f"{config.duration:g} s of independent road, which widens the seed-to-seed spread (not the paired "
        "decreases between laws on the same road). More harmonics (`road.n_harmonics`) lengthen it in proportion.",
        "",
        *findings_lines(),  # issue 18's section, from the calibration snapshot (launch_scripts/calibrate.sh)
        "## What to try next",
        "",
        "- `shems-frf --predict --c-semi 0,500,1000,2000 --params my_car.yaml`: with your vehicle data, whether "
        "damping hurts or helps depends on the band table above; a band where it helps is where a law should damp.",
        "- Since at our input scales a fuzzy law acts like its mean damping, its mean c_semi is the first thing to "
        "set: schedule it on the speed (the 'spectral damping effect' column gives its sign per condition), or let a "
        "law damp only the mount motion in the bands where damping helps (wheel hop) rather than by the rule tables; "
        "the skyhook law (`shems-sim --law skyhook`) is a baseline, `shems-study tune` searches a law's settings.",
        "- `shems-study run` with a full grid (road class x speed x rpm) and more seeds where this one-at-a-time "
        "study leaves a verdict open.",
        "",
        "Figures: " + ", ".join(f"`{n}`" for n in figure_names) + ".",
    ]
    return "\n".join(lines) + "\n"


#: Preferred mantissas of the 1/3-octave band labels (IEC 61260 nominal centres: 1, 1.25, 1.6, ... 8).
NOMINAL = (1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)


def nominal(centre: float) -> float:
    """The nominal label of a 1/3-octave band with exact centre ``centre`` (Hz): 7.943 -> 8, 12.59 -> 12.5."""
    decade = math.floor(math.log10(centre) + 1e-9)
    mantissa = centre / 10.0**decade
    best = min(NOMINAL + (10.0,), key=lambda m: abs(math.log(m / mantissa)))
    return round(best * 10.0**decade, 6)


def _hz(values: Sequence[float]) -> str:
    return ", ".join(f"{nominal(v):g}" for v in values) + " Hz" if values else "no"


# ----------------------------------------------------------------------------------------------------
# command


def compute(
    params: VehicleParameters, config: ReportConfig, out: Path
) -> tuple[dict[str, Any], list[RidePrediction], dict[str, Evaluation], list[dict[str, Any]]]:
    """Every number of the report (the JSON content without the main finding and wall time)."""
    runs = default_runs(params.replace(simulation={"duration": config.duration}), out / "logs")
    predictions = spectral(params, damping_values(params, config.dampings))
    rows = run_study(params, config)
    numbers = {
        "quick": False,
        "scenario": {
            "road_class": params.road.road_class,
            "speed_kmh": params.road.speed_kmh,
            "rpm": params.excitation.rpm,
            "seed": params.simulation.seed,
            "duration_s": config.duration,
            "c_min": params.mounts.c_semi_min,
            "c_max": params.mounts.c_semi_max,
        },
        "road_repeat": road_repeat(params),
        "engine_line_hz": predictions[0].engine_frequency,
        "engine_mass_kg": params.engine.m_e,
        "k_en_n_m": params.mounts.k_en,
        "table3": table3(runs),
        "spectral": [prediction_row(p, predictions[0]) for p in predictions],
        "mean_damping": mean_damping_check(params, runs),
        "bands": band_section(params, predictions),
        "absorber": absorber(params, float(predictions[0].c_semi[0]), float(predictions[-1].c_semi[0])),
        "diagnostics": diagnostics_section(runs),
        "study": study_summary(params, rows, config.conditions),
        "scale_sweep": scale_sweep(params, config),
        "study_config": {
            "duration_s": config.study_duration,
            "seeds": list(config.seeds),
            "conditions": [c.name for c in config.conditions],
        },
    }
    return numbers, predictions, runs, rows


def write_report(out: Path, params: VehicleParameters, config: ReportConfig, quick: bool) -> dict[str, Any]:
    """Compute, write FINDINGS.md, findings.json, study.csv and the figures into ``out``; the numbers."""
    start = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    numbers, predictions, runs, rows = compute(params, config, out)
    numbers["quick"] = quick
    numbers["main_finding"] = main_finding(numbers)
    numbers["summary"] = summary(numbers)
    figures_written = write_figures(out, params, numbers, predictions, runs)
    numbers["figures"] = [p.name for p in figures_written]
    numbers["wall_time_s"] = time.perf_counter() - start
    with open(out / "study.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (out / "findings.json").write_text(json.dumps(numbers, indent=1, default=float) + "\n")
    (out / "FINDINGS.md").write_text(markdown(numbers, config, numbers["figures"]))
    return numbers


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="shems-report",
        description="Write the findings report FINDINGS.md "
        "(default runs, spectral prediction, bands, law diagnostics, study) with its figures.",
    )
    p.add_argument("--out", default="runs/findings", help="output directory (default: runs/findings)")
    p.add_argument("--params", metavar="FILE", help="YAML overriding the shipped vehicle/scenario defaults")
    p.add_argument("--quick", action="store_true", help="short version: 1 s runs, 2 seeds, 2 study conditions")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        params = load(args.params)
    except (ParameterError, OSError) as exc:
        print(f"shems-report: error: --params: {exc}", file=sys.stderr)
        return 2
    config = ReportConfig.quick() if args.quick else ReportConfig.full()
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"shems-report: error: --out: cannot create the output directory: {exc}", file=sys.stderr)
        return 2
    numbers = write_report(out, params, config, args.quick)
    print(numbers["main_finding"])
    print(
        f"shems-report: wrote {out / 'FINDINGS.md'} ({len(numbers['figures'])} figures) in "
        f"{numbers['wall_time_s']:.0f} s",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
