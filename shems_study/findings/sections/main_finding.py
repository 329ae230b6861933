"""The main finding: two sentences from the computed numbers (printed by ``shems-report``), the signs of the
effects choosing the words."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..config import FUZZY
from ..format import nominal, verb


def text(numbers: Mapping[str, Any]) -> list[str]:
    """The main-finding section."""
    return ["## Main finding", "", main_finding(numbers)]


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
            f"both fuzzy laws {verb(d1p, True)} it against passive mounts (by {abs(d1p):.1f} % and {abs(d2p):.1f} %)"
        )
    else:
        versus = (
            f"against passive mounts Table 1 {verb(d1p)} it by {abs(d1p):.1f} % and Table 2 "
            f"{verb(d2p)} it by {abs(d2p):.1f} %"
        )
    beats = [e for e in study if e["t2_vs_passive_verdict"][0] == "lower"]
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
        f"{s['rpm']:g} rpm) the improved law of Table 2 {verb(d21)} a_wb by {abs(d21):.1f} % against Table 1, "
        f"where the paper reports {t3['paper']['decrease'][0]:.2f} % lower, and {versus}; {over}."
    )
    lo, hi = numbers["spectral"][0], numbers["spectral"][-1]
    rises = hi["a_wb"] > lo["a_wb"]
    near = bands["engine_and_below_change_percent"]
    c3, c9 = (next(c for c in check if c["law"] == law) for law in FUZZY)
    better, other = (c9, c3) if d21 > 0 else (c3, c9)
    # the trend of a_wb with damping favours the law with the lower mean c_semi when a_wb rises with it
    explained = (better["c_semi_mean"] < other["c_semi_mean"]) == rises
    d_const = numbers["mean_damping_t2_vs_t1"]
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
        f"{bands['engine_and_below_share_percent']:.0f} % "
        f"of a_wb's mean square, where damping {'spoils the absorber' if near > 0 else 'helps'}{turn}; this trend "
        f"gives the sign of the fuzzy laws' effect against passive in {agree} of {len(study)} conditions, {tail}."
    )
    return first + " " + second


def _band_pair(bands: Mapping[str, Any]) -> list[float]:
    """The band below the engine modes (if any) and the bands that hold them, Hz."""
    below = [bands["below_engine_band_hz"]] if bands["below_engine_band_hz"] is not None else []
    return below + list(bands["engine_bands_hz"])
