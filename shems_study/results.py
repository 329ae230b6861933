"""The results of a study: ``results.csv`` (one row per case) and ``study.json`` (what ran, how, when).

Columns of ``results.csv``: ``case_id``, the study's axes by their dotted names (``road.speed_kmh``,
``law.z_scale``; empty where a law has no such setting), ``law``, ``seed``, then the metric columns of
the engine (:data:`shems_study.engine.METRIC_COLUMNS`), whose names end in their unit: ``_m_s2`` m/s^2,
``_rad_s2`` rad/s^2, ``_m_s1_75`` / ``_rad_s1_75`` m/s^1.75 / rad/s^1.75 (VDV), ``_m`` m, ``_N`` N,
``_N_s_m`` N s/m; names without a unit (crest factors, fractions, step counts) are dimensionless.
Floats are written as Python's shortest round-trip repr, so reading a file back gives the very
numbers computed.

The file is appended and flushed once per finished chunk of cases, so an interrupted study keeps every
row finished before the interruption; at the end of a study the rows are rewritten in the study's case
order (one file content whatever the chunking, the workers or the executor).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import socket
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from shems_msgs_py.files import named, read_input, write_atomic
from shems_msgs_py.run_info import versions
from shems_msgs_py.values import show

from .engine import METRIC_COLUMNS
from .spec import LAW_COLUMN, SEED_COLUMN, SpecError, StudyCase

RESULTS_FILE = "results.csv"
STUDY_FILE = "study.json"
ID_COLUMN = "case_id"


def columns(axes: Sequence[str], metrics: Sequence[str]) -> list[str]:
    """The header of a study's results."""
    return [ID_COLUMN, *axes, LAW_COLUMN, SEED_COLUMN, *metrics]


def row_of(case: StudyCase, metrics_row: Mapping[str, Any], metrics: Sequence[str]) -> dict[str, Any]:
    """The results row of ``case`` from the engine's row (only its metric columns are taken)."""
    c = case.case
    return {
        ID_COLUMN: case.case_id,
        **c.labels,
        LAW_COLUMN: c.law,
        SEED_COLUMN: c.params.simulation.seed,
        **{m: metrics_row[m] for m in metrics},
    }


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    return str(value)


#: Largest results file read, bytes: MAX_CASES (1e5) rows of ~60 columns of at most 25 characters are ~150 MB.
MAX_RESULTS_BYTES = 256 * 1024**2
#: Largest magnitude of a metric cell. The engine stops a case whose state leaves 1e100 SI (divergence), so
#: no finished case's figure comes near 1e120 (a VDV's T^(1/4) factor is below 1e3 for any run within the
#: step limit); the summary's squares of such values stay within float64 (1e240 x 1e5 rows).
MAX_METRIC = 1e120


#: Metric columns that are shares of the (step, mount) values, and the one that counts steps; every metric is
#: >= 0 (r.m.s., VDV, MTVV, crest factors, strokes, forces, the mean of a damping within [c_min, c_max] >= 0).
_SHARES = ("c_min_fraction", "c_max_fraction")
_COUNTS = ("fail_safe_steps",)


def _metric(text: str, column: str) -> float:
    """A metric cell of ``column``: a float in [0, MAX_METRIC] (a share in [0, 1], a count whole), else
    ValueError (an empty cell too)."""
    value = float(text)
    if not 0.0 <= value <= (1.0 if column in _SHARES else MAX_METRIC):
        raise ValueError(text)
    if column in _COUNTS and value != math.floor(value):
        raise ValueError(text)
    return value


def _wrong_metric(column: str) -> str:
    if column in _SHARES:
        return "is not a share in [0, 1]"
    if column in _COUNTS:
        return "is not a step count (a whole number >= 0)"
    return f"is not a finite number in [0, {MAX_METRIC:g}] (every metric is >= 0)"


def _seed(text: str) -> int:
    """A seed cell: decimal digits only (``1e5`` or ``0x10`` is no seed the study writes), else ValueError."""
    if not (text.isascii() and text.isdigit()):
        raise ValueError(text)
    return int(text)


#: What a bad cell of a column other than a metric is not (a metric's: :func:`_wrong_metric`).
_WRONG = {SEED_COLUMN: "is not a seed (decimal digits)", LAW_COLUMN: "is not a law name"}


class ResultsWriter:
    """Appends rows to ``results.csv`` (header first if the file is new), flushed per :meth:`write`.

    Each case id is written at most once, so a chunk that an executor re-ran adds no duplicate.
    """

    def __init__(self, path: Path, header: Sequence[str], done: Iterable[str] = ()) -> None:
        self.path = path
        self.header = list(header)
        self.written: set[str] = set(done)
        new = not path.exists() or path.stat().st_size == 0
        self._file = path.open("a", newline="")
        self._csv = csv.writer(self._file, lineterminator="\n")
        if new:
            self._csv.writerow(self.header)
            self._file.flush()

    def write(self, rows: Iterable[Mapping[str, Any]]) -> int:
        """Write the rows not yet written; returns how many were written."""
        fresh = [r for r in rows if r[ID_COLUMN] not in self.written]
        buffer = io.StringIO()
        csv.writer(buffer, lineterminator="\n").writerows([[_cell(r.get(c)) for c in self.header] for r in fresh])
        try:
            self._file.write(buffer.getvalue())  # one write per chunk: a kill leaves at most one partial line
            self._file.flush()
            os.fsync(self._file.fileno())
        except OSError as exc:  # a full disk: the rows before stay, a partial line is dropped on --resume
            raise named(exc, self.path) from None
        self.written.update(r[ID_COLUMN] for r in fresh)
        return len(fresh)

    def close(self) -> None:
        try:
            self._file.close()
        except OSError as exc:  # what a failed write left in the buffer fails again
            raise named(exc, self.path) from None


def read_results(path: Path) -> tuple[list[str], list[dict[str, Any]]]:
    """Header and rows of a results file: the metric cells (:data:`~shems_study.engine.METRIC_COLUMNS`) as
    floats, the seed as an int, every other cell (the case id, the law, the axes' labels) as its text; an
    empty cell is None. A case id is text whatever it looks like (``1e5``, ``inf``, ``25913850e4725500``).

    Raises:
        SpecError: the file is not a regular file or not UTF-8 text, lacks the law or seed column, or a row's
            law is empty, its seed not decimal digits, a metric not a finite number in [0, :data:`MAX_METRIC`]
            (the study writes only finite figures of quantities >= 0, so ``nan``, ``1e308`` or ``-0.5`` is
            damage; a share beyond 1 or a fractional step count too), naming the line and column; or a case id
            given twice with different values (the study writes each once), naming both lines.
    """
    data = _read_limited(path, MAX_RESULTS_BYTES, "the results", "a results file")
    try:
        text = data.decode()
    except UnicodeDecodeError as exc:
        raise SpecError(f"{path}: not UTF-8 text (at byte {exc.start}); a results file is CSV") from None
    reader = csv.reader(io.StringIO(text, newline=""))
    lines = _lines(reader, path)
    header = next(lines, [])
    missing = [c for c in (LAW_COLUMN, SEED_COLUMN) if c not in header]
    if header and missing:
        raise SpecError(f"{path}: no {missing[0]} column in the header (a study's results name it)")
    rows = []
    seen: dict[str, tuple[int, list[str]]] = {}  #: case id -> (line, cells) of its first row
    for cells in lines:
        if len(cells) != len(header):
            continue
        row: dict[str, Any] = {}
        for column, cell in zip(header, cells):
            try:
                if column in METRIC_COLUMNS:
                    row[column] = _metric(cell, column)
                elif column == SEED_COLUMN:
                    row[column] = _seed(cell)
                elif column == LAW_COLUMN and not cell:
                    raise ValueError(cell)
                else:
                    row[column] = cell or None  # text: ids such as 1e5 or inf stay ids, labels stay as written
            except ValueError:
                wrong = _wrong_metric(column) if column in METRIC_COLUMNS else _WRONG[column]
                raise SpecError(f"{path}: line {reader.line_num}, column {column}: {show(cell)} {wrong}") from None
        case_id = row.get(ID_COLUMN)
        if case_id is not None and case_id in seen:
            first, before = seen[case_id]
            if before != cells:
                raise SpecError(
                    f"{path}: line {reader.line_num}: case {show(case_id)} again, with other values than at line "
                    f"{first} (a study writes each case once)"
                )
            continue  # the same row twice: one row
        if case_id is not None:
            seen[case_id] = (reader.line_num, cells)
        rows.append(row)
    return header, rows


def _lines(reader: Any, path: Path) -> Iterator[list[str]]:
    """The rows of a csv reader; SpecError naming the line where the text is not CSV the reader takes (a
    cell beyond its field size limit of 128 KiB: no cell a study writes comes near)."""
    try:
        yield from reader
    except csv.Error as exc:
        raise SpecError(f"{path}: line {reader.line_num}: not a results row ({exc})") from None


def prepare_resume(path: Path, header: Sequence[str]) -> set[str]:
    """Ids of the cases already in ``path`` (a results file of the same study), after dropping a last line
    that an interruption left incomplete. SpecError if ``path`` is not a regular file or its first line is
    not this study's header (an empty line included: rows appended to it would lose the header)."""
    if not path.exists():
        return set()
    data = _read_limited(path, MAX_RESULTS_BYTES, "the results", "a results file")  # (never cut a larger one)
    if not data.endswith(b"\n"):
        data = data[: data.rfind(b"\n") + 1]
        write_atomic(path, data)
    if not data:
        return set()
    found, rows = read_results(path)
    if found != list(header):
        what = "is empty" if not found else f"holds other columns ({show(', '.join(found[:6]))}, ...)"
        raise SpecError(
            f"{path}: line 1 {what}, not this study's header; resume with the same study, remove the file to "
            "start it again, or choose another --out"
        )
    return {r[ID_COLUMN] for r in rows}


def finalize(path: Path, order: Sequence[str]) -> int:
    """Rewrite ``path`` with its rows in the study's case order (atomically); returns the row count."""
    with path.open(newline="") as f:
        lines = f.read().splitlines(keepends=True)
    header, body = lines[0], lines[1:]
    by_id = {line.split(",", 1)[0]: line for line in body}
    rank = {cid: i for i, cid in enumerate(order)}
    ordered = sorted(by_id, key=lambda cid: rank.get(cid, len(rank)))
    write_atomic(path, header + "".join(by_id[cid] for cid in ordered))
    return len(ordered)


def study_info(
    spec: Mapping[str, Any],
    n_cases: int,
    executor: Mapping[str, Any],
    started: float,
    finished: float | None,
    done: int,
) -> dict[str, Any]:
    """The content of ``study.json``."""
    return {
        "spec": dict(spec),
        "cases": n_cases,
        "done": done,
        "versions": versions(),
        "host": socket.gethostname(),
        "executor": dict(executor),
        "started": _iso(started),
        "finished": _iso(finished) if finished else None,
        "complete": done == n_cases,
    }


def _iso(t: float) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(t))


def write_study(path: Path, info: Mapping[str, Any]) -> None:
    """Write ``study.json`` atomically."""
    write_atomic(path, json.dumps(info, indent=2) + "\n")


#: Largest study.json read, bytes: the record of a study with MAX_CASES explicit cases stays below 64 MiB.
MAX_STUDY_BYTES = 64 * 1024**2


def _read_limited(path: Path, limit: int, what: str, kind: str) -> bytes:
    """The bytes of the regular file ``path``; SpecError naming ``what`` when it cannot be read, or ``kind``
    and the limit when it holds more than ``limit`` bytes."""
    try:
        data = read_input(path, limit)
    except OSError as exc:
        raise SpecError(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    if len(data) > limit:
        raise SpecError(f"{path}: larger than the limit of {limit} bytes for {kind}")
    return data


def read_study(path: Path) -> dict[str, Any]:
    """``study.json`` of a study directory; SpecError if missing, not a regular file, not JSON, or not a
    record of a study (an object whose ``spec`` is an object), saying which."""
    data = _read_limited(path, MAX_STUDY_BYTES, "the study record", "a study record")
    try:
        record = json.loads(data)
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise SpecError(f"{path}: cannot read the study record (not JSON: {show(str(exc))})") from None
    if not isinstance(record, dict):
        raise SpecError(f"{path}: not a study record (a JSON {type(record).__name__}, not an object)")
    if not isinstance(record.get("spec"), dict):
        what = "no spec" if "spec" not in record else f"its spec is a {type(record['spec']).__name__}"
        raise SpecError(f"{path}: not a study record ({what}; shems-study run writes an object with a spec object)")
    return record
