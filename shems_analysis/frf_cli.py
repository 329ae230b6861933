"""``shems-frf``: frequency responses of the vehicle model and the spectral ride prediction (no simulation).

Without ``--predict``: the complex responses per unit input (road height under each wheel, m; engine
F_ez, N; M_ex and M_ey, N m) of the body and engine accelerations, mount relative displacements and
forces transmitted to the body, for each constant c_semi. With ``--predict``: the expected ISO 2631-1
weighted r.m.s. (a_wb, a_wphi, a_wtheta, a_v) of the scenario per c_semi, from the ISO 8608 road
spectrum and the engine line, with the contributions of the 1/3-octave bands.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from shems_msgs_py.files import output_status, write_atomic
from shems_plant.frequency import INPUTS, RIGID_BODY, FrequencyResponse, frequency_response, zero_by_symmetry
from shems_plant.model import assemble
from shems_plant.modes import modes
from shems_plant.params import ParameterError, VehicleParameters, load

from ._cli import PlotDirError, bounded, check_plot_dir, directory, write_figures
from .report import SIGNALS
from .spectral import DEFAULT_POINTS, RidePrediction, band_comparison, predict_ride

#: Default FRF grid: 0.1..100 Hz covers the road band (0.23-60 Hz by default), the engine line (59 Hz)
#: and the ISO 2631-1 weighting band (0.4-100 Hz) with 400 logarithmic points (~130 per decade).
F_MIN, F_MAX, FRF_POINTS = 0.1, 100.0, 400
#: Output groups of the FRF records: (name, attribute of FrequencyResponse, output names, unit per input).
QUANTITIES = (
    ("acceleration", "acceleration", RIGID_BODY, "m/s^2 or rad/s^2"),
    ("mount_displacement", "mount_displacement", ("mount_1", "mount_2", "mount_3", "mount_4"), "m"),
    ("mount_force", "mount_force", ("mount_1", "mount_2", "mount_3", "mount_4"), "N"),
)
_HERTZ, _POINTS = bounded(float, 0.0, strict=True, unit="Hz"), bounded(int, 2)
#: Frequencies the FRFs may be asked for, Hz: 1 mHz (a 17 min period, quasi-static for every mode of the car)
#: to 10 kHz (above the 2nd engine order of the fastest engine the parameters allow, 1e5 rpm: 3.3 kHz); the
#: rigid-body model and the ISO 2631-1 weightings (0.4-100 Hz) mean nothing far outside, and at 1e-300 or
#: 1e300 Hz the response arithmetic over- or underflows to NaN.
FRF_BAND = (1e-3, 1e4)
#: Most frequency points x damping values of one call (grid or prediction integral): 20000 is 5 dampings at
#: 4000 points, 1300 per decade over the default band, ten times the default's resolution; the output (JSON
#: ~100 values per point and damping) stays below ~100 MB and a run below a few CPU seconds, where 2e6
#: points took over 60 s and 1e8 asked for 149 GiB.
MAX_GRID_VALUES = 20_000
INPUT_UNITS = {
    "road_fl": "m",
    "road_fr": "m",
    "road_rl": "m",
    "road_rr": "m",
    "F_ez": "N",
    "M_ex": "N m",
    "M_ey": "N m",
}


def response_unit(quantity: str, output: str, input_name: str) -> str:
    """Unit of a response of the CSV (output per unit input), e.g. "(m/s^2)/m", "(rad/s^2)/(N m)", "N/N"."""
    if quantity == "acceleration":
        out = "m/s^2" if output.startswith("z") else "rad/s^2"  # z_b, z_e translate; phi, theta rotate
    else:
        out = "m" if quantity == "mount_displacement" else "N"

    def group(unit: str) -> str:
        return f"({unit})" if "/" in unit or " " in unit else unit

    return f"{group(out)}/{group(INPUT_UNITS[input_name])}"


class UsageError(ValueError):
    """A bad command-line value; the message names the option."""


def _damping_list(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers (N s/m), got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"non-finite value in {text!r}")
    return values


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="shems-frf", description=__doc__.split(":", 1)[1].strip())
    p.add_argument(
        "--c-semi",
        type=_damping_list,
        metavar="C1,C2,...",
        help="constant semi-active damping values, N s/m (default: c_min, c_min + (c_max - c_min)/4, ..., c_max)",
    )
    p.add_argument("--params", metavar="FILE", help="YAML overriding the shipped vehicle/scenario defaults")
    p.add_argument("--predict", action="store_true", help="spectral ride prediction instead of the FRFs")
    p.add_argument("--f-min", type=_HERTZ, help=f"FRF grid start, Hz (default {F_MIN})")
    p.add_argument("--f-max", type=_HERTZ, help=f"FRF grid end, Hz (default {F_MAX})")
    p.add_argument(
        "--points",
        type=_POINTS,
        help=f"logarithmic grid points (default {FRF_POINTS} for the FRFs, "
        f"{DEFAULT_POINTS} for the prediction's integral)",
    )
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="JSON on stdout")
    out.add_argument("--csv", metavar="FILE", help="CSV records to FILE ('-' for stdout)")
    p.add_argument(
        "--plot",
        type=directory,
        metavar="DIR",
        help="write PNG figures (|H| of body accelerations, cumulative weighted r.m.s.)",
    )
    return p


def damping_values(args: argparse.Namespace, params: VehicleParameters) -> list[float]:
    """The --c-semi values, checked against the mounts' range; default the quarter sweep of the range."""
    lo, hi = params.mounts.c_semi_min, params.mounts.c_semi_max
    if args.c_semi is None:
        return [lo + i * (hi - lo) / 4 for i in range(5)]
    outside = [c for c in args.c_semi if not lo <= c <= hi]
    if outside:
        raise UsageError(f"--c-semi: {outside} outside the mounts' range [{lo:g}, {hi:g}] N s/m")
    return args.c_semi


def frf_grid(args: argparse.Namespace) -> np.ndarray:
    """The FRF frequencies, Hz."""
    f_min = F_MIN if args.f_min is None else args.f_min
    f_max = F_MAX if args.f_max is None else args.f_max
    for option, value in (("--f-min", f_min), ("--f-max", f_max)):
        if not FRF_BAND[0] <= value <= FRF_BAND[1]:
            raise UsageError(
                f"{option}: {value:g} Hz is outside {FRF_BAND[0]:g} .. {FRF_BAND[1]:g} Hz, the band in which the "
                "model is meaningful"
            )
    if f_max <= f_min:
        raise UsageError(f"--f-max: {f_max:g} Hz must exceed --f-min {f_min:g} Hz")
    return np.geomspace(f_min, f_max, FRF_POINTS if args.points is None else args.points)


def frf_record(responses: Sequence[FrequencyResponse], params: VehicleParameters) -> dict[str, Any]:
    """JSON-ready FRFs: per damping, quantity, output and input the real and imaginary parts."""
    out: dict[str, Any] = {
        "f_hz": responses[0].f.tolist(),
        "inputs": list(INPUTS),
        "input_units": INPUT_UNITS,
        "output_units": {name: unit for name, _, _, unit in QUANTITIES},
        "modes": [{"frequency_hz": m.frequency, "dominant": m.dominant} for m in modes(assemble(params))],
        "responses": [],
    }
    for r in responses:
        entry: dict[str, Any] = {"c_semi": r.c_semi.tolist()}
        for name, attribute, outputs, _ in QUANTITIES:
            values = getattr(r, attribute)
            entry[name] = {
                o: {
                    i: {"re": values[:, k, n].real.tolist(), "im": values[:, k, n].imag.tolist()}
                    for n, i in enumerate(INPUTS)
                }
                for k, o in enumerate(outputs)
            }
        out["responses"].append(entry)
    return out


def write_frf_csv(responses: Sequence[FrequencyResponse], stream) -> None:
    """Long-format CSV: one row per damping, frequency, quantity, output and input; ``unit`` is that of
    re, im and abs (:func:`response_unit`)."""
    writer = csv.writer(stream)
    writer.writerow(["c_semi_n_s_m", "f_hz", "quantity", "output", "input", "re", "im", "abs", "phase_deg", "unit"])
    for r in responses:
        c = r.c_semi[0] if np.all(r.c_semi == r.c_semi[0]) else ";".join(f"{v:g}" for v in r.c_semi)
        frequencies = [f"{f:.6g}" for f in r.f]
        for name, attribute, outputs, _ in QUANTITIES:
            values = getattr(r, attribute)  # (frequency, output, input), as plain floats: formatted per row
            parts = (values.real.tolist(), values.imag.tolist(), np.abs(values).tolist())
            phases = np.degrees(np.angle(values)).tolist()
            units = [[response_unit(name, o, i) for i in INPUTS] for o in outputs]
            writer.writerows(
                [
                    c,
                    f,
                    name,
                    o,
                    i,
                    f"{re[k][n]:.9g}",
                    f"{im[k][n]:.9g}",
                    f"{ab[k][n]:.9g}",
                    f"{ph[k][n]:.4f}",
                    units[k][n],
                ]
                for f, re, im, ab, ph in zip(frequencies, *parts, phases)
                for k, o in enumerate(outputs)
                for n, i in enumerate(INPUTS)
            )


def frf_summary(responses: Sequence[FrequencyResponse], params: VehicleParameters) -> str:
    """Modes and, per damping, the peak |H| of the body bounce acceleration per input ("-" when zero by
    symmetry)."""
    lines = [
        "undamped modes (Hz, dominant coordinate): "
        + ", ".join(f"{m.frequency:.2f} {m.dominant}" for m in modes(assemble(params))),
        "peak |z_b''| per unit input ((m/s^2)/m for the road, (m/s^2)/N, (m/s^2)/(N m) for the engine) at Hz:",
        f"{'c_semi (N s/m)':>15s} " + " ".join(f"{i:>18s}" for i in INPUTS),
    ]
    for r in responses:
        mag = np.abs(r.acceleration[:, 0, :])
        peaks = np.argmax(mag, axis=0)
        zero = zero_by_symmetry(r.acceleration)[0]  # no round-off "peak" for a coupling the symmetry cancels
        lines.append(
            f"{r.c_semi[0]:15g} "
            + " ".join(f"{'-':>18s}" if zero[n] else f"{mag[j, n]:9.3g} @{r.f[j]:6.2f} Hz" for n, j in enumerate(peaks))
        )
    return "\n".join(lines)


def prediction_record(
    params: VehicleParameters, main: Sequence[RidePrediction], simulated: Sequence[RidePrediction]
) -> dict[str, Any]:
    """JSON-ready predictions per damping (continuous figure with bands, and the expectation of a simulated
    run) and the a_wb band comparison against the first damping."""
    r = params.road
    return {
        "scenario": {
            "road_class": r.road_class,
            "speed_kmh": r.speed_kmh,
            "rpm": params.excitation.rpm,
            "band_hz": [r.n_min * r.speed, r.n_max * r.speed],
        },
        "predictions": [
            {**m.to_dict(), "simulated_expectation": {**s.rms, "a_v": s.a_v}} for m, s in zip(main, simulated)
        ],
        "a_wb_bands": band_comparison(main, "a_wb"),
    }


def prediction_table(record: dict[str, Any]) -> str:
    """Short table: figures per damping, then the a_wb per band and its change against the first damping."""
    preds = record["predictions"]
    names = [name for name, *_ in SIGNALS] + ["a_v"]
    s = record["scenario"]
    lines = [
        f"expected ISO 2631-1 weighted r.m.s. (class {s['road_class']} road, {s['speed_kmh']} km/h, "
        f"{s['rpm']:g} rpm; continuous ISO 8608 PSD + engine line; 'sim.' = expectation of a simulated run)",
        f"{'c_semi (N s/m)':>15s} {'a_wb (m/s^2)':>13s} {'a_wphi (rad/s^2)':>17s} {'a_wtheta (rad/s^2)':>19s} "
        f"{'a_v':>7s} {'a_wb sim.':>10s} {'a_wb peak band':>15s} {'engine %':>9s}",
    ]
    for p in preds:
        lines.append(
            f"{p['c_semi'][0]:15g} "
            + " ".join(f"{p[n]:{w}.4f}" for n, w in zip(names, (13, 17, 19, 7)))
            + f" {p['simulated_expectation']['a_wb']:10.4f} {p['dominant_band_hz']['a_wb']:12.3g} Hz"
            + f" {100 * p['engine_share']['a_wb']:9.3f}"
        )
    lines.append("a_wb mean square per 1/3-octave band, % of the first damping's total (change against it):")
    lines.append(f"{'band (Hz)':>10s} " + " ".join(f"{'c=' + format(p['c_semi'][0], 'g'):>16s}" for p in preds))
    for row in record["a_wb_bands"]:
        if max(row["share_percent"]) < 0.05:
            continue
        cells = [
            f"{v:6.2f}" + (f" ({d:+6.2f})" if k else " " * 9)
            for k, (v, d) in enumerate(zip(row["share_percent"], row["change_percent"]))
        ]
        lines.append(f"{row['centre_hz']:10.3g} " + " ".join(f"{c:>16s}" for c in cells))
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        params = load(args.params)
        values = damping_values(args, params)
        if args.predict and (args.f_min is not None or args.f_max is not None):
            raise UsageError(
                "--f-min/--f-max: the prediction integrates over the road band of the parameters; "
                "these options set the FRF grid only"
            )
        if args.predict and args.csv:
            raise UsageError("--csv: the prediction is written as --json or a table")
        points = args.points or (DEFAULT_POINTS if args.predict else FRF_POINTS)
        if points * len(values) > MAX_GRID_VALUES:
            raise UsageError(
                f"--points, --c-semi: {points} points x {len(values)} damping values is above the limit of "
                f"{MAX_GRID_VALUES} (MAX_GRID_VALUES)"
            )
        if args.plot:
            check_plot_dir("--plot", args.plot)
        f = None if args.predict else frf_grid(args)
    except (ParameterError, UsageError, PlotDirError) as exc:
        print(f"shems-frf: error: {exc}", file=sys.stderr)
        return 2
    if f is None:  # --predict: no FRF grid
        points = DEFAULT_POINTS if args.points is None else args.points
        predictions = [predict_ride(params, c, points=points) for c in values]
        simulated = [predict_ride(params, c, spectrum="lines", as_simulated=True) for c in values]
        record = prediction_record(params, predictions, simulated)
        if args.json:
            print(json.dumps(record, indent=2))
        else:
            print(prediction_table(record))
    else:
        responses = [frequency_response(params, c, f) for c in values]
        predictions = [predict_ride(params, c) for c in values] if args.plot else []
        if args.json:
            print(json.dumps(frf_record(responses, params)))
        elif args.csv:
            if args.csv == "-":
                write_frf_csv(responses, sys.stdout)
            else:
                text = io.StringIO(newline="")
                write_frf_csv(responses, text)
                try:
                    write_atomic(args.csv, text.getvalue())
                except OSError as exc:
                    print(f"shems-frf: error: --csv: cannot write {args.csv}: {exc.strerror}", file=sys.stderr)
                    return output_status(exc)
        else:
            print(frf_summary(responses, params))
    if args.plot:
        return write_figures(
            "shems-frf",
            ".frf_plots",
            args.plot,
            lambda plots: plots.write_plots(params, values, predictions, Path(args.plot)),
        )
    return 0


if __name__ == "__main__":
    from shems_msgs_py.commands import guarded

    sys.exit(guarded("shems-frf", main))
