"""A vectorised two-input Mamdani fuzzy inference engine.

AND = min, implication = min, aggregation = max, centroid defuzzification. Input sets are uniform
triangles over [-1, 1]; inputs are clipped to the universe first, so the outermost sets act as
shoulders (an input beyond the universe keeps full membership of the outer set). Output sets are
triangles on the output universe, evaluated on a grid; the centroid integral uses the trapezoidal
rule on that grid (default 401 points; the error, a few 1e-5 of the universe width, is checked against two independent libraries in the tests). If no rule fires
(possible only with an incomplete table), the output is the centre of the output universe.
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
        self.grid = np.linspace(lo, hi, resolution)
        centres = np.asarray(rules.output_centres)
        out_half = float(centres[1] - centres[0])
        self._out_mu = triangles(self.grid, centres, out_half).T  # (n_out, G)
        # rules (i = zdot set, j = z set, flattened i * n + j) grouped by the output set they conclude,
        # so that the strength of each output set is one max-reduction over its group
        conclusion = np.array([rules.output_labels.index(c) for row in rules.table for c in row])
        self._order = np.argsort(conclusion, kind="stable")
        self._used = np.unique(conclusion)  # output sets that some rule concludes
        self._group_starts = np.searchsorted(conclusion[self._order], self._used)
        self._out_mu = self._out_mu[self._used]
        # trapezoid weights of the grid, so the integrals are dot products
        w = np.full(resolution, self.grid[1] - self.grid[0])
        w[[0, -1]] *= 0.5
        self._weights = w
        self._weighted_grid = w * self.grid
        self._centre = 0.5 * (lo + hi)

    def evaluate(self, z: np.ndarray, zdot: np.ndarray) -> np.ndarray:
        """Crisp outputs for normalised inputs ``z`` and ``zdot`` (same shape; clipped to [-1, 1]).

        Raises:
            ValueError: if any input is NaN or infinite.
        """
        z = np.asarray(z, dtype=float)
        zdot = np.asarray(zdot, dtype=float)
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(zdot))):
            raise ValueError("fuzzy inputs must be finite (got NaN or inf)")
        shape = np.broadcast(z, zdot).shape
        z = np.clip(np.broadcast_to(z, shape).ravel(), -1.0, 1.0)
        zdot = np.clip(np.broadcast_to(zdot, shape).ravel(), -1.0, 1.0)
        mu_z = triangles(z, self._in_centres, self._in_half)  # (B, n)
        mu_zdot = triangles(zdot, self._in_centres, self._in_half)  # (B, n)
        firing = np.minimum(mu_zdot[:, :, None], mu_z[:, None, :]).reshape(z.size, -1)  # (B, n*n)
        # strength of each concluded output set: max over the rules that conclude it
        strength = np.maximum.reduceat(firing[:, self._order], self._group_starts, axis=1)  # (B, n_used)
        aggregate = np.max(np.minimum(strength[:, :, None], self._out_mu[None, :, :]), axis=1)  # (B, G)
        area = aggregate @ self._weights
        moment = aggregate @ self._weighted_grid
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(area > 0.0, moment / np.where(area > 0.0, area, 1.0), self._centre)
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
