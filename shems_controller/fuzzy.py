"""A vectorised two-input Mamdani fuzzy inference engine.

AND = min, implication = min, aggregation = max, centroid defuzzification. Input sets are uniform
triangles over [-1, 1]; inputs are clipped to the universe first, so the outermost sets act as
shoulders (an input beyond the universe keeps full membership of the outer set). Output sets are
triangles forming a uniform partition of the output universe (half-width = spacing of the centres).

Centroid: by default exact. On the interval between two output centres only those two sets have
membership (1 - u and u, u in [0, 1]), so the aggregate there is ``max(min(s_i, 1 - u), min(s_i+1, u))``
with the set strengths s; it is piecewise linear and its area and first moment have a closed form per
interval (see ``MamdaniEngine._exact_integrals``), so the centroid is the exact Mamdani centroid with no grid,
evaluated on (inputs, intervals) arrays. With a ``resolution`` the centroid is instead the trapezoidal
rule on a grid of that many points (rounded up to the same count on every interval), as fuzzy libraries
compute it, with the grid sums also in closed form (``MamdaniEngine._grid_integrals``); it converges to
the exact centroid as O(step^2) (at 401 points within 1.6e-4 of the output universe's width for
Table 2, 6e-6 for Table 1). If no rule fires (possible only with an incomplete table),
the output is the centre of the output universe.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


def triangles(x: np.ndarray, centres: np.ndarray, half_width: float) -> np.ndarray:
    """Memberships (..., n_sets) of triangles with the given centres and half-width at points x."""
    return np.maximum(0.0, 1.0 - np.abs(x[..., None] - centres) / half_width)


@dataclass(frozen=True)
class RuleBase:
    """A complete two-input rule table.

    Attributes:
        name: short name.
        input_labels: labels of the input sets, from the most negative (centres uniform on [-1, 1]).
        output_labels: labels of the output sets.
        output_centres: centres of the output triangles (uniformly spaced).
        output_range: (low, high) of the output universe.
        table: ``table[i][j]`` = output label for ``zdot`` in set i and ``z`` in set j.
    """

    name: str
    input_labels: tuple[str, ...]
    output_labels: tuple[str, ...]
    output_centres: tuple[float, ...]
    output_range: tuple[float, float]
    table: tuple[tuple[str, ...], ...]

    def __post_init__(self) -> None:
        n = len(self.input_labels)
        if len(self.table) != n or any(len(row) != n for row in self.table):
            raise ValueError(f"{self.name}: rule table must be {n} x {n}")
        unknown = {c for row in self.table for c in row} - set(self.output_labels)
        if unknown:
            raise ValueError(f"{self.name}: unknown output labels {sorted(unknown)}")

    def rule(self, zdot_label: str, z_label: str) -> str:
        """Consequent of the rule 'if zdot is zdot_label and z is z_label'."""
        return self.table[self.input_labels.index(zdot_label)][self.input_labels.index(z_label)]


class MamdaniEngine:
    """Evaluates a :class:`RuleBase` on arrays of normalised input pairs.

    Args:
        rules: the rule base.
        resolution: None (default) for the exact centroid; else the number of points (>= 201) of the
            output grid of the trapezoidal centroid.
    """

    def __init__(self, rules: RuleBase, resolution: int | None = None) -> None:
        if resolution is not None and resolution < 201:
            raise ValueError("resolution must be >= 201 (or None for the exact centroid)")
        self.rules = rules
        self.resolution = resolution
        n = len(rules.input_labels)
        self._in_half = 2.0 / (n - 1)
        lo, hi = rules.output_range
        centres = np.asarray(rules.output_centres)
        intervals = centres.size - 1
        self._spacing = (hi - lo) / intervals  # d
        self._set_weights = np.r_[1.0, np.full(intervals - 1, 2.0), 1.0]  # halves of each set on the universe
        self._set_moment_weights = self._set_weights * centres
        self._midpoints = centres[:-1] + 0.5 * self._spacing
        # conclusion (output set index) of every rule, i = zdot set, j = z set, flattened i * n + j
        self._conclusion = np.array([rules.output_labels.index(c) for row in rules.table for c in row])
        self._n_in = n
        # the four rules around an input pair: (lower, upper) set of zdot and of z, offset in the flat table
        self._zdot_side, self._z_side = np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1])
        self._rule_offsets = (self._zdot_side * n + self._z_side)[:, None]
        self._n_out = centres.size
        self._centre = 0.5 * (lo + hi)
        self.grid: np.ndarray | None = None  #: output grid of the trapezoidal centroid (None: exact)
        if resolution is not None:
            # the grid puts the same P points on every interval (resolution rounded up to 1 + P * intervals)
            self._per_interval = -(-(resolution - 1) // intervals)
            self.grid = np.linspace(lo, hi, self._per_interval * intervals + 1)
            P = float(self._per_interval)
            # coefficients of the g1, g2 and tent sums ``alpha tri_K + (beta - gamma K) x`` (_grid_integrals)
            self._grid_coefficients = (
                np.array([1.0, 1.0, 2.0])[:, None, None],
                np.array([P, P - 1.0, P - 1.0])[:, None, None],
                np.array([1.0, 1.0, 2.0])[:, None, None],
            )
        self._centres = centres

    def strengths(self, z: np.ndarray, zdot: np.ndarray) -> np.ndarray:
        """Strength (B, n_out) of every output set for flat inputs ``z``, ``zdot`` (B,), clipped to [-1, 1].

        The input sets are a uniform partition, so an input has membership ``1 - f`` in the set i below it
        and ``f`` in the set i + 1 above (none elsewhere): at most four rules fire, (i, j), (i, j+1),
        (i+1, j) and (i+1, j+1) with strengths min(zdot membership, z membership), and each output set
        takes the max over the rules that conclude it (AND = min, aggregation = max).
        """
        count, n = z.size, self._n_in
        both = np.concatenate([zdot, z])
        if not np.isfinite(both).all():
            raise ValueError("fuzzy inputs must be finite (got NaN or inf)")
        position = (np.minimum(np.maximum(both, -1.0), 1.0) + 1.0) / self._in_half  # in [0, n - 1]
        lower = np.minimum(position.astype(np.intp), n - 2)
        upper_mu = position - lower  # membership of the set above; 1 - upper_mu of the set below
        rule = lower[:count] * n + lower[count:]  # the (lower zdot set, lower z set) rule
        mu = np.stack([1.0 - upper_mu, upper_mu])  # (lower, upper set) x (zdot inputs, z inputs)
        firing = np.minimum(mu[self._zdot_side, :count], mu[self._z_side, count:])  # (4, B)
        index = np.arange(0, count * self._n_out, self._n_out) + self._conclusion[rule + self._rule_offsets]
        strength = np.zeros((count, self._n_out))
        np.maximum.at(strength.reshape(-1), index.ravel(), firing.ravel())
        return strength

    def _exact_integrals(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Area and first moment (B,) of the aggregate of set strengths ``s`` (B, n_out), divided by the spacing d.

        With u in [0, 1] across the interval k between centres c_k and c_k+1, the aggregate is
        ``f = g1 + g2 - min(g1, g2)``, ``g1 = min(s_k, 1 - u)``, ``g2 = min(s_k+1, u)`` and
        ``min(g1, g2) = min(L_k, u, 1 - u)``, ``L_k = min(s_k, s_k+1, 1/2)``. Per set the clipped triangle
        has area ``d P(s)`` per half, ``P(s) = s - s^2/2``, and a full (interior) one has its moment at its
        centre; an end set's half triangle has the moment ``d (c P(s) +- d M(s))``, ``M(s) = int u min(s, 1 - u)
        du = s/2 - s^2/2 + s^3/6``; the tent ``min(L, u, 1 - u)`` has area ``L - L^2`` and its moment at the
        interval's midpoint m_k. Hence ``area/d = sum_i w_i P(s_i) - sum_k T_k`` and ``moment/d = sum_i w_i
        c_i P(s_i) - sum_k m_k T_k + d (M(s_0) - M(s_last))`` with w = 1 for the two end sets, 2 inside, and
        ``T_k = L_k - L_k^2``. Sums are per row (no BLAS), so each row is independent of the others.
        """
        n = s.shape[1]
        P = s - 0.5 * s * s
        T = np.minimum(s[:, :-1], s[:, 1:])
        np.minimum(T, 0.5, out=T)  # L
        T -= T * T
        # both sums in one reduction over contiguous rows: [w P, -T] and [w c P, -m T]
        parts = np.empty((2, s.shape[0], 2 * n - 1))
        np.multiply(P, self._set_weights, out=parts[0, :, :n])
        np.negative(T, out=parts[0, :, n:])
        np.multiply(P, self._set_moment_weights, out=parts[1, :, :n])
        np.multiply(T, -self._midpoints, out=parts[1, :, n:])
        area, moment = parts.sum(axis=-1)
        first, last = s[:, 0], s[:, -1]
        moment += self._spacing * (
            (first * (0.5 - first * (0.5 - first / 6.0))) - (last * (0.5 - last * (0.5 - last / 6.0)))
        )
        return area, moment

    def _grid_integrals(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Trapezoidal-rule area and first moment (B,) of the aggregate on the grid, divided by its step.

        The aggregate sampled at the P grid points ``u_p = p / P`` (p < P) of interval k is
        ``g1 + g2 - min(L_k, u, 1 - u)`` as in :meth:`_exact_integrals`; each term sampled on a uniform grid
        has sums ``sum_p F(u_p)`` and ``sum_p u_p F(u_p)`` in closed form by counting the points below its
        kink (``floor(a P)``), so the grid result costs no grid (equal to summing the sampled aggregate,
        to rounding). The first and the last grid points (the end centres) have half weight.
        """
        P = float(self._per_interval)
        X = np.empty((3, s.shape[0], s.shape[1] - 1))  # a, b, L, contiguous
        X[0], X[1] = s[:, :-1], s[:, 1:]
        np.minimum(X[0], X[1], out=X[2])
        np.minimum(X[2], 0.5, out=X[2])
        # kink counts of the three terms at once: g1 = min(a, 1 - u) at u = 1 - q/P, q = 1..P (Q points with
        # q/P <= a); g2 = min(b, u) at u = p/P, p = 0..P-1 (p <= R below the kink); min(L, u, 1 - u) rising
        # on p = 0..J, falling on q = P - p = 1..J, L between (P - 2J - 1 points; -1 when L = 1/2 on an even
        # grid, which removes the point counted by both sides)
        K = np.floor(X * P)  # Q, R, J
        np.minimum(K[1], P - 1.0, out=K[1])
        tri = K * (K + 1.0) / (2.0 * P)  # sum_{k <= K} k / P
        # sums of the terms: g1 = tri_Q + (P - Q) a, g2 = tri_R + (P - 1 - R) b, tent = 2 tri_J + (P - 1 - 2 J) L;
        # with u: g1_u = g1 - sq_Q - a ((P + 1)/2 - tri_Q), g2_u = sq_R + b ((P - 1)/2 - tri_R),
        # tent_u = tri_J + L ((P - 1)/2 - J), sq_K = sum_{k <= K} (k / P)^2 = tri_K (2 K + 1) / (3 P)
        alpha, beta, gamma = self._grid_coefficients
        sums = alpha * tri + (beta - gamma * K) * X  # g1, g2, tent: (3, B, intervals)
        squares = tri[:2] * (2.0 * K[:2] + 1.0) / (3.0 * P)
        moments = np.empty_like(X)
        np.subtract(sums[0], squares[0], out=moments[0])
        moments[1], moments[2] = squares[1], tri[2]
        slope = np.empty_like(X)
        np.subtract(tri[0], 0.5 * (P + 1.0), out=slope[0])
        np.subtract(0.5 * (P - 1.0), tri[1], out=slope[1])
        np.subtract(0.5 * (P - 1.0), K[2], out=slope[2])
        moments += slope * X
        parts = np.empty((2,) + X.shape[1:])  # per interval: sum of f, sum of x f / d; one reduction for both
        np.subtract(sums[0] + sums[1], sums[2], out=parts[0])
        np.multiply(parts[0], self._centres[:-1], out=parts[1])
        parts[1] += self._spacing * (moments[0] + moments[1] - moments[2])
        area, moment = parts.sum(axis=-1)
        first, last = s[:, 0], s[:, -1]
        c = self._centres
        area += 0.5 * (last - first)
        moment += 0.5 * (c[-1] * last - c[0] * first)
        return area, moment

    def evaluate(self, z: np.ndarray, zdot: np.ndarray) -> np.ndarray:
        """Crisp outputs for normalised inputs ``z`` and ``zdot`` (same shape; clipped to [-1, 1]).

        Each output depends on its own input pair only (element-wise arithmetic and per-row sums, no
        BLAS), so it is the same whatever else is in the batch.

        Raises:
            ValueError: if any input is NaN or infinite.
        """
        z, zdot = np.asarray(z, dtype=float), np.asarray(zdot, dtype=float)
        if z.shape != zdot.shape:
            z, zdot = np.broadcast_arrays(z, zdot)
        shape, count = z.shape, z.size
        strength = self.strengths(z.ravel(), zdot.ravel())
        if self.grid is None:
            area, moment = self._exact_integrals(strength)
        else:
            area, moment = self._grid_integrals(strength)
        out = np.full(count, self._centre)
        np.divide(moment, area, out=out, where=area > 0.0)
        return out.reshape(shape)


def uniform_centres(count: int, low: float, high: float) -> tuple[float, ...]:
    """``count`` uniformly spaced centres from low to high."""
    return tuple(float(c) for c in np.linspace(low, high, count))


def make_rulebase(
    name: str,
    input_labels: Sequence[str],
    output_labels: Sequence[str],
    output_range: tuple[float, float],
    table: Sequence[Sequence[str]],
) -> RuleBase:
    """A rule base whose output centres are spread uniformly over the output range."""
    return RuleBase(
        name,
        tuple(input_labels),
        tuple(output_labels),
        uniform_centres(len(output_labels), *output_range),
        output_range,
        tuple(tuple(row) for row in table),
    )
