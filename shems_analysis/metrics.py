"""ISO 2631-1 evaluation metrics of a frequency-weighted acceleration a_w(t), sampled at fs (Hz)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: ISO 2631-1 Annex C: approximate comfort reactions in public transport, by a_w or a_v (m/s^2).
#: The bands overlap, so several may apply.
COMFORT_BANDS: tuple[tuple[str, float, float], ...] = (
    ("not uncomfortable", 0.0, 0.315),
    ("a little uncomfortable", 0.315, 0.63),
    ("fairly uncomfortable", 0.5, 1.0),
    ("uncomfortable", 0.8, 1.6),
    ("very uncomfortable", 1.25, 2.5),
    ("extremely uncomfortable", 2.0, np.inf),
)

#: Multiplying factors k of ISO 2631-1 (comfort, seated) for the body motions evaluated here:
#: vertical z (Wk) 1.0; rotations on the seat (We) in m/rad: roll r_x 0.63, pitch r_y 0.4.
K_VERTICAL, K_ROLL, K_PITCH = 1.0, 0.63, 0.4
#: A running r.m.s. window that spans a gap (bridged samples) is evaluated only if at least this share of
#: its samples is good: its integral is then estimated from half a second or more of the signal, not
#: from a few samples scaled up many times (which would make the MTVV the noise of that estimate).
MIN_WINDOW_COVERAGE = 0.5


def _good(a_w: np.ndarray, good: np.ndarray | None) -> np.ndarray:
    """The mask of the samples to evaluate: ``good``, or all of them."""
    return np.ones(a_w.shape, dtype=bool) if good is None else np.asarray(good, dtype=bool)


def rms(a_w: np.ndarray, good: np.ndarray | None = None) -> float:
    """Weighted r.m.s. acceleration, eq. (16): ``sqrt(1/T integral a_w^2 dt)``, the mean taken over the
    ``good`` samples (all by default)."""
    return float(np.sqrt(np.mean(np.square(a_w[_good(a_w, good)]))))


def running_rms(a_w: np.ndarray, fs: float, tau: float = 1.0, good: np.ndarray | None = None) -> np.ndarray:
    """Running r.m.s. with linear integration over the last ``tau`` seconds (ISO 2631-1 eq. 2).

    Before ``tau`` has elapsed the window is the record so far, still divided by ``tau``. ``a_w`` is on a
    uniform time base; samples not ``good`` (bridged gaps) are left out of each window's mean, i.e. the
    window's integral is estimated from its good samples as (sum over them) x (samples spanned / good
    ones), so a window keeps its length in time across a gap. A window with less than
    :data:`MIN_WINDOW_COVERAGE` of its samples good is nan (not evaluated).
    """
    n = max(1, round(tau * fs))
    mask = _good(a_w, good)
    energy = np.concatenate(([0.0], np.cumsum(np.where(mask, np.square(a_w), 0.0))))
    count = np.concatenate(([0], np.cumsum(mask)))
    upper = np.arange(1, a_w.size + 1)
    lower = np.maximum(upper - n, 0)
    kept, spanned = count[upper] - count[lower], upper - lower
    with np.errstate(invalid="ignore", divide="ignore"):
        ms = (energy[upper] - energy[lower]) * spanned / kept / n
    return np.where(kept >= MIN_WINDOW_COVERAGE * spanned, np.sqrt(ms), np.nan)


def mtvv(a_w: np.ndarray, fs: float, tau: float = 1.0, good: np.ndarray | None = None) -> float:
    """Maximum transient vibration value: the maximum of the running r.m.s. (tau = 1 s) over the windows
    that are evaluated (see :func:`running_rms`); nan if none is."""
    values = running_rms(a_w, fs, tau, good)
    return float(np.max(values[np.isfinite(values)])) if np.isfinite(values).any() else float("nan")


def vdv(a_w: np.ndarray, fs: float, good: np.ndarray | None = None) -> float:
    """Fourth-power vibration dose value ``(integral a_w^4 dt)^(1/4)``, m/s^1.75, over the whole record.

    A dose, not an average: leaving samples out would lower it. With ``good`` the integral over the
    record's full duration T = n / fs is estimated from the good samples' mean fourth power,
    ``(T mean(a_w^4 over good))^(1/4)`` = the plain sum scaled by (n / n_good)^(1/4); it assumes the gaps
    carry the same fourth-power mean as the rest, the same assumption as the r.m.s. over the good samples.
    """
    mask = _good(a_w, good)
    return float((np.mean(np.square(np.square(a_w[mask]))) * a_w.size / fs) ** 0.25)


def crest_factor(a_w: np.ndarray, good: np.ndarray | None = None) -> float:
    """Peak over r.m.s. of the weighted acceleration, both over the ``good`` samples (all by default)."""
    mask = _good(a_w, good)
    return float(np.max(np.abs(a_w[mask])) / rms(a_w, mask))


def comfort_bands(a: float) -> list[str]:
    """Names of the ISO 2631-1 Annex C comfort bands that contain ``a`` (m/s^2)."""
    return [name for name, lo, hi in COMFORT_BANDS if lo <= a < hi or (lo <= a and hi == np.inf)]


@dataclass(frozen=True)
class SignalMetrics:
    """All metrics of one weighted signal (units of the signal, s); ``duration`` is the whole evaluated
    record, gaps included (the exposure time)."""

    rms: float
    mtvv: float
    vdv: float
    crest_factor: float
    duration: float

    @property
    def mtvv_ratio(self) -> float:
        """MTVV / a_w; above 1.5 ISO 2631-1 calls for the additional methods."""
        return self.mtvv / self.rms

    @property
    def vdv_ratio(self) -> float:
        """VDV / (a_w T^1/4); above 1.75 ISO 2631-1 calls for the additional methods."""
        return self.vdv / (self.rms * self.duration**0.25)

    @property
    def needs_additional_methods(self) -> bool:
        """Crest factor above 9 or either ratio above its limit."""
        return self.crest_factor > 9.0 or self.mtvv_ratio > 1.5 or self.vdv_ratio > 1.75


def signal_metrics(a_w: np.ndarray, fs: float, good: np.ndarray | None = None) -> SignalMetrics:
    """All metrics of a weighted signal on a uniform time base, evaluated over its ``good`` samples (all
    by default; at least one): r.m.s., crest factor and each MTVV window over the good samples, the VDV
    over the full duration (see :func:`vdv`)."""
    mask = _good(a_w, good)
    if not mask.any():
        raise ValueError("signal_metrics: no good sample to evaluate")
    return SignalMetrics(
        rms(a_w, mask), mtvv(a_w, fs, good=mask), vdv(a_w, fs, mask), crest_factor(a_w, mask), a_w.size / fs
    )


def combined(a_z: float, a_roll: float, a_pitch: float) -> float:
    """Point vibration total value a_v from the vertical and the two rotational weighted r.m.s. values."""
    return float(np.sqrt((K_VERTICAL * a_z) ** 2 + (K_ROLL * a_roll) ** 2 + (K_PITCH * a_pitch) ** 2))
