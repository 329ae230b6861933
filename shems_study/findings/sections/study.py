"""Where the paper's claim holds: the study over conditions, its tables and its reading (the counts of
its verdicts and the conditions they name, chosen from the numbers)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..config import CONFIDENCE, MEAN_DAMPING_TOLERANCE
from ..format import fixed, interval, table


def text(numbers: Mapping[str, Any]) -> list[str]:
    """The a_wb table, the pitch and roll table and the reading."""
    lines = [
        "## Where the paper's claim holds: the study",
        "",
        f"Decrease (%), mean ± {CONFIDENCE} interval over {len(numbers['study_config']['seeds'])} seeds "
        "(positive = lower = better). "
        "'Table 2 is' says whether Table 2's a_wb is lower or higher than Table 1's with that confidence, 'open' "
        "when the interval spans zero. 'vs constant': each fuzzy law against the constant law at its own mean "
        "c_semi on the same road. 'spectral T2 vs T1': the decrease the spectral prediction expects from the two "
        "mean dampings alone, 'spectral T1 vs passive' likewise for Table 1 against c_min; 'spectral damping "
        "effect': the expected a_wb change from c_min to c_max with a "
        "constant damping (> 0: damping hurts).",
        "",
    ]
    lines += table(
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
                interval(e["t2_vs_t1"][0]),
                e["t2_vs_t1_verdict"][0],
                fixed(e["t2_vs_t1_spectral"][0], 2),
                interval(e["t1_vs_passive"][0]),
                fixed(e["t1_vs_passive_spectral"], 2),
                interval(e["t2_vs_passive"][0]),
                interval(e["t1_vs_constant"][0]),
                interval(e["t2_vs_constant"][0]),
                fixed(e["damping_effect_spectral"], 2),
            ]
            for e in numbers["study"]
        ],
    )
    lines += ["", "Table 2 vs Table 1 on the pitch and roll figures:", ""]
    lines += table(
        ["condition", "a_wphi decrease (%)", "Table 2 is", "a_wtheta decrease (%)", "Table 2 is"],
        [
            [
                e["condition"],
                interval(e["t2_vs_t1"][1]),
                e["t2_vs_t1_verdict"][1],
                interval(e["t2_vs_t1"][2]),
                e["t2_vs_t1_verdict"][2],
            ]
            for e in numbers["study"]
        ],
    )
    return lines + ["", *_reading(numbers), "", "![study decreases](study_decrease.png)"]


def _reading(numbers: Mapping[str, Any]) -> list[str]:
    """The study's reading, counted from its table."""
    study = numbers["study"]
    paper_basis = numbers["table3"]["paper"]["decrease_over_table1"][0]
    printed = numbers["table3"]["paper"]["decrease"][0]
    verdicts = [e["t2_vs_t1_verdict"][0] for e in study]
    worse_than_passive = [e["condition"] for e in study if e["t2_vs_passive_verdict"][0] == "higher"]
    better_than_passive = [e["condition"] for e in study if e["t2_vs_passive_verdict"][0] == "lower"]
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
        f"{printed:.2f} % as printed) lies within the interval of {len(reach)} condition(s)"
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
