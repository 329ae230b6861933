"""The numbers of the findings report, computed from its runs: one plain dict (``findings.json``) that is the
single source of every number the text formats and the figures draw.

- ``table3``: the default runs in the paper's Table 3 layout beside the paper's values;
- ``spectral``: the spectral prediction per constant c_semi (:func:`shems_analysis.spectral.predict_ride`,
  the ISO 8608 integral), ``mean_damping``: constant-law runs at each fuzzy law's mean c_semi;
- ``bands``: the 1/3-octave band contributions to a_wb at c_min and their change at the higher dampings,
  with the undamped modes placed in their bands; ``absorber``: the engine as the body's vibration absorber;
- ``diagnostics``: the law diagnostics of the default runs (:mod:`shems_analysis.diagnostics`);
- ``study``: per condition the paired decreases with their 95 % Student-t intervals
  (:mod:`shems_study.summary`); ``scale_sweep``: Table 2 vs Table 1 over the fuzzy input scales.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from shems_analysis.report import Evaluation, decrease_percent
from shems_analysis.spectral import RidePrediction, band_comparison, predict_ride, track_responses, weighting_response
from shems_controller.laws import V_SCALE_DEFAULT, Z_SCALE_DEFAULT
from shems_plant.frequency import frequency_response
from shems_plant.model import assemble
from shems_plant.modes import Mode, modes
from shems_plant.params import VehicleParameters

from ..summary import Estimate, estimate, paired_decrease
from .config import (
    BAND_LISTED,
    ENGINE_COORDINATES,
    FUZZY,
    NAMES,
    PAPER_DECREASE,
    PAPER_TABLE1,
    PAPER_TABLE2,
    STUDY_COLUMNS,
    WHEEL_COORDINATES,
    Condition,
    ReportConfig,
    damping_values,
)
from .runs import default_runs, mean_c_semi, rms_figures, run_study, sweep_rows


@dataclass(frozen=True)
class Inputs:
    """What the numbers were computed from, for the figures and for a section that adds its own numbers:
    the vehicle and scenario, the report's configuration, the default runs' evaluations by key (``passive``,
    ``fuzzy3``, ``fuzzy9``, ``constant@fuzzy3``, ``constant@fuzzy9``), the spectral predictions per damping of
    ``config.dampings``, the study rows and the output directory."""

    params: VehicleParameters
    config: ReportConfig
    runs: Mapping[str, Evaluation]
    predictions: Sequence[RidePrediction]
    rows: Sequence[Mapping[str, Any]]
    out: Path


def table3(runs: Mapping[str, Evaluation]) -> dict[str, Any]:
    """The paper's Table 3 layout of the default runs, with the paper's values and decreases."""
    t1, t2, passive = (rms_figures(runs[k]) for k in ("fuzzy3", "fuzzy9", "passive"))
    return {
        "fuzzy3": t1,
        "fuzzy9": t2,
        "passive": passive,
        "decrease_t2_vs_t1": [decrease_percent(a, b) for a, b in zip(t1, t2)],
        "decrease_t1_vs_passive": [decrease_percent(p, a) for p, a in zip(passive, t1)],
        "decrease_t2_vs_passive": [decrease_percent(p, b) for p, b in zip(passive, t2)],
        "table1_over_paper": [ours / theirs for ours, theirs in zip(t1, PAPER_TABLE1)],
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
    out: dict[str, Any] = {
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
    # the engine modes' bands with the band below them (the road's content on their flank)
    out["engine_and_below_share_percent"] = out["engine_bands_share_percent"] + out["below_engine_band_share_percent"]
    out["engine_and_below_change_percent"] = (
        out["engine_bands_change_percent"] + out["below_engine_band_change_percent"]
    )
    return out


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
        "body_change_percent": 100 * (float(body[1][i]) / float(body[0][i]) - 1),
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


def track_coherence_effect(params: VehicleParameters) -> dict[str, dict[str, float]]:
    """Change (%) of the expected passive figures (spectral prediction at c_min) when the left and right tracks
    are those of another ``road.track_coherence`` than the report's (independent by default)."""
    c_min = params.mounts.c_semi_min
    base = predict_ride(params, c_min).rms
    out = {}
    for choice in ("isotropic", "identical"):
        other = predict_ride(params.replace(road={"track_coherence": choice}), c_min).rms
        out[choice] = {f: 100.0 * (other[f] / base[f] - 1.0) for f in ("a_wb", "a_wphi", "a_wtheta")}
    return out


def mean_damping_check(params: VehicleParameters, runs: Mapping[str, Evaluation]) -> list[dict[str, Any]]:
    """Per fuzzy law: its mean c_semi, its figures, those of the constant law at that mean on the same
    road, the difference in %, and the spectral expectation at that constant damping."""
    out = []
    for law in FUZZY:
        c = mean_c_semi(runs[law])
        fuzzy, constant = rms_figures(runs[law]), rms_figures(runs[f"constant@{law}"])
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


def estimate_dict(e: Estimate) -> dict[str, float]:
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
            "c_semi_mean": {law: estimate_dict(means[law]) for law in FUZZY},
        }
        for key, reference, law in (
            ("t2_vs_t1", "fuzzy3", "fuzzy9"),
            ("t1_vs_passive", "passive", "fuzzy3"),
            ("t2_vs_passive", "passive", "fuzzy9"),
            ("t1_vs_constant", "constant@fuzzy3", "fuzzy3"),
            ("t2_vs_constant", "constant@fuzzy9", "fuzzy9"),
        ):
            estimates = [paired_decrease(members, reference, law, column) for column in STUDY_COLUMNS]
            entry[key] = [estimate_dict(e) for e in estimates]
            entry[f"{key}_verdict"] = [verdict(e) for e in estimates]
        entry["t2_vs_t1_spectral"] = [decrease_percent(expected["fuzzy3"][n], expected["fuzzy9"][n]) for n in NAMES]
        lo, hi = (predict_ride(p, c).rms["a_wb"] for c in (p.mounts.c_semi_min, p.mounts.c_semi_max))
        entry["damping_effect_spectral"] = 100 * (hi - lo) / lo  # a_wb change from c_min to c_max, %
        entry["t1_vs_passive_spectral"] = decrease_percent(lo, expected["fuzzy3"]["a_wb"])
        entry["wheelbase_nulls_hz"] = wheelbase_nulls(p)
        out.append(entry)
    return out


def scale_sweep(
    params: VehicleParameters, config: ReportConfig, rows: Sequence[Mapping[str, Any]]
) -> list[dict[str, Any]]:
    """Table 2 vs Table 1 on the default scenario with both fuzzy input scales times each factor of
    ``config.scale_factors``: per factor the paired a_wb decrease (mean and 95 % interval over the sweep's
    seeds), the laws' mean c_semi and the decrease the spectral prediction expects from those mean
    dampings alone (where the two differ, the rules' timing matters); ``rows``: :func:`runs.sweep_rows`."""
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
                "t2_vs_t1": estimate_dict(d21),
                "t2_vs_t1_verdict": verdict(d21),
                "t2_vs_t1_spectral": decrease_percent(*expected),
            }
        )
    return out


def compute(params: VehicleParameters, config: ReportConfig, out: Path) -> tuple[dict[str, Any], Inputs]:
    """Run the report's runs (logs under ``out / "logs"``) and compute every number of the report (the JSON
    content without the texts, the figure names, the date and the wall time); what it was computed from."""
    runs = default_runs(params.replace(simulation={"duration": config.duration}), out / "logs")
    predictions = spectral(params, damping_values(params, config.dampings))
    rows = run_study(params, config)
    check = mean_damping_check(params, runs)
    numbers: dict[str, Any] = {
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
        "track_coherence": params.road.track_coherence,
        "track_coherence_effect": track_coherence_effect(params),
        "engine_line_hz": predictions[0].engine_frequency,
        "engine_mass_kg": params.engine.m_e,
        "k_en_n_m": params.mounts.k_en,
        "fuzzy_scales_default": {"z_scale": Z_SCALE_DEFAULT, "v_scale": V_SCALE_DEFAULT},
        "table3": table3(runs),
        "spectral": [prediction_row(p, predictions[0]) for p in predictions],
        "mean_damping": check,
        # Table 2 vs Table 1 on a_wb between the constant runs at the two fuzzy laws' mean dampings, %
        "mean_damping_t2_vs_t1": decrease_percent(check[0]["constant"][0], check[1]["constant"][0]),
        "bands": band_section(params, predictions),
        "absorber": absorber(params, float(predictions[0].c_semi[0]), float(predictions[-1].c_semi[0])),
        "diagnostics": diagnostics_section(runs),
        "study": study_summary(params, rows, config.conditions),
        "scale_sweep": scale_sweep(params, config, sweep_rows(params, config)),
        "study_config": {
            "duration_s": config.study_duration,
            "seeds": list(config.seeds),
            "conditions": [c.name for c in config.conditions],
            "sweep_seeds": list(config.sweep_seeds),
        },
    }
    # the default passive run's a_wb against the spectral expectation at c_min (one road seed against the
    # expectation over roads), %
    numbers["passive_vs_expectation_percent"] = 100 * (
        numbers["table3"]["passive"][0] / numbers["spectral"][0]["a_wb"] - 1
    )
    return numbers, Inputs(params, config, runs, predictions, rows, out)
