"""Typed, validated vehicle and scenario parameters.

The shipped defaults live in ``defaults.yaml`` beside this module, with the reason for every value.
A user file overrides any subset of them; unknown keys, wrong types and physically invalid values
are refused with a :class:`ParameterError` that names the field (``suspension.k_sf``).
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import yaml

#: Geometric mean of the ISO 8608 displacement PSD Gd(n0) per road class, m^3 (n0 = 0.1 cycle/m).
ISO8608_CLASS_GD: dict[str, float] = {
    c: 16e-6 * 4**i for i, c in enumerate("ABCDEFGH")
}


class ParameterError(ValueError):
    """An invalid parameter set; the message names the offending field."""


@dataclass(frozen=True)
class Body:
    m_b: float  #: kg, sprung mass without engine
    I_by: float  #: kg m^2, pitch inertia
    I_bx: float  #: kg m^2, roll inertia


@dataclass(frozen=True)
class Geometry:
    a: float  #: m, CG to front axle
    b: float  #: m, CG to rear axle
    B_f: float  #: m, front track
    B_r: float  #: m, rear track


@dataclass(frozen=True)
class Unsprung:
    m_f: float  #: kg per front corner
    m_r: float  #: kg per rear corner


@dataclass(frozen=True)
class Suspension:
    k_sf: float  #: N/m, front spring per corner
    k_sr: float  #: N/m, rear spring per corner
    c_sf: float  #: N s/m, front damper per corner
    c_sr: float  #: N s/m, rear damper per corner


@dataclass(frozen=True)
class Tyre:
    k_t: float  #: N/m, radial stiffness per wheel
    c_t: float  #: N s/m, radial damping per wheel


@dataclass(frozen=True)
class Engine:
    m_e: float  #: kg
    I_ey: float  #: kg m^2, pitch
    I_ex: float  #: kg m^2, roll
    x: float  #: m, engine CG from body CG, forward
    y: float  #: m, engine CG from body CG, left


@dataclass(frozen=True)
class Mounts:
    x: tuple[float, ...]  #: m, mount positions from the engine CG, forward
    y: tuple[float, ...]  #: m, mount positions from the engine CG, left
    k_en: float  #: N/m per mount
    c_en: float  #: N s/m per mount (passive part)
    c_semi_min: float  #: N s/m
    c_semi_max: float  #: N s/m


@dataclass(frozen=True)
class Excitation:
    m_c: float  #: kg, reciprocating mass per piston
    r: float  #: m, crank radius
    lam: float  #: crank radius over connecting-rod length
    l: float  #: m, engine CG to the centre line of cylinders 2 and 3
    M_e: float  #: N m, mean torque
    rpm: float  #: 1/min, crank speed


@dataclass(frozen=True)
class Road:
    road_class: str  #: ISO 8608 class A..H
    n0: float  #: cycle/m
    w: float  #: waviness exponent
    n_min: float  #: cycle/m
    n_max: float  #: cycle/m
    n_harmonics: int  #: intervals N of eq. (12)
    speed_kmh: float  #: km/h

    @property
    def speed(self) -> float:
        """Vehicle speed, m/s."""
        return self.speed_kmh / 3.6

    @property
    def Gd_n0(self) -> float:
        """ISO 8608 PSD at n0, m^3."""
        return ISO8608_CLASS_GD[self.road_class]


@dataclass(frozen=True)
class Simulation:
    control_period: float  #: s
    step: float  #: s, integration step
    duration: float  #: s
    seed: int

    @property
    def substeps(self) -> int:
        """Integration steps per control period."""
        return round(self.control_period / self.step)

    @property
    def n_steps(self) -> int:
        """Number of control periods in the run."""
        return round(self.duration / self.control_period)


@dataclass(frozen=True)
class VehicleParameters:
    body: Body
    geometry: Geometry
    unsprung: Unsprung
    suspension: Suspension
    tyre: Tyre
    engine: Engine
    mounts: Mounts
    excitation: Excitation
    road: Road
    simulation: Simulation

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Nested plain dict (YAML/JSON-ready, tuples as lists)."""
        out = dataclasses.asdict(self)
        out["mounts"]["x"] = list(out["mounts"]["x"])
        out["mounts"]["y"] = list(out["mounts"]["y"])
        return out

    def replace(self, **groups: Mapping[str, Any]) -> "VehicleParameters":
        """A validated copy with some values changed: ``p.replace(simulation={"duration": 2.0})``."""
        return from_dict(_merge(self.to_dict(), groups))


_POSITIVE = {
    "body": ("m_b", "I_by", "I_bx"),
    "geometry": ("a", "b", "B_f", "B_r"),
    "unsprung": ("m_f", "m_r"),
    "suspension": ("k_sf", "k_sr"),
    "tyre": ("k_t",),
    "engine": ("m_e", "I_ey", "I_ex"),
    "mounts": ("k_en",),
    "excitation": ("m_c", "r", "lam", "rpm"),
    "road": ("n0", "w", "n_min", "n_max", "n_harmonics", "speed_kmh"),
    "simulation": ("control_period", "step", "duration"),
}
_NON_NEGATIVE = {
    "suspension": ("c_sf", "c_sr"),
    "tyre": ("c_t",),
    "mounts": ("c_en", "c_semi_min"),
}


def _merge(base: dict, override: Mapping[str, Any], path: str = "") -> dict:
    """Deep-merge ``override`` into a copy of ``base``; keys unknown to ``base`` are refused."""
    out = copy.deepcopy(base)
    if not isinstance(override, Mapping):
        raise ParameterError(f"{path or 'parameters'}: expected a mapping, got {type(override).__name__}")
    for key, value in override.items():
        where = f"{path}.{key}" if path else str(key)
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
            raise ParameterError(f"{where}: expected a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ParameterError(f"{where}: must be finite, got {value!r}")
        return value
    if annotation == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(f"{where}: expected an integer, got {value!r}")
        return value
    if annotation == "str":
        if not isinstance(value, str):
            raise ParameterError(f"{where}: expected a string, got {value!r}")
        return value
    # tuple[float, ...]
    if not isinstance(value, (list, tuple)):
        raise ParameterError(f"{where}: expected a list of numbers, got {value!r}")
    return tuple(_convert(group, f"{name}[{i}]", "float", v) for i, v in enumerate(value))


def from_dict(data: Mapping[str, Any]) -> VehicleParameters:
    """Build and validate a complete parameter set from a nested mapping."""
    groups = {}
    for group_field in fields(VehicleParameters):
        cls = group_field.type if isinstance(group_field.type, type) else globals()[group_field.type]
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
            raise ParameterError(f"{group_field.name}.{sorted(unknown)[0]}: unknown parameter")
        groups[group_field.name] = cls(**values)
    params = VehicleParameters(**groups)
    validate(params)
    return params


def validate(p: VehicleParameters) -> None:
    """Raise :class:`ParameterError` naming the first physically invalid field."""
    for group, names in _POSITIVE.items():
        for name in names:
            if getattr(getattr(p, group), name) <= 0:
                raise ParameterError(f"{group}.{name}: must be > 0, got {getattr(getattr(p, group), name)!r}")
    for group, names in _NON_NEGATIVE.items():
        for name in names:
            if getattr(getattr(p, group), name) < 0:
                raise ParameterError(f"{group}.{name}: must be >= 0, got {getattr(getattr(p, group), name)!r}")
    m = p.mounts
    if len(m.x) != 4 or len(m.y) != 4:
        raise ParameterError(f"mounts.x, mounts.y: exactly four mounts are modelled, got {len(m.x)} and {len(m.y)}")
    if m.c_semi_max < m.c_semi_min:
        raise ParameterError(
            f"mounts.c_semi_max: must be >= mounts.c_semi_min ({m.c_semi_min}), got {m.c_semi_max}"
        )
    if p.road.road_class not in ISO8608_CLASS_GD:
        raise ParameterError(f"road.road_class: unknown ISO 8608 class {p.road.road_class!r} (A..H)")
    if p.road.n_max <= p.road.n_min:
        raise ParameterError(f"road.n_max: must be > road.n_min ({p.road.n_min}), got {p.road.n_max}")
    s = p.simulation
    ratio = s.control_period / s.step
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ParameterError(
            f"simulation.step: {s.step} s does not divide simulation.control_period {s.control_period} s"
        )
    if s.n_steps < 1 or abs(s.duration / s.control_period - s.n_steps) > 1e-6:
        raise ParameterError(
            f"simulation.duration: {s.duration} s is not a whole number of control periods ({s.control_period} s)"
        )


def default_dict() -> dict[str, dict[str, Any]]:
    """The shipped defaults as a nested dict."""
    text = resources.files("shems_plant").joinpath("defaults.yaml").read_text()
    return yaml.safe_load(text)


def defaults() -> VehicleParameters:
    """The shipped default parameter set."""
    return from_dict(default_dict())


def load(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> VehicleParameters:
    """Defaults, overridden by a YAML file (any subset of the groups) and then by ``overrides``."""
    data = default_dict()
    if path is not None:
        try:
            text = Path(path).read_text()
        except OSError as exc:
            raise ParameterError(f"{path}: cannot read parameter file ({exc.strerror})") from None
        try:
            user = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ParameterError(f"{path}: not valid YAML ({exc})") from None
        if user is not None:
            data = _merge(data, user)
    if overrides:
        data = _merge(data, overrides)
    return from_dict(data)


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
