"""ISO 2631-1 (Annex A, identical to ISO 8041) frequency weightings.

Each weighting is the product of four second-order stages (angular frequencies w_i = 2 pi f_i):

- band-limiting high-pass ``s^2 / (s^2 + w1 s / Q1 + w1^2)`` and low-pass ``w2^2 / (s^2 + w2 s / Q2 + w2^2)``
  with ``Q1 = Q2 = 1/sqrt(2)``;
- acceleration-velocity transition ``(1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)``;
- upward step ``(s^2 + w5 s / Q5 + w5^2) / (s^2 + w6 s / Q6 + w6^2)`` (unity at high frequency).

A missing stage has its frequencies at infinity (gain 1). The time-domain filters are second-order
sections from the bilinear transform, each stage pre-warped at its own characteristic frequency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.signal

INF = math.inf
#: Name of the identity "weighting" (no filter): the r.m.s. of the acceleration as it is.
UNWEIGHTED = "none"
_Q_BUTTERWORTH = 1.0 / math.sqrt(2.0)


@dataclass(frozen=True)
class Weighting:
    """Parameters of one ISO 2631-1 weighting (Hz and quality factors)."""

    name: str
    f1: float
    f2: float
    f3: float
    f4: float
    Q4: float
    f5: float
    Q5: float
    f6: float
    Q6: float


WEIGHTINGS: dict[str, Weighting] = {
    "Wk": Weighting("Wk", 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91),  # vertical, z
    "Wd": Weighting("Wd", 0.4, 100.0, 2.0, 2.0, 0.63, INF, 1.0, INF, 1.0),  # horizontal, x and y
    "Wc": Weighting("Wc", 0.4, 100.0, 8.0, 8.0, 0.63, INF, 1.0, INF, 1.0),  # seat back, x
    "We": Weighting("We", 0.4, 100.0, 1.0, 1.0, 0.63, INF, 1.0, INF, 1.0),  # rotational
    "Wj": Weighting("Wj", 0.4, 100.0, INF, INF, 1.0, 3.75, 0.91, 5.32, 0.91),  # head, x
    "Wf": Weighting("Wf", 0.08, 0.63, INF, 0.25, 0.86, 0.0625, 0.80, 0.10, 0.80),  # motion sickness
    # not of ISO 2631-1: the signal itself (gain 1, no stage), for figures of unweighted accelerations
    UNWEIGHTED: Weighting(UNWEIGHTED, INF, INF, INF, INF, 1.0, INF, 1.0, INF, 1.0),
}


def _stages(w: Weighting) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Analog stages as (b, a, prewarp angular frequency), coefficients in descending powers of s."""
    if w.name == UNWEIGHTED:
        return []
    two_pi = 2.0 * math.pi
    w1, w2 = two_pi * w.f1, two_pi * w.f2
    out = [
        (np.array([1.0, 0.0, 0.0]), np.array([1.0, w1 / _Q_BUTTERWORTH, w1**2]), w1),
        (np.array([0.0, 0.0, w2**2]), np.array([1.0, w2 / _Q_BUTTERWORTH, w2**2]), w2),
    ]
    if math.isfinite(w.f4):
        w4 = two_pi * w.f4
        b = np.array([0.0, 1.0 / (two_pi * w.f3), 1.0]) if math.isfinite(w.f3) else np.array([0.0, 0.0, 1.0])
        out.append((b, np.array([1.0 / w4**2, 1.0 / (w.Q4 * w4), 1.0]), w4))
    if math.isfinite(w.f5):
        w5, w6 = two_pi * w.f5, two_pi * w.f6
        out.append((np.array([1.0, w5 / w.Q5, w5**2]), np.array([1.0, w6 / w.Q6, w6**2]), math.sqrt(w5 * w6)))
    return out


def response(weighting: str, f: np.ndarray) -> np.ndarray:
    """Complex analog response H(j 2 pi f) of a weighting at frequencies f (Hz)."""
    s = 2j * math.pi * np.asarray(f, dtype=float)
    h = np.ones_like(s)
    for b, a, _ in _stages(WEIGHTINGS[weighting]):
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return h


def lowest_sample_rate(weighting: str) -> float:
    """The sample rate (Hz) the weighting's time-domain filter needs to exceed: twice its highest stage
    frequency (the bilinear transform maps a stage only below the Nyquist frequency fs / 2); 200 Hz for the
    band limit f2 = 100 Hz of Wk, Wd, Wc, We and Wj."""
    return 2.0 * max((w_c for _b, _a, w_c in _stages(WEIGHTINGS[weighting])), default=0.0) / (2.0 * math.pi)


def sos(weighting: str, fs: float) -> np.ndarray:
    """Second-order sections (n, 6) of the weighting at sample rate ``fs`` (Hz), which must exceed
    :func:`lowest_sample_rate` (ValueError otherwise)."""
    lowest = lowest_sample_rate(weighting)
    if not fs > lowest:
        raise ValueError(f"{weighting}: sample rate {fs:g} Hz too low: the filter needs more than {lowest:g} Hz")
    sections = []
    for b, a, w_c in _stages(WEIGHTINGS[weighting]):
        fs_warped = w_c / (2.0 * math.tan(w_c / (2.0 * fs)))  # bilinear exact at w_c
        bz, az = scipy.signal.bilinear(b, a, fs=fs_warped)
        sections.append(np.concatenate([np.pad(bz, (3 - bz.size, 0)), np.pad(az, (3 - az.size, 0))]) / az[0])
    return np.array(sections) if sections else np.array([[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]])  # none: identity


def stationary_zi(
    sections: np.ndarray, omega: np.ndarray, period: float, u_re: np.ndarray, u_im: np.ndarray, start: int = 0
) -> np.ndarray:
    """The state of the second-order ``sections`` (n, 6) before sample ``start`` of the input
    ``x_m = sum_k Re(U_k e^{j omega_k m period})`` (lines k: angular frequencies ``omega`` (lines,), rad/s, and
    phasors U_k of real and imaginary parts ``u_re``, ``u_im`` (lines, ...), any channels after the first axis)
    that has acted forever: filtered from it, the output is the stationary response from the first sample on.
    Layout of ``scipy.signal.sosfilt``'s ``zi``: (n, ..., 2); ``period`` in s.

    Per section (transposed direct form II, ``y = b0 x + z1``, ``z1' = b1 x - a1 y + z2``, ``z2' = b2 x - a2 y``)
    with response ``H = H(e^{j omega T})`` and input phasor U at the sample: ``z1 = Re((H - b0) U)``,
    ``z2 = Re((b2 - a2 H) U e^{-j omega T})``; the next section's input phasor is ``H U``. A line at omega = 0
    is handled alike (H is then the DC gain). In real arithmetic only, as :func:`shems_plant.plant.stationary_lines`
    (NumPy's complex loops round by the data's alignment; a study's rows must be the same bits in any process).
    """
    omega = np.asarray(omega, dtype=float)
    u_re, u_im = np.asarray(u_re, dtype=float), np.asarray(u_im, dtype=float)
    expand = (slice(None),) + (None,) * (u_re.ndim - 1)  # omega's lines against the channels
    phase = (omega * (start * period))[expand]
    c0, s0 = np.cos(phase), np.sin(phase)
    u_re, u_im = u_re * c0 - u_im * s0, u_re * s0 + u_im * c0  # U e^{j omega start T}
    c1, s1 = np.cos(omega * period)[expand], np.sin(omega * period)[expand]
    c2, s2 = np.cos(2.0 * omega * period)[expand], np.sin(2.0 * omega * period)[expand]
    zi = np.empty((sections.shape[0], *u_re.shape[1:], 2))
    for i, (b0, b1, b2, _a0, a1, a2) in enumerate(sections):  # a0 = 1 (sos normalises)
        # H = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2) at z^-1 = e^{-j omega T}
        n_re, n_im = b0 + b1 * c1 + b2 * c2, -(b1 * s1 + b2 * s2)
        d_re, d_im = 1.0 + a1 * c1 + a2 * c2, -(a1 * s1 + a2 * s2)
        d2 = d_re * d_re + d_im * d_im
        h_re, h_im = (n_re * d_re + n_im * d_im) / d2, (n_im * d_re - n_re * d_im) / d2
        zi[i, ..., 0] = np.sum((h_re - b0) * u_re - h_im * u_im, axis=0)
        v_re, v_im = b2 - a2 * h_re, -a2 * h_im  # b2 - a2 H
        w_re, w_im = u_re * c1 + u_im * s1, u_im * c1 - u_re * s1  # U e^{-j omega T}
        zi[i, ..., 1] = np.sum(v_re * w_re - v_im * w_im, axis=0)
        u_re, u_im = h_re * u_re - h_im * u_im, h_re * u_im + h_im * u_re  # the next section's input: H U
    return zi


class WeightingFilter:
    """A weighting as a causal time-domain filter, usable chunk by chunk (state kept between calls).

    Args:
        weighting: 'Wk', 'Wd', 'Wc', 'We', 'Wj', 'Wf' or 'none' (unweighted).
        fs: sample rate, Hz.
        zi: the sections' state before the first sample ((n, 2), e.g. :func:`stationary_zi`); None: from rest.
    """

    def __init__(self, weighting: str, fs: float, zi: np.ndarray | None = None) -> None:
        if weighting not in WEIGHTINGS:
            raise ValueError(f"unknown weighting {weighting!r} (choose from {', '.join(WEIGHTINGS)})")
        self.weighting = weighting
        self.fs = fs
        self.sos = sos(weighting, fs)
        self._zi = np.zeros((self.sos.shape[0], 2)) if zi is None else np.array(zi, dtype=float)
        if self._zi.shape != (self.sos.shape[0], 2):
            raise ValueError(f"{weighting}: zi of shape {self._zi.shape}, expected ({self.sos.shape[0]}, 2)")

    def process(self, x: np.ndarray) -> np.ndarray:
        """Weighted samples of the next chunk ``x`` (any length, including 1)."""
        y, self._zi = scipy.signal.sosfilt(self.sos, np.asarray(x, dtype=float), zi=self._zi)
        return y


def weighted(x: np.ndarray, weighting: str, fs: float, zi: np.ndarray | None = None) -> np.ndarray:
    """The whole signal ``x`` (sampled at fs, Hz) filtered by the weighting, from the state ``zi`` (see
    :class:`WeightingFilter`; None: from rest)."""
    return WeightingFilter(weighting, fs, zi).process(x)
