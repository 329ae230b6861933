"""The example scripts run (as processes), and the figures they print are the CLI's (shems-sim / shems-rms, their
mains in this process) on the same case."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from shems_analysis.cli import main as rms_main
from shems_msgs_py.contract import DAMPING_CMD, MOUNT_STATE
from shems_msgs_py.log import read_log
from shems_sim.cli import main as sim_main

from .test_cli_fuzz import call

ROOT = Path(__file__).resolve().parents[1]
DURATION = "1"  # s: short, the figures are compared, not judged
FIGURES = ("a_wb", "a_wphi", "a_wtheta", "a_v")


def run(command: list[str]) -> str:
    done = subprocess.run(command, capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return done.stdout


def example(name: str, *args: str) -> dict[str, float]:
    """The ``name = value`` lines a script prints."""
    out = run([sys.executable, str(ROOT / "examples" / name), *args])
    return {key: float(value) for key, value in re.findall(r"^(\w+) = (\S+)$", out, re.MULTILINE)}


def cli(main, *argv: str) -> str:
    """A command's ``main`` in this process (the example scripts are the processes here): its output."""
    code, out, err = call(main, argv)
    assert code == 0, err
    return out


def cli_figures(log: Path) -> dict:
    return json.loads(cli(rms_main, str(log), "--json"))[0]


def assert_close(printed: dict[str, float], reference: dict, keys) -> None:
    for key in keys:  # printed with 12 significant digits
        assert printed[key] == pytest.approx(reference[key], rel=1e-11, abs=1e-15), key


@pytest.fixture(scope="module")
def fuzzy3_logs(tmp_path_factory):
    """The example's batch run and shems-sim's of the same case."""
    tmp = tmp_path_factory.mktemp("examples")
    printed = example("batch_run.py", "--law", "fuzzy3", "--duration", DURATION, "--out", str(tmp / "example.mcap"))
    summary = json.loads(
        cli(sim_main, "--law", "fuzzy3", "--duration", DURATION, "--out", str(tmp / "cli.mcap"), "--json")
    )
    return printed, summary, tmp / "example.mcap", tmp / "cli.mcap"


def test_batch_run_prints_the_figures_of_shems_sim_and_shems_rms(fuzzy3_logs):
    printed, summary, _example_log, cli_log = fuzzy3_logs
    assert_close(printed, summary["body_accel_rms"], ("z_b_m_s2", "phi_rad_s2", "theta_rad_s2"))
    assert_close(printed, summary, ("c_semi_mean",))
    assert_close(printed, cli_figures(cli_log), FIGURES)


def test_read_log_computes_the_metrics_of_shems_rms(fuzzy3_logs):
    _printed, _summary, _example_log, cli_log = fuzzy3_logs
    printed = example("read_log.py", str(cli_log))
    reference = cli_figures(cli_log)
    assert_close(
        printed, reference, [f"{name}{suffix}" for name in FIGURES[:3] for suffix in ("", "_vdv", "_mtvv", "_crest")]
    )
    assert_close(printed, reference, ("a_v",))


def test_custom_law_script(tmp_path):
    """Slope 0 is the passive law (same figures as shems-sim --law passive); the default slope acts, and its
    logged commands are the script's formula on the logged states; its printed figures are shems-rms's."""
    flat = example("custom_law.py", "--slope", "0", "--duration", DURATION, "--out", str(tmp_path / "flat.mcap"))
    cli(sim_main, "--law", "passive", "--duration", DURATION, "--out", str(tmp_path / "passive.mcap"))
    assert_close(flat, cli_figures(tmp_path / "passive.mcap"), FIGURES)

    printed = example("custom_law.py", "--duration", DURATION, "--out", str(tmp_path / "amplitude.mcap"))
    assert_close(printed, cli_figures(tmp_path / "amplitude.mcap"), FIGURES)
    assert printed["a_wb"] != pytest.approx(flat["a_wb"], rel=1e-3)  # the law changes the ride
    log = read_log(tmp_path / "amplitude.mcap")
    z_rel = np.array([s.z_rel for s in log.samples[MOUNT_STATE]])
    c_semi = np.array([c.c_semi for c in log.samples[DAMPING_CMD]])
    np.testing.assert_allclose(c_semi, np.minimum(2.0e6 * np.abs(z_rel), 2000.0), rtol=1e-12)
    assert printed["c_semi_mean"] == pytest.approx(c_semi.mean(), rel=1e-11)
