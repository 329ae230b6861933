"""What to try next: the commands that take the findings further."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def text(numbers: Mapping[str, Any]) -> list[str]:
    """Three next steps (fixed text: the commands and what they answer)."""
    return [
        "## What to try next",
        "",
        "- `shems-frf --predict --c-semi 0,500,1000,2000 --params my_car.yaml`: with your vehicle data, whether "
        "damping hurts or helps depends on the band table above; a band where it helps is where a law should damp.",
        "- Since at our input scales a fuzzy law acts like its mean damping, its mean c_semi is the first thing to "
        "set: schedule it on the speed (the 'spectral damping effect' column gives its sign per condition), or let a "
        "law damp only the mount motion in the bands where damping helps (wheel hop) rather than by the rule tables; "
        "the skyhook law (`shems-sim --law skyhook`) is a baseline, `shems-study tune` searches a law's settings.",
        "- `shems-study run` with a full grid (road class x speed x rpm) and more seeds where this one-at-a-time "
        "study leaves a verdict open.",
    ]
