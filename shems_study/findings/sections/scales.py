"""The input scales of the fuzzy laws: Table 2 vs Table 1 with both scales times a factor."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from ..config import CONFIDENCE, MEAN_DAMPING_TOLERANCE
from ..format import factor, fixed, interval, table


def text(numbers: Mapping[str, Any]) -> list[str]:
    """The sweep's table and its reading."""
    scales = numbers["fuzzy_scales_default"]
    return [
        "## Input scales of the fuzzy laws",
        "",
        f"Table 2 vs Table 1 on a_wb, default scenario, both input scales (z_scale, v_scale) times a factor "
        f"(default {1e3 * scales['z_scale']:g} mm, {scales['v_scale']:g} m/s: 3 x the passive r.m.s.), "
        f"{len(numbers['study_config']['sweep_seeds'])} seeds of {numbers['study_config']['duration_s']:g} s, "
        f"mean ± {CONFIDENCE} interval; "
        "'spectral T2 vs T1' is the decrease the spectral prediction expects from the two laws' mean dampings.",
        "",
        *_sweep(numbers["scale_sweep"]),
    ]


def _sweep(sweep: Sequence[Mapping[str, Any]]) -> list[str]:
    """The sweep's table and its reading, counted from it."""
    lines = table(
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
                factor(e["factor"]),
                f"{1e3 * e['z_scale']:.2g} / {e['v_scale']:.2g}",
                f"{e['c_semi_mean']['fuzzy3']:.0f} / {e['c_semi_mean']['fuzzy9']:.0f}",
                interval(e["t2_vs_t1"]),
                e["t2_vs_t1_verdict"],
                fixed(e["t2_vs_t1_spectral"], 2),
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
        f"Table 2's decrease against Table 1 is largest at scales x {factor(best['factor'])} "
        f"({interval(best['t2_vs_t1'])} %). "
    )
    if apart:
        reading += (
            f"At x {', '.join(factor(e['factor']) for e in apart)} of the default scales it departs from "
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
