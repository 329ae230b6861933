"""Plant step cost (issues 18, 21): this checkout's engine against the previous one, alternating in the same run.

The previous engine is ``shems_plant/plant.py`` of a base commit (``--before``, default 4e88d4f: two Newmark steps
per control period as (34 x 40) products on [q; v; a; F]), read with ``git show`` and loaded as a module beside
this checkout's; the rest of the code (inputs, model, law) is this checkout's for both. Per control period,
process time, N default-scenario cars (seeds 1..N) in one batch:

- ``integrate``: ``BatchPlant._integrate`` alone, with a new random damping every period (as the fuzzy laws give)
  and with one held constant (the damping block built once);
- ``closed loop``: ``observe()``, the fuzzy9 law and ``advance()``, as the study engine steps a batch.

Best of ``--rounds`` alternating rounds. BLAS single-threaded, as the commands run it.

    .venv/bin/python benchmarks/bench_step.py --sizes 1 128 1024
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import importlib.util
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np

from shems_controller.laws import make_law, stack_laws
from shems_plant import plant as current
from shems_plant.params import defaults

ROOT = Path(__file__).resolve().parents[1]


def previous_engine(revision: str) -> ModuleType:
    """``shems_plant/plant.py`` of ``revision`` as the module ``shems_plant._previous_plant`` (its relative
    imports resolve to this checkout's ``shems_plant``)."""
    source = subprocess.run(
        ["git", "show", f"{revision}:shems_plant/plant.py"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as file:
        file.write(source)
    name = "shems_plant._previous_plant"
    spec = importlib.util.spec_from_file_location(name, file.name)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    os.unlink(file.name)
    return module


def _cars(n: int, periods: int) -> list:
    p = defaults().replace(simulation={"duration": periods * defaults().simulation.control_period})
    return [p.replace(simulation={"seed": seed}) for seed in range(1, n + 1)]


def _timed(run: Callable[[], None], periods: int) -> float:
    start = time.process_time()
    run()
    return (time.process_time() - start) / periods


def measure(engines: dict[str, ModuleType], n: int, periods: int, rounds: int) -> dict[tuple[str, str], float]:
    """Best process time per control period (s) of each engine for each kind of run."""
    cars = _cars(n, periods)
    rng = np.random.default_rng(0)
    varying = rng.uniform(0.0, 2000.0, (periods, n, 4))
    held = np.full((periods, n, 4), 700.0)
    best: dict[tuple[str, str], float] = {}
    for _ in range(rounds):
        for name, engine in engines.items():
            for kind, commands in (("integrate, damping varying", varying), ("integrate, damping held", held)):
                plant = engine.BatchPlant(cars)

                def integrate(plant=plant, commands=commands) -> None:
                    for c_semi in commands:
                        plant._integrate(c_semi)

                t = _timed(integrate, periods)
                best[(kind, name)] = min(best.get((kind, name), np.inf), t)
            plant = engine.BatchPlant(cars)
            law = stack_laws([make_law("fuzzy9", 0.0, 2000.0) for _ in cars])

            def closed_loop(plant=plant, law=law) -> None:
                while not plant.finished:
                    o = plant.observe()
                    plant.advance(law(o.z_rel, o.zdot_rel, o.zdot_engine))

            t = _timed(closed_loop, periods)
            best[("closed loop, fuzzy9", name)] = min(best.get(("closed loop, fuzzy9", name), np.inf), t)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", default="4e88d4f", help="base commit of the previous engine (default 4e88d4f)")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 128, 1024], help="batch sizes N")
    parser.add_argument("--periods", type=int, default=1000, help="control periods per measurement (N = 1)")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    engines = {"previous": previous_engine(args.before), "now": current}
    print(f"per control period, process time, best of {args.rounds} alternating rounds; previous = {args.before}")
    print(f"{'N':>5} {'run':<28} {'previous, us':>13} {'now, us':>9} {'ratio':>6}")
    for n in args.sizes:
        periods = max(200, args.periods // n)
        best = measure(engines, n, periods, args.rounds)
        for kind in dict.fromkeys(kind for kind, _ in best):
            before, now = best[(kind, "previous")], best[(kind, "now")]
            print(f"{n:>5} {kind:<28} {before * 1e6:>13.1f} {now * 1e6:>9.1f} {before / now:>5.2f}x")


if __name__ == "__main__":
    main()
