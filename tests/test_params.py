"""Parameter validation: every invalid case is refused with a message naming the field."""

import subprocess
import sys

import pytest

from shems_plant.params import ParameterError, load

CASES = [
    ("body:\n  m_b: -1\n", "body.m_b: must be > 0"),
    ("engine:\n  I_ex: 0\n", "engine.I_ex: must be > 0"),
    ("suspension:\n  k_sf: 0\n", "suspension.k_sf: must be > 0"),
    ("suspension:\n  c_sr: -5\n", "suspension.c_sr: must be >= 0"),
    ("mounts:\n  c_semi_min: 500\n  c_semi_max: 100\n", "mounts.c_semi_max: must be >= mounts.c_semi_min"),
    ("mounts:\n  x: [0.3, -0.3, 0.3]\n  y: [0.2, 0.2, -0.2]\n", "exactly four mounts"),
    ("road:\n  road_class: Z\n", "road.road_class: unknown ISO 8608 class 'Z'"),
    ("road:\n  speed_kmh: 0\n", "road.speed_kmh: must be > 0"),
    ("simulation:\n  step: 0.0003\n", "simulation.step: 0.0003 s does not divide"),
    ("suspension:\n  k_sff: 1\n", "suspension.k_sff: unknown parameter"),
    ("bodyy:\n  m_b: 1\n", "bodyy: unknown parameter"),
    ("tyre:\n  k_t: fast\n", "tyre.k_t: expected a number"),
    ("tyre: [1, 2\n", "not valid YAML"),
]


@pytest.mark.parametrize("text,message", CASES)
def test_invalid_file_is_refused_with_the_field(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ParameterError) as err:
        load(path)
    assert message in str(err.value)


def test_partial_file_overrides_defaults(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("road:\n  road_class: D\nsimulation:\n  duration: 2.0\n")
    p = load(path)
    assert p.road.road_class == "D" and p.simulation.duration == 2.0 and p.body.m_b == 1150.0


def test_cli_exits_2_with_message_and_no_traceback(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("simulation:\n  step: 0.0003\n")
    proc = subprocess.run([sys.executable, "-m", "shems_sim.cli", "--params", str(path)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "simulation.step" in proc.stderr and "Traceback" not in proc.stderr
    blocked = tmp_path / "file"
    blocked.write_text("")
    proc = subprocess.run([sys.executable, "-m", "shems_sim.cli", "--duration", "0.01", "--quiet",
                           "--out", str(blocked / "run.mcap")], capture_output=True, text=True)
    assert proc.returncode == 2 and "cannot write the log" in proc.stderr and "Traceback" not in proc.stderr


def test_cli_modes_json():
    import json

    proc = subprocess.run([sys.executable, "-m", "shems_sim.cli", "--modes", "--json"], capture_output=True, text=True)
    found = json.loads(proc.stdout)
    assert len(found) == 10 and {m["dominant"] for m in found} >= {"z_b", "phi", "theta", "z_e"}
