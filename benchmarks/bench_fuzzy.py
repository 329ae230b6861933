"""Fuzzy9 (Table 2, 81 rules) evaluation: the engine per batch against its previous implementation, and per
mount against scikit-fuzzy and pyfuzzylite. CPU time (``time.process_time``), fresh inputs on every call,
best of 5 rounds, contenders alternating within each round.

Usage: ``python benchmarks/bench_fuzzy.py [--skip-libraries]``
"""

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from shems_controller.fuzzy import MamdaniEngine, RuleBase
from shems_controller.laws import make_law
from shems_controller.rulebases import FUZZY9
from tests.oracles import pyfuzzylite_engine, skfuzzy_simulation

BATCHES = (4, 256, 2048)  # one car (4 mounts), 64 cars, 512 cars


class PreviousMamdaniEngine:
    """The exact-centroid path of the engine before the quarter-cell tables (the peer of this benchmark):
    set strengths scattered into (B, n_out) with ``np.maximum.at``, then the closed form over all sets and
    intervals of every row."""

    def __init__(self, rules: RuleBase) -> None:
        n = len(rules.input_labels)
        self._in_half = 2.0 / (n - 1)
        lo, hi = rules.output_range
        centres = np.asarray(rules.output_centres)
        intervals = centres.size - 1
        self._spacing = (hi - lo) / intervals
        self._set_weights = np.r_[1.0, np.full(intervals - 1, 2.0), 1.0]
        self._set_moment_weights = self._set_weights * centres
        self._midpoints = centres[:-1] + 0.5 * self._spacing
        self._conclusion = np.array([rules.output_labels.index(c) for row in rules.table for c in row])
        self._n_in = n
        self._zdot_side, self._z_side = np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1])
        self._rule_offsets = (self._zdot_side * n + self._z_side)[:, None]
        self._n_out = centres.size
        self._centre = 0.5 * (lo + hi)

    def strengths(self, z: np.ndarray, zdot: np.ndarray) -> np.ndarray:
        count, n = z.size, self._n_in
        both = np.concatenate([zdot, z])
        if not np.isfinite(both).all():
            raise ValueError("fuzzy inputs must be finite (got NaN or inf)")
        position = (np.minimum(np.maximum(both, -1.0), 1.0) + 1.0) / self._in_half
        lower = np.minimum(position.astype(np.intp), n - 2)
        upper_mu = position - lower
        rule = lower[:count] * n + lower[count:]
        mu = np.stack([1.0 - upper_mu, upper_mu])
        firing = np.minimum(mu[self._zdot_side, :count], mu[self._z_side, count:])
        index = np.arange(0, count * self._n_out, self._n_out) + self._conclusion[rule + self._rule_offsets]
        strength = np.zeros((count, self._n_out))
        np.maximum.at(strength.reshape(-1), index.ravel(), firing.ravel())
        return strength

    def _exact_integrals(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = s.shape[1]
        P = s - 0.5 * s * s
        T = np.minimum(s[:, :-1], s[:, 1:])
        np.minimum(T, 0.5, out=T)
        T -= T * T
        parts = np.empty((2, s.shape[0], 2 * n - 1))
        np.multiply(P, self._set_weights, out=parts[0, :, :n])
        np.negative(T, out=parts[0, :, n:])
        np.multiply(P, self._set_moment_weights, out=parts[1, :, :n])
        np.multiply(T, -self._midpoints, out=parts[1, :, n:])
        area, moment = parts.sum(axis=-1)
        first, last = s[:, 0], s[:, -1]
        moment += self._spacing * (
            (first * (0.5 - first * (0.5 - first / 6.0))) - (last * (0.5 - last * (0.5 - last / 6.0)))
        )
        return area, moment

    def evaluate(self, z: np.ndarray, zdot: np.ndarray) -> np.ndarray:
        z, zdot = np.asarray(z, dtype=float), np.asarray(zdot, dtype=float)
        if z.shape != zdot.shape:
            z, zdot = np.broadcast_arrays(z, zdot)
        shape, count = z.shape, z.size
        area, moment = self._exact_integrals(self.strengths(z.ravel(), zdot.ravel()))
        out = np.full(count, self._centre)
        np.divide(moment, area, out=out, where=area > 0.0)
        return out.reshape(shape)


def best_per_call(contenders: dict[str, Callable[[], object]], calls: int, rounds: int = 5) -> dict[str, float]:
    """Best over ``rounds`` of the mean CPU time per call, s; the contenders alternate within each round."""
    best = dict.fromkeys(contenders, float("inf"))
    for _ in range(rounds):
        for name, fn in contenders.items():
            start = time.process_time()
            for _ in range(calls):
                fn()
            best[name] = min(best[name], (time.process_time() - start) / calls)
    return best


def fresh(pool: np.ndarray) -> Callable[[], np.ndarray]:
    """The pool's entries in turn, so that no contender sees the same inputs twice in a row."""
    state = {"i": 0}

    def take() -> np.ndarray:
        state["i"] = (state["i"] + 1) % len(pool)
        return pool[state["i"]]

    return take


def batch_row(batch: int, pool: np.ndarray) -> str:
    """Engine and law (FuzzyLaw.damping_batch) against the previous ones on batches of ``batch`` pairs."""
    ours, previous = MamdaniEngine(FUZZY9), PreviousMamdaniEngine(FUZZY9)
    law = make_law("fuzzy9", 0.0, 2000.0)
    z_scale, v_scale = law.z_scale, law.v_scale  # type: ignore[attr-defined]
    lo, hi = FUZZY9.output_range
    worst = max(float(np.abs(ours.evaluate(*p) - previous.evaluate(*p)).max()) for p in pool[:16])
    calls = max(20, 20000 // batch)
    pairs = fresh(pool)
    raw = fresh(pool * np.array([z_scale, v_scale])[:, None])  # (z_rel, zdot_rel) in m and m/s

    def previous_law() -> np.ndarray:  # the previous damping_batch: previous engine, mapped and clipped
        z_rel, zdot_rel = raw()
        u = previous.evaluate(z_rel / z_scale, zdot_rel / v_scale)
        gain = (law.c_max - law.c_min) / (hi - lo)
        return np.minimum(np.maximum(gain * (u - lo) + law.c_min, law.c_min), law.c_max)

    def our_law() -> np.ndarray:
        z_rel, zdot_rel = raw()
        return law.damping_batch(z_rel, zdot_rel, zdot_rel)

    engines = best_per_call(
        {"ours": lambda: ours.evaluate(*pairs()), "previous": lambda: previous.evaluate(*pairs())}, calls
    )
    laws = best_per_call({"ours": our_law, "previous": previous_law}, calls)
    return (
        f"{batch:>6} {engines['ours'] * 1e6:>9.1f} {engines['previous'] * 1e6:>9.1f} "
        f"{engines['previous'] / engines['ours']:>5.1f}x {laws['ours'] * 1e6:>9.1f} {laws['previous'] * 1e6:>9.1f} "
        f"{laws['previous'] / laws['ours']:>5.1f}x  {worst:.1e}"
    )


def engine_batches(rng: np.random.Generator) -> None:
    """Exact centroid per call and per law call at each batch size, inputs up to 1.2 x the universe."""
    print("exact centroid, CPU us per call (B input pairs; law = normalisation + engine + map onto [c_min, c_max])")
    print(f"{'B':>6} {'engine':>9} {'previous':>9} {'ratio':>6} {'law':>9} {'previous':>9} {'ratio':>6}  max |diff|")
    for batch in BATCHES:
        print(batch_row(batch, rng.uniform(-1.2, 1.2, size=(max(16, 65536 // batch), 2, batch))))


def libraries(rng: np.random.Generator) -> None:
    """Per mount evaluation (B = 4 per call) against scikit-fuzzy and pyfuzzylite on a 401-point universe."""
    pool = rng.uniform(-1.2, 1.2, size=(4096, 4, 2))
    pairs = fresh(pool)
    ours = MamdaniEngine(FUZZY9)
    sk = skfuzzy_simulation(FUZZY9, points=401)  # its default cache on; every input is new anyway
    fl = pyfuzzylite_engine(FUZZY9, resolution=401)

    def ours_call() -> None:
        p = pairs()
        ours.evaluate(p[:, 0], p[:, 1])

    t_ours = best_per_call({"ours": ours_call}, 3000)["ours"] / 4
    t_sk = best_per_call({"sk": lambda: [sk(*np.clip(p, -1, 1)) for p in pairs()]}, 5)["sk"] / 4
    t_fl = best_per_call({"fl": lambda: [fl(z, zd) for z, zd in pairs()]}, 20)["fl"] / 4
    flat = pool[:64].reshape(-1, 2)
    worst = max(abs(float(ours.evaluate(np.array([z]), np.array([zd]))[0]) - fl(z, zd)) for z, zd in flat)
    print(
        f"per mount evaluation, 81 rules, 401-point output universe: shems {t_ours * 1e6:.1f} us, "
        f"scikit-fuzzy {t_sk * 1e3:.2f} ms, pyfuzzylite {t_fl * 1e3:.2f} ms"
    )
    print(
        f"ratios: {t_sk / t_ours:.0f}x scikit-fuzzy, {t_fl / t_ours:.0f}x pyfuzzylite "
        f"(max |diff| vs pyfuzzylite {worst:.1e})"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-libraries", action="store_true", help="only the batch comparison")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    engine_batches(rng)
    if not args.skip_libraries:
        libraries(rng)


if __name__ == "__main__":
    main()
