"""The vehicle and scenario parameters as data: one frozen dataclass per group of ``defaults.yaml`` and
:class:`VehicleData`, all groups. What the model, the excitations, the modes and the plausibility checks
read; a validated set is a :class:`shems_plant.params.VehicleParameters` (built by
:func:`shems_plant.params.from_dict`, :func:`~shems_plant.params.load`), which is a VehicleData."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

#: Geometric mean of the ISO 8608 displacement PSD Gd(n0) per road class, m^3 (n0 = 0.1 cycle/m).
ISO8608_CLASS_GD: dict[str, float] = {c: 16e-6 * 4**i for i, c in enumerate("ABCDEFGH")}
#: How the left and right tracks' roughness relate (``road.track_coherence``; eq. 12 leaves it open):
#: independent phases, identical tracks, or the isotropic surface of Dodds and Robson (1973), see
#: :func:`shems_plant.excitation.track_coherence`.
TRACK_COHERENCES = ("independent", "identical", "isotropic")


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
    track_coherence: str  #: left/right tracks: one of TRACK_COHERENCES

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
class VehicleData:
    """Every group of the vehicle and scenario parameters (not validated by itself)."""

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
