"""Fuzz tests of the other commands (shems-sim's are in test_params_fuzz.py): random options and values of
shems-rms, shems-frf, shems-study (runs of 0.01 s, and summaries of random results files) and shems-report
(its argument parsing: a full report takes minutes) give exit 0 or 2 with one ``PROG: error:`` line,
never a traceback.

Bounded: few examples, and every call in-process under a wall-clock alarm (:func:`call`), so a hang fails
the test instead of stalling the run; hypothesis' example database is off.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import signal
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from shems_analysis.cli import main as rms_main
from shems_analysis.frf_cli import main as frf_main
from shems_controller.laws import law_names, make_law
from shems_sim.runner import simulate
from shems_study.cli import main as study_main
from shems_study.findings import parser as report_parser

#: Examples per test: 12 keep the normal run to about half a minute (the suite runs under 15 min on 2 cores);
#: SHEMS_FUZZ_EXAMPLES=300 searches deeper.
FUZZ = settings(
    max_examples=int(os.environ.get("SHEMS_FUZZ_EXAMPLES", "12")),
    deadline=None,
    database=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
#: Wall seconds one call may take: the slowest accepted calls here (a 20 000-value FRF as JSON, a study of
#: a few 0.01 s cases) take a few seconds on a loaded 2-core machine.
CALL_LIMIT = 60


class _Hang(Exception):
    pass


def _alarm(_signum, _frame):
    raise _Hang


def call(main: Callable[[Sequence[str]], int], argv: Sequence[str]) -> tuple[int, str, str]:
    """``main(argv)`` in-process under a CALL_LIMIT s alarm: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, CALL_LIMIT)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(list(argv))
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 2
    except _Hang:
        pytest.fail(f"{list(argv)}: no answer within {CALL_LIMIT} s")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    return code, out.getvalue(), err.getvalue()


def check(prog: str, code: int, err: str, argv: Sequence[str]) -> None:
    """Exit 0 or 2; a refusal names itself as ``PROG: error:`` (``PROG SUBCOMMAND: error:`` from argparse's
    subcommand parsers); never a traceback."""
    event(f"exit {code}")
    assert code in (0, 2), (argv, code, err)
    assert "Traceback" not in err, (argv, err)
    if code:
        assert re.search(rf"^{prog}( [a-z]+)?: error: ", err, re.MULTILINE), (argv, err)


numbers = (
    st.integers(-10, 10**6).map(str)
    | st.floats().map(repr)
    | st.sampled_from(["0", "-0", "1e-300", "1e300", "nan", "inf", "-inf", "1e9", "0.5", "2", ""])
    | st.text(max_size=6)
)


@pytest.fixture(scope="module")
def logs(params, tmp_path_factory):
    """A 0.3 s log and a few paths that are not logs."""
    folder = tmp_path_factory.mktemp("clifuzz")
    good = folder / "run.mcap"
    simulate(params.replace(simulation={"duration": 0.3}), make_law("fuzzy9", 0, 2000), good)
    (folder / "text.mcap").write_text("not a log")
    return [str(good), str(good), str(folder / "text.mcap"), str(folder / "missing.mcap"), str(folder), "/dev/null"]


rms_option = st.one_of(
    st.tuples(st.sampled_from(["--skip", "--window"]), numbers),
    st.tuples(st.sampled_from(["--json", "--csv", "--diagnostics", "--strict"])),
    st.tuples(st.just("--plot"), st.sampled_from(["/proc/x", "/dev/null/x"])),  # a writable one: slow figures
    st.tuples(st.text(min_size=1, max_size=6)),
)


@FUZZ
@given(st.lists(st.integers(0, 5), min_size=1, max_size=3), st.lists(rms_option, max_size=4))
def test_random_shems_rms_command_lines(logs, which, options):
    argv = [logs[i] for i in which] + [a for o in options for a in o]
    code, _out, err = call(rms_main, argv)
    check("shems-rms", code, err, argv)


frf_option = st.one_of(
    st.tuples(st.sampled_from(["--f-min", "--f-max", "--points"]), numbers),
    # valid grids up to 500 points: 2525 points as CSV (1.2 million rows, 124 MB) took over the 60 s limit
    # under the fuzzer's tracing on a loaded machine; the limit on larger grids is in `numbers`' reach
    st.tuples(st.just("--points"), st.integers(2, 500).map(str)),
    st.tuples(st.just("--c-semi"), st.lists(numbers, min_size=1, max_size=4).map(",".join)),
    st.tuples(st.sampled_from(["--predict", "--json"])),
    st.tuples(st.just("--csv"), st.sampled_from(["-", "/proc/x.csv"])),
    st.tuples(st.just("--plot"), st.just("/proc/x")),
    st.tuples(st.text(min_size=1, max_size=6)),
)


@FUZZ
@given(st.lists(frf_option, max_size=5))
def test_random_shems_frf_command_lines(options):
    argv = [a for o in options for a in o]
    code, _out, err = call(frf_main, argv)
    check("shems-frf", code, err, argv)


grid_keys = st.sampled_from(
    ["road.speed_kmh", "excitation.rpm", "road.road_class", "simulation.control_period", "law.z_scale", "law.c_max"]
) | st.text(max_size=6)
study_option = st.one_of(
    st.tuples(
        st.just("--grid"), st.builds(lambda k, v: f"{k}={','.join(v)}", grid_keys, st.lists(numbers, max_size=2))
    ),
    st.tuples(
        st.just("--laws"), st.lists(st.sampled_from(law_names()) | st.text(max_size=5), max_size=2).map(",".join)
    ),
    st.tuples(st.just("--seeds"), st.sampled_from(["1", "0-1", "1,2", "-1", "1-1000000000", "x", "3-2", ""])),
    st.tuples(st.just("--duration"), numbers),
    st.tuples(st.just("--chunk-size"), numbers),
    st.tuples(st.text(min_size=1, max_size=6)),
)


@FUZZ
@given(st.lists(study_option, max_size=4))
def test_random_shems_study_runs(options):
    """``--duration 0.01 --workers 1`` last (argparse: the last one wins) bounds the run."""
    with tempfile.TemporaryDirectory() as tmp:
        argv = ["run", *[a for o in options for a in o], "--out", tmp + "/s", "--duration", "0.01"]
        code, _out, err = call(study_main, [*argv, "--workers", "1", "--quiet"])
    check("shems-study", code, err, argv)


@FUZZ
@given(
    st.binary(max_size=200)
    | st.lists(st.lists(numbers, min_size=1, max_size=4).map(",".join), max_size=4).map(
        lambda lines: ("case_id,law,seed,a_wb_m_s2\n" + "\n".join(lines)).encode()
    )
)
def test_random_results_files_in_shems_study_summary(data):
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "results.csv").write_bytes(data)
        code, _out, err = call(study_main, ["summary", tmp])
    check("shems-study", code, err, ["summary", data[:60]])


report_option = st.one_of(
    st.tuples(st.sampled_from(["--out", "--params"]), st.text(max_size=8)),
    st.tuples(st.just("--quick")),
    st.tuples(st.text(min_size=1, max_size=6)),
)


@FUZZ
@given(st.lists(report_option, max_size=4))
def test_random_shems_report_command_lines_parse_or_exit_2(options):
    argv = [a for o in options for a in o]
    code, _out, err = call(lambda a: bool(report_parser().parse_args(a)) and 0, argv)
    check("shems-report", code, err, argv)
