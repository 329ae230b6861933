"""Figures of ``shems-frf --plot``: |H| of the body accelerations per input group for a sweep of c_semi,
with the undamped modes marked, and the cumulative weighted r.m.s. against frequency per damping."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from shems_msgs_py.files import save_figure
from shems_plant.frequency import INPUTS, frequency_response, zero_by_symmetry
from shems_plant.model import assemble
from shems_plant.modes import modes
from shems_plant.params import VehicleParameters

from .report import SIGNALS
from .spectral import RidePrediction, track_responses

#: FRF plot grid, Hz: the road band and engine line with margin, 600 logarithmic points.
F_PLOT = np.geomspace(0.1, 100.0, 600)
_BODY = (("z_b''", "m/s^2"), ("phi''", "rad/s^2"), ("theta''", "rad/s^2"))


#: Mode labels: modes within this ratio of frequency share one label (the left and right wheels hop at
#: nearly one frequency); a label whose frequency is within LABEL_GAP decades of the previous one goes one
#: level lower, so the labels of the bunched body modes (1.2-1.6 Hz) and of the engine modes and wheel hop
#: (10-12.7 Hz) stay readable. LABEL_GAP is about the width of a label on the 3-decade axis.
SAME_MODE, LABEL_GAP, LABEL_STEP = 1.01, 0.45, 0.075


def mode_labels(params: VehicleParameters) -> list[tuple[float, str, int]]:
    """The undamped modes' labels: (frequency of the first mode of the label, Hz, text, level from the top)."""
    labels: list[tuple[float, str, int]] = []
    for m in sorted(modes(assemble(params)), key=lambda m: m.frequency):
        if labels and m.frequency <= SAME_MODE * labels[-1][0]:
            f, text, level = labels[-1]
            labels[-1] = (f, f"{text}/{m.dominant}", level)
        elif labels and math.log10(m.frequency / labels[-1][0]) < LABEL_GAP:
            labels.append((m.frequency, m.dominant, labels[-1][2] + 1))
        else:
            labels.append((m.frequency, m.dominant, 0))
    return labels


def _mark_modes(ax, params: VehicleParameters, label: bool) -> None:
    for m in modes(assemble(params)):
        ax.axvline(m.frequency, color="0.6", lw=0.6, ls=":")
    if label:
        for f, text, level in mode_labels(params):
            ax.text(
                f,
                0.97 - LABEL_STEP * level,
                text,
                va="top",
                ha="left",
                fontsize=6,
                transform=ax.get_xaxis_transform(),
                color="0.3",
                bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.7, "pad": 0.5},
            )


def _frf_figure(
    params: VehicleParameters, values: Sequence[float], columns: Sequence[tuple[str, str]], curves, path: Path
) -> Path:
    """curves[c][:, row, column]: complex rigid-body accelerations per unit input of ``columns`` (title, unit);
    a response zero by symmetry (:func:`~shems_plant.frequency.zero_by_symmetry`) gets a note, not a curve of
    round-off."""
    fig, axes = plt.subplots(3, len(columns), figsize=(4.2 * len(columns), 8.5), sharex=True, squeeze=False)
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(values)))
    zero = zero_by_symmetry(np.stack(curves))
    # headroom above the curves of the top row for the staggered mode labels: they take the top
    # LABEL_STEP * levels of the axes height (at most 10 labels of the 10 DOF, so at most 0.75 of it), and the
    # log range is widened by that share so that the curves stay below them
    levels = 1 + max(level for *_, level in mode_labels(params))
    for col, (title, unit) in enumerate(columns):
        for row, (name, out_unit) in enumerate(_BODY):
            ax = axes[row, col]
            ax.set_xscale("log")
            ax.set_yscale("log")
            if zero[row, col]:
                ax.text(0.5, 0.5, "zero by symmetry", ha="center", va="center", transform=ax.transAxes, color="0.4")
                ax.tick_params(axis="y", which="both", left=False, labelleft=False)
            else:
                for c, colour, h in zip(values, colours, curves):
                    ax.plot(F_PLOT, np.abs(h[:, row, col]), color=colour, lw=1.0, label=f"c_semi = {c:g} N s/m")
                if row == 0:
                    lo, hi = ax.get_ylim()
                    ax.set_ylim(lo, hi * (hi / lo) ** (LABEL_STEP * levels / (1 - LABEL_STEP * levels)))
            _mark_modes(ax, params, row == 0)
            ax.set_ylabel(f"|{name}| per {unit} ({out_unit}/{unit})")
            ax.grid(True, axis="x" if zero[row, col] else "both", which="both", lw=0.3)
            if row == 0:
                ax.set_title(title, fontsize=9)
            if row == 2:
                ax.set_xlabel("frequency (Hz)")
    axes[0, 0].legend(fontsize=7, loc="lower left")
    fig.suptitle("body acceleration frequency responses (dotted: undamped modes)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def _cumulative_figure(predictions: Sequence[RidePrediction], path: Path) -> Path:
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    f = np.geomspace(0.2, 100.0, 800)
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(predictions)))
    for p, colour in zip(predictions, colours):
        curve = np.sqrt(p.cumulative(f))
        for k, (ax, (name, _, weighting, unit)) in enumerate(zip(axes, SIGNALS)):
            ax.semilogx(f, curve[:, k], color=colour, label=f"c_semi = {p.c_semi[0]:g} N s/m")
            ax.set_title(f"{name} ({weighting})", fontsize=9)
            ax.set_xlabel("frequency (Hz)")
            ax.set_ylabel(f"cumulative weighted r.m.s. ({unit})")
            ax.grid(True, which="both", lw=0.3)
    for ax in axes:
        ax.axvline(predictions[0].engine_frequency, color="0.6", lw=0.6, ls=":")
    axes[0].legend(fontsize=7)
    fig.suptitle("expected weighted r.m.s. of the content below f (ISO 8608 road + engine line, dotted)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def write_plots(
    params: VehicleParameters, values: Sequence[float], predictions: Sequence[RidePrediction], out: Path
) -> list[Path]:
    """Write frf_road.png, frf_engine.png and cumulative_rms.png into ``out`` (created); their paths."""
    out.mkdir(parents=True, exist_ok=True)
    responses = [frequency_response(params, c, F_PLOT) for c in values]
    v = params.road.speed_kmh
    road = _frf_figure(
        params,
        values,
        [(f"left track (FL + RL delayed, {v:g} km/h)", "m"), (f"right track (FR + RR delayed, {v:g} km/h)", "m")],
        [track_responses(params, r) for r in responses],
        out / "frf_road.png",
    )
    engine_inputs = [INPUTS.index(n) for n in ("F_ez", "M_ex", "M_ey")]
    engine = _frf_figure(
        params,
        values,
        [("engine force F_ez", "N"), ("engine roll moment M_ex", "N m"), ("engine pitch moment M_ey", "N m")],
        [r.acceleration[:, :, engine_inputs] for r in responses],
        out / "frf_engine.png",
    )
    return [road, engine, _cumulative_figure(predictions, out / "cumulative_rms.png")]
