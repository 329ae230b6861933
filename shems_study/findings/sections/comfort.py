"""A law that helps everywhere: the ``comfort`` law on test conditions and seeds its tuning never saw
(:mod:`shems_study.comfort_study` runs the test study and formats the section)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from shems_study import comfort_study

from ..numbers import Inputs


def compute(inputs: Inputs) -> dict[str, Any]:
    """The test study's numbers (``numbers["comfort"]``)."""
    return comfort_study.compute(inputs.params, inputs.config.comfort)[0]


def text(numbers: Mapping[str, Any]) -> list[str]:
    """The section's lines, from its numbers."""
    lines = comfort_study.markdown(numbers["comfort"])
    while lines and not lines[-1]:
        lines.pop()
    return lines
