"""The damping laws in closed loop with the batch simulator, and the default fuzzy input scales."""

import numpy as np
import pytest

from shems_controller.laws import V_SCALE_DEFAULT, Z_SCALE_DEFAULT, LawError, make_law
from shems_msgs_py.samples import MountState
from shems_plant.plant import Plant
from shems_sim.runner import simulate


def test_default_scales_are_three_times_passive_rms(params):
    plant = Plant(params)
    law = make_law("passive", 0.0, 2000.0)
    z, v = [], []
    while not plant.finished:
        state = plant.observe()[0]
        z.append(state.z_rel)
        v.append(state.zdot_rel)
        plant.advance(law(state))
    z_rms = np.sqrt(np.mean(np.square(z)))
    v_rms = np.sqrt(np.mean(np.square(v)))
    assert pytest.approx(3 * z_rms, rel=0.15) == Z_SCALE_DEFAULT
    assert pytest.approx(3 * v_rms, rel=0.15) == V_SCALE_DEFAULT


@pytest.mark.parametrize("name", ["passive", "fuzzy3", "fuzzy9", "skyhook"])
def test_closed_loop_runs_with_commands_in_range(params, name):
    short = params.replace(simulation={"duration": 2.0})
    result = simulate(short, make_law(name, 0.0, 2000.0))
    assert result.steps == 2000
    assert np.all((result.c_semi >= 0.0) & (result.c_semi <= 2000.0))
    assert np.all(np.isfinite(result.body_accel))
    spread = result.c_semi.std()
    print(f"{name}: c_semi mean {result.c_semi.mean():.1f} N s/m, std {spread:.1f} N s/m")
    assert (spread == 0.0) == (name == "passive")  # the semi-active laws do modulate


def test_skyhook_modes():
    state = MountState(0, 0.0, np.zeros(4), np.array([0.1, -0.1, 0.1, 0.0]), np.array([0.05, 0.05, -0.5, 1.0]))
    np.testing.assert_allclose(make_law("skyhook", 0, 2000, skyhook_mode="on-off")(state), [2000, 0, 0, 0])
    np.testing.assert_allclose(make_law("skyhook", 0, 2000, c_sky=1000.0)(state), [500, 0, 0, 0])


def test_bad_law_settings_are_refused():
    with pytest.raises(LawError, match="unknown law"):
        make_law("fuzzy27", 0, 2000)
    with pytest.raises(LawError, match="z_scale"):
        make_law("fuzzy9", 0, 2000, z_scale=-1.0)
    with pytest.raises(LawError, match="c_constant"):
        make_law("constant", 0, 2000, c_constant=5000.0)
    with pytest.raises(LawError, match="unknown setting 'gain'"):
        make_law("passive", 0, 2000, gain=3)
    with pytest.raises(LawError, match="constant: c_constant: expected a number, got 'abc'"):
        make_law("constant", 0, 2000, c_constant="abc")
    with pytest.raises(LawError, match="fuzzy9: resolution: expected an integer, got 2.5"):
        make_law("fuzzy9", 0, 2000, resolution=2.5)
    with pytest.raises(LawError, match=r"fuzzy3: resolution: 0 outside \[201, 100001\]"):
        make_law("fuzzy3", 0, 2000, resolution=0)
    with pytest.raises(LawError, match="skyhook_mode: must be one of continuous, on-off"):
        make_law("skyhook", 0, 2000, skyhook_mode="sometimes")
    with pytest.raises(LawError, match="need c_min <= c_max"):
        make_law("fuzzy9", 5, 2)
