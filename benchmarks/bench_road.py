"""ISO 8608 road synthesis (``RoadProfile.sample``, eq. 12): CPU time per simulated second per scenario,
the chirp-z sampler against the block angle-addition sampler it replaced (``block_sample_before``, copied
here as the peer), rates off and on, alternating in the same run, best of ``--repeat`` rounds (goal: >= 5x).

A scenario is sampled as the plant does: chunks of ``_CHUNK`` (8192) integration steps at ``t0 = j0 h``, the
last chunk shorter (10 s at h = 0.5 ms: 8192 + 8192 + 3617 samples). "warm": the chirp plan is cached (a
study's scenarios share the road grid); "cold": the cache is cleared before every scenario (every scenario
has a grid of its own, e.g. its own speed), so each pays its two plans. BLAS single-threaded (the old
sampler is one GEMM), set before NumPy is imported, as in bench_study.py. CPU time is user + system: the
system part is mostly page faults on temporaries of a few 100 kB that glibc's allocator hands back to the
system after each call (both samplers pay them; their share varies with the allocator's state).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import math
import resource
from collections.abc import Callable

import numpy as np

from shems_plant import excitation
from shems_plant.excitation import RoadProfile
from shems_plant.params import defaults
from shems_plant.plant import _CHUNK


def block_sample_before(
    profile: RoadProfile, t0: float, h: float, count: int, rates: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """The sampler before the chirp-z transform (verbatim but for ``self`` -> ``profile``): block angle
    addition and one real GEMM of the (block x 2N) offset basis with the (2N x blocks) coefficients."""
    block = max(1, math.isqrt(count))
    n_blocks = -(-count // block)
    offset_angle = np.outer(np.arange(block) * h, profile.omega)  # (block, N)
    basis = np.hstack([np.cos(offset_angle), np.sin(offset_angle)])  # (block, 2N)
    starts = t0 + h * block * np.arange(n_blocks)  # (n_blocks,)
    # block angles omega s_b + psi_w, psi_w = phase - omega delay_w, by the same angle addition: the
    # cosines of omega s_b are shared by the four wheels
    start_angle = np.outer(profile.omega, starts)[:, None, :]  # (N, 1, n_blocks)
    cos_s, sin_s = np.cos(start_angle), np.sin(start_angle)
    psi = (profile.phase - profile.omega[None, :] * profile.delay[:, None]).T[:, :, None]  # (N, 4, 1)
    cos_p, sin_p = np.cos(psi), np.sin(psi)
    amplitude = profile.amplitude[:, None, None]
    a_cos = amplitude * (cos_s * cos_p - sin_s * sin_p)  # A cos(omega s_b + psi), (N, 4, n_blocks)
    a_sin = amplitude * (sin_s * cos_p + cos_s * sin_p)
    n, signals = profile.omega.size, 8 if rates else 4
    coeff = np.empty((2 * n, signals, n_blocks))  # rows: cos then sin offsets; columns: signal, block
    coeff[:n, :4], coeff[n:, :4] = a_cos, -a_sin  # heights
    if rates:  # d/dt of the heights
        w = profile.omega[:, None, None]
        coeff[:n, 4:], coeff[n:, 4:] = -w * a_sin, -w * a_cos
    total = basis @ coeff.reshape(2 * n, signals * n_blocks)  # (block, signals * n_blocks)
    total = total.reshape(block, signals, n_blocks).transpose(1, 2, 0).reshape(signals, -1)[:, :count].T
    heights = total[:, :4].copy()
    return heights, total[:, 4:].copy() if rates else np.zeros_like(heights)


Sampler = Callable[[RoadProfile, float, float, int, bool], tuple[np.ndarray, np.ndarray]]


def chirp_z(profile: RoadProfile, t0: float, h: float, count: int, rates: bool) -> tuple[np.ndarray, np.ndarray]:
    return profile.sample(t0, h, count, rates)


def chirp_z_cold(profile: RoadProfile, t0: float, h: float, count: int, rates: bool) -> tuple[np.ndarray, np.ndarray]:
    if t0 == 0.0:  # a scenario's first chunk: no plan of an earlier scenario to reuse
        excitation._chirp_plan.cache_clear()
    return profile.sample(t0, h, count, rates)


def chunks(steps: int) -> list[tuple[int, int]]:
    """(j0, count) of the plant's input chunks for ``steps`` input samples."""
    return [(j0, min(_CHUNK, steps - j0)) for j0 in range(0, steps, _CHUNK)]


def run(sampler: Sampler, profiles: list[RoadProfile], h: float, steps: int, rates: bool) -> tuple[float, float]:
    """CPU time (user + system) and its system part of sampling every profile's run, s."""
    start = resource.getrusage(resource.RUSAGE_SELF)
    for profile in profiles:
        for j0, count in chunks(steps):
            sampler(profile, j0 * h, h, count, rates)
    end = resource.getrusage(resource.RUSAGE_SELF)
    user, system = end.ru_utime - start.ru_utime, end.ru_stime - start.ru_stime
    return user + system, system


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds per scenario")
    parser.add_argument("--scenarios", type=int, default=8, help="scenarios (road seeds) per round")
    parser.add_argument("--repeat", type=int, default=5, help="alternating rounds; the best is reported")
    args = parser.parse_args()
    params = defaults()
    h = params.simulation.step
    steps = round(args.duration / h) + 1  # the plant's input samples: steps 0..n, both ends
    wheelbase = params.geometry.a + params.geometry.b
    profiles = [RoadProfile(params.road, wheelbase, seed) for seed in range(1, args.scenarios + 1)]
    simulated = args.scenarios * (steps - 1) * h

    worst = 0.0  # agreement of the two samplers over a whole run (rates on), relative to sum_k A_k (omega_k)
    for j0, count in chunks(steps):
        new, old = profiles[0].sample(j0 * h, h, count), block_sample_before(profiles[0], j0 * h, h, count)
        scales = profiles[0].amplitude.sum(), (profiles[0].amplitude * profiles[0].omega).sum()
        worst = max(worst, *(float(np.abs(a - b).max()) / s for a, b, s in zip(new, old, scales)))
    print(
        f"road N = {params.road.n_harmonics} harmonics, h = {h:g} s, {args.scenarios} scenarios x "
        f"{args.duration:g} s, chunks {[c for _, c in chunks(steps)]}; best of {args.repeat} alternating rounds"
    )
    print(f"chirp-z vs block sampler over a run: max difference {worst:.1e} of sum_k A_k (heights, rates)")
    samplers: dict[str, Sampler] = {"block (before)": block_sample_before, "chirp-z warm": chirp_z}
    samplers["chirp-z cold"] = chirp_z_cold
    for rates in (False, True):
        best = dict.fromkeys(samplers, (math.inf, math.inf))
        for _ in range(args.repeat):
            for name, sampler in samplers.items():
                best[name] = min(best[name], run(sampler, profiles, h, steps, rates))
        before = best["block (before)"][0]
        print(f"rates={rates}:")
        for name, (seconds, system) in best.items():
            ms = 1e3 * seconds / simulated
            print(
                f"  {name:15s} {ms:6.3f} ms CPU per simulated second per scenario  ({before / seconds:5.1f}x), "
                f"{100 * system / seconds:3.0f} % system time"
            )


if __name__ == "__main__":
    main()
