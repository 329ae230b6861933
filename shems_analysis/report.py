"""The paper's ride-comfort figures from a log: a_wb (Wk on z_b''), a_wphi and a_wtheta (We on the
pitch and roll accelerations), with the other ISO 2631-1 metrics."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shems_msgs_py.contract import BODY_ACCEL
from shems_msgs_py.log import read_log

from .iso2631 import weighted
from .metrics import SignalMetrics, combined, comfort_bands, signal_metrics

#: Body signals evaluated: name, column of BodyAccel.body, weighting, unit.
SIGNALS = (("a_wb", 0, "Wk", "m/s^2"), ("a_wphi", 1, "We", "rad/s^2"), ("a_wtheta", 2, "We", "rad/s^2"))


class ReportError(RuntimeError):
    """A log that holds nothing to evaluate; the message says why."""


@dataclass
class BodySeries:
    """Body accelerations of a log on a uniform time base."""

    t: np.ndarray  #: s
    accel: np.ndarray  #: (n, 3) z_b'' (m/s^2), phi'', theta'' (rad/s^2)
    fs: float  #: Hz
    info: dict[str, Any]
    warnings: list[str] = field(default_factory=list)


@dataclass
class Evaluation:
    """Figures of one log."""

    path: str
    info: dict[str, Any]
    metrics: dict[str, SignalMetrics]
    a_v: float
    comfort: list[str]
    warnings: list[str]
    series: BodySeries

    def row(self) -> dict[str, Any]:
        """A flat record (for tables, JSON and CSV)."""
        p = self.info.get("parameters", {})
        law = self.info.get("law", {})
        out: dict[str, Any] = {
            "log": self.path,
            "law": law.get("name", "unknown"),
            "mode": self.info.get("mode", "unknown"),
            "road_class": p.get("road", {}).get("road_class"),
            "speed_kmh": p.get("road", {}).get("speed_kmh"),
            "rpm": p.get("excitation", {}).get("rpm"),
            "duration_s": round(self.series.t.size / self.series.fs, 6),
        }
        for name, m in self.metrics.items():
            out[name] = m.rms
        for name, m in self.metrics.items():
            out[f"{name}_vdv"] = m.vdv
            out[f"{name}_mtvv"] = m.mtvv
            out[f"{name}_crest"] = m.crest_factor
        out["a_v"] = self.a_v
        out["comfort"] = "; ".join(self.comfort)
        out["additional_methods"] = any(m.needs_additional_methods for m in self.metrics.values())
        return out


def load_body_series(path: str | Path) -> BodySeries:
    """Body accelerations of a log, one sample per control step, in step order.

    Raises:
        LogError: not a readable MCAP file. ReportError: no body acceleration channel or samples.
    """
    content = read_log(path, [BODY_ACCEL])
    samples = content.samples[BODY_ACCEL]
    if not content.counts.get(BODY_ACCEL):
        raise ReportError(f"{path}: no {BODY_ACCEL} messages in the log")
    if not samples:
        raise ReportError(f"{path}: no decodable {BODY_ACCEL} message")
    problems = list(content.warnings)
    by_step = {}
    for s in samples:
        by_step.setdefault(s.step, s)
    if len(by_step) != len(samples):
        problems.append(f"{path}: {len(samples) - len(by_step)} duplicate body samples ignored")
    steps = np.array(sorted(by_step))
    if steps.size < 2:
        raise ReportError(f"{path}: only {steps.size} body sample, cannot evaluate")
    t = np.array([by_step[k].t for k in steps])
    accel = np.array([by_step[k].body for k in steps])
    dt = np.diff(t) / np.diff(steps)
    period = float(np.median(dt))
    gaps = int(np.sum(np.diff(steps) > 1))
    if gaps:
        problems.append(f"{path}: {gaps} gaps in the steps ({steps[-1] - steps[0] + 1 - steps.size} samples missing)")
    return BodySeries(t, accel, 1.0 / period, content.run_info or {}, problems)


def evaluate(path: str | Path, skip: float = 0.0) -> Evaluation:
    """The ISO 2631-1 figures of a log; ``skip`` seconds at the start are weighted but not evaluated."""
    series = load_body_series(path)
    keep = series.t >= series.t[0] + skip
    if np.count_nonzero(keep) < 2:
        raise ReportError(f"{path}: nothing left after skipping {skip} s")
    metrics = {}
    for name, column, weighting, _unit in SIGNALS:
        a_w = weighted(series.accel[:, column], weighting, series.fs)
        metrics[name] = signal_metrics(a_w[keep], series.fs)
    a_v = combined(metrics["a_wb"].rms, metrics["a_wtheta"].rms, metrics["a_wphi"].rms)
    return Evaluation(str(path), series.info, metrics, a_v, comfort_bands(a_v), series.warnings, series)


def decrease_percent(reference: float, value: float) -> float:
    """Decrease of ``value`` against ``reference`` in % (positive = lower = better)."""
    return 100.0 * (reference - value) / reference

