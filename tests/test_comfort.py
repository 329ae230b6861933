"""The comfort law: settings and run inputs validated, commands within range, the speed schedule, stacking,
batch = study engine, the tuned defaults, and the findings section's numbers from its test study."""

import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from shems_analysis.report import evaluate
from shems_controller.laws import COMFORT_TUNED, LawError, make_law, stack_laws
from shems_msgs_py.samples import MountState
from shems_sim.runner import simulate
from shems_study import comfort_study
from shems_study.engine import Case, run_cases

ROOT = Path(__file__).resolve().parents[1]


def _bound(speed_kmh, c_min=0.0, c_max=2000.0, **settings):
    law = make_law("comfort", c_min, c_max, **settings)
    law.bind_run({"road": {"speed_kmh": speed_kmh}})
    return law


@pytest.mark.parametrize(
    "settings,message",
    [
        ({"window_damping": 1.5}, r"comfort: window_damping: 1.5 outside \[0.0, 1.0\]"),
        ({"outside_damping": -0.1}, r"comfort: outside_damping: -0.1 outside \[0.0, 1.0\]"),
        ({"window_half_width": -1.0}, r"comfort: window_half_width: -1.0 outside"),
        ({"window_center": float("nan")}, "comfort: window_center: must be finite"),
        ({"window_center": "fast"}, "comfort: window_center: expected a number, got 'fast'"),
        ({"gain": 1.0}, "comfort: unknown setting 'gain'"),
    ],
)
def test_bad_settings_are_refused_naming_the_setting(settings, message):
    with pytest.raises(LawError, match=message):
        make_law("comfort", 0.0, 2000.0, **settings)


@pytest.mark.parametrize("road", [{}, {"speed_kmh": None}, {"speed_kmh": float("nan")}, {"speed_kmh": -5.0}])
def test_the_run_must_give_a_speed(road):
    law = make_law("comfort", 0.0, 2000.0)
    with pytest.raises(LawError, match="comfort: the run's road.speed_kmh"):
        law.bind_run({"road": road})
    with pytest.raises(LawError, match="speed is not known yet"):
        law(_state())


def _state():
    return MountState(0, 0.0, np.full(4, 1e-3), np.full(4, 0.01), np.full(4, 0.02))


finite = st.floats(-1e3, 1e3, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    c_min=st.floats(0.0, 3000.0),
    span=st.floats(0.0, 3000.0),
    speed=st.floats(0.0, 300.0),
    center=st.floats(0.0, 400.0),
    half=st.floats(0.0, 400.0),
    inside=st.floats(0.0, 1.0),
    outside=st.floats(0.0, 1.0),
    states=st.lists(st.tuples(finite, finite, finite), min_size=4, max_size=12),
)
def test_commands_lie_within_the_range_and_follow_the_schedule(
    c_min, span, speed, center, half, inside, outside, states
):
    c_max = c_min + span
    law = _bound(
        speed,
        c_min,
        c_max,
        window_center=center,
        window_half_width=half,
        window_damping=inside,
        outside_damping=outside,
    )
    rows = np.array(states[: len(states) // 4 * 4]).reshape(-1, 4, 3)
    c = law.damping_batch(rows[..., 0], rows[..., 1], rows[..., 2])
    assert c.shape == rows.shape[:2]
    assert np.all((c >= c_min) & (c <= c_max))
    fraction = inside if abs(speed - center) <= half else outside
    np.testing.assert_allclose(c, c_min + fraction * span, rtol=1e-12, atol=1e-9)


def test_stacked_laws_at_different_speeds_equal_each_alone():
    speeds = (40.0, 76.6, 110.0)
    laws = [_bound(v) for v in speeds]
    z = np.random.default_rng(1).normal(size=(3, 4))
    stacked = stack_laws(laws)(z, z, z)
    for i, law in enumerate(laws):
        np.testing.assert_array_equal(stacked[i], law.damping_batch(z[i : i + 1], z[i : i + 1], z[i : i + 1])[0])
    assert len({float(row[0]) for row in stacked}) > 1  # the window separates the speeds: not a trivial pass


def test_defaults_are_the_tuned_settings_and_the_file_names_its_command():
    text = (ROOT / "shems_controller" / "comfort_tuned.yaml").read_text()
    document = yaml.safe_load(text)["law"]
    law = make_law("comfort", 0.0, 2000.0)
    for name in ("window_center", "window_half_width", "window_damping", "outside_damping"):
        assert getattr(law, name) == COMFORT_TUNED[name] == float(document[name])
    assert "launch_scripts/tune_comfort.sh" in text
    script = (ROOT / "launch_scripts" / "tune_comfort.sh").read_text()
    assert 'shems-study" tune --law comfort' in script
    for name in ("window_center", "window_half_width", "window_damping"):
        assert f"--vary law.{name}=" in script  # the tuned settings are those the tuning varies


@pytest.mark.parametrize("speed", [76.6, 110.0])
def test_batch_equals_the_study_engine(params, tmp_path, speed):
    p = params.replace(road={"speed_kmh": speed}, simulation={"duration": 0.5, "seed": 3})
    log = tmp_path / "comfort.mcap"
    result = simulate(p, make_law("comfort", 0.0, 2000.0), log)
    reference = evaluate(log).row()
    row = run_cases([Case(p, "comfort")])[0]
    for name, column in (("a_wb", "a_wb_m_s2"), ("a_wphi", "a_wphi_rad_s2"), ("a_wtheta", "a_wtheta_rad_s2")):
        assert row[column] == pytest.approx(reference[name], rel=1e-9), name
    # the speed reached the law: the command is the schedule's value at this speed
    law = _bound(speed)
    inside = abs(speed - law.window_center) <= law.window_half_width
    expected = 2000.0 * (law.window_damping if inside else law.outside_damping)
    np.testing.assert_allclose(result.c_semi, expected)
    assert row["c_semi_mean_N_s_m"] == pytest.approx(expected)


@pytest.fixture(scope="module")
def quick_section(params):
    config = comfort_study.ComfortConfig.quick()
    rows, expected = comfort_study.run_study(params, config)
    return config, rows, expected, comfort_study.summarize(rows, expected, config)


def _interval(change):
    """Mean and 95 % Student-t half-width of per-seed changes, recomputed here from the rows."""
    return change.mean(), stats.t.ppf(0.975, change.size - 1) * change.std(ddof=1) / np.sqrt(change.size)


def test_section_numbers_come_from_the_test_study(quick_section, params):
    from shems_analysis.spectral import predict_ride

    config, rows, expected, numbers = quick_section
    lines = comfort_study.markdown(numbers)
    table = [line for line in lines if line.startswith("| ") and "km/h" in line]
    assert len(table) == len(config.conditions)
    references = {"passive": 4, "fuzzy3": 6, "fuzzy9": 7, "skyhook": 8, "best constant": 9}  # table columns
    for condition, line, e in zip(config.conditions, table, expected):
        p = condition.apply(params)
        # the best constant is the spectral argmin over nine dampings; 'expected' the prediction at the law's damping
        dampings = np.linspace(0.0, 2000.0, 9)
        predicted = [predict_ride(p, float(c)).rms["a_wb"] for c in dampings]
        assert e["best_constant"] == dampings[int(np.argmin(predicted))]
        at_law = predict_ride(p, e["comfort_damping"]).rms["a_wb"]
        members = [r for r in rows if r["condition"] == condition.name]

        def seeds(law, column="a_wb_m_s2", members=members):
            return np.array([r[column] for r in sorted(members, key=lambda r: r["seed"]) if r["law"] == law])

        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[0] == condition.name
        assert float(cells[1]) == pytest.approx(seeds("comfort", "c_semi_mean_N_s_m").mean(), abs=0.5)
        assert float(cells[3]) == pytest.approx(seeds("comfort").mean(), abs=1e-4)
        assert float(cells[5]) == pytest.approx(100 * (at_law / predicted[0] - 1), abs=0.006)
        for ref, column in references.items():
            mean, half = _interval(100.0 * (seeds("comfort") - seeds(ref)) / seeds(ref))
            assert float(re.match(r"([+-][0-9.]+)", cells[column]).group(1)) == pytest.approx(mean, abs=0.006), ref
            assert float(cells[column].split("±")[1]) == pytest.approx(half, abs=0.006), ref
        mean, half = _interval(100.0 * (seeds("comfort", "a_wphi_rad_s2") / seeds("passive", "a_wphi_rad_s2") - 1))
        assert float(cells[10].split("±")[0]) == pytest.approx(mean, abs=0.006)
        # the 'best constant' rows are the constant law at that damping
        assert seeds("best constant", "c_semi_mean_N_s_m") == pytest.approx(e["best_constant"])
    goals = numbers["goals"]
    worst = max(c["change"]["passive"]["a_wb"]["upper"] for c in numbers["conditions"])
    assert goals["worst_upper_vs_passive"] == worst
    assert goals["never_worse_than_passive"] == (worst <= comfort_study.GOAL_VS_PASSIVE)
    assert f"{worst:+.2f} %" in "\n".join(lines)
