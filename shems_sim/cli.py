"""``shems-sim``: batch simulation of one scenario under one damping law (no ROS)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, Sequence

import numpy as np

from shems_controller.laws import LawError, law_names, make_law
from shems_plant.model import assemble
from shems_plant.modes import modes
from shems_plant.params import ParameterError, load


def _setting(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="shems-sim", description=__doc__.split(":", 1)[1].strip())
    p.add_argument("--law", default="passive", choices=law_names(), help="damping law (default passive)")
    p.add_argument("--set", dest="settings", type=_setting, action="append", default=[], metavar="KEY=VALUE",
                   help="law setting, e.g. --set z_scale=1.8e-3 --set c_constant=800")
    p.add_argument("--params", metavar="FILE", help="YAML overriding the shipped vehicle/scenario defaults")
    p.add_argument("--duration", type=float, help="simulated time, s (default from the parameters: 10)")
    p.add_argument("--seed", type=int, help="road seed (default from the parameters: 1)")
    p.add_argument("--out", metavar="FILE.mcap", help="write the MCAP log here")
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
    try:
        params = load(args.params, overrides)
        if args.modes:
            return _print_modes(params, args.json)
        law = make_law(args.law, params.mounts.c_semi_min, params.mounts.c_semi_max, **dict(args.settings))
    except (ParameterError, LawError) as exc:
        print(f"shems-sim: error: {exc}", file=sys.stderr)
        return 2
    from .runner import simulate

    def progress(k: int, n: int) -> None:
        print(f"\r  step {k}/{n} ({100 * k / n:.0f} %)", end="", file=sys.stderr, flush=True)

    show = None if (args.quiet or args.json or params.simulation.duration < 5) else progress
    try:
        result = simulate(params, law, args.out, show)
    except OSError as exc:
        print(f"\nshems-sim: error: cannot write the log {args.out}: {exc}", file=sys.stderr)
        return 2
    if show:
        print(file=sys.stderr)
    rms = np.sqrt(np.mean(result.body_accel**2, axis=0))
    summary = {
        "law": law.name, "settings": law.settings(), "steps": result.steps, "simulated_s": result.simulated,
        "wall_s": round(result.wall_time, 3), "real_time_factor": round(result.real_time_factor, 1),
        "body_accel_rms": {"z_b_m_s2": rms[0], "phi_rad_s2": rms[1], "theta_rad_s2": rms[2]},
        "c_semi_mean": float(result.c_semi.mean()), "c_semi_std": float(result.c_semi.std()),
        "log": str(result.log) if result.log else None,
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        r, s = params.road, params.simulation
        print(f"shems-sim: {law.name} law, ISO 8608 class {r.road_class} at {r.speed_kmh} km/h, "
              f"{params.excitation.rpm:.0f} rpm, seed {s.seed}")
        print(f"  {result.steps} steps ({result.simulated:g} s) in {result.wall_time:.2f} s wall, "
              f"{result.real_time_factor:.1f}x real time")
        print(f"  unweighted r.m.s. body accel: z_b'' {rms[0]:.4f} m/s^2, phi'' {rms[1]:.4f} rad/s^2, "
              f"theta'' {rms[2]:.4f} rad/s^2")
        print(f"  c_semi: mean {summary['c_semi_mean']:.1f} N s/m, std {summary['c_semi_std']:.1f} N s/m")
        if result.log:
            print(f"  log: {result.log}  (ISO 2631-1 figures: shems-rms {result.log})")
    return 0


def _print_modes(params, as_json: bool) -> int:
    found = modes(assemble(params))
    if as_json:
        print(json.dumps([{"frequency_hz": m.frequency, "dominant": m.dominant, "share": m.share} for m in found], indent=2))
    else:
        print("undamped modes (Hz, dominant coordinate, share of modal kinetic energy)")
        for m in found:
            print(f"  {m.frequency:7.3f}  {m.dominant:8s} {100 * m.share:5.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
