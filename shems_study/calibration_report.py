"""The findings report's section "Can the paper's Table 3 be reproduced?", computed from the calibration's JSON.

``python -m shems_study.calibration_report MAIN.json [COMPARE.json] [--coherence OTHER.json ...] --elapsed S
[--snapshot OUT.json]`` prints the section (Markdown) from the record of ``shems-study calibrate`` (MAIN: the
preferred rotational weighting; COMPARE: the other one, whose best fit is quoted beside it; each OTHER: MAIN's
weighting with another left/right track coherence, ``--track-coherence``) and writes the combined record as the
snapshot the findings report reads (``docs/findings/calibration.json``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from shems_analysis.spectral import predict_ride
from shems_plant.params import defaults

from .calibrate import FIGURES, PAPER_TABLE1, PAPER_TABLE2

#: The snapshot beside docs/findings/FINDINGS.md that the findings report renders the section from.
SNAPSHOT = Path(__file__).resolve().parents[1] / "docs" / "findings" / "calibration.json"
TITLE = "## Can the paper's Table 3 be reproduced?"
#: The paper's printed decreases (Table 3) and those on its Table 1 basis, %.
PAPER_PRINTED = {"a_wb": 8.69, "a_wphi": 7.52, "a_wtheta": 7.54}
PAPER_T1_BASIS = {f: 100.0 * (1.0 - PAPER_TABLE2["fuzzy9"][f] / PAPER_TABLE1["fuzzy3"][f]) for f in FIGURES}


def _pm(mean: float, half: float, decimals: int = 4) -> str:
    return f"{mean:.{decimals}f} ± {half:.{decimals}f}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return [
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *("| " + " | ".join(r) + " |" for r in rows),
    ]


def verdict(record: Mapping[str, Any]) -> str:
    """One or two sentences from the numbers: does a good fit to Table 1 give Table 2's decrease?"""
    held = record["held_out"]
    spread = held["good_fit_decrease_range_percent"]
    bound = record.get("upper_bound", {}).get("best", {}).get("check", {}).get("decrease_fuzzy9_vs_fuzzy3_percent")
    paper = PAPER_T1_BASIS["a_wb"]
    if not record["converged"]:
        return (
            f"No plausible car fits Table 1 within {100 * record['settings']['tolerance']:g} % with this model and "
            f"weighting, so Table 3 is not reproduced; the best fit predicts a Table 2 decrease of a_wb of "
            f"{held['best_decrease_percent']['a_wb']:.2f} % against the paper's {paper:.2f} %."
        )
    top = max(spread["a_wb"][1], bound["a_wb"] if bound else -math.inf)
    reached = top >= paper
    return (
        ("Partly: " if reached else "No: ")
        + f"plausible cars reproduce the paper's Table 1 row (within {100 * record['settings']['tolerance']:g} % on "
        f"all three figures, {len(record['good_fits'])} distinct fits), but the held-out Table 2 row does not follow: "
        f"the good fits predict a decrease of a_wb from {spread['a_wb'][0]:.2f} to {spread['a_wb'][1]:.2f} % "
        f"(pitch {spread['a_wphi'][0]:.2f} to {spread['a_wphi'][1]:.2f} %, roll {spread['a_wtheta'][0]:.2f} to "
        f"{spread['a_wtheta'][1]:.2f} %) where the paper reports {paper:.2f} % ({PAPER_PRINTED['a_wb']:.2f} % as "
        f"printed), and the largest decrease found anywhere in the plausible box is "
        + (f"{bound['a_wb']:.2f} %" if bound else "not searched")
        + (". The paper's decrease lies within reach of this model only at the edge found." if reached else ".")
    )


def section(record: Mapping[str, Any]) -> list[str]:
    """The section's Markdown lines (with the other weighting's and the other coherences' fits when the record
    holds them: ``rotational_comparison``, ``coherence_comparison``)."""
    compare = record.get("rotational_comparison")
    td = record["time_domain"]
    held = record["held_out"]
    s = record["settings"]
    weighting = record.get("rotational_weighting", "We")
    elapsed = record.get("calibration_elapsed_s", record.get("elapsed_s", 0.0))
    lines = [
        TITLE,
        "",
        f"Calibration run time: {elapsed / 60:.1f} min ({record.get('machine', 'a shared 2-core machine')}); "
        "`launch_scripts/calibrate.sh` reproduces it (snapshot: `docs/findings/calibration.json`, the best car: "
        "`docs/findings/calibrated_car.yaml`).",
        "",
        f"The paper's vehicle data are not public. `shems_plant/plausible.yaml` declares every parameter the paper "
        f"does not give with a plausible passenger-car range ({len(record['varied'])} of them, the fuzzy input "
        f"scales and the road band of eq. 12 included); `shems-study calibrate` fits them to the paper's Table 1 "
        f"row with a pull towards the nominal car, from {s['starts']} starts, and checks every fit in the time "
        f"domain on {len(s['check_seeds'])} seeds the fit did not use ({s['duration']:g} s each). Table 2's row is "
        f"held out. Rotational figures: {'unweighted' if weighting == 'none' else 'ISO 2631-1 We'}. " + verdict(record),
        "",
        "### The paper's six numbers beside the best fit (time domain, mean ± 95 % interval over "
        f"{len(td['seeds'])} seeds {td['seeds'][0]}-{td['seeds'][-1]})",
        "",
    ]
    rows = []
    for law, paper, label in (
        ("fuzzy3", PAPER_TABLE1["fuzzy3"], "Table 1 (fitted)"),
        ("fuzzy9", PAPER_TABLE2["fuzzy9"], "Table 2 (held out)"),
    ):
        for f in FIGURES:
            value, half = td[law][f], td[law]["half_width"][f]
            rows.append([label, f, f"{paper[f]:.4f}", _pm(value, half), f"{100 * (value / paper[f] - 1):+.1f} %"])
    lines += _table(["row", "figure", "paper", "best fit", "fit vs paper"], rows)
    lines += [
        "",
        f"Passive mounts on the same car: a_wb {td['passive']['a_wb']:.4f}, a_wphi {td['passive']['a_wphi']:.4f}, "
        f"a_wtheta {td['passive']['a_wtheta']:.4f}. Mean c_semi: fuzzy3 {td['fuzzy3']['c_semi_mean_N_s_m']:.0f}, "
        f"fuzzy9 {td['fuzzy9']['c_semi_mean_N_s_m']:.0f} N s/m.",
        "",
        "Table 2 vs Table 1, decrease (%), paired over the same seeds:",
        "",
    ]
    lines += _table(
        ["figure", "paper as printed", "paper, Table 1 basis", "best fit (held out)", "range over good fits"],
        [
            [
                f,
                f"{PAPER_PRINTED[f]:.2f}",
                f"{PAPER_T1_BASIS[f]:.2f}",
                _pm(held["best_decrease_percent"][f], held["best_decrease_half_width_percent"][f], 2),
                (
                    "{:.2f} .. {:.2f}".format(*held["good_fit_decrease_range_percent"][f])
                    if held["good_fit_decrease_range_percent"]
                    else "no good fit"
                ),
            ]
            for f in FIGURES
        ],
    )
    best = record["best"]["parameters"]
    lines += ["", "### The fitted car against nominal and range", ""]
    lines += _table(
        ["parameter", "fitted", "nominal", "range", "position in range"],
        [
            [k, f"{v['value']:.4g}", f"{v['nominal']:.4g}", f"{v['lo']:.4g} .. {v['hi']:.4g}", f"{_position(v):.2f}"]
            for k, v in best.items()
        ],
    )
    good = [f for f in record["fits"] if f["start"] in record["good_fits"]]
    lines += [
        "",
        f"### How unique is the answer: {len(good)} of {len(record['fits'])} starts give a good fit "
        f"(every figure within {100 * s['tolerance']:g} % of Table 1 in expectation and in the check)",
        "",
    ]
    lines += _table(
        [
            "start",
            "good",
            "a_wb",
            "a_wphi",
            "a_wtheta",
            "T2 vs T1 a_wb (%)",
            "mean c_semi fuzzy3 / fuzzy9",
            "z_scale, v_scale",
        ],
        [
            [
                str(f["start"]),
                "yes" if f["start"] in record["good_fits"] else "no",
                *(f"{f['check']['fuzzy3'][n]:.4f}" for n in FIGURES),
                _pm(
                    f["check"]["decrease_fuzzy9_vs_fuzzy3_percent"]["a_wb"],
                    f["check"]["decrease_half_width_percent"]["a_wb"],
                    2,
                ),
                f"{f['check']['fuzzy3']['c_semi_mean_N_s_m']:.0f} / {f['check']['fuzzy9']['c_semi_mean_N_s_m']:.0f}",
                _scales(f["parameters"]),
            ]
            for f in record["fits"]
            if f["check"]
        ],
    )
    bound = record.get("upper_bound")
    if bound:
        b = bound["best"]
        decrease = b["check"]["decrease_fuzzy9_vs_fuzzy3_percent"]
        half = b["check"]["decrease_half_width_percent"]
        lines += [
            "",
            "### Upper bound: the largest Table 2 vs Table 1 decrease in the plausible box (fit or not)",
            "",
            f"Over {bound['samples']} cars (Sobol points of the whole box and the wheel-hop edge cars of "
            f"`calibrate.edge_cars`; screened on seeds {bound['screen_seeds']}, the "
            f"best {len(bound['confirmed'])} rerun on the check seeds), the largest decrease of a_wb is "
            f"{_pm(decrease['a_wb'], half['a_wb'], 2)} % (pitch {decrease['a_wphi']:.2f} %, roll "
            f"{decrease['a_wtheta']:.2f} %) against the paper's {PAPER_T1_BASIS['a_wb']:.2f} %; that car's Table 1 "
            f"figures are a_wb {b['check']['fuzzy3']['a_wb']:.4f}, a_wphi {b['check']['fuzzy3']['a_wphi']:.4f}, "
            f"a_wtheta {b['check']['fuzzy3']['a_wtheta']:.4f}. Its parameters: "
            + ", ".join(f"{k} {v:.4g}" for k, v in b["values"].items())
            + ("" if len(b["values"]) == len(record["varied"]) else " (the others nominal)")
            + ". A sample of the box, not its maximum: corners and edges between the samples were not searched, so "
            "the model may reach more there; the number is the largest decrease found, not a proven bound.",
        ]
    if compare:
        c = compare["time_domain"]["fuzzy3"]
        lines += [
            "",
            "### Which rotational weighting the fit prefers",
            "",
            f"With the rotational figures {_weighting_words(compare.get('rotational_weighting', 'We'))} "
            f"the best of {len(compare['fits'])} fits reaches a_wb {c['a_wb']:.4f}, a_wphi {c['a_wphi']:.4f}, "
            f"a_wtheta {c['a_wtheta']:.4f} against the paper's {PAPER_TABLE1['fuzzy3']['a_wb']}, "
            f"{PAPER_TABLE1['fuzzy3']['a_wphi']}, {PAPER_TABLE1['fuzzy3']['a_wtheta']} ({compare['message']}); "
            f"the fit prefers {'unweighted' if weighting == 'none' else 'We-weighted'} rotational figures.",
        ]
    lines += _coherence_lines(record)
    lines += [
        "",
        "Not varied: the road class (C), the speed and engine speed the paper gives, and the mount layout; see "
        "`shems_plant/plausible.yaml`.",
        "",
    ]
    return lines


def _worst(record: Mapping[str, Any]) -> float:
    """Largest |checked / target - 1| of a calibration's best fit."""
    return max(abs(r) for figures in record["best"]["residuals"].values() for r in figures.values())


def _coherence_lines(record: Mapping[str, Any]) -> list[str]:
    """The fits of the track coherences compared (none: no lines): which one fits Table 1 best, and what each
    predicts for Table 2."""
    others = record.get("coherence_comparison") or []
    if not others:
        return []
    rows = []
    for r in (record, *others):
        check, held = r["time_domain"]["fuzzy3"], r["held_out"]
        rows.append(
            [
                r.get("track_coherence", "independent"),
                f"{len(r['good_fits'])} of {len(r['fits'])}",
                *(f"{check[f]:.4f}" for f in FIGURES),
                f"{100 * _worst(r):.1f} %",
                _pm(held["best_decrease_percent"]["a_wb"], held["best_decrease_half_width_percent"]["a_wb"], 2),
            ]
        )
    weighting = record.get("rotational_weighting", "We")
    identical = defaults().replace(road={"track_coherence": "identical"})
    roll = predict_ride(identical, 0.0, rotational=weighting).rms["a_wtheta"] / PAPER_TABLE1["fuzzy3"]["a_wtheta"]
    preferred = min((record, *others), key=_worst)
    name = preferred.get("track_coherence", "independent")
    runner_up = min(_worst(r) for r in (record, *others) if r is not preferred)
    td = preferred["time_domain"]["fuzzy3"]
    resolved = max(td["half_width"][f] / v for f, v in PAPER_TABLE1["fuzzy3"].items())  # the check's 95 %
    return [
        "",
        "### Which left/right track coherence the fit prefers",
        "",
        "Eq. (12) does not say how the left and right tracks relate; `road.track_coherence` offers independent "
        "phases (the default), identical tracks and the coherence of an isotropic surface (Dodds and Robson 1973: "
        "coherent at wavelengths long against the track, incoherent at short ones; no free parameter). Each was "
        f"fitted as above ({_weighting_words(weighting)} rotational figures); identical tracks feed no roll "
        f"(a_wtheta is the engine line's alone: {roll:.1g} of the paper's on the nominal car, passive) and are not "
        "fitted. Best fit of each, time-domain check of Table 1 and the held-out Table 2 vs Table 1 decrease:",
        "",
        *_table(
            ["tracks", "good fits", "a_wb", "a_wphi", "a_wtheta", "worst vs paper", "T2 vs T1 a_wb (%)"],
            rows,
        ),
        "",
        f"The fit prefers {name} tracks (the smallest worst residual against Table 1, {100 * _worst(preferred):.1f} "
        f"against {100 * runner_up:.1f} %"
        + (
            f"; a difference within the check's 95 % half-width of {100 * resolved:.1f} %, so the seeds do not "
            "tell the two apart)"
            if runner_up - _worst(preferred) <= resolved
            else ")"
        )
        + f"; the sections above are for {record.get('track_coherence', 'independent')} tracks.",
    ]


def _scales(parameters: Mapping[str, Mapping[str, float]]) -> str:
    if "law.z_scale" not in parameters:
        return "defaults"
    return f"{parameters['law.z_scale']['value'] * 1e3:.2f} mm, {parameters['law.v_scale']['value']:.3f} m/s"


def _weighting_words(weighting: str) -> str:
    return "weighted by We" if weighting == "We" else "unweighted"


def _position(v: Mapping[str, float]) -> float:
    lo, hi, x = v["lo"], v["hi"], v["value"]
    if lo > 0:
        return math.log(x / lo) / math.log(hi / lo)
    return (x - lo) / (hi - lo)


def _compact(other: Mapping[str, Any]) -> dict[str, Any]:
    """What the section quotes of another calibration's record, without the optimiser histories."""
    keys = ("time_domain", "held_out", "message", "rotational_weighting", "track_coherence", "best", "fits")
    out = {k: other[k] for k in (*keys, "good_fits") if k in other}
    out["fits"] = [{k: v for k, v in fit.items() if k != "history"} for fit in out.get("fits", [])]
    out["best"] = {k: v for k, v in out["best"].items() if k != "history"}
    return out


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m shems_study.calibration_report", description=__doc__)
    p.add_argument("main", type=Path)
    p.add_argument("compare", type=Path, nargs="?")
    p.add_argument(
        "--coherence", type=Path, action="append", default=[], metavar="OTHER", help="a fit with other track coherence"
    )
    p.add_argument("--elapsed", type=float, required=True, metavar="S", help="the whole calibration's wall time, s")
    p.add_argument("--machine", default="a shared 2-core machine", help="how the time was measured")
    p.add_argument("--snapshot", type=Path, help="write the combined record here (docs/findings/calibration.json)")
    args = p.parse_args(argv)
    record = json.loads(args.main.read_text(encoding="utf-8"))
    compare = json.loads(args.compare.read_text(encoding="utf-8")) if args.compare else None
    record["calibration_elapsed_s"] = args.elapsed
    record["machine"] = args.machine
    if compare is not None:
        record["rotational_comparison"] = _compact(compare)
    record["coherence_comparison"] = [_compact(json.loads(path.read_text(encoding="utf-8"))) for path in args.coherence]
    if args.snapshot:
        args.snapshot.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    print("\n".join(section(record)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
