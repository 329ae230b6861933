"""The run identity a node takes from a run_info (shems_msgs_py.run_info.parse_run_info): only a complete, valid
run_info as the plant writes it sets a run; every stray or broken one is refused, naming the field."""

import json
import math

import pytest

from shems_msgs_py.run_info import RunIdentity, parse_run_info, run_info


@pytest.fixture()
def document(params) -> dict:
    """A run_info with the fields the plant node writes (shems_plant/node.py, ``PlantNode.run``)."""
    law = {"name": "fuzzy9", "settings": {"c_min": 0.0, "c_max": 2000.0}}
    info = run_info(params.to_dict(), law, "lockstep", node="/car1/shems_plant", run_id="r1", n_steps=3000)
    return json.loads(json.dumps(info | {"period_ns": 1_000_000, "topics": {}}))  # (as it comes off the wire)


def test_the_plants_run_info_gives_its_identity(document, params):
    assert parse_run_info(document) == RunIdentity(
        "r1", 3000, 1_000_000, params.mounts.c_semi_min, params.mounts.c_semi_max
    )


@pytest.mark.parametrize(
    "change,field",
    [
        ({"run_id": None}, "run_id"),
        ({"run_id": ""}, "run_id"),
        ({"mode": "fast"}, "mode"),
        ({"n_steps": True}, "n_steps"),
        ({"n_steps": 0}, "n_steps"),
        ({"n_steps": 2.5}, "n_steps"),
        ({"period_ns": -1}, "period_ns"),
        ({"n_steps": 10**13}, "n_steps"),  # would size the recorder's ledger at 5 x 10 TB
        ({"period_ns": 2_000_000_000}, "period_ns"),  # slower than the plant's longest period, 1 s
        ({"law": "fuzzy9"}, "law"),
        ({"parameters": []}, "parameters.mounts"),
    ],
)
def test_a_broken_field_is_refused_by_name(document, change, field):
    with pytest.raises(ValueError, match=field):
        parse_run_info(document | change)


@pytest.mark.parametrize("missing", ["run_id", "mode", "n_steps", "period_ns", "parameters", "law", "node"])
def test_an_incomplete_run_info_is_refused(document, missing):
    """E.g. the audit's stray ``{"run_id": "fake", "n_steps": 5, "period_ns": 1000000}``."""
    del document[missing]
    with pytest.raises(ValueError, match=f"no .*{missing}"):
        parse_run_info(document)


@pytest.mark.parametrize(
    "low,high",
    [(-1.0, 2000.0), (100.0, 50.0), (0.0, math.inf), (0.0, math.nan), (True, 2000.0), ("0", 2000.0), (0, 10**400)],
)
def test_a_damping_range_that_is_none_is_refused(document, low, high):
    document["parameters"]["mounts"] |= {"c_semi_min": low, "c_semi_max": high}
    with pytest.raises(ValueError, match="c_semi_min"):
        parse_run_info(document)


def test_not_an_object_is_refused():
    for value in ([1], None, "run_info", 5):
        with pytest.raises(ValueError, match="expected an object"):
            parse_run_info(value)
