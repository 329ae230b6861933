"""``shems-study tune``: a law's float settings tuned on training seeds, reported on held-out test seeds.

The objective is the mean over the training cases (each training seed on each condition of ``--grid``,
default the single scenario of the parameters) of one metric column (``a_wb``) or a weighted sum of
metric columns (``a_wb+0.5*a_wphi``), plus a penalty for each ``--limit METRIC=PCT`` that a member breaks:
on every training condition the mean paired change of METRIC against passive over the training seeds
(``100 (law - passive) / passive`` per seed, the sign of a goal: positive is worse) may be at most PCT %;
each % beyond it on a condition adds passive's objective on the training cases (:data:`PENALTY_PER_PERCENT`
times it), so a member that keeps every limit beats one that breaks any by more than a few hundredths of a
%. ``scipy.optimize.differential_evolution`` minimizes it with
``vectorized=True``: each generation's population x training cases is ONE
:func:`~shems_study.engine.run_cases` batch (the engine stacks one law with differing float settings in
one evaluation). The optimizer has a fixed seed, so a run is reproducible; it is not polished (a
polish evaluates one point at a time and would refine the training seeds' noise, not the law).
A tuning in stages: ``--settings FILE`` (an earlier stage's tuned.yaml) holds the settings it does not vary
at that file's values, and its tuned.yaml holds them with the varied best.

Reported: the best settings, their training objective (re-evaluated), and their metrics on the test
seeds (disjoint from the training seeds) against passive and the default fuzzy3 and fuzzy9 on the
same test cases. Written: ``DIR/tuned.yaml`` (a top-level ``law:`` mapping ``{name: ..., SETTING: ...}``
for ``shems-sim --params``), ``DIR/tuned_ros.yaml`` (the controller node's ``--params-file``) and
``DIR/tune.json`` (everything: settings, objective per generation, train and test rows).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy.optimize import differential_evolution

from shems_controller.laws import LawError, law_settings
from shems_msgs_py.files import write_atomic
from shems_msgs_py.run_info import versions
from shems_msgs_py.values import show
from shems_plant.params import INT_MAX, ParameterError, read_yaml
from shems_plant.plausibility import MEMORY_LIMIT

from .engine import BATCH_SIZE, METRIC_COLUMNS, Case, make_case_law, run_cases
from .spec import (
    LAW_COLUMN,
    LAW_PREFIX,
    MAX_CASES,
    SpecError,
    StudyCase,
    StudySpec,
    case_id,
    expand,
    parse_axis,
    parse_laws,
    parse_seeds,
)
from .summary import condition_table, conditions, metric_column

#: Label of the tuned law's rows in the test report.
TUNED_SUFFIX = " (tuned)"


@dataclass(frozen=True)
class Variable:
    """One tuned setting and its search interval."""

    name: str  #: setting name (without ``law.``)
    lo: float
    hi: float


def parse_vary(text: str, law: str, c_semi_min: float, c_semi_max: float) -> Variable:
    """``law.NAME=LO:HI`` -> Variable; SpecError naming the key unless NAME is a float setting of ``law``
    and LO < HI lie within its range (``c_min`` / ``c_max`` within the vehicle's c_semi range)."""
    key, sep, interval = text.partition("=")
    key = key.strip()
    if not sep or not key.startswith(LAW_PREFIX):
        raise SpecError(f"{key or text}: expected --vary law.NAME=LO:HI (e.g. law.z_scale=2e-4:5e-3)")
    name = key[len(LAW_PREFIX) :]
    settings = {s.name: s for s in law_settings(law)}
    if name not in settings:
        raise SpecError(f"{key}: {law} has no setting {name!r} (settings: {', '.join(settings)})")
    setting = settings[name]
    if setting.kind is not float:
        raise SpecError(f"{key}: {law}'s {name} is a {setting.kind.__name__} setting; only float settings are tuned")
    lo_text, colon, hi_text = interval.partition(":")
    try:
        lo, hi = float(lo_text), float(hi_text)
    except ValueError:
        raise SpecError(f"{key}: expected LO:HI numbers, got {interval!r}") from None
    if not colon or not (np.isfinite(lo) and np.isfinite(hi)) or lo >= hi:
        raise SpecError(f"{key}: expected finite LO:HI with LO < HI, got {interval!r}")
    for value in (lo, hi):
        try:
            setting.check(law, value)
        except LawError as exc:
            raise SpecError(f"{key}: {exc}") from None
    if name in ("c_min", "c_max") and (lo < c_semi_min or hi > c_semi_max):
        raise SpecError(
            f"{key}: {lo}:{hi} outside the vehicle's damping range mounts.c_semi_min..c_semi_max = "
            f"{c_semi_min}..{c_semi_max} N s/m"
        )
    return Variable(name, lo, hi)


#: A weight of the objective: a decimal number (``0.5``, ``2``, ``1e-3``; no sign: every metric is lower-is-better,
#: so a negative weight would reward discomfort).
_WEIGHT = r"(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?"
#: One term: ``METRIC`` or ``WEIGHT*METRIC``, spaces allowed around the ``*`` (only spaces: the objective is
#: quoted in a comment line of tuned.yaml).
_TERM = re.compile(rf" *(?:({_WEIGHT}) *\* *)?([A-Za-z_][A-Za-z0-9_]*) *")


def parse_objective(text: str) -> list[tuple[float, str]]:
    """``a_wb`` or ``a_wb + 0.5*a_wphi`` -> [(weight, metric column)].

    Grammar: ``TERM ('+' TERM)*``, ``TERM := [WEIGHT '*'] METRIC``, WEIGHT a decimal number, finite and > 0,
    METRIC a metric name or column. SpecError naming the character where the text departs from the grammar,
    a weight that is not finite and > 0, or an unknown metric.
    """
    terms = []
    pos = 0
    while True:
        match = _TERM.match(text, pos)
        if not match:
            raise SpecError(
                f"--objective: expected METRIC or WEIGHT*METRIC at character {pos + 1} of {show(text)} "
                "(e.g. a_wb+0.5*a_wphi)"
            )
        weight = float(match.group(1)) if match.group(1) else 1.0
        if not (math.isfinite(weight) and weight > 0):
            raise SpecError(f"--objective: the weight {show(match.group(1))} is not a finite number > 0")
        try:
            column = metric_column(match.group(2), METRIC_COLUMNS)
        except KeyError:
            raise SpecError(
                f"--objective: unknown metric {show(match.group(2))} (metrics: {', '.join(METRIC_COLUMNS)})"
            ) from None
        terms.append((weight, column))
        pos = match.end()
        if pos == len(text):
            return terms
        if text[pos] != "+":
            raise SpecError(f"--objective: expected + or the end at character {pos + 1} of {show(text)}")
        pos += 1


def objective_of(rows: Sequence[dict], terms: Sequence[tuple[float, str]]) -> np.ndarray:
    """The objective of each row."""
    return np.array([sum(w * r[c] for w, c in terms) for r in rows])


#: Penalty of a broken ``--limit``: this many times passive's objective per % beyond the limit on a condition.
PENALTY_PER_PERCENT = 1.0


def parse_limit(text: str) -> tuple[str, float]:
    """``a_wphi=1`` -> (metric column, the largest allowed change against passive, %); SpecError unless
    METRIC is a metric and PCT a finite number."""
    name, sep, value = text.partition("=")
    try:
        column = metric_column(name.strip(), METRIC_COLUMNS)
    except KeyError:
        raise SpecError(
            f"--limit: unknown metric {show(name.strip())} in {show(text)} (metrics: {', '.join(METRIC_COLUMNS)})"
        ) from None
    try:
        percent = float(value)
    except ValueError:
        percent = math.nan
    if not sep or not math.isfinite(percent):
        raise SpecError(f"--limit: expected METRIC=PCT with PCT a finite number of %, got {show(text)}")
    return column, percent


def condition_changes(
    rows: Sequence[dict], reference: Sequence[dict], train: Sequence[StudyCase], column: str
) -> np.ndarray:
    """Mean paired change (%) of ``column`` against ``reference`` (the same cases run with passive) over the
    seeds of each training condition, for each member: (members, conditions), rows member by member."""
    keys = [tuple(c.case.labels.items()) for c in train]
    groups = [np.array([i for i, k in enumerate(keys) if k == key]) for key in dict.fromkeys(keys)]
    law = np.array([r[column] for r in rows]).reshape(-1, len(train))
    passive = np.array([r[column] for r in reference])
    change = 100.0 * (law / passive - 1.0)
    return np.stack([change[:, g].mean(axis=1) for g in groups], axis=1)


class Problem:
    """The training cases and the objective; evaluates a population in one engine batch."""

    def __init__(
        self,
        law: str,
        variables: Sequence[Variable],
        train: Sequence[StudyCase],
        terms: Sequence[tuple[float, str]],
        limits: Sequence[tuple[str, float]] = (),
    ) -> None:
        self.law, self.variables, self.train, self.terms = law, list(variables), list(train), list(terms)
        self.limits = list(limits)
        self.history: list[dict[str, Any]] = []
        self.reference: list[dict] = []  # passive on the training cases, for the limits
        self.penalty_scale = 0.0
        if self.limits:
            cases = [replace(c.case, law="passive", law_settings={}, name="") for c in self.train]
            self.reference = run_cases(cases, batch_size=max(BATCH_SIZE, min(len(cases), MAX_TUNE_BATCH)))
            self.penalty_scale = PENALTY_PER_PERCENT * float(objective_of(self.reference, self.terms).mean())

    def worst_changes(self, rows: Sequence[dict]) -> np.ndarray:
        """Each member's largest condition change (%) against passive of each limited metric: (members, limits)."""
        return np.stack(
            [condition_changes(rows, self.reference, self.train, column).max(axis=1) for column, _ in self.limits],
            axis=1,
        )

    def penalty(self, rows: Sequence[dict]) -> np.ndarray:
        """Each member's penalty for the limits it breaks (0 if none)."""
        excess = [
            np.clip(condition_changes(rows, self.reference, self.train, column) - percent, 0.0, None).sum(axis=1)
            for column, percent in self.limits
        ]
        return self.penalty_scale * np.sum(excess, axis=0)

    def cases(self, x: np.ndarray) -> list[Case]:
        """Training cases of each column of ``x`` (D, S), member by member."""
        out = []
        for member in x.T:
            chosen = {v.name: float(value) for v, value in zip(self.variables, member)}
            for c in self.train:
                out.append(replace(c.case, law_settings={**c.case.law_settings, **chosen}, name=""))
        return out

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Objective of each member of the population ``x`` (D, S) -> (S,), one run_cases batch."""
        x = np.atleast_2d(np.asarray(x, dtype=float).T).T  # (D,) -> (D, 1)
        cases = self.cases(x)
        rows = run_cases(cases, batch_size=max(BATCH_SIZE, min(len(cases), MAX_TUNE_BATCH)))
        values = objective_of(rows, self.terms).reshape(x.shape[1], len(self.train)).mean(axis=1)
        if self.limits:
            values = values + self.penalty(rows)
        best = int(np.argmin(values))
        entry = {
            "members": x.shape[1],
            "best": float(values[best]),
            "best_settings": dict(zip((v.name for v in self.variables), map(float, x[:, best]))),
        }
        if self.limits:
            worst = self.worst_changes(rows)[best]
            entry["best_worst_change_pct"] = {column: float(w) for (column, _), w in zip(self.limits, worst)}
        self.history.append(entry)
        return values


#: Most case runs of one tuning, (generations + 1) x population members x training cases: ten studies at their
#: case limit (MAX_CASES), about a CPU day at 0.1 CPU s per 10 s case; more is a mistyped --popsize or
#: --maxiter, refused before scipy allocates the population.
MAX_TUNE_CASES = 10 * MAX_CASES
#: Most cases advanced together in one evaluation (a generation is split beyond it): ~1.2 MB each
#: (shems_study.engine), so a batch stays within the memory limit of a run (plausibility.MEMORY_LIMIT).
MAX_TUNE_BATCH = MEMORY_LIMIT // 1_200_000


def _count(minimum: int) -> Callable[[str], int]:
    """An argparse ``type``: an integer in [minimum, 2^63 - 1] (an int64, as a ROS parameter or seed)."""

    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = minimum - 1
        if not minimum <= value <= INT_MAX:
            raise argparse.ArgumentTypeError(f"expected an integer in [{minimum}, 2^63 - 1], got {show(text)}")
        return value

    return convert


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The tune command's own options."""
    p.add_argument("--law", required=True, help="law to tune (e.g. fuzzy9)")
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        required=True,
        metavar="law.NAME=LO:HI",
        help="a float setting and its search interval; repeat for each",
    )
    p.add_argument(
        "--objective",
        default="a_wb",
        help="metric column or weighted sum, e.g. a_wb or "
        "a_wb+0.4*a_wphi+0.63*a_wtheta (default a_wb); the mean over the training cases is minimized",
    )
    p.add_argument(
        "--limit",
        action="append",
        default=[],
        metavar="METRIC=PCT",
        help="keep METRIC within PCT %% of passive on every training condition (the mean paired change over the "
        "training seeds); a member beyond it is penalized by passive's objective per %%; repeat for each",
    )
    p.add_argument("--train-seeds", default="1-4", metavar="SEEDS", help="training road seeds (default 1-4)")
    p.add_argument("--test-seeds", default="5-12", metavar="SEEDS", help="held-out test seeds (default 5-12)")
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2",
        help="conditions of the training and test cases (vehicle parameters only)",
    )
    p.add_argument(
        "--maxiter", type=_count(1), default=20, help="generations of differential evolution, >= 1 (default 20)"
    )
    p.add_argument(
        "--popsize",
        type=_count(1),
        default=10,
        help="population per tuned setting, as scipy's popsize, >= 1 (default 10); generations x members x "
        f"training cases at most {MAX_TUNE_CASES}",
    )
    p.add_argument("--optimizer-seed", type=_count(0), default=1, help="seed of the optimizer, >= 0 (default 1)")
    p.add_argument(
        "--settings",
        metavar="FILE",
        help="a tuned.yaml of an earlier tuning of the same law (a top-level law: mapping): its settings that "
        "are not varied are held at its values (a tuning in stages); the varied ones are searched",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="directory for tuned.yaml, tuned_ros.yaml, tune.json")


def load_settings(path: str, law: str, varied: Sequence[str]) -> dict[str, Any]:
    """The settings of ``law`` in the tuned.yaml ``path`` that are not ``varied`` (held fixed in a second stage);
    SpecError naming --settings for an unreadable file (read with the parameter files' checks: size, FIFO, UTF-8,
    depth, aliases, duplicate keys), another law or an unknown or invalid setting."""
    try:
        document = read_yaml(path)
    except ParameterError as exc:
        raise SpecError(f"--settings: {exc}") from None
    section = document.get("law") if isinstance(document, dict) else None
    if not isinstance(document, dict) or set(document) != {"law"} or not isinstance(section, dict):
        raise SpecError(f"--settings: {path} must hold only a law: mapping (as a tuned.yaml)")
    if section.get("name") != law:
        raise SpecError(f"--settings: {path} is a {show(section.get('name'))} law, not {law}")
    applicable = {s.name: s for s in law_settings(law)}
    fixed = {}
    for name, value in section.items():
        if name == "name" or name in varied:
            continue
        if name not in applicable:
            raise SpecError(f"--settings: {law} has no setting {name!r} ({path})")
        try:
            applicable[name].check(law, value)
        except LawError as exc:
            raise SpecError(f"--settings: {name}: {exc} ({path})") from None
        fixed[name] = value
    return fixed


def _cases(law: str, grid: dict, seeds: tuple[int, ...], base: dict, params: str | None) -> list[StudyCase]:
    return expand(StudySpec(grid, (), (law,), seeds, base, params))


def run_tune(args: argparse.Namespace) -> int:
    """The tune command (SpecError for invalid arguments, exit 2)."""
    law = parse_laws([args.law], "--law")[0]
    train_seeds = parse_seeds(args.train_seeds, "--train-seeds")
    test_seeds = parse_seeds(args.test_seeds, "--test-seeds")
    shared = sorted(set(train_seeds) & set(test_seeds))
    if shared:
        raise SpecError(f"--test-seeds: must be disjoint from --train-seeds (both have {shared})")
    grid: dict[str, tuple] = {}
    for text in args.grid:
        key, values = parse_axis(text)
        if key.startswith(LAW_PREFIX):
            raise SpecError(f"{key}: tune varies law settings with --vary, not --grid")
        grid[key] = tuple(values)
    base = {"simulation.duration": args.duration} if args.duration is not None else {}
    train = _cases(law, grid, train_seeds, base, args.params)
    mounts = train[0].case.params.mounts
    variables = [parse_vary(text, law, mounts.c_semi_min, mounts.c_semi_max) for text in args.vary]
    fixed = load_settings(args.settings, law, [v.name for v in variables]) if args.settings else {}
    train = [_with_settings(c, fixed) for c in train]
    members = max(5, args.popsize * len(variables))  # scipy's population: popsize x settings, at least 5
    runs = (args.maxiter + 1) * members * len(train)
    if runs > MAX_TUNE_CASES:
        raise SpecError(
            f"--popsize, --maxiter: {args.maxiter + 1} generations x {members} members x {len(train)} training "
            f"cases is {runs} case runs, above the limit of {MAX_TUNE_CASES} for a tuning"
        )
    names = [v.name for v in variables]
    if len(set(names)) != len(names):
        raise SpecError(f"--vary: law.{next(n for n in names if names.count(n) > 1)} is given twice")
    for corner in ("lo", "hi"):  # settings valid alone may not be together (c_constant outside [c_min, c_max])
        try:
            make_case_law(
                replace(
                    train[0].case,
                    law_settings={**train[0].case.law_settings, **{v.name: getattr(v, corner) for v in variables}},
                )
            )
        except LawError as exc:
            raise SpecError(f"--vary: the {corner} corner of the intervals is not a valid {law} law: {exc}") from None
    terms = parse_objective(args.objective)
    limits = [parse_limit(text) for text in args.limit]
    limited = [column for column, _ in limits]
    if len(set(limited)) != len(limited):
        raise SpecError(f"--limit: {next(c for c in limited if limited.count(c) > 1)} is limited twice")
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SpecError(f"--out: cannot create {out} ({exc.strerror})") from None

    problem = Problem(law, variables, train, terms, limits)
    started = time.perf_counter()

    def report(intermediate_result) -> None:  # scipy passes an OptimizeResult to a parameter of this name
        if not args.quiet:
            print(
                f"  generation {len(problem.history) - 1}: best objective {intermediate_result.fun:.6g} "
                f"({time.perf_counter() - started:.0f} s)",
                file=sys.stderr,
            )

    result = differential_evolution(
        problem,
        [(v.lo, v.hi) for v in variables],
        maxiter=args.maxiter,
        popsize=args.popsize,
        rng=args.optimizer_seed,
        vectorized=True,
        updating="deferred",
        polish=False,
        callback=report,
        # tol=0: run every generation. The objective varies by a few % over the settings, so scipy's
        # default stop (population spread <= 1 % of its mean) would end after the first generation.
        tol=0.0,
    )
    best = {v.name: float(x) for v, x in zip(variables, np.atleast_1d(result.x))}
    train_value = float(problem(np.array(list(best.values()))[:, None])[0])
    if not np.isfinite(train_value):  # finite weights and metrics, but their sum may overflow (1e300*a_wb)
        raise SpecError(f"--objective: {show(args.objective)} evaluates to {train_value} at the best settings")

    test = [_with_settings(c, fixed) for c in _cases(law, grid, test_seeds, base, args.params)]
    rows = _test_rows(law, best, test, grid, test_seeds, base, args.params)
    column_names = [metric_column(m, METRIC_COLUMNS) for m in ("a_wb", "a_wphi", "a_wtheta", "a_v")]
    tuned_label = law + TUNED_SUFFIX
    comparisons = [(f"Decrease (%) tuned vs {ref}", ref, tuned_label) for ref in ("passive", "fuzzy3", "fuzzy9")]
    axes = list(grid)
    print(
        f"{law} tuned on seeds {args.train_seeds} ({len(train)} training cases, "
        f"{sum(h['members'] for h in problem.history)} settings evaluated in {len(problem.history)} batches): "
        f"objective {args.objective} = {train_value:.6g}"
    )
    print("  best settings: " + ", ".join(f"{k} = {v:.6g}" for k, v in best.items()))
    worst = problem.history[-1].get("best_worst_change_pct", {})
    for (column, percent), value in zip(limits, worst.values()):
        print(f"  limit {column} <= {percent:+g} % vs passive: largest training change {value:+.3f} %")
    print(f"on the held-out test seeds {args.test_seeds}:")
    for condition, members in conditions(rows, axes):
        print(condition_table(condition, members, column_names, comparisons))
    tuned = {"name": law, **fixed, **best}  # complete: an earlier stage's settings too
    header = (
        f"# {law} tuned by shems-study tune: objective {args.objective} on seeds {' '.join(args.train_seeds.split())}, "
        f"tested on seeds {' '.join(args.test_seeds.split())}\n"  # one comment line whatever the option's spaces
    )
    record = {
        "law": law,
        "vary": [vars(v) for v in variables],
        "objective": args.objective,
        "limits": [{"metric": column, "max_change_pct": percent} for column, percent in limits],
        "penalty_per_percent": PENALTY_PER_PERCENT,
        "train_seeds": list(train_seeds),
        "test_seeds": list(test_seeds),
        "grid": {k: list(v) for k, v in grid.items()},
        "base": base,
        "params": args.params,
        "settings": {"file": args.settings, "fixed": fixed},
        "optimizer": {
            "maxiter": args.maxiter,
            "popsize": args.popsize,
            "seed": args.optimizer_seed,
            "nfev": int(result.nfev),
            "nit": int(result.nit),
            "message": result.message,
        },
        "best": best,
        "train_objective": train_value,
        "history": problem.history,
        "test_rows": rows,
        "versions": versions(),
        "wall_s": round(time.perf_counter() - started, 2),
    }
    try:
        text = json.dumps(record, indent=2, allow_nan=False) + "\n"  # a JSON reader takes no Infinity or NaN
    except ValueError:
        raise SpecError(f"--objective: {show(args.objective)} gives non-finite values; nothing is written") from None
    write_atomic(out / "tuned.yaml", header + yaml.safe_dump({"law": tuned}, sort_keys=False))
    write_atomic(
        out / "tuned_ros.yaml",
        header
        + yaml.safe_dump({"shems_controller": {"ros__parameters": {"law": law, **fixed, **best}}}, sort_keys=False),
    )
    write_atomic(out / "tune.json", text)
    print(
        f"  written: {out / 'tuned.yaml'} (shems-sim --params), {out / 'tuned_ros.yaml'} "
        f"(shems-controller --ros-args --params-file)",
        file=sys.stderr,
    )
    return 0


def _with_settings(case: StudyCase, fixed: dict[str, Any]) -> StudyCase:
    """``case`` with the law settings ``fixed`` (a tuning's held settings), its id that of the settings run."""
    if not fixed:
        return case
    run = replace(case.case, law_settings={**case.case.law_settings, **fixed})
    cid = case_id(run.params, make_case_law(run))
    return StudyCase(cid, replace(run, name=cid))


def _test_rows(
    law: str,
    best: dict[str, float],
    test: Sequence[StudyCase],
    grid: dict,
    seeds: tuple[int, ...],
    base: dict,
    params: str | None,
) -> list[dict[str, Any]]:
    """Rows of the tuned law and of passive, fuzzy3 and fuzzy9 with their defaults on the test cases (one batch)."""
    references = expand(StudySpec(grid, (), ("passive", "fuzzy3", "fuzzy9"), seeds, base, params))
    tuned = [replace(c.case, law_settings={**c.case.law_settings, **best}, name="") for c in test]
    cases = [c.case for c in references] + tuned
    rows = run_cases(cases, batch_size=max(BATCH_SIZE, min(len(cases), MAX_TUNE_BATCH)))
    for row in rows[len(references) :]:
        row[LAW_COLUMN] = law + TUNED_SUFFIX
    return rows
