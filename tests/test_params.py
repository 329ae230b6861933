"""Parameter validation: every invalid case is refused with a message naming the field."""

import dataclasses
import math
import subprocess
import sys
import tracemalloc

import numpy as np
import pytest

import shems_plant.plant as plant_module
from shems_plant.excitation import RoadProfile
from shems_plant.model import assemble
from shems_plant.modes import modes
from shems_plant.params import MAX_DEPTH, MAX_FILE_BYTES, ParameterError, defaults, load
from shems_plant.plant import NewmarkMap
from shems_plant.plausibility import INPUT_CHUNK, LOWEST_FREQUENCY, MEMORY_LIMIT, STEPS_PER_PERIOD, memory_estimate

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
    proc = subprocess.run(
        [sys.executable, "-m", "shems_sim.cli", "--params", str(path)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert "simulation.step" in proc.stderr and "Traceback" not in proc.stderr
    blocked = tmp_path / "file"
    blocked.write_text("")
    proc = subprocess.run(
        [sys.executable, "-m", "shems_sim.cli", "--duration", "0.01", "--quiet", "--out", str(blocked / "run.mcap")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "cannot write the log" in proc.stderr and "Traceback" not in proc.stderr


def test_cli_modes_json():
    import json

    proc = subprocess.run([sys.executable, "-m", "shems_sim.cli", "--modes", "--json"], capture_output=True, text=True)
    found = json.loads(proc.stdout)
    assert len(found) == 10 and {m["dominant"] for m in found} >= {"z_b", "phi", "theta", "z_e"}


# --- parameter files at the edge: every refusal names the file position or the field ----------------


def _lol(levels: int) -> str:
    """A "billion laughs" document: ``levels`` anchors, each a list of ten aliases of the one before."""
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


EDGE_CASES = [
    (b"\x89PNG\r\n\x1a\n\x00\x00", "not UTF-8 text (byte 0x89 at offset 0)"),
    (b"body:\n  m_b: 1\xff\n", "not UTF-8 text (byte 0xff at offset 14)"),
    (("a: " + "[" * 5000 + "]" * 5000 + "\n").encode(), "line 1, column 35: collections nested deeper than 32 levels"),
    (b"body:\n  m_b: 1000\n  I_by: 3\n  m_b: 2000\n", "line 4, column 3: duplicate key 'm_b' (first at line 2)"),
    (_lol(9).encode(), "values with aliases expanded (an alias bomb?)"),
    (b"a: &a [1, *a]\n", "alias *a refers to a collection that contains it"),
    (b"- 1\n- 2\n", "parameters: the top level: expected a mapping"),
    (b"just a string\n", "parameters: the top level: expected a mapping"),
    (b"body: 5\n", "body: expected a mapping"),
    (b"body:\n  m_b: .inf\n", "body.m_b: must be finite, got inf"),
    (b"body:\n  m_b: .nan\n", "body.m_b: must be finite, got nan"),
    (b"body:\n  m_b: 1" + b"0" * 400 + b"\n", "body.m_b: 1000"),  # an int beyond float64
    (b"body:\n  m_b: 1" + b"0" * 5000 + b"\n", "not a usable YAML value"),  # beyond Python's 4300 digits
    (
        b"simulation:\n  seed: " + str(2**63).encode() + b"\n",
        "simulation.seed: 9223372036854775808 is beyond the int64",
    ),
    (b"simulation:\n  seed: -1\n", "simulation.seed: must be >= 0"),
    (b"road:\n  n_harmonics: 1.0e9\n", "road.n_harmonics: expected an integer"),
    (b"body: !!python/object:os.system {}\n", "not valid YAML"),
    (b"? [1, 2]\n: 3\n", "not valid YAML"),  # an unhashable key
    (b"body:\n  m_b: \x00\n", "not valid YAML (unacceptable character #x0000"),
]


@pytest.mark.parametrize("data,message", EDGE_CASES)
def test_bad_file_is_refused_naming_the_position_or_field(tmp_path, data, message):
    path = tmp_path / "bad.yaml"
    path.write_bytes(data)
    with pytest.raises(ParameterError) as err:
        load(path)
    assert message in str(err.value)
    assert len(str(err.value)) < 600  # values are quoted bounded, however large the input


def test_size_limit_is_checked_before_parsing(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_bytes(b"#" * MAX_FILE_BYTES + b"\n")  # a comment: valid YAML, one byte over the limit
    with pytest.raises(ParameterError, match="larger than the limit of 1048576 bytes"):
        load(path)
    path.write_bytes(b"#" * (MAX_FILE_BYTES - 1) + b"\n")
    assert load(path) == defaults()


def test_unreadable_files_are_named(tmp_path):
    with pytest.raises(ParameterError, match="missing.yaml: cannot read parameter file"):
        load(tmp_path / "missing.yaml")
    with pytest.raises(ParameterError, match="cannot read parameter file"):
        load(tmp_path)  # a directory


def test_bounded_aliases_empty_groups_and_exponent_floats_are_accepted(tmp_path):
    path = tmp_path / "ok.yaml"
    # an anchor shared by two fields, a group whose lines are all commented out, and 1e-1 / 2e0: numbers
    # in YAML 1.2 and JSON (PyYAML alone reads them as strings)
    path.write_text(
        "suspension:\n  k_sf: &k 30000.0\n  k_sr: *k\nbody:\n  # m_b: 1\nroad:\n  n0: 1e-1\n"
        "simulation:\n  duration: 2e0\n"
    )
    p = load(path)
    assert p.suspension.k_sr == p.suspension.k_sf == 30000.0
    assert p.body == defaults().body and p.road.n0 == 0.1 and p.simulation.duration == 2.0
    path.write_text(_lol(3))  # 1000 expanded values: bounded, accepted by the reader, refused by the schema
    with pytest.raises(ParameterError, match="a0: unknown parameter"):
        load(path)


def test_nesting_limit(tmp_path):
    path = tmp_path / "deep.yaml"
    path.write_text("body:\n  m_b: " + "[" * (MAX_DEPTH - 2) + "1" + "]" * (MAX_DEPTH - 2) + "\n")
    with pytest.raises(ParameterError, match="body.m_b: expected a number"):  # within the limit: the schema
        load(path)
    path.write_text("body:\n  m_b: " + "[" * (MAX_DEPTH - 1) + "1" + "]" * (MAX_DEPTH - 1) + "\n")
    with pytest.raises(ParameterError, match="collections nested deeper than 32 levels"):
        load(path)


# --- physical plausibility -------------------------------------------------------------------------

PLAUSIBILITY = [
    (
        {"mounts": {"x": [0.0] * 4, "y": [0.0] * 4}},
        "mounts.x, mounts.y: the four mounts do not hold the engine in pitch/roll",
    ),
    ({"mounts": {"x": [0.0] * 4}}, "do not hold the engine in pitch ("),
    ({"mounts": {"y": [0.1] * 4}}, "do not hold the engine in roll ("),
    ({"engine": {"m_e": 1e300}}, "engine.m_e: 1e+300 kg is outside the physical envelope [0.001, 1e+06] kg"),
    ({"body": {"m_b": 1e-300}}, "body.m_b: 1e-300 kg is outside the physical envelope"),
    ({"excitation": {"M_e": 1e300}}, "excitation.M_e: 1e+300 N m is outside the physical envelope"),
    ({"suspension": {"k_sf": 1e-300, "k_sr": 1e-300}}, "suspension.k_sf: 1e-300 N/m is outside"),
    ({"excitation": {"lam": 1.5}}, "excitation.lam: 1.5 is outside the physical envelope [0.001, 0.999]"),
    ({"road": {"n_harmonics": 10**9}}, "road.n_harmonics: must be 1 .. 100000 (see shems_plant/plausibility.py), got"),
    ({"simulation": {"duration": 1e9}}, "1e+09 s at 0.0005 s is 2e+12 integration steps, above the limit of 1e+08"),
    ({"simulation": {"step": 1e-9}}, "10 s at 1e-09 s is 1e+10 integration steps"),
    # 2nd engine order 2 * 9000 / 60 = 300 Hz > 1 / (10 * 0.5 ms) = 200 Hz
    ({"excitation": {"rpm": 9000.0}}, "excitation.rpm, simulation.step: the 2nd engine order at 9000 rpm is 300 Hz"),
    # n_max v = 10 cycle/m * 25 m/s = 250 Hz > 200 Hz
    (
        {"road": {"n_max": 10.0, "speed_kmh": 90.0}},
        "road.n_max, road.speed_kmh, simulation.step: the road's highest frequency",
    ),
]


@pytest.mark.parametrize("override,message", PLAUSIBILITY)
def test_implausible_parameters_are_refused(override, message):
    with pytest.raises(ParameterError) as err:
        load(overrides=override)
    assert message in str(err.value)


def test_soft_suspension_is_refused_below_the_lowest_frequency():
    # body bounce on four springs of 2 N/m: f = sqrt(4 * 2 / (1150 + 180)) / (2 pi) = 0.0123 Hz < 0.05 Hz
    with pytest.raises(ParameterError, match=r"not held on its springs: the lowest natural frequency is 0.01\d* Hz"):
        load(overrides={"suspension": {"k_sf": 2.0, "k_sr": 2.0}})
    assert (
        min(m.frequency for m in modes(assemble(load(overrides={"suspension": {"k_sf": 400.0, "k_sr": 400.0}}))))
        > LOWEST_FREQUENCY
    )  # 0.17 Hz: soft, but held


def test_excitation_limit_is_one_tenth_of_the_step_frequency():
    # at h = 0.5 ms the limit is 200 Hz: the 2nd engine order 2 rpm / 60 reaches it at 6000 rpm
    load(overrides={"excitation": {"rpm": 6000.0}})
    with pytest.raises(ParameterError, match="2nd engine order"):
        load(overrides={"excitation": {"rpm": 6001.0}})
    # a finer step resolves it: at h = 0.1 ms the limit is 1000 Hz
    load(overrides={"excitation": {"rpm": 9000.0}, "simulation": {"step": 1e-4}})


def test_trapezoidal_period_error_at_the_excitation_limit():
    """The margin's reason, measured on the integrator: an undamped oscillator at f = 1 / (10 h) integrated
    by the plant's Newmark map has the period elongation (omega h / 2) / atan(omega h / 2) - 1 = 3.2 %."""
    h = 1e-3
    omega = 2 * math.pi / (STEPS_PER_PERIOD * h)
    # ten uncoupled unit masses on springs omega^2, no damping (the mount rows enter only with c_semi = 0)
    model = dataclasses.replace(
        assemble(defaults()), M=np.eye(10), K=np.eye(10) * omega**2, C_passive=np.zeros((10, 10))
    )
    T = NewmarkMap(model, h)(np.zeros(4))
    x = np.zeros(34)  # [q; v; f; sigma]: q = 1 at rest (a = -omega^2 q, the equilibrium's), no input
    x[0] = 1.0
    q = []
    for _ in range(400):
        x[:24] = T @ x
        q.append(x[0])
    # the discrete solution is cos(Omega j h): Omega from the one-step recurrence q_{j+1} + q_{j-1} = 2 cos(Omega h) q_j
    cos_Oh = (q[2] + q[0]) / (2 * q[1])
    elongation = omega / (math.acos(cos_Oh) / h) - 1
    assert elongation == pytest.approx(0.5 * omega * h / math.atan(0.5 * omega * h) - 1, rel=1e-6)
    assert 0.03 < elongation < 0.035


def test_memory_estimate_bounds_the_measured_road_sampler():
    """The estimate is an upper bound of the road sampler's measured peak, and not a loose one."""
    p = load(overrides={"road": {"n_harmonics": 3000}})
    road = RoadProfile(p.road, p.geometry.a + p.geometry.b, 1)
    assert INPUT_CHUNK == plant_module._CHUNK
    tracemalloc.start()
    road.sample(0.0, p.simulation.step, INPUT_CHUNK)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < memory_estimate(p) < 2 * peak


def test_a_run_whose_records_would_not_fit_in_memory_is_refused():
    """The batch run keeps RESULT_BYTES_PER_STEP per control step: 4.9e4 s (below the step limit) would need
    2.7 GB, above MEMORY_LIMIT; the default 10 s needs a few MB."""
    from shems_plant.plausibility import check_resources
    from shems_sim.runner import RESULT_BYTES_PER_STEP

    check_resources(defaults(), RESULT_BYTES_PER_STEP)
    long = defaults().replace(simulation={"duration": 4.9e4})
    with pytest.raises(ParameterError, match="road.n_harmonics, simulation.duration: 400 road harmonics over 49000 s"):
        check_resources(long, RESULT_BYTES_PER_STEP)


def test_defaults_pass_every_check_with_room():
    p = defaults()
    assert memory_estimate(p) < MEMORY_LIMIT / 100
    assert 2 * p.excitation.rpm / 60 < 1 / (STEPS_PER_PERIOD * p.simulation.step) / 3
