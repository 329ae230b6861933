"""What the findings report runs and the constants it quotes: the paper's Table 3, the study's conditions,
the report's criteria (when a band is listed, when a law acts like its mean damping, the confidence)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from shems_analysis.report import SIGNALS
from shems_controller.laws import V_SCALE_DEFAULT, Z_SCALE_DEFAULT
from shems_plant.params import VehicleParameters
from shems_study.comfort_study import ComfortConfig

#: The paper's Table 3 (reference data, quoted from N. D. Tan, L. V. Quynh, V. T. Hien, "Fuzzy control for a
#: semi-active hydraulic engine mounting system of a passenger car", Table 3):
#: a_wb (m/s^2), a_wphi, a_wtheta (rad/s^2) with SHEMs[11] (Table 1) and improved SHEMs (Table 2), and
#: its printed "Decrease (%)".
PAPER_TABLE1 = (0.4525, 0.6816, 0.6013)
PAPER_TABLE2 = (0.4163, 0.6339, 0.5592)
PAPER_DECREASE = (8.69, 7.52, 7.54)
PAPER_CITATION = (
    'Table 3 of N. D. Tan, L. V. Quynh, V. T. Hien, "Fuzzy control for a semi-active hydraulic engine mounting '
    'system of a passenger car" (a_wb, a_wphi, a_wtheta with SHEMs[11] and improved SHEMs, 1780 rpm, 76.6 km/h)'
)

NAMES = tuple(name for name, *_ in SIGNALS)  # a_wb, a_wphi, a_wtheta
UNITS = tuple(unit for *_, unit in SIGNALS)
#: Study metric columns of :data:`NAMES` (shems_study.engine.METRIC_COLUMNS).
STUDY_COLUMNS = ("a_wb_m_s2", "a_wphi_rad_s2", "a_wtheta_rad_s2")
FUZZY = ("fuzzy3", "fuzzy9")
LAW_LABELS = {"passive": "PHEMs (passive)", "fuzzy3": "SHEMs[11] (Table 1)", "fuzzy9": "Improved SHEMs (Table 2)"}
#: Modes by the coordinate that dominates their kinetic energy.
ENGINE_COORDINATES = ("z_e", "phi_e", "theta_e")
WHEEL_COORDINATES = ("z_fl", "z_fr", "z_rl", "z_rr")
#: A band is listed in the band table when it carries or changes at least this share of a_wb's mean
#: square at c_min (0.5 %: the rest together stays a few %, listed as one line).
BAND_LISTED = 0.5
#: A fuzzy law "acts like its mean damping" when its a_wb is within this many % of the constant law's at its
#: mean c_semi on the same road: 0.5 % is half the Table 2 vs Table 1 difference of the default scenario, so
#: a larger gap would be as large as the effect it is meant to explain.
MEAN_DAMPING_TOLERANCE = 0.5
#: A difference counts as shown (lower / higher) when its 95 % interval excludes zero.
CONFIDENCE = "95 %"


@dataclass(frozen=True)
class Condition:
    """One condition of the study: a name, dotted parameter overrides, fuzzy-law settings."""

    name: str
    overrides: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    fuzzy_settings: Mapping[str, float] = field(default_factory=dict)


def one_at_a_time(quick: bool) -> tuple[Condition, ...]:
    """The study's conditions: the default scenario and one factor varied at a time around it.

    One factor at a time rather than the full product: each line of the table then answers one
    question (does the paper's claim hold on a smoother/rougher road, at another speed, another engine
    order, with other input scales) at a cost that fits one to two minutes on two cores. The values bracket
    the default: road classes B and D (half and twice the class C amplitude), 40, 60, 90 and 110 km/h,
    900 and 3000 rpm (engine line at 30 and 100 Hz instead of 59 Hz), and the
    fuzzy input scales halved and doubled (more / less saturation). Speed gets four values, because it
    moves the wheelbase filter (the rear wheel repeats the front's input (a + b) / v later) across the
    engine-mode and wheel-hop bands, which decides the sign of the damping effect.
    """
    default = Condition("default")
    road_d = Condition("road class D", {"road": {"road_class": "D"}})
    if quick:
        return default, road_d
    half = {"z_scale": 0.5 * Z_SCALE_DEFAULT, "v_scale": 0.5 * V_SCALE_DEFAULT}
    double = {"z_scale": 2.0 * Z_SCALE_DEFAULT, "v_scale": 2.0 * V_SCALE_DEFAULT}
    return (
        default,
        Condition("road class B", {"road": {"road_class": "B"}}),
        road_d,
        *(Condition(f"{v:g} km/h", {"road": {"speed_kmh": v}}) for v in (40.0, 60.0, 90.0, 110.0)),
        Condition("900 rpm", {"excitation": {"rpm": 900.0}}),
        Condition("3000 rpm", {"excitation": {"rpm": 3000.0}}),
        Condition("fuzzy scales x 0.5", fuzzy_settings=half),
        Condition("fuzzy scales x 2", fuzzy_settings=double),
    )


@dataclass(frozen=True)
class ReportConfig:
    """What the report runs.

    Attributes:
        duration: simulated time of the default runs (Table 3, diagnostics), s.
        study_duration: simulated time of each study case, s.
        seeds: road seeds of the study.
        dampings: quarters of the damping range predicted (0 = c_min .. 4 = c_max).
        conditions: the study's conditions.
        scale_factors: factors on both fuzzy input scales (z_scale, v_scale) of the input-scale sweep.
        sweep_seeds: road seeds of the input-scale sweep.
        comfort: the test study of the comfort law (section "A law that helps everywhere").
    """

    duration: float
    study_duration: float
    seeds: tuple[int, ...]
    dampings: tuple[int, ...]
    conditions: tuple[Condition, ...]
    scale_factors: tuple[float, ...]
    sweep_seeds: tuple[int, ...]
    comfort: ComfortConfig = field(default_factory=ComfortConfig.full)

    @classmethod
    def full(cls) -> ReportConfig:
        # 10 s runs as the paper's scenario, 6 seeds per study case: one to two minutes on two cores for the
        # 330 study cases; pairing by seed makes the decreases' intervals far narrower than the
        # seed-to-seed spread of the figures themselves.
        # the input-scale sweep: 3 seeds (its paired intervals are ~0.2 %, well below the effects it shows),
        # 5 factors x 2 laws = 30 cases more, a few s of CPU
        return cls(
            10.0,
            10.0,
            (1, 2, 3, 4, 5, 6),
            (0, 1, 2, 3, 4),
            one_at_a_time(False),
            (1 / 6, 1 / 3, 1 / 2, 1, 2),
            (1, 2, 3),
        )

    @classmethod
    def quick(cls) -> ReportConfig:
        return cls(1.0, 1.0, (1, 2), (0, 2, 4), one_at_a_time(True), (1 / 6, 1), (1, 2), ComfortConfig.quick())


def damping_values(params: VehicleParameters, quarters: Sequence[int]) -> list[float]:
    """c_min + q (c_max - c_min) / 4 for each quarter q, N s/m (the sweep of shems-frf)."""
    lo, hi = params.mounts.c_semi_min, params.mounts.c_semi_max
    return [lo + q * (hi - lo) / 4 for q in quarters]
