"""Batch simulator speed: real-time factor of the default scenario and ratio to a solve_ivp reference."""

import time

import numpy as np
from scipy.integrate import solve_ivp

from shems_controller.laws import make_law
from shems_plant.params import defaults
from shems_plant.plant import Plant, generalised_force
from shems_sim.runner import simulate


def reference_seconds(params, seconds: float) -> float:
    """The same model with solve_ivp (RK45, rtol 1e-6) restarted every control period (ZOH damping)."""
    plant = Plant(params)
    m = plant.model
    n = 10
    M_inv = np.linalg.inv(m.M)
    C = m.damping(np.zeros(4))

    def rhs(t, y):
        road, rate = plant.road.sample(t, 1.0, 1)
        force = generalised_force(m, road, rate, plant.engine.sample(np.array([t])))[0]
        return np.concatenate([y[n:], M_inv @ (force - m.K @ y[:n] - C @ y[n:])])

    y = np.concatenate([plant.q_static, np.zeros(n)])
    steps = round(seconds / plant.control_period)
    start = time.perf_counter()
    for k in range(steps):
        t0 = k * plant.control_period
        y = solve_ivp(rhs, (t0, t0 + plant.control_period), y, rtol=1e-6, atol=1e-9).y[:, -1]
    return time.perf_counter() - start


def main() -> None:
    params = defaults()
    law = make_law("passive", 0.0, 2000.0)
    simulate(params.replace(simulation={"duration": 0.5}), law)  # warm-up
    with_log = simulate(params, law, "/tmp/bench_plant.mcap")
    without = simulate(params, law)
    ref_1s = reference_seconds(params, 1.0)
    print(
        f"batch, 10 s default scenario, passive law, MCAP log written: {with_log.wall_time:.3f} s wall, "
        f"{with_log.real_time_factor:.1f}x real time"
    )
    print(
        f"batch, same, no log:                                         {without.wall_time:.3f} s wall, "
        f"{without.real_time_factor:.1f}x real time"
    )
    print(
        f"solve_ivp reference per control period: {ref_1s:.2f} s per simulated s "
        f"-> shems (with log) is {ref_1s * 10 / with_log.wall_time:.0f}x faster"
    )


if __name__ == "__main__":
    main()
