"""What we did: the model, the default runs, the spectral prediction, the study and the sweep."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..config import CONFIDENCE
from ..format import factor


def text(numbers: Mapping[str, Any]) -> list[str]:
    """The method in five bullets, with the run lengths, seeds and conditions of this report."""
    s, study = numbers["scenario"], numbers["study_config"]
    return [
        "## What we did",
        "",
        f"- Model: the paper's 10-DOF vehicle (eqs. 1-11) with **our assumed vehicle data** "
        "(`shems_plant/defaults.yaml`: the paper's parameter source is not public), ISO 8608 class "
        f"{s['road_class']} road at {s['speed_kmh']:g} km/h (eq. 12), engine excitation at {s['rpm']:g} rpm "
        f"(eqs. 13-15, second order at {numbers['engine_line_hz']:.1f} Hz), mount damping c_semi in "
        f"[{s['c_min']:g}, {s['c_max']:g}] N s/m.",
        f"- Default runs: passive, Table 1 (fuzzy3), Table 2 (fuzzy9), {s['duration_s']:g} s, seed "
        f"{s['seed']}, batch simulator, evaluated from their MCAP logs (`logs/`) as `shems-rms` does "
        "(ISO 2631-1 Wk on z_b'', We on pitch and roll, eq. 16).",
        "- Spectral prediction: for a constant c_semi the model is linear, so its frequency responses times "
        "the ISO 8608 PSD and the ISO 2631-1 weightings give the expected weighted r.m.s. without a time "
        "simulation (`shems-frf --predict`).",
        f"- Study: {len(study['conditions'])} conditions (one factor varied at a time around the default), "
        f"{len(study['seeds'])} road seeds, {study['duration_s']:g} s per case, laws passive, fuzzy3, fuzzy9 and "
        "the constant law at each fuzzy run's own mean c_semi on the same road; decreases paired by seed, "
        f"mean ± half-width of the {CONFIDENCE} Student-t interval over the seeds."
        + (
            " (Shorter than the default runs to keep the report to one to two minutes on two cores.)"
            if study["duration_s"] < s["duration_s"]
            else ""
        ),
        f"- Input-scale sweep: Table 2 vs Table 1 with both fuzzy input scales times "
        f"{', '.join(factor(e['factor']) for e in numbers['scale_sweep'])}, {len(study['sweep_seeds'])} seeds.",
    ]
