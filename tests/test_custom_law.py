"""examples/custom_law installed for real: its law by name in batch and through the three nodes, same numbers,
and every logged command equal to the groundhook formula on the logged mount state."""

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from shems_controller import laws
from shems_msgs_py.contract import BODY_ACCEL, DAMPING_CMD, MOUNT_STATE
from shems_msgs_py.log import read_log
from tests.ros_fixtures import BIN, nodes, ros_env  # noqa: F401  (the fixtures that start and end real nodes)

PACKAGE = Path(__file__).resolve().parents[1] / "examples" / "custom_law"
C_GROUND = 1500.0  # N s/m
DURATION = 1.0  # s


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The example package installed (its build backend from the package index, as any install) into a
    directory of its own on this process's sys.path, and the PYTHONPATH of the processes the tests start:
    the venv itself stays as it is, so tests running beside these in other processes never see the plugin."""
    target = tmp_path_factory.mktemp("plugin")
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "--quiet"]
    subprocess.run([*pip, "install", "--no-deps", "--target", str(target), str(PACKAGE)], check=True, timeout=180)
    sys.path.insert(0, str(target))
    importlib.invalidate_caches()
    laws.registry.cache_clear()
    try:
        yield {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, (str(target), os.environ.get("PYTHONPATH"))))}
    finally:
        sys.path.remove(str(target))
        importlib.invalidate_caches()
        laws.registry.cache_clear()


def groundhook(state) -> list[float]:
    """The law of examples/custom_law/README.md, mount by mount, in plain floats (c_min 0, c_max 2000)."""
    out = []
    for zdot_rel, zdot_engine in zip(state.zdot_rel.tolist(), state.zdot_engine.tolist()):
        zdot_body = zdot_engine - zdot_rel
        c = -C_GROUND * zdot_body / zdot_rel if zdot_body * zdot_rel < 0 else 0.0
        out.append(min(max(c, 0.0), 2000.0))
    return out


@pytest.fixture(scope="module")
def batch(installed, tmp_path_factory):
    path = tmp_path_factory.mktemp("gh") / "batch.mcap"
    done = subprocess.run(
        [
            str(BIN / "shems-sim"),
            "--law",
            "groundhook",
            "--set",
            f"c_ground={C_GROUND}",
            "--duration",
            str(DURATION),
            "--out",
            str(path),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=installed,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout), read_log(path)


def test_registered_by_name_with_its_settings(installed):
    assert "groundhook" in laws.law_names() and not laws.broken_plugins()
    assert [s.name for s in laws.law_settings("groundhook")] == ["c_min", "c_max", "c_ground"]
    with pytest.raises(laws.LawError, match="groundhook: c_ground: expected a number"):
        laws.make_law("groundhook", 0.0, 2000.0, c_ground="soft")
    law = laws.make_law("groundhook", 100.0, 1800.0)
    assert law.settings() == {"c_min": 100.0, "c_max": 1800.0, "c_ground": 1800.0}


def test_stackable_scenarios_equal_each_law_alone(installed):
    rng = np.random.default_rng(3)
    z, v, ve = (rng.normal(0.0, s, (6, 4)) for s in (1e-3, 0.05, 0.05))
    members = [
        laws.make_law("groundhook", 0.0, 2000.0, c_ground=c) for c in (200.0, 900.0, 1500.0, 200.0, 3000.0, 50.0)
    ]
    batch_law = laws.stack_laws(members)
    assert len(batch_law._groups) == 1  # one broadcast call with c_ground as a column
    stacked = batch_law(z, v, ve)
    for i, law in enumerate(members):
        np.testing.assert_array_equal(stacked[i], law.damping_batch(z[i : i + 1], v[i : i + 1], ve[i : i + 1])[0])


def test_batch_commands_are_the_formula_on_the_logged_state(batch):
    summary, log = batch
    assert summary["law"] == "groundhook" and summary["settings"]["c_ground"] == C_GROUND
    assert log.run_info["law"] == {
        "name": "groundhook",
        "settings": {"c_min": 0.0, "c_max": 2000.0, "c_ground": C_GROUND},
    }
    states, commands = log.samples[MOUNT_STATE], log.samples[DAMPING_CMD]
    assert len(states) == len(commands) == round(DURATION * 1000)
    expected = np.array([groundhook(s) for s in states])
    got = np.array([c.c_semi for c in commands])
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-9)
    # a law that works: off (c_min) part of the time, between the limits part of the time (6.8 % of the
    # commands from the stationary start; the start from rest gave more, its first steps' small velocities)
    assert 0.2 < np.mean(got == 0.0) < 0.8 and np.mean((got > 0.0) & (got < 2000.0)) > 0.03


def test_distributed_equals_batch(installed, batch, nodes, tmp_path):
    _summary, reference = batch
    nodes.env = {**nodes.env, "PYTHONPATH": installed["PYTHONPATH"]}
    log = tmp_path / "dist.mcap"
    nodes.start("recorder", "-p", f"output:={log}")
    nodes.start("controller", "-p", "law:=groundhook", "-p", f"c_ground:={C_GROUND}")
    plant = nodes.start("plant", "-p", f"simulation.duration:={DURATION}", "-p", "wait_for_recorder:=true")
    assert plant.wait(timeout=120) == 0, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=20) == 0, nodes.output("recorder")
    dist = read_log(log)
    assert dist.run_info["law"]["name"] == "groundhook" and dist.run_info["mode"] == "lockstep"
    assert dist.statuses[-1]["counters"]["failsafe_steps"] == 0
    for topic, field in ((DAMPING_CMD, "c_semi"), (BODY_ACCEL, "body"), (MOUNT_STATE, "zdot_rel")):
        ordered = sorted(dist.samples[topic], key=lambda s: s.step)
        assert [s.step for s in ordered] == list(range(round(DURATION * 1000))), topic
        np.testing.assert_array_equal(
            [getattr(s, field) for s in ordered], [getattr(s, field) for s in reference.samples[topic]], err_msg=topic
        )
