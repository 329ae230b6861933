"""Reading numbers out of untrusted data (run information, settings, metrics)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def finite(value: Any) -> float | None:
    """``value`` as a float if it is a finite number (int, float or NumPy floating; not bool), else None
    (missing, a string, a list, NaN, inf, an integer beyond the float range)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        return None
    try:
        number = float(value)
    except OverflowError:  # an int of more than ~309 digits
        return None
    return number if math.isfinite(number) else None


def show(value: Any) -> str:
    """``value`` for a message, at most 40 characters (a field of untrusted data may be of any size)."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
