"""The plant starts in the stationary state of its excitation (no start-from-rest transient).

References: the exact stationary response of the Newmark step map as a sum of phasors (built here from the
warped frequency response of ``shems_plant.frequency``, not from the plant's own code), weighted line by line
with the digital weighting's response (``scipy.signal.sosfreqz``), and the spectral expectation of
``shems_analysis.spectral`` over many seeds, run by the study engine in one batch.
"""

import numpy as np
import pytest
import scipy.signal
from scipy import stats

from shems_analysis.iso2631 import sos, stationary_zi, weighted
from shems_analysis.report import signals
from shems_analysis.spectral import engine_phasors, predict_ride
from shems_plant.excitation import RoadProfile
from shems_plant.frequency import frequency_response
from shems_plant.plant import BatchPlant, Plant, reference_damping, stationary_body
from shems_study.engine import Case, run_cases

FIGURES = ("a_wb_m_s2", "a_wphi_rad_s2", "a_wtheta_rad_s2")


def _stationary_body(p, c_semi, steps, rotational=None):
    """Body accelerations (steps, 3) of the exact discrete steady state under constant ``c_semi``: per road line
    and the engine line, the warped FRF times the input's phasor, summed at the control instants; with
    ``rotational`` the stationary weighted series (Wk on z_b'', ``rotational`` on pitch and roll): each line's
    phasor times the digital weighting's response at it."""
    road = RoadProfile(p.road, p.geometry.a + p.geometry.b, p.simulation.seed)
    f_engine, engine_u = engine_phasors(p)  # sampled from the excitation itself
    f = np.append(road.omega / (2 * np.pi), f_engine)
    acc = frequency_response(p, c_semi, f, p.simulation.step).acceleration[:, :3]
    phasor = np.empty((f.size, 3), complex)
    phasor[:-1] = np.einsum("ksw,wk->ks", acc[:-1, :, :4], road.phasors())
    phasor[-1] = acc[-1, :, 4:] @ engine_u
    period = p.simulation.control_period
    if rotational is not None:
        for _name, column, weighting, _unit in signals(rotational):
            _, response = scipy.signal.sosfreqz(sos(weighting, 1 / period), worN=2 * np.pi * f * period)
            phasor[:, column] *= response
    t = np.arange(steps) * period
    return (np.exp(1j * np.outer(t, 2 * np.pi * f)) @ phasor).real


def test_constant_damping_run_is_stationary_from_the_first_step(params):
    """Under the reference damping held constant, every body sample of a batch (two cars, two seeds) is the
    stationary response itself: no transient at all (measured 6e-12 of the peak; asserted 1e-9). A run from
    rest differs from it by the decaying free response, ~1e-1 of the peak in the first second."""
    cars = [
        params.replace(simulation={"duration": 1.0, "seed": 3}),
        params.replace(simulation={"duration": 1.0, "seed": 4}, body={"m_b": 1400.0}, mounts={"c_semi_max": 3000.0}),
    ]
    plant = BatchPlant(cars)
    c = np.array([[reference_damping(p)] * 4 for p in cars])
    rows = []
    while not plant.finished:
        rows.append(plant.observe().body.copy())
        plant.advance(c)
    body = np.array(rows)  # (steps, cars, 3)
    for i, p in enumerate(cars):
        exact = _stationary_body(p, reference_damping(p), p.simulation.n_steps)
        scale = np.abs(exact).max(axis=0)
        assert np.all(np.abs(body[:, i] - exact).max(axis=0) <= 1e-9 * scale), i
    single = Plant(cars[1])  # the N = 1 case starts in the same state
    np.testing.assert_array_equal(np.concatenate(single.state), np.concatenate([x[1] for x in BatchPlant(cars).state]))


def test_weighted_run_is_stationary_from_the_first_sample(params):
    """Under the reference damping held constant, the weighted body signals of a run, the weighting filters
    started by ``stationary_zi`` on ``stationary_body``'s lines, are the stationary weighted series (each line
    through the weighting's response) from the first sample on (asserted 1e-9 of the peak; from rest they
    differ by the filters' decaying transient, ~1e-2 of the peak); and the study engine's figures of such a
    run are the r.m.s. of those series."""
    p = params.replace(simulation={"duration": 1.0, "seed": 5}, body={"m_b": 1300.0})
    plant = BatchPlant([p])
    c = np.full((1, 4), reference_damping(p))
    rows = []
    while not plant.finished:
        rows.append(plant.observe().body[0].copy())
        plant.advance(c)
    body = np.array(rows)
    fs = 1 / p.simulation.control_period
    omega, a_re, a_im = stationary_body(p)
    row = run_cases([Case(p, "constant", {"c_constant": reference_damping(p)})])[0]
    exact = _stationary_body(p, reference_damping(p), p.simulation.n_steps, "We")
    for (_name, column, weighting, _unit), figure in zip(signals("We"), FIGURES):
        zi = stationary_zi(sos(weighting, fs), omega, 1 / fs, a_re[:, column], a_im[:, column])
        scale = np.abs(exact[:, column]).max()
        got = weighted(body[:, column], weighting, fs, zi)
        assert np.abs(got - exact[:, column]).max() <= 1e-9 * scale, figure
        assert np.abs(weighted(body[:, column], weighting, fs) - exact[:, column]).max() > 1e-3 * scale, figure
        assert row[figure] == pytest.approx(np.sqrt(np.mean(exact[:, column] ** 2)), rel=1e-9), figure


@pytest.mark.parametrize("rotational", ["none", "We"])
@pytest.mark.parametrize("law", ["passive", "constant"])
def test_seed_mean_of_absolute_figures_is_the_spectral_expectation(params, law, rotational):
    """64 seeds of one road-grid period (6.67 s: the cross terms of distinct harmonics integrate to zero) through
    the study engine: the seed mean of each mean square lies in its 99 % interval (Bonferroni over the three
    figures) around the simulated expectation (line spectrum, Newmark steady state, digital weighting), for
    the reference damping and for the passive mount, the largest mismatch with the start's damping. The
    rotational figures unweighted and with We (a_wb always Wk), the filters started in the stationary state as
    the plant is. We's pitch and roll are carried by the few lines near the body's rotational modes, so their
    seed spread is wider (interval 6-8 % of the mean square, against < 5 % unweighted): this test bounds the
    weighted figures' bias at that level; the seed-by-seed test below resolves one of 0.2 %."""
    r = params.road
    period = params.simulation.control_period
    duration = round(r.n_harmonics / ((r.n_max - r.n_min) * r.speed) / period) * period
    c = 0.0 if law == "passive" else reference_damping(params)
    settings = {} if law == "passive" else {"c_constant": c}
    seeds = range(500, 564)
    cases = [Case(params.replace(simulation={"duration": duration, "seed": s}), law, settings) for s in seeds]
    rows = run_cases(cases, rotational=rotational)
    ms = np.array([[row[name] ** 2 for name in FIGURES] for row in rows])
    expected = predict_ride(params, c, spectrum="lines", as_simulated=True, rotational=rotational).mean_square
    half = stats.t.ppf(1 - 0.01 / 6, len(ms) - 1) * ms.std(axis=0, ddof=1) / np.sqrt(len(ms))
    assert np.all(np.abs(ms.mean(axis=0) - expected) <= half), (ms.mean(axis=0) / expected, half / expected)
    assert np.all(half < (0.05 if rotational == "none" else 0.1) * expected), "too few seeds to test anything"


@pytest.mark.parametrize("rotational", ["none", "We"])
def test_passive_run_reads_its_own_stationary_figures(params, rotational):
    """Seed by seed, a 10 s passive run (c_semi = 0: the largest mismatch with the start's reference damping)
    against the exact stationary figures of the same seed and samples, weighted (Wk on a_wb, pitch and roll
    unweighted or We): the stationary weighted series, each line through the weighting's response. What is
    left is the mismatch's transient in the mount-damped modes, measured over these 8 seeds +0.05 % (a_wb),
    -0.10 % (pitch), +0.006 % (roll) unweighted and +0.05 %, -0.015 %, +0.0003 % with We, within 1e-3 (We) and
    2e-3 (unweighted, pitch's transient); a start from rest read 0.3 % (a_wb) to 1.7 % (roll) low, and the
    weighting filters from rest -0.25 % (pitch) and -0.66 % (roll) with We against the stationary figures."""
    cars = [params.replace(simulation={"seed": seed}) for seed in range(700, 708)]
    ratios = []
    for p, row in zip(cars, run_cases([Case(p, "passive") for p in cars], rotational=rotational)):
        exact = _stationary_body(p, 0.0, p.simulation.n_steps, rotational)
        ratios.append([row[name] / np.sqrt(np.mean(exact[:, i] ** 2)) for i, name in enumerate(FIGURES)])
    deviation = np.array(ratios).mean(axis=0) - 1
    assert np.all(np.abs(deviation) < (2e-3 if rotational == "none" else 1e-3)), deviation


def test_lines_solved_in_blocks_are_the_same_bits_as_in_one(params, monkeypatch):
    """stationary_lines solves its lines in blocks (bounded memory at the largest n_harmonics): blocks of 7 lines
    give exactly the phasors of one block of all 403."""
    from shems_plant import plant as plant_module
    from shems_plant.excitation import EngineExcitation, road_profile
    from shems_plant.model import assemble

    args = (assemble(params), road_profile(params), EngineExcitation(params.excitation), params.simulation.step, 600.0)
    monkeypatch.setattr(plant_module, "_LINES", 10**6)
    whole = plant_module.stationary_lines(*args)
    monkeypatch.setattr(plant_module, "_LINES", 7)
    for a, b in zip(plant_module.stationary_lines(*args), whole):
        np.testing.assert_array_equal(a, b)
