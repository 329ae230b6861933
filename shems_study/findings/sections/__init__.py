"""The sections of FINDINGS.md, one module each, in the report's order (:data:`SECTIONS`).

A section module has ``text(numbers) -> list[str]``: its Markdown lines (heading first, no trailing blank line)
formatted from the report's numbers. A section that needs numbers of its own also has
``compute(inputs: shems_study.findings.numbers.Inputs) -> dict``: the report stores what it returns as
``numbers[NAME]`` (NAME: the module's name) before any text is written, so it is in ``findings.json`` too.
Adding a section: one module here and one line in :data:`SECTIONS`.
"""

from __future__ import annotations

from types import ModuleType

from . import (
    bands,
    calibration,
    comfort,
    diagnostics,
    figure_list,
    header,
    limits,
    main_finding,
    method,
    next_steps,
    scales,
    spectral,
    study,
    summary,
    table3,
)

#: The report's sections, in order.
SECTIONS: tuple[ModuleType, ...] = (
    header,
    summary,
    main_finding,
    method,
    table3,
    spectral,
    bands,
    diagnostics,
    study,
    scales,
    comfort,
    limits,
    calibration,
    next_steps,
    figure_list,
)


def name(section: ModuleType) -> str:
    """A section's name: its module's, the key of its own numbers."""
    return section.__name__.rsplit(".", 1)[-1]
