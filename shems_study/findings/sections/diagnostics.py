"""The law diagnostics of the default runs: damping, stroke, force, rules."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..format import fixed, table


def text(numbers: Mapping[str, Any]) -> list[str]:
    """The diagnostics table, the rules with the largest firing share and the figures per law."""
    diag = numbers["diagnostics"]
    lines = ["## Law diagnostics, default runs", ""]
    lines += table(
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
                fixed(d["c_semi_mean"], 1),
                fixed(d["fraction_at_c_min"], 3),
                fixed(d["fraction_at_c_max"], 3),
                fixed(1e3 * d["stroke_rms"], 4),
                fixed(1e3 * d["stroke_peak"], 4),
                fixed(d.get("force_rms", float("nan")), 1),
                f"{d['rules_acting']} of {d['rules_total']}" if "rules_acting" in d else "-",
                fixed(d["fraction_beyond_either"], 3) if "fraction_beyond_either" in d else "-",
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
    return lines + [
        "",
        "Averages over the four mounts (time fractions at a limit within 0.1 % of the range; "
        "the fuzzy output sets never reach the limits exactly). Figures per law: "
        + ", ".join(f"`{n}`" for n in numbers["figures"] if n.startswith("diagnostics_"))
        + "; "
        "time histories, bars and weighted PSDs: `time_histories.png`, `rms_bars.png`, `weighted_psd.png`.",
    ]
