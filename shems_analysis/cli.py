"""``shems-rms``: replay MCAP logs and print the ISO 2631-1 ride-comfort figures (the paper's Table 3)."""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from collections.abc import Sequence
from typing import Any

from shems_msgs_py.log import LogError

from ._cli import PlotDirError, bounded, check_plot_dir, directory, write_figures
from .report import ROTATIONAL_WEIGHTINGS, SIGNALS, Evaluation, ReportError, decrease_percent, evaluate

_LABELS = {"passive": "PHEMs (passive)", "fuzzy3": "SHEMs[11] (Table 1)", "fuzzy9": "Improved SHEMs (Table 2)"}
_NAMES = tuple(name for name, *_ in SIGNALS) + ("a_v",)
_HEAD = ("a_wb (m/s^2)", "a_wphi (rad/s^2)", "a_wtheta (rad/s^2)", "a_v")
_WIDTHS = (13, 17, 19, 7)
_LABEL_WIDTH = 34
#: Default time window of the time-history plots, s: 1 s holds about two periods of the body bounce and
#: pitch modes (~1.3 Hz) and 60 periods of the engine line (59 Hz at 1780 rpm), so both can be read.
DEFAULT_WINDOW = 1.0
_SECONDS, _SECONDS_FROM_ZERO = bounded(float, 0.0, strict=True, unit="seconds"), bounded(float, 0.0, unit="seconds")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="shems-rms",
        description=__doc__.split(":", 1)[1].strip(),
        epilog="With logs of fuzzy3 and fuzzy9 the table takes the paper's Table 3 layout. Runs that were "
        "interrupted, had fail-safe steps, fell behind real time or come from a damaged log are marked with '*' "
        "(and in the run_state / marks fields of JSON and CSV); --strict makes them an error (exit 2).",
    )
    p.add_argument("logs", nargs="+", metavar="LOG.mcap", help="one or more logs; the first is the reference")
    p.add_argument(
        "--skip", type=_SECONDS_FROM_ZERO, default=0.0, metavar="S", help="start-up seconds not evaluated (default 0)"
    )
    p.add_argument(
        "--rotational-weighting",
        choices=ROTATIONAL_WEIGHTINGS,
        default="We",
        help="weighting of the pitch and roll figures: ISO 2631-1 We (default) or none (unweighted accelerations)",
    )
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="JSON records (always with the law diagnostics)")
    out.add_argument("--csv", action="store_true", help="CSV records (with the diagnostics' mount averages)")
    p.add_argument(
        "--diagnostics",
        action="store_true",
        help="print the law diagnostics per log (c_semi distribution, limits, stroke, force, rules)",
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="an interrupted run, fail-safe steps, a real-time run behind the wall clock or a damaged log is an error "
        "(exit 2)",
    )
    p.add_argument(
        "--plot",
        type=directory,
        metavar="DIR",
        help="write PNG figures (time histories, bars, weighted PSDs, diagnostics)",
    )
    p.add_argument(
        "--window",
        type=_SECONDS,
        default=DEFAULT_WINDOW,
        metavar="S",
        help=f"length of the time-history plot window, s (default {DEFAULT_WINDOW:g}: two body periods)",
    )
    return p


def _cells(values: Sequence[float | None], decimals: int) -> str:
    return " ".join("n/a".rjust(w) if v is None else f"{v:{w}.{decimals}f}" for v, w in zip(values, _WIDTHS))


def _line(label: str, values: Sequence[float | None], decimals: int) -> str:
    return f"{label:{_LABEL_WIDTH}s} {_cells(values, decimals)}"


def _label(row: dict[str, Any]) -> str:
    return _LABELS.get(row["law"], row["law"]) + (" *" if row.get("marks") else "")


def table(rows: list[dict[str, Any]]) -> str:
    """The figures as a table: the paper's Table 3 layout when fuzzy3 and fuzzy9 are among the rows (see
    :func:`paper_table`), otherwise one row per log and the decrease of each against the first in %."""
    if _paper_layout(rows):
        return paper_table(rows)
    head = f"{'law':{_LABEL_WIDTH}s} " + " ".join(f"{h:>{w}s}" for h, w in zip(_HEAD, _WIDTHS))
    lines = [head, "-" * len(head)] + [_line(_label(r), [r[n] for n in _NAMES], 4) for r in rows]
    ref = rows[0]
    for r in rows[1:]:
        label = "decrease (%)" if len(rows) == 2 else f"decrease {r['law']} (%)"
        lines.append(_line(label, [decrease_percent(ref[n], r[n]) for n in _NAMES], 2))
    lines.append(f"(decrease = (first - row) / first x 100, against {ref['law']})")
    return "\n".join(lines + _footer(rows, ref))


def _paper_layout(rows: Sequence[dict[str, Any]]) -> bool:
    laws = [r["law"] for r in rows]
    return "fuzzy3" in laws and "fuzzy9" in laws


def _roles(
    rows: Sequence[dict[str, Any]],
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any] | None, list[dict[str, Any]]]:
    """The rows of the paper's layout: Table 1 and Table 2 (the first fuzzy3 and fuzzy9 logs), passive (the
    first passive log, or None) and the other logs."""
    first: dict[str, dict[str, Any]] = {}
    for r in rows:
        first.setdefault(r["law"], r)
    t1, t2, passive = first["fuzzy3"], first["fuzzy9"], first.get("passive")
    return t1, t2, passive, [r for r in rows if r is not t1 and r is not t2 and r is not passive]


def comparisons(rows: Sequence[dict[str, Any]]) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """(row, reference) of each decrease the table prints. Paper layout: Table 2 vs Table 1, Table 1 and
    Table 2 vs passive (when a passive log is given), each other log vs passive (or Table 1); otherwise each
    log after the first vs the first."""
    if not _paper_layout(rows):
        return [(r, rows[0]) for r in rows[1:]]
    t1, t2, passive, others = _roles(rows)
    pairs = [(t2, t1)] + ([(t1, passive), (t2, passive)] if passive is not None else [])
    return pairs + [(r, passive or t1) for r in others]


def decrease_fields(rows: Sequence[dict[str, Any]]) -> list[dict[str, float | None]]:
    """Per row, the decreases the table prints for it as record fields of ``--json`` / ``--csv``:
    ``decrease_vs_<reference law>_<figure>_percent`` = (reference - row) / reference x 100 (positive =
    lower = better; None for a zero reference), e.g. Table 2's ``decrease_vs_fuzzy3_a_wb_percent``, the
    paper's "Decrease (%)"."""
    fields: list[dict[str, float | None]] = [{} for _ in rows]
    for row, reference in comparisons(rows):
        i = next(k for k, r in enumerate(rows) if r is row)
        fields[i].update(
            {f"decrease_vs_{reference['law']}_{n}_percent": decrease_percent(reference[n], row[n]) for n in _NAMES}
        )
    return fields


def paper_table(rows: list[dict[str, Any]]) -> str:
    """The paper's Table 3 layout: "SHEMs[11] (Table 1)", "Improved SHEMs (Table 2)" and "Decrease (%)" =
    (Table 1 - Table 2) / Table 1 x 100; then the passive row and the decrease of each law against passive,
    (passive - law) / passive x 100; then the other logs. The first log of each law is used.

    The paper's own printed decreases (8.69, 7.52, 7.54 from 0.4525/0.4163, 0.6816/0.6339, 0.6013/0.5592)
    are (Table 1 - Table 2) / Table 2 x 100 of its values, not / Table 1 (8.00, 7.00, 7.00): a footnote
    gives the figures on that basis too, so they can be set side by side with the paper's.
    """
    t1, t2, passive, others = _roles(rows)
    head = f"{'Change control law':{_LABEL_WIDTH}s} " + " ".join(f"{h:>{w}s}" for h, w in zip(_HEAD, _WIDTHS))
    lines = [
        head,
        "-" * len(head),
        _line(_label(t1), [t1[n] for n in _NAMES], 4),
        _line(_label(t2), [t2[n] for n in _NAMES], 4),
        _line("Decrease (%)", [decrease_percent(t1[n], t2[n]) for n in _NAMES], 2),
    ]
    if passive is not None:
        lines.append(_line(_label(passive), [passive[n] for n in _NAMES], 4))
        lines.append(
            _line("Decrease vs passive, Table 1 (%)", [decrease_percent(passive[n], t1[n]) for n in _NAMES], 2)
        )
        lines.append(
            _line("Decrease vs passive, Table 2 (%)", [decrease_percent(passive[n], t2[n]) for n in _NAMES], 2)
        )
    reference = passive or t1
    for r in others:
        lines.append(_line(_label(r), [r[n] for n in _NAMES], 4))
        lines.append(
            _line(
                f"Decrease vs {reference['law']}, {r['law']} (%)",
                [decrease_percent(reference[n], r[n]) for n in _NAMES],
                2,
            )
        )
    paper_basis = ", ".join("n/a" if t2[n] == 0 else f"{100 * (t1[n] - t2[n]) / t2[n]:.2f}" for n in _NAMES[:3])
    lines.append(
        "(Decrease (%) = (Table 1 - Table 2) / Table 1 x 100; against passive: (passive - law) / passive x 100."
        f"\n The paper's printed decreases 8.69, 7.52, 7.54 are (Table 1 - Table 2) / Table 2 x 100 of its "
        f"values; on that basis this run gives {paper_basis}.)"
    )
    return "\n".join(lines + _footer(rows, reference))


def _footer(rows: list[dict[str, Any]], ref: dict[str, Any]) -> list[str]:
    lines = [
        f"(ISO 2631-1 Wk / We weighted r.m.s.; class {ref['road_class']} road{_tracks(ref)}, {ref['speed_kmh']} km/h, "
        f"{ref['rpm']} rpm, {ref['duration_s']} s; comfort of {ref['law']} (a_v): {ref['comfort']})"
    ]
    lines += [f"* {r['law']} ({r['log']}): {r['marks']}" for r in rows if r.get("marks")]
    return lines


def _tracks(ref: dict[str, Any]) -> str:
    """`` (isotropic tracks)`` when the left and right tracks are not the default independent ones."""
    coherence = ref.get("track_coherence")
    return "" if coherence in (None, "independent") else f" ({coherence} tracks)"


def _json_ready(value: Any) -> Any:
    """``value`` with non-finite floats as None (JSON has no NaN or inf)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json_ready(v) for v in value]
    return value


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.plot:
        try:
            check_plot_dir("--plot", args.plot)
        except PlotDirError as exc:
            print(f"shems-rms: error: {exc}", file=sys.stderr)
            return 2
    evaluations: list[Evaluation] = []
    for path in args.logs:
        try:
            evaluations.append(evaluate(path, args.skip, args.rotational_weighting))
        except (LogError, ReportError) as exc:
            print(f"shems-rms: error: {exc}", file=sys.stderr)
            return 2
        for w in evaluations[-1].warnings:
            print(f"shems-rms: warning: {w}", file=sys.stderr)
    marked = [e for e in evaluations if not e.run.clean]
    for e in marked:
        print(
            f"shems-rms: {'error' if args.strict else 'warning'}: {e.path}: {e.law} run marked: "
            f"{'; '.join(e.run.marks)}",
            file=sys.stderr,
        )
    if args.strict and marked:
        print("shems-rms: error: --strict: marked runs are not evaluated", file=sys.stderr)
        return 2
    rows = [e.row() for e in evaluations]
    decreases = decrease_fields(rows)
    if args.json:
        records = [
            {**row, **d, "diagnostics": None if e.diagnostics is None else e.diagnostics.to_json()}
            for row, d, e in zip(rows, decreases, evaluations)
        ]
        print(json.dumps(_json_ready(records), indent=2, allow_nan=False))
    elif args.csv:
        records = [
            {**row, **d, **{f"diag_{k}": v for k, v in (e.diagnostics.summary() if e.diagnostics else {}).items()}}
            for row, d, e in zip(rows, decreases, evaluations)
        ]
        writer = csv.DictWriter(sys.stdout, fieldnames=list(dict.fromkeys(k for r in records for k in r)))
        writer.writeheader()
        writer.writerows(records)
    else:
        print(table(rows))
    if args.diagnostics and not args.json:
        for e in evaluations:
            print(
                f"\nLaw diagnostics, {e.path}:\n"
                + (e.diagnostics.text() if e.diagnostics else "  none (see the warnings)"),
                file=sys.stdout if not args.csv else sys.stderr,
            )
    if args.plot:
        return write_figures(
            "shems-rms", ".plots", args.plot, lambda plots: plots.write_plots(evaluations, args.plot, args.window)
        )
    return 0


if __name__ == "__main__":
    from shems_msgs_py.commands import guarded

    sys.exit(guarded("shems-rms", main))
