"""shems-study run: rows against shems-sim + shems-rms, bad specs, chunking/worker independence, Ctrl-C and
--resume, the summary's statistics against scipy, case ids."""

import csv
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import stats

from shems_analysis.report import evaluate
from shems_sim.cli import main as sim_main
from shems_study.cli import main
from shems_study.spec import StudySpec, expand, load_spec
from shems_study.summary import conditions, estimate, paired_decrease

BIN = Path(sys.executable).parent
#: A small study: 2 speeds x 2 laws x 2 seeds, 1 s each (8 cases).
STUDY = ["--grid", "road.speed_kmh=40,100", "--laws", "passive,fuzzy9", "--seeds", "1-2", "--duration", "1", "--quiet"]


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """STUDY run in this process, one case per chunk."""
    out = tmp_path_factory.mktemp("reference")
    assert main(["run", *STUDY, "--out", str(out), "--workers", "1", "--chunk-size", "1"]) == 0
    return out / "results.csv"


def test_rows_equal_shems_sim_and_shems_rms(tmp_path, capsys):
    out = tmp_path / "study"
    assert (
        main(
            [
                "run",
                "--grid",
                "road.speed_kmh=50",
                "--grid",
                "excitation.rpm=2400",
                "--grid",
                "law.z_scale=1.2e-3",
                "--laws",
                "fuzzy3,skyhook",
                "--seeds",
                "3",
                "--duration",
                "1",
                "--quiet",
                "--workers",
                "1",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    rows = {r["law"]: r for r in _rows(out / "results.csv")}
    assert set(rows) == {"fuzzy3", "skyhook"}
    assert rows["skyhook"]["law.z_scale"] == ""  # skyhook has no z_scale: the axis does not apply
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump({"road": {"speed_kmh": 50.0}, "excitation": {"rpm": 2400.0}}))
    for law, extra in (("fuzzy3", ["--set", "z_scale=1.2e-3"]), ("skyhook", [])):
        log = tmp_path / f"{law}.mcap"
        assert (
            sim_main(
                [
                    "--law",
                    law,
                    *extra,
                    "--params",
                    str(params),
                    "--duration",
                    "1",
                    "--seed",
                    "3",
                    "--out",
                    str(log),
                    "--quiet",
                ]
            )
            == 0
        )
        reference = evaluate(log).row()
        for name, column in (
            ("a_wb", "a_wb_m_s2"),
            ("a_wphi", "a_wphi_rad_s2"),
            ("a_wtheta", "a_wtheta_rad_s2"),
            ("a_v", "a_v_m_s2"),
        ):
            assert float(rows[law][column]) == pytest.approx(reference[name], rel=1e-9), (law, name)
    capsys.readouterr()


@pytest.mark.parametrize(
    "argv, key",
    [
        (["--grid", "road.foo=1,2"], "road.foo"),
        (["--grid", "road.speed_kmh=40,fast"], "road.speed_kmh"),
        (["--grid", "road.road_class=A,Z"], "road.road_class"),
        (["--grid", "road.speed_kmh="], "road.speed_kmh"),
        (["--grid", "road.speed_kmh=-40"], "road.speed_kmh"),
        (["--grid", "simulation.seed=1,2"], "simulation.seed"),
        (["--seeds", "5-1"], "seeds"),
        (["--seeds", "1-x"], "seeds"),
        (["--laws", "passive,fuzzy99"], "laws"),
        (["--laws", "passive", "--grid", "law.z_scale=1e-3"], "law.z_scale"),
        (["--laws", "fuzzy9", "--grid", "law.z_scale=-1e-3"], "law.z_scale"),
        (["--laws", "fuzzy9", "--grid", "law.c_max=5000"], "law.c_max"),
        (["--laws", "constant", "--grid", "law.c_constant=2500"], "law.c_constant"),
        (["--duration", "0.0003"], "simulation.duration"),
    ],
)
def test_bad_specs_exit_2_naming_the_key_and_run_nothing(tmp_path, capsys, argv, key):
    out = tmp_path / "out"
    assert main(["run", *argv, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"shems-study: error: {key}"), err
    assert "Traceback" not in err
    assert not (out / "results.csv").exists()


@pytest.mark.parametrize(
    "spec, key",
    [
        ({"grid": {"road.speed_kmh": []}}, "road.speed_kmh"),
        ({"grids": {}}, "grids"),
        ({"cases": [{"road.road_class": "C", "law": "nope"}]}, "cases[0].law"),
        ({"cases": [{"mounts.k_en": "stiff"}]}, "mounts.k_en"),
        ({"seeds": "3-2"}, "seeds"),
    ],
)
def test_bad_study_files_exit_2_naming_the_key(tmp_path, capsys, spec, key):
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(spec))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert capsys.readouterr().err.startswith(f"shems-study: error: {key}")


@pytest.mark.parametrize(
    "content, message",
    [
        (b"seeds: 1\nseeds: 2\n", "line 2, column 1: duplicate key 'seeds' (first at line 1)"),
        (b"\x89PNG\r\n\x1a\n" + bytes(range(256)), "not UTF-8 text (byte 0x89 at offset 0)"),
    ],
)
def test_study_files_are_read_with_the_parameter_files_checks(tmp_path, capsys, content, message):
    path = tmp_path / "study.yaml"
    path.write_bytes(content)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"shems-study: error: study file: {path}") and message in err and "Traceback" not in err


def test_study_file_with_grid_and_explicit_cases(tmp_path, capsys):
    path = tmp_path / "study.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "duration": 1,
                "laws": ["passive", "fuzzy9"],
                "seeds": "1-2",
                "grid": {"road.speed_kmh": [40, 100]},
                "cases": [
                    {"road.speed_kmh": 40.0, "law": "passive", "seed": 1},  # a repeat
                    {"road.road_class": "D", "law": "fuzzy9", "seed": 7},
                ],
            }
        )
    )
    cases = expand(load_spec(path))
    assert len(cases) == 9  # 8 grid cases, the repeat dropped, the class D case added
    assert cases[-1].case.labels == {"road.speed_kmh": 76.6, "road.road_class": "D"}  # default speed in the label
    assert cases[-1].case.params.simulation.seed == 7


def test_case_ids_name_the_content():
    default = expand(StudySpec({}, (), ("fuzzy9",), (1,)))[0]
    spelled = expand(StudySpec({"law.z_scale": ("0.0018",), "road.speed_kmh": ("76.6",)}, (), ("fuzzy9",), (1,)))[0]
    other = expand(StudySpec({"law.z_scale": (1.9e-3,)}, (), ("fuzzy9",), (1,)))[0]
    assert default.case_id == spelled.case_id != other.case_id
    passive = expand(StudySpec({"law.z_scale": (1e-3, 2e-3)}, (), ("passive", "fuzzy9"), (1, 2)))
    assert sum(c.case.law == "passive" for c in passive) == 2  # one passive run per seed serves both z_scale values


def test_rows_identical_whatever_chunking_and_workers(tmp_path, reference):
    out = tmp_path / "pool"
    assert main(["run", *STUDY, "--out", str(out), "--workers", "2", "--chunk-size", "3"]) == 0
    assert (out / "results.csv").read_bytes() == reference.read_bytes()
    rows = _rows(reference)
    assert len(rows) == 8 and len({r["case_id"] for r in rows}) == 8


def test_existing_results_are_not_overwritten(tmp_path, reference, capsys):
    out = tmp_path / "again"
    out.mkdir()
    (out / "results.csv").write_bytes(reference.read_bytes())
    assert main(["run", *STUDY, "--out", str(out), "--workers", "1"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert (out / "results.csv").read_bytes() == reference.read_bytes()


def test_sigint_keeps_the_finished_rows_and_resume_completes(tmp_path, reference):
    out = tmp_path / "interrupted"
    results = out / "results.csv"
    proc = subprocess.Popen(
        [str(BIN / "shems-study"), "run", *STUDY, "--out", str(out), "--workers", "2", "--chunk-size", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # SIGINT as a terminal gives it: a test run started as a background job of a script inherits SIGINT
        # ignored, and Python then leaves it ignored (seen: the study ran to its end, exit 0)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not results.exists() or len(results.read_text().splitlines()) < 3):
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    kept = _rows(results)
    assert 2 <= len(kept) < 8, "interrupted too late to test resume"
    assert "--resume" in err
    done = {r["case_id"] for r in kept}
    assert main(["run", "--resume", "--out", str(out), "--workers", "1"]) == 0  # the study from study.json
    assert results.read_bytes() == reference.read_bytes()
    assert done <= {r["case_id"] for r in _rows(results)}


def test_student_t_interval_and_paired_decrease_against_scipy():
    x = [0.41, 0.45, 0.39, 0.47, 0.43]
    e = estimate(x)
    lo, hi = stats.t.interval(0.95, len(x) - 1, loc=np.mean(x), scale=stats.sem(x))
    assert e.mean == pytest.approx(np.mean(x)) and e.half_width == pytest.approx((hi - lo) / 2)
    assert math.isnan(estimate([0.4]).half_width)
    rows = [{"law": "fuzzy3", "seed": s, "a": a} for s, a in ((1, 0.50), (2, 0.40), (3, 0.60))]
    rows += [{"law": "fuzzy9", "seed": s, "a": a} for s, a in ((1, 0.45), (2, 0.38), (4, 0.10))]  # seed 4 unpaired
    d = paired_decrease(rows, "fuzzy3", "fuzzy9", "a")
    assert d.n == 2 and d.mean == pytest.approx(np.mean([10.0, 5.0]))


def test_a_law_without_the_axis_setting_joins_every_condition():
    rows = [{"law.z_scale": z, "law": "fuzzy9", "seed": 1} for z in (1e-3, 2e-3)]
    rows.append({"law.z_scale": None, "law": "passive", "seed": 1})
    found = conditions(rows, ["law.z_scale"])
    assert [c["law.z_scale"] for c, _ in found] == [1e-3, 2e-3]
    assert all({r["law"] for r in members} == {"fuzzy9", "passive"} for _, members in found)


def test_an_interrupted_study_keeps_each_logged_step_once(tmp_path):
    """An error in the progress callback (Ctrl-C in shems-study) after the first block: each case's log holds
    the steps it was given, each once, in order."""
    from shems_msgs_py.contract import MOUNT_STATE
    from shems_msgs_py.log import read_log
    from shems_plant.params import defaults
    from shems_study.engine import Case, run_cases

    params = defaults().replace(simulation={"duration": 0.6})
    cases = [Case(params.replace(simulation={"seed": s}), "fuzzy9", name=f"s{s}") for s in (1, 2)]

    def interrupt(steps):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_cases(cases, keep_logs=tmp_path, progress=interrupt)
    for case in cases:
        content = read_log(tmp_path / f"{case.name}.mcap")
        steps = [s.step for s in content.samples[MOUNT_STATE]]
        assert content.complete and steps == list(range(len(steps))) and len(steps) >= 256


def test_resume_refuses_a_results_file_beyond_its_limit_and_leaves_it_whole(tmp_path, monkeypatch):
    """A results file larger than the limit is refused before anything is rewritten: the resume's repair of an
    incomplete last line must not cut it at the limit (it did: it read at most the limit and wrote that back)."""
    from shems_study import results
    from shems_study.spec import SpecError

    path = tmp_path / "results.csv"
    data = b"case_id,law,seed\n" + b"a,passive,1\n" * 20 + b"b,passive"  # (an interrupted last line)
    path.write_bytes(data)
    monkeypatch.setattr(results, "MAX_RESULTS_BYTES", 95)  # (the first 96 bytes end inside a line)
    with pytest.raises(SpecError, match="larger than the limit of 95 bytes"):
        results.prepare_resume(path, ["case_id", "law", "seed"])
    assert path.read_bytes() == data
