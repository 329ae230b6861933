"""One batch run with the Python API: the default scenario under a law by name, its log and its figures.

    python examples/batch_run.py [--law fuzzy9] [--duration 2] [--out run.mcap]

Prints ``name = value`` lines: the unweighted r.m.s. body accelerations (as ``shems-sim`` reports them)
and the ISO 2631-1 weighted figures of the log (as ``shems-rms`` reports them).
"""

from __future__ import annotations

import argparse

import numpy as np

from shems_analysis.report import evaluate
from shems_controller.laws import make_law
from shems_plant.params import load
from shems_sim.runner import simulate


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--law", default="fuzzy9")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time, s")
    parser.add_argument("--out", default="batch_run.mcap", help="the MCAP log")
    args = parser.parse_args(argv)

    params = load(None, {"simulation": {"duration": args.duration}})  # shipped defaults, one override
    law = make_law(args.law, params.mounts.c_semi_min, params.mounts.c_semi_max)  # default settings
    result = simulate(params, law, args.out)
    print(
        f"{law.name}: {result.steps} steps, {result.simulated:g} s simulated, {result.real_time_factor:.0f}x real time"
    )

    rms = np.sqrt(np.mean(result.body_accel**2, axis=0))  # unweighted, over every step
    for name, value in zip(("z_b_m_s2", "phi_rad_s2", "theta_rad_s2"), rms):
        print(f"{name} = {value:.12g}")
    print(f"c_semi_mean = {result.c_semi.mean():.12g}")

    figures = evaluate(args.out)  # ISO 2631-1 from the log: Wk on z_b'', We on pitch and roll
    for name, metrics in figures.metrics.items():
        print(f"{name} = {metrics.rms:.12g}")
    print(f"a_v = {figures.a_v:.12g}")


if __name__ == "__main__":
    main()
