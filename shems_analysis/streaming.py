"""ISO 2631-1 and mount metrics of N runs accumulated chunk by chunk, in memory independent of duration.

The body figures are those of :func:`shems_analysis.report.evaluate` (all steps, no skip): a_wb (Wk on
z_b''), a_wphi and a_wtheta (We on the pitch and roll accelerations), each with its VDV, MTVV (running
r.m.s., tau = 1 s, as :func:`shems_analysis.metrics.running_rms` defines it) and crest factor, and a_v
(:func:`shems_analysis.metrics.combined`). The weighting filters are the second-order sections of
:func:`shems_analysis.iso2631.sos`, run over all N channels at once with their state carried between
chunks (``scipy.signal.sosfilt`` along the time axis, so each channel sees exactly the recursion of a
single-channel :class:`~shems_analysis.iso2631.WeightingFilter`). They start in the stationary state of the
harmonic excitation the plant started in (``start``, :func:`shems_plant.plant.stationary_body` and
:func:`~shems_analysis.iso2631.stationary_zi`), as :func:`shems_analysis.report.evaluate` does on the run's
log, so the weighted figures carry no start-from-rest bias (from rest, 10 s runs read ~0.1 % low on a_wb
and ~0.5-0.8 % on pitch and roll). Memory: the filter states, running
sums and a 1-s ring of squared weighted samples per channel.

Layout: time is the last axis of every chunk, so each channel's sums are reductions over its own
contiguous row (NumPy's pairwise summation): a run's figures do not depend on how many other runs are
fed with it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.signal

from .iso2631 import sos, stationary_zi
from .metrics import K_PITCH, K_ROLL, K_VERTICAL
from .report import SIGNALS, signals

#: Running r.m.s. integration time of the MTVV, s (ISO 2631-1 recommends 1 s).
MTVV_TAU = 1.0


class StreamingWeighted:
    """r.m.s., VDV, MTVV and crest factor of C weighted channels, fed chunk by chunk.

    Args:
        weighting: ISO 2631-1 weighting name ('Wk', 'We', ...).
        fs: sample rate, Hz.
        channels: number of channels C.
        lines: per channel the lines of its stationary start ``(omega, u_re, u_im)`` (rad/s, and the
            phasors' real and imaginary parts, each (lines,)): the filters start in the stationary state of
            that input (:func:`~shems_analysis.iso2631.stationary_zi`); None: from rest.
    """

    def __init__(
        self,
        weighting: str,
        fs: float,
        channels: int,
        lines: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None,
    ) -> None:
        self.fs = fs
        self.sos = sos(weighting, fs)
        self._zi = np.zeros((self.sos.shape[0], channels, 2))
        if lines is not None:
            if len(lines) != channels:
                raise ValueError(f"lines: {len(lines)} channels, expected {channels}")
            for c, (omega, u_re, u_im) in enumerate(lines):  # per channel: its own lines, the same bits in any batch
                self._zi[:, c] = stationary_zi(self.sos, omega, 1.0 / fs, u_re, u_im)
        self._window = max(1, round(MTVV_TAU * fs))  # samples of the running r.m.s. (metrics.running_rms)
        self._tail = np.zeros((channels, 0))  # squared weighted samples of the last window - 1 steps
        self.count = 0
        self._sum2 = np.zeros(channels)
        self._sum4 = np.zeros(channels)
        self._peak = np.zeros(channels)
        self._mtvv2 = np.zeros(channels)  # maximum of the running mean square

    def update(self, x: np.ndarray) -> None:
        """Feed the next samples ``x`` (C, steps) of the unweighted signal."""
        if x.shape[1] == 0:
            return
        a_w, self._zi = scipy.signal.sosfilt(self.sos, x, axis=-1, zi=self._zi)
        square = a_w * a_w
        self.count += x.shape[1]
        self._sum2 += square.sum(axis=-1)
        self._sum4 += (square * square).sum(axis=-1)
        np.maximum(self._peak, np.abs(a_w).max(axis=-1), out=self._peak)
        # running mean square over the last `window` samples (fewer at the start, still divided by window)
        joined = np.concatenate([self._tail, square], axis=1)
        energy = np.concatenate([np.zeros((joined.shape[0], 1)), np.cumsum(joined, axis=1)], axis=1)
        upper = np.arange(self._tail.shape[1] + 1, joined.shape[1] + 1)
        lower = np.maximum(upper - self._window, 0)
        running = (energy[:, upper] - energy[:, lower]) / self._window
        np.maximum(self._mtvv2, running.max(axis=-1), out=self._mtvv2)
        self._tail = joined[:, max(0, joined.shape[1] - (self._window - 1)) :]

    def rms(self) -> np.ndarray:
        """Weighted r.m.s. (C,), eq. (16)."""
        return np.sqrt(self._sum2 / self.count)

    def vdv(self) -> np.ndarray:
        """Vibration dose value (C,), units^1 s^0.25."""
        return (self._sum4 / self.fs) ** 0.25

    def mtvv(self) -> np.ndarray:
        """Maximum transient vibration value (C,)."""
        return np.sqrt(self._mtvv2)

    def crest_factor(self) -> np.ndarray:
        """Peak over r.m.s. (C,)."""
        return self._peak / self.rms()


class _RunningMoments:
    """r.m.s. and peak |x| of (N, 4, steps) chunks per run and mount."""

    def __init__(self, shape: tuple[int, ...]) -> None:
        self.count = 0
        self._sum2 = np.zeros(shape)
        self._peak = np.zeros(shape)

    def update(self, x: np.ndarray) -> None:
        self.count += x.shape[-1]
        self._sum2 += (x * x).sum(axis=-1)
        np.maximum(self._peak, np.abs(x).max(axis=-1), out=self._peak)

    def rms(self) -> np.ndarray:
        return np.sqrt(self._sum2 / self.count)

    def peak(self) -> np.ndarray:
        return self._peak


#: Metric columns of :meth:`RunMetrics.rows`, units in the names (``_m_s2`` = m/s^2, ``_s1_75`` = s^1.75,
#: mount n = 1..4 as in the contract). Body: b = vertical z_b (Wk), phi = pitch, theta = roll (We).
BODY_COLUMNS = (
    "a_wb_m_s2",
    "a_wphi_rad_s2",
    "a_wtheta_rad_s2",
    "a_v_m_s2",
    "vdv_b_m_s1_75",
    "vdv_phi_rad_s1_75",
    "vdv_theta_rad_s1_75",
    "mtvv_b_m_s2",
    "mtvv_phi_rad_s2",
    "mtvv_theta_rad_s2",
    "crest_b",
    "crest_phi",
    "crest_theta",
)
MOUNT_COLUMNS = tuple(
    [f"stroke_rms_{n}_m" for n in range(1, 5)]
    + [f"stroke_peak_{n}_m" for n in range(1, 5)]
    + [f"force_rms_{n}_N" for n in range(1, 5)]
)
DAMPING_COLUMNS = ("c_semi_mean_N_s_m", "c_min_fraction", "c_max_fraction", "fail_safe_steps")
COLUMNS = BODY_COLUMNS + MOUNT_COLUMNS + DAMPING_COLUMNS


class RunMetrics:
    """All per-run metrics of N runs at control rate, fed step chunks as a simulation produces them.

    Per run: the body figures of :func:`shems_analysis.report.evaluate` (see the module docstring);
    per mount n: stroke (relative displacement from static, z_rel) r.m.s. and peak |z_rel|, and the
    r.m.s. of the force transmitted to the body, ``F = k_en z_rel + (c_en + c_semi) zdot_rel``, eq. (11)
    taken as a deviation from the static mount force, with the c_semi applied from that step on;
    the mean c_semi over steps and mounts and the fraction of (step, mount) values at c_min and at c_max
    (the law's clipping limits); fail-safe steps (commands replaced by the fail-safe damping; 0 in a
    batch run, where every step has its command).

    Args:
        fs: control rate, Hz (one sample per control step).
        k_en, c_en: (N,) mount stiffness (N/m) and passive damping (N s/m) of each run.
        c_min, c_max: (N,) damping limits of each run's law, N s/m.
        rotational: weighting of the pitch and roll figures (:func:`shems_analysis.report.signals`).
        start: per run the body accelerations of its start as lines ``(omega, A_re, A_im)``
            (:func:`shems_plant.plant.body_lines`: (lines,), (lines, 3), (lines, 3)): the weighting
            filters start in their stationary state; None: from rest.
    """

    def __init__(
        self,
        fs: float,
        k_en: np.ndarray,
        c_en: np.ndarray,
        c_min: np.ndarray,
        c_max: np.ndarray,
        rotational: str = "We",
        start: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None,
    ) -> None:
        n = len(k_en)
        self._k_en = np.asarray(k_en, dtype=float)[:, None, None]
        self._c_en = np.asarray(c_en, dtype=float)[:, None, None]
        self._c_min = np.asarray(c_min, dtype=float)[:, None, None]
        self._c_max = np.asarray(c_max, dtype=float)[:, None, None]
        chosen = signals(rotational)
        self._body = {
            name: StreamingWeighted(
                weighting,
                fs,
                n,
                None if start is None else [(omega, a_re[:, column], a_im[:, column]) for omega, a_re, a_im in start],
            )
            for name, column, weighting, _ in chosen
        }
        self._columns = {name: column for name, column, _, _ in chosen}
        self._stroke = _RunningMoments((n, 4))
        self._force = _RunningMoments((n, 4))
        self._c_sum = np.zeros(n)
        self._at_min = np.zeros(n, dtype=np.int64)
        self._at_max = np.zeros(n, dtype=np.int64)
        self.fail_safe = np.zeros(n, dtype=np.int64)

    def update(
        self,
        body: np.ndarray,
        z_rel: np.ndarray,
        zdot_rel: np.ndarray,
        c_semi: np.ndarray,
        fail_safe: np.ndarray | None = None,
    ) -> None:
        """Feed the next steps, time the last axis: body (N, 3, steps) z_b'' (m/s^2), phi'', theta''
        (rad/s^2); z_rel (m), zdot_rel (m/s) and the applied c_semi (N s/m), each (N, 4, steps);
        ``fail_safe`` (N,) steps of this chunk that had the fail-safe damping."""
        for name, meter in self._body.items():
            meter.update(body[:, self._columns[name]])
        self._stroke.update(z_rel)
        self._force.update(self._k_en * z_rel + (self._c_en + c_semi) * zdot_rel)
        self._c_sum += c_semi.sum(axis=-1).sum(axis=-1)  # over steps (pairwise, per row), then the 4 mounts
        self._at_min += (c_semi <= self._c_min).sum(axis=(1, 2))
        self._at_max += (c_semi >= self._c_max).sum(axis=(1, 2))
        if fail_safe is not None:
            self.fail_safe += fail_safe

    def rows(self) -> list[dict[str, Any]]:
        """One dict per run with the :data:`COLUMNS` (Python floats and ints)."""
        b, phi, theta = (self._body[name] for name, *_ in SIGNALS)
        rms = {name: meter.rms() for name, meter in self._body.items()}
        a_v = np.sqrt(
            (K_VERTICAL * rms["a_wb"]) ** 2 + (K_ROLL * rms["a_wtheta"]) ** 2 + (K_PITCH * rms["a_wphi"]) ** 2
        )  # metrics.combined, vectorised
        values = [
            rms["a_wb"],
            rms["a_wphi"],
            rms["a_wtheta"],
            a_v,
            b.vdv(),
            phi.vdv(),
            theta.vdv(),
            b.mtvv(),
            phi.mtvv(),
            theta.mtvv(),
            b.crest_factor(),
            phi.crest_factor(),
            theta.crest_factor(),
        ]
        values += list(self._stroke.rms().T) + list(self._stroke.peak().T) + list(self._force.rms().T)
        samples = 4 * self._stroke.count
        values += [self._c_sum / samples, self._at_min / samples, self._at_max / samples]
        rows = [dict(zip(COLUMNS, map(float, column))) for column in zip(*values)]
        for row, fail_safe in zip(rows, self.fail_safe):
            row["fail_safe_steps"] = int(fail_safe)
        return rows
