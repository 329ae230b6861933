"""The summary at the top of the report: five bullets from the study's seed-averaged numbers, quoted verbatim
by the README; the signs of the effects choose the words."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..config import FUZZY, MEAN_DAMPING_TOLERANCE
from ..format import interval, magnitude, verb


def text(numbers: Mapping[str, Any]) -> list[str]:
    """The summary section."""
    return ["## Summary", "", summary(numbers)]


def summary(numbers: Mapping[str, Any]) -> str:
    """Five Markdown bullets for the README, from the study's seed-averaged numbers; the signs choose the words.

    1. Table 2 vs Table 1 on the default condition (mean ± 95 % interval over the seeds) beside the paper's
    decrease; 2. each fuzzy law vs passive there; 3. the conditions where Table 2 beats passive (whether they
    are those where a constant damping is expected to help); 4. the fuzzy laws act almost like a constant at
    their mean c_semi; 5. where Table 2 vs Table 1 is shown (interval excluding zero), how often its sign is
    the one the spectral prediction expects from the two mean dampings, and the exceptions, where the rules'
    timing decides.
    """
    s, study = numbers["scenario"], numbers["study"]
    paper = numbers["table3"]["paper"]["decrease_over_table1"][0]
    printed = numbers["table3"]["paper"]["decrease"][0]
    default = next(e for e in study if e["condition"] == "default")
    d21, t1p, t2p = (default[k][0] for k in ("t2_vs_t1", "t1_vs_passive", "t2_vs_passive"))
    if (t1p["mean"] > 0) == (t2p["mean"] > 0):
        versus = (
            f"Both fuzzy laws {verb(t1p['mean'], True)} a_wb against passive mounts (Table 1 by {magnitude(t1p)} %, "
        )
        versus += f"Table 2 by {magnitude(t2p)} %)."
    else:
        versus = f"Against passive mounts Table 1 {verb(t1p['mean'])} a_wb by {magnitude(t1p)} % and Table 2 "
        versus += f"{verb(t2p['mean'])} it by {magnitude(t2p)} %."
    beats = [e for e in study if e["t2_vs_passive_verdict"][0] == "lower"]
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
    over += "."
    first = (
        f"Over {default['seeds']} road seeds of the default scenario (our assumed vehicle data; class "
        f"{s['road_class']} road, {s['speed_kmh']:g} km/h, {s['rpm']:g} rpm) Table 2 "
        + (
            f"{verb(d21['mean'])} a_wb by {magnitude(d21)} % against Table 1"
            if default["t2_vs_t1_verdict"][0] != "open"
            else f"changes a_wb by {interval(d21)} % against Table 1 (no difference shown)"
        )
        + f", where the paper reports {paper:.2f} % lower ({printed:.2f} % as printed)."
    )
    shown = [e for e in study if e["t2_vs_t1_verdict"][0] != "open"]
    # an exception: Table 2 shown lower (higher) than Table 1 while the mean dampings predict it higher (lower)
    exceptions = [e for e in shown if (e["t2_vs_t1_verdict"][0] == "lower") != (e["t2_vs_t1_spectral"][0] > 0)]
    c3, c9 = (default["c_semi_mean"][law]["mean"] for law in FUZZY)
    close = sum(
        max(abs(e[k][0]["mean"]) for k in ("t1_vs_constant", "t2_vs_constant")) <= MEAN_DAMPING_TOLERANCE for e in study
    )
    mean = (
        f"Both fuzzy laws act almost like a constant damping at their mean c_semi (within "
        f"{MEAN_DAMPING_TOLERANCE:g} % of it in {close} of {len(study)} conditions; Table 2 damps "
        f"{'less' if c9 < c3 else 'more'}, {c9:.0f} against {c3:.0f} N s/m at the default)."
    )
    sign = (
        f"Where Table 2 vs Table 1 is shown ({len(shown)} of {len(study)} conditions) its sign is the one the "
        f"spectral prediction expects from the two mean dampings in {len(shown) - len(exceptions)}"
    )
    if exceptions:
        sign += (
            f", the exception{'s' if len(exceptions) > 1 else ''} being "
            + "; ".join(
                f"{e['condition']}, where Table 2 {'beats' if e['t2_vs_t1'][0]['mean'] > 0 else 'loses to'} Table 1 "
                f"by {magnitude(e['t2_vs_t1'][0])} % while the mean dampings predict {e['t2_vs_t1_spectral'][0]:+.2f} %"
                for e in exceptions
            )
            + ": there the rules' timing wins."
        )
    else:
        sign += ": the mean damping, not the rules' timing, decides which table wins."
    return "\n".join(f"- {bullet}" for bullet in (first, versus, over, mean, sign))
