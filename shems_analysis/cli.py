"""``shems-rms``: replay MCAP logs and print the ISO 2631-1 ride-comfort figures (the paper's Table 3)."""

from __future__ import annotations

import argparse
import csv
import json
import sys
from typing import Sequence

from shems_msgs_py.log import LogError

from .report import SIGNALS, Evaluation, ReportError, decrease_percent, evaluate

_LABELS = {"passive": "PHEMs (passive)", "fuzzy3": "SHEMs (Table 1)", "fuzzy9": "improved SHEMs (Table 2)"}


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="shems-rms", description=__doc__.split(":", 1)[1].strip())
    p.add_argument("logs", nargs="+", metavar="LOG.mcap", help="one or more logs; the first is the reference")
    p.add_argument("--skip", type=float, default=0.0, metavar="S", help="start-up seconds not evaluated (default 0)")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="JSON records")
    out.add_argument("--csv", action="store_true", help="CSV records")
    p.add_argument("--plot", metavar="DIR", help="write PNG figures (time histories, bars, weighted PSDs)")
    return p


def table(evaluations: list[Evaluation]) -> str:
    """The Table 3 layout: one row per log, then the decrease of each against the first in %."""
    rows = [e.row() for e in evaluations]
    names = [name for name, *_ in SIGNALS] + ["a_v"]
    widths = (13, 17, 19, 7)
    head = f"{'law':28s} {'a_wb (m/s^2)':>13s} {'a_wphi (rad/s^2)':>17s} {'a_wtheta (rad/s^2)':>19s} {'a_v':>7s}"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{_LABELS.get(r['law'], r['law']):28s} " + " ".join(f"{r[n]:{w}.4f}" for n, w in zip(names, widths)))
    ref = rows[0]
    for r in rows[1:]:
        label = "decrease (%)" if len(rows) == 2 else f"decrease {r['law']} (%)"
        lines.append(f"{label:28s} " + " ".join(f"{decrease_percent(ref[n], r[n]):{w}.2f}" for n, w in zip(names, widths)))
    lines.append(f"(ISO 2631-1 Wk / We weighted r.m.s., decrease against {ref['law']}; class {ref['road_class']} road, "
                 f"{ref['speed_kmh']} km/h, {ref['rpm']} rpm, {ref['duration_s']} s; comfort of {ref['law']} (a_v): {ref['comfort']})")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    evaluations = []
    for path in args.logs:
        try:
            evaluations.append(evaluate(path, args.skip))
        except (LogError, ReportError) as exc:
            print(f"shems-rms: error: {exc}", file=sys.stderr)
            return 2
        for w in evaluations[-1].warnings:
            print(f"shems-rms: warning: {w}", file=sys.stderr)
    rows = [e.row() for e in evaluations]
    if args.json:
        print(json.dumps(rows, indent=2))
    elif args.csv:
        writer = csv.DictWriter(sys.stdout, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    else:
        print(table(evaluations))
    if args.plot:
        try:
            from .plots import write_plots
        except ImportError as exc:
            print(f"shems-rms: error: --plot needs matplotlib (pip install 'shems[plot]'): {exc}", file=sys.stderr)
            return 2
        try:
            written = write_plots(evaluations, args.plot)
        except OSError as exc:
            print(f"shems-rms: error: cannot write the plots to {args.plot}: {exc}", file=sys.stderr)
            return 2
        for path in written:
            print(f"shems-rms: wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
