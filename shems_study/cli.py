"""``shems-study``: sweeps over driving conditions and law settings (vectorized, on all cores or a Dask
cluster), their summary in the paper's layout and plots, and law tuning.

Commands:
  run      run a study (a YAML file and/or --grid/--laws/--seeds) into DIR/results.csv + DIR/study.json
  summary  print the summary (and --plot) of a finished or interrupted study directory
  tune     tune a law's float settings on training seeds, report them on held-out test seeds
  calibrate  fit the declared uncertain car (shems_plant/plausible.yaml) to published figures (the paper's
           Table 1 row), predict the held-out Table 2 row, the spread over many fits and the largest decrease

Exit status: 0 done, 1 a case failed or the system failed to take the output (a full disk), 2 invalid
specification, command line, study folder, output path or cluster (``--scheduler``: nothing listening, no
Dask answer within 10 s, no worker within 30 s; nothing runs), 130 interrupted (the finished rows are
kept; ``--resume`` completes the study).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from shems_analysis.report import ROTATIONAL_WEIGHTINGS
from shems_msgs_py.files import special_kind
from shems_msgs_py.values import show

from .engine import METRIC_COLUMNS
from .execute import ExecutionError, connect, local_workers, positive_int, run_study, worker_count
from .results import (
    RESULTS_FILE,
    STUDY_FILE,
    ResultsWriter,
    columns,
    finalize,
    prepare_resume,
    read_results,
    read_study,
    row_of,
    study_info,
    write_study,
)
from .spec import SpecError, StudySpec, expand, from_mapping, load_spec, parse_axis, parse_laws, parse_seeds
from .summary import summary

PROG = "shems-study"


class UsageError(SpecError):
    """A command-line value that is not a study key (exit 2 like a bad spec)."""


def _scenario_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--duration", type=float, metavar="S", help="simulated seconds per case (simulation.duration)")
    p.add_argument("--params", metavar="FILE", help="YAML over the shipped vehicle/scenario defaults (as shems-sim)")
    p.add_argument("--quiet", action="store_true", help="no progress output")


def _execution_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--workers",
        type=worker_count,
        default=None,
        metavar="N",
        help="local worker processes, at most 4 per core (default: every core of this machine; 1 runs in this process)",
    )
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask distributed scheduler instead")
    p.add_argument(
        "--chunk-size",
        type=positive_int,
        metavar="N",
        help="cases per task (default: at most 48, fewer so that every worker gets work)",
    )


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description=__doc__.split(":", 1)[1].split("Commands:")[0].strip(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Commands:" + __doc__.split("Commands:", 1)[1],
    )
    sub = p.add_subparsers(dest="command", required=True)

    run = sub.add_parser(
        "run",
        help="run a study",
        description="Run a study: the full grid of the axes x laws x "
        "seeds plus the study file's explicit cases; one results row per case.",
    )
    run.add_argument("spec", nargs="?", metavar="SPEC.yaml", help="study file (grid, cases, laws, seeds, base, params)")
    run.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2,...",
        help="an axis: a dotted parameter of defaults.yaml (road.speed_kmh=40,60) or a law setting "
        "(law.z_scale=1e-3,2e-3; applies to the laws that have it); repeat for a grid",
    )
    run.add_argument("--laws", metavar="L1,L2", help="laws (default passive,fuzzy3,fuzzy9)")
    run.add_argument("--seeds", metavar="SEEDS", help="road seeds, e.g. 1-8 or 1,3,5 (default 1)")
    run.add_argument("--out", required=True, metavar="DIR", help="study directory (results.csv, study.json, plots/)")
    run.add_argument(
        "--resume",
        action="store_true",
        help="run only the cases not yet in DIR/results.csv (the study is DIR/study.json's if none given)",
    )
    run.add_argument("--plot", action="store_true", help="write PNG figures to DIR/plots/")
    run.add_argument("--keep-logs", action="store_true", help="write each case's MCAP log to DIR/logs/<case_id>.mcap")
    run.add_argument(
        "--rotational-weighting",
        choices=ROTATIONAL_WEIGHTINGS,
        default="We",
        help="weighting of the pitch and roll figures: ISO 2631-1 We (default) or none (unweighted accelerations)",
    )
    _scenario_options(run)
    _execution_options(run)

    show = sub.add_parser("summary", help="summary of a study directory")
    show.add_argument("out", metavar="DIR")
    show.add_argument("--plot", action="store_true", help="write PNG figures to DIR/plots/")

    from .tune import add_arguments

    tune = sub.add_parser(
        "tune",
        help="tune a law's settings",
        description="Tune a law's float settings "
        "with scipy's differential evolution on training seeds; report on test seeds.",
    )
    add_arguments(tune)
    _scenario_options(tune)

    from . import calibrate

    fit = sub.add_parser(
        "calibrate",
        help="fit the declared uncertain parameters to published figures",
        description="Fit the parameters of shems_plant/plausible.yaml so that a law's figures match targets "
        "(default: the paper's Table 1 row), check every fit in the time domain on held-out seeds, and report "
        "the Table 2 prediction, its spread over the good fits and the largest decrease in the box.",
    )
    calibrate.add_arguments(fit)
    return p


def _spec_of(args: argparse.Namespace) -> StudySpec | None:
    """The study from the file and the command-line axes; None when neither gives anything."""
    given = args.spec or args.grid or args.laws or args.seeds or args.duration is not None or args.params
    if not given:
        return None
    spec = load_spec(args.spec) if args.spec else StudySpec()
    grid = dict(spec.grid)
    for text in args.grid:
        key, values = parse_axis(text)
        grid[key] = tuple(values)
    base = dict(spec.base)
    if args.duration is not None:
        base["simulation.duration"] = args.duration
    return StudySpec(
        grid,
        spec.cases,
        parse_laws(args.laws) if args.laws else spec.laws,
        parse_seeds(args.seeds) if args.seeds else spec.seeds,
        base,
        args.params or spec.params_file,
    )


def _run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    results, record = out / RESULTS_FILE, out / STUDY_FILE
    spec = _spec_of(args)
    if spec is None:
        if not args.resume:
            raise UsageError("SPEC.yaml: give a study file or --grid/--laws/--seeds (or --resume an existing --out)")
        spec = from_mapping(read_study(record)["spec"], str(record))
    elif args.resume and record.exists() and read_study(record)["spec"] != spec.to_dict():
        raise SpecError(
            f"{record}: --resume with another study than the one in {out}; give the same study "
            "(or none, to take it from study.json) or another --out"
        )
    if args.resume and record.exists():
        before = read_study(record).get("executor", {}).get("rotational_weighting", "We")
        if before != args.rotational_weighting:
            raise UsageError(
                f"--rotational-weighting: {record} was run with {before}; resume it with the same weighting"
            )
    cases = expand(spec)
    header = columns(spec.axes, METRIC_COLUMNS)
    kind = special_kind(results)
    if kind:  # a FIFO there would hold the appending writer forever
        raise SpecError(f"{results}: not a regular file but {kind}; a study writes its results there")
    if not args.resume and results.exists() and results.stat().st_size > 0:
        raise SpecError(f"{results}: exists; --resume to complete that study, or choose another --out")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SpecError(f"--out: cannot create {out} ({exc.strerror})") from None
    done = prepare_resume(results, header) if args.resume else set()
    foreign = done - {c.case_id for c in cases}
    if foreign:  # (a study.json edited since: its rows cannot be this study's)
        raise SpecError(
            f"{results}: holds rows of cases that are not in the study ({len(foreign)}, the first: "
            f"{show(min(foreign))}); resume with the study that wrote them, or choose another --out"
        )
    todo = [c for c in cases if c.case_id not in done]
    client = connect(args.scheduler) if args.scheduler and todo else None  # before anything is written
    started = time.time()
    executor: dict[str, Any] = {"kind": "dask" if args.scheduler else "local", "scheduler": args.scheduler}
    executor["rotational_weighting"] = args.rotational_weighting
    write_study(record, study_info(spec.to_dict(), len(cases), executor, started, None, len(done)))
    writer = ResultsWriter(results, header, done)
    print(f"{PROG}: {len(cases)} cases ({len(done)} done before), {len(todo)} to run -> {results}", file=sys.stderr)

    def on_rows(chunk, rows) -> None:
        writer.write([row_of(case, row, METRIC_COLUMNS) for case, row in zip(chunk, rows)])

    status = 0
    try:
        if todo:
            executor = {"rotational_weighting": args.rotational_weighting} | run_study(
                todo,
                on_rows,
                workers=args.workers or local_workers(),
                client=client,
                chunk=args.chunk_size,
                keep_logs=str(out / "logs") if args.keep_logs else None,
                quiet=args.quiet,
                rotational=args.rotational_weighting,
            )
    except KeyboardInterrupt:
        status = 130
        print(
            f"\n{PROG}: interrupted: {len(writer.written)} of {len(cases)} cases are in {results}; "
            f"complete them with: {PROG} run --resume --out {out}",
            file=sys.stderr,
        )
    except ExecutionError as exc:
        status = 1
        print(f"{PROG}: error: {exc}", file=sys.stderr)
    finally:
        writer.close()
    complete = len(writer.written) == len(cases)
    if complete:
        finalize(results, [c.case_id for c in cases])
    write_study(record, study_info(spec.to_dict(), len(cases), executor, started, time.time(), len(writer.written)))
    if status == 0:
        _show(out, args.plot)
    return status


def _show(out: Path, plot: bool) -> int:
    results = out / RESULTS_FILE
    if not results.exists():
        raise SpecError(f"{results}: no results in {out}")
    header, rows = read_results(results)
    metrics = [c for c in header if c in METRIC_COLUMNS]
    print(summary(header, rows, metrics))
    if plot:
        from .plots import plot_study

        for path in plot_study(header, rows, metrics, out / "plots"):
            print(f"  figure: {path}", file=sys.stderr)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        if args.command == "run":
            return _run(args)
        if args.command == "summary":
            return _show(Path(args.out), args.plot)
        if args.command == "calibrate":
            from .calibrate import run_calibrate

            return run_calibrate(args)
        from .tune import run_tune

        return run_tune(args)
    except SpecError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    from shems_msgs_py.commands import guarded

    sys.exit(guarded("shems-study", main))
