"""The Mamdani engine against two independent libraries, the transcribed tables, limits and errors."""

import numpy as np
import pytest
from scipy.integrate import trapezoid

from shems_controller.fuzzy import MamdaniEngine, make_rulebase, triangles
from shems_controller.laws import make_law
from shems_controller.rulebases import FUZZY3, FUZZY9

from .oracles import pyfuzzylite_engine, skfuzzy_simulation


def _inputs(n=500, seed=7):
    rng = np.random.default_rng(seed)
    pairs = rng.uniform(-1.0, 1.0, size=(n, 2))
    pairs[: n // 5] *= 1.6  # a fifth of them beyond the universe
    pairs[:4] = [[0, 0], [1, 1], [-1, 1], [5, -7]]
    return pairs


@pytest.mark.parametrize("rb", [FUZZY3, FUZZY9], ids=lambda r: r.name)
def test_agrees_with_pyfuzzylite(rb):
    pytest.importorskip("fuzzylite")
    oracle = pyfuzzylite_engine(rb)
    pairs = _inputs()
    ours = MamdaniEngine(rb).evaluate(pairs[:, 0], pairs[:, 1])
    theirs = oracle(pairs[:, 0], pairs[:, 1])
    assert theirs.shape == ours.shape
    width = rb.output_range[1] - rb.output_range[0]
    assert np.max(np.abs(ours - theirs)) <= 2e-3 * width


@pytest.mark.parametrize("rb", [FUZZY3, FUZZY9], ids=lambda r: r.name)
def test_agrees_with_scikit_fuzzy(rb):
    """200 inputs in one array (scikit-fuzzy 0.5 evaluates each element as alone; building its control system of
    81 rules takes seconds, evaluating 0.12 s per input one at a time, 0.01 s in the array)."""
    pytest.importorskip("skfuzzy")
    oracle = skfuzzy_simulation(rb)
    pairs = _inputs(n=200, seed=8)
    ours = MamdaniEngine(rb).evaluate(pairs[:, 0], pairs[:, 1])
    # scikit-fuzzy has no shoulders: it gets the inputs clipped to the universe, as our engine does
    clipped = np.clip(pairs, -1, 1)
    theirs = oracle(clipped[:, 0], clipped[:, 1])
    assert theirs.shape == ours.shape
    width = rb.output_range[1] - rb.output_range[0]
    assert np.max(np.abs(ours - theirs)) <= 2e-3 * width


def test_table2_transcription_cell_by_cell():
    # (zdot, z) -> c as printed in Table 2 of the paper
    for zdot, z, expected in [
        ("NVB", "NVB", "ZE"),
        ("NVB", "NB", "PVB"),
        ("NB", "NM", "PB"),
        ("NM", "NS", "PM"),
        ("NS", "PM", "NB"),
        ("ZE", "PVB", "NVB"),
        ("ZE", "ZE", "ZE"),
        ("PS", "PM", "NVB"),
        ("PM", "PS", "PM"),
        ("PB", "PM", "PB"),
        ("PB", "NS", "NS"),
        ("PVB", "PB", "NVB"),
        ("PVB", "PVB", "ZE"),
        ("NB", "PVB", "NM"),
        ("PVB", "NM", "NS"),
    ]:
        assert FUZZY9.rule(zdot, z) == expected, (zdot, z)
    assert [FUZZY9.rule(a, "ZE") for a in FUZZY9.input_labels] == ["ZE"] * 9  # the ZE column


def test_table1_transcription():
    expected = {
        ("N", "N"): "S",
        ("N", "Z"): "M",
        ("N", "P"): "L",
        ("Z", "N"): "M",
        ("Z", "Z"): "M",
        ("Z", "P"): "M",
        ("P", "N"): "L",
        ("P", "Z"): "M",
        ("P", "P"): "S",
    }
    assert {(a, b): FUZZY3.rule(a, b) for a, b in expected} == expected


def test_single_rule_centroids():
    # at a set centre exactly one rule fires fully: the centroid is that of the concluded triangle
    e3 = MamdaniEngine(FUZZY3)
    assert e3.evaluate(np.array(0.0), np.array(0.0)) == pytest.approx(0.5, abs=1e-9)  # M, symmetric
    assert e3.evaluate(np.array(-1.0), np.array(-1.0)) == pytest.approx(1.0 / 6.0, abs=1e-4)  # S, half triangle
    e9 = MamdaniEngine(FUZZY9)
    assert e9.evaluate(np.array(0.25), np.array(0.5)) == pytest.approx(0.5, abs=1e-9)  # z PS, zdot PM: PM
    assert e9.evaluate(np.array(0.5), np.array(0.25)) == pytest.approx(-1 + 0.25 / 3, abs=1e-4)  # NVB, half


@pytest.mark.parametrize("name", ["fuzzy3", "fuzzy9"])
def test_output_within_range_for_any_finite_input_and_errors_on_nan(name):
    law = make_law(name, 100.0, 1800.0)
    z = np.array([0.0, 1e9, -1e9, 3e-4, -1e-12, 1e-300])
    zd = np.array([1e9, -1e9, 0.0, -2e-2, 5.0, -1e-300])
    c = law.damping_batch(z, zd, zd)
    assert np.all((c >= 100.0) & (c <= 1800.0))
    for bad in (np.nan, np.inf, -np.inf):
        with pytest.raises(ValueError, match="finite"):
            law.damping_batch(np.array([0.0, bad]), np.zeros(2), np.zeros(2))


@pytest.mark.parametrize("resolution", [None, 401], ids=["exact", "grid"])
def test_each_output_is_bit_identical_alone_and_in_any_batch(resolution):
    engine = MamdaniEngine(FUZZY9, resolution)
    pairs = _inputs(400)
    pairs[4:60] = np.round(pairs[4:60] * 8) / 8  # on set centres and cell edges
    batch = engine.evaluate(pairs[:, 0], pairs[:, 1])
    single = np.array([engine.evaluate(np.array([z]), np.array([zd]))[0] for z, zd in pairs])
    np.testing.assert_array_equal(batch, single)
    order = np.random.default_rng(3).permutation(len(pairs))
    np.testing.assert_array_equal(engine.evaluate(pairs[order, 0], pairs[order, 1]), batch[order])
    mounts = engine.evaluate(pairs[:, 0].reshape(100, 4), pairs[:, 1].reshape(100, 4))  # one car per row
    np.testing.assert_array_equal(mounts, batch.reshape(100, 4))
    np.testing.assert_array_equal(
        engine.evaluate(pairs[:3, 0], np.float64(0.3)),
        batch[:0].tolist() or [engine.evaluate(np.array([z]), np.array([0.3]))[0] for z in pairs[:3, 0]],
    )


@pytest.mark.parametrize("name, rb", [("fuzzy3", FUZZY3), ("fuzzy9", FUZZY9)])
@pytest.mark.parametrize("c_min, c_max", [(100.0, 1800.0), (700.0, 700.0)])
def test_law_maps_the_normalised_engine_output_onto_the_damping_range(name, rb, c_min, c_max):
    law = make_law(name, c_min, c_max, z_scale=2e-3, v_scale=0.1)
    pairs = _inputs(200, seed=4).reshape(50, 4, 2)
    z_rel, zdot_rel = 2e-3 * pairs[..., 0], 0.1 * pairs[..., 1]
    u = MamdaniEngine(rb).evaluate(z_rel / 2e-3, zdot_rel / 0.1)
    lo, hi = rb.output_range
    expected = c_min + (c_max - c_min) * (u - lo) / (hi - lo)
    np.testing.assert_allclose(law.damping_batch(z_rel, zdot_rel, zdot_rel), expected, rtol=1e-14, atol=0)


def test_non_finite_inputs_are_refused_by_the_engine():
    engine = MamdaniEngine(FUZZY3)
    for bad in (np.nan, np.inf, -np.inf):
        with pytest.raises(ValueError, match="finite"):
            engine.evaluate(np.zeros(3), np.array([0.0, bad, 0.0]))
        with pytest.raises(ValueError, match="finite"):
            engine.evaluate(np.array([[bad]]), np.zeros((1, 1)))


def _reference_strengths(rb, z, zdot):
    """Set strengths (B, n_out) straight from the memberships (clipped inputs) and the rule table."""
    n = len(rb.input_labels)
    centres, half = np.linspace(-1.0, 1.0, n), 2.0 / (n - 1)
    mu_z = triangles(np.clip(z, -1.0, 1.0), centres, half)
    mu_v = triangles(np.clip(zdot, -1.0, 1.0), centres, half)
    firing = np.minimum(mu_v[:, :, None], mu_z[:, None, :])  # (B, zdot set, z set), AND = min
    conclusion = np.array([[rb.output_labels.index(c) for c in row] for row in rb.table])
    return np.stack([np.where(conclusion == k, firing, 0.0).max(axis=(1, 2)) for k in range(len(rb.output_labels))], 1)


def _reference_centroid(rb, z, zdot):
    """The exact centroid by geometry: on interval k between centres c_k and c_k+1 the aggregate
    ``max(min(s_k, 1 - u), min(s_k+1, u))`` is linear between its kinks (0, 1, 1/2, s_k, 1 - s_k, s_k+1,
    1 - s_k+1 in u), so the trapezoid rule on the kinks gives its area and Simpson's rule (exact for the
    quadratic x f(x)) its first moment, with no closed form of the engine's."""
    s = _reference_strengths(rb, z, zdot)
    c = np.asarray(rb.output_centres)
    a, b = s[:, :-1, None], s[:, 1:, None]
    ends = np.broadcast_to([0.0, 0.5, 1.0], a.shape[:2] + (3,))
    u = np.sort(np.concatenate([ends, a, 1.0 - a, b, 1.0 - b], axis=2), axis=2)
    x = c[:-1, None] + (c[1] - c[0]) * u
    f = np.maximum(np.minimum(a, 1.0 - u), np.minimum(b, u))
    x0, x1, f0, f1 = x[..., :-1], x[..., 1:], f[..., :-1], f[..., 1:]
    area = np.sum((x1 - x0) * (f0 + f1) / 2.0, axis=(1, 2))
    moment = np.sum((x1 - x0) / 6.0 * (x0 * (2.0 * f0 + f1) + x1 * (f0 + 2.0 * f1)), axis=(1, 2))
    return moment / area


def _random_rulebase(seed, n_in, n_out, output_range):
    rng = np.random.default_rng(seed)
    labels = [f"O{k}" for k in range(n_out)]
    table = [[labels[k] for k in rng.integers(0, n_out, n_in)] for _ in range(n_in)]
    return make_rulebase(f"random{seed}", [f"I{i}" for i in range(n_in)], labels, output_range, table)


RULEBASES_UNDER_TEST = [
    FUZZY3,
    FUZZY9,
    _random_rulebase(1, 5, 4, (0.0, 3.0)),
    _random_rulebase(2, 7, 6, (-2.0, 5.0)),  # input sets 1/3 apart: positions not exact binary fractions
    _random_rulebase(3, 4, 2, (10.0, 20.0)),  # two output sets: both are end sets
    _random_rulebase(4, 2, 3, (-1.0, 1.0)),  # one cell
    _random_rulebase(5, 9, 3, (-1.0, 1.0)),  # few output sets: cells whose rules conclude one or two sets
]


def _hard_inputs(rb, seed):
    """Random pairs, a fifth beyond the universe, plus pairs on set centres, cell edges and quarter
    boundaries (either input, both, and s_v = s_z), and the universe's ends and far beyond."""
    rng = np.random.default_rng(seed)
    n = len(rb.input_labels)
    pairs = rng.uniform(-1.0, 1.0, size=(6000, 2))
    pairs[:1200] *= 1.6
    grid = np.linspace(-1.0, 1.0, 4 * (n - 1) + 1)  # centres, midpoints and quarter points
    pairs[1200:2400] = rng.choice(grid, size=(1200, 2))
    pairs[2400:3000, 0] = rng.choice(grid, 600)
    pairs[3000:3600, 1] = rng.choice(grid, 600)
    offset = rng.uniform(-1.0, 1.0, 600) / (n - 1)  # the same distance to a set centre for both inputs
    pairs[3600:4200] = rng.choice(np.linspace(-1.0, 1.0, n), size=(600, 2)) + offset[:, None] * [1.0, -1.0]
    pairs[4200:4220] = [[-1e300, 1e300], [1.0, -1.0], [-1.0, -1.0], [1.0, 1.0], [0.0, 0.0]] * 4
    return pairs


@pytest.mark.parametrize("rb", RULEBASES_UNDER_TEST, ids=lambda r: r.name)
def test_exact_centroid_equals_the_aggregate_integrated_piecewise(rb):
    pairs = _hard_inputs(rb, 21)
    ours = MamdaniEngine(rb).evaluate(pairs[:, 0], pairs[:, 1])
    reference = _reference_centroid(rb, pairs[:, 0], pairs[:, 1])
    # both are exact up to rounding: a few 1e-16 of the output universe (1e-12 leaves room for its width)
    np.testing.assert_allclose(ours, reference, rtol=0, atol=1e-12)
    lo, hi = rb.output_range
    spacing = (hi - lo) / (len(rb.output_labels) - 1)
    # a centroid lies within an end set's half-triangle centroid (d/3) of the ends, so the law needs no clip
    assert np.all((ours >= lo + spacing / 3 - 1e-12) & (ours <= hi - spacing / 3 + 1e-12))


@pytest.mark.parametrize("rb", RULEBASES_UNDER_TEST, ids=lambda r: r.name)
def test_set_strengths_equal_the_rule_table_max_min(rb):
    pairs = _hard_inputs(rb, 22)
    ours = MamdaniEngine(rb, 201).strengths(pairs[:, 0], pairs[:, 1])
    # memberships computed two ways (distance to the nearest centre, 1 - |x - c| / half-width): a few ulp of 1
    np.testing.assert_allclose(ours, _reference_strengths(rb, pairs[:, 0], pairs[:, 1]), rtol=0, atol=1e-14)


def _sampled_grid_centroid(rb, resolution, z, zdot):
    """The trapezoidal centroid on the engine's grid, the aggregate sampled point by point (the reference)."""
    engine = MamdaniEngine(rb, resolution)
    strength = engine.strengths(np.ravel(z), np.ravel(zdot))  # (B, n_out)
    spacing = rb.output_centres[1] - rb.output_centres[0]
    membership = triangles(engine.grid, np.asarray(rb.output_centres), spacing)  # (G, n_out)
    aggregate = np.max(np.minimum(strength[:, None, :], membership[None]), axis=2)  # (B, G)
    return trapezoid(aggregate * engine.grid, engine.grid, axis=1) / trapezoid(aggregate, engine.grid, axis=1)


@pytest.mark.parametrize("rb", [FUZZY3, FUZZY9], ids=lambda r: r.name)
def test_grid_centroid_in_closed_form_equals_the_sampled_grid(rb):
    pairs = _inputs(300, seed=11)
    pairs[4:40] = np.round(pairs[4:40] * 4) / 4  # inputs on set centres and edges: ties of the kinks with grid points
    for resolution in (201, 402, 1001):
        ours = MamdaniEngine(rb, resolution).evaluate(pairs[:, 0], pairs[:, 1])
        np.testing.assert_allclose(
            ours, _sampled_grid_centroid(rb, resolution, pairs[:, 0], pairs[:, 1]), rtol=0, atol=1e-12
        )


@pytest.mark.parametrize("rb", [FUZZY3, FUZZY9], ids=lambda r: r.name)
def test_exact_centroid_is_the_limit_of_the_grid(rb):
    pairs = _inputs(400, seed=12)
    exact = MamdaniEngine(rb).evaluate(pairs[:, 0], pairs[:, 1])
    errors = [
        np.abs(MamdaniEngine(rb, r).evaluate(pairs[:, 0], pairs[:, 1]) - exact).max() for r in (201, 801, 3201, 12801)
    ]
    # the trapezoidal rule on a piecewise-linear aggregate with kinks between grid points: O(step^2)
    assert all(later < earlier / 8 for earlier, later in zip(errors, errors[1:])), errors
    assert errors[-1] < 1e-6 * (rb.output_range[1] - rb.output_range[0])
