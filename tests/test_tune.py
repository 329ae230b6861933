"""shems-study tune: the optimum of a 1-D problem located independently by a fine scan, the reported best
re-evaluated, the train/test split, the written parameter files, bad --vary ranges."""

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
    ],
)
def test_bad_vary_exits_2_naming_the_key(tmp_path, capsys, args, key):
    assert main(["tune", *args, "--train-seeds", "1-4", "--out", str(tmp_path / "t"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"shems-study: error: {key}"), err
    assert not (tmp_path / "t" / "tuned.yaml").exists()
