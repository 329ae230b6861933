"""Excitations: ISO 8608 road roughness (eq. 12) and engine forces and moments (eqs. 13-15)."""

from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple

import numpy as np

from .vehicle import Excitation, Road, VehicleData


def iso8608_psd(n: np.ndarray, road: Road) -> np.ndarray:
    """ISO 8608 displacement PSD ``Gd(n) = Gd(n0) (n / n0)^-w``, m^3 (n in cycle/m)."""
    return road.Gd_n0 * (np.asarray(n, dtype=float) / road.n0) ** (-road.w)


def iso8608_band_power(n_lo: np.ndarray, n_hi: np.ndarray, road: Road) -> np.ndarray:
    """Exact integral of the ISO 8608 PSD from ``n_lo`` to ``n_hi``, m^2."""
    c = road.Gd_n0 * road.n0**road.w
    if abs(road.w - 1.0) < 1e-12:
        return c * np.log(n_hi / n_lo)
    e = 1.0 - road.w
    return c * (n_hi**e - n_lo**e) / e


def track_coherence(n: np.ndarray, road: Road, track: float | None) -> np.ndarray:
    """Coherence ``rho(n)`` in [0, 1] of the left and right tracks' profiles at spatial frequency ``n``
    (cycle/m), by ``road.track_coherence``: the real ratio of their cross-spectral density to the PSD, so that
    the squared coherence is ``rho^2``.

    - ``independent``: 0 (independent phases, the model's choice before the option existed);
    - ``identical``: 1 (one profile under both tracks: the road feeds no roll);
    - ``isotropic``: the surface whose every straight line has the ISO 8608 PSD ``Gd ~ n^-w`` (Dodds and
      Robson, J. Sound Vib. 31 (1973) 175-183; Kamash and Robson, J. Sound Vib. 57 (1978) 89-100). Its 2-D
      spectrum is ``~ kappa^-(w + 1)``, and the cross-spectrum of two lines ``track`` apart, the integral
      over the lateral wavenumber, gives ``rho = 2 / Gamma(w/2) (pi n track)^(w/2) K_{w/2}(2 pi n track)``
      (K the modified Bessel function of the second kind; for w = 2, ``x K_1(x)`` with ``x = 2 pi n
      track``): 1 at wavelengths long against the track, about 0.5 where the wavelength is 5 tracks, below
      0.05 at 1.3 tracks. It has no free parameter.

    Args:
        n: spatial frequencies, cycle/m (> 0).
        road: the road (its ``track_coherence`` and waviness ``w``).
        track: distance of the two tracks, m (the vehicle's track width; None only when the coherence does not
            depend on it).

    Raises:
        ValueError: the isotropic coherence without a track width.
    """
    n = np.asarray(n, dtype=float)
    if road.track_coherence == "independent":
        return np.zeros_like(n)
    if road.track_coherence == "identical":
        return np.ones_like(n)
    if track is None:
        raise ValueError("track_coherence: the isotropic track coherence needs the track width")
    import scipy.special  # (here: the isotropic coherence alone needs it, and it costs every node 0.1 s to import)

    nu, x = 0.5 * road.w, 2.0 * np.pi * n * track
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # x -> 0: K -> inf; the limit is 1
        rho = 2.0 / scipy.special.gamma(nu) * (0.5 * x) ** nu * scipy.special.kv(nu, x)
    # (clipped: rounding must not put rho above 1, where sqrt(1 - rho^2) fails)
    return np.where(np.isfinite(rho), np.clip(rho, 0.0, 1.0), 1.0)


#: Veltkamp's splitter 2^27 + 1: cuts a float64 into two 26-bit halves whose pairwise products are exact.
_SPLITTER = 134217729.0

#: Python and call overhead of one segment in :meth:`RoadProfile.sample`, in units of ``L log2 L`` (about
#: that of a 512-point DFT): keeps few harmonics from being summed in thousands of tiny segments.
_SEGMENT_COST = 4096

#: Plans kept by :func:`_chirp_plan`: one per road grid, step and chunk length in use (a run uses two chunk
#: lengths: the plant's chunk and the rest at the end); about 0.3 MB each for the defaults.
_PLANS = 16


def _two_product(a: Any, b: Any) -> tuple[Any, Any]:
    """``(p, e)`` with ``p = fl(a b)`` and ``p + e = a b`` exactly (Dekker's product), elementwise."""
    p = a * b
    a_split, b_split = _SPLITTER * a, _SPLITTER * b
    a_hi, b_hi = a_split - (a_split - a), b_split - (b_split - b)
    a_lo, b_lo = a - a_hi, b - b_hi
    return p, ((a_hi * b_hi - p) + a_hi * b_lo + a_lo * b_hi) + a_lo * b_lo


def _turns(x: tuple[Any, Any], m: Any) -> Any:
    """``m (x_hi + x_lo)`` modulo 1, in [-1/2, 1/2], for integer-valued floats ``m`` (exact below 2^53).

    ``m x_hi = p + e`` exactly and ``p - round(p)``, ``e - round(e)`` are exact, so the error is the rounding
    of two sums and of ``m x_lo``: at most ``2 u (1 + |m x_lo|) <= 2 u (1 + u |m x|)`` turns (u = 2^-53), that
    is 2.2e-16 turns for any ``|m x|`` below 2^45 turns.
    """
    hi, lo = x
    p, e = _two_product(m, hi)
    s = (p - np.round(p)) + (e - np.round(e)) + m * lo
    return s - np.round(s)


class _ChirpPlan(NamedTuple):
    """What :meth:`RoadProfile.sample` reuses for a grid, step and chunk length (Bluestein's chirp-z)."""

    fft_length: int  #: L, a power of two
    segment: int  #: P output samples per segment, P + N - 1 <= L
    input_turns: np.ndarray  #: (N,), (dOmega h / 4 pi) k^2 modulo 1: the chirp on the coefficients
    kernel: np.ndarray  #: (S, L), DFT / L of the chirp W^(-m^2/2) over each segment's lags
    output: np.ndarray  #: (S, P), exp(i omega_0 j h) W^(j^2/2): the chirp and carrier on the output


def chirp_layout(n_harmonics: int, count: int) -> tuple[int, int]:
    """FFT length L and segment count S with which :meth:`RoadProfile.sample` sums N harmonics at ``count``
    times: a signal costs one forward and S inverse DFTs of length L = 2^q >= P + N - 1 for segments of
    P = ceil(count / S) samples; q minimises ``(1 + S) (L log2 L + c)``, c a segment's overhead (the
    defaults: L = 2048, S = 5, P = 1639 for count 8192, N = 400; measured the fastest for N = 1 .. 3000).
    Measured peak memory of a call, plan included: 0.46-0.9 times ``1 kB L + 110 B count``.
    """
    best: tuple[float, int, int] | None = None
    length = 1 << (n_harmonics - 1).bit_length()  # the shortest L with P >= 1
    while True:
        segments = -(-count // (length - n_harmonics + 1))
        cost = (1 + segments) * (length * max(1, length.bit_length() - 1) + _SEGMENT_COST)
        if best is None or cost < best[0]:
            best = (cost, length, segments)
        if segments == 1:
            return best[1], best[2]
        length *= 2


@functools.lru_cache(maxsize=_PLANS)
def _chirp_plan(frequency_first: float, frequency_step: float, h: float, n: int, count: int) -> _ChirpPlan:
    """Segments and chirps of ``sum_k c_k W^(k j)``, ``W = exp(2 pi i frequency_step h)``, k < n, j < count.

    Overlap-save: the output is cut into S segments of P samples that share the coefficients' DFT
    (:func:`chirp_layout`).
    """
    length, segments = chirp_layout(n, count)
    segment = -(-count // segments)
    if (segments * segment + n) ** 2 > 2**53:  # the squared lags below must be exact floats
        raise ValueError(f"count: {count} samples of {n} harmonics exceed one chirp-z transform; split the request")
    half_x = tuple(0.5 * part for part in _two_product(frequency_step, h))  # turns of W^(1/2), exact pair
    total = segments * segment
    # the cosines and sines are the plan's cost: W^(m^2/2) is even in m, so one table of m >= 0 serves the
    # coefficients (m = k), the lags (m = j - k, conjugated) and the output (m = j)
    m = np.arange(max(n, total), dtype=float)
    chirp_turns = _turns(half_x, m * m)
    chirp = np.exp(2j * np.pi * chirp_turns)  # W^(m^2/2)
    lag_chirp = np.concatenate([chirp[n - 1 : 0 : -1], chirp[:total]]).conj()  # W^(-(j-k)^2/2), j-k = 1-N..SP-1
    windows = np.lib.stride_tricks.sliding_window_view(lag_chirp, segment + n - 1)[::segment]  # (S, P + N - 1)
    # the carrier exp(i omega_0 j h) by exact angle addition, j = block q + r: 2 sqrt(SP) cosines, not SP
    block = math.isqrt(total - 1) + 1
    r = np.arange(block, dtype=float)
    carrier_step = _two_product(frequency_first, h)
    carrier = np.outer(
        np.exp(2j * np.pi * _turns(carrier_step, block * r)), np.exp(2j * np.pi * _turns(carrier_step, r))
    )
    plan = _ChirpPlan(
        length,
        segment,
        chirp_turns[:n].copy(),
        np.fft.fft(windows, length, norm="forward"),  # the 1/L of the inverse DFT, done once here
        (chirp[:total] * carrier.ravel()[:total]).reshape(segments, segment),
    )
    for array in plan[2:]:
        array.setflags(write=False)  # shared by every profile on the same grid
    return plan


class RoadProfile:
    """Road heights at the four wheels as a sum of harmonics, eq. (12).

    The band ``n_min..n_max`` is split into N uniform intervals of width dn with centre frequencies
    ``n_k``; harmonic k has amplitude ``sqrt(2 P_k)`` and a random phase uniform on [0, 2 pi).
    Eq. (12) takes ``P_k = Gd(n_k) dn``; we take ``P_k`` as the exact integral of Gd over interval k
    (equal to second order), because on the steep ``n^-2`` spectrum the midpoint rule under-states
    the lowest intervals by up to 6 % and the profile variance by ~3.5 % for the defaults.
    A rear wheel sees its track's front profile delayed by ``(a + b) / v``. Heights and rates are evaluated
    analytically.

    Left and right tracks have independent phases by default; with a coherence ``rho_k`` (:func:`track_coherence`,
    ``road.track_coherence``) the right track's harmonic k is ``A_k (rho_k e^{i phase_Lk} + sqrt(1 - rho_k^2)
    e^{i phase_Rk})``: the expected power of each track stays ``A_k^2`` and the expected cross-power is
    ``rho_k A_k^2`` (the right track's amplitude then varies with the seed, as the sum of two phasors).

    The temporal frequencies are the uniform grid ``f_k = frequency_first + k frequency_step`` (Hz), exactly
    (``v n_k`` to rounding): wheel w's height is ``sum_k A_k cos(2 pi f_k (t - delay_w) + phase_wk)`` with
    these ``f_k`` and the float ``delay_w``, ``t`` and phases.

    Args:
        road: road parameters.
        wheelbase: a + b, m.
        seed: seed of the phases (``numpy.random.default_rng``); the same seed gives the same left track
            whatever the coherence.
        track: distance of the left and right tracks, m (needed by the ``isotropic`` coherence only).
    """

    def __init__(self, road: Road, wheelbase: float, seed: int, track: float | None = None) -> None:
        n_edges = np.linspace(road.n_min, road.n_max, road.n_harmonics + 1)
        self.n = 0.5 * (n_edges[:-1] + n_edges[1:])  #: centre spatial frequencies, cycle/m
        self.amplitude = np.sqrt(2.0 * iso8608_band_power(n_edges[:-1], n_edges[1:], road))  #: m
        phases = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, size=(2, road.n_harmonics))
        #: (4, N) phases of FL, FR, RL, RR (left, right, left, right); with a track coherence the right
        #: track's harmonics mix in the left's (:meth:`phasors` holds the result)
        self.phase = phases[[0, 1, 0, 1]]
        self.speed = road.speed
        self.track = track  #: distance of the left and right tracks, m (None: not given)
        self.delay = np.array([0.0, 0.0, 1.0, 1.0]) * wheelbase / road.speed  #: s, per wheel
        self.frequency_step = road.speed * (road.n_max - road.n_min) / road.n_harmonics  #: v dn, Hz
        self.frequency_first = road.speed * road.n_min + 0.5 * self.frequency_step  #: f_0 = v n_0, Hz
        k = np.arange(road.n_harmonics, dtype=float)
        self.omega = 2.0 * np.pi * (self.frequency_first + self.frequency_step * k)  #: omega_k = 2 pi f_k, rad/s
        # the rear delay folded into the phases, psi_wk = phase_wk - 2 pi (f_k delay_w mod 1): omega_k delay_w
        # is 2 pi n_k (a + b), up to 1e6 rad within the plausibility envelope, too large to round directly
        delay_turns = [self._grid_turns(d, k) for d in self.delay]
        psi = self.phase - 2.0 * np.pi * np.array(delay_turns)
        unit = np.exp(1j * psi)
        self._coefficient = self.amplitude * unit  # A_k exp(i psi_wk), (4, N)
        if road.track_coherence != "independent":
            rho = track_coherence(self.n, road, track)
            # the right wheels (rows 1, 3): rho x the left track's phase at their own delay (a right wheel's delay is
            # its left neighbour's, so that is the left wheel's unit phasor) + the rest their own
            self._coefficient[1::2] = self.amplitude * (rho * unit[0::2] + np.sqrt(1.0 - rho**2) * unit[1::2])

    def phasors(self) -> np.ndarray:
        """(4, N) complex ``A_k exp(i psi_wk)``: wheel w's height is ``Re(sum_k phasor_wk exp(i omega_k t))``, m."""
        return self._coefficient.copy()

    def _grid_turns(self, t: float, k: np.ndarray) -> np.ndarray:
        """``f_k t`` modulo 1, in [-1, 1], for the harmonics ``k`` (floats), within 7e-16 turns (:func:`_turns`)."""
        return _turns(_two_product(self.frequency_first, t), 1.0) + _turns(_two_product(self.frequency_step, t), k)

    def sample(self, t0: float, h: float, count: int, rates: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Heights (m) and rates (m/s) at ``t_j = t0 + j h``, j < count, shapes (count, 4).

        Heights ``sum_k A_k cos(2 pi f_k t_j + psi_wk)``, ``psi_wk = phase_wk - 2 pi f_k delay_w``, and rates
        (their time derivatives). With ``f_k = f_0 + k df`` the sum is
        ``Re[exp(2 pi i f_0 j h) sum_k c_k W^(k j)]``, ``W = exp(2 pi i df h)``,
        ``c_k = A_k exp(i (2 pi f_k t0 + psi_wk))`` (rates: ``i omega_k c_k``), a chirp-z transform: with
        ``k j = (k^2 + j^2 - (j - k)^2) / 2`` it is a convolution of ``c_k W^(k^2/2)`` with ``W^(-m^2/2)``,
        done with numpy's FFT for the four wheels (and rates) at once (Bluestein; segments and chirps in
        :func:`_chirp_plan`, cached per grid, h and count): about ``(count + N) log2 L`` operations per
        signal instead of the direct sum's ``N count``.

        Accuracy: every phase is reduced modulo one turn from exact products (Dekker; the squares ``k^2,
        j^2, (j - k)^2`` are exact integers) before its cosine is taken, each within 1.2e-15 turns, so a
        term's unit phase factors (delay, t0 with the coefficient chirp, lag chirp, output chirp, carrier)
        are together within 3e-14 of their exact product for any t0, h and count: at most ``3e-14 sum_k
        A_k``, not growing with t0 (the plain ``cos(omega_k t_j + psi)`` loses ``omega_k t_j u``, 1.5e-10 rad
        an hour into the default road). The FFT convolution's rounding is of order ``u ||A||_2`` per sample
        in practice (u = 2^-53; a normwise worst-case bound is ~L times larger and not approached). Measured
        against the exact sum (rational arithmetic as in tests/test_road.py): below ``3e-16 sum_k A_k`` for
        the defaults at t0 up to 1e5 s, ``2e-17 sum_k A_k`` at N = 60755 (the test checks the cap
        ``plausibility.MAX_HARMONICS`` = 100000), ``2.1e-15 sum_k A_k`` at worst in 300 random draws over
        the checks' envelope (speed, band, N, h, t0 up to 5e4 s, count).

        ``rates=False`` skips the rates (returned as zeros; half the work), for a model without tyre
        damping. The result depends on (t0, h, count) only (not on earlier calls).
        """
        n = self.omega.size
        plan = _chirp_plan(self.frequency_first, self.frequency_step, h, n, max(count, 1))
        k = np.arange(n, dtype=float)
        turns = self._grid_turns(t0, k) + plan.input_turns  # f_k t0 + (df h / 2) k^2 modulo 1
        c = self._coefficient * np.exp(2j * np.pi * turns)  # c_k W^(k^2/2), (4, N)
        if rates:
            c = np.concatenate([c, c * (1j * self.omega)])
        spectrum = np.fft.fft(c, plan.fft_length)  # (signals, L), shared by the segments
        out = np.zeros((2, *plan.output.shape, 4))  # (heights | rates, segment, sample, wheel)
        # one segment at a time: a few (signals, L) temporaries instead of (signals, S, L) ones, which the
        # allocator returns to the system after each call and then pays page faults for (up to 2x the time)
        for s, (kernel, output) in enumerate(zip(plan.kernel, plan.output)):
            lagged = np.fft.ifft(spectrum * kernel, norm="forward")[:, n - 1 : n - 1 + plan.segment]  # no wrap
            lagged *= output
            out[0, s] = lagged[:4].real.T
            if rates:
                out[1, s] = lagged[4:].real.T
        heights, rate = out.reshape(2, -1, 4)[:, :count]  # both (count, 4), contiguous
        return heights, rate


def road_profile(p: VehicleData, seed: int | None = None) -> RoadProfile:
    """The road of a parameter set: wheelbase ``a + b``, the tracks ``(B_f + B_r) / 2`` apart (the model's
    rear wheels run in the front wheels' tracks), and ``simulation.seed`` unless ``seed`` is given."""
    g = p.geometry
    return RoadProfile(p.road, g.a + g.b, p.simulation.seed if seed is None else seed, 0.5 * (g.B_f + g.B_r))


class EngineExcitation:
    """Engine force and moments of eqs. (13)-(15).

    ``F_ez = 4 m_c r lambda omega0^2 cos(2 omega0 t)`` (N), ``M_ex = M_e (1 + 1.3 sin(2 omega0 t))``
    (N m, roll), ``M_ey = F_ez l`` (N m, pitch), with ``omega0 = 2 pi rpm / 60`` (rad/s).
    """

    def __init__(self, e: Excitation) -> None:
        self.omega0 = 2.0 * np.pi * e.rpm / 60.0  #: crank angular speed, rad/s
        self.force_amplitude = 4.0 * e.m_c * e.r * e.lam * self.omega0**2  #: N
        self.l = e.l
        self.M_e = e.M_e

    def line_phasors(self) -> tuple[float, np.ndarray]:
        """The engine line: its frequency 2 omega0 / 2 pi (Hz) and the complex amplitudes U (3,) of F_ez (N),
        M_ex and M_ey (N m) with ``load(t) = mean + Re(U exp(2 i omega0 t))``: ``U = (F, -1.3 i M_e, F l)``
        (the mean torque M_e is the static part)."""
        F = self.force_amplitude
        return 2.0 * self.omega0 / (2.0 * np.pi), np.array([F, -1.3j * self.M_e, F * self.l])

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Columns F_ez (N), M_ex (N m), M_ey (N m) at times ``t`` (s), shape (len(t), 3)."""
        t = np.asarray(t, dtype=float)
        F_ez = self.force_amplitude * np.cos(2.0 * self.omega0 * t)
        M_ex = self.M_e * (1.0 + 1.3 * np.sin(2.0 * self.omega0 * t))
        return np.column_stack([F_ez, M_ex, F_ez * self.l])
