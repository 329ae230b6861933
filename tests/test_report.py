"""shems-rms on crafted logs: the paper's Table 3 layout, run marks and --strict, bad samples and bad
run information (the log examples of issue 11), always a figure over the good samples or a named error."""

import csv
import io
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from shems_analysis.cli import main, table
from shems_analysis.iso2631 import sos, stationary_zi, weighted
from shems_analysis.metrics import rms
from shems_analysis.report import ReportError, evaluate
from shems_controller.laws import make_law
from shems_msgs_py import cdr
from shems_msgs_py.contract import BODY_ACCEL, DAMPING_CMD, MOUNT_STATE, RUN_INFO, STATUS
from shems_msgs_py.log import LogWriter, read_log
from shems_msgs_py.run_info import encode_json
from shems_msgs_py.samples import BodyAccel
from shems_sim.runner import simulate

from .test_cli_fuzz import call


@pytest.fixture(scope="module")
def real(params, tmp_path_factory):
    """A 1 s fuzzy9 run: its log and its content."""
    path = tmp_path_factory.mktemp("report") / "fuzzy9.mcap"
    simulate(params.replace(simulation={"duration": 1.0}), make_law("fuzzy9", 0, 2000), path)
    return path, read_log(path)


def craft(path: Path, content, body=None, t=None, run_info=None, statuses=None, drop=()) -> Path:
    """A log with the real run's samples, optionally replacing the body values, the times, the run
    information (any JSON value) or the statuses, or leaving out the body samples of the indices ``drop``."""
    states, commands = content.samples[MOUNT_STATE], content.samples[DAMPING_CMD]
    samples = content.samples[BODY_ACCEL]
    with LogWriter(path) as w:
        info = content.run_info if run_info is None else run_info
        w.write(RUN_INFO, 0, cdr.encode_string(json.dumps(info)))
        for k, s in enumerate(samples):
            time_s = s.t if t is None else t[k]
            w.write(MOUNT_STATE, s.step * 1000000, states[k].encode())
            if k not in drop:
                w.write(
                    BODY_ACCEL,
                    s.step * 1000000,
                    BodyAccel(s.step, time_s, s.body if body is None else body[k], s.engine).encode(),
                )
            w.write(DAMPING_CMD, s.step * 1000000, commands[k].encode())
        for status in content.statuses if statuses is None else statuses:
            w.write(STATUS, len(samples) * 1000000, encode_json(status))
    return path


def rms_cli(*args) -> subprocess.CompletedProcess:
    """``shems-rms ARGS`` as its ``main`` in this process (no interpreter start per call; the command as a
    process is run by tests/test_iso2631.py's CLI test and the closed-pipe test below): exit status and output."""
    return subprocess.CompletedProcess(args, *call(main, [str(a) for a in args]))


def test_table3_decrease_column_for_the_papers_values():
    """The paper's Table 3 values in: Decrease (%) = (T1 - T2) / T1 x 100; the footnote's paper basis
    (T1 - T2) / T2 x 100 reproduces the paper's printed 8.69, 7.52, 7.54 (to its rounding)."""
    base = {
        "road_class": "C",
        "speed_kmh": 76.6,
        "rpm": 1780.0,
        "duration_s": 10.0,
        "comfort": "",
        "marks": "",
        "log": "x",
    }
    rows = [
        {**base, "law": "fuzzy3", "a_wb": 0.4525, "a_wphi": 0.6816, "a_wtheta": 0.6013, "a_v": 1.0},
        {**base, "law": "fuzzy9", "a_wb": 0.4163, "a_wphi": 0.6339, "a_wtheta": 0.5592, "a_v": 0.9},
        {**base, "law": "passive", "a_wb": 0.5, "a_wphi": 0.7, "a_wtheta": 0.6, "a_v": 1.2},
    ]
    text = table(rows)
    lines = text.splitlines()
    assert lines[2].startswith("SHEMs[11] (Table 1)") and lines[3].startswith("Improved SHEMs (Table 2)")
    decrease = [float(v) for v in lines[4].removeprefix("Decrease (%)").split()]
    assert decrease == [8.0, 7.0, 7.0, 10.0]  # 0.0362/0.4525, 0.0477/0.6816, 0.0421/0.6013, 0.1/1.0
    assert lines[5].startswith("PHEMs (passive)")
    assert [float(v) for v in lines[6].split("(%)")[1].split()][:1] == [9.5]  # (0.5 - 0.4525) / 0.5
    assert [float(v) for v in lines[7].split("(%)")[1].split()][:1] == [16.74]  # (0.5 - 0.4163) / 0.5
    paper = [float(v) for v in re.search(r"this run gives ([-\d., ]+)\.\)", text).group(1).split(", ")]
    np.testing.assert_allclose(paper, [8.69, 7.52, 7.54], atol=0.015)
    # without both fuzzy laws, the generic layout: decrease against the first log
    generic = table(rows[1:]).splitlines()
    assert generic[0].startswith("law") and generic[-2].startswith("(decrease = (first - row) / first")


def test_a_realtime_run_behind_the_wall_clock_is_marked_and_strict_refuses(real, tmp_path):
    path, content = real

    def final(counters: dict) -> dict:
        return {"state": "finished", "step": 1000, "counters": counters, "max_lag_s": 0.35, "lag_tolerance_s": 0.01}

    late = craft(tmp_path / "late.mcap", content, statuses=[final({"steps": 1000, "late_steps": 812})])
    e = evaluate(late)
    assert e.run.state == "finished" and e.label() == "fuzzy9 *"
    assert e.run.marks == ["real time not held: 812 steps more than 10 ms behind the wall clock, worst 350 ms"]
    assert rms_cli(path, late, "--strict").returncode == 2
    held = craft(tmp_path / "held.mcap", content, statuses=[final({"steps": 1000, "late_steps": 0})])
    assert evaluate(held).run.clean
    bad = craft(tmp_path / "bad.mcap", content, statuses=[final({"steps": 1000, "late_steps": 1e308})])
    assert evaluate(bad).run.marks == [
        "status: counters.late_steps = 1e+308 is not a step count (0 .. 1000): whether real time was held is unknown"
    ]


def test_interrupted_and_failsafe_runs_are_marked_and_strict_refuses(real, tmp_path):
    path, content = real
    interrupted = craft(
        tmp_path / "int.mcap",
        content,
        statuses=[
            {"state": "running", "step": 0, "counters": {}},
            {"state": "failed", "step": 1000, "reason": "interrupted", "counters": {"failsafe_steps": 0}},
        ],
    )
    failsafe = craft(
        tmp_path / "fs.mcap",
        content,
        statuses=[
            {"state": "running", "step": 400, "event": "failsafe_start", "counters": {}},
            {"state": "finished", "step": 1000, "counters": {"steps": 1000, "failsafe_steps": 7}},
        ],
    )
    e = evaluate(interrupted)
    assert e.run.state == "interrupted" and "interrupted at step 1000" in e.run.marks[0] and e.label() == "fuzzy9 *"
    f = evaluate(failsafe)
    assert f.run.state == "finished" and f.run.failsafe_steps == 7 and f.run.marks == ["fail-safe damping on 7 steps"]
    assert evaluate(path).run.clean
    proc = rms_cli(path, interrupted, failsafe)
    assert proc.returncode == 0 and "run marked" in proc.stderr
    assert (
        "Improved SHEMs (Table 2) *" in proc.stdout
        and f"* fuzzy9 ({failsafe}): fail-safe damping on 7 steps" in proc.stdout
    )
    records = json.loads(rms_cli(interrupted, "--json").stdout)
    assert records[0]["run_state"] == "interrupted" and records[0]["diagnostics"]["law"] == "fuzzy9"
    row = next(csv.DictReader(io.StringIO(rms_cli(failsafe, "--csv").stdout)))
    assert row["failsafe_steps"] == "7" and "fail-safe" in row["marks"]
    strict = rms_cli(path, failsafe, "--strict")
    assert strict.returncode == 2 and "--strict" in strict.stderr and "Traceback" not in strict.stderr
    assert rms_cli(path, "--strict").returncode == 0
    unfinished = craft(tmp_path / "unf.mcap", content, statuses=[{"state": "running", "step": 0, "counters": {}}])
    assert evaluate(unfinished).run.state == "unfinished"


@pytest.mark.parametrize("period", [0.004, 0.5])
def test_a_run_info_whose_steps_the_final_status_does_not_count_is_marked(real, tmp_path, period):
    """A run_info edited to another control period (found by a probe): 750 or 998 of the 1000 body samples fell
    outside its 250 or 2 steps and were rejected, and the rest were evaluated unmarked, exit 0 with --strict."""
    path, content = real
    info = json.loads(json.dumps(content.run_info))
    info["parameters"]["simulation"]["control_period"] = period
    edited = craft(tmp_path / "edited.mcap", content, run_info=info)
    run = evaluate(edited).run
    assert run.marks == [
        "run_info and the final status disagree: run_info's duration and control period give "
        f"{round(1.0 / period)} steps, the plant's final status counts 1000"
    ]
    assert rms_cli(edited, "--strict").returncode == 2 and evaluate(path).run.clean


def test_steps_the_recorder_lost_are_a_mark_and_strict_refuses(real, tmp_path):
    """Issue 22: a recorder stalled for 6 s (SIGSTOP) lost 1,623 steps and the log carried no mark; now it writes
    a recorder_loss status at close (tests/test_ros_names.py), which marks the run."""
    _, content = real
    loss = {"steps": 1623, "first": 402}
    lossy = craft(
        tmp_path / "loss.mcap",
        content,
        statuses=[
            *content.statuses,
            {"state": "recorder_loss", "run_id": "r", "node": "/shems_recorder", "missing": {BODY_ACCEL: loss}},
        ],
    )
    run = evaluate(lossy).run
    assert run.state == "finished" and run.marks == [
        f"recorder lost samples the plant published: '{BODY_ACCEL}': 1623 steps from step 402"
    ]
    strict = rms_cli(lossy, "--strict")
    assert strict.returncode == 2 and "recorder lost samples" in strict.stderr, strict.stderr


def test_diagnostics_say_commanded_for_realtime_and_failsafe_runs(real, tmp_path):
    """Only a batch/lockstep run without fail-safe steps has its c_semi called applied; a real-time run
    (latest command held) and a run with fail-safe steps get a note in the text, JSON and CSV."""
    path, content = real
    assert evaluate(path).diagnostics.applied and evaluate(path).diagnostics.notes == []
    finished = {
        "state": "finished",
        "step": 1000,
        "counters": {"steps": 1000, "failsafe_steps": 0},
        "command_age_steps": {"0": 250, "1": 750},
    }
    realtime = craft(
        tmp_path / "rt.mcap", content, run_info={**content.run_info, "mode": "realtime"}, statuses=[finished]
    )
    d = evaluate(realtime).diagnostics
    assert not d.applied and "zero-order hold" in d.notes[0] and d.notes[1].endswith("0: 25.0 %, 1: 75.0 %")
    record = json.loads(rms_cli(realtime, "--json").stdout)[0]["diagnostics"]
    assert record["c_semi_applied"] is False and record["notes"] == d.notes
    row = next(csv.DictReader(io.StringIO(rms_cli(realtime, "--csv").stdout)))
    assert row["diag_c_semi_applied"] == "False"
    text = rms_cli(realtime, "--diagnostics").stdout
    assert "commanded (see the notes) c_semi" in text and "note: c_semi is the damping commanded" in text
    failsafe = craft(
        tmp_path / "fs.mcap",
        content,
        statuses=[{**finished, "counters": {"steps": 1000, "failsafe_steps": 7}, "command_age_steps": None}],
    )
    d = evaluate(failsafe).diagnostics
    assert not d.applied and len(d.notes) == 1 and d.notes[0].startswith("7 fail-safe steps")


def test_one_huge_sample_is_rejected_and_the_rest_evaluated(real, tmp_path):
    path, content = real
    body = np.array([s.body for s in content.samples[BODY_ACCEL]])
    body[500, 0] = 1e308
    e = evaluate(craft(tmp_path / "huge.mcap", content, body=body))
    clean = evaluate(path)
    assert np.isfinite(e.metrics["a_wb"].rms) and e.row()["bridged_samples"] == 1
    assert e.metrics["a_wb"].rms == pytest.approx(clean.metrics["a_wb"].rms, rel=2e-3)
    assert any("beyond the physical limit" in w for w in e.warnings)


def test_missing_samples_leave_the_dose_and_the_windows_of_the_gap_free_log(real, tmp_path):
    """Every 10th body sample missing (bridged, 10 %): the figures equal the complete log's. VDV is a dose
    over the whole duration, so summing only the samples left would make it 0.9^(1/4) = 2.6 % low; and
    1 s MTVV windows of the samples left would span 1.1 s."""
    path, content = real
    n = len(content.samples[BODY_ACCEL])
    gappy = evaluate(craft(tmp_path / "gaps.mcap", content, drop=set(range(5, n, 10))))
    clean = evaluate(path)
    assert gappy.row()["bridged_samples"] == n // 10 and gappy.row()["duration_s"] == clean.row()["duration_s"]
    for name in ("a_wb", "a_wphi", "a_wtheta"):
        g, c = gappy.metrics[name], clean.metrics[name]
        assert g.rms == pytest.approx(c.rms, rel=2e-3)
        assert g.vdv == pytest.approx(c.vdv, rel=2e-3), name
        assert g.mtvv == pytest.approx(c.mtvv, rel=2e-3), name
        assert g.vdv_ratio == pytest.approx(c.vdv_ratio, rel=3e-3)
    assert any("figures from the others; the figures are approximate" in w for w in gappy.warnings)


def test_all_samples_at_one_time_stamp_is_a_named_error(real, tmp_path):
    _, content = real
    bad = craft(tmp_path / "same_t.mcap", content, t=np.full(len(content.samples[BODY_ACCEL]), 0.25))
    with pytest.raises(ReportError, match="time does not increase with the step"):
        evaluate(bad)
    proc = rms_cli(bad)
    assert proc.returncode == 2 and "does not increase" in proc.stderr and "Traceback" not in proc.stderr


def test_all_zero_accelerations_give_zero_not_a_crash(real, tmp_path):
    _, content = real
    zero = craft(tmp_path / "zero.mcap", content, body=np.zeros((len(content.samples[BODY_ACCEL]), 3)))
    proc = rms_cli(zero, "--json")
    assert proc.returncode == 0, proc.stderr
    record = json.loads(proc.stdout)[0]
    assert record["a_wb"] == 0.0 and record["a_wb_crest"] is None and record["additional_methods"] is False
    assert "zero throughout" in proc.stderr
    assert "is not the stationary start's" in proc.stderr  # its first sample is not the run_info's start


def _figures_from(series, start: int | None) -> list[float]:
    """a_wb, a_wphi, a_wtheta of a body series weighted from rest (None) or from the stationary state of the
    default run's lines at control step ``start``."""
    from shems_analysis.report import SIGNALS
    from shems_plant.params import from_dict
    from shems_plant.plant import stationary_body

    lines = stationary_body(from_dict(series.info["parameters"]))
    out = []
    for _name, column, weighting, _unit in SIGNALS:
        zi = None
        if start is not None:
            zi = stationary_zi(
                sos(weighting, series.fs), lines[0], 1 / series.fs, *(a[:, column] for a in lines[1:]), start
            )
        out.append(rms(weighted(series.accel[:, column], weighting, series.fs, zi)))
    return out


def test_filters_start_where_the_plant_started_unless_the_log_cannot_say(real, tmp_path):
    """A log of this build starts its filters in the stationary state of the run_info's run (its figures
    differ from those from rest); a log without ``plant_start`` (an older run, from rest) or with a first
    sample that is not the start's (its step 0 lost, under a law that moved the damping) is weighted from rest,
    with a warning saying so."""
    path, content = real
    e = evaluate(path)
    assert not any("from rest" in w for w in e.warnings)
    stationary, rest = _figures_from(e.series, 0), _figures_from(e.series, None)
    assert [e.metrics[name].rms for name in ("a_wb", "a_wphi", "a_wtheta")] == pytest.approx(stationary, rel=1e-12)
    assert all(abs(a / b - 1) > 1e-4 for a, b in zip(stationary, rest))
    older = {k: v for k, v in content.run_info.items() if k != "plant_start"}
    for log, why in (
        (craft(tmp_path / "older.mcap", content, run_info=older), "plant_start None"),
        (craft(tmp_path / "late.mcap", content, drop=range(40)), "body sample of step 40 is not"),
    ):
        e = evaluate(log)
        assert any(why in w and "start from rest" in w for w in e.warnings), e.warnings
        assert [e.metrics[name].rms for name in ("a_wb", "a_wphi", "a_wtheta")] == pytest.approx(
            _figures_from(e.series, None), rel=1e-12
        )


@pytest.mark.parametrize(
    "info,message",
    [
        ([1, 2, 3], "run_info: a JSON list, expected an object"),
        ({"parameters": "x", "law": {"name": "fuzzy9", "settings": []}}, "parameters is a str, expected an object"),
    ],
)
def test_run_info_of_the_wrong_shape_is_named_and_the_log_evaluated(real, tmp_path, info, message):
    path, content = real
    bad = craft(tmp_path / "info.mcap", content, run_info=info)
    proc = rms_cli(bad, "--json")
    assert proc.returncode == 0 and message in proc.stderr and "Traceback" not in proc.stderr
    assert "weighting filters start from rest" in proc.stderr  # no parameters: no stationary start to rebuild
    record = json.loads(proc.stdout)[0]
    series = evaluate(path).series
    assert record["a_wb"] == pytest.approx(rms(weighted(series.accel[:, 0], "Wk", series.fs)), rel=1e-12)


@pytest.mark.parametrize(
    "module, args",
    [
        ("shems_analysis.cli", ["--json"]),
        ("shems_analysis.frf_cli", ["--c-semi", "0,1000", "--points", "50", "--csv", "-"]),
    ],
)
def test_a_closed_pipe_ends_quietly(real, module, args):
    """``| head``: the reader goes away before the output is written (the read end closed at once, so
    every write fails): exit 1 as Python does on EPIPE, nothing on stderr, no traceback."""
    argv = [str(real[0]), *args] if module.endswith(".cli") else args
    proc = subprocess.Popen([sys.executable, "-m", module, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    try:
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 1 and err == b"", err.decode()


def test_options_are_checked(capsys):
    for args in (["--window", "0"], ["--window", "abc"], ["--skip", "-1"], ["--skip", "nan"], ["--plot", ""]):
        with pytest.raises(SystemExit) as exc:
            main(["x.mcap", *args])
        assert exc.value.code == 2 and f"argument {args[0]}: " in capsys.readouterr().err
