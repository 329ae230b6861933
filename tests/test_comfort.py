"""The comfort law: settings and run inputs validated, commands within range, the speed schedule per mount pair
(passive inside a window, ramps, continuity), stacking, batch = study engine, the tuned defaults, and the findings
section's numbers from its test study."""

import copy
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


#: the shipped mount layout: mounts 1 and 4 ahead of the engine's CG (the front pair), 2 and 3 behind
MOUNTS = {"x": [0.30, -0.30, -0.30, 0.30]}
SETTING_NAMES = (
    "front_window_center",
    "front_window_half_width",
    "rear_window_center",
    "rear_window_half_width",
    "window_ramp",
    "cap_speed",
    "cap_ramp",
    "cap_damping",
    "window_damping",
    "outside_damping",
)
#: the settings the tuning varies; the two levels (the last two) are set by design
TUNED_NAMES = SETTING_NAMES[:8]


def _bound(speed_kmh, c_min=0.0, c_max=2000.0, **settings):
    law = make_law("comfort", c_min, c_max, **settings)
    law.bind_run({"road": {"speed_kmh": speed_kmh}, "mounts": MOUNTS})
    return law


def _command(law):
    return law.damping_batch(np.zeros((1, 4)), np.zeros((1, 4)), np.zeros((1, 4)))[0]


@pytest.mark.parametrize(
    "settings,message",
    [
        ({"window_damping": 1.5}, r"comfort: window_damping: 1.5 outside \[0.0, 1.0\]"),
        ({"outside_damping": -0.1}, r"comfort: outside_damping: -0.1 outside \[0.0, 1.0\]"),
        ({"front_window_half_width": -1.0}, r"comfort: front_window_half_width: -1.0 outside"),
        ({"window_ramp": -2.0}, r"comfort: window_ramp: -2.0 outside"),
        ({"cap_damping": 1.2}, r"comfort: cap_damping: 1.2 outside \[0.0, 1.0\]"),
        ({"cap_ramp": -1.0}, r"comfort: cap_ramp: -1.0 outside"),
        ({"cap_speed": float("inf")}, "comfort: cap_speed: must be finite"),
        ({"rear_window_center": float("nan")}, "comfort: rear_window_center: must be finite"),
        ({"front_window_center": "fast"}, "comfort: front_window_center: expected a number, got 'fast'"),
        ({"window_center": 70.0}, "comfort: unknown setting 'window_center'"),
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
        law.bind_run({"road": road, "mounts": MOUNTS})
    with pytest.raises(LawError, match="speed is not known yet"):
        law(_state())


@pytest.mark.parametrize(
    "mounts,message",
    [
        (None, r"the run's mounts.x must be the four mount positions"),
        ({"x": [0.3, -0.3, 0.3]}, r"the run's mounts.x must be the four mount positions"),
        ({"x": [-0.3, 0.3, 0.3, -0.3]}, r"needs mounts 1 and 4 ahead of mounts 2 and 3"),
        ({"x": [0.3, 0.3, -0.3, -0.3]}, r"needs mounts 1 and 4 ahead of mounts 2 and 3"),
    ],
)
def test_the_run_must_give_the_front_and_rear_pairs(mounts, message):
    """The law damps the pairs apart, so it must know which mounts are ahead: from the run's layout."""
    law = make_law("comfort", 0.0, 2000.0)
    with pytest.raises(LawError, match=message):
        law.bind_run({"road": {"speed_kmh": 80.0}, **({} if mounts is None else {"mounts": mounts})})


def _state():
    return MountState(0, 0.0, np.full(4, 1e-3), np.full(4, 0.01), np.full(4, 0.02))


finite = st.floats(-1e3, 1e3, allow_nan=False)


def _schedule(speed, center, half, ramp, inside, outside):
    """The pair's fraction, an independent reference: linear interpolation over |v - center| between the
    window's edge and the ramp's end (a step at the edge when the ramp is 0, or too short to move the edge: a
    subnormal ramp once made np.interp's two points one)."""
    distance = abs(speed - center)
    if half + ramp == half:
        return inside if distance <= half else outside
    return float(np.interp(distance, [half, half + ramp], [inside, outside]))


def _cap(speed, cap_speed, cap_ramp, cap_damping):
    """The cap, an independent reference: 1 up to cap_speed, linear to cap_damping over cap_ramp (a step at
    cap_speed when the ramp is 0, or too short to move it)."""
    if cap_speed + cap_ramp == cap_speed:
        return 1.0 if speed <= cap_speed else cap_damping
    return float(np.interp(speed, [cap_speed, cap_speed + cap_ramp], [1.0, cap_damping]))


def _expected_fractions(speed, law):
    """The front and rear pair's fractions of the law's settings at ``speed``, from the references above."""
    cap = _cap(speed, law.cap_speed, law.cap_ramp, law.cap_damping)
    return tuple(
        min(_schedule(speed, center, half, law.window_ramp, law.window_damping, law.outside_damping), cap)
        for center, half in (
            (law.front_window_center, law.front_window_half_width),
            (law.rear_window_center, law.rear_window_half_width),
        )
    )


@settings(max_examples=60, deadline=None)
@given(
    c_min=st.floats(0.0, 3000.0),
    span=st.floats(0.0, 3000.0),
    speed=st.floats(0.0, 300.0),
    centers=st.tuples(st.floats(0.0, 400.0), st.floats(0.0, 400.0)),
    halves=st.tuples(st.floats(0.0, 400.0), st.floats(0.0, 400.0)),
    ramp=st.one_of(st.just(0.0), st.floats(0.0, 400.0)),
    inside=st.floats(0.0, 1.0),
    outside=st.floats(0.0, 1.0),
    cap=st.tuples(st.floats(0.0, 400.0), st.one_of(st.just(0.0), st.floats(0.0, 400.0)), st.floats(0.0, 1.0)),
    states=st.lists(st.tuples(finite, finite, finite), min_size=4, max_size=12),
)
def test_commands_lie_within_the_range_and_follow_the_schedule(
    c_min, span, speed, centers, halves, ramp, inside, outside, cap, states
):
    c_max = c_min + span
    law = _bound(
        speed,
        c_min,
        c_max,
        front_window_center=centers[0],
        front_window_half_width=halves[0],
        rear_window_center=centers[1],
        rear_window_half_width=halves[1],
        window_ramp=ramp,
        window_damping=inside,
        outside_damping=outside,
        cap_speed=cap[0],
        cap_ramp=cap[1],
        cap_damping=cap[2],
    )
    rows = np.array(states[: len(states) // 4 * 4]).reshape(-1, 4, 3)
    c = law.damping_batch(rows[..., 0], rows[..., 1], rows[..., 2])
    assert c.shape == rows.shape[:2]
    assert np.all((c >= c_min) & (c <= c_max))
    front, rear = _expected_fractions(speed, law)
    assert max(front, rear) <= _cap(speed, *cap)  # the cap holds on both pairs
    expected = c_min + np.array([front, rear, rear, front]) * span  # mounts 1 and 4 are the front pair
    np.testing.assert_allclose(c, np.tile(expected, (len(c), 1)), rtol=1e-12, atol=1e-9)


def test_inside_a_window_the_law_is_the_passive_law_exactly():
    """With the default window_damping (0) a pair's command inside its window is c_min, bit for bit the passive
    law's, and beyond the window's ramp c_max, or the cap where the speed is above cap_speed."""
    law = make_law("comfort", 0.0, 2000.0)
    passive = make_law("passive", 0.0, 2000.0)(_state())
    assert law.window_damping == 0.0 and law.outside_damping == 1.0
    for mounts, center, half in (
        ([0, 3], law.front_window_center, law.front_window_half_width),
        ([1, 2], law.rear_window_center, law.rear_window_half_width),
    ):
        # the window's edges 1e-9 km/h inside (at the edge itself |v - center| - half_width is 0 only up to rounding)
        for speed in np.linspace(center - half + 1e-9, center + half - 1e-9, 5):
            np.testing.assert_array_equal(_command(_bound(float(speed)))[mounts], passive[mounts])
        for speed in (center - half - law.window_ramp - 0.1, center + half + law.window_ramp + 0.1):
            cap = _cap(speed, law.cap_speed, law.cap_ramp, law.cap_damping)
            np.testing.assert_allclose(_command(_bound(float(speed)))[mounts], [2000.0 * cap] * 2, rtol=1e-12)


@settings(max_examples=40, deadline=None)
@given(speed=st.floats(5.0, 250.0), dv=st.floats(-5.0, 5.0), ramp=st.floats(0.5, 30.0), cap_ramp=st.floats(0.5, 30.0))
def test_the_schedule_is_continuous_with_a_ramp(speed, dv, ramp, cap_ramp):
    """With ramps the command changes by at most (c_max - c_min) |dv| / min(ramp, cap_ramp) over dv km/h (the
    lesser of two such functions changes no faster than the faster of them): no step anywhere (round 1's step
    at the window's edge gave 2000 N s/m where the best damping was ~750)."""
    a, b = (_command(_bound(v, window_ramp=ramp, cap_ramp=cap_ramp)) for v in (speed, speed + dv))
    assert np.all(np.abs(a - b) <= 2000.0 * abs(dv) / min(ramp, cap_ramp) * (1 + 1e-9) + 1e-9)


@settings(max_examples=40, deadline=None)
@given(
    speeds=st.tuples(st.floats(0.0, 300.0), st.floats(0.0, 300.0)),
    cap=st.tuples(st.floats(0.0, 400.0), st.one_of(st.just(0.0), st.floats(0.0, 400.0)), st.floats(0.0, 1.0)),
)
def test_the_cap_never_rises_with_the_speed(speeds, cap):
    """The cap is 1 up to cap_speed and falls monotonically to cap_damping: at the higher of two speeds no pair
    whose window lies below both speeds is damped more (outside the windows the law is then the cap)."""
    lo, hi = sorted(speeds)
    settings = dict(
        zip(("cap_speed", "cap_ramp", "cap_damping"), cap),
        front_window_center=0.0,
        rear_window_center=0.0,
        front_window_half_width=0.0,
        rear_window_half_width=0.0,
        window_ramp=0.0,
    )
    caps = [_bound(v, **settings).cap() for v in (lo, hi)]
    tol = 1e-15  # one rounding of (1 - t) + t cap_damping
    assert cap[2] - tol <= caps[1] <= caps[0] + tol <= 1.0 + tol
    if lo > 0.0:  # both speeds beyond the windows (at 0 km/h)
        a, b = (_command(_bound(v, **settings)) for v in (lo, hi))
        assert np.all(b <= a * (1 + tol))
        np.testing.assert_allclose(a, 2000.0 * caps[0], rtol=1e-12)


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
    for name in SETTING_NAMES:
        assert getattr(law, name) == COMFORT_TUNED[name] == float(document[name])
    assert "launch_scripts/tune_comfort.sh" in text
    script = (ROOT / "launch_scripts" / "tune_comfort.sh").read_text()
    assert 'shems-study" tune --law comfort' in script
    for name in TUNED_NAMES:
        assert f"--vary law.{name}=" in script  # the tuned settings are those the tuning varies
    assert "--limit a_wb=0 --limit a_wphi=1 --limit a_wtheta=1" in script  # the goals, held on the training
    for name in SETTING_NAMES[8:]:
        assert f"law.{name}=" not in script  # the two levels are set by design (the script says why)


@pytest.mark.parametrize("speed", [85.0, 110.0, 125.0])
def test_batch_equals_the_study_engine(params, tmp_path, speed):
    p = params.replace(road={"speed_kmh": speed}, simulation={"duration": 0.5, "seed": 3})
    log = tmp_path / "comfort.mcap"
    result = simulate(p, make_law("comfort", 0.0, 2000.0), log)
    reference = evaluate(log).row()
    row = run_cases([Case(p, "comfort")])[0]
    for name, column in (("a_wb", "a_wb_m_s2"), ("a_wphi", "a_wphi_rad_s2"), ("a_wtheta", "a_wtheta_rad_s2")):
        assert row[column] == pytest.approx(reference[name], rel=1e-9), name
    # the speed and the mount layout reached the law: the commands are the schedule's values at this speed
    front, rear = _expected_fractions(speed, make_law("comfort", 0.0, 2000.0))
    expected = 2000.0 * np.array([front, rear, rear, front])
    np.testing.assert_allclose(result.c_semi, np.tile(expected, (len(result.c_semi), 1)))
    assert row["c_semi_mean_N_s_m"] == pytest.approx(expected.mean())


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
        at_law = predict_ride(p, [e["comfort_front"], e["comfort_rear"], e["comfort_rear"], e["comfort_front"]])
        at_law = at_law.rms["a_wb"]
        members = [r for r in rows if r["condition"] == condition.name]

        def seeds(law, column="a_wb_m_s2", members=members):
            return np.array([r[column] for r in sorted(members, key=lambda r: r["seed"]) if r["law"] == law])

        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[0] == condition.name
        # the law's front / rear dampings at this speed, whose mean is the simulated mean command
        front, rear = (float(v) for v in cells[1].split(" / "))
        np.testing.assert_allclose(_command(_bound(condition.speed_kmh))[:2], [front, rear], atol=0.5)
        assert (front + rear) / 2 == pytest.approx(seeds("comfort", "c_semi_mean_N_s_m").mean(), abs=0.5)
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


def _estimate(mean, half_width=0.1):
    return {"mean": mean, "half_width": half_width, "upper": mean + half_width, "n": 8}


def test_where_it_loses_names_the_trade_off_and_the_timing(quick_section):
    """A condition where the pitch cap costs a_wb against Table 1 beyond what any constant damping within the pitch
    goal gives, and where Table 1 beats even the best constant: the text says both, from the numbers."""
    numbers = quick_section[3]
    c = copy.deepcopy(numbers["conditions"][0])
    c["spectral"] |= {
        "comfort_a_wb_change": -9.0,
        "best_a_wb_change": -19.0,
        "best_pitch_roll_change": 2.8,
        "capped": 500.0,
        "capped_a_wb_change": -10.3,
    }
    for figure in ("a_wb", "a_wphi", "a_wtheta"):
        for ref in comfort_study.REFERENCES:
            c["change"][ref][figure] = _estimate(-1.0)
    c["change"]["fuzzy3"]["a_wb"] = _estimate(6.9)
    c["reference_a_wb"]["fuzzy3"] = _estimate(-14.9)
    c["reference_pitch"]["fuzzy3"] = _estimate(1.86)
    c["best_constant_vs"]["fuzzy3"] = _estimate(0.6)
    text = "\n".join(comfort_study._where_it_loses([c]))
    assert f"{c['condition']}: Table 1 is lower by 6.90 ± 0.10 %" in text
    assert "which would raise pitch or roll by +2.80 %: the law's cap holds pitch and roll instead" in text
    assert "lowers it by 14.90 % (raising pitch by +1.86 ± 0.10 %): no constant damping keeps pitch" in text
    assert "Table 1 beats the best constant too, by +0.60 ± 0.10 %" in text
    assert "Table 2 is lower" not in text  # the other references do not beat the law here


def test_the_shipped_settings_keep_the_goals_on_the_training_speeds(params):
    """The tuning held a_wb to passive and pitch and roll to +1 % of passive on its training speeds (class C,
    1780 rpm, 40-130 km/h, in the time domain on four seeds); the spectral prediction, free of the seeds' spread
    and independent of the tuning's runs, agrees at the law's dampings on every training speed."""
    from shems_analysis.spectral import predict_ride

    for speed in np.arange(40.0, 131.0, 5.0):
        p = params.replace(road={"speed_kmh": float(speed), "road_class": "C"}, excitation={"rpm": 1780.0})
        law = make_law("comfort", 0.0, 2000.0)
        law.bind_run(p.to_dict())
        ride, passive = predict_ride(p, [float(c) for c in _command(law)]).rms, predict_ride(p, 0.0).rms
        change = {f: 100.0 * (ride[f] / passive[f] - 1.0) for f in ("a_wb", "a_wphi", "a_wtheta")}
        assert change["a_wb"] <= comfort_study.GOAL_VS_PASSIVE, (speed, change)
        assert max(change["a_wphi"], change["a_wtheta"]) <= comfort_study.GOAL_PITCH_ROLL, (speed, change)
