"""Fuzz tests: random parameter documents, field values, bytes and command lines give exit 0, 2 or 3 with
a named message, never a traceback; a parameter set the checks accept runs to a finite result.

Each test is bounded (``max_examples``, a per-example ``deadline``; the runs simulate 0.01 s), so the
file takes ~30 s; hypothesis' example database is off, so runs do not depend on earlier ones.
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import yaml
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from shems_controller.laws import law_names, law_settings
from shems_plant.params import ParameterError, default_dict, load
from shems_plant.plausibility import integration_steps, memory_estimate
from tests.test_sim_cli import SHORT, run_cli

FUZZ = settings(
    max_examples=60,
    deadline=5000,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

DEFAULTS = default_dict()
FIELDS = [(g, f) for g, group in DEFAULTS.items() for f in group]
NAMES = sorted(
    {*DEFAULTS, *(f for _g, f in FIELDS), "law", "name", *(s.name for law in law_names() for s in law_settings(law))}
)

scalars = st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8) | st.sampled_from(law_names())
keys = st.sampled_from(NAMES) | st.text(max_size=6) | st.integers(-3, 3)
trees = st.recursive(
    scalars,
    lambda children: st.lists(children, max_size=4) | st.dictionaries(keys, children, max_size=5),
    max_leaves=25,
)
documents = st.dictionaries(st.sampled_from(sorted(DEFAULTS)) | keys, trees, max_size=4) | trees


def check_outcome(code: int, err: str) -> None:
    """Exit 0, 2 or 3; a failure has exactly one ``shems-sim: error:`` line and no traceback."""
    assert code in (0, 2, 3), err
    assert "Traceback" not in err
    if code:
        assert "shems-sim: error:" in err and len(err) < 5000, err


def run_file(data: bytes, *argv: str) -> tuple[int, str, str]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "p.yaml"
        path.write_bytes(data)
        return run_cli(["--params", str(path), *SHORT, *argv])  # argv last: its --duration wins


@FUZZ
@given(documents)
def test_random_yaml_trees(document):
    code, _out, err = run_file(yaml.safe_dump(document).encode())
    check_outcome(code, err)


def scaled(value):
    """A default value scaled by a power of ten, negated, or replaced by another kind."""
    exponents = st.integers(-12, 12).map(lambda k: 10.0**k) | st.floats(0.05, 20.0)  # far out, or near
    if isinstance(value, bool) or not isinstance(value, (int, float, list)):
        return st.just(value) | scalars
    if isinstance(value, list):
        return st.lists(st.sampled_from(value) | st.floats(-1.0, 1.0) | scalars, max_size=6)
    numbers = exponents.map(lambda s: value * s) | exponents.map(lambda s: -value * s - s)
    if isinstance(value, int):
        numbers = numbers.map(lambda x: int(x) if math.isfinite(x) else x)
    return st.one_of(numbers, numbers, numbers, scalars)  # mostly numbers: these reach the physical checks


@st.composite
def overrides(draw):
    chosen = draw(st.lists(st.sampled_from(FIELDS), min_size=1, max_size=3, unique=True))
    out: dict = {}
    for group, name in chosen:
        out.setdefault(group, {})[name] = draw(scaled(DEFAULTS[group][name]))
    return out


@FUZZ
@given(overrides())
def test_random_values_in_random_fields(override):
    """Refused with the field named, or accepted; an accepted set that is cheap to run gives exit 0:
    the plausibility checks leave no divergence (exit 3) for what they accept."""
    try:
        p = load(overrides=override)
    except ParameterError as exc:
        named = [f"{g}.{f}" for g, fields in override.items() for f in fields]
        assert (
            any(n in str(exc) for n in named)
            or "mounts.x, mounts.y" in str(exc)
            or "suspension.k_sf, suspension.k_sr, tyre.k_t" in str(exc)
        ), (override, str(exc))
        return
    short = p.replace(
        simulation={"duration": p.simulation.control_period * max(1, round(0.01 / p.simulation.control_period))}
    )
    assume(integration_steps(short) < 50_000 and memory_estimate(short) < 200e6)
    event("accepted and run")
    text = yaml.safe_dump(override).encode()
    code, out, err = run_file(text, "--law", "fuzzy9", "--json", "--duration", str(short.simulation.duration))
    assert code == 0, (override, err)
    rms = json.loads(out)["body_accel_rms"]
    assert all(math.isfinite(v) for v in rms.values())


@FUZZ
@given(st.binary(max_size=300))
def test_random_bytes(data):
    code, _out, err = run_file(data)
    check_outcome(code, err)


@FUZZ
@given(st.binary(min_size=1, max_size=40), st.integers(0, 10_000))
def test_byte_flips_in_a_valid_file(patch, where):
    """Bytes pasted into a real parameter file (here the shipped defaults, with their comments)."""
    text = Path(__file__).parents[1].joinpath("shems_plant", "defaults.yaml").read_bytes()
    where %= len(text)
    code, _out, err = run_file(text[:where] + patch + text[where + len(patch) :])
    check_outcome(code, err)


setting_names = st.sampled_from(sorted({s.name for law in law_names() for s in law_settings(law)})) | st.text(
    max_size=5
)
values = (
    st.integers().map(str)
    | st.floats().map(repr)
    | st.text(max_size=10)
    | st.sampled_from(["[1,2]", "{}", "null", "true", "NaN", "-Infinity", "1e999", '"x"', "continuous"])
)
option = st.one_of(
    st.tuples(st.just("--law"), st.sampled_from(law_names()) | st.text(max_size=6)),
    st.tuples(st.just("--set"), st.builds(lambda k, v: f"{k}={v}", setting_names, values)),
    st.tuples(st.just("--set"), st.text(max_size=8)),
    st.tuples(st.just("--duration"), values),
    st.tuples(st.just("--seed"), values),
    st.tuples(st.sampled_from(["--json", "--modes", "--quiet"])),
    st.tuples(st.text(min_size=1, max_size=6)),
)


@FUZZ
@given(st.lists(option, max_size=6))
def test_random_command_lines(options):
    """Random options and values; ``--duration 0.01`` last (argparse: the last one wins) bounds the run."""
    argv = [arg for opt in options for arg in opt]
    code, _out, err = run_cli([*argv, *SHORT])
    check_outcome(code, err)
