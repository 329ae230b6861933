"""Study specification: axes over vehicle parameters and law settings, laws, seeds, explicit cases.

A study is the full grid (Cartesian product) of its axes x laws x seeds, plus an explicit list of
cases. An axis is any parameter of ``shems_plant/defaults.yaml`` by its dotted name, as on the plant
node (``road.speed_kmh``), or a law setting ``law.NAME`` (``law.z_scale``, ``law.c_max``).

A law-setting axis applies to the laws that have that setting (``law.z_scale`` to fuzzy3 and fuzzy9,
not to passive): a law without it runs once per combination of the other axes, and its label of that
axis is empty. Running passive once per z_scale value would repeat identical simulations; sharing
the one run keeps every comparison paired (the summary pairs it with each value). ``law.c_min`` and
``law.c_max`` apply to every law and must lie within the vehicle's ``mounts.c_semi_min`` ..
``mounts.c_semi_max``.

An explicit case is a mapping of axis keys to values, optionally with ``law`` and ``seed``; where
those two are absent the case runs for every law and seed of the study. Keys that an explicit case
sets become columns of the results too.

YAML layout (every key optional except that the study must have at least one case)::

    params: vehicle.yaml           # parameter file over the shipped defaults (as shems-sim --params)
    base: {road.rpm: 2000}         # dotted overrides for every case (nested groups work too)
    duration: 10                   # simulated seconds per case (simulation.duration)
    laws: [passive, fuzzy3, fuzzy9]
    seeds: 1-8                     # "1-8", "1,3,5-7", a list or one integer
    grid:
      road.road_class: [A, B, C, D]
      road.speed_kmh: [40, 60, 76.6, 100]
    cases:
      - {road.road_class: E, law: fuzzy9, seed: 3}

Every case is checked before anything runs (:class:`SpecError` names the key). Each case has a
stable id: the hash of its canonical content (every parameter, the law and every resolved setting),
so that two spellings of one case share an id; resume and de-duplication use it.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shems_controller.laws import DampingLaw, LawError, Setting, law_class, law_names, law_settings, make_law
from shems_msgs_py.values import show
from shems_plant.params import (
    ParameterError,
    VehicleParameters,
    default_dict,
    flatten,
    from_dict,
    load,
    read_yaml,
    unflatten,
)

from .engine import Case

#: Prefix of a law-setting axis.
LAW_PREFIX = "law."
#: The seed is its own axis (``seeds``), not ``simulation.seed``.
SEED_KEY = "simulation.seed"
#: Columns of the case identity in the results (before the axes).
LAW_COLUMN, SEED_COLUMN = "law", "seed"


#: Most cases of one study. :func:`expand` builds and checks every case before anything runs (0.9 ms CPU and
#: ~2.6 kB each, measured on 2000 cases), so 1e5 cases take ~1.5 min and ~0.3 GB up front, and their runs
#: (a 10 s case is ~0.1 CPU s or more) hours; a larger sweep is a mistyped range (``--seeds 1-1000000000``),
#: refused before any list of it is built.
MAX_CASES = 100_000


class SpecError(ValueError):
    """An invalid study specification; the message starts with the offending key."""


@dataclass(frozen=True)
class StudyCase:
    """One case of a study: its id and what the engine runs."""

    case_id: str  #: 16 hex digits of the SHA-256 of the canonical content
    case: Case


@dataclass(frozen=True)
class StudySpec:
    """A parsed study (values not yet checked against the parameters; :func:`expand` does that).

    Attributes:
        grid: axis key -> values, in the order given (the first axis varies slowest).
        cases: explicit cases (key -> value, optionally ``law`` and ``seed``).
        laws: law names.
        seeds: road seeds.
        base: dotted overrides applied to every case.
        params_file: parameter file over the shipped defaults (as ``shems-sim --params``), or None.
    """

    grid: dict[str, tuple[Any, ...]] = field(default_factory=dict)
    cases: tuple[dict[str, Any], ...] = ()
    laws: tuple[str, ...] = ("passive", "fuzzy3", "fuzzy9")
    seeds: tuple[int, ...] = (1,)
    base: dict[str, Any] = field(default_factory=dict)
    params_file: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """A plain mapping that :func:`from_mapping` reads back (for study.json)."""
        return {
            "params": self.params_file,
            "base": dict(self.base),
            "laws": list(self.laws),
            "seeds": list(self.seeds),
            "grid": {k: list(v) for k, v in self.grid.items()},
            "cases": [dict(c) for c in self.cases],
        }

    @property
    def axes(self) -> tuple[str, ...]:
        """The varied keys (result columns): the grid's, then the other keys of explicit cases."""
        keys = list(self.grid)
        for case in self.cases:
            keys += [k for k in case if k not in keys and k not in (LAW_COLUMN, SEED_COLUMN)]
        return tuple(keys)


def parse_seeds(text: Any, key: str = "seeds") -> tuple[int, ...]:
    """Seeds from ``"1-8"``, ``"1,3,5-7"``, a list of integers or one integer; SpecError naming ``key``, and
    for more than MAX_CASES seeds, counted before a range is expanded."""
    if isinstance(text, bool):
        raise SpecError(f"{key}: expected seeds such as 1-8 or 1,3,5, got {text!r}")
    if isinstance(text, int):
        parts: list[Any] = [text]
    elif isinstance(text, (list, tuple)):
        parts = list(text)
    elif isinstance(text, str):
        parts = [p.strip() for p in text.split(",")]
    else:
        raise SpecError(f"{key}: expected seeds such as 1-8 or 1,3,5, got {text!r}")
    seeds: list[int] = []
    for part in parts:
        if isinstance(part, bool) or not isinstance(part, (int, str)):
            raise SpecError(f"{key}: {part!r} is not a seed (non-negative integer)")
        if isinstance(part, int):
            lo = hi = part
        else:
            lo_text, dash, hi_text = part.partition("-")
            try:
                lo = int(lo_text)
                hi = int(hi_text) if dash else lo
            except ValueError:
                raise SpecError(f"{key}: {part!r} is not a seed or a range LO-HI of seeds") from None
            if hi < lo:
                raise SpecError(f"{key}: empty seed range {part!r} (LO-HI needs LO <= HI)")
        if lo < 0:
            raise SpecError(f"{key}: seeds must be non-negative, got {lo}")
        if len(seeds) + hi - lo + 1 > MAX_CASES:
            raise SpecError(f"{key}: more than {MAX_CASES} seeds (the case limit of a study) in {show(text)}")
        seeds += range(lo, hi + 1)
    if not seeds:
        raise SpecError(f"{key}: no seeds")
    if len(set(seeds)) != len(seeds):
        raise SpecError(f"{key}: a seed is given twice in {text!r}")
    return tuple(seeds)


def parse_laws(text: Any, key: str = "laws") -> tuple[str, ...]:
    """Law names from ``"passive,fuzzy9"`` or a list; SpecError naming an unknown law."""
    names = [n.strip() for n in text.split(",")] if isinstance(text, str) else text
    if not isinstance(names, (list, tuple)) or not names:
        raise SpecError(f"{key}: expected a list of laws ({', '.join(law_names())}), got {text!r}")
    for name in names:
        if not isinstance(name, str):
            raise SpecError(f"{key}: expected a law name ({', '.join(law_names())}), got {show(name)}")
        try:
            law_class(name)
        except LawError as exc:
            raise SpecError(f"{key}: {exc}") from None
    if len(set(names)) != len(names):
        raise SpecError(f"{key}: a law is given twice in {text!r}")
    return tuple(names)


@functools.cache
def _known_parameters() -> dict[str, Any]:
    """The dotted parameter names and default values (read once: every axis value is coerced by it)."""
    return flatten(default_dict())


def law_setting(key: str, laws: Sequence[str]) -> Setting:
    """The setting ``law.NAME`` of the first of ``laws`` that has it; SpecError if none has it."""
    name = key[len(LAW_PREFIX) :]
    for law in laws:
        for s in law_settings(law):
            if s.name == name:
                return s
    raise SpecError(f"{key}: no law of the study ({', '.join(laws)}) has a setting {name!r}")


def coerce(key: str, value: Any, laws: Sequence[str]) -> Any:
    """``value`` of axis ``key`` converted to the key's type (command-line text included).

    Numbers given as text (``"1e-3"``, which YAML 1.1 reads as a string) are parsed; the value's range
    is checked later, on the whole case. SpecError names the key.
    """
    if key.startswith(LAW_PREFIX):
        kind = law_setting(key, laws).kind
    else:
        known = _known_parameters()
        if key == SEED_KEY:
            raise SpecError(f"{key}: the seed is its own axis: use seeds (--seeds 1-8), not {key}")
        if key not in known:
            raise SpecError(
                f"{key}: unknown parameter (a dotted name of shems_plant/defaults.yaml, "
                f"e.g. road.speed_kmh, or a law setting law.NAME)"
            )
        kind = type(known[key])
    if isinstance(value, str) and kind in (int, float):
        try:
            return kind(value)
        except ValueError:
            raise SpecError(f"{key}: expected {'an integer' if kind is int else 'a number'}, got {value!r}") from None
    if isinstance(value, str) and kind is bool:
        if value.lower() not in ("true", "false"):
            raise SpecError(f"{key}: expected true or false, got {value!r}")
        return value.lower() == "true"
    if kind is list and isinstance(value, (list, tuple)):
        return list(value)
    return value


def parse_axis(text: str) -> tuple[str, list[str]]:
    """``KEY=V1,V2,...`` (command line) -> (key, value texts); SpecError on an empty axis."""
    key, sep, values = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise SpecError(f"{text}: expected KEY=V1,V2,... (e.g. road.speed_kmh=40,60,100)")
    items = [v.strip() for v in values.split(",")] if values.strip() else []
    if not items or any(not v for v in items):
        raise SpecError(f"{key}: empty axis or empty value in {text!r}")
    return key, items


def _flat_overrides(data: Any, key: str) -> dict[str, Any]:
    """Dotted overrides from a flat or nested mapping."""
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise SpecError(f"{key}: expected a mapping of parameters, got {data!r}")
    out: dict[str, Any] = {}
    for k, v in data.items():
        if isinstance(v, Mapping):
            out.update({f"{k}.{kk}": vv for kk, vv in _flat_overrides(v, f"{key}.{k}").items()})
        else:
            out[str(k)] = v
    return out


def from_mapping(data: Any, where: str = "spec") -> StudySpec:
    """A StudySpec from a parsed YAML/JSON mapping (layout in the module docstring)."""
    if not isinstance(data, Mapping):
        raise SpecError(f"{where}: expected a mapping with grid/cases/laws/seeds, got {type(data).__name__}")
    known = {"params", "base", "duration", "laws", "seeds", "grid", "cases"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise SpecError(f"{unknown[0]}: unknown key of the study file (known: {', '.join(sorted(known))})")
    laws = parse_laws(data["laws"]) if "laws" in data else StudySpec.laws
    seeds = parse_seeds(data["seeds"]) if "seeds" in data else StudySpec.seeds
    base = _flat_overrides(data.get("base"), "base")
    if data.get("duration") is not None:
        base["simulation.duration"] = data["duration"]
    grid_data = data.get("grid") or {}
    if not isinstance(grid_data, Mapping):
        raise SpecError(f"grid: expected a mapping KEY: [values], got {show(grid_data)}")
    grid: dict[str, tuple[Any, ...]] = {}
    for key, values in grid_data.items():
        if not isinstance(values, (list, tuple)):
            values = [values]
        if not values:
            raise SpecError(f"{key}: empty axis")
        grid[str(key)] = tuple(values)
    cases_data = data.get("cases") or []
    if not isinstance(cases_data, (list, tuple)) or not all(isinstance(c, Mapping) for c in cases_data):
        raise SpecError("cases: expected a list of mappings KEY: value")
    for i, case in enumerate(cases_data):
        if not all(isinstance(k, str) for k in case):
            raise SpecError(
                f"cases[{i}]: {show(next(k for k in case if not isinstance(k, str)))} is not a key (a name)"
            )
    params_file = data.get("params")
    if params_file is not None and not isinstance(params_file, str):
        raise SpecError(f"params: expected a file name, got {show(params_file)}")
    return StudySpec(grid, tuple(dict(c) for c in cases_data), laws, seeds, base, params_file)


def load_spec(path: str | Path) -> StudySpec:
    """The study of a YAML file; a relative ``params:`` file is taken relative to the study file.

    The file is read with the parameter files' checks (size, UTF-8, depth, aliases, duplicate keys)."""
    try:
        data = read_yaml(path)
    except ParameterError as exc:
        raise SpecError(f"study file: {exc}") from None
    spec = from_mapping(data, str(path))
    if spec.params_file is not None and not Path(spec.params_file).is_absolute():
        spec = StudySpec(
            spec.grid, spec.cases, spec.laws, spec.seeds, spec.base, str(Path(path).parent / spec.params_file)
        )
    return spec


def case_id(params: VehicleParameters, law: DampingLaw) -> str:
    """Stable id of a case: SHA-256 of every parameter, the law's name and all its resolved settings."""
    content = {"parameters": params.to_dict(), "law": law.name, "settings": law.settings()}
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:16]


def _build(
    spec: StudySpec, values: Mapping[str, Any], law_name: str, seed: int, base_data: dict[str, Any]
) -> tuple[VehicleParameters, DampingLaw]:
    """Parameters and law of one case; SpecError naming the key of an invalid value."""
    flat = {**spec.base, **{k: v for k, v in values.items() if not k.startswith(LAW_PREFIX)}, SEED_KEY: seed}
    settings = {k[len(LAW_PREFIX) :]: v for k, v in values.items() if k.startswith(LAW_PREFIX)}
    applicable = {s.name: s for s in law_settings(law_name)}
    settings = {k: v for k, v in settings.items() if k in applicable}
    try:
        params = from_dict(_merge_flat(base_data, flat))
    except ParameterError as exc:
        raise SpecError(str(exc)) from None
    m = params.mounts
    for name, bound, ok in (("c_min", m.c_semi_min, lambda v, b: v >= b), ("c_max", m.c_semi_max, lambda v, b: v <= b)):
        value = settings.get(name)
        if value is not None and isinstance(value, (int, float)) and not ok(value, bound):
            raise SpecError(
                f"law.{name}: {value} outside the vehicle's damping range "
                f"mounts.c_semi_min..c_semi_max = {m.c_semi_min}..{m.c_semi_max} N s/m"
            )
    for name, value in settings.items():
        try:
            applicable[name].check(law_name, value)
        except LawError as exc:
            raise SpecError(f"law.{name}: {exc}") from None
    given = list(settings)
    c_min = settings.pop("c_min", m.c_semi_min)
    c_max = settings.pop("c_max", m.c_semi_max)
    try:
        law = make_law(law_name, c_min, c_max, **settings)
    except LawError as exc:  # settings valid alone but not together (c_min > c_max, c_constant outside the range)
        key = next((f"law.{k}" for k in given if k in str(exc)), f"law {law_name}")
        raise SpecError(f"{key}: {exc}") from None
    return params, law


def _merge_flat(base: dict[str, Any], flat: Mapping[str, Any]) -> dict[str, Any]:
    data = {g: dict(v) for g, v in base.items()}
    for key, value in unflatten(flat).items():
        if key not in data:
            raise SpecError(f"{key}: unknown parameter group")
        for name, v in value.items():
            if name not in data[key]:
                raise SpecError(f"{key}.{name}: unknown parameter")
            data[key][name] = v
    return data


def expand(spec: StudySpec) -> list[StudyCase]:
    """Every case of the study, checked, de-duplicated by id, in a stable order.

    Order: the grid (first axis slowest; then laws, then seeds), then the explicit cases. A case that
    repeats an earlier one (same id) is dropped.
    """
    laws = spec.laws
    axes = spec.axes
    if not spec.grid and not spec.cases and not laws:
        raise SpecError("laws: the study has no case")
    count = math.prod(len(values) for values in spec.grid.values()) * len(laws) * len(spec.seeds)

    def check_count(count_cases: int) -> None:  # before any value is coerced or any list of cases built
        if count + count_cases > MAX_CASES:
            shape = " x ".join([*(f"{len(v)} {key}" for key, v in spec.grid.items()), f"{len(laws)} laws"])
            raise SpecError(
                f"grid: {shape} x {len(spec.seeds)} seeds is {count} cases, cases: {count_cases}, above the limit "
                f"of {MAX_CASES} for a study"
            )

    check_count(0)
    explicit = []  # (raw values, laws, seeds) of each explicit case
    count_cases = 0
    for i, raw in enumerate(spec.cases):
        where = f"cases[{i}]"
        case_laws = parse_laws([raw[LAW_COLUMN]], f"{where}.law") if LAW_COLUMN in raw else laws
        case_seeds = parse_seeds(raw[SEED_COLUMN], f"{where}.seed") if SEED_COLUMN in raw else spec.seeds
        count_cases += len(case_laws) * len(case_seeds)
        check_count(count_cases)  # each case's seeds are at most MAX_CASES: at most twice that is ever built
        explicit.append((raw, case_laws, case_seeds))
    grid = {k: tuple(coerce(k, v, laws) for v in values) for k, values in spec.grid.items()}
    base = {k: coerce(k, v, laws) for k, v in spec.base.items()}
    if any(k.startswith(LAW_PREFIX) for k in base):
        raise SpecError(
            f"{next(k for k in base if k.startswith(LAW_PREFIX))}: law settings go on an axis or in a case, not in base"
        )
    spec = StudySpec(grid, spec.cases, laws, spec.seeds, base, spec.params_file)
    try:
        base_data = load(spec.params_file).to_dict() if spec.params_file else default_dict()
    except ParameterError as exc:
        raise SpecError(f"params: {exc}") from None
    explicit = [
        ({k: coerce(k, v, case_laws) for k, v in raw.items() if k not in (LAW_COLUMN, SEED_COLUMN)}, case_laws, seeds)
        for raw, case_laws, seeds in explicit
    ]
    entries: list[tuple[dict[str, Any], str, int]] = []
    for combo in itertools.product(*grid.values()):
        values = dict(zip(grid, combo))
        entries += [(values, law, seed) for law in laws for seed in spec.seeds]
    for values, case_laws, case_seeds in explicit:
        entries += [(values, law, seed) for law in case_laws for seed in case_seeds]

    out: list[StudyCase] = []
    seen: set[str] = set()
    for values, law_name, seed in entries:
        params, law = _build(spec, values, law_name, seed, base_data)
        cid = case_id(params, law)
        if cid in seen:
            continue
        seen.add(cid)
        resolved = law.settings()
        flat = flatten(params.to_dict())
        labels = {}
        for key in axes:
            if key.startswith(LAW_PREFIX):
                labels[key] = resolved.get(key[len(LAW_PREFIX) :])
            else:
                labels[key] = flat[key]
        out.append(StudyCase(cid, Case(params, law_name, resolved, labels, name=cid)))
    return out
