"""FINDINGS.md from the report's numbers: the sections of :data:`sections.SECTIONS`, in order, a blank line
between two."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .sections import SECTIONS


def markdown(numbers: Mapping[str, Any]) -> str:
    """The report's Markdown text; ``numbers`` as ``findings.json`` holds them."""
    lines: list[str] = []
    for section in SECTIONS:
        lines += [*([""] if lines else []), *section.text(numbers)]
    return "\n".join(lines) + "\n"
