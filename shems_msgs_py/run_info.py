"""Contents of the run information and status messages (JSON in std_msgs/String)."""

from __future__ import annotations

import json
import platform
from importlib import metadata
from typing import Any

import numpy as np

from .cdr import encode_string


def versions() -> dict[str, str]:
    """Versions of shems and its numerical stack."""
    try:
        shems = metadata.version("shems")
    except metadata.PackageNotFoundError:
        shems = "unknown"
    return {"shems": shems, "numpy": np.__version__, "python": platform.python_version()}


def run_info(parameters: dict[str, Any], law: dict[str, Any], mode: str, **extra: Any) -> dict[str, Any]:
    """The run information: every parameter, the law (name and settings), the mode, versions."""
    return {
        "parameters": parameters,
        "seed": parameters["simulation"]["seed"],
        "law": law,
        "mode": mode,
        "versions": versions(),
        **extra,
    }


def status(state: str, step: int, counters: dict[str, int], **extra: Any) -> dict[str, Any]:
    """A lifecycle status: ``state`` is running, finished or failed."""
    return {"state": state, "step": step, "counters": dict(counters), **extra}


def law_record(
    law: str,
    settings: dict[str, Any],
    from_step: int,
    revision: int,
    reason: str,
    changes: dict[str, Any],
    node: str,
    run_id: str | None,
) -> dict[str, Any]:
    """The law record (``/shems/law``): every command answering a step >= ``from_step`` is computed with law
    ``law`` and ``settings``; ``revision`` counts the records of the run, ``reason`` is 'start' or
    'parameter change' (with the ``changes``), ``node`` is the controller's fully qualified name."""
    return {
        "law": law,
        "settings": settings,
        "from_step": from_step,
        "revision": revision,
        "reason": reason,
        "changes": changes,
        "node": node,
        "run_id": run_id,
    }


def encode_json(obj: dict[str, Any]) -> bytes:
    """A std_msgs/String carrying ``obj`` as JSON (sorted keys, so equal content gives equal bytes)."""
    return encode_string(json.dumps(obj, sort_keys=True))
