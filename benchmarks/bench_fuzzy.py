"""Per-mount evaluation time of the 81-rule law against scikit-fuzzy and pyfuzzylite."""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from shems_controller.fuzzy import MamdaniEngine  # noqa: E402
from shems_controller.rulebases import FUZZY9  # noqa: E402
from tests.oracles import pyfuzzylite_engine, skfuzzy_simulation  # noqa: E402


def per_call(fn, calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls


def main() -> None:
    rng = np.random.default_rng(0)
    pairs = rng.uniform(-1, 1, size=(4, 2))
    ours = MamdaniEngine(FUZZY9)
    t_ours = per_call(lambda: ours.evaluate(pairs[:, 0], pairs[:, 1]), 3000) / 4
    sk = skfuzzy_simulation(FUZZY9, points=401)
    t_sk = per_call(lambda: [sk(z, zd) for z, zd in pairs], 5) / 4
    fl = pyfuzzylite_engine(FUZZY9, resolution=401)
    t_fl = per_call(lambda: [fl(z, zd) for z, zd in pairs], 50) / 4
    worst = max(abs(float(ours.evaluate(np.array([z]), np.array([zd]))[0]) - fl(z, zd)) for z, zd in pairs)
    print(f"per mount evaluation, 81 rules: shems {t_ours * 1e6:.1f} us, scikit-fuzzy {t_sk * 1e3:.2f} ms, "
          f"pyfuzzylite {t_fl * 1e3:.2f} ms")
    print(f"ratios: {t_sk / t_ours:.0f}x scikit-fuzzy, {t_fl / t_ours:.0f}x pyfuzzylite (max |diff| {worst:.1e})")


if __name__ == "__main__":
    main()
