"""``shems-report``: run the findings report's studies, compute its numbers, draw its figures and write
``FINDINGS.md``, ``findings.json``, ``study.csv`` and the figures into the output directory."""

from __future__ import annotations

import argparse
import csv
import io
import json
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from shems_analysis.report import ReportError
from shems_controller.laws import LawError
from shems_msgs_py.files import write_atomic
from shems_plant.params import ParameterError, VehicleParameters, load
from shems_plant.plant import DivergenceError
from shems_sim.cli import EXIT_DIVERGED

from .config import ReportConfig
from .figures import write_figures
from .numbers import compute
from .runs import check_runs
from .sections import SECTIONS, name
from .sections.main_finding import main_finding
from .sections.summary import summary
from .text import markdown


def source_commit() -> str:
    """The git commit of the code that computes the report (``git describe --always --dirty``), "unknown"
    outside a git checkout."""
    try:
        run = subprocess.run(
            ["git", "describe", "--always", "--dirty"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return run.stdout.strip() if run.returncode == 0 and run.stdout.strip() else "unknown"


def write_report(out: Path, params: VehicleParameters, config: ReportConfig, quick: bool) -> dict[str, Any]:
    """Compute, write FINDINGS.md, findings.json, study.csv and the figures into ``out``; the numbers.

    FINDINGS.md is written from findings.json as read back, so the file's numbers give its text exactly."""
    start = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    numbers, inputs = compute(params, config, out)
    for section in SECTIONS:
        if hasattr(section, "compute"):
            numbers[name(section)] = section.compute(inputs)
    numbers["quick"] = quick
    numbers["generated"] = {"date": time.strftime("%Y-%m-%d", time.gmtime()), "commit": source_commit()}
    numbers["main_finding"] = main_finding(numbers)
    numbers["summary"] = summary(numbers)
    numbers["figures"] = [p.name for p in write_figures(out, numbers, inputs)]
    numbers["wall_time_s"] = time.perf_counter() - start
    table = io.StringIO(newline="")
    writer = csv.DictWriter(table, fieldnames=list(inputs.rows[0]))
    writer.writeheader()
    writer.writerows(inputs.rows)
    text = json.dumps(numbers, indent=1, default=float) + "\n"
    # each file whole or not at all, FINDINGS.md last: a full disk leaves no report that looks complete
    write_atomic(out / "study.csv", table.getvalue())
    write_atomic(out / "findings.json", text)
    write_atomic(out / "FINDINGS.md", markdown(json.loads(text)))
    return numbers


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="shems-report",
        description="Write the findings report FINDINGS.md "
        "(default runs, spectral prediction, bands, law diagnostics, study) with its figures.",
    )
    p.add_argument("--out", default="runs/findings", help="output directory (default: runs/findings)")
    p.add_argument("--params", metavar="FILE", help="YAML overriding the shipped vehicle/scenario defaults")
    p.add_argument("--quick", action="store_true", help="short version: 1 s runs, 2 seeds, 2 study conditions")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        params = load(args.params)
    except (ParameterError, OSError) as exc:
        print(f"shems-report: error: --params: {exc}", file=sys.stderr)
        return 2
    config = ReportConfig.quick() if args.quick else ReportConfig.full()
    try:
        check_runs(params, config)
    except ParameterError as exc:
        print(f"shems-report: error: --params: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"shems-report: error: --out: cannot create the output directory: {exc}", file=sys.stderr)
        return 2
    try:
        numbers = write_report(out, params, config, args.quick)
    except DivergenceError as exc:  # as shems-sim's exit 3: the parameters make a run unstable
        print(f"shems-report: error: a run of the report diverged: {exc}", file=sys.stderr)
        return EXIT_DIVERGED
    except (ReportError, ParameterError, LawError) as exc:
        print(f"shems-report: error: these parameters give no report: {exc}", file=sys.stderr)
        return 2
    print(numbers["main_finding"])
    print(
        f"shems-report: wrote {out / 'FINDINGS.md'} ({len(numbers['figures'])} figures) in "
        f"{numbers['wall_time_s']:.0f} s",
        file=sys.stderr,
    )
    return 0
