"""How the findings report writes a number: fixed decimals, an estimate with its interval, a Markdown table,
1/3-octave band labels, sweep factors and the verb that carries a decrease's sign."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

#: Preferred mantissas of the 1/3-octave band labels (IEC 61260 nominal centres: 1, 1.25, 1.6, ... 8).
NOMINAL = (1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)


def fixed(value: float, decimals: int) -> str:
    """``value`` with ``decimals`` decimals."""
    return f"{value:.{decimals}f}"


def interval(e: Mapping[str, float], decimals: int = 2) -> str:
    """``mean ± half-width`` of an estimate (``mean``, ``half_width``, ``n``); the mean alone without an interval."""
    if e["n"] < 2 or not math.isfinite(e["half_width"]):
        return fixed(e["mean"], decimals)
    return f"{e['mean']:.{decimals}f} ± {e['half_width']:.{decimals}f}"


def magnitude(e: Mapping[str, float], decimals: int = 2) -> str:
    """``|mean| ± half-width`` of a decrease estimate, for a sentence whose verb carries the sign."""
    return interval({**e, "mean": abs(e["mean"])}, decimals)


def verb(decrease: float, plural: bool = False) -> str:
    """'lowers' for a positive decrease, 'raises' otherwise (without the s for a plural subject)."""
    word = "lowers" if decrease > 0 else "raises"
    return word[:-1] if plural else word


def table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """A Markdown table's lines."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def nominal(centre: float) -> float:
    """The nominal label of a 1/3-octave band with exact centre ``centre`` (Hz): 7.943 -> 8, 12.59 -> 12.5."""
    decade = math.floor(math.log10(centre) + 1e-9)
    mantissa = centre / 10.0**decade
    best = min(NOMINAL + (10.0,), key=lambda m: abs(math.log(m / mantissa)))
    return round(best * 10.0**decade, 6)


def hz(values: Sequence[float]) -> str:
    """Band centres (Hz) as their nominal labels, ``"8, 10 Hz"``; ``"no"`` for none."""
    return ", ".join(f"{nominal(v):g}" for v in values) + " Hz" if values else "no"


def factor(f: float) -> str:
    """A sweep factor as written in the report: 1/6, 1/3, 1/2, 1, 2."""
    return f"1/{round(1 / f)}" if f < 1 and abs(1 / f - round(1 / f)) < 1e-9 else f"{f:g}"
