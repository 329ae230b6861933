"""Frequency responses of the 10-DOF model against closed forms and against the Newmark plant in time."""

import dataclasses

import numpy as np
import pytest

from shems_plant.frequency import INPUTS, RIGID, frequency_response, input_matrices
from shems_plant.model import N_DOF, assemble
from shems_plant.plant import NewmarkMap

F_GRID = np.geomspace(2.0, 100.0, 60)  # Hz


def test_engine_on_mounts_of_a_rigid_body_is_three_single_dof_systems(params):
    """A body of 1e9 kg (and kg m^2) is ground for the engine above 2 Hz (its motion is ~k_en / (m_b omega^2)
    < 1e-5 of the engine's); the symmetric mounts (sum x = sum y = sum x y = 0) decouple bounce, pitch and
    roll, each a single-DOF system with the closed form ``1 / (k - I omega^2 + j omega c)``."""
    # a limit case beyond the physical envelope that ``params.replace`` enforces (m_b <= 1e6 kg), so the
    # frozen group is replaced directly
    p = dataclasses.replace(params, body=dataclasses.replace(params.body, m_b=1e9, I_by=1e9, I_bx=1e9))
    c_semi = 700.0
    frf = frequency_response(p, c_semi, F_GRID)
    mt, e = p.mounts, p.engine
    x, y = np.array(mt.x), np.array(mt.y)
    k, c = mt.k_en, mt.c_en + c_semi
    w = 2 * np.pi * F_GRID
    cases = [  # (input, coordinate, inertia, stiffness weight sum of the lever arms squared)
        ("F_ez", "z_e", e.m_e, 4.0),
        ("M_ey", "phi_e", e.I_ey, np.sum(x**2)),
        ("M_ex", "theta_e", e.I_ex, np.sum(y**2)),
    ]
    for name, coordinate, inertia, arms in cases:
        closed = 1.0 / (arms * k - inertia * w**2 + 1j * w * arms * c)
        i, j = INPUTS.index(name), 3 + ("z_e", "phi_e", "theta_e").index(coordinate)
        np.testing.assert_allclose(frf.displacement[:, j, i], closed, rtol=1e-5)
        np.testing.assert_allclose(frf.acceleration[:, j, i], -(w**2) * closed, rtol=1e-5)
        others = np.delete(np.abs(frf.displacement[:, 3:6, i]), j - 3, axis=1)
        assert np.all(others < 1e-5 * np.abs(closed)[:, None]), f"{name} couples into other engine coordinates"
    # force transmissibility of the bounce system: total force on the body over F_ez
    transmitted = frf.mount_force[:, :, INPUTS.index("F_ez")].sum(axis=1)
    closed_t = (4 * k + 1j * w * 4 * c) / (4 * k - e.m_e * w**2 + 1j * w * 4 * c)
    np.testing.assert_allclose(transmitted, closed_t, rtol=1e-5)


def test_symmetric_car_under_in_phase_road_is_the_two_dof_quarter_car(params):
    """A car symmetric front/rear and left/right, with a negligible engine (1e-6 kg), under the same road
    height at all four wheels moves only in bounce: four quarter cars of m_b / 4 on k_s, c_s over m_u on
    k_t, c_t (tyre damping on, to test the road-rate path). Closed form by Cramer's rule."""
    p = params.replace(
        geometry={"a": 1.3, "b": 1.3, "B_f": 1.5, "B_r": 1.5},
        unsprung={"m_r": params.unsprung.m_f},
        suspension={"k_sr": params.suspension.k_sf, "c_sr": params.suspension.c_sf},
        tyre={"c_t": 150.0},
        engine={"x": 0.0},
    )
    # the negligible engine is beyond the physical envelope of ``replace`` (m_e >= 1e-3 kg): set directly
    p = dataclasses.replace(p, engine=dataclasses.replace(p.engine, m_e=1e-6, I_ey=1e-6, I_ex=1e-6))
    frf = frequency_response(p, 1000.0, F_GRID)
    in_phase = frf.displacement[:, :, :4].sum(axis=2)  # per m of road height under every wheel
    m_s, m_u = p.body.m_b / 4, p.unsprung.m_f
    k_s, c_s, k_t, c_t = p.suspension.k_sf, p.suspension.c_sf, p.tyre.k_t, p.tyre.c_t
    s = 2j * np.pi * F_GRID
    a_ss, a_uu, a_su = m_s * s**2 + c_s * s + k_s, m_u * s**2 + (c_s + c_t) * s + k_s + k_t, k_s + c_s * s
    det = a_ss * a_uu - a_su**2
    z_s, z_u = a_su * (k_t + c_t * s) / det, a_ss * (k_t + c_t * s) / det
    np.testing.assert_allclose(in_phase[:, 0], z_s, rtol=1e-6)
    for wheel in range(6, 10):
        np.testing.assert_allclose(in_phase[:, wheel], z_u, rtol=1e-6)
    np.testing.assert_allclose(frf.acceleration[:, 0, :4].sum(axis=1), s**2 * z_s, rtol=1e-6)
    assert np.all(np.abs(in_phase[:, 1:3]) < 1e-9 * np.abs(z_s)[:, None]), "pitch or roll excited"


def _newmark_steady_state(params, c_semi, f, periods=4):
    """Complex amplitudes of q, q', q'' of the Newmark plant (step 0.5 ms) under ``cos(2 pi f t)`` in each
    input separately (7 runs in one batch, columns = INPUTS), from rest, after the slowest mode has decayed
    by 1e-9; fitted over whole periods as ``2 / N sum x_j e^{-j omega t_j}``."""
    model = assemble(params)
    h = params.simulation.step
    w = 2 * np.pi * f
    samples = round(1 / (f * h))
    assert abs(samples * f * h - 1) < 1e-12, "choose f with an integer number of steps per period"
    # slowest decay rate of the damped model: eigenvalues of the first-order system
    A = np.block(
        [
            [np.zeros((N_DOF, N_DOF)), np.eye(N_DOF)],
            [-np.linalg.solve(model.M, model.K), -np.linalg.solve(model.M, model.damping(c_semi))],
        ]
    )
    sigma = -np.linalg.eigvals(A).real.max()
    settle = int(np.ceil(np.log(1e9) / sigma / h / samples)) * samples
    n = settle + periods * samples
    t = np.arange(n + 1) * h
    B0, B1 = input_matrices(model)
    forces = np.cos(w * t)[:, None, None] * B0[None] - (w * np.sin(w * t))[:, None, None] * B1[None]  # (n+1, 10, 7)
    step_map = NewmarkMap(model, h)
    T = step_map(c_semi)
    x = np.zeros((3 * N_DOF + 4, len(INPUTS)))  # [q; v; f; sigma], at rest (a0 = M^-1 F(0), the equilibrium's)
    history = np.empty((periods * samples, 3 * N_DOF, len(INPUTS)))
    for j in range(1, n + 1):
        x[2 * N_DOF + 4 :] = forces[j - 1] + forces[j]
        x[: 2 * N_DOF + 4] = T @ x
        if j > settle:
            a = step_map.acceleration[0] @ np.concatenate([forces[j], x[: 2 * N_DOF + 4]])
            history[j - settle - 1] = np.concatenate([x[: 2 * N_DOF], a])
    phase = np.exp(-1j * w * t[settle + 1 :])
    amplitude = (2 / history.shape[0]) * np.einsum("j,jsi->si", phase, history)
    return amplitude[:N_DOF], amplitude[N_DOF : 2 * N_DOF], amplitude[2 * N_DOF :]


@pytest.mark.parametrize("f", [10.0, 50.0])
def test_frf_equals_steady_state_of_the_newmark_plant(params, f):
    """The 10-DOF plant integrated in time (Newmark, 0.5 ms) under a sinusoid in each of the 7 inputs
    reaches the FRF. Its known error is the trapezoidal period error: the integrator responds as the
    model at ``omega_w = 2/h tan(omega h / 2)`` (+8e-5 at 10 Hz, +2e-3 at 50 Hz). So the run must equal
    ``frequency_response(step=h)`` to rounding (measured 1e-12, asserted 1e-9), and differ from the continuous FRF by no
    more than the continuous FRF's own change from omega to omega_w (the whole discrepancy is the period
    error). 10 Hz sits on the engine modes, where the FRF is the most sensitive to that error; unequal
    c_semi per mount and tyre damping exercise the per-mount damping and the road-rate path."""
    p = params.replace(tyre={"c_t": 150.0})
    c_semi = np.array([300.0, 900.0, 1500.0, 2000.0])
    h = p.simulation.step
    q, v, a = _newmark_steady_state(p, c_semi, f)
    model = assemble(p)
    mount_q = model.G_mount @ q
    measured = {
        "acceleration": a[RIGID],
        "mount_displacement": mount_q,
        "mount_force": p.mounts.k_en * mount_q + (p.mounts.c_en + c_semi)[:, None] * (model.G_mount @ v),
    }
    discrete = frequency_response(p, c_semi, [f], step=h)
    continuous = frequency_response(p, c_semi, [f])
    warped = 2 / h * np.tan(np.pi * f * h) / (2 * np.pi)
    at_warped = frequency_response(p, c_semi, [warped])  # continuous model at omega_w: the period error
    for name, value in measured.items():
        scale = np.abs(value).max(axis=0)  # per input
        np.testing.assert_allclose(value / scale, getattr(discrete, name)[0] / scale, atol=1e-9, err_msg=name)
        cont = getattr(continuous, name)[0]
        period_error = np.abs(getattr(at_warped, name)[0] - cont)
        assert np.all(np.abs(value - cont) <= 1.5 * period_error + 1e-7 * scale), name
    assert np.abs(measured["mount_force"]).max() > 0 and np.all(np.abs(a[RIGID]).max(axis=0) > 0)


def test_bad_arguments_are_refused(params):
    with pytest.raises(ValueError, match="c_semi"):
        frequency_response(params, [1.0, 2.0], F_GRID)
    with pytest.raises(ValueError, match="c_semi"):
        frequency_response(params, -1.0, F_GRID)
    with pytest.raises(ValueError, match="f:"):
        frequency_response(params, 0.0, [1.0, np.nan])
    with pytest.raises(ValueError, match="Nyquist"):
        frequency_response(params, 0.0, [1000.0], step=5e-4)


def test_zero_by_symmetry_marks_exactly_the_mirror_parity_couplings(params):
    """The shipped car is left/right symmetric: an input even under the mirror (F_ez, M_ey, a road input
    on both tracks) cannot move an odd coordinate (roll theta, theta_e) and the odd M_ex cannot move an
    even one. zero_by_symmetry marks exactly those couplings, and none once one mount's damping breaks
    the symmetry (the couplings are then real, if small)."""
    from shems_plant.frequency import RIGID_BODY, zero_by_symmetry

    f = np.geomspace(0.1, 100.0, 300)
    odd_output = np.array([name.startswith("theta") for name in RIGID_BODY])
    engine = [INPUTS.index(n) for n in ("F_ez", "M_ex", "M_ey")]
    odd_input = np.array([False, True, False])
    expected = odd_output[:, None] != odd_input[None, :]
    stacked = np.stack([frequency_response(params, c, f).acceleration for c in (0.0, 1000.0, 2000.0)])
    np.testing.assert_array_equal(zero_by_symmetry(stacked)[:, engine], expected)
    assert not zero_by_symmetry(stacked)[:, :4].any()  # one wheel's road input moves every coordinate
    asymmetric = frequency_response(params, [0.0, 800.0, 0.0, 0.0], f).acceleration
    assert not zero_by_symmetry(asymmetric).any()


def test_frf_text_table_prints_no_round_off_peak(params):
    from shems_analysis.frf_cli import frf_summary

    text = frf_summary([frequency_response(params, c, np.geomspace(0.1, 100.0, 300)) for c in (0.0, 2000.0)], params)
    rows = [line.split() for line in text.splitlines()[3:]]
    assert len(rows) == 2
    for row in rows:
        # road_fl..rr, F_ez: "value @ f Hz"; M_ex (zero by symmetry): "-"; M_ey: "value @ f Hz"
        assert row.count("-") == 1 and row[1 + 5 * 4] == "-" and row.count("Hz") == 6


def test_mode_labels_of_the_frf_plots_do_not_overlap(params):
    """The labels as drawn: no two text boxes intersect (rendered with matplotlib's Agg renderer)."""
    import matplotlib.pyplot as plt

    from shems_analysis.frf_plots import F_PLOT, _mark_modes

    fig, ax = plt.subplots(figsize=(4.2, 2.8))
    ax.loglog(F_PLOT, np.ones_like(F_PLOT))
    _mark_modes(ax, params, label=True)
    fig.canvas.draw()
    boxes = [t.get_window_extent() for t in ax.texts]
    plt.close(fig)
    assert len(boxes) >= 5
    overlapping = [(i, j) for i in range(len(boxes)) for j in range(i) if boxes[i].overlaps(boxes[j])]
    assert not overlapping


def test_single_road_harmonic_through_the_batch_run_reaches_the_frf(params):
    """A road of one harmonic (n_harmonics = 1, 5 Hz at 72 km/h) through shems_sim.runner.simulate with a
    constant law: the body accelerations' phasor at that frequency over the last 2 s of a 10 s run equals
    the step-warped FRF times the profile's own wheel phasors A e^{j (phase - omega delay)} (rear wheels
    delayed). The engine line (1800 rpm: 60 Hz) and the static torque fall on other whole-period bins of the
    window and project out. Measured: 1e-9 relative (the start-up transient left after 8 s; 6e-6 after
    4 s), asserted 1e-7; the continuous FRF differs by its period error, 1.8e-5, so the test tells them apart."""
    from shems_controller.laws import make_law
    from shems_plant.excitation import RoadProfile
    from shems_sim.runner import simulate

    p = params.replace(
        road={"n_harmonics": 1, "n_min": 0.24, "n_max": 0.26, "speed_kmh": 72.0},
        excitation={"rpm": 1800.0},
        simulation={"duration": 10.0, "seed": 3},
    )
    c = 1000.0
    run = simulate(p, make_law("constant", p.mounts.c_semi_min, p.mounts.c_semi_max, c_constant=c))
    t = np.arange(run.steps) * p.simulation.control_period
    window = t >= 8.0
    road = RoadProfile(p.road, p.geometry.a + p.geometry.b, seed=p.simulation.seed)
    omega = float(np.squeeze(road.omega))
    assert omega / (2 * np.pi) == pytest.approx(5.0)
    measured = (2 / window.sum()) * (np.exp(-1j * omega * t[window]) @ run.body_accel[window])
    wheels = road.amplitude[0] * np.exp(1j * (road.phase[:, 0] - omega * road.delay))  # (4,) m

    def error(step):
        expected = frequency_response(p, c, [omega / (2 * np.pi)], step=step).acceleration[0, :3, :4] @ wheels
        return np.abs(measured - expected) / np.abs(expected)

    assert np.all(error(p.simulation.step) < 1e-7), error(p.simulation.step)
    assert np.all(error(None) > 1e-6), error(None)  # the continuous model: the integrator's period error shows
