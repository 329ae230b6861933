"""The bad-input examples of issue 11 found in its second audit, each as a regression test: logs whose
messages or run information hold numbers that must not size an allocation or reach an arithmetic
unchecked, files that are not logs, damaged summaries, remapped topics, and the command-line limits of
shems-rms, shems-frf, shems-study and shems-report (exit 2 naming the option, never a traceback)."""

from __future__ import annotations

import copy
import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from shems_analysis.cli import main as rms_main
from shems_analysis.frf_cli import FRF_BAND
from shems_analysis.frf_cli import main as frf_main
from shems_analysis.iso2631 import WEIGHTINGS, lowest_sample_rate, sos, weighted
from shems_analysis.metrics import rms as rms_of
from shems_analysis.report import ReportError, evaluate
from shems_controller.laws import make_law
from shems_msgs_py import cdr
from shems_msgs_py.contract import BODY_ACCEL, RUN_INFO, STATUS, TOPICS
from shems_msgs_py.log import LogError, LogWriter, iter_raw, read_log
from shems_msgs_py.run_info import encode_json
from shems_msgs_py.samples import BodyAccel
from shems_plant.params import ParameterError, load
from shems_plant.plausibility import WEIGHTING_BAND_LIMIT
from shems_sim.cli import main as sim_main
from shems_sim.runner import simulate
from shems_study.cli import main as study_main
from shems_study.findings import main as report_main

from .test_cli_fuzz import call


@pytest.fixture(scope="module")
def real(params, tmp_path_factory):
    """A 0.5 s fuzzy9 run: its log, bytes and content."""
    path = tmp_path_factory.mktemp("bad") / "fuzzy9.mcap"
    simulate(params.replace(simulation={"duration": 0.5}), make_law("fuzzy9", 0, 2000), path)
    return path, path.read_bytes(), read_log(path)


def rewrite(source: Path, target: Path, run_info=None, status=None, extra_body=(), topics=None) -> Path:
    """``source``'s messages into ``target``, with another run information (any JSON value), the statuses
    replaced by ``status``, ``extra_body`` (step, t) samples added, or every channel renamed by ``topics``."""
    names = topics or {t: t for t in TOPICS}
    with LogWriter(target, topics={names[t]: TOPICS[t] for t in TOPICS}) as w:
        for topic, time_ns, data in iter_raw(source):
            if topic == RUN_INFO and run_info is not None:
                data = cdr.encode_string(json.dumps(run_info))
            if topic == STATUS and status is not None:
                continue
            w.write(names[topic], time_ns, data)
        for step, t in extra_body:
            w.write(names[BODY_ACCEL], 10**9, BodyAccel(step, t, (0.1, 0.1, 0.1), (0.0, 0.0, 0.0)).encode())
        for s in status or ():
            w.write(names[STATUS], 10**9, encode_json(s))
    return target


def rms(*args: object) -> tuple[int, str, str]:
    """``shems-rms ARGS`` in this process (an exception other than argparse's exit fails the test)."""
    return call(rms_main, [str(a) for a in args])


@pytest.mark.parametrize("step", [3 * 10**8, 10**11, 10**15])
@pytest.mark.parametrize("with_info", [True, False])
def test_one_body_sample_with_a_huge_step_is_rejected_not_allocated(real, tmp_path, step, with_info):
    """Was: the time base np.arange(0, step) (745 GiB for 1e11, the OOM killer for 3e8). The sample is
    outside the run's 500 steps (run_info) or, without run_info, far from the other samples: rejected and
    named, the figures those of the log without it."""
    path, _, content = real
    info = content.run_info if with_info else {"note": "no parameters"}
    bad = rewrite(path, tmp_path / "jump.mcap", run_info=info, extra_body=[(step, step * 1e-3)])
    clean = rewrite(path, tmp_path / "clean.mcap", run_info=info)
    e = evaluate(bad)
    assert e.metrics["a_wb"].rms == evaluate(clean).metrics["a_wb"].rms
    assert e.series.t.size == 500
    assert any("1 body samples with a step" in w and f"(first: step {step})" in w for w in e.warnings), e.warnings


def test_samples_after_a_long_gap_are_kept(real, tmp_path):
    """Review: with a step count from run_info, the samples after a gap longer than what is left of the log
    were rejected as far from the median (steps 450-499 after 100-449 lost). The log holds more than a
    quarter of its 500 steps, so all its samples are the run's: 150 good, the gap bridged."""
    path = real[0]
    gap = tmp_path / "gap.mcap"
    with LogWriter(gap) as w:
        for topic, time_ns, data in iter_raw(path):
            if topic != BODY_ACCEL or not 100 <= BodyAccel.decode(data).step < 450:
                w.write(topic, time_ns, data)
    e = evaluate(gap)
    assert e.series.t.size == 500 and int(e.series.good.sum()) == 150
    assert not any("median" in w for w in e.warnings), e.warnings


def test_a_stray_run_info_before_the_plants_does_not_replace_it(real, tmp_path):
    """Review: a run_info '{}' that someone published before the plant's became the log's run information
    (law unknown, no duration): the first run_info with parameters and a law is the run's."""
    path, _, content = real
    stray = tmp_path / "stray.mcap"
    with LogWriter(stray) as w:
        w.write(RUN_INFO, 0, cdr.encode_string("{}"))
        for topic, time_ns, data in iter_raw(path):
            w.write(topic, time_ns, data)
    assert read_log(stray).run_info == content.run_info and content.run_info["law"]["name"] == "fuzzy9"


def _info(real, edit):
    info = copy.deepcopy(real[2].run_info)
    edit(info)
    return info


@pytest.mark.parametrize(
    "edit,field,row_key",
    [
        (lambda i: i["law"].update(name=[1]), "law.name is a list", "law"),
        (lambda i: i["law"].update(name=5), "law.name is a int", "law"),
        (lambda i: i.update(mode={"a": 1}), "mode is a dict", "mode"),
        (lambda i: i["parameters"]["road"].update(speed_kmh="abc"), "parameters.road.speed_kmh = 'abc'", "speed_kmh"),
        (lambda i: i["parameters"]["excitation"].update(rpm=1e308), "parameters.excitation.rpm = 1e+308", "rpm"),
        (lambda i: i["parameters"]["road"].update(road_class=["C"]), "parameters.road.road_class is a list", None),
        (
            lambda i: i["parameters"]["simulation"].update(duration=1e308, control_period=1e-308),
            "parameters.simulation.control_period = 1e-308",
            None,
        ),
        (
            lambda i: i["parameters"]["simulation"].update(duration=1e300),
            "parameters.simulation.duration / control_period",
            None,
        ),
        # (review: lists passed as the mount positions' are, then divided: TypeError)
        (lambda i: i["parameters"]["simulation"].update(duration=[1, 2]), "parameters.simulation.duration", None),
        (lambda i: i["parameters"]["mounts"].update(x=[0.3, "a", 0.3, 0.3]), "parameters.mounts.x", None),
    ],
)
def test_run_info_fields_are_checked_by_type_and_range(real, tmp_path, edit, field, row_key):
    """Was: law.name a list -> TypeError (unhashable), duration 1e308 / control_period 1e-308 ->
    OverflowError, speed_kmh 'abc' printed as is. Now each is named and read as unknown; the figures are
    the clean log's, or, when a parameter was dropped (the run's stationary start cannot be rebuilt without
    it), the clean log's samples weighted from rest, said so."""
    path = real[0]
    bad = rewrite(path, tmp_path / "info.mcap", run_info=_info(real, edit))
    e = evaluate(bad)
    assert any(f"run_info: {field}" in w and w.endswith("ignored") for w in e.warnings), e.warnings
    clean = evaluate(path)
    from_rest = any("weighting filters start from rest" in w for w in e.warnings)
    assert from_rest == field.startswith("parameters."), e.warnings
    expected = (
        rms_of(weighted(clean.series.accel[:, 0], "Wk", clean.series.fs)) if from_rest else clean.metrics["a_wb"].rms
    )
    assert e.metrics["a_wb"].rms == expected
    if row_key:
        assert e.row()[row_key] in (None, "unknown")
    code, _out, err = rms(bad, "--csv")
    assert code == 0 and field in err


def test_a_failsafe_count_that_is_no_step_count_marks_the_run(real, tmp_path):
    """Was: failsafe_steps 1e308 printed as a 309-digit integer. A count above the run's 500 steps is no
    count: the run is marked (so --strict refuses it) and the count shown as unknown, not as a number."""
    path = real[0]
    for value, expect in ((1e308, "1e+308"), (501, "501"), (-1, "-1"), ("abc", "'abc'")):
        status = [{"state": "finished", "step": 500, "counters": {"failsafe_steps": value}}]
        e = evaluate(rewrite(path, tmp_path / "fs.mcap", status=status))
        assert e.run.failsafe_steps == 0 and len(e.run.marks) == 1
        assert e.run.marks[0].startswith(f"status: counters.failsafe_steps = {expect} is not a step count (0 .. 500)")
    status = [{"state": "finished", "step": 500, "counters": {"failsafe_steps": 500}}]
    assert evaluate(rewrite(path, tmp_path / "fs.mcap", status=status)).run.failsafe_steps == 500


def test_a_device_is_refused_before_it_is_read(tmp_path):
    """Was: /dev/zero read whole (MemoryError) before the magic was checked; now a device is no regular file
    (issue 22: refused before it is opened for reading)."""
    with pytest.raises(LogError, match="not a regular file: a character device"):
        read_log("/dev/zero")
    code, _out, err = rms("/dev/zero")
    assert code == 2 and "/dev/zero: cannot open (not a regular file: a character device)" in err


def _metadata_json_offset(data: bytes) -> int:
    """Offset of the run information's JSON in the metadata record (uncompressed, before the first chunk)."""
    return data.index(b'"parameters"')


def test_strict_refuses_a_log_with_damaged_metadata(real, tmp_path, capsys):
    """Was: a flip in the metadata record (only the data-section CRC tells) gave rc 0 under --strict, though
    --help calls a damaged log an error. Without --strict the figures are still given, with a mark."""
    path, data, _ = real
    bad = bytearray(data)
    bad[_metadata_json_offset(data) + 3] ^= 0x20
    broken = tmp_path / "meta.mcap"
    broken.write_bytes(bad)
    e = evaluate(broken)
    assert e.metrics["a_wb"].rms == evaluate(path).metrics["a_wb"].rms
    assert e.run.marks == [
        "damaged log, no message lost: CRC: data section CRC mismatch: damage outside the chunks (e.g. in a "
        "metadata or index record); the chunks' own CRCs passed"
    ]
    assert rms_main([str(broken)]) == 0
    assert rms_main([str(broken), "--strict"]) == 2
    assert "--strict: marked runs are not evaluated" in capsys.readouterr().err


@pytest.mark.parametrize("cut", [1, 8, 20, 200])
def test_a_cut_summary_or_footer_is_named(real, tmp_path, cut):
    """Was: a log cut inside its summary or footer gave no word at all. The messages are all in the data
    section (read in full); the cut is named and marks the run."""
    _path, data, _ = real
    broken = tmp_path / "cut.mcap"
    broken.write_bytes(data[:-cut])
    content = read_log(broken, [BODY_ACCEL])
    assert content.complete and len(content.samples[BODY_ACCEL]) == 500
    assert content.damage and "the summary or footer after byte" in content.damage[0], content.damage
    assert rms_main([str(broken), "--strict"]) == 2


def test_a_damaged_summary_fails_its_crc(real, tmp_path):
    _path, data, _ = real
    bad = bytearray(data)
    bad[-60] ^= 0x01  # in the summary offsets, before the footer (29 bytes) and magic (8)
    broken = tmp_path / "summary.mcap"
    broken.write_bytes(bad)
    assert any("summary CRC mismatch" in d for d in read_log(broken, [BODY_ACCEL]).damage)


def test_a_failed_chunk_does_not_claim_the_chunks_passed(real, tmp_path):
    """Was: after a chunk failed its CRC the data-section note still said "the chunks' own CRCs passed"."""
    _path, data, _ = real
    bad = bytearray(data)
    first_chunk = data.index(b"zstd") - 4 - 28 - 9  # the chunk record's start: head, times/size/crc, string length
    assert data[first_chunk] == 0x06
    bad[first_chunk + 9 + 24] ^= 0x01  # its stored CRC
    broken = tmp_path / "chunk.mcap"
    broken.write_bytes(bad)
    warnings = read_log(broken).warnings
    assert warnings[0].startswith("CRC: chunk at byte")
    section = [w for w in warnings if "data section CRC mismatch" in w]
    assert section == ["CRC: data section CRC mismatch: from the damage noted before (and perhaps more)"]


@pytest.mark.parametrize("run_info_name", ["/shems/run_info", "/elsewhere/info"])
def test_a_log_with_remapped_topics_is_read_by_its_run_info(real, tmp_path, run_info_name):
    """Was: ``no /shems/body_accel messages`` for a log whose topics were remapped. The plant writes the
    names its topics resolved to in run_info's ``topics`` map, and the recorder records under those names:
    the reader maps the channels by it, the run information's own channel included."""
    path, _, content = real
    remap = {t: f"/other/{t.rsplit('/', 1)[1]}_x" for t in TOPICS}
    remap[RUN_INFO] = run_info_name
    info = {**content.run_info, "topics": remap}
    remapped = rewrite(path, tmp_path / "remap.mcap", run_info=info, topics=remap)
    assert {name for name, _t, _d in iter_raw(remapped)} >= {remap[BODY_ACCEL], run_info_name}
    e, reference = evaluate(remapped), evaluate(path)
    assert e.metrics["a_wb"].rms == reference.metrics["a_wb"].rms and e.law == "fuzzy9"
    assert e.run.state == reference.run.state == "finished" and e.run.clean
    assert e.diagnostics is not None and np.array_equal(e.diagnostics.c_semi_mean, reference.diagnostics.c_semi_mean)


# --- control period too long for the ISO 2631-1 weightings (item 4) ---


def test_the_control_period_limit_is_what_the_weighting_filters_need():
    """ISO 2631-1 Annex A: the band limit f2 of Wk and We is 100 Hz; their filters exist only above twice it."""
    assert WEIGHTINGS["Wk"].f2 == WEIGHTINGS["We"].f2 == WEIGHTING_BAND_LIMIT == 100.0
    assert lowest_sample_rate("Wk") == pytest.approx(2 * WEIGHTING_BAND_LIMIT, rel=1e-15)
    assert lowest_sample_rate("We") == pytest.approx(2 * WEIGHTING_BAND_LIMIT, rel=1e-15)
    with pytest.raises(ValueError, match="too low"):
        sos("Wk", 200.0)
    assert np.all(np.isfinite(sos("Wk", 1 / 0.0049)))


@pytest.mark.parametrize("period", [0.005, 0.01, 0.5])
def test_a_control_period_of_5_ms_or_more_is_refused_at_every_entry(params, tmp_path, capsys, period):
    """Was: accepted by shems-sim, shems-study and the plant, and the log then failed in shems-rms with
    ``ValueError: Wk: sample rate 200 Hz too low`` (a traceback)."""
    with pytest.raises(ParameterError, match=r"^simulation.control_period: .* ISO 2631-1"):
        load(overrides={"simulation": {"control_period": period, "step": 0.0005}})
    spec = tmp_path / "p.yaml"
    spec.write_text(f"simulation:\n  control_period: {period}\n  step: 0.0005\n")
    assert sim_main(["--params", str(spec), "--duration", "1", "--quiet"]) == 2
    assert "shems-sim: error: simulation.control_period" in capsys.readouterr().err
    out = tmp_path / "study"
    grid = ["--grid", f"simulation.control_period={period}", "--laws", "passive", "--duration", "1"]
    assert study_main(["run", *grid, "--out", str(out), "--quiet"]) == 2
    assert "shems-study: error: simulation.control_period" in capsys.readouterr().err
    accepted = load(overrides={"simulation": {"control_period": 0.004, "step": 0.0005}})
    assert accepted.simulation.control_period == 0.004


def test_an_old_log_at_200_hz_is_a_named_error(real, tmp_path):
    """A log written before the limit (one body sample per 5 ms): a named error, not the filter's ValueError."""
    _, _, content = real
    info = copy.deepcopy(content.run_info)
    info["parameters"]["simulation"].update(control_period=0.005, duration=1.0)
    old = tmp_path / "old.mcap"
    rng = np.random.default_rng(1)
    with LogWriter(old) as w:
        w.write(RUN_INFO, 0, encode_json(info))
        for k in range(200):
            w.write(BODY_ACCEL, k * 5_000_000, BodyAccel(k, k * 0.005, rng.normal(size=3), (0.0, 0.0, 0.0)).encode())
    with pytest.raises(ReportError, match="come at 200 Hz .* need more than 200 Hz: the log cannot be evaluated"):
        evaluate(old)
    code, _out, err = rms(old)
    assert code == 2 and "shems-rms: error:" in err


# --- shems-frf limits (item 5) and --plot checked before the output (item 10) ---


def frf(*argv: str) -> tuple[int, str, str]:
    code, out, err = call(frf_main, argv)
    assert "Traceback" not in err
    return code, out, err


@pytest.mark.parametrize(
    "argv,option",
    [
        (["--points", "100000000"], "--points, --c-semi"),  # was: MemoryError (149 GiB)
        (["--points", "2000000"], "--points, --c-semi"),  # was: over 60 s
        (["--points", "5000", "--c-semi", "400,800,1200,1600,2000"], "--points, --c-semi"),
        (["--predict", "--points", "100000000"], "--points, --c-semi"),
        (["--f-min", "1e-300", "--f-max", "1e300"], "--f-min"),  # was: exit 0 with NaN in the JSON
        (["--f-max", "1e300"], "--f-max"),
        (["--f-min", "1e-4"], "--f-min"),
        (["--plot", "/proc/x"], "--plot"),  # was: the table printed, then exit 2
    ],
)
def test_frf_options_beyond_their_limits_exit_2_before_any_output(argv, option):
    code, out, err = frf(*argv, "--json")
    assert code == 2 and err.startswith(f"shems-frf: error: {option}") and out == "", err


def test_frf_at_the_band_edges_is_finite():
    code, out, _err = frf("--f-min", str(FRF_BAND[0]), "--f-max", str(FRF_BAND[1]), "--points", "40", "--json")
    record = json.loads(out)  # json.loads takes NaN and Infinity: check the values themselves
    values = [
        v
        for r in record["responses"]
        for q in r.values()
        if isinstance(q, dict)
        for o in q.values()
        for i in o.values()
        for part in i.values()
        for v in part
    ]
    assert code == 0 and len(values) > 1000 and np.all(np.isfinite(values))


def test_rms_checks_the_plot_directory_before_evaluating(real, capsys):
    assert rms_main([str(real[0]), "--plot", "/proc/x"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "shems-rms: error: --plot: cannot create the directory /proc/x" in captured.err


# --- shems-study (item 6) ---


@pytest.mark.parametrize(
    "argv,message",
    [
        (["--seeds", "1-1000000000", "--laws", "passive"], "seeds: more than 100000 seeds"),
        (["--seeds", "0-99999,100000", "--laws", "passive"], "seeds: more than 100000 seeds"),
        (
            ["--seeds", "1-50000", "--laws", "passive,fuzzy9", "--grid", "road.speed_kmh=40,60"],
            "grid: 2 road.speed_kmh x 2 laws x 50000 seeds is 200000 cases, cases: 0, above the limit of 100000",
        ),
        (  # (review: explicit cases, each with its own seed range, were not counted)
            ["spec", "--laws", "passive"],
            "grid: 1 laws x 1 seeds is 1 cases, cases: 120000, above the limit of 100000",
        ),
    ],
)
def test_a_study_beyond_the_case_limit_is_refused_before_its_lists_are_built(tmp_path, capsys, argv, message):
    """Was: ``--seeds 1-1000000000`` built a list of 1e9 seeds (MemoryError or the OOM killer)."""
    spec = tmp_path / "spec.yaml"
    spec.write_text("cases:\n  - {road.speed_kmh: 40, seed: 1-60000}\n  - {road.speed_kmh: 60, seed: 1-60000}\n")
    argv = [str(spec) if a == "spec" else a for a in argv]
    assert study_main(["run", *argv, "--out", str(tmp_path / "s"), "--quiet"]) == 2
    assert capsys.readouterr().err.startswith(f"shems-study: error: {message}")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """A finished two-case study of 0.05 s runs."""
    out = tmp_path_factory.mktemp("study") / "s"
    argv = ["run", "--laws", "passive,fuzzy9", "--seeds", "1", "--duration", "0.05", "--out", str(out), "--quiet"]
    assert study_main([*argv, "--workers", "1"]) == 0
    return out


def test_a_results_file_that_is_not_utf8_is_a_named_error(study, tmp_path, capsys):
    """Was: UnicodeDecodeError in ``summary DIR`` and in ``run --resume``."""
    broken = tmp_path / "s"
    shutil.copytree(study, broken)
    data = (broken / "results.csv").read_bytes()
    (broken / "results.csv").write_bytes(data[:40] + b"\xff\xfe" + data[42:])
    assert study_main(["summary", str(broken)]) == 2
    err = capsys.readouterr().err
    assert err == f"shems-study: error: {broken / 'results.csv'}: not UTF-8 text (at byte 40); a results file is CSV\n"
    assert study_main(["run", "--resume", "--out", str(broken), "--quiet"]) == 2
    assert "not UTF-8 text (at byte 40)" in capsys.readouterr().err


@pytest.mark.parametrize("cell", ["nan", "inf", "-inf"])
def test_a_non_finite_results_cell_names_its_line_and_column(study, tmp_path, capsys, cell):
    """Was: a ``nan`` figure printed as ``nan`` in the summary, exit 0."""
    broken = tmp_path / "s"
    shutil.copytree(study, broken)
    with open(broken / "results.csv", newline="") as f:
        rows = list(csv.reader(f))
    column = rows[0].index("a_wb_m_s2")
    rows[2][column] = cell
    with open(broken / "results.csv", "w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(rows)
    assert study_main(["summary", str(broken)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"shems-study: error: {broken / 'results.csv'}: line 3, column a_wb_m_s2: {cell!r} is not")


# --- shems-report's messages (item 10) ---


@pytest.mark.parametrize(
    "argv,option", [(["--params", "/nonexistent.yaml"], "--params"), (["--out", "/proc/x"], "--out")]
)
def test_shems_report_errors_carry_the_error_prefix(capsys, argv, option):
    assert report_main(argv) == 2
    assert capsys.readouterr().err.startswith(f"shems-report: error: {option}: ")


@pytest.mark.parametrize(
    "data,message",
    [(b"\x89PNG\r\n\x1a\n", "byte 0x89 at offset 0"), (b"a:\n  b: 1\xff\n", "byte 0xff at offset 9")],
)
def test_the_plant_names_the_byte_and_its_offset_of_a_binary_params_file(tmp_path, data, message):
    """Was: ``not UTF-8 text (byte 0)``, an offset that read as a byte value (the check itself, no node)."""
    node = pytest.importorskip("shems_msgs_py.node")
    path = tmp_path / "p.yaml"
    path.write_bytes(data)
    with pytest.raises(
        node.RosArgumentError, match=rf"^--params-file {path}: not UTF-8 text \({message}\); a parameter file is YAML$"
    ):
        node.check_params_file(str(path))
