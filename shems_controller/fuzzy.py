"""A vectorised two-input Mamdani fuzzy inference engine.

AND = min, implication = min, aggregation = max, centroid defuzzification. Input sets are uniform
triangles over [-1, 1]; inputs are clipped to the universe first, so the outermost sets act as
shoulders (an input beyond the universe keeps full membership of the outer set). Output sets are
triangles forming a uniform partition of the output universe (half-width d = spacing of the centres).

Set strengths. The input sets are a uniform partition, so an input between the centres of its sets i and
i + 1 has membership 1 - f in set i and f in set i + 1 and none elsewhere: at most four rules fire, those
of the 2 x 2 cell around the input pair, with strengths min(zdot membership, z membership), and each
output set takes the max over the rules that conclude it (0 if none does). Every rule table is complete,
so some rule fires with strength >= 1/2 and the aggregate has a positive area.

Centroid: by default exact. On the interval k between two output centres c_k and c_k+1 only those two
sets have membership (1 - u and u, u in [0, 1]), so with the set strengths s the aggregate there is
``f = g1 + g2 - min(g1, g2)``, ``g1 = min(s_k, 1 - u)``, ``g2 = min(s_k+1, u)``,
``min(g1, g2) = min(L_k, u, 1 - u)``, ``L_k = min(s_k, s_k+1, 1/2)``: piecewise linear, with area and first
moment in closed form. Per set the clipped triangle has area ``d P(s)`` per half, ``P(s) = s - s^2/2``, and
a full (interior) one has its moment at its centre; an end set's half triangle has the moment
``d (c P(s) +- d M(s))``, ``M(s) = int u min(s, 1 - u) du = s/2 - s^2/2 + s^3/6``; the tent
``min(L, u, 1 - u)`` has area ``T(L) = L - L^2`` and its moment at the interval's midpoint m_k. Hence
``area/d = sum_i w_i P(s_i) - sum_k T(L_k)`` and ``moment/d = sum_i w_i c_i P(s_i) - sum_k m_k T(L_k) +
d (M(s_0) - M(s_last))`` with w = 1 for the two end sets, 2 inside; the centroid is their ratio, the exact
Mamdani centroid with no grid. Within a quarter of a cell (which of each input's two sets is the nearer)
both sums are fixed cubic polynomials of the inputs' smaller memberships and their min;
:func:`_exact_coefficients` tabulates them, so an evaluation is a few element-wise operations
on (terms, pairs) arrays.

With a ``resolution`` the centroid is instead the trapezoidal rule on a grid of that many points (rounded
up to the same count on every interval), as fuzzy libraries compute it, with the grid sums also in closed
form (``MamdaniEngine._grid_integrals``); it converges to the exact centroid as O(step^2) (at 401 points
within 1.6e-4 of the output universe's width for Table 2, 6e-6 for Table 1).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial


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


#: Indices of the five strengths of a quarter cell, u = (s_v, s_z, m, M, 1 - M) (see
#: :func:`_exact_coefficients`), and their ranks: m <= s_v, s_z <= M <= 1/2 <= 1 - M, where s_v and
#: s_z share a rank (either may be the smaller).
_S_V, _S_Z, _MIN, _MAX, _ONE_MINUS_MAX = range(5)
_RANK = (1, 1, 0, 2, 3)
#: Strength of the rules (near, near), (near zdot, far z), (far zdot, near z), (far, far) of a quarter cell.
_RULE_STRENGTHS = (_ONE_MINUS_MAX, _S_Z, _S_V, _MIN)
#: Coefficients by power (0..3) of P(u) = u - u^2/2, M(u) = u/2 - u^2/2 + u^3/6 and T(u) = u - u^2.
_P, _M, _T = (0.0, 1.0, -0.5, 0.0), (0.0, 0.5, -0.5, 1.0 / 6.0), (0.0, 1.0, -1.0, 0.0)


def _max(a: int, b: int) -> int:
    """Index in u of max(u_a, u_b) (the max of s_v and s_z is M)."""
    if a != b and _RANK[a] == _RANK[b]:
        return _MAX
    return a if _RANK[a] > _RANK[b] else b


def _min(a: int, b: int) -> int:
    """Index in u of min(u_a, u_b) (the min of s_v and s_z is m)."""
    if a != b and _RANK[a] == _RANK[b]:
        return _MIN
    return a if _RANK[a] < _RANK[b] else b


@functools.cache
def _on_basis(polynomial: tuple[float, ...], element: int) -> np.ndarray:
    """Coefficients (10,) of ``polynomial(u[element])`` (coefficients by power, no constant term) on the basis
    ``(1, s_v, s_z, m, s_v^2, s_z^2, m^2, s_v^3, s_z^3, m^3)``, using ``M^k = s_v^k + s_z^k - m^k``; read-only
    (cached: the tables of every rule base are sums of these 15)."""
    on_basis = np.zeros(10)
    power = np.array(polynomial)
    if element == _ONE_MINUS_MAX:  # polynomial(1 - M) as a polynomial of M
        composed = Polynomial(power)(Polynomial([1.0, -1.0])).coef
        power = np.zeros(4)
        power[: composed.size] = composed
        on_basis[0], element = power[0], _MAX
    share = np.eye(3)[element] if element < _MAX else np.array([1.0, 1.0, -1.0])  # u^k in s_v^k, s_z^k, m^k
    on_basis[1:] = np.outer(power[1:4], share).ravel()
    on_basis.setflags(write=False)
    return on_basis


def _quarter_rules(rules: RuleBase) -> tuple[np.ndarray, np.ndarray]:
    """Output set and strength (index in u) of the four rules of every quarter cell, (h^2, 4) each.

    An input's half cell ``q = floor(2 position)``, 0 .. ``h - 1`` with ``h = 2 n - 1``, has the near set
    ``(q + 1) // 2`` and the far set below it (q odd) or above it (q even); the last one holds the input
    +1 alone, whose far set is the near one (with no membership). Quarter ``h q_zdot + q_z``. Rules in
    the order of ``_RULE_STRENGTHS``; each takes the strength of the set it concludes (the max over the
    rules that conclude it), so rules concluding the same set agree.
    """
    n = len(rules.input_labels)
    near_far = [((q + 1) // 2, q // 2 if q % 2 else min(q // 2 + 1, n - 1)) for q in range(2 * n - 1)]
    sets, strengths = [], []
    for near_v, far_v in near_far:
        for near_z, far_z in near_far:
            cells = [(near_v, near_z), (near_v, far_z), (far_v, near_z), (far_v, far_z)]
            concluded = [rules.output_labels.index(rules.table[i][j]) for i, j in cells]
            sets.append(concluded)
            strengths.append(
                [functools.reduce(_max, (u for c, u in zip(concluded, _RULE_STRENGTHS) if c == k)) for k in concluded]
            )
    return np.array(sets), np.array(strengths)


def _exact_coefficients(rules: RuleBase, rule_sets: np.ndarray, rule_strengths: np.ndarray) -> np.ndarray:
    """Area and first moment of the aggregate, divided by d, as coefficients (10, 2, h^2) on the basis
    ``(1, s_v, s_z, m, s_v^2, s_z^2, m^2, s_v^3, s_z^3, m^3)`` (x area, moment), for each quarter cell.

    An input's smaller membership ``s = min(f, 1 - f) <= 1/2`` (0 at a set centre, 1/2 midway) belongs
    to its far set and ``1 - s`` to its near set. In a quarter, with s_v and s_z those of zdot and z,
    the four rules fire with (near, near) ``min(1 - s_v, 1 - s_z) = 1 - M``, (near zdot, far z) ``s_z``,
    (far zdot, near z) ``s_v`` and (far, far) ``m``, where ``m = min(s_v, s_z)``, ``M = max(s_v, s_z)``.
    ``u = (s_v, s_z, m, M, 1 - M)`` is closed under min and max (``m <= s_v, s_z <= M <= 1/2 <= 1 - M``),
    so every set strength is an element of u fixed by the quarter, and so is every tent height: as two
    different rules never both fire above 1/2, ``L_k = min(s_k, s_k+1)``. The closed form of the module
    docstring is then a sum of P, d M and T of elements of u, polynomials that the basis spans
    (``M^k = s_v^k + s_z^k - m^k``, since {m, M} = {s_v, s_z}).
    """
    c = np.asarray(rules.output_centres)
    d = (rules.output_range[1] - rules.output_range[0]) / (c.size - 1)
    weights = np.r_[1.0, np.full(c.size - 2, 2.0), 1.0]  # halves of each set on the universe
    ends = np.zeros(c.size)  # the end sets' moment terms: + d M(s_0), - d M(s_last)
    ends[0], ends[-1] = d, -d
    coefficients = np.zeros((10, 2, len(rule_sets)))  # basis, (area, moment), quarter
    for quarter, (sets, strengths) in enumerate(zip(rule_sets.tolist(), rule_strengths.tolist())):
        strength = dict(zip(sets, strengths))
        area, moment = coefficients[:, 0, quarter], coefficients[:, 1, quarter]
        for k, u in strength.items():
            area += weights[k] * _on_basis(_P, u)
            moment += weights[k] * c[k] * _on_basis(_P, u) + ends[k] * _on_basis(_M, u)
            if k + 1 in strength:
                tent = _on_basis(_T, _min(u, strength[k + 1]))
                area -= tent
                moment -= (c[k] + 0.5 * d) * tent
    return coefficients


@functools.cache
def _quarter_tables(rules: RuleBase) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rule sets and strengths (:func:`_quarter_rules`) and exact-centroid coefficients
    (:func:`_exact_coefficients`) of a rule base, computed once per process (a study builds one law per case)."""
    sets, strengths = _quarter_rules(rules)
    tables = (sets, strengths, _exact_coefficients(rules, sets, strengths))
    for table in tables:
        table.setflags(write=False)
    return tables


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
        lo, hi = rules.output_range
        centres = np.asarray(rules.output_centres)
        intervals = centres.size - 1
        self._spacing = (hi - lo) / intervals  # d
        self._centres = centres
        # np.interp maps the input onto [0, n - 1] (set i's centre at i), holding the ends beyond [-1, 1]
        self._universe, self._positions = np.array([-1.0, 1.0]), np.array([0.0, n - 1.0])
        self._quarter_strides = np.array([2 * n - 1, 1])  # quarter = (2 n - 1) zdot half cell + z half cell
        self._rule_sets, self._rule_strengths, self._coefficients = _quarter_tables(rules)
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

    def _quarters_and_powers(self, z: np.ndarray, zdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Quarter cell (B,) and powers (3, 3, B), ``[k - 1] = (s_v, s_z, m)^k``, of inputs of any shape (see
        :func:`_exact_coefficients`).

        Raises:
            ValueError: if any input is NaN or infinite.
        """
        count = z.size
        both = np.concatenate((zdot, z), axis=None)
        if np.count_nonzero(np.isfinite(both)) < 2 * count:  # half the cost of .all() on a few pairs
            raise ValueError("fuzzy inputs must be finite (got NaN or inf)")
        # clipped to [-1, 1] and in input set spacings: set i's centre at i
        position = np.interp(both, self._universe, self._positions).reshape(2, count)
        half_cell = (position + position).astype(np.intp)
        powers = np.empty((3, 3, count))
        u = powers[0]
        np.abs(position - np.rint(position), out=u[:2])  # the distance to the nearest set centre: s_v, s_z
        np.minimum(u[0], u[1], out=u[2])
        np.multiply(u, u, out=powers[1])
        np.multiply(powers[1], u, out=powers[2])
        # an integer dot product: exact, each column alone
        return self._quarter_strides.dot(half_cell), powers

    def strengths(self, z: np.ndarray, zdot: np.ndarray) -> np.ndarray:
        """Strength (B, n_out) of every output set for inputs ``z``, ``zdot`` (B,), clipped to [-1, 1].

        Each output set takes the max over the rules that conclude it (see the module docstring).
        """
        quarter, powers = self._quarters_and_powers(z, zdot)
        M = np.maximum(powers[0, 0], powers[0, 1])
        lattice = np.concatenate((powers[0], [M, 1.0 - M])).T  # (B, 5): s_v, s_z, m, M, 1 - M
        rows = np.arange(z.size)[:, None]
        strength = np.zeros((z.size, self._centres.size))
        strength[rows, self._rule_sets[quarter]] = lattice[rows, self._rule_strengths[quarter]]
        return strength

    def _grid_integrals(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Trapezoidal-rule area and first moment (B,) of the aggregate on the grid, divided by its step.

        The aggregate sampled at the P grid points ``u_p = p / P`` (p < P) of interval k is
        ``g1 + g2 - min(L_k, u, 1 - u)`` (module docstring); each term sampled on a uniform grid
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

        Each output depends on its own input pair only (element-wise arithmetic and per-row sums over a
        row's own terms, no BLAS), so it is bit for bit the same whatever else is in the batch.

        Raises:
            ValueError: if any input is NaN or infinite.
        """
        z, zdot = np.asarray(z, dtype=float), np.asarray(zdot, dtype=float)
        if z.shape != zdot.shape:
            z, zdot = np.broadcast_arrays(z, zdot)
        if self.grid is not None:
            area, moment = self._grid_integrals(self.strengths(z, zdot))
        else:
            quarter, powers = self._quarters_and_powers(z, zdot)
            terms = self._coefficients.take(quarter, axis=2)  # (10, 2, B), a copy
            terms[1:] *= powers.reshape(9, 1, z.size)
            # summed term by term in each element (reduced axis outermost): the same order for any B
            sums = np.add.reduce(terms, axis=0)
            area, moment = sums[0], sums[1]
        return (moment / area).reshape(z.shape)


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
        (float(output_range[0]), float(output_range[1])),  # a tuple: rule bases are hashable (tables cached)
        tuple(tuple(row) for row in table),
    )
