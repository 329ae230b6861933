"""Lockstep steps per second and real-time command ages: one host against three emulated hosts.

"One host" is ``launch_scripts/run_distributed.sh`` (three processes, discovery on localhost, Fast DDS's
default transports); "three namespaces" is ``launch_scripts/run_multihost.sh`` (three network
namespaces on one bridge, UDPv4 over veths, multicast discovery), and with ``tc netem`` delays of 1, 2
and 5 ms on the controller's link where the kernel has netem. Both scripts start plant, controller and
recorder with the same arguments; the figures are the plant's own: its final /shems/status (from the
log) has the steps, the wall time of the stepping loop and, in real time, the command-age histogram.
The machine is shared, so the variants alternate ``ROUNDS`` times and the medians are compared.
Needs root (network namespaces). Run: ``sudo .venv/bin/python benchmarks/bench_multihost.py``.
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from shems_msgs_py.log import read_log

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
ROUNDS = 5  # the machine is shared: single runs differ by 2x, five alternating rounds give a usable median
LOCKSTEP_S = 4.0  # simulated s per lockstep run: ~2 s of stepping, long against the start-up handshake
REALTIME_S = 5.0  # simulated s per real-time run: 5000 command ages
DELAYS = ("1ms", "2ms", "5ms")  # one-way, on both directions of the controller's link


def run(script: str, mode: str, duration: float, *extra: str) -> dict:
    """The plant's final status of one run of a launch script (fuzzy9)."""
    with tempfile.TemporaryDirectory() as out:
        env = dict(os.environ, PATH=f"{BIN}:{os.environ['PATH']}", ROS_DOMAIN_ID=str(random.randint(191, 215)))
        proc = subprocess.run(
            [
                "bash",
                str(ROOT / "launch_scripts" / script),
                "--law",
                "fuzzy9",
                "--mode",
                mode,
                "--duration",
                str(duration),
                "--out",
                out,
                *extra,
            ],
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        if proc.returncode:
            raise RuntimeError(f"{script} {extra} exited with {proc.returncode}: {proc.stderr.strip()}")
        return read_log(Path(out) / f"fuzzy9_{mode}.mcap", []).statuses[-1]


def steps_per_second(status: dict) -> float:
    if status["counters"]["failsafe_steps"]:
        raise RuntimeError(f"lockstep run had fail-safe steps: {status['counters']}")
    return status["counters"]["steps"] / status["wall_s"]


def ages(status: dict) -> str:
    """``p50/p99/max fs N``: the command ages (control periods of 1 ms) and the fail-safe steps of a run."""
    histogram = {int(k): v for k, v in status["command_age_steps"].items()}
    sample = np.repeat(list(histogram), list(histogram.values()))
    p50, p99 = np.percentile(sample, [50, 99])
    return f"{p50:.0f}/{p99:.0f}/{sample.max()} fs {status['counters']['failsafe_steps']}"


def netem_unavailable() -> str | None:
    """Why run_multihost.sh refuses --delay here, or None when it accepts it."""
    proc = subprocess.run(
        [
            "bash",
            str(ROOT / "launch_scripts/run_multihost.sh"),
            "--delay",
            "1ms",
            "--duration",
            "0.01",
            "--out",
            tempfile.mkdtemp(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=dict(os.environ, PATH=f"{BIN}:{os.environ['PATH']}", ROS_DOMAIN_ID="215"),
    )
    return proc.stderr.strip() if proc.returncode == 2 else None


def main() -> None:
    if os.geteuid() != 0:
        sys.exit("bench_multihost.py: needs root (network namespaces)")
    variants = {"one host": ("run_distributed.sh",), "three namespaces": ("run_multihost.sh",)}
    refused = netem_unavailable()
    if refused is None:
        variants.update({f"three namespaces, +{d} each way": ("run_multihost.sh", "--delay", d) for d in DELAYS})
    rates: dict[str, list[float]] = {name: [] for name in variants}
    realtime: dict[str, list[dict]] = {name: [] for name in variants}
    for _ in range(ROUNDS):
        for name, (script, *extra) in variants.items():
            rates[name].append(steps_per_second(run(script, "lockstep", LOCKSTEP_S, *extra)))
            realtime[name].append(run(script, "realtime", REALTIME_S, *extra))
    base = float(np.median(rates["one host"]))
    print(f"lockstep fuzzy9, {LOCKSTEP_S} s simulated, medians of {ROUNDS} alternating rounds")
    for name, values in rates.items():
        median = float(np.median(values))
        print(
            f"  {name:32s} {median:6.0f} steps/s  {1e6 / median:5.0f} us/step  {100 * median / base:4.0f} % of one host"
            f"   (rounds: {', '.join(f'{v:.0f}' for v in values)})"
        )
    print(f"real time at 1 kHz, fuzzy9, {REALTIME_S} s simulated, each round (command ages in control periods of 1 ms)")
    for name, statuses in realtime.items():
        print(f"  {name:32s} " + " | ".join(ages(status) for status in statuses))
    if refused is not None:
        print(f"  delays {', '.join(DELAYS)}: unavailable here ({refused})")


if __name__ == "__main__":
    main()
