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


def rms(a_w: np.ndarray) -> float:
    """Weighted r.m.s. acceleration, eq. (16): ``sqrt(1/T integral a_w^2 dt)``."""
    return float(np.sqrt(np.mean(np.square(a_w))))


def running_rms(a_w: np.ndarray, fs: float, tau: float = 1.0) -> np.ndarray:
    """Running r.m.s. with linear integration over the last ``tau`` seconds (ISO 2631-1 eq. 2).

    Before ``tau`` has elapsed the window is the record so far, still divided by ``tau``.
    """
    n = max(1, round(tau * fs))
    energy = np.concatenate(([0.0], np.cumsum(np.square(a_w))))
    upper = np.arange(1, a_w.size + 1)
    lower = np.maximum(upper - n, 0)
    return np.sqrt((energy[upper] - energy[lower]) / n)


def mtvv(a_w: np.ndarray, fs: float, tau: float = 1.0) -> float:
    """Maximum transient vibration value: the maximum of the running r.m.s. (tau = 1 s)."""
    return float(np.max(running_rms(a_w, fs, tau)))


def vdv(a_w: np.ndarray, fs: float) -> float:
    """Fourth-power vibration dose value ``(integral a_w^4 dt)^(1/4)``, m/s^1.75."""
    return float((np.sum(np.square(np.square(a_w))) / fs) ** 0.25)


def crest_factor(a_w: np.ndarray) -> float:
    """Peak over r.m.s. of the weighted acceleration."""
    return float(np.max(np.abs(a_w)) / rms(a_w))


def comfort_bands(a: float) -> list[str]:
    """Names of the ISO 2631-1 Annex C comfort bands that contain ``a`` (m/s^2)."""
    return [name for name, lo, hi in COMFORT_BANDS if lo <= a < hi or (lo <= a and hi == np.inf)]


@dataclass(frozen=True)
class SignalMetrics:
    """All metrics of one weighted signal (units of the signal, s)."""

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


def signal_metrics(a_w: np.ndarray, fs: float) -> SignalMetrics:
    """All metrics of a weighted signal."""
    return SignalMetrics(rms(a_w), mtvv(a_w, fs), vdv(a_w, fs), crest_factor(a_w), a_w.size / fs)


def combined(a_z: float, a_roll: float, a_pitch: float) -> float:
    """Point vibration total value a_v from the vertical and the two rotational weighted r.m.s. values."""
    return float(np.sqrt((K_VERTICAL * a_z) ** 2 + (K_ROLL * a_roll) ** 2 + (K_PITCH * a_pitch) ** 2))
