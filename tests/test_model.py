"""The 10-DOF model against the paper's balance equations, statics, modes and energy."""

import numpy as np
import pytest

from shems_plant.model import assemble
from shems_plant.modes import modes
from shems_plant.plant import NewmarkMap, Plant


def test_forces_reproduce_balance_equations(params):
    m = assemble(params)
    rng = np.random.default_rng(3)
    q, v = rng.normal(scale=1e-2, size=10), rng.normal(scale=1e-1, size=10)
    c_semi = np.array([100.0, 700.0, 1300.0, 1900.0])
    road = rng.normal(scale=1e-2, size=4)
    F_ez, M_ex, M_ey = 500.0, 150.0, 30.0
    generalised = -m.K @ q - m.damping(c_semi) @ v + m.B_road @ road
    generalised[3:6] += (F_ez, M_ey, M_ex)

    z_b, phi, theta, z_e, phi_e, theta_e = q[:6]
    zd_b, phid, thetad, zd_e, phid_e, thetad_e = v[:6]
    g, e, mt = params.geometry, params.engine, params.mounts
    # paper eq. (11), written out point by point: engine-side minus body-side
    F_e = []
    for n in range(4):
        xe, ye = mt.x[n], mt.y[n]
        xb, yb = e.x + xe, e.y + ye
        dz = (z_e - xe * phi_e + ye * theta_e) - (z_b - xb * phi + yb * theta)
        dv = (zd_e - xe * phid_e + ye * thetad_e) - (zd_b - xb * phid + yb * thetad)
        F_e.append(mt.k_en * dz + (mt.c_en + c_semi[n]) * dv)
    F_e1, F_e2, F_e3, F_e4 = F_e
    corners = {
        "1l": (g.a, g.B_f / 2, 6),
        "1r": (g.a, -g.B_f / 2, 7),
        "2l": (-g.b, g.B_r / 2, 8),
        "2r": (-g.b, -g.B_r / 2, 9),
    }
    s = params.suspension
    F, FT = {}, {}
    for name, (x, y, i) in corners.items():
        k, c = (s.k_sf, s.c_sf) if name[0] == "1" else (s.k_sr, s.c_sr)
        F[name] = k * (z_b - x * phi + y * theta - q[i]) + c * (zd_b - x * phid + y * thetad - v[i])
        FT[name] = params.tyre.k_t * (q[i] - road[i - 6])
    x = [e.x + xm for xm in mt.x]  # signed mount positions on the body (all ahead of the CG here)
    y = [abs(ym) for ym in mt.y]  # the paper's unsigned lateral distances
    xe = [abs(xm) for xm in mt.x]
    B_l, B_s = g.B_f, g.B_r
    paper = [
        (F_e1 + F_e2 + F_e3 + F_e4) - sum(F.values()),  # (4)
        (F["1r"] + F["1l"]) * g.a - (F["2r"] + F["2l"]) * g.b - sum(Fe * xi for Fe, xi in zip(F_e, x)),  # (5)
        # (6) with the front-axle signs corrected (see shems_plant.model): theta lifts the left side
        F["1r"] * B_l / 2
        + F["2r"] * B_s / 2
        - F["1l"] * B_l / 2
        - F["2l"] * B_s / 2
        + (F_e1 * y[0] + F_e2 * y[1])
        - (F_e3 * y[2] + F_e4 * y[3]),
        F_ez - (F_e1 + F_e2 + F_e3 + F_e4),  # (1)
        M_ey + F_e1 * xe[0] + F_e4 * xe[3] - F_e2 * xe[1] - F_e3 * xe[2],  # (2)
        M_ex + F_e3 * y[2] + F_e4 * y[3] - F_e1 * y[0] - F_e2 * y[1],  # (3)
        F["1l"] - FT["1l"],
        F["1r"] - FT["1r"],
        F["2l"] - FT["2l"],
        F["2r"] - FT["2r"],  # (8), (7), (10), (9)
    ]
    np.testing.assert_allclose(generalised, paper, rtol=1e-12, atol=1e-9)


def test_static_roll_under_mean_torque_matches_hand_calculation(params):
    m = assemble(params)
    M_e = params.excitation.M_e
    f = m.engine_load(0.0, 0.0, M_e)
    q = np.linalg.solve(m.K, f)
    np.testing.assert_allclose(m.K @ q, f, atol=1e-9)
    g, s, k_t = params.geometry, params.suspension, params.tyre.k_t
    series = lambda k: k * k_t / (k + k_t)  # spring and tyre in series
    body_roll_stiffness = 2 * (g.B_f / 2) ** 2 * series(s.k_sf) + 2 * (g.B_r / 2) ** 2 * series(s.k_sr)
    mount_roll_stiffness = sum(params.mounts.k_en * y**2 for y in params.mounts.y)
    theta_b = M_e / body_roll_stiffness
    theta_e = theta_b + M_e / mount_roll_stiffness
    assert q[2] == pytest.approx(theta_b, rel=1e-9)
    assert q[5] == pytest.approx(theta_e, rel=1e-9)
    assert abs(q[0]) < 1e-12 and abs(q[1]) < 1e-12  # an antisymmetric load does not bounce or pitch


def _potential_hessian(params):
    """Stiffness matrix by central differences of the potential energy written from the geometry."""
    g, e, mt, s, k_t = params.geometry, params.engine, params.mounts, params.suspension, params.tyre.k_t

    def energy(q):
        z_b, phi, theta, z_e, phi_e, theta_e = q[:6]
        total = 0.0
        for i, (x, y, k) in enumerate(
            [(g.a, g.B_f / 2, s.k_sf), (g.a, -g.B_f / 2, s.k_sf), (-g.b, g.B_r / 2, s.k_sr), (-g.b, -g.B_r / 2, s.k_sr)]
        ):
            total += 0.5 * k * (z_b - x * phi + y * theta - q[6 + i]) ** 2 + 0.5 * k_t * q[6 + i] ** 2
        for xm, ym in zip(mt.x, mt.y):
            d = (z_e - xm * phi_e + ym * theta_e) - (z_b - (e.x + xm) * phi + (e.y + ym) * theta)
            total += 0.5 * mt.k_en * d**2
        return total

    h, n = 1e-3, 10
    H = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            ei, ej = np.eye(n)[i] * h, np.eye(n)[j] * h
            H[i, j] = (energy(ei + ej) - energy(ei - ej) - energy(ej - ei) + energy(-ei - ej)) / (4 * h * h)
    return H


def test_modes_in_expected_bands_and_match_independent_eigenvalues(params):
    m = assemble(params)
    K_independent = _potential_hessian(params)
    np.testing.assert_allclose(m.K, K_independent, rtol=1e-6, atol=1e-3)
    mass = np.diag(m.M)
    independent = np.sort(np.sqrt(np.real(np.linalg.eigvals(K_independent / mass[:, None]))) / (2 * np.pi))
    found = modes(m)
    np.testing.assert_allclose([x.frequency for x in found], independent, rtol=1e-6)
    by_coordinate = {x.dominant: x.frequency for x in found}
    for name in ("z_b", "phi", "theta"):
        assert 1.2 <= by_coordinate[name] <= 1.6, name
    for name in ("z_e", "phi_e", "theta_e"):
        assert 9.0 <= by_coordinate[name] <= 12.0, name
    wheel_hop = [
        x.frequency for x in found if x.dominant.startswith("z_") and x.dominant[2:] in ("fl", "fr", "rl", "rr")
    ]
    assert len(wheel_hop) == 4 and all(12.0 <= f <= 14.0 for f in wheel_hop)


@pytest.mark.parametrize("substeps", [1, 2, 3])
def test_period_map_equals_the_direct_newmark_steps(params, substeps):
    """The composed Woodbury map of a control period against ``substeps`` textbook steps on [q, v, a] with
    S(c_semi) factorised afresh, from a state whose acceleration is the equilibrium's under another damping
    (the previous period's), as the plant's is; the acceleration of every state stays the equilibrium's."""
    m = assemble(params)
    h = params.simulation.step
    step_map = NewmarkMap(m, h, substeps)
    rng = np.random.default_rng(3)
    c_max = params.mounts.c_semi_max
    for c_semi in (np.zeros(4), np.full(4, c_max), np.array([0.0, c_max, 0.3 * c_max, 1e-3]), rng.uniform(0, c_max, 4)):
        c_before = rng.uniform(0, c_max, 4)
        q, v = rng.normal(size=10) * 1e-2, rng.normal(size=10) * 1e-1
        forces = rng.normal(size=(substeps + 1, 10)) * 1e3  # F_0 .. F_m
        a = np.linalg.solve(m.M, forces[0] - m.damping(c_before) @ v - m.K @ q)
        C = m.damping(c_semi)
        S = m.K + (2 / h) * C + (4 / h**2) * m.M
        x = np.concatenate([q, v, c_before * (m.G_mount @ v), *(forces[:-1] + forces[1:])])
        for force in forces[1:]:
            q1 = np.linalg.solve(S, force + m.M @ (4 / h**2 * q + 4 / h * v + a) + C @ (2 / h * q + v))
            a1 = 4 / h**2 * (q1 - q) - 4 / h * v - a
            q, v, a = q1, v + h / 2 * (a + a1), a1
        got = step_map(c_semi) @ x
        for part, want in zip(np.split(got, [10, 20]), (q, v, c_semi * (m.G_mount @ v))):
            np.testing.assert_allclose(part, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())
        state = np.concatenate([forces[-1], got])  # [F; q; v; f] at the period's end
        np.testing.assert_allclose(step_map.acceleration[0] @ state, a, rtol=1e-9, atol=1e-9 * np.abs(a).max())


def test_energy_conserved_without_damping_or_input(params):
    undamped = params.replace(suspension={"c_sf": 0.0, "c_sr": 0.0}, mounts={"c_en": 0.0})
    m = assemble(undamped)
    h = undamped.simulation.step
    T = NewmarkMap(m, h)(np.zeros(4))
    rng = np.random.default_rng(0)
    q = rng.normal(scale=1e-2, size=10)
    x = np.concatenate([q, np.zeros(10 + 4 + 10)])  # [q; v; f; sigma]: at rest, no input
    energy = lambda x: 0.5 * x[10:20] @ m.M @ x[10:20] + 0.5 * x[:10] @ m.K @ x[:10]
    e0 = energy(x)
    worst = 0.0
    for _ in range(round(10.0 / h)):
        x[:24] = T @ x
        worst = max(worst, abs(energy(x) / e0 - 1))
    assert worst < 1e-6
    assert np.abs(x[:10]).max() > 1e-4  # it did move


def _rms_body_accel(params):
    plant = Plant(params)
    acc = []
    while not plant.finished:
        acc.append(plant.observe()[1].body)
        plant.advance(np.full(4, 800.0))
    return np.sqrt(np.mean(np.square(acc), axis=0))


def test_convergence_when_the_step_halves(params):
    short = params.replace(simulation={"duration": 3.0})
    coarse = _rms_body_accel(short)
    fine = _rms_body_accel(short.replace(simulation={"step": short.simulation.step / 2}))
    np.testing.assert_array_less(np.abs(coarse / fine - 1), 0.005)
