"""Linear 10-DOF full-vehicle model with four engine mounts: M q'' + C(c_semi) q' + K q = F(t).

Coordinates (all deviations from the static equilibrium under gravity, gravity itself cancels)::

    q = [z_b, phi, theta, z_e, phi_e, theta_e, z_fl, z_fr, z_rl, z_rr]

- axes: x forward, y left, z up; body coordinates from the body CG, engine ones from the engine CG;
- ``z_b``, ``z_e``: vertical displacement of the body and engine CG, m, positive up;
- ``phi``, ``phi_e``: pitch, rad, right-handed about +y (left), so positive pitch lowers the front;
- ``theta``, ``theta_e``: roll, rad, right-handed about +x (forward), so positive roll lifts the left;
- a point (x, y) of a rigid body therefore moves vertically by ``z - x phi + y theta``;
- wheels FL, FR, RL, RR are the paper's 1l, 1r, 2l, 2r.

Every spring-damper is a connection between two points; its deflection ``delta = g . q - u`` (u the
road input for a tyre) gives the force ``F = k delta + c delta'``, pulling the points together, and
the generalised force ``-g F``. So ``K = sum k g g^T`` and ``C = sum c g g^T``. Signs of the paper:

- suspension force ``F_s = k_s (z_body_corner - z_wheel) + c_s (...)'`` acts down on the body and up
  on the wheel, tyre force ``F_T = k_t (z_wheel - q_road)``: eqs. (4), (5), (7)-(10) as printed;
- mount force eq. (11), ``F_en = k_en (z_en - z_bn) + (c_en + c_semi,n)(z_en' - z_bn')``, engine-side
  point minus body-side point, acts down on the engine and up on the body: eqs. (1)-(5) as printed
  with unsigned mount distances;
- roll, eq. (6): the paper's front-axle terms ``+F_1l B_l/2 - F_1r B_l/2`` have the opposite sign to
  its rear-axle terms ``+F_2r B_s/2 - F_2l B_s/2`` although both axles carry the same kind of force,
  so eq. (6) as printed is not a consistent moment balance. We follow the physics: with theta lifting
  the left side, ``I_bx theta'' = (F_fr + F_rr - F_fl - F_rl) B/2 + sum F_en y_n``, which agrees with
  the paper's rear-axle and mount terms and reverses its front-axle terms.

The engine excitation (eqs. 13-15) enters as ``F_ez`` on z_e, ``M_ey`` on phi_e, ``M_ex`` on theta_e.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .vehicle import VehicleData

#: Names of the generalised coordinates, in order.
COORDINATES = ("z_b", "phi", "theta", "z_e", "phi_e", "theta_e", "z_fl", "z_fr", "z_rl", "z_rr")
N_DOF = len(COORDINATES)
BODY, ENGINE, WHEELS = slice(0, 3), slice(3, 6), slice(6, 10)
WHEEL_NAMES = ("fl", "fr", "rl", "rr")


def point_row(offset: int, x: float, y: float) -> np.ndarray:
    """Row g with g . q the vertical displacement of point (x, y) of the rigid body at ``offset``."""
    g = np.zeros(N_DOF)
    g[offset : offset + 3] = (1.0, -x, y)
    return g


@dataclass(frozen=True)
class VehicleModel:
    """Assembled matrices of the linear model (SI units).

    Attributes:
        M: mass matrix (10 x 10), kg and kg m^2.
        K: stiffness matrix (10 x 10).
        C_passive: damping without the semi-active part (10 x 10).
        G_mount: mount deflection rows (4 x 10): engine-side minus body-side displacement, m per q.
        G_engine_point: engine-side mount point rows (4 x 10), for absolute velocities.
        B_road: road height to generalised force (10 x 4), N/m (tyre stiffness).
        B_road_rate: road height rate to generalised force (10 x 4), N s/m (tyre damping).
        wheel_x: longitudinal wheel positions (4,), m.
        c_semi_min, c_semi_max: semi-active damping range, N s/m.
    """

    M: np.ndarray
    K: np.ndarray
    C_passive: np.ndarray
    G_mount: np.ndarray
    G_engine_point: np.ndarray
    B_road: np.ndarray
    B_road_rate: np.ndarray
    wheel_x: np.ndarray
    c_semi_min: float
    c_semi_max: float

    def damping(self, c_semi: np.ndarray) -> np.ndarray:
        """Damping matrix with semi-active coefficients ``c_semi`` (4,), N s/m."""
        return self.C_passive + (self.G_mount.T * c_semi) @ self.G_mount

    def engine_load(self, F_ez: float, M_ey: float, M_ex: float) -> np.ndarray:
        """Generalised force (10,) of the engine excitation: force N, moments N m."""
        f = np.zeros(N_DOF)
        f[ENGINE] = (F_ez, M_ey, M_ex)
        return f


def assemble(p: VehicleData) -> VehicleModel:
    """Build the matrices of the 10-DOF model from the parameter set."""
    g, e, m = p.geometry, p.engine, p.mounts
    masses = [
        p.body.m_b,
        p.body.I_by,
        p.body.I_bx,
        e.m_e,
        e.I_ey,
        e.I_ex,
        p.unsprung.m_f,
        p.unsprung.m_f,
        p.unsprung.m_r,
        p.unsprung.m_r,
    ]
    M = np.diag(masses)
    K = np.zeros((N_DOF, N_DOF))
    C = np.zeros((N_DOF, N_DOF))

    def connect(row: np.ndarray, k: float, c: float) -> None:
        K[:] += k * np.outer(row, row)
        C[:] += c * np.outer(row, row)

    wheel_x = np.array([g.a, g.a, -g.b, -g.b])
    wheel_y = np.array([g.B_f / 2, -g.B_f / 2, g.B_r / 2, -g.B_r / 2])
    k_s = (p.suspension.k_sf,) * 2 + (p.suspension.k_sr,) * 2
    c_s = (p.suspension.c_sf,) * 2 + (p.suspension.c_sr,) * 2
    B_road = np.zeros((N_DOF, 4))
    B_road_rate = np.zeros((N_DOF, 4))
    for i in range(4):
        wheel = np.zeros(N_DOF)
        wheel[6 + i] = 1.0
        connect(point_row(0, wheel_x[i], wheel_y[i]) - wheel, k_s[i], c_s[i])
        connect(wheel, p.tyre.k_t, p.tyre.c_t)
        B_road[6 + i, i] = p.tyre.k_t
        B_road_rate[6 + i, i] = p.tyre.c_t

    engine_rows = np.array([point_row(3, x, y) for x, y in zip(m.x, m.y)])
    body_rows = np.array([point_row(0, e.x + x, e.y + y) for x, y in zip(m.x, m.y)])
    G_mount = engine_rows - body_rows
    for row in G_mount:
        connect(row, m.k_en, m.c_en)
    return VehicleModel(
        M=M,
        K=K,
        C_passive=C,
        G_mount=G_mount,
        G_engine_point=engine_rows,
        B_road=B_road,
        B_road_rate=B_road_rate,
        wheel_x=wheel_x,
        c_semi_min=m.c_semi_min,
        c_semi_max=m.c_semi_max,
    )
