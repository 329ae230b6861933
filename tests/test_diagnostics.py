"""Law diagnostics: constant laws, hand-checked rule firing, the engine's own output rebuilt from the firing,
the transmitted force against its closed form for a sinusoid."""

import numpy as np
import pytest
import scipy.integrate

from shems_analysis.diagnostics import HISTOGRAM_BINS, DiagnosticsError, diagnose, pairing_notes, rule_firing
from shems_analysis.report import evaluate
from shems_controller.fuzzy import MamdaniEngine, triangles
from shems_controller.laws import make_law
from shems_controller.rulebases import FUZZY3, FUZZY9
from shems_sim.runner import simulate


@pytest.fixture(scope="module")
def logs(params, tmp_path_factory):
    """0.5 s runs of a constant law (mid-range and at c_max), passive, fuzzy3 and fuzzy9."""
    short = params.replace(simulation={"duration": 0.5})
    out = {}
    for name, law in (
        ("constant", make_law("constant", 0, 2000, c_constant=700.0)),
        ("at_max", make_law("constant", 0, 2000, c_constant=2000.0)),
        ("passive", make_law("passive", 0, 2000)),
        ("fuzzy3", make_law("fuzzy3", 0, 2000)),
        ("fuzzy9", make_law("fuzzy9", 0, 2000)),
    ):
        path = tmp_path_factory.mktemp("diag") / f"{name}.mcap"
        simulate(short, law, path)
        out[name] = evaluate(path).diagnostics
    return out


def test_constant_law_single_bin_and_limit_fractions(logs):
    d = logs["constant"]
    assert d.steps == 500 and d.rules is None
    for m in range(4):
        assert np.count_nonzero(d.histogram[m]) == 1 and d.histogram[m].max() == 1.0
        assert d.bin_edges[np.argmax(d.histogram[m])] <= 700.0 < d.bin_edges[np.argmax(d.histogram[m]) + 1]
    np.testing.assert_array_equal(d.at_min, 0.0)
    np.testing.assert_array_equal(d.at_max, 0.0)
    np.testing.assert_allclose(d.c_semi_mean, 700.0)
    np.testing.assert_array_equal(logs["at_max"].at_max, 1.0)
    np.testing.assert_array_equal(logs["at_max"].histogram[:, -1], 1.0)
    np.testing.assert_array_equal(logs["passive"].at_min, 1.0)
    np.testing.assert_array_equal(logs["passive"].histogram[:, 0], 1.0)


def test_more_damping_less_stroke(logs):
    """Physics: with 2000 N s/m on top of c_en the mounts move less than with 700 or none."""
    assert np.all(logs["at_max"].stroke_rms < logs["constant"].stroke_rms)
    assert np.all(logs["constant"].stroke_rms < logs["passive"].stroke_rms)
    assert np.all(logs["passive"].stroke_peak >= logs["passive"].stroke_rms)


@pytest.mark.parametrize("law, n", [("fuzzy3", 3), ("fuzzy9", 9)])
def test_fuzzy_rule_shares_sum_to_one(logs, law, n):
    r = logs[law].rules
    assert r.total.shape == (n, n) and r.share.shape == (4, n, n)
    assert r.total.sum() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(r.share.sum(axis=(1, 2)), 1.0, atol=1e-12)
    assert sum(share for _name, share in r.acting(0.0)) == pytest.approx(1.0, abs=1e-12)
    assert np.all((r.beyond_any >= 0) & (r.beyond_any <= 1)) and np.all(r.beyond_any >= r.beyond_z)


def test_hand_checked_pair_fires_the_expected_rules():
    # fuzzy3, z_n = 0.5: Z and P at 0.5 each; zdot_n = -0.25: N 0.25, Z 0.75 -> four rules, min of each pair
    f = rule_firing(FUZZY3, np.array(0.5), np.array(-0.25))
    expected = np.zeros((3, 3))
    expected[0, 1], expected[0, 2], expected[1, 1], expected[1, 2] = 0.25, 0.25, 0.5, 0.5
    np.testing.assert_allclose(f, expected)
    d = diagnose(
        "fuzzy3",
        {"c_min": 0.0, "c_max": 2000.0, "z_scale": 2.0, "v_scale": 4.0},
        np.full((1, 4), 1.0),
        np.full((1, 4), -1.0),
        np.full((1, 4), 1000.0),
    )
    np.testing.assert_allclose(d.rules.total, expected / 1.5)  # 1/6, 1/6, 1/3, 1/3
    # fuzzy9: z_n = 0.25 is PS, zdot_n = 0.5 is PM, each with full membership: one rule, 'then PM'
    f9 = rule_firing(FUZZY9, np.array(0.25), np.array(0.5))
    assert np.argwhere(f9 > 0).tolist() == [[6, 5]] and FUZZY9.table[6][5] == "PM"
    # beyond the universe the outer set keeps full membership (the engine clips): z_n = 3 -> PVB
    assert rule_firing(FUZZY9, np.array(3.0), np.array(0.0))[4, 8] == 1.0


@pytest.mark.parametrize("rulebase", [FUZZY3, FUZZY9])
def test_firing_rebuilds_the_engines_output(rulebase):
    """Mamdani min-max with centroid on a fine grid, from our firing strengths, equals the engine."""
    rng = np.random.default_rng(3)
    z, zdot = rng.uniform(-1.4, 1.4, 200), rng.uniform(-1.4, 1.4, 200)
    firing = rule_firing(rulebase, z, zdot).reshape(200, -1)
    conclusion = np.array([rulebase.output_labels.index(c) for row in rulebase.table for c in row])
    strength = np.stack(
        [np.max(np.where(conclusion == o, firing, 0.0), axis=1) for o in range(len(rulebase.output_labels))], 1
    )
    lo, hi = rulebase.output_range
    grid = np.linspace(lo, hi, 4001)
    spacing = (hi - lo) / (len(rulebase.output_labels) - 1)
    mu = triangles(grid, np.array(rulebase.output_centres), spacing)  # (G, n_out)
    aggregate = np.max(np.minimum(strength[:, None, :], mu[None]), axis=2)
    ours = scipy.integrate.trapezoid(aggregate * grid, grid, axis=1) / scipy.integrate.trapezoid(
        aggregate, grid, axis=1
    )
    np.testing.assert_allclose(ours, MamdaniEngine(rulebase).evaluate(z, zdot), atol=2e-4 * (hi - lo))


def test_transmitted_force_against_closed_form():
    """z_rel = A sin(w t): F = k z + c zdot has r.m.s. A sqrt(k^2 + (c w)^2) / sqrt(2)."""
    A, w, k, c_en, c = 1e-3, 2 * np.pi * 12.0, 150000.0, 400.0, 600.0
    t = np.arange(0, 1.0, 1e-4)[:, None] * np.ones(4)
    d = diagnose(
        "constant",
        {"c_min": 0.0, "c_max": 2000.0},
        A * np.sin(w * t),
        A * w * np.cos(w * t),
        np.full(t.shape, c),
        k,
        c_en,
    )
    np.testing.assert_allclose(d.force_rms, A * np.hypot(k, (c_en + c) * w) / np.sqrt(2), rtol=1e-3)
    np.testing.assert_allclose(d.stroke_rms, A / np.sqrt(2), rtol=1e-3)
    assert diagnose("constant", {"c_min": 0.0, "c_max": 2000.0}, t, t, t).force_rms is None


def test_bad_settings_are_named():
    with pytest.raises(DiagnosticsError, match="no valid damping range"):
        diagnose("passive", {"c_min": "abc"}, np.zeros((2, 4)), np.zeros((2, 4)), np.zeros((2, 4)))
    d = diagnose(
        "fuzzy9", {"c_min": 0, "c_max": 2000, "z_scale": -1}, np.zeros((2, 4)), np.zeros((2, 4)), np.zeros((2, 4))
    )
    assert d.rules is None and "rule firing not computed" in d.notes[-1]
    assert d.histogram.shape == (4, HISTOGRAM_BINS)


def test_commanded_damping_is_named_unless_the_run_is_lockstep_without_failsafe():
    """c_semi paired by step is the applied damping only in batch/lockstep runs without fail-safe steps."""
    assert pairing_notes("batch") == [] and pairing_notes("lockstep", 0) == []
    realtime = pairing_notes("realtime", 0, {1: 900, 0: 100})
    assert "commanded" in realtime[0] and "zero-order hold" in realtime[0]
    assert realtime[1].endswith("0: 10.0 %, 1: 90.0 %")
    assert "not known" in pairing_notes("unknown")[0]
    failsafe = pairing_notes("lockstep", 7)
    assert len(failsafe) == 1 and failsafe[0].startswith("7 fail-safe steps")
    zeros = np.zeros((3, 4))
    d = diagnose("passive", {"c_min": 0.0, "c_max": 2000.0}, zeros, zeros, zeros, pairing=realtime)
    assert not d.applied and d.notes[:2] == realtime
    assert d.to_json()["c_semi_applied"] is False and d.summary()["c_semi_applied"] is False
    assert "commanded (see the notes) c_semi" in d.text() and "zero-order hold" in d.text()
    assert diagnose("passive", {"c_min": 0.0, "c_max": 2000.0}, zeros, zeros, zeros).applied
