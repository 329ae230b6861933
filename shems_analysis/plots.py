"""PNG figures of evaluated logs: time histories (the paper's Fig. 3), r.m.s. bars, weighted PSDs."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import scipy.signal  # noqa: E402

from .iso2631 import weighted  # noqa: E402
from .report import SIGNALS, Evaluation  # noqa: E402

_TITLES = ("vertical z_b'' (m/s^2)", "pitch phi'' (rad/s^2)", "roll theta'' (rad/s^2)")


def write_plots(evaluations: list[Evaluation], directory: str | Path) -> list[Path]:
    """Write time_histories.png, rms_bars.png and weighted_psd.png into ``directory``."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    labels = [e.row()["law"] for e in evaluations]
    paths = []

    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    for e, label in zip(evaluations, labels):
        for ax, column in zip(axes, range(3)):
            ax.plot(e.series.t, e.series.accel[:, column], lw=0.6, label=label)
    for ax, title in zip(axes, _TITLES):
        ax.set_ylabel(title)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Body accelerations")
    paths.append(_save(fig, out / "time_histories.png"))

    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    for ax, (name, _c, weighting, unit) in zip(axes, SIGNALS):
        ax.bar(labels, [e.metrics[name].rms for e in evaluations], color=[f"C{i}" for i in range(len(labels))])
        ax.set_title(f"{name} ({weighting}), {unit}")
        ax.tick_params(axis="x", rotation=30)
    fig.suptitle("ISO 2631-1 weighted r.m.s. accelerations")
    paths.append(_save(fig, out / "rms_bars.png"))

    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    for e, label in zip(evaluations, labels):
        for ax, (name, column, weighting, _u) in zip(axes, SIGNALS):
            a_w = weighted(e.series.accel[:, column], weighting, e.series.fs)
            f, psd = scipy.signal.welch(a_w, fs=e.series.fs, nperseg=min(4096, a_w.size))
            ax.loglog(f[1:], psd[1:], lw=0.8, label=label)
    for ax, (name, _c, weighting, unit) in zip(axes, SIGNALS):
        ax.set_ylabel(f"PSD of {name} ({unit})^2/Hz")
        ax.set_xlim(0.5, 100)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(loc="lower left")
    axes[-1].set_xlabel("frequency (Hz)")
    fig.suptitle("Weighted acceleration PSDs")
    paths.append(_save(fig, out / "weighted_psd.png"))
    return paths


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
