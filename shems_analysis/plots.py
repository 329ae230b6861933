"""PNG figures of evaluated logs, made to show the differences between laws.

- ``time_histories.png``: the body accelerations in a short window (the paper's Fig. 3) and, beside
  them, each log's difference to the first log over the same window;
- ``rms_bars.png``: weighted r.m.s. per law with the decrease against the first log in % on each bar;
  the y axis starts near the values when they differ by a few %, and says so;
- ``weighted_psd.png``: weighted PSDs over the ISO 2631-1 band, y range limited to four decades below
  the largest value in the band, the engine's second order (2 x rpm / 60 Hz) marked;
- ``diagnostics_<n>_<law>.png`` per log: c_semi histogram per mount, time at the limits and beyond the
  input scales, and for fuzzy laws the share of firing strength per rule as a table-shaped map.

Marked runs (interrupted, fail-safe steps, damaged log) carry '*' in their labels.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import scipy.signal

from shems_msgs_py.files import save_figure

from .diagnostics import LawDiagnostics
from .iso2631 import weighted
from .report import SIGNALS, Evaluation, decrease_percent

_TITLES = ("vertical z_b'' (m/s^2)", "pitch phi'' (rad/s^2)", "roll theta'' (rad/s^2)")
#: Frequency band of the PSD plot, Hz: the band of the ISO 2631-1 Wk / We weightings (0.5 .. 80 Hz).
PSD_BAND = (0.5, 80.0)
#: Decades shown below the largest PSD value in the band (below that nothing counts for the r.m.s.).
PSD_DECADES = 4.0
#: Welch segment length, s: 4 s gives 0.25 Hz resolution, enough to separate the 1.3 Hz body modes.
PSD_SEGMENT = 4.0
#: Bars start at zero only when the values differ by more than this fraction of the largest.
BAR_ZERO_SPREAD = 0.2


def _labels(evaluations: list[Evaluation]) -> list[str]:
    """Law names (with '*' for marked runs); the file name is added when a law occurs twice."""
    names = [e.law for e in evaluations]
    return [e.label() + (f" ({Path(e.path).stem})" if names.count(e.law) > 1 else "") for e in evaluations]


def write_plots(evaluations: list[Evaluation], directory: str | Path, window: float = 1.0) -> list[Path]:
    """Write the figures (see the module docstring) into ``directory``; ``window`` is the length of the
    time-history window in s, placed in the middle of the time span the logs share."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    labels = _labels(evaluations)
    paths = [
        _time_histories(evaluations, labels, window, out / "time_histories.png"),
        _bars(evaluations, labels, out / "rms_bars.png"),
        _psds(evaluations, labels, out / "weighted_psd.png"),
    ]
    for n, (e, label) in enumerate(zip(evaluations, labels), 1):
        if e.diagnostics is not None:
            paths.append(_diagnostics(e.diagnostics, label, out / f"diagnostics_{n}_{e.law}.png"))
    return paths


def _time_histories(evaluations: list[Evaluation], labels: list[str], window: float, path: Path) -> Path:
    start = max(e.series.t[0] for e in evaluations)
    stop = min(e.series.t[-1] for e in evaluations)
    t0 = max(start, 0.5 * (start + stop) - 0.5 * window)  # the middle of the shared span, past the start-up
    ref = evaluations[0].series
    in_ref = (ref.t >= t0) & (ref.t <= t0 + window)
    fig, axes = plt.subplots(3, 2, figsize=(13, 8), sharex=True)
    for i, (e, label) in enumerate(zip(evaluations, labels)):
        s = e.series
        inside = (s.t >= t0) & (s.t <= t0 + window)
        for row in range(3):
            axes[row, 0].plot(s.t[inside], s.accel[inside, row], lw=0.9, color=f"C{i}", label=label)
            if i:
                other = np.interp(ref.t[in_ref], s.t, s.accel[:, row])
                axes[row, 1].plot(
                    ref.t[in_ref], other - ref.accel[in_ref, row], lw=0.9, color=f"C{i}", label=f"{label} - {labels[0]}"
                )
    for row, title in enumerate(_TITLES):
        axes[row, 0].set_ylabel(title)
        for col in range(2):
            axes[row, col].grid(alpha=0.3)
    axes[0, 0].set_title("body accelerations")
    axes[0, 1].set_title(f"difference to {labels[0]}")
    axes[0, 0].legend(loc="upper right", fontsize=8)
    if len(evaluations) > 1:
        axes[0, 1].legend(loc="upper right", fontsize=8)
    else:
        axes[0, 1].text(0.5, 0.5, "one log only: no difference", ha="center", transform=axes[0, 1].transAxes)
    for col in range(2):
        axes[-1, col].set_xlabel("time (s)")
    fig.suptitle(f"Body accelerations, {window:g} s window from t = {t0:.2f} s")
    return _save(fig, path)


def _bars(evaluations: list[Evaluation], labels: list[str], path: Path) -> Path:
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.5))
    colours = [f"C{i}" for i in range(len(evaluations))]
    for ax, (name, _c, weighting, unit) in zip(axes, SIGNALS):
        values = np.array([e.metrics[name].rms for e in evaluations])
        bars = ax.bar(range(len(values)), values, color=colours)
        ax.set_xticks(range(len(values)), labels, rotation=25, ha="right", fontsize=8)
        lo, hi = float(values.min()), float(values.max())
        if hi > 0 and (hi - lo) < BAR_ZERO_SPREAD * hi:
            span = max(hi - lo, 0.01 * hi)
            ax.set_ylim(max(0.0, lo - 1.5 * span), hi + 0.8 * span)
            ax.set_title(f"{name} ({weighting}), {unit}\n(y axis not from zero)", fontsize=10)
        else:
            ax.set_ylim(0.0, 1.15 * hi if hi > 0 else 1.0)
            ax.set_title(f"{name} ({weighting}), {unit}", fontsize=10)
        for i, (bar, value) in enumerate(zip(bars, values)):
            change = decrease_percent(values[0], value)
            text = f"{value:.4f}" if i == 0 or change is None else f"{value:.4f}\n{change:+.2f} %"
            ax.annotate(
                text,
                (bar.get_x() + bar.get_width() / 2, value),
                ha="center",
                va="bottom",
                fontsize=8,
                xytext=(0, 2),
                textcoords="offset points",
            )
        ax.grid(alpha=0.3, axis="y")
    fig.suptitle(f"ISO 2631-1 weighted r.m.s. accelerations; % = decrease against {labels[0]} (positive = lower)")
    return _save(fig, path)


def _psds(evaluations: list[Evaluation], labels: list[str], path: Path) -> Path:
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    tops = np.zeros(3)
    engine_lines = set()
    for i, (e, label) in enumerate(zip(evaluations, labels)):
        rpm = e.info.get("parameters", {}).get("excitation", {}).get("rpm")
        if isinstance(rpm, (int, float)) and np.isfinite(rpm) and rpm > 0:
            engine_lines.add(2.0 * rpm / 60.0)
        for row, (_name, column, weighting, _u) in enumerate(SIGNALS):
            a_w = weighted(e.series.accel[:, column], weighting, e.series.fs)
            f, psd = scipy.signal.welch(a_w, fs=e.series.fs, nperseg=min(round(PSD_SEGMENT * e.series.fs), a_w.size))
            band = (f >= PSD_BAND[0]) & (f <= PSD_BAND[1])
            axes[row].loglog(f[band], psd[band], lw=0.9, color=f"C{i}", label=label)
            if band.any():
                tops[row] = max(tops[row], float(psd[band].max()))
    for row, (ax, (name, _c, _weighting, unit)) in enumerate(zip(axes, SIGNALS)):
        ax.set_ylabel(f"PSD of {name}\n({unit})^2/Hz")
        ax.set_xlim(*PSD_BAND)
        if tops[row] > 0:
            ax.set_ylim(tops[row] * 10**-PSD_DECADES, tops[row] * 2.0)
        for f_engine in sorted(engine_lines):
            ax.axvline(f_engine, color="k", ls="--", lw=0.8)
            ax.annotate(
                f"engine 2nd order {f_engine:.1f} Hz",
                (f_engine, 1.0),
                xycoords=("data", "axes fraction"),
                xytext=(-3, -12),
                textcoords="offset points",
                fontsize=8,
                ha="right",
            )
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(loc="lower left", fontsize=8)
    axes[-1].set_xlabel("frequency (Hz)")
    fig.suptitle(
        f"Weighted acceleration PSDs (Welch, {PSD_SEGMENT:g} s segments), {PSD_DECADES:g} decades below the band's peak"
    )
    return _save(fig, path)


def _diagnostics(d: LawDiagnostics, label: str, path: Path) -> Path:
    panels = 3 if d.rules is not None else 2
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 4.6))
    for m in range(4):
        # by the bin edges: every bin drawn over its full width, the outer ones too (passive's bin from c_min)
        axes[0].stairs(100 * d.histogram[m], d.bin_edges, lw=1.2, label=f"mount {m + 1}, mean {d.c_semi_mean[m]:.0f}")
    axes[0].set_xlim(d.bin_edges[0], d.bin_edges[-1])
    axes[0].set_xlabel("c_semi (N s/m)")
    axes[0].set_ylabel("time share (%)")
    axes[0].set_title("c_semi distribution" + ("" if d.applied else " (commanded, see the notes)"))
    axes[0].legend(fontsize=7)
    axes[0].grid(alpha=0.3)
    groups = {"at c_min": d.at_min, "at c_max": d.at_max}
    if d.rules is not None:
        groups.update({"|z_rel| > z_scale": d.rules.beyond_z, "|zdot_rel| > v_scale": d.rules.beyond_v})
    x = np.arange(len(groups))
    shares = np.array([[100 * v[m] for v in groups.values()] for m in range(4)])
    for m in range(4):
        bars = axes[1].bar(x + (m - 1.5) * 0.2, shares[m], width=0.2, label=f"mount {m + 1}")
        for bar, value in zip(bars, shares[m]):
            axes[1].annotate(
                f"{value:.1f}",
                (bar.get_x() + bar.get_width() / 2, value),
                ha="center",
                va="bottom",
                fontsize=6,
                rotation=90,
                xytext=(0, 2),
                textcoords="offset points",
            )
    axes[1].set_xticks(x, list(groups), rotation=20, fontsize=8)
    axes[1].set_ylabel("time share (%)")
    axes[1].set_ylim(0, max(5.0, 1.25 * float(shares.max())))
    axes[1].set_title("limits and input saturation")
    axes[1].legend(fontsize=7)
    axes[1].grid(alpha=0.3, axis="y")
    if d.rules is not None:
        r = d.rules
        sets = r.rulebase.input_labels
        image = axes[2].imshow(100 * r.total, cmap="viridis", origin="upper")
        axes[2].set_xticks(range(len(sets)), sets, fontsize=7, rotation=90 if len(sets) > 3 else 0)
        axes[2].set_yticks(range(len(sets)), sets, fontsize=7)
        axes[2].set_xlabel("z set")
        axes[2].set_ylabel("zdot set")
        for i in range(len(sets)):
            for j in range(len(sets)):
                if r.total[i, j] >= 0.01 or len(sets) <= 3:
                    axes[2].text(
                        j,
                        i,
                        f"{100 * r.total[i, j]:.0f}\n{r.rulebase.table[i][j]}",
                        ha="center",
                        va="center",
                        fontsize=6 if len(sets) > 3 else 9,
                        color="w",
                    )
        axes[2].set_title(f"firing share per rule (%), {len(r.acting())} of {len(sets) ** 2} act")
        fig.colorbar(image, ax=axes[2], fraction=0.046)
    fig.suptitle(f"Law diagnostics: {label} ({d.steps} steps)")
    return _save(fig, path)


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path
