"""Spectral ride prediction against seed-averaged time-domain runs, the paper's excitation and itself;
the ``shems-frf`` command."""

import csv
import dataclasses
import json

import numpy as np
import pytest
from scipy import stats

from shems_analysis.frf_cli import main as frf_main
from shems_analysis.spectral import engine_phasors, predict_ride
from shems_analysis.streaming import BODY_COLUMNS
from shems_study.engine import Case, run_cases

from .test_cli_fuzz import call

#: Seed-averaged runs. The road of eq. (12) is N harmonics at the centres of uniform intervals dn, so the
#: differences of their frequencies are multiples of dn v: over a window of one period of that grid,
#: T_grid = N / ((n_max - n_min) v) (6.67 s by default), the cross terms between different harmonics
#: integrate to zero and a run's mean square varies from seed to seed only by the left/right phase terms
#: of each harmonic. A longer window adds nothing (the road repeats), a shorter one keeps cross terms: per
#: CPU second this window gave 1.6 (a_wb) to 2.2 (a_wtheta) times the information of the 4 s windows of
#: 32 x 5 s runs used before. The runs start in the stationary state of their excitation under the reference
#: damping and the weighting filters in theirs (``shems_plant.plant.stationary_body``,
#: ``shems_analysis.iso2631.stationary_zi``, as ``shems_analysis.report.evaluate`` does), so the whole
#: run is evaluated: what is left of a start transient is the law's mismatch with the reference damping in
#: the mount-damped modes (~0.1 % of a mean square, tests/test_stationary_start.py), well inside the intervals.
SEEDS = 16
DAMPINGS = (0.0, 1000.0, 2000.0)  # N s/m: the passive law and two constants


def grid_period(params) -> float:
    """T_grid = N / ((n_max - n_min) v), s: the period of the road harmonics' frequency grid."""
    r = params.road
    return r.n_harmonics / ((r.n_max - r.n_min) * r.speed)


def seed_mean_squares(params, dampings) -> dict[float, np.ndarray]:
    """Weighted mean squares (seeds, 3) per damping over one T_grid: the rows of the study engine, every seed
    and damping in one batch (its filters start in the plant's stationary state, as those of
    ``shems_analysis.report.evaluate``, which tests/test_study.py holds equal to them)."""
    period = params.simulation.control_period
    duration = round(grid_period(params) / period) * period  # whole control periods
    cases = [
        Case(
            params.replace(simulation={"duration": duration, "seed": seed}),
            *(("passive", {}) if c == params.mounts.c_semi_min else ("constant", {"c_constant": c})),
            {"c": c},
        )
        for c in dampings
        for seed in range(SEEDS)
    ]
    rows = run_cases(cases)
    return {c: np.array([[r[name] ** 2 for name in BODY_COLUMNS[:3]] for r in rows if r["c"] == c]) for c in dampings}


@pytest.fixture(scope="module")
def seed_runs(params):
    return seed_mean_squares(params, DAMPINGS)


def _half_width(samples: np.ndarray, comparisons: int) -> np.ndarray:
    """Half-width of the two-sided Student-t confidence interval of the mean, Bonferroni-corrected so that
    all ``comparisons`` together hold at 95 % (a correct prediction then fails the test with <= 5 %)."""
    q = stats.t.ppf(1 - 0.05 / (2 * comparisons), samples.shape[0] - 1)
    return q * samples.std(axis=0, ddof=1) / np.sqrt(samples.shape[0])


def test_prediction_equals_seed_average_of_time_domain_runs(params, seed_runs):
    """The expected mean square of a run is the line-spectrum sum of the simulated road's harmonics
    (random phases make the cross terms vanish in expectation), through the Newmark integrator's steady
    state and the digital weighting filters: ``predict_ride(spectrum="lines", as_simulated=True)``. It must
    lie inside the 95 % interval of the seed mean, for a_wb, a_wphi and a_wtheta of the three dampings.
    The intervals are narrow enough to catch e.g. a lost factor 2 in the PSD or a missing rear wheel."""
    for c, ms in seed_runs.items():
        predicted = predict_ride(params, c, spectrum="lines", as_simulated=True).mean_square
        half = _half_width(ms, 3 * len(DAMPINGS))
        mean = ms.mean(axis=0)
        assert np.all(np.abs(mean - predicted) <= half), (c, mean, predicted, half)
        assert np.all(half < 0.25 * mean) and half[0] < 0.1 * mean[0], "too few seeds to test anything"


def test_coherent_tracks_prediction_equals_seed_average_of_time_domain_runs(params):
    """The same with the isotropic coherence of the tracks (``road.track_coherence``), which moves the passive
    car's a_wb by +10 %, a_wphi by +25 % and a_wtheta by -46 % against independent tracks (more than the
    intervals: a cross term lost or doubled fails)."""
    coherent = params.replace(road={"track_coherence": "isotropic"})
    ms = seed_mean_squares(coherent, DAMPINGS[:1])[DAMPINGS[0]]
    predicted = predict_ride(coherent, DAMPINGS[0], spectrum="lines", as_simulated=True).mean_square
    independent = predict_ride(params, DAMPINGS[0], spectrum="lines", as_simulated=True).mean_square
    half = _half_width(ms, 3)
    assert np.all(np.abs(ms.mean(axis=0) - predicted) <= half), (ms.mean(axis=0), predicted, half)
    assert np.all(np.abs(independent - predicted) > half), "the coherence is not resolved by the seeds"


def test_identical_tracks_double_bounce_and_pitch_and_feed_no_roll(params):
    """A car symmetric left/right (the defaults') on one profile under both tracks: the road's bounce and
    pitch inputs add in phase, so their mean squares are twice those of independent tracks, and the road
    feeds no roll at all (what remains of a_wtheta is the engine line)."""
    assert params.mounts.y[0] == -params.mounts.y[3] and params.geometry.B_f == params.geometry.B_r
    for c in (0.0, 2000.0):
        independent = predict_ride(params, c)
        identical = predict_ride(params.replace(road={"track_coherence": "identical"}), c)
        np.testing.assert_allclose(identical.road_mean_square[:2], 2 * independent.road_mean_square[:2], rtol=1e-9)
        assert identical.road_mean_square[2] <= 1e-12 * independent.road_mean_square[2]
        np.testing.assert_array_equal(identical.engine_mean_square, independent.engine_mean_square)


def test_predicted_effect_of_damping_equals_paired_seed_average(params, seed_runs):
    """The same seeds under each damping (common random numbers) give the change of the mean square by
    the damping with a much narrower interval than the values themselves: the prediction of that change
    (the quantity the law comparison is about) must lie inside it."""
    base = predict_ride(params, DAMPINGS[0], spectrum="lines", as_simulated=True).mean_square
    for c in DAMPINGS[1:]:
        change = predict_ride(params, c, spectrum="lines", as_simulated=True).mean_square - base
        paired = seed_runs[c] - seed_runs[DAMPINGS[0]]
        half = _half_width(paired, 3 * (len(DAMPINGS) - 1))
        assert np.all(np.abs(paired.mean(axis=0) - change) <= half), (c, paired.mean(axis=0), change, half)
    assert half[0] < 0.5 * abs(change[0]), "the a_wb change is not resolved by the seeds"


@pytest.mark.parametrize("c_semi", [0.0, 2000.0])
def test_frequency_grid_is_converged(params, c_semi):
    """Doubling the grid of the continuous integral changes the prediction by < 0.1 % (issue #10)."""
    coarse = predict_ride(params, c_semi)
    fine = predict_ride(params, c_semi, points=2 * 500)
    np.testing.assert_allclose(coarse.mean_square, fine.mean_square, rtol=1e-3)
    share = [np.array([b.mean_square for b in p.bands()]) / fine.mean_square for p in (coarse, fine)]
    np.testing.assert_allclose(share[0], share[1], atol=1e-3)  # each band's share of the total


def test_line_spectrum_converges_to_the_continuous_integral(params):
    """The N harmonics of eq. (12) carry the exact band power of their intervals, so the line sum is a
    midpoint rule of the continuous integral: its difference from it falls as 1/N^2 (x100 for 10 x N).
    An independent check of the two PSD scalings (band power per line vs Gd(f / v) / v per Hz)."""
    continuous = predict_ride(params, 1000.0).mean_square
    diff = [
        np.abs(
            predict_ride(params.replace(road={"n_harmonics": n}), 1000.0, spectrum="lines").mean_square / continuous - 1
        )
        for n in (400, 4000)
    ]
    assert np.all(diff[0] < 1e-2) and np.all(diff[1] < diff[0] / 30), diff


def test_main_figure_is_close_to_the_simulated_expectation(params):
    """The continuous, analog prediction (the main figure) and the expectation of a simulation (lines,
    Newmark, digital filters) differ by the interval grid and the discretisations only: < 0.5 %."""
    for c in DAMPINGS:
        np.testing.assert_allclose(
            predict_ride(params, c).mean_square,
            predict_ride(params, c, spectrum="lines", as_simulated=True).mean_square,
            rtol=5e-3,
        )


def test_engine_line_is_that_of_eqs_13_to_15(params):
    """Phasors at 2 omega0 of F_ez = 4 m_c r lambda omega0^2 cos, M_ex = M_e (1 + 1.3 sin), M_ey = F_ez l."""
    e = params.excitation
    omega0 = 2 * np.pi * e.rpm / 60
    f, u = engine_phasors(params)
    A = 4 * e.m_c * e.r * e.lam * omega0**2
    assert f == pytest.approx(2 * omega0 / (2 * np.pi))
    np.testing.assert_allclose(u, [A, -1.3j * e.M_e, A * e.l], atol=1e-9 * A)


def test_bands_add_up_and_cumulative_is_monotone(params):
    prediction = predict_ride(params, 1000.0)
    bands = prediction.bands()
    np.testing.assert_allclose(np.sum([b.mean_square for b in bands], axis=0), prediction.mean_square, rtol=1e-12)
    assert all(b.lo < b.centre < b.hi for b in bands) and all(
        a.hi == pytest.approx(b.lo) for a, b in zip(bands, bands[1:])
    )
    assert bands[0].lo <= prediction.f[0] and bands[-1].hi > prediction.engine_frequency
    curve = prediction.cumulative(np.geomspace(0.1, 100.0, 300))
    assert np.all(np.diff(curve, axis=0) >= 0) and np.allclose(curve[-1], prediction.mean_square)
    record = prediction.to_dict()
    assert record["a_wb"] == pytest.approx(np.sqrt(prediction.mean_square[0]))
    assert record["bands"][-1]["a_wb_cumulative_rms"] == pytest.approx(record["a_wb"])


def test_bad_arguments_are_refused(params):
    with pytest.raises(ValueError, match="spectrum"):
        predict_ride(params, 0.0, spectrum="psd")
    with pytest.raises(ValueError, match="points"):
        predict_ride(params, 0.0, points=1)
    with pytest.raises(ValueError, match="c_semi"):
        predict_ride(params, float("nan"))


def test_cli_prediction_json_matches_the_api(params, capsys):
    from shems_analysis.frf_cli import main

    assert main(["--predict", "--c-semi", "0,2000", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert [p["c_semi"][0] for p in record["predictions"]] == [0.0, 2000.0]
    assert record["predictions"][1]["a_wb"] == pytest.approx(predict_ride(params, 2000.0).rms["a_wb"], rel=1e-12)
    assert sum(r["change_percent"][1] for r in record["a_wb_bands"]) == pytest.approx(
        100 * (record["predictions"][1]["a_wb"] ** 2 / record["predictions"][0]["a_wb"] ** 2 - 1), rel=1e-9
    )


def test_cli_frf_csv_and_json_agree(tmp_path, capsys):
    from shems_analysis.frf_cli import main

    out = tmp_path / "frf.csv"
    assert main(["--c-semi", "1000", "--points", "5", "--f-min", "1", "--f-max", "20", "--csv", str(out)]) == 0
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 5 * (6 + 4 + 4) * 7
    assert main(["--c-semi", "1000", "--points", "5", "--f-min", "1", "--f-max", "20", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    row = next(
        r
        for r in rows
        if r["quantity"] == "mount_force"
        and r["output"] == "mount_2"
        and r["input"] == "F_ez"
        and float(r["f_hz"]) == pytest.approx(20.0)
    )
    assert float(row["re"]) == pytest.approx(
        record["responses"][0]["mount_force"]["mount_2"]["F_ez"]["re"][-1], rel=1e-8
    )
    units = {(r["quantity"], r["output"], r["input"]): r["unit"] for r in rows}
    assert units[("acceleration", "z_b", "road_fl")] == "(m/s^2)/m"
    assert units[("acceleration", "theta", "M_ex")] == "(rad/s^2)/(N m)"
    assert units[("acceleration", "z_e", "F_ez")] == "(m/s^2)/N"
    assert units[("mount_displacement", "mount_1", "M_ey")] == "m/(N m)"
    assert units[("mount_force", "mount_2", "road_rr")] == "N/m"


def test_cli_refuses_predict_csv_before_predicting(monkeypatch, capsys):
    from shems_analysis import frf_cli

    def no_prediction(*args, **kwargs):
        raise AssertionError("predict_ride called before the usage check")

    monkeypatch.setattr(frf_cli, "predict_ride", no_prediction)
    assert frf_cli.main(["--predict", "--csv", "x.csv"]) == 2
    assert "--csv: the prediction is written as --json or a table" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, option",
    [
        (["--c-semi", "0,abc"], "--c-semi"),
        (["--c-semi", "0,9000"], "--c-semi"),
        (["--c-semi", "nan"], "--c-semi"),
        (["--f-min", "10", "--f-max", "5"], "--f-max"),
        (["--f-min", "-1"], "--f-min"),
        (["--points", "1"], "--points"),
        (["--params", "/nonexistent.yaml"], "/nonexistent.yaml"),
        (["--predict", "--f-min", "1"], "--f-min"),
        (["--predict", "--csv", "x.csv"], "--csv"),
        (["--csv", "/nonexistent/dir/x.csv"], "--csv"),
        (["--plot", ""], "--plot: expected a directory, got an empty path"),
    ],
)
def test_cli_bad_input_exits_2_naming_the_option(argv, option):
    code, _, err = call(frf_main, argv)
    assert code == 2 and option in err, err


@pytest.mark.parametrize("c", [300.0, 1500.0])  # N s/m: damping ratio 0.05 and 0.27
def test_road_integral_equals_the_closed_form_of_a_single_dof(params, c):
    """A mass m on a spring k and damper c driven at its base by an ISO 8608 track with waviness w = 2: the
    profile's velocity is white, one-sided G_v = (2 pi n0)^2 Gd(n0) v per Hz. With the absolute-velocity
    transmissibility T = (k + j c omega) / (k - m omega^2 + j c omega), Newland's integral gives
    int_-inf^inf |T|^2 d omega = pi (A0 B1^2 + A2 B0^2) / (A0 A1 A2) = pi (c / m + k / c), so the mass's
    velocity variance is int_0^inf G_v |T(2 pi f)|^2 df = G_v / (4 pi) pi (c / m + k / c)
    = G_v (c / m + k / c) / 4. road_cumulative integrates the displacement PSD times |j omega T|^2 over
    1e-4..1e4 Hz; the tails left out are < G_v 1e-4 below (|T| ~ 1) and G_v c^2 / (4 pi^2 m^2 1e4) above
    (|T|^2 ~ c^2 / (m omega)^2): < 4e-5 of the total together, so 1e-3 bounds the quadrature error only."""
    from shems_analysis.spectral import road_cumulative

    m, k = 400.0, 2.0e4  # kg, N/m: f_n = 1.13 Hz
    road = dataclasses.replace(params.road, w=2.0)
    g_v = (2 * np.pi * road.n0) ** 2 * road.Gd_n0 * road.speed
    f = np.geomspace(1e-4, 1e4, 4000)
    omega = 2 * np.pi * f
    transmissibility = (k + 1j * c * omega) / (k - m * omega**2 + 1j * c * omega)
    power = np.abs(1j * omega * transmissibility) ** 2  # velocity of the mass per m of profile, (1/s)^2
    variance = road_cumulative(road, f, power)[-1]
    exact = g_v * (c / m + k / c) / 4
    tails = g_v * (f[0] + c**2 / (4 * np.pi**2 * m**2 * f[-1]))
    assert tails < 4e-5 * exact
    assert variance == pytest.approx(exact, rel=1e-3)
    # with a second output column (the same response twice as large) the integral is per column
    both = road_cumulative(road, f, np.column_stack([power, 4 * power]))[-1]
    np.testing.assert_allclose(both, [variance, 4 * variance], rtol=1e-14)
