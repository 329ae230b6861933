"""The comfort law on conditions and seeds its tuning never saw: the findings report's section "A law that
helps everywhere".

The test conditions were fixed before the law was run on any of them, by a rule rather than by choice,
written down here before the run: speeds 51 + 15 k km/h (k = 0..5: none on the tuning's grids, 40..130 every
5 km/h and 60..100 every 2.5 km/h, none on the earlier rounds' test speeds), road classes B, C, D and engine
speeds 3300, 1200, 2400 rpm in turn (the tuning saw class C and 1780 rpm only; round 1 paired B-1200, C-2400,
D-3300, round 2 C-3300, D-1200, B-2400), road seeds 21-28 (the tuning trained on 1-4 and reported on 5-6; see
``launch_scripts/tune_comfort.sh``). The earlier rounds' test sets (round 1: speeds 43 + 15 k km/h, seeds 7-10;
round 2: speeds 47 + 15 k km/h, seeds 11-18) were looked at while this law was designed and tuned, so they are
validation sets now, not tests. On each condition,
the comfort law runs against passive, Table 1 (fuzzy3), Table 2 (fuzzy9), skyhook and the best constant
damping of the condition, which the spectral prediction picks from nine dampings across [c_min, c_max]
before any simulation. Changes are paired by seed: ``100 (law - reference) / reference`` per seed, then
the mean and its 95 % Student-t interval (positive = higher = worse, the sign of the goals).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from shems_analysis.spectral import predict_ride
from shems_controller.laws import COMFORT_TUNED, make_law
from shems_plant.params import VehicleParameters

from .engine import Case, run_cases
from .summary import Estimate, paired_decrease, per_seed

#: Body figures of the section and their metric columns.
FIGURES = (("a_wb", "a_wb_m_s2"), ("a_wphi", "a_wphi_rad_s2"), ("a_wtheta", "a_wtheta_rad_s2"))
#: The references of the comfort law, in the table's order; ``best constant`` is the constant law at the
#: condition's spectrally best damping.
REFERENCES = ("passive", "fuzzy3", "fuzzy9", "skyhook", "best constant")
LABELS = {
    "passive": "passive",
    "fuzzy3": "Table 1",
    "fuzzy9": "Table 2",
    "skyhook": "skyhook",
    "best constant": "best constant",
}
#: The goals of issue 19 on the test conditions, % (change = positive is worse).
GOAL_VS_PASSIVE = 0.5  # upper end of a_wb's interval against passive, every condition
GOAL_MEAN_DECREASE = 8.0  # mean a_wb decrease against passive over the conditions
GOAL_VS_FUZZY = 0.5  # upper end of a_wb's interval against the better of Table 1 and Table 2, every condition
GOAL_PITCH_ROLL = 1.0  # mean a_wphi, a_wtheta change against passive, every condition
#: Dampings the spectral prediction compares for the best constant: eighths of [c_min, c_max].
BEST_CONSTANT_STEPS = 9
#: Dampings per mount pair the spectral prediction compares where the law's expected pitch or roll change
#: exceeds the goal (quarters of [c_min, c_max] on the front and on the rear pair: 25 pairs).
PAIR_STEPS = 5


@dataclass(frozen=True)
class HeldOutCondition:
    """One test condition: vehicle speed (km/h), ISO 8608 road class, engine speed (1/min)."""

    speed_kmh: float
    road_class: str
    rpm: float

    @property
    def name(self) -> str:
        return f"{self.speed_kmh:g} km/h, class {self.road_class}, {self.rpm:g} rpm"

    def apply(self, params: VehicleParameters) -> VehicleParameters:
        return params.replace(
            road={"speed_kmh": self.speed_kmh, "road_class": self.road_class}, excitation={"rpm": self.rpm}
        )


@dataclass(frozen=True)
class ComfortConfig:
    """What the section runs: the test conditions, test seeds and the simulated time per case (s)."""

    conditions: tuple[HeldOutCondition, ...]
    seeds: tuple[int, ...]
    duration: float

    @classmethod
    def full(cls) -> ComfortConfig:
        # 6 conditions x 8 seeds x 6 laws = 288 cases of 8 s: 33 s wall on the two shared cores, 88 s beside a test
        # run (2026-12-22, the spectral prediction included; round 1's 144 cases took ~50 s). Eight seeds (t = 2.36)
        # because round 1's four (t = 3.18) left intervals of a few % against passive; with eight they are
        # about 1-2 % against passive and below 1 % against the other laws
        return cls(held_out_conditions(), tuple(range(21, 29)), 8.0)

    @classmethod
    def quick(cls) -> ComfortConfig:
        return cls(held_out_conditions()[1:3], (21, 22), 1.0)


def held_out_conditions() -> tuple[HeldOutCondition, ...]:
    """The six test conditions of the module docstring's rule."""
    classes, rpms = ("B", "C", "D"), (3300.0, 1200.0, 2400.0)
    return tuple(HeldOutCondition(51.0 + 15.0 * k, classes[k % 3], rpms[k % 3]) for k in range(6))


def expectation(params: VehicleParameters) -> dict[str, Any]:
    """The spectral prediction of the scenario of ``params`` for constant dampings: the best of
    :data:`BEST_CONSTANT_STEPS` evenly across the mounts' range on all mounts (least expected a_wb), and the
    expected changes (%) against c_min of a_wb, a_wphi and a_wtheta at the comfort law's dampings (its defaults at
    this speed; front pair, rear pair) and at the best constant (a_wb, and the larger of a_wphi's and a_wtheta's
    as ``best_pitch_roll_change``); ``capped``: the damping of least a_wb among those
    that keep a_wphi and a_wtheta within +:data:`GOAL_PITCH_ROLL` % of c_min's, with its a_wb change; where the
    law's expected pitch or roll change exceeds that, also ``pair_capped``: the same over front/rear pairs of
    :data:`PAIR_STEPS` dampings each (can damping per mount pair escape the trade-off?)."""
    m = params.mounts
    dampings = [float(c) for c in np.linspace(m.c_semi_min, m.c_semi_max, BEST_CONSTANT_STEPS)]
    law = make_law("comfort", m.c_semi_min, m.c_semi_max)
    law.bind_run(params.to_dict())
    c_law = law.damping_batch(np.zeros((1, 4)), np.zeros((1, 4)), np.zeros((1, 4)))[0]
    front, rear = float(c_law[0]), float(c_law[1])
    rms = {(c, c): predict_ride(params, c).rms for c in dampings}
    rms[front, rear] = predict_ride(params, [front, rear, rear, front]).rms

    def change(pair: tuple[float, float], figure: str) -> float:
        return 100.0 * (rms[pair][figure] / rms[m.c_semi_min, m.c_semi_min][figure] - 1.0)

    def capped(pairs: list[tuple[float, float]]) -> tuple[float, float]:
        within = [c for c in pairs if max(change(c, "a_wphi"), change(c, "a_wtheta")) <= GOAL_PITCH_ROLL]
        return min(within, key=lambda c: rms[c]["a_wb"])  # c_min itself is always within

    best = min(((c, c) for c in dampings), key=lambda c: rms[c]["a_wb"])
    cap = capped([(c, c) for c in dampings])
    law_pair = (front, rear)
    out: dict[str, Any] = {
        "best_constant": best[0],
        "best_a_wb_change": change(best, "a_wb"),
        "best_pitch_roll_change": max(change(best, "a_wphi"), change(best, "a_wtheta")),
        "comfort_front": front,
        "comfort_rear": rear,
        "comfort_a_wb_change": change(law_pair, "a_wb"),
        "comfort_a_wphi_change": change(law_pair, "a_wphi"),
        "comfort_a_wtheta_change": change(law_pair, "a_wtheta"),
        "capped": cap[0],
        "capped_a_wb_change": change(cap, "a_wb"),
    }
    if max(out["comfort_a_wphi_change"], out["comfort_a_wtheta_change"]) > GOAL_PITCH_ROLL:
        levels = [float(c) for c in np.linspace(m.c_semi_min, m.c_semi_max, PAIR_STEPS)]
        pairs = [(f, r) for f in levels for r in levels]
        for f, r in pairs:
            if (f, r) not in rms:
                rms[f, r] = predict_ride(params, [f, r, r, f]).rms
        pair_cap = capped(pairs)
        out |= {
            "pair_capped_front": pair_cap[0],
            "pair_capped_rear": pair_cap[1],
            "pair_capped_a_wb_change": change(pair_cap, "a_wb"),
            "pair_capped_a_wphi_change": change(pair_cap, "a_wphi"),
        }
    return out


def study_cases(
    params: VehicleParameters, config: ComfortConfig, spectral: bool = True
) -> tuple[list[Case], list[dict[str, Any]]]:
    """Every law of the section on every test condition and seed, and each condition's :func:`expectation`
    (``spectral=False``: none, and the best constant's case at c_min; the cases to check before a report)."""
    cases, expected = [], []
    for condition in config.conditions:
        p = condition.apply(params)
        e = expectation(p) if spectral else {"best_constant": p.mounts.c_semi_min}
        expected.append(e)
        for seed in config.seeds:
            run = p.replace(simulation={"duration": config.duration, "seed": seed})
            labels = {"condition": condition.name}
            for law in ("comfort", *REFERENCES):
                if law == "best constant":
                    cases.append(Case(run, "constant", {"c_constant": e["best_constant"]}, labels))
                else:
                    cases.append(Case(run, law, {}, labels))
    return cases, expected


def run_study(params: VehicleParameters, config: ComfortConfig) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The study rows (law ``best constant`` for the constant at the best damping) and the expectations."""
    cases, expected = study_cases(params, config)
    rows = run_cases(cases)
    for case, row in zip(cases, rows):
        if case.law == "constant":
            row["law"] = "best constant"
    return rows, expected


def change(rows: Sequence[Mapping[str, Any]], reference: str, law: str, column: str) -> Estimate:
    """Per-seed change of ``law`` against ``reference`` in % (positive = higher = worse), mean and 95 %."""
    d = paired_decrease(rows, reference, law, column)
    return Estimate(-d.mean, d.half_width, d.n)


def _dict(e: Estimate) -> dict[str, float]:
    return {"mean": e.mean, "half_width": e.half_width, "upper": e.mean + e.half_width, "n": e.n}


def summarize(
    rows: Sequence[Mapping[str, Any]], expected: Sequence[Mapping[str, Any]], config: ComfortConfig
) -> dict[str, Any]:
    """The section's numbers from the study rows: per condition the laws' mean figures and the comfort law's
    paired changes against each reference, and the goals' verdicts."""
    out: list[dict[str, Any]] = []
    for condition, e in zip(config.conditions, expected):
        members = [r for r in rows if r["condition"] == condition.name]
        means = {
            law: {f: float(np.mean(list(per_seed(members, law, col).values()))) for f, col in FIGURES}
            for law in ("comfort", *REFERENCES)
        }
        better = min(("fuzzy3", "fuzzy9"), key=lambda law: means[law]["a_wb"])
        comfort_c = np.mean([r["c_semi_mean_N_s_m"] for r in members if r["law"] == "comfort"])
        out.append(
            {
                "condition": condition.name,
                "speed_kmh": condition.speed_kmh,
                "road_class": condition.road_class,
                "rpm": condition.rpm,
                "best_constant_n_s_m": e["best_constant"],
                "spectral": dict(e),
                "comfort_c_semi_n_s_m": float(comfort_c),
                "means": means,
                "better_fuzzy": better,
                "change": {
                    ref: {f: _dict(change(members, ref, "comfort", col)) for f, col in FIGURES} for ref in REFERENCES
                },
                "vs_better_fuzzy": _dict(change(members, better, "comfort", "a_wb_m_s2")),
                # the references' own pitch and roll changes against passive (do they keep the goal where comfort
                # does not?)
                "reference_motion": {
                    f: {law: _dict(change(members, "passive", law, col)) for law in ("fuzzy3", "fuzzy9")}
                    for f, col in FIGURES[1:]
                },
                "better_fuzzy_a_wb": _dict(change(members, "passive", better, "a_wb_m_s2")),
                # the references against passive, and against the best constant (does a reference beat every
                # constant damping here, by its timing?)
                "reference_a_wb": {
                    law: _dict(change(members, "passive", law, "a_wb_m_s2")) for law in REFERENCES[1:-1]
                },
                "reference_pitch": {
                    law: _dict(change(members, "passive", law, "a_wphi_rad_s2")) for law in REFERENCES[1:-1]
                },
                "best_constant_vs": {
                    law: _dict(change(members, law, "best constant", "a_wb_m_s2")) for law in REFERENCES[1:-1]
                },
            }
        )
    wb = [c["change"]["passive"]["a_wb"] for c in out]
    goals: dict[str, Any] = {
        "never_worse_than_passive": all(e["upper"] <= GOAL_VS_PASSIVE for e in wb),
        "worst_upper_vs_passive": max(e["upper"] for e in wb),
        "mean_decrease_vs_passive": -float(np.mean([e["mean"] for e in wb])),
        "mean_decrease_met": -float(np.mean([e["mean"] for e in wb])) >= GOAL_MEAN_DECREASE,
        "worst_upper_vs_better_fuzzy": max(c["vs_better_fuzzy"]["upper"] for c in out),
        "never_worse_than_fuzzy": all(c["vs_better_fuzzy"]["upper"] <= GOAL_VS_FUZZY for c in out),
        "worst_pitch_roll_vs_passive": max(
            c["change"]["passive"][f]["mean"] for c in out for f in ("a_wphi", "a_wtheta")
        ),
    }
    goals["pitch_roll_met"] = goals["worst_pitch_roll_vs_passive"] <= GOAL_PITCH_ROLL
    return {
        "conditions": out,
        "goals": goals,
        "seeds": list(config.seeds),
        "duration_s": config.duration,
        "settings": dict(COMFORT_TUNED),
    }


def compute(params: VehicleParameters, config: ComfortConfig) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The section's numbers and the study rows behind them."""
    rows, expected = run_study(params, config)
    return summarize(rows, expected, config), rows


def _ci(e: Mapping[str, float]) -> str:
    if not np.isfinite(e["half_width"]):
        return f"{e['mean']:+.2f}"
    return f"{e['mean']:+.2f} ± {e['half_width']:.2f}"


def _yes(ok: bool) -> str:
    return "met" if ok else "NOT met"


def markdown(numbers: Mapping[str, Any]) -> list[str]:
    """The section "A law that helps everywhere" (markdown lines)."""
    s = numbers["settings"]
    conditions, goals = numbers["conditions"], numbers["goals"]
    lines = [
        "## A law that helps everywhere",
        "",
        "The sections above say what a law must do on this car: its mean damping is what counts, and whether "
        "damping helps depends on the band the road feeds, which the wheelbase filter sets by the speed. The "
        "`comfort` law (`shems-sim --law comfort`) schedules the damping on the vehicle speed, which it reads "
        "from the run (`road.speed_kmh` of the run_info's parameters; in a car, the speed on its bus), and it "
        "does so per mount pair, because the spectral prediction finds the two pairs' harmful speeds apart: the "
        "front pair (mounts 1 and 4, ahead of the engine's centre of gravity) is left at "
        f"{_level(s['window_damping'])} within "
        f"{s['front_window_center']:.4g} ± {s['front_window_half_width']:.3g} km/h, the rear pair (mounts 2 and 3) "
        f"within {s['rear_window_center']:.4g} ± {s['rear_window_half_width']:.3g} km/h, where the road feeds the "
        "engine-mode band and damping fills the absorber's notch; beyond each window the damping ramps linearly "
        f"over {s['window_ramp']:.3g} km/h to {_level(s['outside_damping'])}, where damping takes "
        "energy out of wheel hop. At high speed that damping raises pitch (the goal allows +1 %), so the law caps "
        f"both pairs' damping above {s['cap_speed']:.4g} km/h: the cap falls linearly over {s['cap_ramp']:.3g} "
        f"km/h to {_level(s['cap_damping'])} and stays there. The windows, the ramp and the cap come from "
        "`shems-study tune` on training conditions only (class C, 40-130 km/h every 5 km/h, 1780 rpm, seeds 1-4; "
        "then the cap alone again on 90-130 km/h, the windows and the ramp held; then the windows and the ramp "
        "again on 60-100 km/h every 2.5 km/h, the cap held; "
        "mean a_wb, with a_wb held to passive's and a_wphi and a_wtheta within +1 % of passive on every training "
        "speed by `--limit a_wb=0 --limit a_wphi=1 --limit a_wtheta=1`; `launch_scripts/tune_comfort.sh`, "
        "`shems_controller/comfort_tuned.yaml`); the two levels are set by design, where the spectral prediction "
        "puts the best damping (c_min where damping hurts, c_max wherever it helps and pitch allows).",
        "",
        "Test conditions fixed by a rule written down before the run (speeds 51 + 15 k km/h, off the training "
        "grids; classes B, C, D with 3300, 1200, 2400 rpm in turn; the training saw class C and 1780 rpm only), "
        f"test seeds {', '.join(map(str, numbers['seeds']))} (training 1-4), {numbers['duration_s']:g} s per case. "
        "The earlier rounds' test sets (speeds 43 + 15 k km/h, seeds 7-10; 47 + 15 k km/h, seeds 11-18) were "
        "looked at while this design was made and tuned, so they are validation sets and not reported as tests "
        "here. Change (%) of the comfort law "
        "against each reference, paired by seed, mean ± 95 % interval, positive = higher = worse; 'best "
        "constant' is the constant damping the spectral prediction finds best for the condition (of nine across "
        "the range, on all mounts).",
        "",
        "| condition | comfort c_semi front / rear (N s/m) | best constant (N s/m) | comfort a_wb (m/s^2) "
        "| a_wb vs passive | expected | "
        + " | ".join(f"a_wb vs {LABELS[r]}" for r in REFERENCES[1:])
        + " | a_wphi vs passive | expected | a_wtheta vs passive |",
        "|---|---|---|---|---|---|" + "---|" * (len(REFERENCES) - 1) + "---|---|---|",
    ]
    for c in conditions:
        cells = [
            c["condition"],
            f"{c['spectral']['comfort_front']:.0f} / {c['spectral']['comfort_rear']:.0f}",
            f"{c['best_constant_n_s_m']:.0f}",
            f"{c['means']['comfort']['a_wb']:.4f}",
            _ci(c["change"]["passive"]["a_wb"]),
            f"{c['spectral']['comfort_a_wb_change']:+.2f}",
            *(_ci(c["change"][r]["a_wb"]) for r in REFERENCES[1:]),
            _ci(c["change"]["passive"]["a_wphi"]),
            f"{c['spectral']['comfort_a_wphi_change']:+.2f}",
            _ci(c["change"]["passive"]["a_wtheta"]),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "'expected': the spectral prediction's change against c_min at the comfort law's dampings, free of the "
        "seeds' spread.",
    ]
    worst_passive = max(conditions, key=lambda c: c["change"]["passive"]["a_wb"]["upper"])
    worst_fuzzy = max(conditions, key=lambda c: c["vs_better_fuzzy"]["upper"])
    worst_pr = max(
        ((c, f) for c in conditions for f in ("a_wphi", "a_wtheta")),
        key=lambda cf: cf[0]["change"]["passive"][cf[1]]["mean"],
    )
    lines += [
        "",
        "Goals on the test conditions:",
        "",
        f"- a_wb never worse than passive (upper end of the interval <= +{GOAL_VS_PASSIVE:g} %): "
        f"{_yes(goals['never_worse_than_passive'])}; the highest upper end is {goals['worst_upper_vs_passive']:+.2f} % "
        f"({worst_passive['condition']}).",
        f"- a_wb at least {GOAL_MEAN_DECREASE:g} % below passive on average: {_yes(goals['mean_decrease_met'])}; "
        f"{goals['mean_decrease_vs_passive']:.2f} % over the {len(conditions)} conditions.",
        f"- never worse than the better of Table 1 and Table 2 by more than {GOAL_VS_FUZZY:g} % (upper end): "
        f"{_yes(goals['never_worse_than_fuzzy'])}; the highest upper end is "
        f"{goals['worst_upper_vs_better_fuzzy']:+.2f} % ({worst_fuzzy['condition']}, against "
        f"{LABELS[worst_fuzzy['better_fuzzy']]}).",
        f"- a_wphi and a_wtheta not worse than passive by more than {GOAL_PITCH_ROLL:g} %: "
        f"{_yes(goals['pitch_roll_met'])}; the largest change is {goals['worst_pitch_roll_vs_passive']:+.2f} % "
        f"({worst_pr[1]}, {worst_pr[0]['condition']}).",
        "",
    ]
    lines += _where_it_loses(conditions)
    return lines


def _level(fraction: float) -> str:
    """A damping level of the law's settings (a fraction of [c_min, c_max]) in words."""
    if fraction == 0.0:
        return "c_min (the passive law exactly)"
    if fraction == 1.0:
        return "c_max"
    return f"{fraction:.3g} of the damping range"


def _dampings(e: Mapping[str, Any]) -> str:
    """The law's dampings of a condition: one number when both pairs agree, else front / rear (N s/m)."""
    if e["comfort_front"] == e["comfort_rear"]:
        return f"{e['comfort_front']:.0f} N s/m"
    return f"{e['comfort_front']:.0f} / {e['comfort_rear']:.0f} N s/m (front / rear)"


def _where_it_loses(conditions: Sequence[Mapping[str, Any]]) -> list[str]:
    """Where the comfort law misses a goal or is beaten on a_wb beyond the interval, each with its reason."""
    out = []
    for c in conditions:
        e, wb = c["spectral"], c["change"]["passive"]["a_wb"]
        if wb["upper"] > GOAL_VS_PASSIVE:
            why = (
                f"the law's damping costs that much: the spectral prediction expects "
                f"{e['comfort_a_wb_change']:+.2f} % at its {_dampings(e)}"
                if e["comfort_a_wb_change"] > GOAL_VS_PASSIVE
                else f"an interval too wide to show the bound with {wb['n']} seeds: the spectral prediction expects "
                f"{e['comfort_a_wb_change']:+.2f} % at the law's {_dampings(e)}"
            )
            out.append(
                f"- {c['condition']}: against passive a_wb changes by {_ci(wb)} % (upper end "
                f"{wb['upper']:+.2f} %): {why}, {e['best_a_wb_change']:+.2f} % at the best constant "
                f"({e['best_constant']:.0f} N s/m)."
            )
        for r in REFERENCES[1:]:
            d = c["change"][r]["a_wb"]
            if d["mean"] - d["half_width"] <= 0.0:
                continue
            why = (
                f"the spectral prediction expects {e['comfort_a_wb_change']:+.2f} % against c_min at the law's "
                f"{_dampings(e)}, {e['best_a_wb_change']:+.2f} % at the best constant ({e['best_constant']:.0f} N s/m)"
            )
            if e["best_pitch_roll_change"] > GOAL_PITCH_ROLL and e["best_a_wb_change"] < e["comfort_a_wb_change"]:
                why += (
                    f", which would raise pitch or roll by {e['best_pitch_roll_change']:+.2f} %: the law's cap holds "
                    f"pitch and roll instead, and within +{GOAL_PITCH_ROLL:g} % a constant damping lowers a_wb by at "
                    f"most {-e['capped_a_wb_change']:.2f} % ({e['capped']:.0f} N s/m)"
                )
                if r != "best constant" and -e["capped_a_wb_change"] < -c["reference_a_wb"][r]["mean"] - GOAL_VS_FUZZY:
                    why += (
                        f" while {LABELS[r]} lowers it by {-c['reference_a_wb'][r]['mean']:.2f} % (raising pitch by "
                        f"{_ci(c['reference_pitch'][r])} %): no constant damping keeps pitch and roll within "
                        f"+{GOAL_PITCH_ROLL:g} % and comes within {GOAL_VS_FUZZY:g} % of it here"
                    )
                elif r != "best constant" and e["capped_a_wb_change"] < e["comfort_a_wb_change"]:
                    why += (
                        f", enough against {LABELS[r]} ({-c['reference_a_wb'][r]['mean']:.2f} %): the tuned cap is "
                        "lower here than pitch and roll require"
                    )
            elif e["best_a_wb_change"] < e["comfort_a_wb_change"]:
                why += ": the schedule misses this condition's best damping"
            if r != "best constant":
                bc = c["best_constant_vs"][r]
                if bc["mean"] - bc["half_width"] > 0.0:
                    why += (
                        f"; {LABELS[r]} beats the best constant too, by {_ci(bc)} % (upper end {bc['upper']:+.2f} %): "
                        "its timing, which no constant damping has"
                    )
            out.append(f"- {c['condition']}: {LABELS[r]} is lower by {d['mean']:.2f} ± {d['half_width']:.2f} %: {why}.")
        for figure in ("a_wphi", "a_wtheta"):
            motion = c["change"]["passive"][figure]
            if motion["mean"] <= GOAL_PITCH_ROLL:
                continue
            name = {"a_wphi": "pitch", "a_wtheta": "roll"}[figure]
            fuzzy = ", ".join(
                f"{LABELS[law]} {_ci(c['reference_motion'][figure][law])} %" for law in ("fuzzy3", "fuzzy9")
            )
            line = (
                f"- {c['condition']}: {figure} ({name}) rises by {_ci(motion)} %: here every damping that lowers a_wb "
                f"raises {name}. Keeping a_wphi and a_wtheta within +{GOAL_PITCH_ROLL:g} % would cap a constant "
                f"damping at {e['capped']:.0f} N s/m (spectral prediction), where a_wb falls by "
                f"{-e['capped_a_wb_change']:.2f} % instead of {-e['comfort_a_wb_change']:.2f} %"
            )
            if "pair_capped_front" in e:
                line += (
                    f"; damping the pairs apart does not escape it: the best of {PAIR_STEPS} x {PAIR_STEPS} front / "
                    f"rear dampings within the cap, {e['pair_capped_front']:.0f} / {e['pair_capped_rear']:.0f} N s/m, "
                    f"lowers a_wb by {-e['pair_capped_a_wb_change']:.2f} % (a_wphi "
                    f"{e['pair_capped_a_wphi_change']:+.2f} %)"
                )
            line += f"; the fuzzy laws raise {name} too ({fuzzy})."
            fuzzy_decrease = -c["better_fuzzy_a_wb"]["mean"]
            both = -e["capped_a_wb_change"] >= fuzzy_decrease - GOAL_VS_FUZZY
            line += (
                f" {LABELS[c['better_fuzzy']]} lowers a_wb by {fuzzy_decrease:.2f} % here, so "
                + (
                    "the capped damping would meet both goals"
                    if both
                    else f"no constant damping meets both the {name} goal and the goal against Table 1 / Table 2"
                )
                + " at this condition. The law's cap, tuned to keep pitch and roll within "
                f"+{GOAL_PITCH_ROLL:g} % on the training speeds, gives {_dampings(e)} here, where the spectral "
                f"prediction expects a_wphi {e['comfort_a_wphi_change']:+.2f} % and a_wtheta "
                f"{e['comfort_a_wtheta_change']:+.2f} %."
            )
            out.append(line)
    if not out:
        return ["The comfort law meets every goal in every test condition.", ""]
    return ["Where it still loses, and why:", "", *out, ""]
