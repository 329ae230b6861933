"""The batched plant and the study engine against the single-scenario plant, batch independence, errors, memory."""

import dataclasses
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from shems_controller.laws import stack_laws
from shems_plant.model import COORDINATES
from shems_plant.plant import BatchPlant, DivergenceError, Plant
from shems_study.engine import METRIC_COLUMNS, Case, make_case_law, run_cases

#: (overrides, law, law settings): roads (seeds, classes), speeds, rpm, vehicle parameters and laws all differ
SCENARIOS = [
    ({"simulation": {"seed": 1}}, "fuzzy9", {}),
    ({"simulation": {"seed": 2}, "road": {"road_class": "D", "speed_kmh": 40.0}}, "fuzzy3", {}),
    ({"simulation": {"seed": 3}, "excitation": {"rpm": 3000.0}, "body": {"m_b": 1400.0}}, "skyhook", {}),
    (
        {"simulation": {"seed": 4}, "road": {"road_class": "A", "speed_kmh": 100.0}, "mounts": {"k_en": 2.5e5}},
        "constant",
        {"c_constant": 700.0},
    ),
    ({"simulation": {"seed": 5}, "mounts": {"c_en": 150.0}}, "fuzzy9", {"z_scale": 9e-4, "c_max": 1500.0}),
    ({"simulation": {"seed": 6}}, "passive", {}),
]


@pytest.fixture(scope="module")
def short(params):
    return params.replace(simulation={"duration": 1.0})


def _cases(short):
    return [Case(short.replace(**over), law, settings, {"i": i}) for i, (over, law, settings) in enumerate(SCENARIOS)]


def _single_states(case):
    plant, law = Plant(case.params), make_case_law(case)
    states = []
    while not plant.finished:
        plant.advance(law(plant.observe()[0]))
        states.append(np.concatenate(plant.state))
    return np.array(states)


def test_batch_equals_separate_single_runs(short):
    cases = _cases(short)
    plant = BatchPlant([c.params for c in cases])
    law = stack_laws([make_case_law(c) for c in cases])
    states = []
    while not plant.finished:
        o = plant.observe()
        plant.advance(law(o.z_rel, o.zdot_rel, o.zdot_engine))
        states.append(np.concatenate(plant.state, axis=1))
    states = np.array(states)  # (steps, N, 30)
    for i, case in enumerate(cases):
        single = _single_states(case)
        scale = np.abs(single).max(axis=0)  # per coordinate, over the run
        assert np.max(np.abs(states[:, i] - single) / scale) <= 1e-12, case.labels
    # the scenarios did differ: no two runs alike
    assert min(np.abs(states[:, i] - states[:, j]).max() for i in range(len(cases)) for j in range(i)) > 0


def test_rows_do_not_depend_on_the_batch(short):
    cases = _cases(short)
    mixed = run_cases(cases, batch_size=4)  # batches of 4 and 2
    alone = [run_cases([case])[0] for case in (cases[0], cases[4], cases[5])]
    reversed_rows = run_cases(cases[::-1])[::-1]
    assert [mixed[0], mixed[4], mixed[5]] == alone  # bit for bit
    assert reversed_rows == mixed
    assert list(mixed[0]) == ["i", "law", "seed", *METRIC_COLUMNS]
    assert len({row["a_wb_m_s2"] for row in mixed}) == len(cases)


def test_engine_states_equal_the_single_plant_through_run_cases(short, tmp_path):
    # the log the engine writes holds the batch states' accelerations; they equal a lone Plant's
    from shems_msgs_py.contract import BODY_ACCEL
    from shems_msgs_py.log import read_log

    cases = _cases(short)[:3]
    run_cases(cases, keep_logs=tmp_path)
    for i, case in enumerate(cases):
        logged = np.array([s.body for s in read_log(tmp_path / f"case-{i}.mcap", [BODY_ACCEL]).samples[BODY_ACCEL]])
        plant, law, body = Plant(case.params), make_case_law(case), []
        while not plant.finished:
            mount, accel, _ = plant.observe()
            body.append(accel.body)
            plant.advance(law(mount))
        np.testing.assert_allclose(logged, np.array(body), rtol=0, atol=1e-12 * np.abs(body).max())


def test_divergence_names_case_step_and_coordinate(short):
    cases = _cases(short)[:3]
    # stiffness that overflows the step map; built without validation (the physical envelope refuses it)
    bad = Case(dataclasses.replace(short, mounts=dataclasses.replace(short.mounts, k_en=1e305)), "passive", {}, {})
    with pytest.raises(DivergenceError) as info:
        run_cases([cases[0], cases[1], bad], batch_size=2)
    err = info.value
    assert (err.scenario, err.step) == (2, 1)
    assert err.coordinate in COORDINATES and err.quantity in ("q", "q'", "q''")
    assert isinstance(err, ArithmeticError)
    assert f"scenario 2 diverged at step 1: {err.quantity} of {err.coordinate}" in str(err)


def test_bad_commands_and_mixed_steps_are_refused(short):
    plant = BatchPlant([short, short.replace(simulation={"seed": 9})])
    with pytest.raises(ValueError, match=r"expected shape \(2, 4\)"):
        plant.advance(np.zeros(4))
    with pytest.raises(ValueError, match="scenario 1: c_semi: non-finite"):
        plant.advance(np.array([[0.0] * 4, [0.0, np.nan, 0.0, 0.0]]))
    with pytest.raises(ValueError, match=r"scenario 0: c_semi: .* outside \[0.0, 2000.0\]"):
        plant.advance(np.array([[0.0, 0.0, 2500.0, 0.0], [0.0] * 4]))
    assert plant.step == 0  # nothing integrated
    with pytest.raises(ValueError, match="simulation.step"):
        BatchPlant([short, short.replace(simulation={"step": 2.5e-4})])
    with pytest.raises(ValueError, match="simulation.duration"):
        BatchPlant([short, short.replace(simulation={"duration": 2.0})])


def test_mixed_durations_are_grouped(short):
    cases = _cases(short)[:2]
    longer = Case(short.replace(simulation={"duration": 1.5}), "fuzzy9", {}, {"i": 9})
    rows = run_cases([cases[0], longer, cases[1]])
    assert rows[0] == run_cases([cases[0]])[0] and rows[2] == run_cases([cases[1]])[0]
    assert rows[1] == run_cases([longer])[0] and rows[1]["i"] == 9


_MEMORY_SCRIPT = textwrap.dedent("""
    import json, resource, sys
    import shems_plant.plant
    from shems_plant.params import defaults
    from shems_study.engine import Case, run_cases
    shems_plant.plant._CHUNK = 128  # input chunk shorter than both durations: memory must then be flat
    peaks = []  # the process's peak RSS after the short run, then after the long one (which can only raise it)
    for duration in map(float, sys.argv[1:]):
        p = defaults().replace(simulation={"duration": duration}, road={"n_harmonics": 50})
        cases = [Case(p.replace(simulation={"seed": s}), "passive") for s in range(1000)]
        assert len(run_cases(cases)) == 1000
        peaks.append(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)
    print(json.dumps(peaks))
""")


def test_memory_of_1000_cases_is_bounded_and_flat_in_duration():
    out = subprocess.run(
        [sys.executable, "-c", _MEMORY_SCRIPT, "0.2", "0.6"], capture_output=True, text=True, timeout=120, check=True
    )
    short_peak, long_peak = json.loads(out.stdout)
    print(f"peak RSS of 1000 cases: {short_peak / 2**20:.0f} MiB (0.2 s), {long_peak / 2**20:.0f} MiB (0.6 s)")
    assert long_peak < 512 * 2**20
    assert long_peak < 1.1 * short_peak + 8 * 2**20


def test_bad_law_settings_are_refused_before_anything_runs(short, tmp_path):
    from shems_controller.laws import LawError

    good = _cases(short)[0]
    for settings, message in (
        ({"c_max": 2500.0}, r"outside the mounts' .*c_semi_max.* = \[0.0, 2000.0\]"),
        ({"z_scale": -1.0}, "z_scale"),
    ):
        with pytest.raises(LawError, match=message):
            run_cases([good, Case(short, "fuzzy9", settings)], keep_logs=tmp_path)
    assert not list(tmp_path.iterdir())  # no log started
