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
import dataclasses
import math
import re
import reprlib
from collections.abc import Mapping
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any, Protocol

import yaml

from shems_msgs_py.files import read_input

#: Geometric mean of the ISO 8608 displacement PSD Gd(n0) per road class, m^3 (n0 = 0.1 cycle/m).
ISO8608_CLASS_GD: dict[str, float] = {c: 16e-6 * 4**i for i, c in enumerate("ABCDEFGH")}


class ParameterError(ValueError):
    """An invalid parameter set; the message names the offending field."""


#: Largest parameter file read, bytes. The shipped defaults are 4 kB and a complete parameter set with
#: comments stays below 20 kB; 1 MiB is 50x that and bounds the parser's time and memory before it starts.
MAX_FILE_BYTES = 1024**2
#: Deepest nesting of a document (collections inside collections). The schema has three levels (group,
#: field, list); 32 is far above it and far below the recursion limit that PyYAML's recursive composer
#: hits otherwise (a RecursionError at ~1000 levels of ``[[[...]]]``).
MAX_DEPTH = 32
#: Most nodes of a document with every alias expanded. The defaults have ~90 nodes; 10000 admits any
#: real file and refuses "billion laughs" documents (a few hundred bytes whose aliases expand to 1e9
#: nodes), which would otherwise exhaust memory in any consumer that walks the data.
MAX_NODES = 10_000
#: Largest integer value: a ROS 2 integer parameter is int64, so every parameter set also loads into
#: the plant node (and the seed into ``numpy.random.default_rng``, which refuses negatives).
INT_MAX = 2**63 - 1

_show = reprlib.Repr()
_show.maxstring = _show.maxother = 60  # values quoted in messages: bounded, however large the input


class _Mark(Protocol):
    """A position in a YAML stream, 0-based: ``yaml.Mark`` or its libyaml twin (events may carry either)."""

    line: int
    column: int


def _position(mark: _Mark | None) -> str:
    """``, line L, column C`` (1-based) of ``mark``; empty when the parser gave no position."""
    return f", line {mark.line + 1}, column {mark.column + 1}" if mark else ""


def _where(first: yaml.Node, second: yaml.Node) -> str:
    """``line L`` of ``first``, with its column when ``second`` is on the same line (``{a: 1, a: 2}``)."""
    mark = first.start_mark
    same = mark.line == second.start_mark.line
    return f"line {mark.line + 1}" + (f", column {mark.column + 1}" if same else "")


class _DocumentError(Exception):
    """A parameter document refused while it is composed; ``mark`` is its position."""

    def __init__(self, message: str, mark: _Mark | None) -> None:
        super().__init__(message)
        self.mark = mark


class _CheckedLoader(yaml.SafeLoader):
    """SafeLoader that bounds nesting (:data:`MAX_DEPTH`) and alias expansion (:data:`MAX_NODES`) while
    composing, and refuses duplicate mapping keys naming the key and both lines (PyYAML keeps the last)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0
        self._expanded: dict[str, int] = {}  # anchor -> expanded node count of its (complete) node

    def _count(self, nodes: int, mark: _Mark | None) -> None:
        self._nodes += nodes
        if self._nodes > MAX_NODES:
            raise _DocumentError(f"more than {MAX_NODES} values with aliases expanded (an alias bomb?)", mark)

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node | None:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) and event.anchor is not None:  # the parser always names one
            if event.anchor in self.anchors and event.anchor not in self._expanded:
                raise _DocumentError(f"alias *{event.anchor} refers to a collection that contains it", event.start_mark)
            self._count(self._expanded.get(event.anchor, 0), event.start_mark)
            return super().compose_node(parent, index)
        collection = isinstance(event, yaml.CollectionStartEvent)
        self._depth += collection
        if self._depth > MAX_DEPTH:
            raise _DocumentError(f"collections nested deeper than {MAX_DEPTH} levels", event.start_mark)
        before = self._nodes
        self._count(1, event.start_mark)
        node = super().compose_node(parent, index)
        if event.anchor is not None:
            self._expanded[event.anchor] = self._nodes - before
        self._depth -= collection
        return node

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, yaml.Node] = {}  # key -> its key node (a node built twice, through an alias, is no duplicate)
        merge: yaml.Node | None = None
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                if merge is not None and merge is not key_node:
                    raise _DocumentError(
                        f"a second merge key << (first at {_where(merge, key_node)})", key_node.start_mark
                    )
                merge = key_node
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.setdefault(key, key_node)
            except TypeError:  # unhashable: the base class names it
                continue
            if first is not key_node:
                raise _DocumentError(
                    f"duplicate key {_show.repr(key)} (first at {_where(first, key_node)})", key_node.start_mark
                )
        return super().construct_mapping(node, deep=deep)


# YAML 1.1 (PyYAML) reads 1e-3 and 1.0e300 as strings: its floats need a dot and a signed exponent. Every
# other YAML and JSON tool, and YAML 1.2, reads them as numbers; so does this loader (dot optional, sign
# optional once there is an exponent), so that ``z_scale: 1e-3`` is a number and not a type error.
_CheckedLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"), list("-+0123456789")
)


def read_yaml(path: str | Path) -> Any:
    """The YAML document of the file ``path``, checked at the edge; ParameterError naming file and position.

    Refused: a file that cannot be read, is not a regular file (a FIFO, socket or device: checked before it
    is opened) or exceeds :data:`MAX_FILE_BYTES` (checked before reading), text that is not UTF-8,
    invalid YAML, nesting beyond :data:`MAX_DEPTH`, more than :data:`MAX_NODES` values with aliases expanded,
    duplicate mapping keys, and tags outside YAML's safe schema.
    """
    try:
        data = read_input(path, MAX_FILE_BYTES)  # a FIFO or device refused before it is opened
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read parameter file ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ParameterError(f"{path}: larger than the limit of {MAX_FILE_BYTES} bytes for a parameter file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ParameterError(
            f"{path}: not UTF-8 text (byte {data[exc.start]:#04x} at offset {exc.start}); a parameter file is YAML"
        ) from None
    loader = None
    try:
        loader = _CheckedLoader(text)  # its reader refuses control characters at once
        return loader.get_single_data()
    except _DocumentError as exc:
        raise ParameterError(f"{path}{_position(exc.mark)}: {exc}") from None
    except yaml.MarkedYAMLError as exc:
        where = _position(exc.problem_mark or exc.context_mark)
        raise ParameterError(
            f"{path}{where}: not valid YAML ({exc.context + ', ' if exc.context else ''}{exc.problem})"
        ) from None
    except yaml.YAMLError as exc:
        raise ParameterError(f"{path}: not valid YAML ({exc})") from None
    except ValueError as exc:  # an integer of more than 4300 digits (Python's int conversion limit)
        raise ParameterError(f"{path}: not a usable YAML value ({exc})") from None
    finally:
        if loader is not None:
            loader.dispose()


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
    l: float  # noqa: E741 (the paper's symbol)  #: m, engine CG to the centre line of cylinders 2 and 3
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
            raise ParameterError(f"{group_field.name}.{sorted(map(_key, unknown))[0]}: unknown parameter")
        groups[group_field.name] = cls(**values)
    params = VehicleParameters(**groups)
    validate(params)
    return params


def validate(p: VehicleParameters) -> None:
    """Raise :class:`ParameterError` naming the first invalid field.

    In this order, so that no check computes with a value an earlier one would refuse: the physical
    envelope of every value, the structure (four mounts, road class and band, damping range, seed),
    the step count and memory of the run, whole numbers of steps, then the dynamics (positive-definite
    matrices, engine held by its mounts, excitation resolved by the step); see
    :mod:`shems_plant.plausibility`.
    """
    from . import plausibility  # imports the model, which imports this module

    plausibility.check_envelope(p)
    m = p.mounts
    if len(m.x) != 4 or len(m.y) != 4:
        raise ParameterError(f"mounts.x, mounts.y: exactly four mounts are modelled, got {len(m.x)} and {len(m.y)}")
    if m.c_semi_max < m.c_semi_min:
        raise ParameterError(f"mounts.c_semi_max: must be >= mounts.c_semi_min ({m.c_semi_min}), got {m.c_semi_max}")
    if p.road.road_class not in ISO8608_CLASS_GD:
        raise ParameterError(f"road.road_class: unknown ISO 8608 class {_show.repr(p.road.road_class)} (A..H)")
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
