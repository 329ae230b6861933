"""Spectral ride prediction: expected ISO 2631-1 weighted r.m.s. for a constant mount damping.

For a constant ``c_semi`` the model is linear, so the expected weighted mean square of each body
signal (z_b'' with Wk, pitch phi'' and roll theta'' with We, eq. 16) is the road part plus the engine
part, uncorrelated (the road phases are random, the engine lines deterministic):

- road (eq. 12, ISO 8608): temporal PSD ``G(f) = Gd(f / v) / v`` (m^2/Hz) on each track over
  ``n_min v .. n_max v``; on a track the rear wheel sees the front input delayed by ``(a + b) / v``, so a
  track's response is ``H_front + H_rear e^{-j omega tau}`` (:class:`~shems_plant.excitation.RoadProfile`
  defines tracks, delay, lines and the tracks' coherence ``rho``, used here as is);
  ``ms_road = integral G(f) (|W H_L|^2 + |W H_R|^2 + 2 rho(f / v) Re(W H_L conj(W H_R))) df`` (the last
  term 0 for independent tracks, the default);
- engine (eqs. 13-15): one line at ``2 omega0`` with the coherent phasors of F_ez, M_ey (cos) and M_ex
  (sin) taken from :class:`~shems_plant.excitation.EngineExcitation` itself; the mean torque is static
  and drops out; ``ms_engine = |W Y|^2 / 2``.

Two road spectra (``spectrum``):

- ``"continuous"`` (the main figure): the integral of the continuous ISO 8608 PSD, by the trapezoidal
  rule in ``ln f`` on a logarithmic grid. It is the expectation for the road of the standard, independent
  of how a simulation discretises it.
- ``"lines"``: the time-domain road is a sum of N = ``n_harmonics`` harmonics with the exact band power
  P_k of each uniform interval, so the expected mean square of a simulation is exactly the line sum
  ``sum_k P_k |W H(f_k)|^2``. It differs from the integral by the interval grid (by ~0.1-1 % with the
  defaults, more where a resonance is narrower than an interval) and is what seed-averaged simulations
  are compared with.

``as_simulated=True`` further replaces the continuous model by the steady state of the plant's Newmark
integrator (step ``simulation.step``, see :mod:`shems_plant.frequency`) and the analog weighting by the
digital filters of :mod:`shems_analysis.iso2631` at the control rate (their bilinear transform bends the
response near the 59 Hz engine line): the exact expectation of the mean square of a simulated run in
steady state. With ``spectrum="lines"`` it is the reference of the seed-averaged validation.

Per-band contributions: the cumulative weighted mean square against frequency, and its increments
over the 1/3-octave bands of IEC 61260 (base 10, centres ``10^(k/10)`` Hz), so that a user sees which
band dominates and where the mount damping adds or removes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.integrate
import scipy.signal

from shems_plant.excitation import EngineExcitation, iso8608_psd, road_profile, track_coherence
from shems_plant.frequency import ENGINE_INPUTS, FrequencyResponse, as_damping, frequency_response
from shems_plant.params import Road, VehicleParameters

from .iso2631 import response, sos
from .metrics import combined
from .report import SIGNALS, signals

Spectrum = Literal["continuous", "lines"]

#: Points of the logarithmic frequency grid of the continuous integral (the 1/3-octave band edges
#: inside the band are added, so that band contributions need no interpolation). 500 points over the
#: default band 0.23..60 Hz are ~210 per decade, ~15 across the half-power width of the least damped
#: resonance (the engine bounce at 10 Hz): doubling them changes the mean squares by <= 6e-6 (a_wb at
#: c_min; measured on 2026-12-17 at c_semi 0, 1000, 2000; tests/test_spectral.py checks < 0.1 %), at ~10 ms
#: per damping value.
DEFAULT_POINTS = 500

#: Wheels of each track (rows of :attr:`~shems_plant.excitation.RoadProfile.phase`): left (FL, RL), right (FR, RR).
TRACKS = ((0, 2), (1, 3))
#: Samples per period used to take the engine line's phasors from :meth:`EngineExcitation.sample`
#: (the discrete Fourier coefficient of a sampled sinusoid over one whole period is exact for > 2).
_ENGINE_SAMPLES = 16


def weighting_response(weighting: str, f: np.ndarray, fs: float | None = None) -> np.ndarray:
    """Complex response of an ISO 2631-1 weighting at ``f`` (Hz): analog, or the digital filter at ``fs`` (Hz)."""
    if fs is None:
        return response(weighting, f)
    return scipy.signal.sosfreqz(sos(weighting, fs), worN=np.asarray(f, dtype=float), fs=fs)[1]


def third_octave_edges(f_lo: float, f_hi: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact centres ``10^(k/10)`` (Hz) of the 1/3-octave bands covering f_lo..f_hi, and their edges (n + 1)."""
    k = np.arange(np.floor(10 * np.log10(f_lo) + 0.5), np.floor(10 * np.log10(f_hi) + 0.5) + 1)
    return 10.0 ** (k / 10), 10.0 ** ((np.append(k, k[-1] + 1) - 0.5) / 10)


@dataclass(frozen=True)
class Band:
    """Weighted mean square (units of the signal squared) of the signals of :data:`SIGNALS` in one band."""

    centre: float  #: Hz
    lo: float  #: Hz
    hi: float  #: Hz
    mean_square: np.ndarray  #: (3,) a_wb (m^2/s^4), a_wphi, a_wtheta (rad^2/s^4)


@dataclass(frozen=True)
class RidePrediction:
    """Expected weighted figures of one constant damping.

    Attributes:
        c_semi: semi-active damping per mount, N s/m (4,).
        spectrum: "continuous" or "lines" (see the module docstring).
        as_simulated: Newmark steady state and digital weighting instead of the continuous model.
        f: frequency grid (continuous) or road line frequencies (lines), Hz.
        road_cumulative: (len(f), 3) road part of the weighted mean square from the lowest road
            frequency up to f, for a_wb (m^2/s^4), a_wphi and a_wtheta (rad^2/s^4).
        engine_frequency: the engine line 2 omega0, Hz.
        engine_mean_square: (3,) the engine line's weighted mean squares.
    """

    c_semi: np.ndarray
    spectrum: Spectrum
    as_simulated: bool
    f: np.ndarray
    road_cumulative: np.ndarray
    engine_frequency: float
    engine_mean_square: np.ndarray

    @property
    def road_mean_square(self) -> np.ndarray:
        """(3,) road part of the weighted mean squares."""
        return self.road_cumulative[-1]

    @property
    def mean_square(self) -> np.ndarray:
        """(3,) expected weighted mean squares of a_wb, a_wphi, a_wtheta."""
        return self.road_mean_square + self.engine_mean_square

    @property
    def rms(self) -> dict[str, float]:
        """Expected weighted r.m.s. ``sqrt(E[a_w^2])``: a_wb (m/s^2), a_wphi and a_wtheta (rad/s^2)."""
        return {name: float(np.sqrt(ms)) for (name, *_), ms in zip(SIGNALS, self.mean_square)}

    @property
    def a_v(self) -> float:
        """Point vibration total value from the expected r.m.s. values (ISO 2631-1 factors), m/s^2."""
        r = self.rms
        return combined(r["a_wb"], r["a_wtheta"], r["a_wphi"])

    def cumulative(self, f: np.ndarray) -> np.ndarray:
        """(len(f), 3) weighted mean square of all content (road and engine) at frequencies <= f (Hz)."""
        f = np.atleast_1d(np.asarray(f, dtype=float))
        if self.spectrum == "continuous":
            road = np.column_stack([np.interp(f, self.f, c, left=0.0) for c in self.road_cumulative.T])
        else:
            i = np.searchsorted(self.f, f, side="right") - 1
            road = np.where((i >= 0)[:, None], self.road_cumulative[np.maximum(i, 0)], 0.0)
        return road + (f >= self.engine_frequency)[:, None] * self.engine_mean_square

    def bands(self) -> list[Band]:
        """Contributions of the 1/3-octave bands from the lowest road frequency to the engine line."""
        centres, edges = third_octave_edges(self.f[0], max(self.f[-1], self.engine_frequency))
        below = self.cumulative(edges - 1e-12 * edges)  # content strictly below each edge
        below[-1] = self.mean_square
        return [
            Band(float(c), float(lo), float(hi), below[i + 1] - below[i])
            for i, (c, lo, hi) in enumerate(zip(centres, edges[:-1], edges[1:]))
        ]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record: figures, engine share, and per band mean squares and cumulative r.m.s."""
        names = [name for name, *_ in SIGNALS]
        cumulative = np.zeros(len(names))
        bands = []
        for band in self.bands():
            cumulative = cumulative + band.mean_square
            bands.append(
                {
                    "centre_hz": round(band.centre, 4),
                    "lo_hz": band.lo,
                    "hi_hz": band.hi,
                    **{f"{n}_ms": float(v) for n, v in zip(names, band.mean_square)},
                    **{f"{n}_cumulative_rms": float(np.sqrt(v)) for n, v in zip(names, cumulative)},
                }
            )
        return {
            "c_semi": self.c_semi.tolist(),
            "spectrum": self.spectrum,
            "as_simulated": self.as_simulated,
            **self.rms,
            "a_v": self.a_v,
            "engine_line_hz": self.engine_frequency,
            "engine_share": {n: float(e / t) for n, e, t in zip(names, self.engine_mean_square, self.mean_square)},
            "dominant_band_hz": {n: bands[int(np.argmax([b[f"{n}_ms"] for b in bands]))]["centre_hz"] for n in names},
            "bands": bands,
        }


def track_responses(params: VehicleParameters, frf: FrequencyResponse) -> np.ndarray:
    """(n, 6, 2) rigid-body accelerations per m of the left and right track profiles (m/s^2 or rad/s^2 per m):
    ``H_front + H_rear e^{-j omega tau}`` with the rear wheels' delays of :class:`RoadProfile`."""
    delay = road_profile(params, seed=0).delay  # (4,), s
    shift = np.exp(-2j * np.pi * frf.f[:, None] * delay[None, :])  # (n, 4)
    return np.stack(
        [np.einsum("nsw,nw->ns", frf.acceleration[:, :, list(wheels)], shift[:, list(wheels)]) for wheels in TRACKS],
        axis=2,
    )


def band_comparison(predictions: Sequence[RidePrediction], signal: str = "a_wb") -> list[dict[str, Any]]:
    """Per 1/3-octave band: the mean square of ``signal`` for each prediction and its change against the
    first one, both also as % of the first one's total (positive change = the damping adds there)."""
    column = [name for name, *_ in SIGNALS].index(signal)
    per = [p.bands() for p in predictions]
    total = predictions[0].mean_square[column]
    rows = []
    for i, band in enumerate(per[0]):
        values = [bands[i].mean_square[column] for bands in per]
        rows.append(
            {
                "centre_hz": round(band.centre, 4),
                "lo_hz": band.lo,
                "hi_hz": band.hi,
                "mean_square": values,
                "share_percent": [100 * v / total for v in values],
                "change_percent": [100 * (v - values[0]) / total for v in values],
            }
        )
    return rows


def engine_phasors(params: VehicleParameters) -> tuple[float, np.ndarray]:
    """The engine line: frequency 2 omega0 (Hz) and complex amplitudes of F_ez (N), M_ex, M_ey (N m).

    Taken as the Fourier coefficient of :meth:`EngineExcitation.sample` over one period, so the
    amplitudes and the cos/sin phases are those of the time-domain excitation by construction
    (``x(t) = Re(U e^{j 2 omega0 t})``; the mean torque M_e is the static part and drops out).
    """
    engine = EngineExcitation(params.excitation)
    omega = 2.0 * engine.omega0
    t = np.arange(_ENGINE_SAMPLES) * (2.0 * np.pi / omega) / _ENGINE_SAMPLES
    phasors = (2.0 / _ENGINE_SAMPLES) * (np.exp(-1j * omega * t) @ engine.sample(t))
    return omega / (2.0 * np.pi), phasors


def road_cumulative(road: Road, f: np.ndarray, power: np.ndarray) -> np.ndarray:
    """Mean square of a response to one ISO 8608 track, from ``f[0]`` up to each ``f``: (len(f), ...).

    ``int_{f[0]}^{f} G(f') power(f') df'`` with the road's temporal PSD ``G(f) = Gd(f / v) / v`` (m^2/Hz,
    one-sided; v = ``road.speed``) and ``power`` = |H(f)|^2 (len(f), ...) the squared gain of the response
    per m of profile, by the trapezoidal rule in ``ln f`` (``df = f d ln f``) on the increasing grid ``f``
    (Hz, > 0): on a logarithmic grid the integrand ``f G |H|^2`` varies smoothly between the points.
    """
    shape = (-1,) + (1,) * (power.ndim - 1)  # f along the first axis of power
    temporal = (iso8608_psd(f / road.speed, road) / road.speed).reshape(shape)  # G(f), m^2/Hz
    return scipy.integrate.cumulative_trapezoid(f.reshape(shape) * (temporal * power), np.log(f), axis=0, initial=0.0)


def predict_ride(
    params: VehicleParameters,
    c_semi: float | Sequence[float],
    *,
    spectrum: Spectrum = "continuous",
    as_simulated: bool = False,
    points: int = DEFAULT_POINTS,
    rotational: str = "We",
) -> RidePrediction:
    """Expected ISO 2631-1 weighted figures of the scenario of ``params`` with constant ``c_semi`` (N s/m).

    Args:
        params: vehicle and scenario (road class, band, speed, rpm; the step and control period only
            with ``as_simulated``).
        c_semi: one value for all mounts or four values, N s/m.
        spectrum: "continuous" (ISO 8608 integral, the main figure) or "lines" (the N harmonics of the
            time-domain road).
        as_simulated: the Newmark integrator's steady state and the digital weighting filters.
        points: logarithmic grid points of the continuous integral (>= 2; the band edges are added).
        rotational: weighting of the pitch and roll figures, ``We`` or ``none`` (:func:`signals`).

    Raises:
        ValueError: invalid c_semi, spectrum or points.
    """
    if spectrum not in ("continuous", "lines"):
        raise ValueError(f"spectrum: expected 'continuous' or 'lines', got {spectrum!r}")
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 2:
        raise ValueError(f"points: need an integer >= 2, got {points!r}")
    road = road_profile(params, seed=0)  # lines and delays only
    v = road.speed
    if spectrum == "continuous":
        f_lo, f_hi = params.road.n_min * v, params.road.n_max * v
        edges = third_octave_edges(f_lo, f_hi)[1]
        f = np.union1d(np.geomspace(f_lo, f_hi, points), edges[(edges > f_lo) & (edges < f_hi)])
    else:
        f = road.n * v
    f_engine, engine_u = engine_phasors(params)
    step = params.simulation.step if as_simulated else None
    fs = 1.0 / params.simulation.control_period if as_simulated else None
    frf = frequency_response(params, c_semi, np.append(f, f_engine), step)
    W = np.column_stack([weighting_response(w, frf.f, fs) for _, _, w, _ in signals(rotational)])  # (n + 1, 3)
    weighted = W[:-1, :, None] * track_responses(params, frf)[:-1, :3]  # (n, 3, 2): left, right track
    rho = track_coherence(f / v, params.road, road.track)[:, None]
    cross = 2.0 * rho * np.real(weighted[..., 0] * np.conj(weighted[..., 1]))
    # (>= 0 for |rho| <= 1; identical tracks cancel a symmetric car's roll to rounding, which may be below 0)
    power = np.maximum(np.sum(np.abs(weighted) ** 2, axis=2) + cross, 0.0)
    engine_h = frf.acceleration[-1, :3]
    if spectrum == "continuous":
        cumulative = road_cumulative(params.road, f, power)
    else:
        cumulative = np.cumsum((0.5 * road.amplitude**2)[:, None] * power, axis=0)  # P_k = amplitude^2 / 2
    engine_ms = 0.5 * np.abs(W[-1] * (engine_h[:, ENGINE_INPUTS] @ engine_u)) ** 2
    return RidePrediction(as_damping(c_semi), spectrum, as_simulated, f, cumulative, f_engine, engine_ms)
