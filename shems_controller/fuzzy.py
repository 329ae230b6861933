"""A vectorised two-input Mamdani fuzzy inference engine.

AND = min, implication = min, aggregation = max, centroid defuzzification. Input sets are uniform
triangles over [-1, 1]; inputs are clipped to the universe first, so the outermost sets act as
shoulders (an input beyond the universe keeps full membership of the outer set). Output sets are
triangles forming a uniform partition of the output universe (half-width = spacing of the centres).

Centroid: by default exact. On the interval between two output centres only those two sets have
membership (1 - u and u, u in [0, 1]), so the aggregate there is ``max(min(s_i, 1 - u), min(s_i+1, u))``
with the set strengths s; it is piecewise linear and its area and first moment have a closed form per
interval (see ``MamdaniEngine._exact_integrals``), so the centroid is the exact Mamdani centroid with no grid,
evaluated on (inputs, intervals) arrays. With a ``resolution`` the aggregate is instead sampled on a grid
of that many points (rounded up to the same count on every interval) and integrated by the trapezoidal
rule, as fuzzy libraries do; it converges to the exact centroid as the resolution grows (error a few
1e-5 of the universe width at 401 points). If no rule fires (possible only with an incomplete table),
the output is the centre of the output universe.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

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
        self._in_centres = np.linspace(-1.0, 1.0, n)
        self._in_half = 2.0 / (n - 1)
        lo, hi = rules.output_range
        centres = np.asarray(rules.output_centres)
        intervals = centres.size - 1
        self._spacing = (hi - lo) / intervals  # d
        self._set_weights = np.r_[1.0, np.full(intervals - 1, 2.0), 1.0]  # halves of each set on the universe
        self._set_moment_weights = self._set_weights * centres
        self._midpoints = centres[:-1] + 0.5 * self._spacing
        # rules (i = zdot set, j = z set, flattened i * n + j) grouped by the output set they conclude,
        # so that the strength of each output set is one max-reduction over its group
        conclusion = np.array([rules.output_labels.index(c) for row in rules.table for c in row])
        order = np.argsort(conclusion, kind="stable")
        self._rule_zdot, self._rule_z = np.divmod(order, n)  # input sets of each rule, in that order
        self._used = np.unique(conclusion)  # output sets that some rule concludes
        self._group_starts = np.searchsorted(conclusion[order], self._used)
        self._n_out = centres.size
        self._centre = 0.5 * (lo + hi)
        self.grid: np.ndarray | None = None  #: output grid of the trapezoidal centroid (None: exact)
        if resolution is not None:
            # the grid puts the same P points on every interval (resolution rounded up to 1 + P * intervals),
            # so the aggregate is a (B, intervals, P) array
            per_interval = -(-(resolution - 1) // intervals)
            self.grid = np.linspace(lo, hi, per_interval * intervals + 1)
            u = np.arange(per_interval) / per_interval
            self._mu_left, self._mu_right = 1.0 - u, u
            # trapezoid weights of the grid, so the integrals are dot products
            w = np.full(self.grid.size, self.grid[1] - self.grid[0])
            w[[0, -1]] *= 0.5
            weights = np.column_stack([w, w * self.grid])  # (G, 2): area and moment
            self._weights, self._weights_last = weights[:-1], weights[-1]

    def strengths(self, z: np.ndarray, zdot: np.ndarray) -> np.ndarray:
        """Strength (B, n_out) of every output set for flat inputs ``z``, ``zdot`` (B,), clipped to [-1, 1]."""
        count = z.size
        both = np.concatenate([zdot, z])
        if not np.isfinite(both).all():
            raise ValueError("fuzzy inputs must be finite (got NaN or inf)")
        mu = triangles(np.minimum(np.maximum(both, -1.0), 1.0), self._in_centres, self._in_half)  # (2B, n)
        # firing strength of every rule, already in the order of its conclusion
        firing = np.minimum(mu[:count, self._rule_zdot], mu[count:, self._rule_z])  # (B, n*n)
        # strength of each output set: max over the rules that conclude it (0 if none does)
        strength = np.maximum.reduceat(firing, self._group_starts, axis=1)
        if strength.shape[1] != self._n_out:
            full = np.zeros((count, self._n_out))
            full[:, self._used] = strength
            strength = full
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
        P = s - 0.5 * s * s
        L = np.minimum(np.minimum(s[:, :-1], s[:, 1:]), 0.5)
        T = L - L * L
        first, last = s[:, 0], s[:, -1]
        ends = (0.5 * first - 0.5 * first**2 + first**3 / 6.0) - (0.5 * last - 0.5 * last**2 + last**3 / 6.0)
        area = (P * self._set_weights).sum(axis=1) - T.sum(axis=1)
        moment = (P * self._set_moment_weights).sum(axis=1) - (T * self._midpoints).sum(axis=1) + self._spacing * ends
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
            aggregate = np.maximum(np.minimum(strength[:, :-1, None], self._mu_left),
                                   np.minimum(strength[:, 1:, None], self._mu_right))  # (B, intervals, P)
            # the last grid point is the centre of the last set: membership = its strength; sums per row
            # (not a BLAS product, whose rounding may depend on the number of rows)
            flat = aggregate.reshape(count, -1)
            area = (flat * self._weights[:, 0]).sum(axis=1) + strength[:, -1] * self._weights_last[0]
            moment = (flat * self._weights[:, 1]).sum(axis=1) + strength[:, -1] * self._weights_last[1]
        out = np.full(count, self._centre)
        np.divide(moment, area, out=out, where=area > 0.0)
        return out.reshape(shape)


def uniform_centres(count: int, low: float, high: float) -> tuple[float, ...]:
    """``count`` uniformly spaced centres from low to high."""
    return tuple(float(c) for c in np.linspace(low, high, count))


def make_rulebase(name: str, input_labels: Sequence[str], output_labels: Sequence[str],
                  output_range: tuple[float, float], table: Sequence[Sequence[str]]) -> RuleBase:
    """A rule base whose output centres are spread uniformly over the output range."""
    return RuleBase(name, tuple(input_labels), tuple(output_labels),
                    uniform_centres(len(output_labels), *output_range), output_range,
                    tuple(tuple(row) for row in table))
