"""``shems-sim``: batch simulation of one scenario under one damping law (no ROS).

Exit status: 0 the run completed; 1 the system failed to take the output (a full disk, a failing
stdout; a partial log is removed); 2 a bad option, parameter file, law setting or output path (nothing
is run, the message names the option, field or setting); 3 the run diverged (the message names the step and the
quantity; the log keeps every step before it and a ``failed`` status).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import reprlib
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from shems_controller.laws import DampingLaw, LawError, law_names
from shems_msgs_py.files import EXIT_ENVIRONMENT, output_status
from shems_plant.model import assemble
from shems_plant.modes import modes
from shems_plant.params import INT_MAX, ParameterError, VehicleParameters, from_document, read_yaml
from shems_plant.plausibility import integration_steps

#: Exit status of a run that diverged (2 is argparse's, and ours, for bad input).
EXIT_DIVERGED = 3


def _setting(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` -> (key, value); the value is JSON (number, string, list, true/null) or else a string."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value
    except ValueError as exc:  # an integer of more than 4300 digits
        raise argparse.ArgumentTypeError(f"{key}: {exc}") from None


def _duration(text: str) -> float:
    """A finite duration > 0, s (the step-count limit is checked with the parameters)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number of seconds > 0, got {text!r}")
    return value


def _log_path(text: str) -> str:
    """The log's path, not empty (``--out ""`` was 'cannot write the log : Is a directory')."""
    if not text:
        raise argparse.ArgumentTypeError("expected a file path, got an empty path")
    return text


def _seed(text: str) -> int:
    """A road seed in [0, 2^63 - 1]: numpy's default_rng refuses negatives, ROS parameters are int64."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if not 0 <= value <= INT_MAX:
        raise argparse.ArgumentTypeError(f"expected an integer in [0, 2^63 - 1], got {text!r}")
    return value


def _file_law(document: Any, path: str) -> tuple[Any, str | None, dict[str, Any]]:
    """Split a ``--params`` document into (vehicle/scenario part, law name, law settings).

    The optional top-level ``law: {name: LAW, SETTING: VALUE, ...}`` is what the study tool's tuning
    writes; the rest of the document overrides the vehicle and scenario defaults.
    """
    if not (isinstance(document, Mapping) and "law" in document):
        return document, None, {}
    rest = {k: v for k, v in document.items() if k != "law"}
    law = document["law"]
    if not isinstance(law, Mapping):
        raise ParameterError(
            f"{path}: law: expected a mapping {{name: LAW, SETTING: VALUE, ...}}, got {type(law).__name__}"
        )
    name = law.get("name")
    if not isinstance(name, str):
        raise ParameterError(
            f"{path}: law.name: expected a law name ({', '.join(law_names())}), got {reprlib.repr(name)}"
        )
    settings = {k: v for k, v in law.items() if k != "name"}
    bad = [k for k in settings if not isinstance(k, str)]
    if bad:
        raise ParameterError(f"{path}: law.{reprlib.repr(bad[0])}: a setting name must be a string")
    return rest, name, settings


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="shems-sim", description=__doc__.split(":", 1)[1].strip())
    p.add_argument(
        "--law",
        choices=law_names(),
        help="damping law (default: the --params file's law.name, else passive); replaces the file's "
        "law and its settings",
    )
    p.add_argument(
        "--set",
        dest="settings",
        type=_setting,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="law setting, e.g. --set z_scale=1.8e-3 --set c_constant=800; c_min/c_max narrow the "
        "damping range within mounts.c_semi_min..c_semi_max; over the file's law settings",
    )
    p.add_argument(
        "--params",
        metavar="FILE",
        help="YAML overriding the shipped vehicle/scenario defaults, with an optional top-level "
        "law: {name: LAW, SETTING: VALUE, ...}",
    )
    p.add_argument("--duration", type=_duration, help="simulated time, s (default from the parameters: 10)")
    p.add_argument("--seed", type=_seed, help="road seed, >= 0 (default from the parameters: 1)")
    p.add_argument("--out", type=_log_path, metavar="FILE.mcap", help="write the MCAP log here")
    p.add_argument("--modes", action="store_true", help="print the undamped modes and exit")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    overrides: dict[str, Any] = {}
    if args.duration is not None:
        overrides.setdefault("simulation", {})["duration"] = args.duration
    if args.seed is not None:
        overrides.setdefault("simulation", {})["seed"] = args.seed
    from .runner import law_for

    try:
        document = read_yaml(args.params) if args.params is not None else None
        document, file_law, settings = _file_law(document, args.params)
        params = from_document(document, overrides)
        if args.modes:
            return _print_modes(params, args.json)
        if args.law is not None and args.law != file_law:
            settings = {}
        law = law_for(params, args.law or file_law or "passive", {**settings, **dict(args.settings)})
    except (ParameterError, LawError) as exc:
        print(f"shems-sim: error: {exc}", file=sys.stderr)
        return 2
    return run(params, law, args.out, args.json, args.quiet)


def run(
    params: VehicleParameters, law: DampingLaw, out: str | None = None, as_json: bool = False, quiet: bool = False
) -> int:
    """Simulate, print the summary and return the exit status (0; 2 for a log path that cannot be written or
    a run beyond the limits; 1 for a log the system failed to take, a full disk; 3 for a run that diverged)."""
    from shems_plant.plant import DivergenceError

    from .runner import simulate

    def progress(k: int, n: int) -> None:
        print(f"\r  step {k}/{n} ({100 * k / n:.0f} %)", end="", file=sys.stderr, flush=True)

    long_run = params.simulation.duration >= 5 or integration_steps(params) >= 1e6  # ~1 min of wall time
    show = progress if long_run and not (quiet or as_json) else None
    try:
        result = simulate(params, law, out, show)
    except ParameterError as exc:
        print(f"shems-sim: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        status = output_status(exc)
        removed = ""
        if out and status == EXIT_ENVIRONMENT:  # opened and cut short (a full disk): not left looking like a log
            with contextlib.suppress(OSError):
                Path(out).unlink()
                removed = " (the partial log is removed)"
        print(f"\nshems-sim: error: cannot write the log {out}: {exc.strerror or exc}{removed}", file=sys.stderr)
        return status
    except DivergenceError as exc:
        kept = f"; the log {out} keeps steps 0..{exc.step - 1} and a failed status" if out else ""
        print(f"\nshems-sim: error: {exc}{kept}", file=sys.stderr)
        return EXIT_DIVERGED
    if show:
        print(file=sys.stderr)
    rms = np.sqrt(np.mean(result.body_accel**2, axis=0))
    summary = {
        "law": law.name,
        "settings": law.settings(),
        "steps": result.steps,
        "simulated_s": result.simulated,
        "wall_s": round(result.wall_time, 3),
        "real_time_factor": round(result.real_time_factor, 1),
        "body_accel_rms": {"z_b_m_s2": rms[0], "phi_rad_s2": rms[1], "theta_rad_s2": rms[2]},
        "c_semi_mean": float(result.c_semi.mean()),
        "c_semi_std": float(result.c_semi.std()),
        "log": str(result.log) if result.log else None,
    }
    if as_json:
        print(json.dumps(summary, indent=2))
    else:
        r, s = params.road, params.simulation
        print(
            f"shems-sim: {law.name} law, ISO 8608 class {r.road_class} at {r.speed_kmh} km/h, "
            f"{params.excitation.rpm:.0f} rpm, seed {s.seed}"
        )
        print(
            f"  {result.steps} steps ({result.simulated:g} s) in {result.wall_time:.2f} s wall, "
            f"{result.real_time_factor:.1f}x real time"
        )
        print(
            f"  unweighted r.m.s. body accel: z_b'' {rms[0]:.4f} m/s^2, phi'' {rms[1]:.4f} rad/s^2, "
            f"theta'' {rms[2]:.4f} rad/s^2"
        )
        print(f"  c_semi: mean {summary['c_semi_mean']:.1f} N s/m, std {summary['c_semi_std']:.1f} N s/m")
        if result.log:
            print(f"  log: {result.log}  (ISO 2631-1 figures: shems-rms {result.log})")
    return 0


def _print_modes(params, as_json: bool) -> int:
    found = modes(assemble(params))
    if as_json:
        print(
            json.dumps(
                [{"frequency_hz": m.frequency, "dominant": m.dominant, "share": m.share} for m in found], indent=2
            )
        )
    else:
        print("undamped modes (Hz, dominant coordinate, share of modal kinetic energy)")
        for m in found:
            print(f"  {m.frequency:7.3f}  {m.dominant:8s} {100 * m.share:5.1f} %")
    return 0


if __name__ == "__main__":
    from shems_msgs_py.commands import guarded

    sys.exit(guarded("shems-sim", main))
