"""The second robustness round of the offline tools (issue 22), one test per class of input: output that cannot
be written, inputs that are not regular files, damaged study folders, study files of the wrong structure,
results files (ids that look like numbers, absurd metrics), resource bombs (compressed chunks, tune's sizes),
the cluster, tune's objective, the report's parameter sets, logs of two runs, duplicate keys in parameter
files. Each answer is a result or one named line with its exit status, never a traceback or a hang: every
process and call is bounded in time (``call``'s alarm, ``subprocess`` timeouts, listeners' socket timeouts)."""

from __future__ import annotations

import contextlib
import http.server
import json
import os
import resource
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import lz4.frame
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from shems_analysis.cli import main as rms_main
from shems_analysis.frf_cli import main as frf_main
from shems_analysis.report import ReportError, evaluate
from shems_controller.laws import make_law
from shems_msgs_py import cdr
from shems_msgs_py.contract import RUN_INFO, STATUS, TOPICS
from shems_msgs_py.log import LogWriter, iter_raw, read_log
from shems_msgs_py.mcap_scan import MAGIC, Note, scan
from shems_msgs_py.run_info import encode_json
from shems_plant.params import ParameterError, read_yaml
from shems_sim.cli import main as sim_main
from shems_sim.runner import simulate
from shems_study.cli import main as study_main
from shems_study.engine import METRIC_COLUMNS
from shems_study.execute import ClusterError, connect
from shems_study.findings import main as report_main
from shems_study.findings.config import ReportConfig
from shems_study.findings.runs import check_runs
from shems_study.results import ResultsWriter, columns, read_results
from shems_study.spec import SpecError
from shems_study.tune import parse_objective

from .test_cli_fuzz import FUZZ, call

PYTHON = sys.executable
#: A study of 6 cases of 0.02 s (about 1 s in one process).
STUDY = ["--grid", "road.speed_kmh=40,60,80", "--laws", "passive", "--seeds", "1-2", "--duration", "0.02"]
SCHEMAS = {topic: type_name for topic, (type_name, _qos) in TOPICS.items()}


def run(*argv: str, timeout: float = 120, **kwargs) -> subprocess.CompletedProcess:
    """``python -m MODULE ARGS`` as the user runs it (the module's ``__main__`` is the console command's
    ``guarded`` main), bounded in time; never a traceback."""
    kwargs.setdefault("stdout", subprocess.PIPE)
    proc = subprocess.run([PYTHON, "-m", *argv], stderr=subprocess.PIPE, text=True, timeout=timeout, **kwargs)
    assert "Traceback" not in proc.stderr, proc.stderr
    return proc


@pytest.fixture(scope="module")
def log(params, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("bad2") / "fuzzy9.mcap"
    simulate(params.replace(simulation={"duration": 0.3}), make_law("fuzzy9", 0, 2000), path)
    return path


# --- output that cannot be written ---


@pytest.mark.parametrize(
    "argv",
    [
        ["shems_sim.cli", "--duration", "0.02", "--quiet"],
        ["shems_analysis.frf_cli", "--c-semi", "0,1000", "--points", "50"],
        ["shems_study.cli", "run", *STUDY, "--workers", "1", "--quiet", "--out", "{tmp}/s"],
    ],
    ids=["sim", "frf", "study"],
)
def test_stdout_that_fails(tmp_path, argv):
    """A full device: exit 1 (the system failed), one line naming standard output and the OS error."""
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    with open("/dev/full", "w") as full:
        proc = run(*argv, stdout=full)
    assert proc.returncode == 1 and proc.stderr.strip().endswith("error: standard output: No space left on device")


def test_stdout_that_is_closed_or_goes_away(tmp_path):
    """A closed stdout (``>&-``): refused before anything runs, exit 2. A reader that goes away (``| head``):
    exit 1, quietly (Python's documented convention for EPIPE; shems-rms and shems-frf: test_report.py)."""
    out = tmp_path / "s"
    proc = run("shems_study.cli", "run", *STUDY, "--out", str(out), preexec_fn=lambda: os.close(1))
    assert proc.returncode == 2 and "shems-study: error: standard output is closed (>&-)" in proc.stderr
    assert not out.exists()  # nothing ran
    closed = subprocess.Popen([PYTHON, "-m", "shems_sim.cli", "--duration", "0.02"], stdout=subprocess.PIPE)
    closed.stdout.close()
    assert closed.wait(timeout=120) == 1


def _file_size_limit(limit: int):
    """preexec_fn: files of at most ``limit`` bytes, a write beyond it EFBIG (SIGXFSZ ignored), as a full disk."""

    def apply() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return apply


def test_output_files_a_full_disk_cuts_or_a_folder_refuses(tmp_path):
    """A log cut by a full disk is removed (exit 1, named); a study cut by it keeps its finished rows, is not
    marked complete and completes with --resume; a folder that refuses the file is exit 2, named."""
    log = tmp_path / "run.mcap"
    proc = run("shems_sim.cli", "--duration", "0.5", "--out", str(log), preexec_fn=_file_size_limit(50_000))
    assert proc.returncode == 1 and f"cannot write the log {log}: File too large (the partial log is removed)" in (
        proc.stderr
    )
    assert not log.exists()
    proc = run("shems_sim.cli", "--duration", "0.02", "--out", "/sys/run.mcap")
    assert proc.returncode == 2 and "cannot write the log /sys/run.mcap: Permission denied" in proc.stderr

    out = tmp_path / "study"
    argv = ["shems_study.cli", "run", *STUDY, "--workers", "1", "--chunk-size", "1", "--quiet", "--out", str(out)]
    proc = run(*argv, preexec_fn=_file_size_limit(2500))  # the header (~700 bytes) and two or three rows
    assert proc.returncode == 1 and f"{out / 'results.csv'}: File too large" in proc.stderr
    header, rows = read_results(out / "results.csv")  # a partial last line is not a row
    assert header[0] == "case_id" and 1 <= len(rows) < 6
    assert json.loads((out / "study.json").read_text())["complete"] is False
    assert run(*argv, "--resume").returncode == 0
    assert len(read_results(out / "results.csv")[1]) == 6
    assert json.loads((out / "study.json").read_text())["complete"] is True
    proc = run("shems_study.cli", "run", *STUDY, "--workers", "1", "--quiet", "--out", "/sys/study")
    assert proc.returncode == 2 and "/sys/study" in proc.stderr


# --- inputs that are not regular files ---


@contextlib.contextmanager
def _special(kind: str, folder: Path, name: str) -> Iterator[Path]:
    """A FIFO or a listening Unix socket at ``folder/name``."""
    path = folder / name
    if kind == "fifo":
        os.mkfifo(path)
        yield path
        return
    with socket.socket(socket.AF_UNIX) as server:
        server.bind(str(path))
        server.listen()
        yield path


@pytest.mark.parametrize("kind", ["fifo", "socket"])
def test_a_fifo_or_socket_is_refused_before_it_is_opened(tmp_path, log, kind):
    """Was: a FIFO given as a parameter file, study file or log waited forever for a writer."""
    study = tmp_path / "study"
    study.mkdir()
    with _special(kind, tmp_path, "x.yaml") as special:
        cases = [
            (sim_main, ["--params", str(special)], f"{special}: cannot read parameter file (not a regular file: a"),
            (frf_main, ["--params", str(special)], "not a regular file"),
            (rms_main, [str(log), str(special)], f"{special}: cannot open (not a regular file: a"),
            (study_main, ["run", str(special), "--out", str(tmp_path / "o")], "not a regular file"),
            (report_main, ["--params", str(special), "--out", str(tmp_path / "r")], "not a regular file"),
        ]
        for main, argv, message in cases:
            code, _out, err = call(main, argv)
            assert code == 2 and message in err and "Traceback" not in err, (argv, err)
    with _special(kind, study, "results.csv"):
        code, _out, err = call(study_main, ["summary", str(study)])
        assert code == 2 and "results.csv: cannot read the results (not a regular file: a" in err, err
        code, _out, err = call(study_main, ["run", *STUDY, "--out", str(study), "--quiet"])  # was: a hang
        assert code == 2 and "results.csv: not a regular file but a" in err, err


# --- damaged study folders ---


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished study folder of three 0.02 s cases."""
    out = tmp_path_factory.mktemp("finished") / "s"
    assert call(study_main, ["run", *STUDY[:6], "--seeds", "1", "--duration", "0.02", "--out", str(out)])[0] == 0
    return out


@pytest.mark.parametrize(
    "record, results, message",
    [
        ("{}", None, "not a study record (no spec;"),
        ("[]", None, "not a study record (a JSON list, not an object)"),
        ('{"spec": [1]}', None, "not a study record (its spec is a list;"),
        ("{", None, "cannot read the study record (not JSON"),
        ("good", "dir", "results.csv: not a regular file but a directory; a study writes its results there"),
        ("good", "\n", "results.csv: line 1 is empty, not this study's header"),
        ("good", "case_id,law,seed\n", "results.csv: line 1 holds other columns"),
        ("good", "case_id,law,seed\n" + "x" * 140_000 + "\n", "results.csv: line 2: not a results row (field larger"),
        # study.json edited to a smaller study: its rows were counted done (done 3 of 2 cases)
        ("shrunk", None, "results.csv: holds rows of cases that are not in the study (1, the first: '"),
    ],
)
def test_resume_on_a_damaged_study_folder_says_what_is_wrong(finished, tmp_path, record, results, message):
    """Was: a traceback for study.json {} or [] or a results.csv directory; one empty line in results.csv was
    resumed, lost the header and was marked complete."""
    out = tmp_path / "s"
    shutil.copytree(finished, out)
    if record == "shrunk":
        study = json.loads((out / "study.json").read_text())
        study["spec"]["grid"]["road.speed_kmh"] = [40.0, 60.0]
        (out / "study.json").write_text(json.dumps(study))
    elif record != "good":
        (out / "study.json").write_text(record)
    if results == "dir":
        (out / "results.csv").unlink()
        (out / "results.csv").mkdir()
    elif results is not None:
        (out / "results.csv").write_text(results)
    before = (out / "study.json").read_text()
    code, _out, err = call(study_main, ["run", "--resume", "--out", str(out), "--workers", "1", "--quiet"])
    assert code == 2 and message in err, err
    assert (out / "study.json").read_text() == before  # nothing written, no complete: true


# --- study files with the wrong structure ---


@pytest.mark.parametrize(
    "text, message",
    [
        ("cases:\n  - {law: [passive, fuzzy9]}\n", "cases[0].law: expected a law name"),
        ("cases:\n  - {law: {name: passive}}\n", "cases[0].law: expected a law name"),
        ("cases:\n  - {1: 2}\n", "cases[0]: 1 is not a key"),
        (
            "laws: [passive]\ncases:\n  - {seed: &s '0-99999', road.speed_kmh: 40}\n"
            + "".join(f"  - {{seed: *s, road.speed_kmh: {v}}}\n" for v in range(41, 240)),
            "cases: 100000, above the limit of 100000",
        ),
        (
            "laws: [passive]\ngrid: {road.speed_kmh: [" + ",".join(map(str, range(1, 9001))) + "]}\nseeds: 1-12\n",
            "9000 road.speed_kmh x 1 laws x 12 seeds is 108000 cases",
        ),
    ],
    ids=["law-list", "law-mapping", "key", "alias-seeds", "long-axis"],
)
def test_a_study_file_of_the_wrong_structure_is_refused_before_it_is_expanded(tmp_path, text, message):
    """Was: a traceback for a law that is a list or mapping; seeds repeated through aliases built 2e7 seeds;
    a 20 000-value axis was coerced value by value into the 60 s limit. Counted before expansion: fast."""
    spec = tmp_path / "spec.yaml"
    spec.write_text(text)
    code, _out, err = call(study_main, ["run", str(spec), "--out", str(tmp_path / "s"), "--quiet"])
    assert code == 2 and message in err, err
    assert not (tmp_path / "s" / "results.csv").exists()


# --- results files: ids as text, metrics finite and sane ---

ids = st.sampled_from(["1e5", "inf", "nan", "-inf", "0x10", "25913850e4725500", "0123", "1_000", "7"]) | st.text(
    "0123456789abcdef", min_size=16, max_size=16
)


@FUZZ
@given(st.lists(ids, min_size=1, max_size=6, unique=True))
def test_case_ids_that_look_like_numbers_stay_ids(tmp_path_factory, case_ids):
    """Was: ``read_results`` parsed every cell as a number, so a hexadecimal id such as 25913850e4725500
    read as 2.59e4725507 and failed the study at its very end (about 0.13 % of ids)."""
    folder = tmp_path_factory.mktemp("ids")
    header = columns(["road.speed_kmh"], METRIC_COLUMNS)
    writer = ResultsWriter(folder / "results.csv", header)
    rows = [
        {"case_id": cid, "road.speed_kmh": 40.0, "law": "passive", "seed": 1, **dict.fromkeys(METRIC_COLUMNS, 0.5)}
        | {"fail_safe_steps": 0}
        for cid in case_ids
    ]
    writer.write(rows)
    writer.close()
    _header, read = read_results(folder / "results.csv")
    assert [r["case_id"] for r in read] == case_ids
    assert all(r["seed"] == 1 and r["a_wb_m_s2"] == 0.5 and r["road.speed_kmh"] == "40.0" for r in read)
    code, out, err = call(study_main, ["summary", str(folder)])
    assert code == 0 and "road.speed_kmh=40.0" in out, err


@FUZZ
@given(st.sampled_from(["1e308", "-1e200", "-0.5", "1e121", "nan", "inf", "", "0x1p3", "1e5x"]))
def test_a_metric_cell_that_is_absurd_is_a_named_error(tmp_path_factory, cell):
    """Was: cells of 1e308 gave ``inf`` in the summary with exit 0 (and -0.5, an r.m.s. below 0, a decrease)."""
    folder = tmp_path_factory.mktemp("metric")
    (folder / "results.csv").write_text(f"case_id,law,seed,a_wb_m_s2\nab,passive,1,0.5\ncd,passive,2,{cell}\n")
    code, _out, err = call(study_main, ["summary", str(folder)])
    assert code == 2 and "line 3, column a_wb_m_s2" in err and "is not a finite number in [0, 1e+120]" in err, err


@pytest.mark.parametrize(
    "rows, message",
    [
        (["ab,passive,1,0.5,0.1,0", "cd,passive,2,0.5,0.1,2.5"], "line 3, column fail_safe_steps: '2.5' is not a step"),
        (["ab,passive,1,0.5,5.0,0"], "line 2, column c_min_fraction: '5.0' is not a share in [0, 1]"),
        (
            ["ab,passive,1,0.5,0.1,0", "ab,passive,1,99.0,0.1,0"],
            "line 3: case 'ab' again, with other values than at line 2",
        ),
    ],
)
def test_a_results_row_no_study_writes_is_a_named_error(tmp_path, rows, message):
    """Were exit 0: fractional fail-safe steps, a share beyond 1, a case id given twice with another a_wb (the
    summary used whichever came last)."""
    (tmp_path / "results.csv").write_text(
        "case_id,law,seed,a_wb_m_s2,c_min_fraction,fail_safe_steps\n" + "\n".join(rows) + "\n"
    )
    code, _out, err = call(study_main, ["summary", str(tmp_path)])
    assert code == 2 and message in err, err


def test_a_reference_figure_of_0_leaves_its_seed_out_of_the_decrease(tmp_path):
    """Was: a ZeroDivisionError traceback (a decrease against 0 is undefined); the same row twice is one row."""
    lines = ["a,passive,1,0.0", "b,passive,2,0.5", "c,fuzzy9,1,0.2", "d,fuzzy9,2,0.4", "d,fuzzy9,2,0.4"]
    (tmp_path / "results.csv").write_text("case_id,law,seed,a_wb_m_s2\n" + "\n".join(lines) + "\n")
    code, out, err = call(study_main, ["summary", str(tmp_path)])
    assert code == 0, err
    decrease = [line.split() for line in out.splitlines() if line.startswith("Decrease (%) Table 2 vs passive")]
    assert decrease and decrease[0][-1] == "20.00", out  # seed 2 alone: (0.5 - 0.4) / 0.5


# --- resource bombs ---


def _chunk(records: bytes, compression: str, payload: bytes, declared: int) -> bytes:
    body = struct.pack("<QQQI", 0, 0, declared, 0) + struct.pack("<I", len(compression)) + compression.encode()
    body += struct.pack("<Q", len(payload)) + payload
    return struct.pack("<BQ", 0x06, len(body)) + body


@pytest.mark.parametrize("compression", ["zstd", "lz4"])
def test_compressed_chunks_are_bounded_before_and_while_decompressing(log, compression):
    """A chunk that declares 1 TiB is refused unopened; one that declares 100 bytes and holds 64 MiB of zeros
    stops at 101 bytes; the chunks of a log together stop at the log's uncompressed limit (here a small one)."""
    import zstandard

    zeros = b"\0" * (64 << 20)
    payload = lz4.frame.compress(zeros) if compression == "lz4" else zstandard.ZstdCompressor().compress(zeros)
    for declared, expect in ((1 << 40, "exceeds the limit"), (100, "the chunk says 100")):
        notes: list[Note] = []
        assert list(scan(MAGIC + _chunk(b"", compression, payload, declared), SCHEMAS, notes, 1 << 31)) == []
        assert any(expect in n.text and n.layer in ("record", "compression") for n in notes), notes
    notes = []
    data = log.read_bytes()
    messages = list(scan(data, SCHEMAS, notes, 60_000))  # a part of this log's chunks
    assert 0 < len(messages) < sum(1 for _ in iter_raw(log))
    assert any("of the log's uncompressed limit" in n.text and n.lost for n in notes), notes


def test_tune_sizes_are_checked_before_anything_is_allocated(tmp_path):
    """Was: a huge --popsize hung (scipy's population of 1e9 members); a negative --optimizer-seed a traceback;
    ``run --workers 100000`` started a process per chunk."""
    base = ["tune", "--law", "fuzzy9", "--vary", "law.z_scale=1e-3:2e-3", "--out", str(tmp_path), "--duration", "0.02"]
    for options, message in (
        (["--popsize", "100000000"], "case runs, above the limit of 1000000 for a tuning"),
        (["--maxiter", "10000000000000000000000"], "argument --maxiter: expected an integer in [1, 2^63 - 1]"),
        (["--optimizer-seed", "-1"], "argument --optimizer-seed: expected an integer in [0, 2^63 - 1]"),
        (["--popsize", "0"], "argument --popsize: expected an integer in [1, 2^63 - 1]"),
    ):
        code, _out, err = call(study_main, [*base, *options])
        assert code == 2 and message in err, (options, err)
    assert list(tmp_path.iterdir()) == []
    code, _out, err = call(study_main, ["run", *STUDY, "--out", str(tmp_path / "s"), "--workers", "100000"])
    assert code == 2 and "argument --workers: expected at most" in err  # a pool spawns a process per chunk


# --- tune's objective ---

pieces = st.sampled_from(
    ["a_wb", "a_wphi", "vdv_b", "x", "0.5", "1e999", "2", "-1", "e", "1.2.3", "*", "+", " ", "1e-3"]
)


@FUZZ
@given(st.lists(pieces, max_size=7).map("".join))
def test_an_objective_parses_or_is_a_named_error(text):
    """Was: ``e*a_wb`` or ``1.2.3*a_wb`` a traceback (float() of the weight), ``1e999*a_wb`` wrote Infinity
    into tune.json. Every text gives finite positive weights on metric columns, or a SpecError naming it."""
    try:
        terms = parse_objective(text)
    except SpecError as exc:
        assert str(exc).startswith("--objective: ")
        return
    assert terms and all(0 < w < float("inf") and c in METRIC_COLUMNS for w, c in terms)


# --- the cluster ---


@contextlib.contextmanager
def _listener(kind: str) -> Iterator[str]:
    """A local listener on 127.0.0.1 (port chosen by the system) answering like ``kind``, for 30 s at most."""
    if kind == "http":
        server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
        thread = threading.Thread(target=server.serve_forever, daemon=True)
        thread.start()
        try:
            yield f"tcp://127.0.0.1:{server.server_address[1]}"
        finally:
            server.shutdown()
            server.server_close()
        return
    if kind == "nothing":
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            port = probe.getsockname()[1]
        yield f"tcp://127.0.0.1:{port}"  # closed again: nothing listens there
        return
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    server.settimeout(30)
    accepted: list[socket.socket] = []

    def serve() -> None:
        with contextlib.suppress(OSError):
            conn, _ = server.accept()
            accepted.append(conn)
            if kind == "banner":
                conn.sendall(b"SSH-2.0-OpenSSH_9.6\r\n")
            elif kind == "closer":
                conn.close()

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    finally:
        server.close()
        for conn in accepted:
            conn.close()


@pytest.mark.parametrize(
    "kind, reason",
    [
        ("nothing", "Connection refused"),
        ("silent", "no Dask answer within 1 s"),
        ("http", "no Dask answer within 1 s"),  # an HTTP server waits for a request: Dask's allocated 3 EiB
        ("banner", "is not a Dask scheduler (its first bytes b'SSH-2.0-'"),
        ("closer", "closed the connection at once"),
    ],
)
def test_a_scheduler_that_is_not_one_is_named_within_the_timeout(kind, reason):
    pytest.importorskip("distributed")
    with _listener(kind) as address:
        with pytest.raises(ClusterError, match="Dask scheduler") as exc:
            connect(address, timeout=1.0, workers_timeout=1.0)
    assert address in str(exc.value) and reason in str(exc.value)


def test_a_scheduler_address_is_checked_and_the_cluster_error_is_exit_2(tmp_path):
    for address, message in (("http://x:1", "expected tcp://HOST:PORT"), ("tcp://127.0.0.1:0", "expected tcp://")):
        with pytest.raises(ClusterError, match=message):
            connect(address, timeout=1.0)
    with _listener("nothing") as address:
        code, _out, err = call(study_main, ["run", *STUDY, "--out", str(tmp_path / "s"), "--scheduler", address])
    assert code == 2 and f"cannot reach the Dask scheduler {address}: Connection refused" in err
    assert not (tmp_path / "s" / "study.json").exists()  # nothing written


# --- shems-report: parameter sets shems-sim accepts ---


def test_report_refuses_parameters_its_own_runs_cannot_use_before_running(tmp_path):
    """Was: a control period of 1.5 ms (3 s runs are whole periods; the report's 1 s runs are not) passed
    shems-sim and failed the report's first run with a traceback."""
    params = tmp_path / "p.yaml"
    params.write_text("simulation: {control_period: 0.0015, step: 0.0005, duration: 3.0}\n")
    assert call(sim_main, ["--params", str(params), "--quiet"])[0] == 0
    code, _out, err = call(report_main, ["--quick", "--params", str(params), "--out", str(tmp_path / "r")])
    assert code == 2 and "the report's default runs (1 s) cannot use these parameters: simulation.duration" in err
    assert not (tmp_path / "r").exists()


@FUZZ
@given(
    st.fixed_dictionaries(
        {},
        optional={
            "road": st.fixed_dictionaries({}, optional={"speed_kmh": st.sampled_from([1e-3, 1.0, 250.0, 1e3])}),
            "excitation": st.fixed_dictionaries({}, optional={"rpm": st.sampled_from([1e-3, 600.0, 9000.0, 1e5])}),
            "simulation": st.sampled_from(
                [{"control_period": c, "step": s} for c, s in ((0.001, 0.001), (0.004, 0.0005), (0.0015, 0.0005))]
            ),
            "mounts": st.sampled_from([{"c_semi_min": 0.0, "c_semi_max": 0.0}, {"c_semi_min": 5e7, "c_semi_max": 1e8}]),
        },
    )
)
def test_every_parameter_set_shems_sim_accepts_passes_the_reports_check_or_is_named(document):
    """Edge-of-envelope sets: the check builds every run of the full report without running it."""
    from shems_plant.params import from_document

    try:
        p = from_document(document, {"simulation": {"duration": 3.0}})
    except ParameterError:
        return  # shems-sim refuses it too
    try:
        check_runs(p, ReportConfig.full())
    except ParameterError as exc:
        assert str(exc).startswith("the report's ")


# --- logs of two runs ---


def test_a_log_holding_two_runs_is_refused_not_averaged(log, tmp_path):
    """Was: two cars' runs interleaved in one log were evaluated as one (a per-step mix of both), exit 0."""
    mixed = tmp_path / "mixed.mcap"
    info = read_log(log).run_info
    with LogWriter(mixed) as w:
        for run_id in ("run-a", "run-b"):
            w.write(RUN_INFO, 0, cdr.encode_string(json.dumps({**info, "run_id": run_id})))
            w.write(STATUS, 0, encode_json({"state": "running", "step": 0, "counters": {}, "run_id": run_id}))
        for topic, time_ns, data in iter_raw(log):
            if topic not in (RUN_INFO, STATUS):
                w.write(topic, time_ns, data)
                w.write(topic, time_ns, data)
    assert read_log(mixed).run_ids == ["run-a", "run-b"]
    with pytest.raises(ReportError, match="the log holds the data of 2 runs \\(run ids run-a, run-b"):
        evaluate(mixed)
    code, _out, err = call(rms_main, [str(mixed)])
    assert code == 2 and "cannot be evaluated apart" in err


# --- parameter files: duplicate keys ---


@pytest.mark.parametrize(
    "text, message",
    [
        ("body: {m_b: 1150, m_b: 9000}\n", "line 1, column 19: duplicate key 'm_b' (first at line 1, column 8)"),
        ("a: &a {m_b: 1}\nb: &b {I_by: 2}\nbody:\n  <<: *a\n  <<: *b\n", "line 5, column 3: a second merge key <<"),
        ("body: {<<: {m_b: 1}, <<: {m_b: 2}}\n", "a second merge key << (first at line 1, column 8)"),
    ],
)
def test_duplicate_keys_on_one_line_and_two_merge_keys_are_refused(tmp_path, text, message):
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(ParameterError, match=message.replace("(", "\\(").replace(")", "\\)")):
        read_yaml(path)
    assert yaml.safe_load(text)  # PyYAML alone keeps the last value


def test_an_alias_to_one_mapping_and_a_merge_overridden_stay_valid(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("x: &x {m_b: 1200}\nbody: *x\nother: *x\nmerged:\n  <<: *x\n  m_b: 1300\n")
    assert read_yaml(path) == {
        "x": {"m_b": 1200},
        "body": {"m_b": 1200},
        "other": {"m_b": 1200},
        "merged": {"m_b": 1300},
    }
