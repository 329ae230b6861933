"""The Mamdani engine against two independent libraries, the transcribed tables, limits and errors."""

import numpy as np
import pytest
from scipy.integrate import trapezoid

from shems_controller.fuzzy import MamdaniEngine, triangles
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
    theirs = np.array([oracle(z, zd) for z, zd in pairs])
    width = rb.output_range[1] - rb.output_range[0]
    assert np.max(np.abs(ours - theirs)) <= 2e-3 * width


@pytest.mark.parametrize("rb", [FUZZY3, FUZZY9], ids=lambda r: r.name)
def test_agrees_with_scikit_fuzzy(rb):
    pytest.importorskip("skfuzzy")
    oracle = skfuzzy_simulation(rb)
    pairs = _inputs(n=500, seed=8)
    ours = MamdaniEngine(rb).evaluate(pairs[:, 0], pairs[:, 1])
    # scikit-fuzzy has no shoulders: it gets the inputs clipped to the universe, as our engine does
    clipped = np.clip(pairs, -1, 1)
    theirs = np.array([oracle(z, zd) for z, zd in clipped])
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


def test_vectorised_over_many_pairs_equals_one_by_one():
    engine = MamdaniEngine(FUZZY9)
    pairs = _inputs(50)
    batch = engine.evaluate(pairs[:, 0], pairs[:, 1])
    single = [float(engine.evaluate(np.array([z]), np.array([zd]))[0]) for z, zd in pairs]
    np.testing.assert_allclose(batch, single, rtol=0, atol=1e-12)  # BLAS rounding differs with batch size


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
