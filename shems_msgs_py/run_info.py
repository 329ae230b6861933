"""Contents of the run information and status messages (JSON in std_msgs/String)."""

from __future__ import annotations

import json
import platform
from dataclasses import dataclass
from importlib import metadata
from typing import Any

import numpy as np

from .cdr import encode_string
from .values import finite, show


def versions() -> dict[str, str]:
    """Versions of shems and its numerical stack."""
    try:
        shems = metadata.version("shems")
    except metadata.PackageNotFoundError:
        shems = "unknown"
    return {"shems": shems, "numpy": np.__version__, "python": platform.python_version()}


def run_info(parameters: dict[str, Any], law: dict[str, Any], mode: str, **extra: Any) -> dict[str, Any]:
    """The run information: every parameter, the law (name and settings), the mode, versions, and the ``extra``
    fields (e.g. ``plant_start``: how the plant started, :data:`shems_plant.plant.PLANT_START`)."""
    return {
        "parameters": parameters,
        "seed": parameters["simulation"]["seed"],
        "law": law,
        "mode": mode,
        "versions": versions(),
        **extra,
    }


@dataclass(frozen=True)
class RunIdentity:
    """What a node takes from a plant's run_info: the run id, step count, control period (ns) and the mounts'
    damping limits c_semi_min, c_semi_max (N s/m)."""

    run_id: str
    n_steps: int
    period_ns: int
    c_semi_min: float
    c_semi_max: float


#: Bounds of a run_info's step count and control period (ns), as the plant's plausibility check sets them
#: (``MAX_INTEGRATION_STEPS``: a control step is at least one integration step; ``PERIOD``: at most 1 s), so
#: that a stray run_info never sizes a node's per-step ledgers.
MAX_RUN_STEPS = 100_000_000
MAX_PERIOD_NS = 1_000_000_000


def parse_run_info(document: object) -> RunIdentity:
    """The identity of a run_info document as the plant writes it (:func:`run_info` with ``run_id``, ``n_steps``,
    ``period_ns``), checked as a whole: only a complete, valid one may set a node's run, so a stray or fuzzed
    String on the run_info topic never does.

    Raises:
        ValueError: the document is not such a run_info (the message names the field).
    """
    if not isinstance(document, dict):
        raise ValueError(f"a JSON {type(document).__name__}, expected an object")
    missing = [k for k in ("run_id", "mode", "n_steps", "period_ns", "parameters", "law", "node") if k not in document]
    if missing:
        raise ValueError(f"no {', '.join(missing)}: not a plant's run_info")
    run_id, mode = document["run_id"], document["mode"]
    if not isinstance(run_id, str) or not run_id:
        raise ValueError(f"run_id {run_id!r}: not a run id")
    if mode not in ("lockstep", "realtime"):
        raise ValueError(f"mode {mode!r}: neither lockstep nor realtime")
    for key, limit in (("n_steps", MAX_RUN_STEPS), ("period_ns", MAX_PERIOD_NS)):
        value = document[key]
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= limit:
            raise ValueError(f"{key} {value!r}: not an integer in 1 .. {limit}")
    law = document["law"]
    if not isinstance(law, dict) or not isinstance(law.get("name"), str):
        raise ValueError(f"law {law!r}: not a law (object with a name)")
    parameters = document["parameters"]
    mounts = parameters.get("mounts") if isinstance(parameters, dict) else None
    if not isinstance(mounts, dict):
        raise ValueError("parameters.mounts: missing or not an object")
    low, high = mounts.get("c_semi_min"), mounts.get("c_semi_max")
    low_n, high_n = finite(low), finite(high)
    if low_n is None or high_n is None or not 0.0 <= low_n <= high_n:
        raise ValueError(f"c_semi_min {show(low)}, c_semi_max {show(high)} N s/m: no damping range")
    return RunIdentity(run_id, document["n_steps"], document["period_ns"], low_n, high_n)


#: The state of the status a recorder writes into its log when it closes without samples that the plant's final
#: status says were published (steps lost by a stalled recorder or a cut link; ``missing``: per topic, how many
#: steps and the first one), so that the log itself carries the loss and analysis marks the run.
RECORDER_LOSS = "recorder_loss"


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
    ``law`` and ``settings``; ``revision`` counts the records of the run, ``reason`` is 'start', 'new run' (a
    controller that outlived a run answers the run ``run_id`` from step 0), 'parameter change' or 'clipped to the
    plant's limits' (with the ``changes``), ``node`` is the controller's fully qualified name."""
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
