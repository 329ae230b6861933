"""Reading a log and computing the ISO 2631-1 metrics from its body accelerations, step by step.

    python examples/read_log.py run.mcap

The building blocks that ``shems-rms`` combines: :func:`read_log` (typed samples per topic), the
frequency weightings (Wk vertical, We rotational, ISO 2631-1), the metrics of a weighted signal
(r.m.s., VDV, MTVV, crest factor) and the point vibration total value a_v. The weighting filters start in
the stationary state the plant started in, rebuilt from the run_info's parameters (the run's excitation
lines, :func:`stationary_body`, through :func:`stationary_zi`), as ``shems-rms`` does; a log without
``plant_start`` is weighted from rest. Prints ``name = value``.
"""

from __future__ import annotations

import sys

import numpy as np

from shems_analysis.iso2631 import sos, stationary_zi, weighted
from shems_analysis.metrics import combined, signal_metrics
from shems_msgs_py.contract import BODY_ACCEL
from shems_msgs_py.log import read_log
from shems_plant.params import from_dict
from shems_plant.plant import PLANT_START, stationary_body


def main(argv: list[str] | None = None) -> None:
    path = (sys.argv[1:] if argv is None else argv)[0]
    content = read_log(path, [BODY_ACCEL])  # decode only the body channel
    for problem in content.warnings:
        print(f"warning: {problem}", file=sys.stderr)
    samples = sorted(content.samples[BODY_ACCEL], key=lambda s: s.step)
    t = np.array([s.t for s in samples])  # s
    body = np.array([s.body for s in samples])  # (n, 3): z_b'' m/s^2, pitch phi'' and roll theta'' rad/s^2
    fs = 1.0 / float(np.median(np.diff(t)))  # Hz, one sample per control step
    law = content.run_info["law"] if content.run_info else {"name": "unknown"}
    print(
        f"{path}: law {law['name']}, {len(samples)} body samples at {fs:g} Hz, {sum(content.counts.values())} messages"
    )

    info = content.run_info or {}
    start = stationary_body(from_dict(info["parameters"])) if info.get("plant_start") == PLANT_START else None
    figures = {}
    for name, column, weighting in (("a_wb", 0, "Wk"), ("a_wphi", 1, "We"), ("a_wtheta", 2, "We")):
        zi = None  # from rest
        if start is not None:  # the run's lines: (omega rad/s, real and imaginary parts of the phasors)
            omega, a_re, a_im = start
            zi = stationary_zi(sos(weighting, fs), omega, 1.0 / fs, a_re[:, column], a_im[:, column], samples[0].step)
        m = signal_metrics(weighted(body[:, column], weighting, fs, zi), fs)
        figures[name] = m.rms
        print(f"{name} = {m.rms:.12g}")
        print(f"{name}_vdv = {m.vdv:.12g}")
        print(f"{name}_mtvv = {m.mtvv:.12g}")
        print(f"{name}_crest = {m.crest_factor:.12g}")
    # roll (theta) and pitch (phi) enter a_v with their own factors
    print(f"a_v = {combined(figures['a_wb'], figures['a_wtheta'], figures['a_wphi']):.12g}")


if __name__ == "__main__":
    main()
