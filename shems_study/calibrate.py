"""Calibration of the declared uncertain parameters against published figures (``shems-study calibrate``).

The paper's vehicle data are not public; ``shems_plant/plausible.yaml`` declares every parameter it does not
give with a plausible passenger-car range. A fit finds the car (and fuzzy input scales) inside that box whose
figures of a law match target values (built in: ``paper-table1``, the paper's Table 1 row), with a
regularisation towards the nominal car, so that of equally good fits the least changed one is taken.

Method (system identification with a surrogate, then the time domain):

- coordinates: each varied parameter as ``u`` in [0, 1] over its range, logarithmically (every range is
  positive but excitation.l, which is linear); the nominal car at ``u0``;
- inner loop: a law's figures are those of a constant damping at the law's mean damping ``c_mean`` times a
  correction ``kappa`` per figure (a law acts almost like its mean damping: within 0.5 % in 7 of 11 study
  conditions, docs/findings). ``c_mean`` and the law-vs-constant ratio come from time-domain runs of the
  current car on the fit seeds, the law and the constant on the same roads (paired: free of the seeds'
  realisation), times the exact simulated expectation over the surrogate's at ``c_mean``. The surrogate is
  the spectral prediction (:func:`predict_ride`, the continuous ISO 8608 integral on a coarse grid), ~11 ms
  per car, so SciPy's ``least_squares`` (trust-region reflective, bounds = the box) minimises
  ``sum_f log(kappa_f pred_f / target_f)^2 + regularisation |u - u0|^2``; then c_mean and kappa are measured
  again on the fitted car and the fit is repeated (``rounds`` times). ``u0`` is the nominal car for the first
  start and every other start's own point, so that the starts find distinct fits;
- the law settings (``law.z_scale``, ``law.v_scale``) move a law's figures only through its damping, which
  the surrogate holds: they are not fitted but drawn per start (the nominal start keeps the defaults);
- check: every fit is evaluated in the time domain on ``check_seeds`` seeds that the fit did not use, for
  fuzzy3, fuzzy9 and passive; a fit is good when its corrected surrogate is within ``tolerance`` of every
  target and the check agrees (:meth:`Fit.good`). Those checked figures, their 95 % intervals and the paired
  Table 2 vs Table 1 decrease are what the report quotes;
- upper bound: the largest paired decrease of a_wb of fuzzy9 against fuzzy3 over a quasi-random (Sobol)
  sample of the whole box (fit or not) and its wheel-hop edge (:func:`edge_cars`), the best few confirmed on
  the check seeds: the largest found by that search, not a proof of the box's maximum.

Every time-domain evaluation goes through the studies' executors (local process pool or a Dask scheduler).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np
import yaml

from shems_analysis.report import ROTATIONAL_WEIGHTINGS
from shems_analysis.spectral import predict_ride
from shems_controller.laws import V_SCALE_DEFAULT, Z_SCALE_DEFAULT
from shems_plant.params import TRACK_COHERENCES, ParameterError, VehicleParameters, flatten, read_yaml, unflatten

from .engine import Case
from .execute import worker_count
from .spec import MAX_CASES, SpecError, StudyCase, parse_seeds

#: The paper's Table 3 rows: Table 1 (SHEMs [11], law fuzzy3) and Table 2 (improved SHEMs, fuzzy9).
PAPER_TABLE1: dict[str, dict[str, float]] = {"fuzzy3": {"a_wb": 0.4525, "a_wphi": 0.6816, "a_wtheta": 0.6013}}
PAPER_TABLE2: dict[str, dict[str, float]] = {"fuzzy9": {"a_wb": 0.4163, "a_wphi": 0.6339, "a_wtheta": 0.5592}}
#: The paper's printed decrease of a_wb (8.69 %, = (T1 - T2) / T2) and on the Table 1 basis it states.
PAPER_DECREASE_PRINTED = 8.69
PAPER_DECREASE_T1_BASIS = 100.0 * (1.0 - 0.4163 / 0.4525)
#: Built-in target sets of ``--targets``.
BUILTIN_TARGETS = {"paper-table1": PAPER_TABLE1}
#: Figures a target may name, and their study columns.
FIGURES = {"a_wb": "a_wb_m_s2", "a_wphi": "a_wphi_rad_s2", "a_wtheta": "a_wtheta_rad_s2"}
#: Laws a target may name (the paper's two and the passive mount), checked for every fit.
LAWS = ("fuzzy3", "fuzzy9", "passive")
#: Settings of the fuzzy laws that plausible.yaml declares (keys ``law.<name>``), with their defaults.
LAW_DEFAULTS = {"law.z_scale": Z_SCALE_DEFAULT, "law.v_scale": V_SCALE_DEFAULT}


class CalibrationError(SpecError):
    """Bad calibration input (an unknown name, a range outside the plausible box, a bad target): exit 2."""


@dataclass(frozen=True)
class Declared:
    """A declared uncertain parameter: its range (SI units) and why."""

    key: str  #: ``group.name`` of the parameters, or ``law.<setting>``
    lo: float
    hi: float
    reason: str

    @property
    def log(self) -> bool:
        """Whether the range is searched logarithmically (every range with lo > 0)."""
        return self.lo > 0.0

    def value(self, u: np.ndarray | float) -> Any:
        """The value at coordinate ``u`` in [0, 1]."""
        if self.log:
            return self.lo * (self.hi / self.lo) ** u
        return self.lo + (self.hi - self.lo) * u

    def coordinate(self, value: float) -> float:
        """The coordinate in [0, 1] of ``value`` (clipped into the range)."""
        v = min(max(value, self.lo), self.hi)
        if self.log:
            return math.log(v / self.lo) / math.log(self.hi / self.lo)
        return (v - self.lo) / (self.hi - self.lo)


def plausible() -> dict[str, Declared]:
    """The declared box of ``shems_plant/plausible.yaml``: vehicle parameters and law settings, by key."""
    text = resources.files("shems_plant").joinpath("plausible.yaml").read_text(encoding="utf-8")
    document = yaml.safe_load(text)
    out = {}
    for section in ("parameters", "law"):
        for key, entry in document[section].items():
            lo, hi = (float(v) for v in entry["range"])
            out[key] = Declared(key, lo, hi, str(entry["reason"]))
    return out


def parse_vary(items: Sequence[str] | None, box: Mapping[str, Declared]) -> dict[str, Declared]:
    """The varied parameters: every declared one (``items`` None), or those named, each ``KEY`` or
    ``KEY=LO:HI`` (a narrower range inside the declared one). CalibrationError naming a bad item."""
    if not items:
        return dict(box)
    out: dict[str, Declared] = {}
    for item in ",".join(items).split(","):
        item = item.strip()
        if not item:
            continue
        key, _, rng = item.partition("=")
        key = key.strip()
        if key not in box:
            raise CalibrationError(f"--vary: {key!r} is not a declared parameter (plausible.yaml: {', '.join(box)})")
        declared = box[key]
        if rng:
            try:
                lo, hi = (float(v) for v in rng.split(":"))
            except ValueError:
                raise CalibrationError(f"--vary: {key}: expected LO:HI, got {rng!r}") from None
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise CalibrationError(f"--vary: {key}: LO and HI must be finite, got {rng!r}")
            if lo >= hi:
                raise CalibrationError(f"--vary: {key}: LO {lo:g} must be below HI {hi:g}")
            if lo < declared.lo or hi > declared.hi:
                raise CalibrationError(
                    f"--vary: {key}: {lo:g}:{hi:g} outside its plausible range {declared.lo:g}:{declared.hi:g}"
                )
            declared = Declared(key, lo, hi, declared.reason)
        out[key] = declared
    if not out:
        raise CalibrationError("--vary: no parameter named")
    return out


def load_targets(source: str) -> dict[str, dict[str, float]]:
    """Targets ``{law: {figure: value}}``: a built-in set (``paper-table1``) or a YAML file of that shape.
    CalibrationError naming an unknown law or figure, a non-finite or non-positive value, a bad file."""
    if source in BUILTIN_TARGETS:
        return {law: dict(figures) for law, figures in BUILTIN_TARGETS[source].items()}
    try:  # with the parameter files' checks: size, FIFO (was a hang), UTF-8, depth, aliases, duplicate keys
        document = read_yaml(source)
    except ParameterError as exc:
        raise CalibrationError(f"--targets: {exc}") from None
    if not isinstance(document, Mapping) or not document:
        raise CalibrationError(f"--targets: {source}: expected a mapping {{law: {{figure: value}}}}")
    out: dict[str, dict[str, float]] = {}
    for law, figures in document.items():
        if law not in LAWS:
            raise CalibrationError(f"--targets: {source}: unknown law {law!r} (choose from {', '.join(LAWS)})")
        if not isinstance(figures, Mapping) or not figures:
            raise CalibrationError(f"--targets: {source}: {law}: expected a mapping {{figure: value}}")
        out[law] = {}
        for name, value in figures.items():
            if name not in FIGURES:
                raise CalibrationError(
                    f"--targets: {source}: {law}.{name}: unknown figure (choose from {', '.join(FIGURES)})"
                )
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise CalibrationError(f"--targets: {source}: {law}.{name}: need a finite value > 0, got {value!r}")
            out[law][name] = float(value)
    return out


@dataclass(frozen=True)
class Settings:
    """How a calibration runs (every seed fixed, so a run is reproducible)."""

    fit_seeds: tuple[int, ...] = (101, 102, 103, 104)  #: time-domain seeds of the surrogate's correction
    check_seeds: tuple[int, ...] = tuple(range(201, 209))  #: seeds of the final check (>= 8), not the fit's
    duration: float = 10.0  #: s per run, as the paper's scenario and the findings
    starts: int = 12  #: optimiser starts: the nominal car, then Sobol points of the box
    rounds: int = 2  #: surrogate refits after a time-domain correction
    regularisation: float = 1e-3  #: weight of |u - u0|^2 against the squared log residuals
    tolerance: float = 0.02  #: a fit is good when every target figure is within this share of its target
    rotational: str = "We"  #: weighting of the pitch and roll figures
    bound_samples: int = 32  #: Sobol points of the box searched for the largest decrease
    bound_seeds: tuple[int, ...] = (301, 302)  #: their (paired) seeds
    bound_confirm: int = 3  #: best points confirmed on the check seeds
    sobol_seed: int = 18  #: seed of the scrambled Sobol sequences

    def __post_init__(self) -> None:
        if self.rotational not in ROTATIONAL_WEIGHTINGS:
            raise CalibrationError(f"--rotational-weighting: expected one of {', '.join(ROTATIONAL_WEIGHTINGS)}")
        if len(self.check_seeds) < 8:
            raise CalibrationError("--check-seeds: the time-domain check needs at least 8 seeds")
        if set(self.check_seeds) & set(self.fit_seeds):
            raise CalibrationError("--check-seeds: must not share seeds with --fit-seeds")


#: Runs cases and returns their study rows in order (the studies' executors, see :func:`make_runner`).
Runner = Callable[[list[Case]], list[dict[str, Any]]]


def make_runner(workers: int, scheduler: str | None, quiet: bool, rotational: str) -> Runner:
    """A :data:`Runner` on the local pool (``workers``) or the Dask ``scheduler`` (connected for each call, as
    :func:`~shems_study.execute.run_dask` closes its client), with tqdm's bar."""
    from .execute import connect, run_study

    calls = 0

    def run(cases: list[Case]) -> list[dict[str, Any]]:
        nonlocal calls
        calls += 1  # ids unique over the calibration: a cluster never mistakes one call's chunk for another's
        keyed = [StudyCase(f"{calls:06x}{i:010x}", c) for i, c in enumerate(cases)]
        order = {sc.case_id: i for i, sc in enumerate(keyed)}
        rows: list[dict[str, Any]] = [{} for _ in cases]

        def collect(done: Sequence[StudyCase], got: list[dict]) -> None:
            for sc, row in zip(done, got):
                rows[order[sc.case_id]] = row

        client = connect(scheduler) if scheduler else None
        run_study(keyed, collect, workers=workers, client=client, quiet=quiet, rotational=rotational)
        return rows

    return run


def apply(base: VehicleParameters, values: Mapping[str, float]) -> tuple[VehicleParameters, dict[str, float]]:
    """The car of ``values`` (vehicle keys over ``base``) and the fuzzy laws' settings (``law.*`` keys)."""
    vehicle = {k: float(v) for k, v in values.items() if not k.startswith("law.")}
    settings = {k[4:]: float(values.get(k, d)) for k, d in LAW_DEFAULTS.items()}
    return base.replace(**unflatten(vehicle)), settings


def law_cases(
    params: VehicleParameters, settings: Mapping[str, float], laws: Sequence[str], seeds: Sequence[int], duration: float
) -> list[Case]:
    """Cases of ``laws`` x ``seeds`` (law-major) on one car; the fuzzy laws with ``settings``."""
    out = []
    for law in laws:
        for seed in seeds:
            p = params.replace(simulation={"seed": seed, "duration": duration})
            out.append(Case(p, law, dict(settings) if law.startswith("fuzzy") else {}))
    return out


def _figures(rows: Sequence[Mapping[str, Any]]) -> np.ndarray:
    """(runs, 3) a_wb, a_wphi, a_wtheta of study rows."""
    return np.array([[row[c] for c in FIGURES.values()] for row in rows])


def interval(samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and half-width of the two-sided 95 % Student-t interval of the mean along axis 0."""
    from scipy import stats

    n = samples.shape[0]
    return samples.mean(axis=0), stats.t.ppf(0.975, n - 1) * samples.std(axis=0, ddof=1) / np.sqrt(n)


def check(runner: Runner, params: VehicleParameters, settings: Mapping[str, float], s: Settings) -> dict[str, Any]:
    """Time-domain figures of fuzzy3, fuzzy9 and passive on the check seeds: per law the mean a_wb, a_wphi,
    a_wtheta, their 95 % half-widths and the mean damping; the paired decreases of fuzzy9 against fuzzy3 (%)."""
    rows = runner(law_cases(params, settings, LAWS, s.check_seeds, s.duration))
    n = len(s.check_seeds)
    out: dict[str, Any] = {"seeds": list(s.check_seeds), "duration_s": s.duration}
    per = {}
    for i, law in enumerate(LAWS):
        part = rows[i * n : (i + 1) * n]
        per[law] = _figures(part)
        mean, half = interval(per[law])
        out[law] = {name: float(m) for name, m in zip(FIGURES, mean)}
        out[law]["half_width"] = {name: float(h) for name, h in zip(FIGURES, half)}
        out[law]["c_semi_mean_N_s_m"] = float(np.mean([r["c_semi_mean_N_s_m"] for r in part]))
    decrease = 100.0 * (1.0 - per["fuzzy9"] / per["fuzzy3"])
    mean, half = interval(decrease)
    # the decrease of the means (the paper's way), and the paired per-seed interval
    out["decrease_fuzzy9_vs_fuzzy3_percent"] = {
        name: float(100.0 * (1.0 - out["fuzzy9"][name] / out["fuzzy3"][name])) for name in FIGURES
    }
    out["decrease_half_width_percent"] = {name: float(h) for name, h in zip(FIGURES, half)}
    return out


@dataclass
class Fit:
    """One optimiser start's result."""

    start: int
    values: dict[str, float]  #: fitted values of every varied key (and the start's law settings)
    surrogate_residuals: dict[str, dict[str, float]]  #: log(surrogate / target) per law and figure at the end
    converged: bool
    message: str
    history: list[dict[str, Any]] = field(default_factory=list)
    check: dict[str, Any] = field(default_factory=dict)

    def residuals(self, targets: Mapping[str, Mapping[str, float]]) -> dict[str, dict[str, float]]:
        """(checked / target - 1) per law and figure, from the time-domain check."""
        return {law: {f: self.check[law][f] / v - 1.0 for f, v in figs.items()} for law, figs in targets.items()}

    def worst(self, targets: Mapping[str, Mapping[str, float]]) -> float:
        """Largest |checked / target - 1| over the targets."""
        return max(abs(r) for figs in self.residuals(targets).values() for r in figs.values())

    def good(self, targets: Mapping[str, Mapping[str, float]], tolerance: float) -> bool:
        """Within ``tolerance`` of every target: the corrected surrogate (the expectation, free of the seeds'
        realisation), and the time-domain check consistent with it (the target within tolerance plus the
        check's 95 % half-width of its mean)."""
        if not self.check or not self.surrogate_residuals:
            return False
        expected = all(abs(math.expm1(r)) <= tolerance for d in self.surrogate_residuals.values() for r in d.values())
        return expected and all(
            abs(self.check[law][f] - v) <= tolerance * v + self.check[law]["half_width"][f]
            for law, figs in targets.items()
            for f, v in figs.items()
        )


#: Grid points of the surrogate's continuous road integral: 120 (~11 ms per car against 62 ms for the exact
#: simulated expectation); its grid and model error is a smooth factor of the car, which kappa takes out.
SURROGATE_POINTS = 120


def _surrogate(
    params: VehicleParameters, c_mean: Mapping[str, float], rotational: str, laws: Sequence[str]
) -> dict[str, np.ndarray]:
    """Figures (3,) of a constant damping at each law's mean damping (the spectral prediction)."""
    return {
        law: np.array(
            list(predict_ride(params, c_mean[law], points=SURROGATE_POINTS, rotational=rotational).rms.values())
        )
        for law in laws
    }


@dataclass
class _Objective:
    """The surrogate's residuals at coordinates u: log(kappa pred / target) per target, then the regularisation."""

    base: VehicleParameters
    keys: list[str]
    vary: Mapping[str, Declared]
    law_values: dict[str, float]
    targets: Mapping[str, Mapping[str, float]]
    u0: np.ndarray
    s: Settings
    c_mean: dict[str, float] = field(default_factory=dict)
    kappa: dict[str, np.ndarray] = field(default_factory=dict)

    def values(self, u: np.ndarray) -> dict[str, float]:
        return {**{k: float(self.vary[k].value(x)) for k, x in zip(self.keys, u)}, **self.law_values}

    def misfit(self, u: np.ndarray) -> dict[str, dict[str, float]]:
        """log(kappa pred / target) per law and figure; ParameterError for a car the checks refuse."""
        params, _ = apply(self.base, self.values(u))
        pred = _surrogate(params, self.c_mean, self.s.rotational, list(self.targets))
        names = list(FIGURES)
        return {
            law: {
                f: float(np.log(self.kappa[law][names.index(f)] * pred[law][names.index(f)] / v))
                for f, v in figs.items()
            }
            for law, figs in self.targets.items()
        }

    def __call__(self, u: np.ndarray) -> np.ndarray:
        n = sum(map(len, self.targets.values()))
        try:
            misfit = [r for figs in self.misfit(u).values() for r in figs.values()]
        except ParameterError:  # a corner the plausibility check refuses (e.g. the step): far away
            return np.full(n + len(self.keys), 1e3)
        return np.concatenate([misfit, math.sqrt(self.s.regularisation) * (u - self.u0)])


def fit_start(
    start: int,
    base: VehicleParameters,
    vary: Mapping[str, Declared],
    initial: Mapping[str, float],
    targets: Mapping[str, Mapping[str, float]],
    runner: Runner,
    s: Settings,
) -> Fit:
    """One start: ``rounds`` of (time-domain correction on the fit seeds, surrogate least squares)."""
    from scipy.optimize import least_squares

    keys = [k for k in vary if not k.startswith("law.")]
    nominal = flatten(base.to_dict())
    u = np.array([vary[k].coordinate(initial.get(k, nominal[k])) for k in keys])
    # the nominal start is drawn towards the nominal car (of equally good fits the least changed); every other
    # start towards itself, so that the starts find distinct members of the set of fits, not the same one
    u0 = np.array([vary[k].coordinate(nominal[k]) for k in keys]) if start == 0 else u.copy()
    law_values = {k: float(initial.get(k, LAW_DEFAULTS[k])) for k in vary if k.startswith("law.")}
    objective = _Objective(base, keys, vary, law_values, targets, u0, s)
    laws, n = list(targets), len(s.fit_seeds)
    history: list[dict[str, Any]] = []
    success, message = False, "no round"
    for round_ in range(s.rounds):
        params, settings = apply(base, objective.values(u))
        rows = runner(law_cases(params, settings, laws, s.fit_seeds, s.duration))
        parts = {law: rows[i * n : (i + 1) * n] for i, law in enumerate(laws)}
        objective.c_mean = {law: float(np.mean([r["c_semi_mean_N_s_m"] for r in part])) for law, part in parts.items()}
        # each law against a constant damping at its mean on the same seeds: a paired ratio, free of the seeds'
        # realisation; times the exact simulated expectation over the surrogate's (grid and model) at that damping
        constant = runner(
            [
                Case(p.params, "constant", {"c_constant": objective.c_mean[law]})
                for law in laws
                for p in law_cases(params, settings, (law,), s.fit_seeds, s.duration)
            ]
        )
        surrogate = _surrogate(params, objective.c_mean, s.rotational, laws)
        objective.kappa = {}
        for i, law in enumerate(laws):
            paired = _figures(parts[law]).mean(axis=0) / _figures(constant[i * n : (i + 1) * n]).mean(axis=0)
            exact = predict_ride(
                params, objective.c_mean[law], spectrum="lines", as_simulated=True, rotational=s.rotational
            )
            objective.kappa[law] = paired * np.array(list(exact.rms.values())) / surrogate[law]
        result = least_squares(
            objective, u, bounds=(0.0, 1.0), diff_step=1e-4, ftol=1e-6, xtol=1e-6, gtol=1e-6, max_nfev=30 * len(keys)
        )
        u, success, message = result.x, bool(result.success), str(result.message)
        history.append(
            {
                "round": round_,
                "fitted_values": objective.values(u),
                "time_domain": {law: dict(zip(FIGURES, map(float, _figures(parts[law]).mean(axis=0)))) for law in laws},
                "c_semi_mean_N_s_m": objective.c_mean,
                "kappa": {law: dict(zip(FIGURES, map(float, objective.kappa[law]))) for law in laws},
                "surrogate_cost": float(result.cost),
                "evaluations": int(result.nfev),
            }
        )
    misfit = objective.misfit(u)
    converged = success and max(abs(v) for d in misfit.values() for v in d.values()) <= s.tolerance
    return Fit(start, objective.values(u), misfit, converged, message, history)


def sobol(dimensions: int, n: int, seed: int) -> np.ndarray:
    """The first ``n`` points of a scrambled Sobol' sequence in [0, 1)^dimensions, shape (n, dimensions). ``n`` is
    the count a user asks for, seldom a power of 2: scipy's warning that the sequence's balance then does not
    hold is not theirs to act on (``--quiet`` printed it), so it is silenced here."""
    from scipy.stats import qmc

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "The balance properties of Sobol", UserWarning)
        return qmc.Sobol(dimensions, scramble=True, seed=seed).random(n)


def starts(vary: Mapping[str, Declared], base: VehicleParameters, n: int, seed: int) -> list[dict[str, float]]:
    """Initial values: the nominal car (law defaults), then scrambled Sobol points of the box."""
    nominal = flatten(base.to_dict())
    first = {k: float(nominal[k]) if k in nominal else LAW_DEFAULTS[k] for k in vary}
    if n <= 1:
        return [first]
    points = sobol(len(vary), n - 1, seed)
    return [first] + [{k: float(vary[k].value(x)) for k, x in zip(vary, row)} for row in points]


#: The edge of the box where a large Table 2 vs Table 1 decrease is expected (issue 18's independent look): heavy
#: unsprung masses, soft tyres and light suspension damping (a strong wheel hop, where mount damping helps), the
#: other parameters nominal; tried with the four corners of the input scales besides the Sobol sample.
EDGE = {"unsprung.m_f": "hi", "unsprung.m_r": "hi", "tyre.k_t": "lo", "suspension.c_sf": "lo", "suspension.c_sr": "lo"}


def edge_cars(box: Mapping[str, Declared]) -> list[dict[str, float]]:
    """The :data:`EDGE` car with each corner of (law.z_scale, law.v_scale), as values of the declared keys."""
    edge = {k: getattr(box[k], side) for k, side in EDGE.items() if k in box}
    scales = [box[k] for k in ("law.z_scale", "law.v_scale") if k in box]
    corners = [dict(zip((d.key for d in scales), pick)) for pick in _corners(scales)]
    return [{**edge, **corner} for corner in corners]


def _corners(ranges: Sequence[Declared]) -> list[tuple[float, ...]]:
    out: list[tuple[float, ...]] = [()]
    for d in ranges:
        out = [(*c, v) for c in out for v in (d.lo, d.hi)]
    return out


def upper_bound(base: VehicleParameters, box: Mapping[str, Declared], runner: Runner, s: Settings) -> dict[str, Any]:
    """The largest paired decrease of a_wb (fuzzy9 vs fuzzy3) over a Sobol sample of the whole box and the
    :func:`edge_cars`, the best ``bound_confirm`` points rerun on the check seeds; the car of the largest
    confirmed one (the largest found: a search, not a proof of the box's maximum)."""
    points = sobol(len(box), s.bound_samples, s.sobol_seed + 1)
    candidates, cases = [], []
    for values in [*({k: float(box[k].value(x)) for k, x in zip(box, row)} for row in points), *edge_cars(box)]:
        try:
            params, settings = apply(base, values)
        except ParameterError:
            continue
        candidates.append(values)
        cases += law_cases(params, settings, ("fuzzy3", "fuzzy9"), s.bound_seeds, s.duration)
    rows = runner(cases)
    n = len(s.bound_seeds)
    decreases = []
    for i in range(len(candidates)):
        f3 = _figures(rows[2 * i * n : (2 * i + 1) * n])[:, 0]
        f9 = _figures(rows[(2 * i + 1) * n : (2 * i + 2) * n])[:, 0]
        decreases.append(float(100.0 * (1.0 - f9.mean() / f3.mean())))
    order = np.argsort(decreases)[::-1][: s.bound_confirm]
    confirmed = []
    for i in order:
        params, settings = apply(base, candidates[i])
        confirmed.append(
            {
                "values": candidates[i],
                "screen_decrease_percent": decreases[i],
                "check": check(runner, params, settings, s),
            }
        )
    best = max(confirmed, key=lambda c: c["check"]["decrease_fuzzy9_vs_fuzzy3_percent"]["a_wb"])
    return {
        "samples": len(candidates),
        "screen_seeds": list(s.bound_seeds),
        "screen_decreases_percent": decreases,
        "confirmed": confirmed,
        "best": best,
    }


def calibrate(
    base: VehicleParameters,
    vary: Mapping[str, Declared],
    targets: Mapping[str, Mapping[str, float]],
    runner: Runner,
    s: Settings,
    progress: Callable[[str], None] | None = None,
    bound: bool = True,
) -> dict[str, Any]:
    """Fits from ``s.starts`` starts, each checked in the time domain; the best (smallest worst residual among
    the good fits, then the least regularisation cost), the spread of the held-out decrease over the good
    fits and (``bound``) the upper bound over the whole box. A JSON-ready record (see the module docstring)."""
    box = plausible()
    nominal = flatten(base.to_dict())
    fits: list[Fit] = []
    for i, initial in enumerate(starts(vary, base, s.starts, s.sobol_seed)):
        if progress:
            progress(f"start {i + 1}/{s.starts}")
        try:
            fit = fit_start(i, base, vary, initial, targets, runner, s)
        except ParameterError as exc:  # a start the plausibility check refuses: skipped, said so
            fits.append(Fit(i, dict(initial), {}, False, f"refused: {exc}"))
            continue
        params, settings = apply(base, fit.values)
        fit.check = check(runner, params, settings, s)
        fits.append(fit)
    checked = [f for f in fits if f.check]
    good = [f for f in checked if f.good(targets, s.tolerance)]
    pool = good or checked

    def change(f: Fit) -> float:
        return float(
            sum(
                (vary[k].coordinate(v) - vary[k].coordinate(nominal.get(k, LAW_DEFAULTS.get(k, v)))) ** 2
                for k, v in f.values.items()
            )
        )

    best = min(pool, key=lambda f: (f.worst(targets) if not good else 0.0, change(f)))
    record: dict[str, Any] = {
        "targets": {law: dict(v) for law, v in targets.items()},
        "settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in s.__dict__.items()},
        "varied": {
            k: {"lo": d.lo, "hi": d.hi, "nominal": nominal.get(k, LAW_DEFAULTS.get(k)), "reason": d.reason}
            for k, d in vary.items()
        },
        "converged": bool(good),
        "message": (
            f"{len(good)} of {len(checked)} fits within {100 * s.tolerance:g} % of every target in the time domain"
            if good
            else f"no fit within {100 * s.tolerance:g} % of every target: the best found is written (not converged)"
        ),
        "best": _fit_record(best, vary, nominal, targets),
        "fits": [_fit_record(f, vary, nominal, targets) for f in fits],
        "good_fits": [f.start for f in good],
    }
    record["time_domain"] = {law: best.check[law] for law in LAWS}  # the best car's check, keys fuzzy3/9, passive
    record["time_domain"]["seeds"] = best.check["seeds"]
    record["time_domain"]["duration_s"] = best.check["duration_s"]
    spread = [f.check["decrease_fuzzy9_vs_fuzzy3_percent"] for f in good]
    record["held_out"] = {
        "paper_table2": PAPER_TABLE2["fuzzy9"],
        "paper_decrease_printed_percent": PAPER_DECREASE_PRINTED,
        "paper_decrease_table1_basis_percent": PAPER_DECREASE_T1_BASIS,
        "best_fuzzy9": best.check["fuzzy9"],
        "best_decrease_percent": best.check["decrease_fuzzy9_vs_fuzzy3_percent"],
        "best_decrease_half_width_percent": best.check["decrease_half_width_percent"],
        "good_fit_decrease_range_percent": (
            {f: [min(d[f] for d in spread), max(d[f] for d in spread)] for f in FIGURES} if spread else None
        ),
    }
    if bound:
        if progress:
            progress("upper bound over the plausible box")
        record["upper_bound"] = upper_bound(base, box, runner, s)
    return record


def _fit_record(
    f: Fit, vary: Mapping[str, Declared], nominal: Mapping[str, Any], targets: Mapping[str, Mapping[str, float]]
) -> dict[str, Any]:
    return {
        "start": f.start,
        "parameters": {
            k: {"value": v, "nominal": nominal.get(k, LAW_DEFAULTS.get(k)), "lo": vary[k].lo, "hi": vary[k].hi}
            for k, v in f.values.items()
        },
        "surrogate_log_residuals": f.surrogate_residuals,
        "optimiser_converged": f.converged,
        "message": f.message,
        "history": f.history,
        "check": f.check,
        "residuals": f.residuals(targets) if f.check else None,
    }


def car_document(base: VehicleParameters, values: Mapping[str, float]) -> dict[str, Any]:
    """The fitted car as a ``shems-sim --params`` document: the changed vehicle groups and a ``law:`` group
    (fuzzy3 with the fitted input scales)."""
    vehicle: dict[str, Any] = {k: float(v) for k, v in values.items() if not k.startswith("law.")}
    vehicle["road.track_coherence"] = base.road.track_coherence  # (not fitted: the fit's model choice)
    apply(base, values)  # validated
    document: dict[str, Any] = unflatten(vehicle)
    document["law"] = {"name": "fuzzy3", **{k[4:]: float(values.get(k, d)) for k, d in LAW_DEFAULTS.items()}}
    return document


def add_arguments(p: Any) -> None:
    """The options of ``shems-study calibrate``."""
    p.add_argument(
        "--out", required=True, metavar="DIR", help="writes DIR/calibrated_car.yaml and DIR/calibration.json"
    )
    p.add_argument(
        "--vary",
        action="append",
        metavar="KEY[=LO:HI],...",
        help="declared parameters to fit (default: all of shems_plant/plausible.yaml); a range narrows its own",
    )
    p.add_argument(
        "--targets",
        default="paper-table1",
        metavar="NAME|FILE",
        help="paper-table1 (default) or a YAML {law: {figure: value}}",
    )
    p.add_argument("--rotational-weighting", choices=ROTATIONAL_WEIGHTINGS, default="We", help="pitch/roll weighting")
    p.add_argument(
        "--track-coherence",
        choices=TRACK_COHERENCES,
        help="left/right tracks of the nominal car (road.track_coherence; default: the nominal car's, independent)",
    )
    p.add_argument("--starts", type=int, default=Settings.starts, metavar="N", help="optimiser starts (default 12)")
    p.add_argument(
        "--tolerance", type=float, default=Settings.tolerance, metavar="SHARE", help="good fit (default 0.02)"
    )
    p.add_argument("--regularisation", type=float, default=Settings.regularisation, metavar="W", help="default 1e-3")
    p.add_argument("--fit-seeds", default="101-104", metavar="SEEDS", help="seeds of the fit's corrections")
    p.add_argument("--check-seeds", default="201-208", metavar="SEEDS", help="seeds of the time-domain check (>= 8)")
    p.add_argument("--bound-samples", type=int, default=Settings.bound_samples, metavar="N", help="0: no upper bound")
    p.add_argument("--params", metavar="FILE", help="YAML over the shipped defaults: the nominal car")
    p.add_argument("--duration", type=float, default=Settings.duration, metavar="S", help="s per run (default 10)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument(
        "--workers", type=worker_count, metavar="N", help="local worker processes, at most 4 per core (default: all)"
    )
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask distributed scheduler instead")


#: Most optimiser starts: about 6 CPU hours at ~20 s a start (calibrate.sh's 14 starts took 5.7 min); more is a
#: mistyped count.
MAX_STARTS = 1000


def run_calibrate(args: Any) -> int:
    """``shems-study calibrate``: everything checked before anything runs; 0 when a good fit was found, 1 when
    none was (the best found is written all the same and the JSON says so)."""
    import json
    import sys
    import time
    from pathlib import Path

    from shems_plant.params import load

    from .execute import ExecutionError, connect, local_workers

    if not 1 <= args.starts <= MAX_STARTS:
        raise CalibrationError(f"--starts: need 1 .. {MAX_STARTS} optimiser starts, got {args.starts}")
    # the box's sample is one batch of cases (fuzzy3 and fuzzy9 on each bound seed): a study's case limit
    most = MAX_CASES // (2 * len(Settings.bound_seeds))
    if not 0 <= args.bound_samples <= most:
        got = args.bound_samples
        raise CalibrationError(f"--bound-samples: need 0 .. {most} points (a study's case limit), got {got}")
    for name in ("tolerance", "regularisation", "duration"):
        value = getattr(args, name)
        if not (math.isfinite(value) and value > 0):
            raise CalibrationError(f"--{name}: need a finite value > 0, got {value!r}")
    try:
        base = load(args.params).replace(simulation={"duration": args.duration})
        if args.track_coherence:
            base = base.replace(road={"track_coherence": args.track_coherence})
    except ParameterError as exc:
        raise CalibrationError(f"--params: {exc}") from None
    vary = parse_vary(args.vary, plausible())
    targets = load_targets(args.targets)
    s = Settings(
        fit_seeds=tuple(parse_seeds(args.fit_seeds)),
        check_seeds=tuple(parse_seeds(args.check_seeds)),
        duration=args.duration,
        starts=args.starts,
        regularisation=args.regularisation,
        tolerance=args.tolerance,
        rotational=args.rotational_weighting,
        bound_samples=args.bound_samples,
    )
    if args.scheduler:
        connect(args.scheduler).close()  # an unreachable cluster is named before anything is written (exit 2)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CalibrationError(f"--out: cannot create {out} ({exc.strerror})") from None
    runner = make_runner(args.workers or local_workers(), args.scheduler, args.quiet, s.rotational)
    started = time.perf_counter()

    def say(message: str) -> None:
        if not args.quiet:
            print(f"shems-study calibrate: {message} ({time.perf_counter() - started:.0f} s)", file=sys.stderr)

    try:
        record = calibrate(base, vary, targets, runner, s, say, bound=s.bound_samples > 0)
    except ExecutionError as exc:
        print(f"shems-study: error: {exc}", file=sys.stderr)
        return 1
    record["elapsed_s"] = time.perf_counter() - started
    record["rotational_weighting"] = s.rotational
    record["track_coherence"] = base.road.track_coherence
    best = {k: v["value"] for k, v in record["best"]["parameters"].items()}
    header = (
        f"# shems-study calibrate: the best fit to {args.targets} ({record['message']}); rotational weighting "
        f"{s.rotational}; tracks {base.road.track_coherence}.\n# shems-sim --params this file runs fuzzy3 with the "
        f"fitted input scales; for fuzzy9 add "
        f"--law fuzzy9 --set z_scale=... --set v_scale=... with the law values below; evaluate with shems-rms "
        f"--rotational-weighting {s.rotational}.\n"
    )
    (out / "calibrated_car.yaml").write_text(header + yaml.safe_dump(car_document(base, best), sort_keys=False))
    (out / "calibration.json").write_text(json.dumps(record, indent=1) + "\n")
    print(f"shems-study calibrate: {record['message']}; wrote {out}/calibrated_car.yaml and calibration.json")
    return 0 if record["converged"] else 1
