"""Spectral ride prediction for one damping value (goal <= 0.2 s) against two peers measured in the same run:
1 s of the default scenario in the batch simulator (the time-domain way to the same figure needs many
such seconds) and numpy's batched solve of the same size (the prediction's 10 x 10 complex systems)."""

import time

import numpy as np

from shems_analysis.spectral import DEFAULT_POINTS, predict_ride
from shems_controller.laws import make_law
from shems_plant.params import defaults
from shems_sim.runner import simulate


def best(fn, repeat: int = 7) -> float:
    """Best wall time of ``repeat`` calls, s."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    params = defaults()
    one_second = params.replace(simulation={"duration": 1.0})
    law = make_law("constant", 0.0, 2000.0, c_constant=1000.0)
    predict_ride(params, 1000.0)  # warm-up (imports, caches)
    t_predict = best(lambda: predict_ride(params, 1000.0))
    t_simulated = best(lambda: predict_ride(params, 1000.0, spectrum="lines", as_simulated=True))
    t_run = best(lambda: simulate(one_second, law), repeat=3)
    n = DEFAULT_POINTS + 25  # grid plus band edges
    rng = np.random.default_rng(0)
    a = rng.normal(size=(n, 10, 10)) + 1j * rng.normal(size=(n, 10, 10))
    b = rng.normal(size=(n, 10, 7)) + 0j
    t_solve = best(lambda: np.linalg.solve(a, b))
    print(f"prediction, one damping, continuous ({DEFAULT_POINTS} points): {1e3 * t_predict:7.2f} ms  (goal <= 200 ms)")
    print(f"prediction, one damping, simulated expectation (400 lines): {1e3 * t_simulated:7.2f} ms")
    print(
        f"peer: 1 s batch simulation of the default scenario:     {1e3 * t_run:7.2f} ms -> prediction is "
        f"{t_run / t_predict:.1f}x faster than 1 simulated second"
    )
    print(
        f"peer: numpy solve of {n} complex 10x10 systems, 7 RHS:  {1e3 * t_solve:7.2f} ms -> prediction costs "
        f"{t_predict / t_solve:.1f}x the bare solve"
    )


if __name__ == "__main__":
    main()
