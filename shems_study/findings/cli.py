"""``shems-report``: run the findings report's studies, compute its numbers, draw its figures and write
``FINDINGS.md``, ``findings.json``, ``study.csv`` and the figures into the output directory."""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from shems_plant.params import ParameterError, VehicleParameters, load

from .config import ReportConfig
from .figures import write_figures
from .numbers import compute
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
    with open(out / "study.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(inputs.rows[0]))
        writer.writeheader()
        writer.writerows(inputs.rows)
    text = json.dumps(numbers, indent=1, default=float) + "\n"
    (out / "findings.json").write_text(text)
    (out / "FINDINGS.md").write_text(markdown(json.loads(text)))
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
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"shems-report: error: --out: cannot create the output directory: {exc}", file=sys.stderr)
        return 2
    numbers = write_report(out, params, config, args.quick)
    print(numbers["main_finding"])
    print(
        f"shems-report: wrote {out / 'FINDINGS.md'} ({len(numbers['figures'])} figures) in "
        f"{numbers['wall_time_s']:.0f} s",
        file=sys.stderr,
    )
    return 0
