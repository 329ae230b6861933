"""Per-mount evaluation time of the 81-rule law against scikit-fuzzy and pyfuzzylite."""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from shems_controller.fuzzy import MamdaniEngine
from shems_controller.rulebases import FUZZY9
from tests.oracles import pyfuzzylite_engine, skfuzzy_simulation


def per_call(fn, calls: int, repeats: int = 5) -> float:
    """Best of ``repeats`` averages over ``calls`` calls, s (the same rule for every contender)."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - start) / calls)
    return best


def main() -> None:
    rng = np.random.default_rng(0)
    pool = rng.uniform(-1.2, 1.2, size=(4096, 4, 2))  # fresh inputs on every call, for every contender
    counter = iter(range(10**9))

    def next_pairs() -> np.ndarray:
        return pool[next(counter) % len(pool)]

    ours = MamdaniEngine(FUZZY9)

    def ours_call():
        pairs = next_pairs()
        ours.evaluate(pairs[:, 0], pairs[:, 1])

    sk = skfuzzy_simulation(FUZZY9, points=401)  # its default cache on; every input is new anyway
    fl = pyfuzzylite_engine(FUZZY9, resolution=401)
    t_ours = per_call(ours_call, 3000) / 4
    t_sk = per_call(lambda: [sk(*np.clip(p, -1, 1)) for p in next_pairs()], 5) / 4
    t_fl = per_call(lambda: [fl(z, zd) for z, zd in next_pairs()], 20) / 4
    pairs = pool[:64].reshape(-1, 2)
    worst = max(abs(float(ours.evaluate(np.array([z]), np.array([zd]))[0]) - fl(z, zd)) for z, zd in pairs)
    print(
        f"per mount evaluation, 81 rules, 401-point output universe: shems {t_ours * 1e6:.1f} us, "
        f"scikit-fuzzy {t_sk * 1e3:.2f} ms, pyfuzzylite {t_fl * 1e3:.2f} ms"
    )
    print(
        f"ratios: {t_sk / t_ours:.0f}x scikit-fuzzy, {t_fl / t_ours:.0f}x pyfuzzylite "
        f"(max |diff| vs pyfuzzylite {worst:.1e})"
    )


if __name__ == "__main__":
    main()
