"""``shems-study calibrate``: bad input, recovery of a known car, and the committed calibration reproduced.

The snapshot test reruns the calibrated car (docs/findings/calibrated_car.yaml) with ``shems-sim`` and
``shems-rms``'s evaluation on seeds the calibration did not use and holds its Table 1 figures against
docs/findings/calibration.json within the seeds' interval.
"""

import json
import os
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import stats

from shems_analysis.report import evaluate
from shems_sim.cli import main as sim_main
from shems_study import calibrate as C
from shems_study.cli import main as study_main
from shems_study.engine import Case, run_cases

from .test_cli_fuzz import call

ROOT = Path(__file__).resolve().parents[1]
SNAPSHOT = ROOT / "docs" / "findings" / "calibration.json"
CAR = ROOT / "docs" / "findings" / "calibrated_car.yaml"


@pytest.mark.parametrize(
    "argv, named",
    [
        (["--vary", "body.m_bb"], "body.m_bb"),
        (["--vary", "body.m_b=2000:3000"], "outside its plausible range"),
        (["--vary", "body.m_b=1000:900"], "LO 1000 must be below HI 900"),
        (["--vary", "tyre.c_t"], "tyre.c_t"),
        (["--targets", "TARGETS", "--vary", "body.m_b"], "unknown law 'fuzzy7'"),
        (["--check-seeds", "1-4"], "at least 8 seeds"),
        (["--rotational-weighting", "Wk"], "invalid choice"),
        (["--track-coherence", "partial"], "invalid choice"),
        (["--starts", "0"], "--starts: need 1 .. 1000"),
        (["--starts", "1000000"], "--starts: need 1 .. 1000"),
        (["--bound-samples", "-1"], "--bound-samples: need 0 .. 25000 points"),
        # 1e11 Sobol points of the 30 declared parameters were 21.8 TiB: refused before any allocation
        (["--bound-samples", "100000000000"], "--bound-samples: need 0 .. 25000 points"),
        (["--workers", "-1"], "expected a positive integer, got '-1'"),
        (["--workers", "0"], "expected a positive integer, got '0'"),
        (["--workers", "100000"], "(4 per core of this machine)"),
    ],
)
def test_bad_input_exits_2_naming_it_and_runs_nothing(tmp_path, capsys, argv, named):
    targets = tmp_path / "t.yaml"
    targets.write_text("fuzzy7: {a_wb: 0.4}\n")
    out = tmp_path / "out"
    argv = [str(targets) if a == "TARGETS" else a for a in argv]
    try:
        code = study_main(["calibrate", "--out", str(out), *argv])
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    assert code == 2
    assert named in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    "text, named",
    [
        ("fuzzy3: {a_wb: .nan}", "finite"),
        ("fuzzy3: {a_wx: 1.0}", "a_wx"),
        ("fuzzy3: {a_wb: 0.4, a_wb: 0.5}", "line 1, column 21: duplicate key 'a_wb'"),
    ],
)
def test_bad_targets_are_named(tmp_path, text, named):
    path = tmp_path / "t.yaml"
    path.write_text(text + "\n")
    with pytest.raises(C.CalibrationError, match=named):
        C.load_targets(str(path))


def test_fit_recovers_a_known_car(params):
    """Targets: the exact expected passive figures (a constant damping, so the spectral expectation is exact) of a
    car with other suspension springs. Fitting only k_sf and k_sr from the nominal car finds that car's springs
    (to 3 %: the regularisation pulls towards the nominal by ~1e-3 in log) and a good fit in the time-domain
    check. Short runs (2 s), so that the test is cheap."""
    from shems_analysis.spectral import predict_ride

    truth = {"suspension.k_sf": 20000.0, "suspension.k_sr": 30000.0}
    s = C.Settings(fit_seeds=(11, 12), check_seeds=tuple(range(21, 29)), duration=2.0, starts=1, rounds=1)
    base = params.replace(simulation={"duration": s.duration})
    car, _ = C.apply(base, truth)
    expected = predict_ride(car, 0.0, spectrum="lines", as_simulated=True).rms
    targets = {"passive": {f: expected[f] for f in C.FIGURES}}
    vary = C.parse_vary(["suspension.k_sf,suspension.k_sr"], C.plausible())
    record = C.calibrate(base, vary, targets, run_cases, s, bound=False)
    assert record["converged"], record["message"]
    fitted = record["best"]["parameters"]
    for key, value in truth.items():
        assert abs(fitted[key]["value"] / value - 1) < 0.03, (key, fitted[key])
    assert record["time_domain"]["passive"]["a_wb"] == pytest.approx(expected["a_wb"], rel=0.1)


@pytest.mark.skipif(not SNAPSHOT.exists(), reason="no calibration snapshot committed")
def test_calibrated_car_reproduces_its_table1_figures_on_new_seeds(tmp_path):
    """docs/findings/calibrated_car.yaml (fuzzy3 and its fitted scales) on 4 seeds neither the fit nor its check
    used, with the snapshot's rotational weighting: the mean of each figure lies within the 99 % interval
    (Bonferroni over the three) of the difference of two seed means around the snapshot's fuzzy3 figures, with
    the seed spread the snapshot's half-widths give. The seeds run in one batch of the study engine; the first
    also as a user runs the file, through shems-sim and shems-rms's evaluation, which must give its figures."""
    from shems_plant.params import from_document
    from shems_sim.cli import _file_law

    record = json.loads(SNAPSHOT.read_text())
    document = yaml.safe_load(CAR.read_text())
    assert document["law"]["name"] == "fuzzy3"
    used = set(record["settings"]["fit_seeds"]) | set(record["time_domain"]["seeds"])
    seeds = [s for s in range(900, 920) if s not in used][:4]
    rotational = record.get("rotational_weighting", "We")
    vehicle, law, settings = _file_law(document, str(CAR))
    car = from_document(vehicle)
    cases = [Case(car.replace(simulation={"seed": seed}), law, settings) for seed in seeds]
    figures = [[row[column] for column in C.FIGURES.values()] for row in run_cases(cases, rotational=rotational)]
    log = tmp_path / "first.mcap"
    assert sim_main(["--params", str(CAR), "--seed", str(seeds[0]), "--out", str(log), "--quiet"]) == 0
    ev = evaluate(log, rotational=rotational)
    assert [ev.metrics[f].rms for f in C.FIGURES] == pytest.approx(figures[0], rel=1e-9)
    mean = np.mean(figures, axis=0)
    td = record["time_domain"]["fuzzy3"]
    n = len(record["time_domain"]["seeds"])
    for i, f in enumerate(C.FIGURES):
        sd = td["half_width"][f] * np.sqrt(n) / stats.t.ppf(0.975, n - 1)  # the seeds' spread of the snapshot
        half = stats.t.ppf(1 - 0.01 / 6, n - 1) * sd * np.sqrt(1 / n + 1 / len(seeds))
        assert abs(mean[i] - td[f]) <= half, (f, mean[i], td[f], half)


def test_fitted_car_file_keeps_the_track_coherence_it_was_fitted_with(tmp_path):
    """A car fitted with isotropic tracks is a ``--params`` file that runs with isotropic tracks (the fitted
    values over the nominal car, the fuzzy3 law with its scales)."""
    from shems_plant.params import defaults, from_document
    from shems_sim.cli import _file_law

    base = defaults().replace(road={"track_coherence": "isotropic"})
    values = {"body.m_b": 1150.0, "law.z_scale": 0.004, "law.v_scale": 0.2}
    path = tmp_path / "car.yaml"
    path.write_text(yaml.safe_dump(C.car_document(base, values)))
    vehicle, law, settings = _file_law(yaml.safe_load(path.read_text()), str(path))
    car = from_document(vehicle)
    assert car.road.track_coherence == "isotropic" and car.body.m_b == 1150.0
    assert (law, settings) == ("fuzzy3", {"z_scale": 0.004, "v_scale": 0.2})


def test_section_names_the_coherence_whose_best_fit_is_closest_to_table1():
    """The section's preference among track coherences follows the best fits' worst residuals against Table 1
    (the committed snapshot as one fit, the same with its residuals scaled as the other)."""
    from shems_study.calibration_report import section

    record = json.loads(SNAPSHOT.read_text())
    record.pop("coherence_comparison", None)
    assert not any("track coherence" in line for line in section(record))
    for scale, preferred in ((0.5, "isotropic"), (2.0, record.get("track_coherence", "independent"))):
        other = json.loads(json.dumps(record)) | {"track_coherence": "isotropic"}
        other["best"]["residuals"] = {
            law: {f: scale * r for f, r in figures.items()} for law, figures in record["best"]["residuals"].items()
        }
        text = "\n".join(section(record | {"coherence_comparison": [other]}))
        assert f"The fit prefers {preferred} tracks" in text


def test_calibrate_script_stops_at_a_refused_fit_and_keeps_the_earlier_section():
    """calibrate.sh with a bad option: the first fit's exit 2 ends the script with 2, before SECTION.md is made
    (it once went on, rebuilt SECTION.md from an earlier run's files and exited 0)."""
    section = ROOT / "runs" / "calibration" / "SECTION.md"
    before = section.stat().st_mtime_ns if section.exists() else None
    proc = subprocess.run(
        ["bash", str(ROOT / "launch_scripts" / "calibrate.sh"), "--starts", "0"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.splitlines()[-2:] == [
        "shems-study: error: --starts: need 1 .. 1000 optimiser starts, got 0",
        "calibrate.sh: error: the fit into runs/calibration/none ended with exit 2; SECTION.md not written",
    ]
    assert (section.stat().st_mtime_ns if section.exists() else None) == before


def test_targets_that_are_a_fifo_are_refused_not_waited_on(tmp_path):
    """--targets is read with the parameter files' checks (it was a plain open: a FIFO hung the command)."""
    fifo = tmp_path / "targets.yaml"
    os.mkfifo(fifo)
    code, _out, err = call(study_main, ["calibrate", "--out", str(tmp_path / "out"), "--targets", str(fifo)])
    assert code == 2 and f"--targets: {fifo}: cannot read parameter file (not a regular file: a FIFO)" in err, err


def test_sobol_points_are_scipys_without_its_power_of_2_warning():
    """--quiet printed scipy's warning for a count that is not a power of 2 (the user's --starts, --bound-samples)."""
    from scipy.stats import qmc

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning fails
        points = C.sobol(5, 7, 18)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = qmc.Sobol(5, scramble=True, seed=18).random(7)
    np.testing.assert_array_equal(points, expected)
