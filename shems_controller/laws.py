"""Damping laws: mount state of step k in, semi-active damping c_semi of the four mounts out (N s/m).

A law is applied from step k to step k+1 (zero-order hold), in the batch simulator and in the
controller node alike. Every law returns values within [c_min, c_max].
"""

from __future__ import annotations

from typing import Any, Callable, Protocol

import numpy as np

from shems_msgs_py.samples import MountState

from .fuzzy import MamdaniEngine
from .rulebases import RULEBASES

#: Default input scales of the fuzzy laws: 3 x the r.m.s. of the mount relative displacement and
#: velocity in the passive default scenario (class C road, 76.6 km/h, 1780 rpm, 10 s, seed 1),
#: averaged over the four mounts (measured with `shems-sim --law passive`, see tests/test_laws.py).
Z_SCALE_DEFAULT = 1.8e-3  # m   (r.m.s. 5.95e-4 m; per mount 5.8e-4 .. 6.0e-4 m)
V_SCALE_DEFAULT = 0.11  # m/s (r.m.s. 3.74e-2 m/s; per mount 3.66e-2 .. 3.78e-2 m/s)


class LawError(ValueError):
    """An unknown law or an invalid law setting; the message names it."""


class DampingLaw(Protocol):
    """The interface of a damping law."""

    name: str

    def settings(self) -> dict[str, Any]:
        """All settings of the law (goes into the run information)."""
        ...

    def __call__(self, state: MountState) -> np.ndarray:
        """c_semi (4,), N s/m, answering ``state``."""
        ...


class _RangeLaw:
    name = ""

    def __init__(self, c_min: float, c_max: float) -> None:
        if not (np.isfinite(c_min) and np.isfinite(c_max)) or c_min < 0 or c_max < c_min:
            raise LawError(f"{self.name}: need 0 <= c_min <= c_max, got c_min={c_min}, c_max={c_max}")
        self.c_min = float(c_min)
        self.c_max = float(c_max)

    def settings(self) -> dict[str, Any]:
        return {"c_min": self.c_min, "c_max": self.c_max}


class PassiveLaw(_RangeLaw):
    """PHEMs: no controllable damping, c_semi = c_min (0 with the defaults)."""

    name = "passive"

    def __call__(self, state: MountState) -> np.ndarray:
        return np.full(4, self.c_min)


class ConstantLaw(_RangeLaw):
    """A fixed c_semi on all mounts, N s/m."""

    name = "constant"

    def __init__(self, c_min: float, c_max: float, c_constant: float | None = None) -> None:
        super().__init__(c_min, c_max)
        value = 0.5 * (self.c_min + self.c_max) if c_constant is None else float(c_constant)
        if not (self.c_min <= value <= self.c_max):
            raise LawError(f"constant: c_constant={value} outside [{self.c_min}, {self.c_max}]")
        self.c_constant = value

    def settings(self) -> dict[str, Any]:
        return {**super().settings(), "c_constant": self.c_constant}

    def __call__(self, state: MountState) -> np.ndarray:
        return np.full(4, self.c_constant)


class SkyhookLaw(_RangeLaw):
    """Skyhook on the engine side of each mount.

    The mount damper acts on the engine with ``c_semi zdot_rel``; a skyhook damper would act with
    ``c_sky zdot_engine``. When ``zdot_engine zdot_rel > 0`` the two agree in direction:
    ``continuous`` sets ``c_semi = c_sky zdot_engine / zdot_rel`` (clipped), ``on-off`` sets c_max;
    otherwise c_min.
    """

    name = "skyhook"

    def __init__(self, c_min: float, c_max: float, mode: str = "continuous", c_sky: float | None = None) -> None:
        super().__init__(c_min, c_max)
        if mode not in ("continuous", "on-off"):
            raise LawError(f"skyhook: mode must be 'continuous' or 'on-off', got {mode!r}")
        self.mode = mode
        self.c_sky = self.c_max if c_sky is None else float(c_sky)
        if not (np.isfinite(self.c_sky) and self.c_sky >= 0):
            raise LawError(f"skyhook: c_sky must be finite and >= 0, got {self.c_sky}")

    def settings(self) -> dict[str, Any]:
        return {**super().settings(), "mode": self.mode, "c_sky": self.c_sky}

    def __call__(self, state: MountState) -> np.ndarray:
        v_e, v_rel = state.zdot_engine, state.zdot_rel
        agree = v_e * v_rel > 0.0
        if self.mode == "on-off":
            return np.where(agree, self.c_max, self.c_min)
        with np.errstate(divide="ignore", invalid="ignore"):
            ideal = np.where(agree, self.c_sky * v_e / np.where(agree, v_rel, 1.0), self.c_min)
        return np.clip(ideal, self.c_min, self.c_max)


class FuzzyLaw(_RangeLaw):
    """Mamdani fuzzy law on (z_rel / z_scale, zdot_rel / v_scale), output mapped onto [c_min, c_max].

    Args:
        rulebase: 'fuzzy3' (Table 1) or 'fuzzy9' (Table 2).
        z_scale: relative displacement at which the input saturates, m.
        v_scale: relative velocity at which the input saturates, m/s.
        resolution: output grid points of the centroid.
    """

    def __init__(self, rulebase: str, c_min: float, c_max: float, z_scale: float = Z_SCALE_DEFAULT,
                 v_scale: float = V_SCALE_DEFAULT, resolution: int = 401) -> None:
        self.name = rulebase
        super().__init__(c_min, c_max)
        for key, value in (("z_scale", z_scale), ("v_scale", v_scale)):
            if not (np.isfinite(value) and value > 0):
                raise LawError(f"{rulebase}: {key} must be finite and > 0, got {value}")
        self.z_scale = float(z_scale)
        self.v_scale = float(v_scale)
        self.engine = MamdaniEngine(RULEBASES[rulebase], resolution)
        lo, hi = RULEBASES[rulebase].output_range
        self._gain = (self.c_max - self.c_min) / (hi - lo)  # the output universe onto [c_min, c_max]
        self._offset = self.c_min - lo * self._gain

    def settings(self) -> dict[str, Any]:
        return {**super().settings(), "z_scale": self.z_scale, "v_scale": self.v_scale,
                "resolution": self.engine.grid.size}

    def damping(self, z: np.ndarray, zdot: np.ndarray) -> np.ndarray:
        """c_semi for relative displacements z (m) and velocities zdot (m/s), any matching shape."""
        u = self.engine.evaluate(np.asarray(z) / self.z_scale, np.asarray(zdot) / self.v_scale)
        return np.minimum(np.maximum(self._gain * u + self._offset, self.c_min), self.c_max)

    def __call__(self, state: MountState) -> np.ndarray:
        return self.damping(state.z_rel, state.zdot_rel)


_FACTORIES: dict[str, Callable[..., DampingLaw]] = {
    "passive": PassiveLaw,
    "constant": ConstantLaw,
    "skyhook": SkyhookLaw,
    "fuzzy3": lambda c_min, c_max, **kw: FuzzyLaw("fuzzy3", c_min, c_max, **kw),
    "fuzzy9": lambda c_min, c_max, **kw: FuzzyLaw("fuzzy9", c_min, c_max, **kw),
}
LAW_NAMES = tuple(_FACTORIES)


def make_law(name: str, c_min: float, c_max: float, **settings: Any) -> DampingLaw:
    """The law ``name`` with the damping range and optional settings; LawError when invalid."""
    if name not in _FACTORIES:
        raise LawError(f"unknown law {name!r} (choose from {', '.join(LAW_NAMES)})")
    try:
        return _FACTORIES[name](c_min, c_max, **settings)
    except TypeError as exc:
        raise LawError(f"{name}: invalid setting ({exc})") from None
