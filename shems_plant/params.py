"""Typed, validated vehicle and scenario parameters.

The shipped defaults live in ``defaults.yaml`` beside this module, with the reason for every value.
A user file overrides any subset of them; unknown keys, wrong types and physically invalid values
are refused with a :class:`ParameterError` that names the field (``suspension.k_sf``) or the file
position (``p.yaml, line 3``). A file is checked at the edge before and while it is parsed
(:func:`read_yaml`: size, UTF-8, nesting depth, alias expansion, duplicate keys), and a parameter set
for physical plausibility (:mod:`shems_plant.plausibility`) before any matrix is built.
"""

from __future__ import annotations

import copy
import math
import reprlib
from collections.abc import Mapping
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from shems_msgs_py.yaml_file import MAX_DEPTH, MAX_FILE_BYTES, MAX_NODES, ParameterError, read_yaml

from . import plausibility, vehicle
from .vehicle import (
    ISO8608_CLASS_GD,
    TRACK_COHERENCES,
    Body,
    Engine,
    Excitation,
    Geometry,
    Mounts,
    Road,
    Simulation,
    Suspension,
    Tyre,
    Unsprung,
    VehicleData,
)

#: Re-exported: the file reader and its limits live in :mod:`shems_msgs_py.yaml_file`, below every package.
__all__ = [
    "ISO8608_CLASS_GD",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_NODES",
    "TRACK_COHERENCES",
    "Body",
    "Engine",
    "Excitation",
    "Geometry",
    "Mounts",
    "ParameterError",
    "Road",
    "Simulation",
    "Suspension",
    "Tyre",
    "Unsprung",
    "VehicleData",
    "VehicleParameters",
    "read_yaml",
]

#: Largest integer value: a ROS 2 integer parameter is int64, so every parameter set also loads into
#: the plant node (and the seed into ``numpy.random.default_rng``, which refuses negatives).
INT_MAX = 2**63 - 1

_show = reprlib.Repr()
_show.maxstring = _show.maxother = 60  # values quoted in messages: bounded, however large the input


@dataclass(frozen=True)
class VehicleParameters(VehicleData):
    """A validated parameter set: every group checked by :func:`validate` when it was built."""

    def replace(self, **groups: Mapping[str, Any]) -> VehicleParameters:
        """A validated copy with some values changed: ``p.replace(simulation={"duration": 2.0})``."""
        return from_dict(_merge(self.to_dict(), groups))


def _key(key: Any) -> str:
    """A mapping key as it appears in a field name (quoted and bounded unless a short string)."""
    return key if isinstance(key, str) and len(key) <= 60 else _show.repr(key)


def _merge(base: dict, override: Mapping[str, Any] | None, path: str = "") -> dict:
    """Deep-merge ``override`` into a copy of ``base``; keys unknown to ``base`` are refused.

    None (an empty YAML document or a group whose lines are all commented out) overrides nothing.
    """
    out = copy.deepcopy(base)
    if override is None:
        return out
    if not isinstance(override, Mapping):
        what = path or "parameters: the top level"
        raise ParameterError(
            f"{what}: expected a mapping (of {', '.join(base)}), got {type(override).__name__} {_show.repr(override)}"
        )
    for key, value in override.items():
        where = f"{path}.{_key(key)}" if path else _key(key)
        if key not in out:
            raise ParameterError(f"{where}: unknown parameter (known: {', '.join(sorted(out))})")
        if isinstance(out[key], dict):
            out[key] = _merge(out[key], value, where)
        else:
            out[key] = value
    return out


def _convert(group: str, name: str, annotation: str, value: Any) -> Any:
    where = f"{group}.{name}"
    if annotation == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"{where}: expected a number, got {_show.repr(value)}")
        try:
            value = float(value)
        except OverflowError:  # an integer beyond float64
            raise ParameterError(f"{where}: {_show.repr(value)} is beyond the float64 range") from None
        if not math.isfinite(value):
            raise ParameterError(f"{where}: must be finite, got {value!r}")
        return value
    if annotation == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(f"{where}: expected an integer, got {_show.repr(value)}")
        if abs(value) > INT_MAX:
            raise ParameterError(f"{where}: {_show.repr(value)} is beyond the int64 range of a ROS parameter")
        return value
    if annotation == "str":
        if not isinstance(value, str):
            raise ParameterError(f"{where}: expected a string, got {_show.repr(value)}")
        return value
    # tuple[float, ...]
    if not isinstance(value, (list, tuple)):
        raise ParameterError(f"{where}: expected a list of numbers, got {_show.repr(value)}")
    return tuple(_convert(group, f"{name}[{i}]", "float", v) for i, v in enumerate(value))


def from_dict(data: Mapping[str, Any]) -> VehicleParameters:
    """Build and validate a complete parameter set from a nested mapping."""
    if not isinstance(data, Mapping):
        raise ParameterError(f"parameters: expected a mapping of groups, got {type(data).__name__}")
    groups = {}
    for group_field in fields(VehicleParameters):
        cls = group_field.type if isinstance(group_field.type, type) else getattr(vehicle, group_field.type)
        raw = data.get(group_field.name)
        if not isinstance(raw, Mapping):
            raise ParameterError(f"{group_field.name}: missing or not a mapping")
        values = {}
        for f in fields(cls):
            if f.name not in raw:
                raise ParameterError(f"{group_field.name}.{f.name}: missing")
            values[f.name] = _convert(group_field.name, f.name, str(f.type), raw[f.name])
        unknown = set(raw) - {f.name for f in fields(cls)}
        if unknown:
            raise ParameterError(f"{group_field.name}.{sorted(map(_key, unknown))[0]}: unknown parameter")
        groups[group_field.name] = cls(**values)
    params = VehicleParameters(**groups)
    validate(params)
    return params


def validate(p: VehicleData) -> None:
    """Raise :class:`ParameterError` naming the first invalid field.

    In this order, so that no check computes with a value an earlier one would refuse: the physical
    envelope of every value, the structure (four mounts, road class and band, damping range, seed),
    the step count and memory of the run, whole numbers of steps, then the dynamics (positive-definite
    matrices, engine held by its mounts, excitation resolved by the step); see
    :mod:`shems_plant.plausibility`.
    """
    plausibility.check_envelope(p)
    m = p.mounts
    if len(m.x) != 4 or len(m.y) != 4:
        raise ParameterError(f"mounts.x, mounts.y: exactly four mounts are modelled, got {len(m.x)} and {len(m.y)}")
    if m.c_semi_max < m.c_semi_min:
        raise ParameterError(f"mounts.c_semi_max: must be >= mounts.c_semi_min ({m.c_semi_min}), got {m.c_semi_max}")
    if p.road.road_class not in ISO8608_CLASS_GD:
        raise ParameterError(f"road.road_class: unknown ISO 8608 class {_show.repr(p.road.road_class)} (A..H)")
    if p.road.track_coherence not in TRACK_COHERENCES:
        raise ParameterError(
            f"road.track_coherence: unknown {_show.repr(p.road.track_coherence)} (choose from "
            f"{', '.join(TRACK_COHERENCES)})"
        )
    if p.road.n_max <= p.road.n_min:
        raise ParameterError(f"road.n_max: must be > road.n_min ({p.road.n_min}), got {p.road.n_max}")
    if not 1 <= p.road.n_harmonics <= plausibility.MAX_HARMONICS:
        raise ParameterError(
            f"road.n_harmonics: must be 1 .. {plausibility.MAX_HARMONICS} (see shems_plant/plausibility.py), "
            f"got {p.road.n_harmonics}"
        )
    s = p.simulation
    if s.seed < 0:
        raise ParameterError(f"simulation.seed: must be >= 0 (numpy's default_rng), got {s.seed}")
    plausibility.check_resources(p)
    ratio = s.control_period / s.step
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ParameterError(
            f"simulation.step: {s.step} s does not divide simulation.control_period {s.control_period} s"
        )
    if s.n_steps < 1 or abs(s.duration / s.control_period - s.n_steps) > 1e-6:
        raise ParameterError(
            f"simulation.duration: {s.duration} s is not a whole number of control periods ({s.control_period} s)"
        )
    plausibility.check_dynamics(p)


def default_dict() -> dict[str, dict[str, Any]]:
    """The shipped defaults as a nested dict."""
    text = resources.files("shems_plant").joinpath("defaults.yaml").read_text()
    return yaml.safe_load(text)


def defaults() -> VehicleParameters:
    """The shipped default parameter set."""
    return from_dict(default_dict())


def from_document(document: Any, overrides: Mapping[str, Any] | None = None) -> VehicleParameters:
    """Defaults, overridden by a parsed document (any subset of the groups, None: none) and ``overrides``."""
    return from_dict(_merge(_merge(default_dict(), document), overrides))


def load(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> VehicleParameters:
    """Defaults, overridden by a YAML file (any subset of the groups) and then by ``overrides``."""
    return from_document(read_yaml(path) if path is not None else None, overrides)


def flatten(data: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """``{"body": {"m_b": 1}}`` -> ``{"body.m_b": 1}`` (ROS parameter names)."""
    return {f"{g}.{k}": v for g, group in data.items() for k, v in group.items()}


def unflatten(flat: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Inverse of :func:`flatten`."""
    out: dict[str, dict[str, Any]] = {}
    for key, value in flat.items():
        group, _, name = key.partition(".")
        out.setdefault(group, {})[name] = value
    return out
