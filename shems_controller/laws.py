"""Damping laws: mount state of step k in, semi-active damping c_semi of the four mounts out (N s/m).

A law is applied from step k to step k+1 (zero-order hold), in the batch simulator, the study engine
and the controller node alike. Every law returns values within [c_min, c_max].

A law is a :class:`DampingLaw` subclass that names itself (``name``), declares its settings as
:class:`Setting` entries (type, default, range, unit; validated in one place, and the controller node
declares them as ROS parameters with these descriptors) and implements :meth:`DampingLaw.damping_batch`
on (N, 4) arrays. Laws are found by name in the entry-point group ``shems.laws`` (see
:func:`registry`); the built-in laws are its first entries, so a law of another installed package is
available to ``shems-sim --law``, the controller node and the study tool in the same way.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any, ClassVar, TypeAlias

import numpy as np
import yaml

from shems_msgs_py.samples import MountState

from .fuzzy import MamdaniEngine, RuleBase
from .rulebases import FUZZY3, FUZZY9

#: Default input scales of the fuzzy laws: 3 x the r.m.s. of the mount relative displacement and
#: velocity in the passive default scenario (class C road, 76.6 km/h, 1780 rpm, 10 s, seed 1),
#: averaged over the four mounts (measured with `shems-sim --law passive`, see tests/test_laws.py).
Z_SCALE_DEFAULT = 1.8e-3  # m   (r.m.s. 5.95e-4 m; per mount 5.8e-4 .. 6.0e-4 m)
V_SCALE_DEFAULT = 0.11  # m/s (r.m.s. 3.74e-2 m/s; per mount 3.66e-2 .. 3.78e-2 m/s)


def _comfort_tuned() -> dict[str, float]:
    """The settings of the ``comfort`` law that ``shems-study tune`` found (comfort_tuned.yaml, its header says
    how), its defaults."""
    document = yaml.safe_load((Path(__file__).parent / "comfort_tuned.yaml").read_text(encoding="utf-8"))
    return {k: float(v) for k, v in document["law"].items() if k != "name"}


COMFORT_TUNED = _comfort_tuned()

#: The value of a ``float`` setting (and of c_min, c_max): one number, or in a law stacked by
#: :func:`stack_laws` an (N, 1) column of the N scenarios' values.
FloatValue: TypeAlias = float | np.ndarray

#: Entry-point group in which damping laws are registered (``name = "module:Class"``).
ENTRY_POINT_GROUP = "shems.laws"


class LawError(ValueError):
    """An unknown law or an invalid law setting; the message names it."""


@dataclass(frozen=True)
class Setting:
    """One setting of a damping law.

    Attributes:
        name: the setting's name, the same everywhere (``--set NAME=``, ROS parameter, ``law.NAME``).
        kind: ``float``, ``int``, ``str`` or ``bool``.
        default: the default value; None where the law derives it (the description says how).
        description: what it is, with its unit.
        minimum, maximum: inclusive bounds of a number (None: unbounded).
        choices: the allowed strings of a ``str`` setting (empty: any).
    """

    name: str
    kind: type
    default: Any
    description: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] = ()

    def check(self, law: str, value: Any) -> Any:
        """``value`` converted to the setting's kind; LawError naming ``law.name`` unless valid."""
        where = f"{law}: {self.name}"
        if self.kind in (float, int):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise LawError(f"{where}: expected a number, got {value!r}")
            if self.kind is int:
                if isinstance(value, float) and not value.is_integer():
                    raise LawError(f"{where}: expected an integer, got {value!r}")
                value = int(value)
            else:
                value = float(value)
                if not math.isfinite(value):
                    raise LawError(f"{where}: must be finite, got {value!r}")
            if (self.minimum is not None and value < self.minimum) or (
                self.maximum is not None and value > self.maximum
            ):
                if self.maximum is None:
                    raise LawError(f"{where}: must be >= {self.minimum}, got {value!r}")
                raise LawError(f"{where}: {value!r} outside [{self.minimum}, {self.maximum}]")
            return value
        if not isinstance(value, self.kind):
            raise LawError(f"{where}: expected {self.kind.__name__}, got {value!r}")
        if self.choices and value not in self.choices:
            raise LawError(f"{where}: must be one of {', '.join(self.choices)}, got {value!r}")
        return value


#: The damping range, a setting of every law; its defaults come from the plant's limits (the caller's).
RANGE_SETTINGS = (
    Setting("c_min", float, None, "lowest c_semi the law commands, N s/m (default: the plant's c_semi_min)", 0.0),
    Setting("c_max", float, None, "highest c_semi the law commands, N s/m (default: the plant's c_semi_max)", 0.0),
)


class DampingLaw:
    """Base of the damping laws: settings validated from :attr:`SETTINGS`, one vectorized evaluation.

    Subclasses set ``name`` and ``SETTINGS`` and implement :meth:`damping_batch`, written so that every
    ``float`` setting may also be an (N, 1) array (one value per scenario): then :func:`stack_laws` runs
    N scenarios of the law with different settings in one call. A law whose evaluation does not
    broadcast so sets ``stackable = False`` and is evaluated scenario by scenario.

    Args:
        c_min, c_max: damping range, N s/m, 0 <= c_min <= c_max.
        **settings: values of the law's own settings (the others take their defaults).
    """

    name: ClassVar[str] = ""
    SETTINGS: ClassVar[tuple[Setting, ...]] = ()
    #: float attributes :meth:`bind_run` sets from the run (stacked by :func:`stack_laws` like float settings)
    RUN_VALUES: ClassVar[tuple[str, ...]] = ()
    stackable: ClassVar[bool] = True
    c_min: FloatValue
    c_max: FloatValue

    def __init__(self, c_min: float, c_max: float, **settings: Any) -> None:
        self.c_min = RANGE_SETTINGS[0].check(self.name, c_min)
        self.c_max = RANGE_SETTINGS[1].check(self.name, c_max)
        if self.c_max < self.c_min:
            raise LawError(f"{self.name}: need c_min <= c_max, got c_min={c_min}, c_max={c_max}")
        known = {s.name for s in self.SETTINGS}
        unknown = sorted(set(settings) - known)
        if unknown:
            raise LawError(
                f"{self.name}: unknown setting {unknown[0]!r} (settings: {', '.join(sorted(known)) or 'none'})"
            )
        for s in self.SETTINGS:
            value = settings.get(s.name, s.default)
            setattr(self, s.name, None if value is None else s.check(self.name, value))
        self.setup()

    def setup(self) -> None:
        """Derive defaults and check settings against each other (LawError); after ``__init__``'s checks."""

    def bind_run(self, parameters: Mapping[str, Any]) -> None:
        """Take what the law reads from the run: ``parameters`` as the run_info's ``parameters`` (the groups of
        :class:`~shems_plant.params.VehicleParameters` as mappings). The batch runner and the study engine call
        it before step 0, the controller node when the plant's run_info is in; LawError when a value the law
        needs is missing or invalid. The default reads nothing."""

    def settings(self) -> dict[str, Any]:
        """All settings of the law, the range first (goes into the run information)."""
        return {"c_min": self.c_min, "c_max": self.c_max, **{s.name: getattr(self, s.name) for s in self.SETTINGS}}

    def damping_batch(self, z_rel: np.ndarray, zdot_rel: np.ndarray, zdot_engine: np.ndarray) -> np.ndarray:
        """c_semi (N, 4), N s/m, for N mount states: relative displacements z_rel (m), relative velocities
        zdot_rel (m/s) and engine-side absolute velocities zdot_engine (m/s), each (N, 4)."""
        raise NotImplementedError

    def __call__(self, state: MountState) -> np.ndarray:
        """c_semi (4,), N s/m, answering ``state``."""
        return self.damping_batch(state.z_rel[None], state.zdot_rel[None], state.zdot_engine[None])[0]


class PassiveLaw(DampingLaw):
    """PHEMs: no controllable damping, c_semi = c_min (0 with the defaults)."""

    name = "passive"

    def damping_batch(self, z_rel: np.ndarray, zdot_rel: np.ndarray, zdot_engine: np.ndarray) -> np.ndarray:
        return np.full(z_rel.shape, self.c_min)


class ConstantLaw(DampingLaw):
    """A fixed c_semi on all mounts, N s/m."""

    name = "constant"
    # None when unset, until setup() derives it
    c_constant: FloatValue
    SETTINGS = (Setting("c_constant", float, None, "c_semi of every mount, N s/m (default: middle of the range)", 0.0),)

    def setup(self) -> None:
        if self.c_constant is None:
            self.c_constant = 0.5 * (self.c_min + self.c_max)
        if not (self.c_min <= self.c_constant <= self.c_max):
            raise LawError(f"constant: c_constant={self.c_constant} outside [{self.c_min}, {self.c_max}]")

    def damping_batch(self, z_rel: np.ndarray, zdot_rel: np.ndarray, zdot_engine: np.ndarray) -> np.ndarray:
        return np.full(z_rel.shape, self.c_constant)


class SkyhookLaw(DampingLaw):
    """Skyhook on the engine side of each mount.

    The mount damper acts on the engine with ``c_semi zdot_rel``; a skyhook damper would act with
    ``c_sky zdot_engine``. When ``zdot_engine zdot_rel > 0`` the two agree in direction:
    ``continuous`` sets ``c_semi = c_sky zdot_engine / zdot_rel`` (clipped), ``on-off`` sets c_max;
    otherwise c_min.
    """

    name = "skyhook"
    skyhook_mode: str
    # None when unset, until setup() derives it
    c_sky: FloatValue
    SETTINGS = (
        Setting(
            "skyhook_mode",
            str,
            "continuous",
            "continuous (c_sky zdot_engine / zdot_rel, clipped) or on-off",
            choices=("continuous", "on-off"),
        ),
        Setting("c_sky", float, None, "skyhook damping, N s/m (default: c_max)", 0.0),
    )

    def setup(self) -> None:
        if self.c_sky is None:
            self.c_sky = self.c_max

    def damping_batch(self, z_rel: np.ndarray, zdot_rel: np.ndarray, zdot_engine: np.ndarray) -> np.ndarray:
        agree = zdot_engine * zdot_rel > 0.0
        if self.skyhook_mode == "on-off":
            return np.where(agree, self.c_max, self.c_min)
        with np.errstate(divide="ignore", invalid="ignore"):
            ideal = np.where(agree, self.c_sky * zdot_engine / np.where(agree, zdot_rel, 1.0), self.c_min)
        return np.clip(ideal, self.c_min, self.c_max)


class FuzzyLaw(DampingLaw):
    """Mamdani fuzzy law on (z_rel / z_scale, zdot_rel / v_scale), output mapped onto [c_min, c_max].

    Subclasses set ``RULEBASE``: :data:`~shems_controller.rulebases.FUZZY3` (Table 1) or
    :data:`~shems_controller.rulebases.FUZZY9` (Table 2).
    """

    RULEBASE: ClassVar[RuleBase]
    z_scale: FloatValue
    v_scale: FloatValue
    resolution: int | None
    SETTINGS = (
        Setting("z_scale", float, Z_SCALE_DEFAULT, "relative displacement at which the input saturates, m", 1e-9, 1.0),
        Setting("v_scale", float, V_SCALE_DEFAULT, "relative velocity at which the input saturates, m/s", 1e-9, 100.0),
        # unset: the exact centroid of the aggregate (closed form); a grid of 201 points is off by a few 1e-4
        # of the output universe, 100001 far below any physical effect (the grid is the classic textbook
        # discretisation, kept for comparisons with other fuzzy libraries)
        Setting(
            "resolution",
            int,
            None,
            "output grid points of a trapezoidal centroid (default: exact centroid)",
            201,
            100001,
        ),
    )

    def setup(self) -> None:
        self.engine = MamdaniEngine(self.RULEBASE, self.resolution)

    def settings(self) -> dict[str, Any]:
        grid = self.engine.grid
        return {**super().settings(), "resolution": None if grid is None else grid.size}

    def damping_batch(self, z_rel: np.ndarray, zdot_rel: np.ndarray, zdot_engine: np.ndarray) -> np.ndarray:
        u = self.engine.evaluate(z_rel / self.z_scale, zdot_rel / self.v_scale)
        # the output universe onto [c_min, c_max], unclipped: a centroid lies at least a third of an output set
        # spacing inside the universe (the centroid of an end set's half triangle), far beyond any rounding
        lo, hi = self.RULEBASE.output_range
        gain = (self.c_max - self.c_min) / (hi - lo)
        return gain * u + (self.c_min - gain * lo)


class Fuzzy3Law(FuzzyLaw):
    """The reference SHEMs law of the paper: Table 1, three sets per input."""

    name = "fuzzy3"
    RULEBASE = FUZZY3


class Fuzzy9Law(FuzzyLaw):
    """The improved law of the paper: Table 2, nine sets per input."""

    name = "fuzzy9"
    RULEBASE = FUZZY9


class ComfortLaw(DampingLaw):
    """Mount damping scheduled on the vehicle speed, per mount pair: passive in a window of speeds, c_max
    outside it, with linear ramps between.

    Why (docs/findings/FINDINGS.md): a semi-active law acts on a_wb almost like a constant damping, and a
    constant damping hurts where the road input is strong in the 8-10 Hz band of the engine modes (the engine
    on its mounts is a vibration absorber for the body, and damping fills its notch) and helps where it is
    strong around wheel hop (12-16 Hz). On each track the rear wheel repeats the front's input after
    (a + b) / v, so the vehicle speed v decides which band the road feeds. The two mount pairs act on
    different engine modes (the front pair ahead of the engine's CG, the rear pair behind it: their damping
    enters bounce alike and pitch with opposite lever), and the spectral prediction finds their windows
    apart: on the shipped car damping the front pair hurts from about 70 to 90 km/h, the rear pair only
    around 75 km/h (its damping lowers a_wb at 80-90 km/h, where the front pair's raises it). The law reads
    v from the run (``road.speed_kmh`` of the run_info's parameters: in a car, the speed on its bus) and
    which mounts are the front pair from the run's mount layout (``mounts.x``: mounts 1 and 4 ahead of 2
    and 3, the layout of the paper's eqs. 2-3, checked), and commands on each pair

        c_semi = c_min + f (c_max - c_min),
        f = min(window_damping + t (outside_damping - window_damping), cap),
        t = clip((|v - center| - half_width) / window_ramp, 0, 1),
        cap = 1 - u + u cap_damping,  u = clip((v - cap_speed) / cap_ramp, 0, 1)

    with the pair's own ``center`` and ``half_width`` (t steps from 0 to 1 at the window's edge when
    window_ramp is 0, u at cap_speed when cap_ramp is 0). The cap, common to both pairs, is there because at
    high speed the damping that lowers a_wb raises pitch (a_wphi; by +3 % at 120 km/h with c_max on all
    mounts, where the goal allows +1 %), the more the faster: it is 1 (no cap) up to cap_speed and falls
    with the speed to cap_damping. With window_damping = 0 (the default) the law inside a window is the
    passive law exactly (c_min); every command lies within [c_min, c_max] by construction. The defaults are
    the settings ``shems-study tune`` found on training speeds and seeds, the cap (tuned again alone on the
    speeds from 90 km/h) with pitch and roll held within +1 % of passive (shems_controller/comfort_tuned.yaml
    says how).
    """

    name = "comfort"
    RUN_VALUES = ("speed_kmh",)
    front_window_center: FloatValue
    front_window_half_width: FloatValue
    rear_window_center: FloatValue
    rear_window_half_width: FloatValue
    window_ramp: FloatValue
    window_damping: FloatValue
    outside_damping: FloatValue
    cap_speed: FloatValue
    cap_ramp: FloatValue
    cap_damping: FloatValue
    SETTINGS = (
        Setting(
            "front_window_center",
            float,
            COMFORT_TUNED["front_window_center"],
            "centre of the speed window of low damping of the front mount pair (1, 4), km/h",
            0.0,
            400.0,
        ),
        Setting(
            "front_window_half_width",
            float,
            COMFORT_TUNED["front_window_half_width"],
            "half width of the front pair's window (low damping throughout), km/h (0: a single speed)",
            0.0,
            400.0,
        ),
        Setting(
            "rear_window_center",
            float,
            COMFORT_TUNED["rear_window_center"],
            "centre of the speed window of low damping of the rear mount pair (2, 3), km/h",
            0.0,
            400.0,
        ),
        Setting(
            "rear_window_half_width",
            float,
            COMFORT_TUNED["rear_window_half_width"],
            "half width of the rear pair's window (low damping throughout), km/h (0: a single speed)",
            0.0,
            400.0,
        ),
        Setting(
            "window_ramp",
            float,
            COMFORT_TUNED["window_ramp"],
            "speed span beyond each window edge over which the damping ramps linearly to the outside level, "
            "km/h (0: a step)",
            0.0,
            400.0,
        ),
        Setting(
            "window_damping",
            float,
            COMFORT_TUNED["window_damping"],
            "c_semi inside a window as a fraction of [c_min, c_max] (0: c_min, the passive law; 1: c_max)",
            0.0,
            1.0,
        ),
        Setting(
            "outside_damping",
            float,
            COMFORT_TUNED["outside_damping"],
            "c_semi beyond a window's ramps as a fraction of [c_min, c_max] (0: c_min, 1: c_max)",
            0.0,
            1.0,
        ),
        Setting(
            "cap_speed",
            float,
            COMFORT_TUNED["cap_speed"],
            "speed above which the cap on both pairs' damping falls from 1 (no cap) towards cap_damping, km/h",
            0.0,
            400.0,
        ),
        Setting(
            "cap_ramp",
            float,
            COMFORT_TUNED["cap_ramp"],
            "speed span above cap_speed over which the cap falls linearly to cap_damping, km/h (0: a step)",
            0.0,
            400.0,
        ),
        Setting(
            "cap_damping",
            float,
            COMFORT_TUNED["cap_damping"],
            "the cap beyond cap_speed + cap_ramp as a fraction of [c_min, c_max] (1: no cap at any speed)",
            0.0,
            1.0,
        ),
    )
    #: mount columns of the front pair (mounts 1 and 4) and of the rear pair (mounts 2 and 3)
    FRONT, REAR = (0, 3), (1, 2)

    def setup(self) -> None:
        self.speed_kmh: FloatValue | None = None  # until bind_run

    def bind_run(self, parameters: Mapping[str, Any]) -> None:
        road, mounts = parameters.get("road"), parameters.get("mounts")
        speed = road.get("speed_kmh") if isinstance(road, Mapping) else None
        if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not math.isfinite(speed) or speed < 0:
            raise LawError(f"comfort: the run's road.speed_kmh must be a finite speed >= 0 km/h, got {speed!r}")
        x = mounts.get("x") if isinstance(mounts, Mapping) else None
        if not (isinstance(x, Sequence) and len(x) == 4 and all(isinstance(v, (int, float)) for v in x)):
            raise LawError(f"comfort: the run's mounts.x must be the four mount positions, m, got {x!r}")
        if min(x[i] for i in self.FRONT) <= max(x[i] for i in self.REAR):
            raise LawError(
                "comfort: needs mounts 1 and 4 ahead of mounts 2 and 3 (the front and rear pairs), got "
                f"mounts.x={list(x)}"
            )
        self.speed_kmh = float(speed)

    def cap(self) -> FloatValue:
        """The cap on both pairs' damping fraction at the bound speed: 1 up to cap_speed, falling linearly over
        cap_ramp to cap_damping, then cap_damping."""
        speed = self.speed_kmh
        if speed is None:
            raise LawError("comfort: the vehicle speed is not known yet (bind_run with the run's parameters)")
        t = _ramp(speed - self.cap_speed, self.cap_ramp)
        return (1.0 - t) + t * self.cap_damping  # 1 at t = 0 and cap_damping at t = 1, exactly

    def fractions(self) -> tuple[FloatValue, FloatValue]:
        """The front and the rear pair's damping f as fractions of [c_min, c_max] at the bound speed."""
        speed = self.speed_kmh
        if speed is None:
            raise LawError("comfort: the vehicle speed is not known yet (bind_run with the run's parameters)")
        cap = self.cap()

        def pair(center: FloatValue, half_width: FloatValue) -> FloatValue:
            t = _ramp(np.abs(speed - center) - half_width, self.window_ramp)  # km/h past the window's edge
            return np.minimum(self.window_damping + t * (self.outside_damping - self.window_damping), cap)

        return (
            pair(self.front_window_center, self.front_window_half_width),
            pair(self.rear_window_center, self.rear_window_half_width),
        )

    def damping_batch(self, z_rel: np.ndarray, zdot_rel: np.ndarray, zdot_engine: np.ndarray) -> np.ndarray:
        front, rear = self.fractions()
        columns = np.broadcast_arrays(*(np.atleast_1d(f) for f in (front, rear, rear, front)))  # mounts 1, 2, 3, 4
        fraction = np.concatenate(columns, axis=-1)
        return np.broadcast_to(self.c_min + fraction * (self.c_max - self.c_min), z_rel.shape).copy()


def _ramp(beyond: FloatValue, span: FloatValue) -> FloatValue:
    """0 where ``beyond`` <= 0, rising linearly to 1 at ``beyond`` = ``span`` (km/h), 1 past it (a step at 0 when
    ``span`` is 0)."""
    beyond = np.asarray(beyond, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # a span of 0 or tiny: a step (clipped to 1)
        return np.where(beyond > 0.0, np.clip(beyond / span, 0.0, 1.0), 0.0)


#: The built-in laws; pyproject.toml registers the same classes in :data:`ENTRY_POINT_GROUP`.
BUILTIN_LAWS: dict[str, type[DampingLaw]] = {
    cls.name: cls for cls in (PassiveLaw, ConstantLaw, SkyhookLaw, Fuzzy3Law, Fuzzy9Law, ComfortLaw)
}


@cache
def registry() -> dict[str, type[DampingLaw]]:
    """Law classes by name: the entries of :data:`ENTRY_POINT_GROUP` of every installed package, over the
    built-in ones (which are its first entries; they are also known without an installed package).

    An entry that cannot be loaded, is not a :class:`DampingLaw` or whose ``name`` differs from its entry
    name is left out with its reason in :func:`broken_plugins`, so one broken plugin hides no other law.
    """
    laws = dict(BUILTIN_LAWS)
    for entry in metadata.entry_points(group=ENTRY_POINT_GROUP):
        if (
            laws.get(entry.name) is not None
            and entry.value == f"{laws[entry.name].__module__}:{laws[entry.name].__qualname__}"
        ):
            continue
        try:
            cls = entry.load()
        except Exception as exc:  # a plugin's import error is the plugin's, not ours: report and go on
            _BROKEN[entry.name] = f"cannot load {entry.value}: {type(exc).__name__}: {exc}"
            continue
        if not (isinstance(cls, type) and issubclass(cls, DampingLaw)) or cls.name != entry.name:
            _BROKEN[entry.name] = f"{entry.value} is not a DampingLaw subclass named {entry.name!r}"
            continue
        if entry.name in BUILTIN_LAWS:
            _BROKEN[entry.name] = f"{entry.value} would replace the built-in law {entry.name!r}"
            continue
        laws[entry.name] = cls
    return laws


_BROKEN: dict[str, str] = {}


def broken_plugins() -> dict[str, str]:
    """Registered laws that could not be used, with the reason."""
    registry()
    return dict(_BROKEN)


def law_names() -> tuple[str, ...]:
    """Names of every available law."""
    return tuple(registry())


def law_class(name: str) -> type[DampingLaw]:
    """The class of law ``name``; LawError naming the known laws (and why a broken plugin is missing)."""
    laws = registry()
    if name not in laws:
        why = f"; {broken_plugins()[name]}" if name in broken_plugins() else ""
        raise LawError(f"unknown law {name!r} (choose from {', '.join(laws)}){why}")
    return laws[name]


def law_settings(name: str) -> tuple[Setting, ...]:
    """Every setting of law ``name``: the damping range, then the law's own."""
    return RANGE_SETTINGS + law_class(name).SETTINGS


def make_law(name: str, c_min: float, c_max: float, **settings: Any) -> DampingLaw:
    """The law ``name`` with the damping range and optional settings; LawError when invalid."""
    return law_class(name)(c_min, c_max, **settings)


class BatchLaw:
    """N laws evaluated as one: ``batch(z_rel, zdot_rel, zdot_engine)`` ((N, 4) each) -> c_semi (N, 4)."""

    def __init__(self, laws: Sequence[DampingLaw]) -> None:
        self.laws = tuple(laws)
        self._groups = _stack_groups(self.laws)

    def __call__(self, z_rel: np.ndarray, zdot_rel: np.ndarray, zdot_engine: np.ndarray) -> np.ndarray:
        if len(self._groups) == 1:
            _rows, law = self._groups[0]
            return law.damping_batch(z_rel, zdot_rel, zdot_engine)
        out = np.empty_like(z_rel)
        for rows, law in self._groups:
            out[rows] = law.damping_batch(z_rel[rows], zdot_rel[rows], zdot_engine[rows])
        return out


def stack_laws(laws: Sequence[DampingLaw]) -> BatchLaw:
    """One evaluation for N scenarios' laws (scenario i answered by ``laws[i]``).

    Laws of one stackable class whose non-float settings agree are evaluated in one call, their float
    settings as (N, 1) columns; others by groups. The result of scenario i equals ``laws[i]`` alone.
    """
    if not laws:
        raise LawError("stack_laws: no laws")
    return BatchLaw(laws)


def _stack_groups(laws: Sequence[DampingLaw]) -> list[tuple[np.ndarray, DampingLaw]]:
    """(rows, stacked law) groups covering ``laws``."""
    keys: dict[tuple, list[int]] = {}
    for i, law in enumerate(laws):
        fixed = tuple((s.name, getattr(law, s.name)) for s in type(law).SETTINGS if s.kind is not float)
        key = (type(law), fixed) if type(law).stackable else (type(law), i)
        keys.setdefault(key, []).append(i)
    groups = []
    for rows in keys.values():
        members = [laws[i] for i in rows]
        groups.append((np.array(rows), _stacked(members)))
    return groups


def _stacked(members: list[DampingLaw]) -> DampingLaw:
    """A copy of ``members[0]`` whose float settings that differ are (N, 1) columns of the members' values."""
    if len(members) == 1:
        return members[0]
    law = copy.copy(members[0])
    for name in ("c_min", "c_max", *(s.name for s in type(law).SETTINGS if s.kind is float), *type(law).RUN_VALUES):
        values = [getattr(m, name) for m in members]
        if any(v != values[0] for v in values):
            setattr(law, name, np.array(values, dtype=float)[:, None])
    return law


def law_values(name: str, values: Mapping[str, Any]) -> dict[str, Any]:
    """The settings of law ``name`` found in ``values`` (e.g. every ROS parameter of the controller)."""
    return {s.name: values[s.name] for s in law_class(name).SETTINGS if s.name in values and values[s.name] is not None}
