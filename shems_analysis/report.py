"""The paper's ride-comfort figures from a log: a_wb (Wk on z_b''), a_wphi and a_wtheta (We on the
pitch and roll accelerations), with the other ISO 2631-1 metrics, the run's state and the law diagnostics.

Only samples that decode, are finite and lie within :data:`BODY_LIMITS` enter the figures. The weighting
filters need the true time base, so samples that are missing or rejected are bridged by linear
interpolation for the filter; their number is reported. The figures then treat the bridged samples as
unknown, not as zero and not as the interpolated values (a straight line has none of the 4-8 Hz content
the weighting stresses):

- r.m.s. and crest factor: over the good samples (the mean square is an average; the gaps are assumed
  to be like the rest);
- VDV, a dose (integral of a_w^4 over the exposure): the good samples' mean fourth power times the whole
  evaluated duration, i.e. their sum scaled by (n_total / n_good)^(1/4), so a gap does not lower it;
- MTVV: 1 s windows on the uniform time base (a window spanning a gap still covers 1 s of time), each
  window's mean square over its good samples; windows less than half good are not evaluated.

The weighting filters start where the plant started: in the stationary state of the run's harmonic excitation
under the reference damping (:func:`filter_start`), recomputed from the run_info's parameters, so that the
figures carry no start-from-rest bias and equal the study engine's (:mod:`shems_analysis.streaming`). A log
that cannot give that state (no ``plant_start``, as in logs of runs that started from rest, or parameters that
do not rebuild the run) is weighted from rest, with a warning.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shems_msgs_py.contract import BODY_ACCEL, DAMPING_CMD, MOUNT_STATE
from shems_msgs_py.log import LogContent, read_log
from shems_msgs_py.run_info import RECORDER_LOSS
from shems_msgs_py.values import finite, show
from shems_plant.params import ParameterError, default_dict, from_dict
from shems_plant.plant import PLANT_START, stationary_body
from shems_plant.plausibility import ENVELOPES, MAX_INTEGRATION_STEPS, check_resources

from .diagnostics import DiagnosticsError, LawDiagnostics, diagnose, pairing_notes
from .iso2631 import UNWEIGHTED, lowest_sample_rate, sos, stationary_zi, weighted
from .metrics import SignalMetrics, combined, comfort_bands, signal_metrics

#: Weightings of the rotational (pitch, roll) figures: ISO 2631-1's We (the default), or none (unweighted).
ROTATIONAL_WEIGHTINGS = ("We", UNWEIGHTED)


def signals(rotational: str = "We") -> tuple[tuple[str, int, str, str], ...]:
    """Body signals evaluated: name, column of BodyAccel.body, weighting, unit; the pitch and roll figures
    with the weighting ``rotational`` (:data:`ROTATIONAL_WEIGHTINGS`; ValueError otherwise).

    Why an option: the paper writes "weighted" for all three figures but its ratios of pitch and roll to
    a_wb (1.51, 1.33) are out of reach with We and plausible car data; unweighted rotational accelerations
    can give them (docs/findings, "Can the paper's Table 3 be reproduced?")."""
    if rotational not in ROTATIONAL_WEIGHTINGS:
        raise ValueError(
            f"rotational weighting: expected one of {', '.join(ROTATIONAL_WEIGHTINGS)}, got {rotational!r}"
        )
    return (("a_wb", 0, "Wk", "m/s^2"), ("a_wphi", 1, rotational, "rad/s^2"), ("a_wtheta", 2, rotational, "rad/s^2"))


#: Body signals evaluated by default: name, column of BodyAccel.body, weighting, unit.
SIGNALS = signals()

#: Physical magnitude limit of the body samples: |z_b''| <= 1000 m/s^2 (about 100 g), |phi''| and
#: |theta''| <= 1000 rad/s^2. A car body on its suspension sees a few m/s^2 on a rough road and some tens
#: of g only in a crash, so a larger value is a corrupt or diverged sample, not a ride event; beyond it the
#: weighting filters' arithmetic (1e308 squared) would also overflow to inf/nan.
BODY_LIMITS = np.array([1000.0, 1000.0, 1000.0])
#: Above this share of bridged (missing or rejected) samples the figures are flagged as approximate.
BRIDGED_WARNING_SHARE = 0.01


class ReportError(RuntimeError):
    """A log that holds nothing to evaluate, or a strict check that fails; the message says why."""


@dataclass
class RunState:
    """How the run ended, from its status messages and sample count.

    Attributes:
        state: 'finished', 'interrupted', 'failed' or 'unfinished' (no final status in the log).
        failsafe_steps: steps on fail-safe damping (no valid command in time).
        marks: one line per reason the run is not a clean, complete run of its law (empty when it is).
        command_ages: of a real-time run, the plant's count of steps per command age (steps between the
            state a command answers and the step it was applied at); empty when the log has none.
    """

    state: str
    failsafe_steps: int
    marks: list[str]
    command_ages: dict[int, int] = field(default_factory=dict)

    @property
    def clean(self) -> bool:
        return not self.marks


@dataclass
class BodySeries:
    """Body accelerations of a log on a uniform time base (one sample per control step).

    ``good`` marks the samples read from the log; the others were missing or rejected and are bridged.
    """

    t: np.ndarray  #: s
    accel: np.ndarray  #: (n, 3) z_b'' (m/s^2), phi'', theta'' (rad/s^2)
    fs: float  #: Hz
    good: np.ndarray  #: (n,) bool
    info: dict[str, Any]
    warnings: list[str] = field(default_factory=list)
    first_step: int = 0  #: control step of the first sample


@dataclass
class Evaluation:
    """Figures of one log."""

    path: str
    info: dict[str, Any]
    metrics: dict[str, SignalMetrics]
    a_v: float
    comfort: list[str]
    warnings: list[str]
    series: BodySeries
    run: RunState
    diagnostics: LawDiagnostics | None = None

    @property
    def law(self) -> str:
        name = self.info.get("law", {}).get("name")
        return name if isinstance(name, str) else "unknown"

    def label(self) -> str:
        """The law's name, with ' *' when the run is marked (interrupted, fail-safe steps, damaged log)."""
        return self.law + ("" if self.run.clean else " *")

    def row(self) -> dict[str, Any]:
        """A flat record (for tables, JSON and CSV); undefined figures are None."""
        p = self.info.get("parameters", {})
        out: dict[str, Any] = {
            "log": self.path,
            "law": self.law,
            "mode": self.info.get("mode", "unknown"),
            "road_class": p.get("road", {}).get("road_class"),
            "track_coherence": p.get("road", {}).get("track_coherence"),
            "speed_kmh": p.get("road", {}).get("speed_kmh"),
            "rpm": p.get("excitation", {}).get("rpm"),
            "duration_s": round(self.series.t.size / self.series.fs, 6),
            "run_state": self.run.state,
            "failsafe_steps": self.run.failsafe_steps,
            "marks": "; ".join(self.run.marks),
            "bridged_samples": int(np.count_nonzero(~self.series.good)),
        }
        for name, m in self.metrics.items():
            out[name] = m.rms
        for name, m in self.metrics.items():
            out[f"{name}_vdv"] = m.vdv
            out[f"{name}_mtvv"] = m.mtvv
            out[f"{name}_crest"] = finite(m.crest_factor)
        out["a_v"] = self.a_v
        out["comfort"] = "; ".join(self.comfort)
        # undefined for a signal that is zero throughout (ratios 0/0): no call for the additional methods
        out["additional_methods"] = any(m.rms > 0 and m.needs_additional_methods for m in self.metrics.values())
        return out


#: Text fields of the run information the reports print: (path of keys, field name).
_TEXT_FIELDS = (
    (("law",), "name"),
    ((), "mode"),
    (("parameters", "road"), "road_class"),
    (("parameters", "road"), "track_coherence"),
)


def checked_run_info(info: dict[str, Any] | None, path: str | Path, problems: list[str]) -> dict[str, Any]:
    """The run information with every field the reports read checked by type and range; a field that fails
    is dropped (read as unknown) with a warning naming it, so no report computes with or prints it.

    Checked: ``law.name``, ``mode``, ``parameters.road.road_class``, ``parameters.road.track_coherence`` are
    strings; every number of
    ``parameters`` with a physical envelope (:data:`shems_plant.plausibility.ENVELOPES`, e.g.
    ``road.speed_kmh``, ``simulation.control_period``) is a finite number inside it; and the run's control
    steps ``simulation.duration / simulation.control_period`` are at most
    :data:`~shems_plant.plausibility.MAX_INTEGRATION_STEPS` (no simulator writes a longer run), so the step
    count derived from them bounds the body samples. Lists (``parameters.mounts.x``/``y``) are checked element-wise.
    """
    out: dict[str, Any] = dict(info or {})
    if isinstance(out.get("law"), dict):
        out["law"] = dict(out["law"])
    out["parameters"] = {k: dict(v) for k, v in out.get("parameters", {}).items()}
    parameters = out["parameters"]

    def drop(holder: dict[str, Any], name: str, where: str, why: str) -> None:
        problems.append(f"{path}: run_info: {where} {why}: ignored")
        del holder[name]

    for keys, name in _TEXT_FIELDS:
        holder: Any = out
        for key in keys:
            holder = holder.get(key, {}) if isinstance(holder, dict) else {}
        if isinstance(holder, dict) and name in holder and not isinstance(holder[name], str):
            drop(holder, name, ".".join((*keys, name)), f"is a {type(holder[name]).__name__}, expected a string")
    defaults = default_dict()
    for group, limits in ENVELOPES.items():
        values = parameters.get(group, {})
        for name, env in limits.items():
            if name not in values:
                continue
            raw = values[name]  # a number, or where the defaults hold a list (mount positions) a list of them
            listed = isinstance(raw, list) and isinstance(defaults[group].get(name), list)
            numbers = [finite(v) for v in raw] if listed else [finite(raw)]
            if not numbers or any(
                v is None or not env.low <= v <= env.high or (env.positive and v <= 0) for v in numbers
            ):
                unit = f" {env.unit}" if env.unit else ""
                drop(
                    values,
                    name,
                    f"parameters.{group}.{name}",
                    f"= {show(values[name])} is not a number in [{env.low:g}, {env.high:g}]{unit}",
                )
    simulation = parameters.get("simulation", {})
    duration, period = simulation.get("duration"), simulation.get("control_period")
    if duration is not None and period is not None and duration / period > MAX_INTEGRATION_STEPS:
        problems.append(
            f"{path}: run_info: parameters.simulation.duration / control_period = {duration:g} s / {period:g} s "
            f"is {duration / period:.3g} steps, above the limit of {MAX_INTEGRATION_STEPS:.0e}: ignored"
        )
        del simulation["duration"], simulation["control_period"]
    return out


def run_steps(info: dict[str, Any]) -> int | None:
    """The control steps of the run, duration / control_period of a :func:`checked_run_info`; None if unknown."""
    simulation = info.get("parameters", {}).get("simulation", {})
    duration, period = simulation.get("duration"), simulation.get("control_period")
    return None if duration is None or period is None else round(duration / period)


def body_series(content: LogContent, path: str | Path) -> BodySeries:
    """Body accelerations of a read log, one sample per control step, in step order.

    Samples beyond :data:`BODY_LIMITS`, whose time does not fit the step, or whose step is not one of the
    run's are rejected; they and the missing steps are bridged by linear interpolation and marked in
    ``good``. The run's steps are 0 .. n - 1 for the n control steps of the run information (without it,
    n = :data:`~shems_plant.plausibility.MAX_INTEGRATION_STEPS`); when the log holds less than a quarter of
    them, also within the number of samples of their median step (a run's samples are consecutive steps; one
    further away is a corrupt step), so that no message's step number sizes the time base.

    Raises:
        ReportError: no body samples, fewer than two usable, a time base that does not increase, or the data
            of more than one run (:attr:`LogContent.run_ids`).
    """
    samples = content.samples[BODY_ACCEL]
    damage = "" if content.complete else " (the log is damaged: " + "; ".join(content.warnings[:2]) + ")"
    if not content.counts.get(BODY_ACCEL):
        raise ReportError(f"{path}: no {BODY_ACCEL} messages in the log{damage}")
    if not samples:
        raise ReportError(f"{path}: no decodable {BODY_ACCEL} message{damage}")
    if len(content.run_ids) > 1:  # samples carry no run id: the runs cannot be told apart, only mixed
        shown = ", ".join(content.run_ids[:3]) + (", ..." if len(content.run_ids) > 3 else "")
        raise ReportError(
            f"{path}: the log holds the data of {len(content.run_ids)} runs (run ids {shown} in its run_info and "
            "statuses); their samples carry no run id, so they cannot be evaluated apart: record each run in its own "
            "log (one namespace per car)"
        )
    problems = list(content.warnings)
    info = checked_run_info(content.run_info, path, problems)
    n_steps = run_steps(info)
    limit, source = (MAX_INTEGRATION_STEPS, "the step limit") if n_steps is None else (n_steps, "run_info")
    in_run = [s for s in samples if s.step < limit]
    _count_rejected(samples, in_run, f"outside the run's steps 0 .. {limit - 1} ({source})", path, problems)
    if not in_run:
        raise ReportError(f"{path}: no body sample with a step of the run, cannot evaluate{damage}")
    near = in_run
    # a log that holds less than a quarter of its run's steps (or has no step count): a step further from the
    # median than the sample count is corrupt, so that the time base stays within a few times the samples
    if n_steps is None or n_steps > 4 * len(in_run):
        middle = int(np.median([s.step for s in in_run]))
        near = [s for s in in_run if abs(s.step - middle) <= len(in_run)]
        _count_rejected(
            in_run, near, f"further than {len(in_run)} (the sample count) from the median {middle}", path, problems
        )
    by_step: dict[int, Any] = {}
    for s in near:
        by_step.setdefault(s.step, s)
    if len(by_step) != len(near):
        problems.append(f"{path}: {len(near) - len(by_step)} duplicate body samples ignored")
    within = {k: s for k, s in by_step.items() if np.all(np.abs(s.body) <= BODY_LIMITS)}
    if len(within) != len(by_step):
        problems.append(
            f"{path}: {len(by_step) - len(within)} body samples beyond the physical limit "
            f"(|z_b''| <= {BODY_LIMITS[0]:g} m/s^2, |phi''|, |theta''| <= {BODY_LIMITS[1]:g} rad/s^2) rejected"
        )
    steps = np.array(sorted(within), dtype=np.int64)
    if steps.size < 2:
        raise ReportError(f"{path}: only {steps.size} usable body sample, cannot evaluate{damage}")
    t = np.array([within[k].t for k in steps])
    rates = np.diff(t) / np.diff(steps)
    period = float(np.median(rates))
    if not (np.isfinite(period) and period > 0):
        raise ReportError(
            f"{path}: the body samples' time does not increase with the step "
            f"(t from {t.min():g} to {t.max():g} s over steps {steps[0]}..{steps[-1]})"
        )
    # time of each sample against the step's time on the median period: off by half a period = rejected
    start = float(np.median(t - (steps - steps[0]) * period))
    fits = np.abs(t - start - (steps - steps[0]) * period) <= 0.5 * period
    if not fits.all():
        problems.append(f"{path}: {np.count_nonzero(~fits)} body samples whose time does not fit their step rejected")
        steps = steps[fits]
        if steps.size < 2:
            raise ReportError(f"{path}: fewer than two body samples with a consistent time, cannot evaluate")
    accel_good = np.array([within[k].body for k in steps])
    grid = np.arange(steps[0], steps[-1] + 1)
    good = np.isin(grid, steps)
    accel = np.column_stack([np.interp(grid, steps, accel_good[:, c]) for c in range(3)])
    bridged = grid.size - steps.size
    if bridged:
        share = bridged / grid.size
        approximate = "; the figures are approximate" if share > BRIDGED_WARNING_SHARE else ""
        problems.append(
            f"{path}: {bridged} of {grid.size} body samples missing or rejected ({100 * share:.2f} %), "
            f"bridged for the weighting filter, figures from the others{approximate}"
        )
    return BodySeries(start + (grid - steps[0]) * period, accel, 1.0 / period, good, info, problems, int(steps[0]))


def _count_rejected(before: list[Any], after: list[Any], why: str, path: str | Path, problems: list[str]) -> None:
    """A warning for the body samples of ``before`` not in ``after``, with the step of the first one."""
    if len(after) != len(before):
        kept = {id(s) for s in after}
        first = next(s.step for s in before if id(s) not in kept)
        problems.append(
            f"{path}: {len(before) - len(after)} body samples with a step {why} rejected (first: step {first})"
        )


def run_state(content: LogContent, series: BodySeries) -> RunState:
    """The run's end state and marks from its status messages, sample count and log integrity."""
    marks: list[str] = []
    final = next((s for s in reversed(content.statuses) if s.get("state") in ("finished", "failed")), None)
    last = final or (content.statuses[-1] if content.statuses else {})
    counters = last.get("counters")
    if not isinstance(counters, dict):
        counters = {}
    failsafe = 0
    n_steps = run_steps(series.info)
    most = max(n_steps or 0, series.t.size)  # a fail-safe step is a step of the run
    value = finite(counters.get("failsafe_steps", 0))
    if value is not None and value.is_integer() and 0 <= value <= most:
        failsafe = int(value)
    else:
        marks.append(
            f"status: counters.failsafe_steps = {show(counters['failsafe_steps'])} is not a step count "
            f"(0 .. {most}): the fail-safe steps are unknown"
        )
    if final is None:
        state = "unfinished"
        marks.append("unfinished: no finished/failed status in the log (the run or its recording stopped early)")
    elif final["state"] == "failed":
        reason = final.get("reason", "unknown")
        state = "interrupted" if reason == "interrupted" else "failed"
        marks.append(f"{state} at step {final.get('step', '?')} ({reason})")
    else:
        state = "finished"
    if failsafe:
        marks.append(f"fail-safe damping on {failsafe} steps")
    marks += _realtime_marks(last, counters, most)
    if state == "finished" and n_steps is not None and series.t.size < n_steps:
        marks.append(f"incomplete: {series.t.size} of {n_steps} steps in the log")
    counted = finite(counters.get("steps")) if state == "finished" else None
    if counted is not None and n_steps is not None and counted != n_steps:
        # (a run_info edited or from another run: the samples beyond its steps were rejected, the figures are
        # of the others; a real finished run's plant counts exactly the steps of its run_info)
        marks.append(
            f"run_info and the final status disagree: run_info's duration and control period give {n_steps} steps, "
            f"the plant's final status counts {show(counters['steps'])}"
        )
    for loss in (s for s in content.statuses if s.get("state") == RECORDER_LOSS):
        marks.append(f"recorder lost samples the plant published: {_losses(loss.get('missing'))}")
    if not content.complete:
        marks.append("damaged log: messages lost (see the warnings)")
    elif content.damage:
        marks.append(f"damaged log, no message lost: {content.damage[0]}")
    return RunState(state, failsafe, marks, _command_ages(last.get("command_age_steps")))


def _realtime_marks(last: dict[str, Any], counters: dict[str, Any], most: int) -> list[str]:
    """The mark of a real-time run whose plant fell behind the wall clock (the status's ``late_steps`` counter,
    ``max_lag_s`` and ``lag_tolerance_s``), or of a late-step count that is no step count; [] for any other run."""
    if "late_steps" not in counters:
        return []
    late = finite(counters["late_steps"])
    if late is None or not late.is_integer() or not 0 <= late <= most:
        return [
            f"status: counters.late_steps = {show(counters['late_steps'])} is not a step count (0 .. {most}): "
            "whether real time was held is unknown"
        ]
    if not late:
        return []
    lag, tolerance = finite(last.get("max_lag_s")), finite(last.get("lag_tolerance_s"))
    worst = f", worst {1e3 * lag:.0f} ms" if lag is not None else ""
    beyond = f"more than {1e3 * tolerance:g} ms " if tolerance is not None else ""
    return [f"real time not held: {int(late)} steps {beyond}behind the wall clock{worst}"]


def _losses(missing: Any) -> str:
    """The recorder's ``missing`` ({topic: {"steps": n, "first": k}}, untrusted) in words."""
    if not isinstance(missing, dict) or not missing:
        return f"unknown ({show(missing)})"
    parts = [
        f"{show(topic)}: {show(v.get('steps'))} steps from step {show(v.get('first'))}"
        if isinstance(v, dict)
        else f"{show(topic)}: {show(v)}"
        for topic, v in list(missing.items())[:5]
    ]
    return "; ".join(parts) + ("; ..." if len(missing) > 5 else "")


def _command_ages(value: Any) -> dict[int, int]:
    """The status's ``command_age_steps`` ({age: steps}, the ages as JSON's string keys) as ints; entries
    that are not a whole age >= 0 with a whole count > 0 are dropped (a malformed status loses only them)."""
    out: dict[int, int] = {}
    for age, count in value.items() if isinstance(value, dict) else ():
        try:
            age_n = int(age)
        except (TypeError, ValueError):
            continue
        count_n = finite(count)
        if age_n >= 0 and count_n is not None and count_n > 0 and count_n.is_integer():
            out[age_n] = int(count_n)
    return out


def evaluate(path: str | Path, skip: float = 0.0, rotational: str = "We") -> Evaluation:
    """The ISO 2631-1 figures of a log; ``skip`` seconds at the start are weighted but not evaluated;
    ``rotational`` the weighting of the pitch and roll figures (:func:`signals`).

    Raises:
        LogError: not a readable MCAP file. ReportError: nothing to evaluate (the message says why).
    """
    chosen = signals(rotational)
    content = read_log(path, [BODY_ACCEL, MOUNT_STATE, DAMPING_CMD])
    series = body_series(content, path)
    evaluated = series.t >= series.t[0] + skip
    good = series.good[evaluated]
    if np.count_nonzero(good) < 2:
        raise ReportError(f"{path}: nothing left after skipping {skip} s")
    needed = max(lowest_sample_rate(weighting) for _name, _column, weighting, _unit in chosen)
    if not series.fs > needed:
        raise ReportError(
            f"{path}: the body samples come at {series.fs:g} Hz (a control period of {1 / series.fs:g} s); the "
            f"ISO 2631-1 weighting filters need more than {needed:g} Hz: the log cannot be evaluated"
        )
    metrics = {}
    warnings = series.warnings
    lines = filter_start(series, path, warnings)
    for name, column, weighting, _unit in chosen:
        zi = None
        if lines is not None:
            omega, a_re, a_im = lines
            zi = stationary_zi(
                sos(weighting, series.fs), omega, 1.0 / series.fs, a_re[:, column], a_im[:, column], series.first_step
            )
        a_w = weighted(series.accel[:, column], weighting, series.fs, zi)
        with np.errstate(invalid="ignore", divide="ignore"):  # crest factor 0/0 of a zero signal -> nan
            metrics[name] = signal_metrics(a_w[evaluated], series.fs, good)
        if metrics[name].rms == 0.0:
            warnings.append(f"{path}: {name} is zero throughout (no body motion recorded): crest factor undefined")
    a_v = combined(metrics["a_wb"].rms, metrics["a_wtheta"].rms, metrics["a_wphi"].rms)
    run = run_state(content, series)
    evaluation = Evaluation(str(path), series.info, metrics, a_v, comfort_bands(a_v), warnings, series, run)
    evaluation.diagnostics = law_diagnostics(content, series.info, skip, warnings, path, run)
    return evaluation


def filter_start(
    series: BodySeries, path: str | Path, warnings: list[str]
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The body accelerations the run started with, as the lines ``(omega, A_re, A_im)`` of
    :func:`shems_plant.plant.stationary_body` recomputed from the run_info's parameters (seed included), so that
    the weighting filters start in their stationary state; None, with a warning, when the log cannot give them:
    its run_info does not say the plant started stationary, its parameters do not rebuild a run the plant can
    run (:func:`shems_plant.params.from_dict`, :func:`shems_plant.plausibility.check_resources`), its control
    period is not the samples', or its first body sample is not that state's (to 1e-9 of the lines' summed
    amplitudes: a log of another build or a crafted one, or one whose first step is missing and whose damping
    had left the reference by then). The first sample is the plant's own at the state's step, so a log from
    its start (or from a later step under the constant reference damping) passes."""
    plant_start = series.info.get("plant_start")
    fallback = "the weighting filters start from rest (10 s runs then read up to ~0.7 % low)"
    if plant_start != PLANT_START:
        warnings.append(f"{path}: run_info: plant_start {show(plant_start)}, not {PLANT_START!r}: {fallback}")
        return None
    try:
        params = from_dict(series.info.get("parameters", {}))
        check_resources(params)  # a run the plant can run (a crafted run_info sizes no allocation)
    except ParameterError as exc:
        warnings.append(f"{path}: run_info: the parameters do not rebuild the run's excitation ({exc}): {fallback}")
        return None
    if abs(params.simulation.control_period * series.fs - 1.0) > 1e-6:
        warnings.append(
            f"{path}: run_info: control period {params.simulation.control_period:g} s, the samples' "
            f"{1.0 / series.fs:g} s: {fallback}"
        )
        return None
    omega, a_re, a_im = stationary_body(params)
    phase = omega * (series.first_step * params.simulation.control_period)
    first = np.sum(a_re * np.cos(phase)[:, None] - a_im * np.sin(phase)[:, None], axis=0)  # (3,) at the first step
    scale = np.sum(np.hypot(a_re, a_im), axis=0)
    if not np.all(np.abs(series.accel[0] - first) <= 1e-9 * scale):
        warnings.append(
            f"{path}: the body sample of step {series.first_step} is not the stationary start's that run_info "
            f"gives (z_b'' {series.accel[0, 0]:.6g} m/s^2, expected {first[0]:.6g}): {fallback}"
        )
        return None
    return omega, a_re, a_im


def law_diagnostics(
    content: LogContent, info: dict[str, Any], skip: float, warnings: list[str], path: str | Path, run: RunState
) -> LawDiagnostics | None:
    """Diagnostics of the log's law (see :mod:`shems_analysis.diagnostics`) over the steps with both a
    mount state and a damping command, after ``skip`` s; None (with a warning) when they cannot be made.

    The c_semi is the commanded damping; the run information's mode and the ``run``'s fail-safe steps
    decide whether it is the applied one too (see :func:`shems_analysis.diagnostics.pairing_notes`)."""
    states = {s.step: s for s in content.samples[MOUNT_STATE]}
    commands = {c.step: c for c in content.samples[DAMPING_CMD]}
    steps = sorted(states.keys() & commands.keys())
    if steps:
        t0 = states[steps[0]].t
        steps = [k for k in steps if states[k].t >= t0 + skip]
    if not steps:
        warnings.append(f"{path}: no step with both a mount state and a damping command: no law diagnostics")
        return None
    law = info.get("law", {})
    settings = dict(law.get("settings", {}))
    mounts = info.get("parameters", {}).get("mounts", {})
    for key, fallback in (("c_min", "c_semi_min"), ("c_max", "c_semi_max")):
        settings.setdefault(key, mounts.get(fallback))
    k_en, c_en = (finite(mounts.get(key)) for key in ("k_en", "c_en"))
    mode = info.get("mode")
    pairing = pairing_notes(mode if isinstance(mode, str) else "unknown", run.failsafe_steps, run.command_ages)
    try:
        return diagnose(
            law.get("name", "unknown"),
            settings,
            np.array([states[k].z_rel for k in steps]),
            np.array([states[k].zdot_rel for k in steps]),
            np.array([commands[k].c_semi for k in steps]),
            k_en,
            c_en,
            pairing,
        )
    except DiagnosticsError as exc:
        warnings.append(f"{path}: no law diagnostics: {exc}")
        return None


def decrease_percent(reference: float, value: float) -> float | None:
    """Decrease of ``value`` against ``reference`` in %: (reference - value) / reference x 100
    (positive = lower = better); None when the reference is zero."""
    return 100.0 * (reference - value) / reference if reference != 0 else None
