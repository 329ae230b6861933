"""The plant engine (the composed period map on [q, q', f], issue 18) against the textbook Newmark engine on
[q, q', q''] it replaced (``tests.oracles.PreviousBatchPlant``): the same closed-loop runs, state for state and
figure for figure, for one car and for a batch of different cars under different laws."""

import numpy as np
import pytest

from shems_analysis.streaming import COLUMNS, RunMetrics
from shems_controller.laws import stack_laws
from shems_plant.plant import OBSERVATION_SLICES, BatchPlant, Plant, generalised_force
from shems_study.engine import Case, make_case_law

from .oracles import PreviousBatchPlant

#: Relative agreement asked of states and figures (the issue's bound); measured about 1e-11 (states) over 10 s
TOLERANCE = 1e-9

#: a batch of different cars, roads and laws: (overrides, law)
MIXED = [
    ({"simulation": {"seed": 2}, "road": {"road_class": "D", "speed_kmh": 40.0}}, "fuzzy3"),
    ({"simulation": {"seed": 3}, "excitation": {"rpm": 3000.0}, "body": {"m_b": 1400.0}}, "fuzzy9"),
    ({"simulation": {"seed": 4}, "mounts": {"k_en": 2.5e5, "c_en": 150.0}, "tyre": {"c_t": 150.0}}, "passive"),
    ({"simulation": {"seed": 5}, "road": {"road_class": "A", "speed_kmh": 100.0}}, "skyhook"),
]


def _closed_loop(plant, cases):
    """Run ``plant`` (N = len(cases)) to its end under the cases' laws: (figure rows, states (steps, N, 30))."""
    law = stack_laws([make_case_law(case) for case in cases])
    values, commands, states = [], [], [np.concatenate(plant.state, axis=1)]
    while not plant.finished:
        o = plant.observe()
        c_semi = law(o.z_rel, o.zdot_rel, o.zdot_engine)
        plant.advance(c_semi)
        values.append(o.values)
        commands.append(c_semi)
        states.append(np.concatenate(plant.state, axis=1))
    values, commands = np.array(values), np.array(commands)  # (steps, N, 25), (steps, N, 4)
    mounts = [case.params.mounts for case in cases]
    metrics = RunMetrics(
        1.0 / cases[0].params.simulation.control_period,
        np.array([m.k_en for m in mounts]),
        np.array([m.c_en for m in mounts]),
        np.array([m.c_semi_min for m in mounts]),
        np.array([m.c_semi_max for m in mounts]),
    )

    def columns(name):  # (N, columns, steps)
        return np.ascontiguousarray(values[:, :, OBSERVATION_SLICES[name]].transpose(1, 2, 0))

    metrics.update(
        columns("body"), columns("z_rel"), columns("zdot_rel"), np.ascontiguousarray(commands.transpose(1, 2, 0))
    )
    return metrics.rows(), np.array(states)


def _assert_same_runs(cases):
    params = [case.params for case in cases]
    rows, states = _closed_loop(BatchPlant(params), cases)
    old_rows, old_states = _closed_loop(PreviousBatchPlant(params), cases)
    scale = np.abs(old_states).max(axis=0)  # per scenario and coordinate, over the run
    assert np.max(np.abs(states - old_states) / scale) <= TOLERANCE
    for row, old in zip(rows, old_rows):
        for name in COLUMNS:
            assert row[name] == pytest.approx(old[name], rel=TOLERANCE, abs=1e-300), name
    return rows, states


def test_one_car_under_each_law_runs_as_under_the_textbook_engine(params):
    """A full default run (10 s, 10,000 control periods of two steps) under each of passive, fuzzy3 and fuzzy9,
    the three as one batch; and each alone in ``Plant`` (the N = 1 case of the same engine) bit for bit."""
    cases = [Case(params, law, {}, {}) for law in ("passive", "fuzzy3", "fuzzy9")]
    _, states = _assert_same_runs(cases)
    for i, case in enumerate(cases):
        plant, law = Plant(params), make_case_law(case)
        single = [np.concatenate(plant.state)]
        while not plant.finished:
            plant.advance(law(plant.observe()[0]))
            single.append(np.concatenate(plant.state))
        np.testing.assert_array_equal(np.array(single), states[:, i], err_msg=case.law)


def test_a_batch_of_different_cars_runs_as_under_the_textbook_engine(params):
    """Cars, roads, tyre damping (road rates) and laws differ within the batch; 2 s (2,000 control periods: the
    full default run's agreement over 10 s is the single-car tests'; a batch of four took 27 s of the suite)."""
    short = {"duration": 2.0}
    cases = [
        Case(params.replace(**(overrides | {"simulation": overrides["simulation"] | short})), law, {}, {"i": i})
        for i, (overrides, law) in enumerate(MIXED)
    ]
    _assert_same_runs(cases)


@pytest.mark.parametrize(
    "simulation",
    [{"step": 1e-3}, {"step": 1e-3 / 3}, {"step": 2.5e-4}],
    ids=["1 step per period", "3 steps", "4 steps"],
)
def test_other_step_counts_per_period_run_as_under_the_textbook_engine(params, simulation):
    """The composed map for 1, 3 and 4 integration steps per control period (0.5 s, fuzzy9)."""
    case = Case(params.replace(simulation={"duration": 0.5, **simulation}), "fuzzy9", {}, {})
    assert case.params.simulation.substeps == round(1e-3 / simulation["step"])
    _assert_same_runs([case])


def test_the_acceleration_is_the_equilibrium_of_the_damping_in_force(params):
    """q'' of the state is M^-1 (F - C(c_semi) q' - K q) with the c_semi of the period that produced it."""
    p = params.replace(simulation={"duration": 0.01}, tyre={"c_t": 150.0})
    plant = Plant(p)
    model, c_semi = plant.model, np.array([100.0, 1900.0, 700.0, 0.0])
    plant.advance(c_semi)
    q, v, a = plant.state
    road, rate = plant.road.sample(plant.t, p.simulation.step, 1, True)
    force = generalised_force(model, road, rate, plant.engine.sample(np.array([plant.t])))[0]
    want = np.linalg.solve(model.M, force - model.damping(c_semi) @ v - model.K @ q)
    np.testing.assert_allclose(a, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
