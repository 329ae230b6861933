"""``shems-sim`` on bad input: exit 2 with a message naming the option, field or setting, no traceback;
exit 3 with the step and quantity when a run diverges, the log kept readable."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import subprocess
import sys
from collections.abc import Sequence

import numpy as np
import pytest

from shems_controller.laws import make_law
from shems_msgs_py.contract import BODY_ACCEL
from shems_msgs_py.log import read_log
from shems_plant.model import N_DOF
from shems_plant.params import defaults
from shems_plant.plant import DIVERGENCE_LIMIT, DivergenceError, Plant
from shems_sim import cli
from shems_sim.runner import simulate


def run_cli(argv: Sequence[str]) -> tuple[int, str, str]:
    """``shems_sim.cli.main(argv)`` in-process: (exit status, stdout, stderr); argparse's exits included."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(list(argv))
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 2
    return code, out.getvalue(), err.getvalue()


def assert_refused(argv: Sequence[str], *names: str) -> str:
    code, _out, err = run_cli(argv)
    assert code == 2, err
    assert err.count("shems-sim: error:") == 1 and "Traceback" not in err
    for name in names:
        assert name in err
    return err


SHORT = ["--duration", "0.01", "--quiet"]

# The --set examples of issue 11 (each a traceback before), with the setting the message must name.
BAD_SETTINGS = [
    ("fuzzy9", "resolution=0", "fuzzy9: resolution: 0 outside [201, 100001]"),
    ("fuzzy9", "resolution=-5", "fuzzy9: resolution: -5 outside"),
    ("fuzzy9", "resolution=2.5", "fuzzy9: resolution: expected an integer, got 2.5"),
    ("fuzzy9", "resolution=1", "fuzzy9: resolution: 1 outside"),
    ("fuzzy9", "resolution=1e9", "fuzzy9: resolution: 1000000000 outside"),
    ("fuzzy3", "z_scale=[1,2]", "fuzzy3: z_scale: expected a number, got [1, 2]"),
    ("fuzzy9", "z_scale=NaN", "fuzzy9: z_scale: must be finite"),
    ("fuzzy9", "v_scale=1e999", "fuzzy9: v_scale: must be finite"),
    ("constant", "c_constant=abc", "constant: c_constant: expected a number, got 'abc'"),
    ("constant", "c_constant=5000", "constant: c_constant=5000.0 outside [0.0, 2000.0]"),
    ("skyhook", "c_sky=abc", "skyhook: c_sky: expected a number, got 'abc'"),
    ("skyhook", "skyhook_mode=sometimes", "skyhook: skyhook_mode: must be one of continuous, on-off"),
    ("passive", "z_scale=1e-3", "passive: unknown setting 'z_scale'"),
    ("fuzzy9", "c_min=-5", "fuzzy9: c_min: must be >= 0.0, got -5"),
    ("fuzzy9", "c_min=abc", "fuzzy9: c_min: expected a number"),
    (
        "fuzzy9",
        "c_max=5000",
        "the law's range [0, 5000] N s/m must lie within the vehicle's "
        "[mounts.c_semi_min, mounts.c_semi_max] = [0, 2000] N s/m",
    ),
    ("fuzzy9", "c_min=1500 c_max=1000", "fuzzy9: need c_min <= c_max, got c_min=1500, c_max=1000"),
    ("fuzzy9", "noequals", "argument --set: expected KEY=VALUE"),
    ("fuzzy9", "=5", "argument --set: expected KEY=VALUE"),
    ("fuzzy9", "resolution=1" + "0" * 5000, "argument --set: resolution: Exceeds the limit"),
]


@pytest.mark.parametrize("law,setting,message", BAD_SETTINGS)
def test_bad_law_setting_exits_2_naming_it(law, setting, message):
    options = [arg for item in setting.split(" ") for arg in ("--set", item)]
    assert_refused(["--law", law, *options, *SHORT], message)


def test_damping_range_setting_narrows_the_law():
    # --set c_min=5 crashed with "multiple values for argument"; 5 lies within the mounts' [0, 2000]
    code, out, err = run_cli(["--law", "fuzzy9", "--set", "c_min=500", "--set", "c_max=1500", "--json", *SHORT])
    assert code == 0, err
    summary = json.loads(out)
    assert summary["settings"]["c_min"] == 500.0 and summary["settings"]["c_max"] == 1500.0
    assert 500.0 <= summary["c_semi_mean"] <= 1500.0


BAD_OPTIONS = [
    (["--duration", "1e9"], "simulation.duration, simulation.step: 1e+09 s at 0.0005 s is 2e+12 integration steps"),
    (["--duration", "inf"], "argument --duration: expected a finite number of seconds > 0, got 'inf'"),
    (["--duration", "nan"], "argument --duration"),
    (["--duration", "-1"], "argument --duration"),
    (["--duration", "0"], "argument --duration"),
    (["--duration", "ten"], "argument --duration"),
    (["--duration", "0.0015"], "simulation.duration: 0.0015 s is not a whole number of control periods"),
    (["--seed", "-1"], "argument --seed: expected an integer in [0, 2^63 - 1], got '-1'"),
    (["--seed", str(2**63)], "argument --seed"),
    (["--seed", "1.5"], "argument --seed: expected an integer"),
    (["--law", "nonsense"], "argument --law: invalid choice: 'nonsense'"),
    (["--out", ""], "argument --out: expected a file path, got an empty path"),
]


@pytest.mark.parametrize("argv,message", BAD_OPTIONS)
def test_bad_option_exits_2_naming_it(argv, message):
    assert_refused([*argv, "--quiet"], message)


def test_params_file_errors_exit_2(tmp_path):
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(bytes(range(256)))
    assert_refused(["--params", str(binary), *SHORT], "binary.yaml: not UTF-8 text")
    zero = tmp_path / "zero.yaml"
    zero.write_text("mounts:\n  x: [0, 0, 0, 0]\n  y: [0, 0, 0, 0]\n")
    assert_refused(
        ["--params", str(zero), *SHORT], "mounts.x, mounts.y: the four mounts do not hold the engine in pitch/roll"
    )
    assert_refused(["--params", str(zero), "--modes"], "do not hold the engine")  # no LinAlgError either
    assert_refused(["--params", str(tmp_path / "missing.yaml"), *SHORT], "missing.yaml: cannot read parameter file")


def test_law_block_of_the_params_file(tmp_path):
    """The study tool's tuned files: a ``law:`` mapping beside the vehicle/scenario overrides."""
    path = tmp_path / "tuned.yaml"
    path.write_text("law:\n  name: fuzzy9\n  z_scale: 1e-3\n  c_max: 1500\nroad:\n  road_class: D\n")
    code, out, err = run_cli(["--params", str(path), "--json", *SHORT])
    assert code == 0, err
    summary = json.loads(out)
    assert (
        summary["law"] == "fuzzy9" and summary["settings"]["z_scale"] == 1e-3 and summary["settings"]["c_max"] == 1500
    )
    # --set overrides one setting of the file's law, the others stay
    code, out, err = run_cli(["--params", str(path), "--set", "z_scale=2e-3", "--json", *SHORT])
    assert code == 0 and json.loads(out)["settings"] == {**summary["settings"], "z_scale": 2e-3}
    # --law naming another law replaces the file's law with its settings
    code, out, err = run_cli(["--params", str(path), "--law", "passive", "--json", *SHORT])
    assert code == 0 and json.loads(out)["settings"] == {"c_min": 0.0, "c_max": 2000.0}
    # the vehicle part of the file applies in every case: class D has 4x the PSD of the default C
    code, out_c, err = run_cli(["--law", "passive", "--json", *SHORT])
    assert json.loads(out)["body_accel_rms"] != json.loads(out_c)["body_accel_rms"]
    for text, message in [
        ("law: fuzzy9\n", "law: expected a mapping {name: LAW"),
        ("law:\n  z_scale: 1e-3\n", "law.name: expected a law name"),
        ("law:\n  name: nonsense\n", "unknown law 'nonsense'"),
        ("law:\n  name: fuzzy9\n  z_scale: abc\n", "fuzzy9: z_scale: expected a number, got 'abc'"),
        ("law:\n  name: fuzzy9\n  1: 2\n", "law.1: a setting name must be a string"),
    ]:
        path.write_text(text)
        assert_refused(["--params", str(path), *SHORT], message)


def test_a_finite_state_beyond_the_limit_counts_as_diverged():
    """A state whose squares would overflow r.m.s. sums diverges although it is finite."""
    p = defaults().replace(simulation={"duration": 0.01})
    plant = Plant(p)
    plant._batch._x[0, N_DOF + 3] = 10 * DIVERGENCE_LIMIT  # q of z_e (after F): far beyond any car, but finite
    with pytest.raises(DivergenceError, match="diverged at step 1: .* of .* is not finite or beyond 1e"):
        plant.advance(np.zeros(4))


def test_a_run_that_slips_through_the_checks_and_diverges_exits_3_and_keeps_its_log(tmp_path):
    """A parameter set built in code without validation (M_e = 1e300 N m: a mean engine torque no engine has)
    diverges; the run stops with exit 3 naming step and quantity, the log keeps a failed status. (m_b = 1e-300 kg
    diverged only from rest: the stationary start is in equilibrium, and the unconditionally stable integrator
    then keeps the state bounded.)"""
    p = defaults()
    bad = dataclasses.replace(
        p,
        excitation=dataclasses.replace(p.excitation, M_e=1e300),
        simulation=dataclasses.replace(p.simulation, duration=0.05),
    )
    law = make_law("passive", 0.0, 2000.0)
    log = tmp_path / "run.mcap"
    err = io.StringIO()
    with contextlib.redirect_stderr(err), np.errstate(all="ignore"):
        code = cli.run(bad, law, str(log), quiet=True)
    assert code == cli.EXIT_DIVERGED == 3
    assert "shems-sim: error: scenario 0 diverged at step 1: " in err.getvalue()
    content = read_log(log)
    assert content.complete and content.statuses[-1]["state"] == "failed"
    assert "diverged at step 1" in content.statuses[-1]["reason"] and len(content.samples[BODY_ACCEL]) == 1
    with pytest.raises(DivergenceError):  # the same through the runner's API
        with np.errstate(all="ignore"):
            simulate(bad, law)


def test_real_process_exit_codes(tmp_path):
    """Through the installed entry point: exit 2 without traceback for two classes of the issue."""
    deep = tmp_path / "deep.yaml"
    deep.write_text("a: " + "[" * 5000 + "]" * 5000 + "\n")
    for argv, name in [
        (["--params", str(deep)], "collections nested deeper than 32 levels"),
        (["--law", "fuzzy9", "--set", "resolution=0"], "fuzzy9: resolution"),
    ]:
        proc = subprocess.run(
            [sys.executable, "-m", "shems_sim.cli", *argv, *SHORT], capture_output=True, text=True, timeout=60
        )
        assert proc.returncode == 2 and name in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("block_steps", [7, 1024])
def test_the_log_holds_the_plant_samples_of_every_step(tmp_path, monkeypatch, block_steps):
    """The batch run writes its steps in blocks (``write_rows``); the messages are those of stepping the
    single-scenario Plant and encoding each sample, in the same order, whatever the block length."""
    from shems_msgs_py import cdr
    from shems_msgs_py.contract import CLOCK, DAMPING_CMD, EXCITATION, MOUNT_STATE
    from shems_msgs_py.log import iter_raw
    from shems_msgs_py.samples import DampingCommand
    from shems_sim import runner

    monkeypatch.setattr(runner, "BLOCK_STEPS", block_steps)
    params = defaults().replace(simulation={"duration": 0.05})
    law = make_law("fuzzy9", params.mounts.c_semi_min, params.mounts.c_semi_max)
    simulate(params, law, tmp_path / "run.mcap")
    logged = [m for m in iter_raw(tmp_path / "run.mcap") if m[0] in runner.STEP_TOPICS]
    expected = []
    plant = Plant(params)
    while not plant.finished:
        mount, body, excitation = plant.observe()
        c_semi = law(mount)
        t_ns = plant.time_ns
        expected += [
            (CLOCK, t_ns, cdr.encode_clock(t_ns)),
            (MOUNT_STATE, t_ns, mount.encode()),
            (BODY_ACCEL, t_ns, body.encode()),
            (EXCITATION, t_ns, excitation.encode()),
            (DAMPING_CMD, t_ns, DampingCommand(mount.step, mount.t, c_semi).encode()),
        ]
        plant.advance(c_semi)
    assert len(logged) == 5 * plant.n_steps
    assert [(topic, t, bytes(data)) for topic, t, data in logged] == expected


def test_an_interrupted_run_keeps_every_step_held_once(tmp_path, monkeypatch):
    """Ctrl-C (here raised by the progress callback at step 15, inside the third block of 7 steps): the log
    holds steps 0..14, each once, in order, and closes readable."""
    from shems_sim import runner

    monkeypatch.setattr(runner, "BLOCK_STEPS", 7)
    params = defaults().replace(simulation={"duration": 0.3})

    def interrupt(k, n):
        if k >= 15:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        simulate(params, make_law("fuzzy3", 0.0, 2000.0), tmp_path / "cut.mcap", progress=interrupt)
    content = read_log(tmp_path / "cut.mcap")
    assert content.complete and not content.warnings
    for topic in runner.STEP_TOPICS[1:]:
        assert [s.step for s in content.samples[topic]] == list(range(15)), topic
