"""Excitations: ISO 8608 road roughness (eq. 12) and engine forces and moments (eqs. 13-15)."""

from __future__ import annotations

import math

import numpy as np

from .params import Excitation, Road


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


class RoadProfile:
    """Road heights at the four wheels as a sum of harmonics, eq. (12).

    The band ``n_min..n_max`` is split into N uniform intervals of width dn with centre frequencies
    ``n_k``; harmonic k has amplitude ``sqrt(2 P_k)`` and a random phase uniform on [0, 2 pi).
    Eq. (12) takes ``P_k = Gd(n_k) dn``; we take ``P_k`` as the exact integral of Gd over interval k
    (equal to second order), because on the steep ``n^-2`` spectrum the midpoint rule under-states
    the lowest intervals by up to 6 % and the profile variance by ~3.5 % for the defaults.
    Left and right tracks have independent phases; a rear wheel sees its track's front profile
    delayed by ``(a + b) / v``. Heights and rates are evaluated analytically.

    Args:
        road: road parameters.
        wheelbase: a + b, m.
        seed: seed of the phases (``numpy.random.default_rng``).
    """

    def __init__(self, road: Road, wheelbase: float, seed: int) -> None:
        n_edges = np.linspace(road.n_min, road.n_max, road.n_harmonics + 1)
        self.n = 0.5 * (n_edges[:-1] + n_edges[1:])  #: centre spatial frequencies, cycle/m
        self.amplitude = np.sqrt(2.0 * iso8608_band_power(n_edges[:-1], n_edges[1:], road))  #: m
        phases = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, size=(2, road.n_harmonics))
        self.phase = phases[[0, 1, 0, 1]]  #: (4, N) phases of FL, FR, RL, RR (left, right, left, right)
        self.speed = road.speed
        self.delay = np.array([0.0, 0.0, 1.0, 1.0]) * wheelbase / road.speed  #: s, per wheel
        self.omega = 2.0 * np.pi * self.n * road.speed  #: temporal angular frequencies, rad/s

    def sample(self, t0: float, h: float, count: int, rates: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Heights (m) and rates (m/s) at ``t_j = t0 + j h``, j < count, shapes (count, 4).

        The time is split into block starts ``s_b = t0 + h B b`` and offsets ``h i``, so that
        ``cos(omega (s_b + h i) + psi) = cos(omega h i) cos(omega s_b + psi) - sin(omega h i) sin(omega s_b + psi)``:
        the sum over the harmonics is one real matrix product of the (block x 2N) offset basis with the
        (2N x blocks) coefficients instead of ``count * 4 * N`` cosines; the result equals the direct sum
        to rounding. ``rates=False`` skips the rates (returned as zeros; half the work), for a model
        without tyre damping.
        """
        block = max(1, math.isqrt(count))
        n_blocks = -(-count // block)
        offset_angle = np.outer(np.arange(block) * h, self.omega)  # (block, N)
        basis = np.hstack([np.cos(offset_angle), np.sin(offset_angle)])  # (block, 2N)
        starts = t0 + h * block * np.arange(n_blocks)  # (n_blocks,)
        # block angles omega s_b + psi_w, psi_w = phase - omega delay_w, by the same angle addition: the
        # cosines of omega s_b are shared by the four wheels
        start_angle = np.outer(self.omega, starts)[:, None, :]  # (N, 1, n_blocks)
        cos_s, sin_s = np.cos(start_angle), np.sin(start_angle)
        psi = (self.phase - self.omega[None, :] * self.delay[:, None]).T[:, :, None]  # (N, 4, 1)
        cos_p, sin_p = np.cos(psi), np.sin(psi)
        amplitude = self.amplitude[:, None, None]
        a_cos = amplitude * (cos_s * cos_p - sin_s * sin_p)  # A cos(omega s_b + psi), (N, 4, n_blocks)
        a_sin = amplitude * (sin_s * cos_p + cos_s * sin_p)
        n, signals = self.omega.size, 8 if rates else 4
        coeff = np.empty((2 * n, signals, n_blocks))  # rows: cos then sin offsets; columns: signal, block
        coeff[:n, :4], coeff[n:, :4] = a_cos, -a_sin  # heights
        if rates:  # d/dt of the heights
            w = self.omega[:, None, None]
            coeff[:n, 4:], coeff[n:, 4:] = -w * a_sin, -w * a_cos
        total = basis @ coeff.reshape(2 * n, signals * n_blocks)  # (block, signals * n_blocks)
        total = total.reshape(block, signals, n_blocks).transpose(1, 2, 0).reshape(signals, -1)[:, :count].T
        heights = total[:, :4].copy()
        return heights, total[:, 4:].copy() if rates else np.zeros_like(heights)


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

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Columns F_ez (N), M_ex (N m), M_ey (N m) at times ``t`` (s), shape (len(t), 3)."""
        t = np.asarray(t, dtype=float)
        F_ez = self.force_amplitude * np.cos(2.0 * self.omega0 * t)
        M_ex = self.M_e * (1.0 + 1.3 * np.sin(2.0 * self.omega0 * t))
        return np.column_stack([F_ez, M_ex, F_ez * self.l])
