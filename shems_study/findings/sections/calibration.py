"""Can the paper's Table 3 be reproduced? Issue 18's calibration, from its committed snapshot.

The numbers are those of ``docs/findings/calibration.json`` (``launch_scripts/calibrate.sh`` writes them: the
calibration takes ~30 min, so the findings report reads its snapshot instead of rerunning it); the text is
formatted by :mod:`shems_study.calibration_report`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from ...calibration_report import SNAPSHOT, section


def compute(inputs: Any) -> dict[str, Any]:
    """The calibration snapshot without the optimiser histories (empty when no snapshot is committed)."""
    if not SNAPSHOT.exists():
        return {}
    record = json.loads(SNAPSHOT.read_text(encoding="utf-8"))
    for fit in record.get("fits", []):
        fit.pop("history", None)
    record.get("best", {}).pop("history", None)
    return record


def text(numbers: Mapping[str, Any]) -> list[str]:
    """The section, or a line saying how to make it when there is no snapshot."""
    record = numbers.get("calibration") or {}
    if not record:
        return [
            "## Can the paper's Table 3 be reproduced?",
            "",
            "No calibration snapshot (`docs/findings/calibration.json`): `launch_scripts/calibrate.sh` makes it.",
        ]
    lines = section(record)
    while lines and not lines[-1]:
        lines.pop()
    return lines
