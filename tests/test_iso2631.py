"""ISO 2631-1 weightings and metrics against the standard's table and analytic values."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from shems_analysis.iso2631 import WeightingFilter, response, sos, stationary_zi, weighted
from shems_analysis.metrics import comfort_bands, crest_factor, mtvv, rms, running_rms, signal_metrics, vdv
from shems_analysis.report import evaluate

NOMINAL = [0.5, 0.63, 0.8, 1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8, 10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80]
# ISO 2631-1:1997 Table 3, weighting factors x 1000 at the nominal one-third-octave frequencies
TABLE = {
    "Wk": [
        418,
        459,
        477,
        482,
        484,
        494,
        531,
        631,
        804,
        967,
        1039,
        1054,
        1036,
        988,
        902,
        768,
        636,
        513,
        405,
        314,
        246,
        186,
        132,
    ],
    "Wd": [
        853,
        944,
        992,
        1011,
        1008,
        968,
        890,
        776,
        642,
        512,
        409,
        323,
        253,
        202,
        161,
        125,
        100,
        80.0,
        63.2,
        49.4,
        38.8,
        29.5,
        21.1,
    ],
}
WE_POINTS = {1.0: 0.880, 4.0: 0.253}  # the standard's We values quoted in the issue


@pytest.mark.parametrize("name", ["Wk", "Wd"])
def test_analog_response_matches_table_to_last_digit(name):
    table = np.array(TABLE[name]) / 1000.0
    ours = np.abs(response(name, np.array(NOMINAL)))
    last_digit = np.where(table >= 0.1, 1e-3, 1e-4)  # three significant figures
    np.testing.assert_array_less(np.abs(ours - table), 1.01 * last_digit)


def test_we_points():
    for f, value in WE_POINTS.items():
        assert abs(abs(response("We", np.array([f]))[0]) - value) <= 0.5e-3


@pytest.mark.parametrize("name", ["Wk", "We", "Wd"])
def test_time_domain_filter_within_two_percent_at_1khz(name):
    f = np.array(NOMINAL)
    _, h = scipy.signal.sosfreqz(sos(name, 1000.0), worN=f, fs=1000.0)
    np.testing.assert_array_less(np.abs(np.abs(h) / np.abs(response(name, f)) - 1), 0.02)


@pytest.mark.parametrize("f", [1.0, 4.0, 8.0, 31.5])
def test_steady_sine_weighted_rms(f):
    fs, A = 1000.0, 0.7
    t = np.arange(int(40 * fs)) / fs
    y = weighted(A * np.sin(2 * np.pi * f * t), "Wk", fs)
    steady = y[int(20 * fs) :]
    assert rms(steady) == pytest.approx(abs(response("Wk", np.array([f]))[0]) * A / np.sqrt(2), rel=0.01)


def test_parseval_time_filter_equals_weighted_spectrum():
    fs = 1000.0
    rng = np.random.default_rng(5)
    x = rng.normal(size=2**17)
    y = weighted(x, "Wk", fs)[2**14 :]  # after the filter's start-up
    spectrum = np.fft.rfft(x)
    freqs = np.fft.rfftfreq(x.size, 1 / fs)
    weighted_power = np.sum(np.abs(spectrum * np.abs(response("Wk", freqs))) ** 2) * 2 / x.size**2
    assert rms(y) == pytest.approx(np.sqrt(weighted_power), rel=0.01)


def test_chunked_filter_equals_whole_signal():
    x = np.random.default_rng(1).normal(size=3000)
    f = WeightingFilter("We", 1000.0)
    chunked = np.concatenate([f.process(x[:1]), f.process(x[1:1234]), f.process(x[1234:])])
    np.testing.assert_allclose(chunked, weighted(x, "We", 1000.0), atol=1e-12)


def test_vdv_mtvv_crest_analytic():
    fs, A, f, T = 1000.0, 2.0, 5.0, 10.0
    t = np.arange(int(T * fs)) / fs
    sine = A * np.sin(2 * np.pi * f * t)
    assert vdv(sine, fs) == pytest.approx(A * (3 * T / 8) ** 0.25, rel=1e-3)  # mean of sin^4 = 3/8
    burst = np.where((t >= 3) & (t < 5), sine, 0.0)  # 2 s burst: the 1 s window sees a full second of it
    assert mtvv(burst, fs) == pytest.approx(A / np.sqrt(2), rel=2e-3)
    impulse = np.zeros(10000)
    impulse[5000] = 1.0
    assert crest_factor(impulse) == pytest.approx(np.sqrt(10000), rel=1e-12)


def test_gaps_are_unknown_not_zero_vdv_is_a_dose_over_the_whole_time():
    """A 10 s sine with 0.2 s of unknown samples (zero here, as a straight bridge of a 5 Hz sine is close
    to) inside a 1 s burst: r.m.s., VDV and MTVV are those of the gap-free signal. Dropping the gap from
    the sum would give a VDV (0.98)^(1/4) low, and 1 s windows of the remaining samples would span 1.2 s."""
    fs, A, f, T = 1000.0, 2.0, 5.0, 10.0
    t = np.arange(int(T * fs)) / fs
    sine = A * np.sin(2 * np.pi * f * t)
    good = (t < 6.4) | (t >= 6.6)
    gappy = np.where(good, sine, 0.0)
    m = signal_metrics(gappy, fs, good)
    assert m.rms == pytest.approx(A / np.sqrt(2), rel=1e-3) and m.duration == T
    assert m.vdv == pytest.approx(vdv(sine, fs), rel=1e-3) and m.vdv == pytest.approx(A * (3 * T / 8) ** 0.25, rel=1e-3)
    assert vdv(gappy[good], fs) < 0.996 * m.vdv  # the biased value of dropped samples, for contrast
    burst = np.where((t >= 6) & (t < 7), sine, 0.0)
    assert mtvv(np.where(good, burst, 0.0), fs, good=good) == pytest.approx(mtvv(burst, fs), rel=1e-3)
    assert mtvv(burst[good], fs) < 0.95 * mtvv(burst, fs)
    # a window less than half good is not evaluated: 0.7 s unknown leaves the windows ending inside it
    # at 0.3 .. 0.5 s of signal
    long_gap = (t < 5.0) | (t >= 5.7)
    r = running_rms(np.where(long_gap, sine, 0.0), fs, good=long_gap)
    assert np.isnan(r[5650]) and np.isfinite(r[5400]) and np.isfinite(r[4999])
    # the evaluated windows' estimates rest on >= 0.5 s (2.5 periods) of the sine: within 2 % of its r.m.s.
    assert np.nanmax(r) == pytest.approx(A / np.sqrt(2), rel=2e-2)


def test_comfort_bands_overlap():
    assert comfort_bands(0.2) == ["not uncomfortable"]
    assert comfort_bands(0.55) == ["a little uncomfortable", "fairly uncomfortable"]
    assert comfort_bands(3.0) == ["extremely uncomfortable"]


@pytest.fixture(scope="module")
def batch_log(params, tmp_path_factory):
    from shems_controller.laws import make_law
    from shems_sim.runner import simulate

    path = tmp_path_factory.mktemp("rms") / "run.mcap"
    result = simulate(params.replace(simulation={"duration": 3.0}), make_law("fuzzy9", 0, 2000), path)
    return path, result


def test_log_replay_equals_in_process(batch_log, params):
    """The log's figures are the in-process samples' weighted from the stationary start the run_info gives."""
    from shems_plant.plant import stationary_body

    path, result = batch_log
    e = evaluate(path)
    omega, a_re, a_im = stationary_body(params.replace(simulation={"duration": 3.0}))
    for name, column, weighting in (("a_wb", 0, "Wk"), ("a_wphi", 1, "We"), ("a_wtheta", 2, "We")):
        zi = stationary_zi(sos(weighting, 1000.0), omega, 1e-3, a_re[:, column], a_im[:, column])
        assert e.metrics[name].rms == pytest.approx(
            rms(weighted(result.body_accel[:, column], weighting, 1000.0, zi)), rel=1e-12
        )
    assert not any("start from rest" in w for w in e.warnings)
    assert e.row()["law"] == "fuzzy9" and e.row()["road_class"] == "C"


def test_shems_rms_cli_table_json_and_corrupt_file(batch_log, tmp_path):
    path, _ = batch_log
    run = lambda *a: subprocess.run(
        [sys.executable, "-m", "shems_analysis.cli", *map(str, a)], capture_output=True, text=True
    )
    proc = run(path, path)
    assert proc.returncode == 0 and "a_wb" in proc.stdout and "decrease (%)" in proc.stdout
    cut = tmp_path / "cut.mcap"
    data = Path(path).read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    proc = run(cut, "--json")
    assert proc.returncode == 0 and "truncated" in proc.stderr and "Traceback" not in proc.stderr
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"nope")
    proc = run(junk)
    assert proc.returncode == 2 and "not an MCAP file" in proc.stderr and "Traceback" not in proc.stderr
    proc = run(path, "--plot", junk / "plots")  # a file where the directory should be
    assert (
        proc.returncode == 2
        and "--plot: cannot create the directory" in proc.stderr
        and not proc.stdout
        and "Traceback" not in proc.stderr
    )
