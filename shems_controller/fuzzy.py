"""A vectorised two-input Mamdani fuzzy inference engine.

AND = min, implication = min, aggregation = max, centroid defuzzification. Input sets are uniform
triangles over [-1, 1]; inputs are clipped to the universe first, so the outermost sets act as
shoulders (an input beyond the universe keeps full membership of the outer set). Output sets are
triangles on the output universe, evaluated on a grid; the centroid integral uses the trapezoidal
rule on that grid (default 401 points, rounded up to the same count on every interval between output
centres). The error, a few 1e-5 of the universe width, is checked against two independent libraries
in the tests. If no rule fires (possible only with an incomplete table), the output is the centre
of the output universe.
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
        resolution: number of points of the output grid (>= 201).
    """

    def __init__(self, rules: RuleBase, resolution: int = 401) -> None:
        if resolution < 201:
            raise ValueError("resolution must be >= 201")
        self.rules = rules
        n = len(rules.input_labels)
        self._in_centres = np.linspace(-1.0, 1.0, n)
        self._in_half = 2.0 / (n - 1)
        lo, hi = rules.output_range
        centres = np.asarray(rules.output_centres)
        intervals = centres.size - 1
        # The output triangles are a uniform partition (half-width = spacing): on the interval between two
        # centres only those two sets have membership, 1 - u and u. The grid puts the same P points on every
        # interval (resolution rounded up to 1 + P * intervals), so the aggregate is a (B, intervals, P) array.
        per_interval = -(-(resolution - 1) // intervals)
        self.grid = np.linspace(lo, hi, per_interval * intervals + 1)
        u = np.arange(per_interval) / per_interval
        self._mu_left, self._mu_right = 1.0 - u, u
        # rules (i = zdot set, j = z set, flattened i * n + j) grouped by the output set they conclude,
        # so that the strength of each output set is one max-reduction over its group
        conclusion = np.array([rules.output_labels.index(c) for row in rules.table for c in row])
        order = np.argsort(conclusion, kind="stable")
        self._rule_zdot, self._rule_z = np.divmod(order, n)  # input sets of each rule, in that order
        self._used = np.unique(conclusion)  # output sets that some rule concludes
        self._group_starts = np.searchsorted(conclusion[order], self._used)
        self._n_out = centres.size
        # trapezoid weights of the grid, so the integrals are dot products
        w = np.full(self.grid.size, self.grid[1] - self.grid[0])
        w[[0, -1]] *= 0.5
        weights = np.column_stack([w, w * self.grid])  # (G, 2): area and moment
        self._weights, self._weights_last = weights[:-1], weights[-1]
        self._centre = 0.5 * (lo + hi)

    def evaluate(self, z: np.ndarray, zdot: np.ndarray) -> np.ndarray:
        """Crisp outputs for normalised inputs ``z`` and ``zdot`` (same shape; clipped to [-1, 1]).

        Raises:
            ValueError: if any input is NaN or infinite.
        """
        z, zdot = np.asarray(z, dtype=float), np.asarray(zdot, dtype=float)
        if z.shape != zdot.shape:
            z, zdot = np.broadcast_arrays(z, zdot)
        shape, count = z.shape, z.size
        both = np.concatenate([zdot.ravel(), z.ravel()])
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
        aggregate = np.maximum(np.minimum(strength[:, :-1, None], self._mu_left),
                               np.minimum(strength[:, 1:, None], self._mu_right))  # (B, intervals, P)
        # the last grid point is the centre of the last set: membership = its strength
        area, moment = (aggregate.reshape(count, -1) @ self._weights + strength[:, -1:] * self._weights_last).T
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
