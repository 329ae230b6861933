"""The figures of the findings report: its own (decreases against the paper, the damping sweep, the band
contributions, the study's decreases) and those of ``shems-frf`` and ``shems-rms`` for the default runs."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from shems_analysis.spectral import predict_ride
from shems_msgs_py.files import save_figure
from shems_plant.params import VehicleParameters

from .config import CONFIDENCE, FUZZY, NAMES, PAPER_DECREASE, UNITS
from .format import nominal
from .numbers import Inputs


def write_figures(out: Path, numbers: Mapping[str, Any], inputs: Inputs) -> list[Path]:
    """All figures of the report into ``out``: the report's own (decrease_vs_paper, damping_sweep,
    band_change, study_decrease), shems-frf's (frf_road, frf_engine, cumulative_rms) and shems-rms's
    (time histories, bars, weighted PSDs, diagnostics per law)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shems_analysis.frf_plots import write_plots as frf_plots
    from shems_analysis.plots import write_plots as rms_plots

    params, predictions, runs = inputs.params, inputs.predictions, inputs.runs
    paths = [
        _decrease_figure(plt, numbers["table3"], out / "decrease_vs_paper.png"),
        _sweep_figure(plt, params, numbers, out / "damping_sweep.png"),
        _band_figure(plt, numbers["bands"], out / "band_change.png"),
        _study_figure(
            plt, numbers["study"], numbers["table3"]["paper"]["decrease_over_table1"][0], out / "study_decrease.png"
        ),
    ]
    paths += frf_plots(params, [float(p.c_semi[0]) for p in predictions], predictions, out)
    paths += rms_plots([runs[k] for k in ("passive", *FUZZY)], out)
    return paths


def _decrease_figure(plt, t3: Mapping[str, Any], path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7.5, 4))
    x = np.arange(len(NAMES))
    series = (
        ("this model: Table 2 vs Table 1", t3["decrease_t2_vs_t1"]),
        ("this model: Table 1 vs passive", t3["decrease_t1_vs_passive"]),
        ("this model: Table 2 vs passive", t3["decrease_t2_vs_passive"]),
        ("paper: Table 2 vs Table 1 (printed)", t3["paper"]["decrease"]),
    )
    width = 0.8 / len(series)
    for k, (label, values) in enumerate(series):
        bars = ax.bar(x + (k - 1.5) * width, values, width, label=label)
        ax.bar_label(bars, fmt="%.2f", fontsize=7)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xticks(x, NAMES)
    ax.set_ylabel("decrease (%)  (positive = lower = better)")
    ax.set_title("default scenario: decreases against the paper's Table 3", fontsize=10)
    ax.legend(fontsize=7)
    return _save(plt, fig, path)


def _sweep_figure(plt, params: VehicleParameters, numbers: Mapping[str, Any], path: Path) -> Path:
    lo, hi = params.mounts.c_semi_min, params.mounts.c_semi_max
    grid = np.linspace(lo, hi, 21)
    curves = np.array([[p.rms[n] for n in NAMES] for p in (predict_ride(params, c) for c in grid)])
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for k, (ax, name, unit) in enumerate(zip(axes, NAMES, UNITS)):
        ax.plot(grid, curves[:, k], color="0.3", label="spectral expectation, constant c_semi")
        for check, colour in zip(numbers["mean_damping"], ("C1", "C2")):
            ax.plot(
                check["c_semi_mean"],
                check["fuzzy"][k],
                "o",
                color=colour,
                label=f"{check['law']} run, at its mean c_semi",
            )
            ax.plot(
                check["c_semi_mean"],
                check["constant"][k],
                "x",
                color=colour,
                ms=8,
                label=f"constant run at {check['law']}'s mean",
            )
        passive = numbers["table3"]["passive"][k]
        ax.plot(lo, passive, "s", color="C0", label="passive run (c_semi = c_min)")
        ax.set_xlabel("c_semi (N s/m)")
        ax.set_ylabel(f"{name} ({unit})")
        ax.grid(True, lw=0.3)
    axes[0].legend(fontsize=7)
    s = numbers["scenario"]
    fig.suptitle(
        f"weighted r.m.s. against mount damping (runs: seed {s['seed']}, {s['duration_s']:g} s; "
        "the line is the expectation over roads)",
        fontsize=10,
    )
    return _save(plt, fig, path)


def _band_figure(plt, bands: Mapping[str, Any], path: Path) -> Path:
    rows = bands["bands"]
    centres = [r["centre_hz"] for r in rows]
    labels = [f"{nominal(c):g}" for c in centres]
    x = np.arange(len(rows))
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    top.bar(x, [r["share_percent"][0] for r in rows], color="0.6")
    top.set_ylabel(f"share of a_wb^2 at c_semi = {bands['c_semi'][0]:g} (%)")
    for i, r in enumerate(rows):
        if r["modes"]:
            top.annotate(
                "\n".join(m.split()[0] for m in r["modes"]),
                (i, r["share_percent"][0]),
                fontsize=6,
                ha="center",
                va="bottom",
            )
    width = 0.8 / (len(bands["c_semi"]) - 1)
    for k, c in enumerate(bands["c_semi"][1:], 1):
        bottom.bar(
            x + (k - 0.5 - (len(bands["c_semi"]) - 1) / 2) * width,
            [r["change_percent"][k] for r in rows],
            width,
            label=f"c_semi = {c:g} N s/m",
        )
    bottom.axhline(0, color="k", lw=0.6)
    bottom.set_ylabel("change of a_wb^2 against c_min\n(% of its total; > 0: damping hurts)")
    bottom.set_xticks(x, labels, rotation=60, fontsize=7)
    bottom.set_xlabel("1/3-octave band centre (Hz); modes in the band above the bars")
    bottom.legend(fontsize=7)
    fig.suptitle("where mount damping adds to or removes from a_wb (spectral prediction)", fontsize=10)
    return _save(plt, fig, path)


def _study_figure(plt, study: Sequence[Mapping[str, Any]], paper: float, path: Path) -> Path:
    """Decreases of a_wb per condition with their intervals; ``paper``: the paper's decrease on the same basis."""
    fig, ax = plt.subplots(figsize=(13, max(3.5, 1.5 + 0.6 * len(study))))
    y = np.arange(len(study))
    series = (
        ("t2_vs_t1", "Table 2 vs Table 1"),
        ("t1_vs_passive", "Table 1 vs passive"),
        ("t2_vs_passive", "Table 2 vs passive"),
        ("t2_vs_constant", "Table 2 vs constant at its mean"),
    )
    for k, (key, label) in enumerate(series):
        means = [s[key][0]["mean"] for s in study]
        half = [s[key][0]["half_width"] if math.isfinite(s[key][0]["half_width"]) else 0.0 for s in study]
        ax.errorbar(means, y + (k - 1.5) * 0.18, xerr=half, fmt="o", ms=4, capsize=2, label=label)
    ax.plot(
        [s["t2_vs_t1_spectral"][0] for s in study],
        y - 1.5 * 0.18,
        "k+",
        ms=8,
        label="Table 2 vs Table 1 expected from the mean dampings (spectral)",
    )
    ax.axvline(0, color="k", lw=0.6)
    ax.axvline(
        paper,
        color="C3",
        lw=0.8,
        ls="--",
        label=f"paper: Table 2 vs Table 1, {paper:.2f} % ({PAPER_DECREASE[0]:.2f} % as printed, see Table 3)",
    )
    ax.set_yticks(y, [s["condition"] for s in study])
    ax.invert_yaxis()
    ax.set_xlabel(f"decrease of a_wb (%), mean and {CONFIDENCE} interval over seeds (positive = better)")
    ax.grid(True, axis="x", lw=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _save(plt, fig, path)


def _save(plt, fig, path: Path) -> Path:
    fig.tight_layout()
    save_figure(fig, path, dpi=110, bbox_inches="tight")  # keeps a legend placed below the axes
    plt.close(fig)
    return path
