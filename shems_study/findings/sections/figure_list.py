"""The closing list of the report's figures."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def text(numbers: Mapping[str, Any]) -> list[str]:
    """One line naming every figure file."""
    return ["Figures: " + ", ".join(f"`{n}`" for n in numbers["figures"]) + "."]
