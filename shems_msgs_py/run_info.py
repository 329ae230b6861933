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


def encode_json(obj: dict[str, Any]) -> bytes:
    """A std_msgs/String carrying ``obj`` as JSON (sorted keys, so equal content gives equal bytes)."""
    return encode_string(json.dumps(obj, sort_keys=True))
