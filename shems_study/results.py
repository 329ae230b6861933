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
import os
import socket
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from shems_msgs_py.run_info import versions
from shems_msgs_py.values import finite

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


def _parse(text: str) -> Any:
    if text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    if text.startswith("["):
        try:
            return json.loads(text)
        except json.JSONDecodeError:
            pass
    return text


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
        self._file.write(buffer.getvalue())  # one write per chunk: a kill leaves at most one partial line
        self._file.flush()
        os.fsync(self._file.fileno())
        self.written.update(r[ID_COLUMN] for r in fresh)
        return len(fresh)

    def close(self) -> None:
        self._file.close()


def read_results(path: Path) -> tuple[list[str], list[dict[str, Any]]]:
    """Header and rows of a results file, cells parsed (empty -> None, numbers -> int or float).

    Raises:
        SpecError: the file is not UTF-8 text, lacks the law or seed column, or a row's law is not a name,
            its seed not a seed, a metric (:data:`~shems_study.engine.METRIC_COLUMNS`) not a finite number or
            any cell a non-finite number (the study writes only finite figures, so ``nan`` is damage), naming
            the line and column.
    """
    try:
        text = path.read_bytes().decode()
    except UnicodeDecodeError as exc:
        raise SpecError(f"{path}: not UTF-8 text (at byte {exc.start}); a results file is CSV") from None
    reader = csv.reader(io.StringIO(text, newline=""))
    header = next(reader, [])
    missing = [c for c in (LAW_COLUMN, SEED_COLUMN) if c not in header]
    if header and missing:
        raise SpecError(f"{path}: no {missing[0]} column in the header (a study's results name it)")
    rows = []
    for cells in reader:
        if len(cells) != len(header):
            continue
        row = dict(zip(header, map(_parse, cells)))
        for column, value in row.items():
            if column == LAW_COLUMN:
                wrong = "is not a law name" if not isinstance(value, str) else ""
            elif column == SEED_COLUMN:
                wrong = "is not a seed" if isinstance(value, bool) or not isinstance(value, int) or value < 0 else ""
            elif column in METRIC_COLUMNS or isinstance(value, float):
                wrong = "is not a finite number" if finite(value) is None else ""
            else:
                continue
            if wrong:
                raise SpecError(f"{path}: line {reader.line_num}, column {column}: {value!r} {wrong}")
        rows.append(row)
    return header, rows


def prepare_resume(path: Path, header: Sequence[str]) -> set[str]:
    """Ids of the cases already in ``path`` (a results file of the same study), after dropping a last line
    that an interruption left incomplete. SpecError if the file's columns are not this study's."""
    if not path.exists() or path.stat().st_size == 0:
        return set()
    data = path.read_bytes()
    if not data.endswith(b"\n"):
        data = data[: data.rfind(b"\n") + 1]
        path.write_bytes(data)
    found, rows = read_results(path)
    if found and found != list(header):
        raise SpecError(
            f"{path}: its columns are not this study's ({', '.join(found[:6])}, ...); "
            "resume with the same study or choose another --out"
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
    tmp = path.with_suffix(".csv.tmp")
    tmp.write_text(header + "".join(by_id[cid] for cid in ordered))
    tmp.replace(path)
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
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(info, indent=2) + "\n")
    tmp.replace(path)


def read_study(path: Path) -> dict[str, Any]:
    """``study.json`` of a study directory; SpecError if missing or unreadable."""
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise SpecError(f"{path}: cannot read the study record ({exc})") from None
