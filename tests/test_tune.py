"""shems-study tune: the optimum of a 1-D problem located independently by a fine scan, the reported best
re-evaluated, the train/test split, the written parameter files, a --limit against passive kept, bad --vary
ranges and limits."""

import json

import numpy as np
import pytest
import yaml

from shems_plant.params import defaults
from shems_study.cli import main
from shems_study.engine import Case, run_cases

TUNE = [
    "tune",
    "--law",
    "constant",
    "--vary",
    "law.c_constant=0:2000",
    "--objective",
    "a_wb",
    "--train-seeds",
    "1",
    "--test-seeds",
    "2-3",
    "--duration",
    "0.5",
    "--maxiter",
    "6",
    "--popsize",
    "6",
    "--quiet",
]


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    out = tmp_path_factory.mktemp("tune")
    assert main([*TUNE, "--out", str(out)]) == 0
    return out, json.loads((out / "tune.json").read_text())


def _a_wb(c_constant, seed):
    p = defaults().replace(simulation={"duration": 0.5, "seed": seed})
    return [r["a_wb_m_s2"] for r in run_cases([Case(p, "constant", {"c_constant": float(c)}) for c in c_constant])]


def test_best_matches_a_fine_scan_and_its_re_evaluation(tuned):
    _, record = tuned
    best = record["best"]["c_constant"]
    scan = np.linspace(0.0, 2000.0, 41)  # 50 N s/m apart
    values = np.array(_a_wb(scan, 1))
    assert record["train_objective"] == _a_wb([best], 1)[0]  # the reported objective is the best's own
    assert record["train_objective"] <= values.min() * (1 + 1e-3)  # no worse than the scan's minimum
    i = int(np.argmin(values))
    assert abs(best - scan[i]) <= 100.0  # and near the scan's minimiser


def test_reported_on_disjoint_test_seeds_against_the_references(tuned):
    _, record = tuned
    assert set(record["train_seeds"]).isdisjoint(record["test_seeds"])
    rows = record["test_rows"]
    assert {r["seed"] for r in rows} == set(record["test_seeds"]) == {2, 3}
    assert sorted({r["law"] for r in rows}) == ["constant (tuned)", "fuzzy3", "fuzzy9", "passive"]
    tuned_rows = {r["seed"]: r["a_wb_m_s2"] for r in rows if r["law"] == "constant (tuned)"}
    assert tuned_rows[2] == _a_wb([record["best"]["c_constant"]], 2)[0]


def test_parameter_files(tuned):
    out, record = tuned
    law = yaml.safe_load((out / "tuned.yaml").read_text())["law"]
    assert law == {"name": "constant", "c_constant": record["best"]["c_constant"]}
    ros = yaml.safe_load((out / "tuned_ros.yaml").read_text())
    assert ros == {"shems_controller": {"ros__parameters": {"law": "constant", "c_constant": law["c_constant"]}}}


#: a speed at which every damping that lowers a_wb raises pitch (the findings report: above ~100 km/h)
LIMIT_SPEED = 120.0


def _figures(c_constant, seed):
    p = defaults().replace(road={"speed_kmh": LIMIT_SPEED}, simulation={"duration": 1.0, "seed": seed})
    cases = [Case(p, "passive")] + [Case(p, "constant", {"c_constant": float(c)}) for c in c_constant]
    rows = run_cases(cases)
    return rows[0], rows[1:]


def test_a_limit_against_passive_is_kept_at_the_least_a_wb_within_it(tmp_path):
    """a_wb falls and pitch rises with the damping at 120 km/h, so the constrained best is the highest damping whose
    pitch stays within the limit: found by a fine scan, independently of the optimizer."""
    limit = 0.5
    out = tmp_path / "limited"
    args = [*TUNE, "--grid", f"road.speed_kmh={LIMIT_SPEED}", "--limit", f"a_wphi={limit}", "--out", str(out)]
    args[args.index("--duration") + 1] = "1.0"
    assert main(args) == 0
    record = json.loads((out / "tune.json").read_text())
    assert record["limits"] == [{"metric": "a_wphi_rad_s2", "max_change_pct": limit}]
    passive, (best,) = _figures([record["best"]["c_constant"]], 1)
    pitch = 100.0 * (best["a_wphi_rad_s2"] / passive["a_wphi_rad_s2"] - 1.0)
    assert pitch <= limit
    assert record["history"][-1]["best_worst_change_pct"]["a_wphi_rad_s2"] == pytest.approx(pitch, abs=1e-9)
    scan = np.linspace(0.0, 2000.0, 41)
    _, rows = _figures(scan, 1)
    changes = np.array([100.0 * (r["a_wphi_rad_s2"] / passive["a_wphi_rad_s2"] - 1.0) for r in rows])
    a_wb = np.array([r["a_wb_m_s2"] for r in rows])
    assert changes[-1] > limit  # the limit binds: unconstrained, the most damping would be best
    feasible = changes <= limit
    assert record["train_objective"] <= a_wb[feasible].min() * (1 + 1e-3)  # no penalty, no worse than the scan
    assert abs(record["best"]["c_constant"] - scan[feasible][np.argmin(a_wb[feasible])]) <= 100.0


@pytest.mark.parametrize(
    "args, key",
    [
        (["--law", "fuzzy9", "--vary", "law.q_scale=1:2"], "law.q_scale"),
        (["--law", "fuzzy9", "--vary", "law.z_scale=5e-3:2e-4"], "law.z_scale"),
        (["--law", "fuzzy9", "--vary", "law.z_scale=small:2e-4"], "law.z_scale"),
        (["--law", "fuzzy9", "--vary", "law.resolution=201:401"], "law.resolution"),
        (["--law", "fuzzy9", "--vary", "law.c_max=500:3000"], "law.c_max"),
        (["--law", "fuzzy9", "--vary", "law.z_scale=-1:1e-3"], "law.z_scale"),
        (["--law", "fuzzy9", "--vary", "law.z_scale=1e-3:2e-3", "--test-seeds", "3-5"], "--test-seeds"),
        (["--law", "fuzzy9", "--vary", "law.z_scale=1e-3:2e-3", "--objective", "comfort"], "--objective"),
        (["--law", "nope", "--vary", "law.z_scale=1e-3:2e-3"], "--law"),
        (["--law", "fuzzy9", "--vary", "law.z_scale=1e-3:2e-3", "--limit", "pitch=1"], "--limit: unknown metric"),
        (["--law", "fuzzy9", "--vary", "law.z_scale=1e-3:2e-3", "--limit", "a_wphi"], "--limit: expected METRIC=PCT"),
        (["--law", "fuzzy9", "--vary", "law.z_scale=1e-3:2e-3", "--limit", "a_wphi=nan"], "--limit: expected"),
        (
            ["--law", "fuzzy9", "--vary", "law.z_scale=1e-3:2e-3", "--limit", "a_wphi=1", "--limit", "a_wphi=2"],
            "--limit: a_wphi_rad_s2 is limited twice",
        ),
    ],
)
def test_bad_vary_exits_2_naming_the_key(tmp_path, capsys, args, key):
    assert main(["tune", *args, "--train-seeds", "1-4", "--out", str(tmp_path / "t"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"shems-study: error: {key}"), err
    assert not (tmp_path / "t" / "tuned.yaml").exists()


def test_a_second_stage_holds_the_earlier_stages_settings(tmp_path):
    """--settings: the settings of an earlier tuned.yaml that are not varied are those the training runs use (the
    objective re-evaluated with them, not with the law's defaults) and are written with the varied best."""
    earlier = tmp_path / "stage1.yaml"
    held = {"cap_speed": 40.0, "cap_ramp": 0.0}  # at 60 km/h (outside both windows: c_max) the cap binds
    earlier.write_text(yaml.safe_dump({"law": {"name": "comfort", **held, "cap_damping": 0.9}}))
    out = tmp_path / "stage2"
    args = ["tune", "--law", "comfort", "--vary", "law.cap_damping=0:1", *TUNE[5:], "--settings", str(earlier)]
    args += ["--grid", "road.speed_kmh=60", "--maxiter", "1", "--popsize", "2", "--out", str(out)]  # the last counts
    assert main(args) == 0
    record = json.loads((out / "tune.json").read_text())
    assert record["settings"]["fixed"] == held  # the varied cap_damping is the search's, not the file's
    law = yaml.safe_load((out / "tuned.yaml").read_text())["law"]
    assert law == {"name": "comfort", **held, "cap_damping": record["best"]["cap_damping"]}
    p = defaults().replace(road={"speed_kmh": 60.0}, simulation={"duration": 0.5, "seed": 1})
    settings = {k: v for k, v in law.items() if k != "name"}
    rows = run_cases([Case(p, "comfort", settings), Case(p, "comfort", {"cap_damping": law["cap_damping"]})])
    assert record["train_objective"] == rows[0]["a_wb_m_s2"] != rows[1]["a_wb_m_s2"]  # held, and it matters


@pytest.mark.parametrize(
    "document, message",
    [
        ({"law": {"name": "fuzzy9", "z_scale": 1e-3}}, "is a 'fuzzy9' law, not comfort"),
        ({"law": {"name": "comfort", "nope": 1.0}}, "comfort has no setting 'nope'"),
        ({"law": {"name": "comfort", "cap_damping": 2.0}}, "cap_damping"),
        ({"law": {"name": "comfort"}, "road": {"speed_kmh": 60}}, "must hold only a law: mapping"),
    ],
)
def test_bad_settings_file_exits_2(tmp_path, capsys, document, message):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(document))
    args = ["tune", "--law", "comfort", "--vary", "law.cap_ramp=0:30", "--settings", str(path)]
    assert main([*args, "--out", str(tmp_path / "t"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("shems-study: error: --settings") and message in err, err
