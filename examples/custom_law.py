"""A damping law defined in a script and used in a batch run, without installing anything.

    python examples/custom_law.py [--slope 2e6] [--duration 2] [--out custom_law.mcap]

The law: amplitude-dependent damping, ``c_semi = clip(c_min + slope |z_rel|, c_min, c_max)`` per mount
(N s/m; z_rel the mount's relative displacement, m; slope in N s/m per m of displacement): soft at
small amplitudes (engine idle shake stays isolated), hard at large ones (road-induced engine bounce is
damped), the characteristic a hydraulic mount's inertia track gives passively. With the default slope
2e6 (N s/m)/m the damping reaches 1200 N s/m at 0.6 mm, about the r.m.s. z_rel of the default scenario.
To make it available by name to ``shems-sim``, the nodes and studies, package it as in examples/custom_law/.
"""

from __future__ import annotations

import argparse

import numpy as np

from shems_analysis.report import evaluate
from shems_controller.laws import DampingLaw, Setting
from shems_plant.params import load
from shems_sim.runner import simulate


class AmplitudeLaw(DampingLaw):
    """c_semi = clip(c_min + slope |z_rel|, c_min, c_max), N s/m."""

    name = "amplitude"
    SETTINGS = (Setting("slope", float, 2.0e6, "damping per metre of relative displacement, N s/m per m", 0.0),)

    def damping_batch(self, z_rel: np.ndarray, zdot_rel: np.ndarray, zdot_engine: np.ndarray) -> np.ndarray:
        return np.clip(self.c_min + self.slope * np.abs(z_rel), self.c_min, self.c_max)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slope", type=float, default=2.0e6, help="N s/m per m")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time, s")
    parser.add_argument("--out", default="custom_law.mcap", help="the MCAP log")
    args = parser.parse_args(argv)

    params = load(None, {"simulation": {"duration": args.duration}})
    law = AmplitudeLaw(params.mounts.c_semi_min, params.mounts.c_semi_max, slope=args.slope)  # validated
    result = simulate(params, law, args.out)
    print(f"{law.name} {law.settings()}: {result.steps} steps")
    print(f"c_semi_mean = {result.c_semi.mean():.12g}")
    figures = evaluate(args.out)
    for name, metrics in figures.metrics.items():
        print(f"{name} = {metrics.rms:.12g}")
    print(f"a_v = {figures.a_v:.12g}")


if __name__ == "__main__":
    main()
