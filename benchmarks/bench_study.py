"""Study engine throughput (simulated s per wall s) against the single-scenario batch, and its memory.

fuzzy9 with its default settings, 10 s default-scenario cases with seeds 1..N, for N = 1, 8, 64, 512 in one
process (``run_cases``) and, for N >= 64, in two processes (half the cases each, as a process pool runs
them); the peer is ``shems_sim.runner.simulate`` without a log, measured in the same run, alternating.
Peak RSS: a subprocess runs 1000 cases. Goals (issue 9): >= 500 sim s per wall s at N = 64 and >= 10x the
single-scenario batch; peak RSS <= 1 GiB at N = 1000.

    .venv/bin/python benchmarks/bench_study.py --plot /tmp/study_throughput.png

BLAS runs single-threaded (``OPENBLAS_NUM_THREADS=1``, set before NumPy is imported) for the engine and
the peer alike: the study parallelises over processes, and on a shared 2-core machine a second BLAS
thread per process only contends.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor

from shems_controller.laws import make_law
from shems_plant.params import defaults
from shems_sim.runner import simulate
from shems_study.engine import Case, run_cases

LAW = "fuzzy9"


def _cases(n: int, duration: float, first_seed: int = 1) -> list[Case]:
    p = defaults().replace(simulation={"duration": duration})
    return [Case(p.replace(simulation={"seed": s}), LAW, {}, {"seed": s}) for s in range(first_seed, first_seed + n)]


def single_rate(duration: float, runs: int) -> float:
    """Simulated s per wall s of the single-scenario batch (no log), over ``runs`` seeds."""
    p = defaults().replace(simulation={"duration": duration})
    start = time.perf_counter()
    for seed in range(1, runs + 1):
        simulate(p.replace(simulation={"seed": seed}), make_law(LAW, p.mounts.c_semi_min, p.mounts.c_semi_max))
    return runs * duration / (time.perf_counter() - start)


def _run(n: int, duration: float, first_seed: int) -> int:
    return len(run_cases(_cases(n, duration, first_seed)))


def engine_rate(n: int, duration: float, processes: int = 1) -> float:
    """Simulated s per wall s of ``run_cases`` on n cases, in one process or split over ``processes``."""
    if processes == 1:
        start = time.perf_counter()
        _run(n, duration, 1)
        return n * duration / (time.perf_counter() - start)
    with ProcessPoolExecutor(processes) as pool:
        pool.submit(_run, 1, 0.01, 1).result()  # workers started and imported before the clock runs
        share = -(-n // processes)
        start = time.perf_counter()
        futures = [pool.submit(_run, min(share, n - i * share), duration, 1 + i * share) for i in range(processes)]
        assert sum(f.result() for f in futures) == n
        return n * duration / (time.perf_counter() - start)


_RSS_SCRIPT = """
import json, resource, sys
sys.path.insert(0, {here!r})
from bench_study import _run
_run({cases}, {duration}, 1)
print(json.dumps(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024))
"""


def peak_rss(cases: int, duration: float) -> int:
    """Peak RSS (bytes) of a fresh process running ``cases`` cases."""
    script = _RSS_SCRIPT.format(here=os.path.dirname(os.path.abspath(__file__)), cases=cases, duration=duration)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plot", help="write the throughput plot (PNG) here")
    parser.add_argument("--sizes", default="1,8,64,512", help="numbers of cases N (default 1,8,64,512)")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated s per case (default 10)")
    parser.add_argument("--single-runs", type=int, default=2, help="single-scenario runs per round (default 2)")
    parser.add_argument("--rss-cases", type=int, default=1000, help="cases of the memory run (0: skip)")
    parser.add_argument("--rss-duration", type=float, default=10.0, help="simulated s per case of the memory run")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]

    _run(2, 0.2, 1)  # warm-up (imports, caches)
    single, rates, rates2 = [], {}, {}
    for n in sizes:  # the peer alternates with the engine, so both see the same machine load
        single.append(single_rate(args.duration, args.single_runs))
        rates[n] = engine_rate(n, args.duration)
        if n >= 64:
            rates2[n] = engine_rate(n, args.duration, processes=2)
        two = f", 2 processes {rates2[n]:7.1f} ({rates2[n] / single[-1]:5.1f}x)" if n in rates2 else ""
        print(
            f"N = {n:4d}: {rates[n]:7.1f} sim s per wall s ({rates[n] / single[-1]:5.1f}x the single-scenario "
            f"batch, {single[-1]:.1f} sim s per wall s){two}",
            flush=True,
        )
    peer = sorted(single)[len(single) // 2]
    print(
        f"single-scenario batch (shems-sim core, no log), median of {len(single)} rounds: {peer:.1f} sim s per wall s"
    )
    if args.rss_cases:
        rss = peak_rss(args.rss_cases, args.rss_duration)
        print(f"peak RSS, {args.rss_cases} cases x {args.rss_duration:g} s: {rss / 2**20:.0f} MiB (goal <= 1024 MiB)")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        ax.loglog(sizes, [rates[n] for n in sizes], "o-", label="run_cases, 1 process")
        if rates2:
            ax.loglog(list(rates2), list(rates2.values()), "s--", label="run_cases, 2 processes")
        ax.axhline(peer, color="grey", ls=":", label="single-scenario batch (shems-sim core)")
        ax.axhline(500.0, color="red", ls="-.", lw=0.8, label="goal at N = 64")
        ax.set_xlabel("cases N (fuzzy9, 10 s each)")
        ax.set_ylabel("simulated s per wall s")
        ax.set_title("Study engine throughput")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"plot: {args.plot}")


if __name__ == "__main__":
    main()
