"""The spectral prediction per constant damping, and whether a fuzzy law acts like its mean damping."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..config import NAMES
from ..format import fixed, table


def text(numbers: Mapping[str, Any]) -> list[str]:
    """The prediction table and the mean-damping check."""
    lines = [
        "## Spectral prediction per constant damping",
        "",
        "Expected weighted r.m.s. over the ISO 8608 road (continuous spectrum) plus the engine line; "
        "change of a_wb against c_min; the engine line's share of a_wb's mean square.",
        "",
    ]
    lines += table(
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
                *(fixed(r[n], 4) for n in NAMES),
                fixed(r["a_v"], 4),
                fixed(r["a_wb_change_percent"], 2),
                fixed(r["engine_share_percent"], 3),
            ]
            for r in numbers["spectral"]
        ],
    )
    return lines + ["", *_mean_damping(numbers), "", "![weighted r.m.s. against damping](damping_sweep.png)"]


def _mean_damping(numbers: Mapping[str, Any]) -> list[str]:
    """The constant law at each fuzzy law's mean c_semi against the fuzzy run and the spectral expectation."""
    lines = [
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
                    fixed(c["c_semi_mean"], 1) if k == 0 else "",
                    n,
                    fixed(c["fuzzy"][k], 4),
                    fixed(c["constant"][k], 4),
                    fixed(c["difference_percent"][k], 2),
                    fixed(c["spectral"][k], 4),
                ]
            )
    lines += table(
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
    return lines + [
        "",
        f"Table 2 vs Table 1 on a_wb: {numbers['table3']['decrease_t2_vs_t1'][0]:.2f} % between the fuzzy runs, "
        f"{numbers['mean_damping_t2_vs_t1']:.2f} % between the constant runs at their mean dampings.",
    ]
