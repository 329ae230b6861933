"""Where in frequency mount damping helps or hurts: the 1/3-octave bands of a_wb and the absorber reading."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..config import BAND_LISTED
from ..format import fixed, hz, nominal, table


def text(numbers: Mapping[str, Any]) -> list[str]:
    """The band table, its reading and the frequency-domain explanation."""
    bands = numbers["bands"]
    lines = [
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
            fixed(r["share_percent"][0], 2),
            *(fixed(v, 2) for v in r["change_percent"][1:]),
            ", ".join(r["modes"]),
        ]
        for r in bands["bands"]
    ]
    rows.append(
        [
            "other bands",
            fixed(bands["rest_share_percent"], 2),
            *([""] * (len(bands["c_semi"]) - 2)),
            fixed(bands["rest_change_percent"], 2),
            "",
        ]
    )
    lines += table(head, rows)
    return lines + [
        "",
        *_reading(numbers),
        "",
        *_why(numbers),
        "",
        "![band contributions](band_change.png)",
        "",
        "![cumulative weighted r.m.s.](cumulative_rms.png)",
    ]


def _reading(numbers: Mapping[str, Any]) -> list[str]:
    """Where the damping adds and removes, and the shares of the engine-mode, wheel-hop and engine-line bands."""
    bands, s = numbers["bands"], numbers["scenario"]
    return [
        f"- From c_semi = {bands['c_semi'][0]:g} to {bands['c_semi'][-1]:g} N s/m the damping adds "
        f"{bands['hurt_change_percent']:.2f} % of a_wb's mean square, mainly in the bands "
        f"{hz(bands['hurt_bands_hz'])} "
        f"(most at {nominal(bands['largest_hurt_hz']):g} Hz) and removes {-bands['help_change_percent']:.2f} % in "
        f"mainly {hz(bands['help_bands_hz'])} (bands changing by >= {BAND_LISTED:g} %; most at "
        f"{nominal(bands['largest_help_hz']):g} Hz).",
        f"- The engine bounce/pitch/roll modes ({bands['engine_mode_hz'][0]:.2f}-{bands['engine_mode_hz'][1]:.2f} Hz) "
        f"lie in the {hz(bands['engine_bands_hz'])} band(s): {bands['engine_bands_share_percent']:.1f} % of a_wb's "
        f"mean square (with the band below, {nominal(bands['below_engine_band_hz']):g} Hz: "
        f"{bands['engine_and_below_share_percent']:.1f} %), change at the "
        f"highest damping {bands['engine_and_below_change_percent']:+.2f} %.",
        f"- Wheel hop ({bands['wheel_hop_hz'][0]:.2f}-{bands['wheel_hop_hz'][1]:.2f} Hz) lies in the "
        f"{hz(bands['wheel_bands_hz'])} band(s): {bands['wheel_bands_share_percent']:.1f} %, change "
        f"{bands['wheel_bands_change_percent']:+.2f} %.",
        f"- The engine line ({numbers['engine_line_hz']:.1f} Hz) carries "
        f"{numbers['spectral'][0]['engine_share_percent']:.3f} % of a_wb's mean square at c_semi = "
        f"{numbers['spectral'][0]['c_semi']:g}: at {s['rpm']:g} rpm the ride figures are a road response.",
    ]


def _why(numbers: Mapping[str, Any]) -> list[str]:
    """The frequency-domain explanation, with the absorber's numbers."""
    a = numbers["absorber"]
    where = (
        f"here a notch at {a['f_notch_hz']:.2f} Hz"
        if a["f_notch_hz"] is not None
        else f"here no notch, figures at {a['f_hz']:.2f} Hz"
    )
    change = a["body_change_percent"]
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
