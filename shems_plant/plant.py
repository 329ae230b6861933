"""The plant core: model + excitations + fixed-step integrator, advanced one control period at a time.

Integration uses Newmark's average-acceleration method (trapezoidal rule, gamma = 1/2, beta = 1/4):
second order, unconditionally stable and exactly energy-conserving for the undamped linear model,
which matters because the road reaches 60 Hz and the engine orders 59 Hz at the default speeds. For
a damping set c_semi held over the control period (zero-order hold) one integration step is the
linear map ``s_{j+1} = T(c_semi) [s_j; F_{j+1}]`` on the state ``s = [q, q', q'']``; T is rebuilt
only when c_semi changes.
"""

from __future__ import annotations

import math

import numpy as np

from shems_msgs_py.samples import BodyAccel, ExcitationSample, MountState

from .excitation import EngineExcitation, RoadProfile
from .model import BODY, ENGINE, N_DOF, VehicleModel, assemble
from .params import VehicleParameters

#: Integration steps of input computed at once (road harmonics are summed block-wise).
_CHUNK = 8192


class NewmarkMap:
    """The (30 x 40) average-acceleration step maps ``[q; v; a]_{j+1} = T(c_semi) [q; v; a; F_{j+1}]``.

    Newmark (beta = 1/4, gamma = 1/2): ``S q_{j+1} = F_{j+1} + M (4/h^2 q + 4/h v + a) + C (2/h q + v)``
    with ``S = K + 2/h C + 4/h^2 M``, then ``a_{j+1} = 4/h^2 (q_{j+1} - q) - 4/h v - a`` and
    ``v_{j+1} = v + h/2 (a + a_{j+1})``. The semi-active damping enters only through the rank-4 term
    ``G^T D G``, D = diag(c_semi), of the mount dampers: ``S = S0 + G^T D (2/h) G`` and the right-hand
    side is ``(R0 + G^T D E) x``. With P = S0^-1, H = 2/h G P G^T and W = (I + H D)^-1, the Woodbury
    identity gives ``S^-1 (R0 + G^T D E) = P R0 + P G^T D W (E - 2/h G P R0)``: a new damping costs a
    4 x 4 inverse instead of a 10 x 10 factorisation (the controller changes c_semi every period).

    Args:
        model: assembled vehicle model.
        h: integration step, s.
    """

    def __init__(self, model: VehicleModel, h: float) -> None:
        n, G = N_DOF, model.G_mount
        M, C0, eye, zero = model.M, model.C_passive, np.eye(n), np.zeros_like(G)
        S0 = model.K + (2.0 / h) * C0 + (4.0 / h**2) * M
        R0 = np.hstack([(4.0 / h**2) * M + (2.0 / h) * C0, (4.0 / h) * M + C0, M, eye])
        E = np.hstack([(2.0 / h) * G, G, zero, zero])
        solved = np.linalg.solve(S0, np.hstack([R0, G.T]))
        PR0, PG = solved[:, : 4 * n], solved[:, 4 * n :]  # P R0 (10 x 40), P G^T (10 x 4)
        self._H = (2.0 / h) * G @ PG
        self._E_corrected = E - (2.0 / h) * G @ PR0
        # v_{j+1} and a_{j+1} are affine in q_{j+1}: T = coef * q_row + offset, block by block; T(0) and the
        # rank-4 factor P G^T scaled alike
        a_offset = np.hstack([-(4.0 / h**2) * eye, -(4.0 / h) * eye, -eye, np.zeros((n, n))])
        v_offset = 0.5 * h * a_offset + np.hstack([np.zeros((n, n)), eye, 0.5 * h * eye, np.zeros((n, n))])
        coef = np.repeat([1.0, 2.0 / h, 4.0 / h**2], n)[:, None]
        self._T_zero = coef * np.vstack([PR0, PR0, PR0]) + np.vstack([np.zeros((n, 4 * n)), v_offset, a_offset])
        self._coef_PG = coef * np.vstack([PG, PG, PG])
        self._eye4 = np.eye(4)

    def __call__(self, c_semi: np.ndarray) -> np.ndarray:
        """T for the semi-active damping ``c_semi`` (4,) >= 0, N s/m."""
        W = np.linalg.inv(self._eye4 + self._H * c_semi)  # I + H D is invertible for D >= 0
        return self._T_zero + (self._coef_PG @ (c_semi[:, None] * W)) @ self._E_corrected


def generalised_force(model: VehicleModel, road: np.ndarray, road_rate: np.ndarray,
                      engine: np.ndarray) -> np.ndarray:
    """Generalised input forces (n, 10) from road heights/rates (n, 4) and engine F_ez, M_ex, M_ey (n, 3)."""
    force = road @ model.B_road.T + road_rate @ model.B_road_rate.T
    force[:, 3] += engine[:, 0]  # F_ez on z_e
    force[:, 4] += engine[:, 2]  # M_ey (pitch) on phi_e
    force[:, 5] += engine[:, 1]  # M_ex (roll) on theta_e
    return force


class Plant:
    """The vehicle plant advanced in control periods.

    ``observe()`` gives the samples of the current step k; ``advance(c_semi)`` integrates from
    ``t_k`` to ``t_{k+1}`` with c_semi held. The run has ``n_steps`` control periods; it starts at
    the static equilibrium of the inputs at t = 0 with the mean engine torque (zero velocities), and
    the published mount displacements are deviations from that equilibrium.
    """

    def __init__(self, params: VehicleParameters) -> None:
        self.params = params
        self.model = assemble(params)
        sim = params.simulation
        self.h = sim.step  #: integration step, s
        self.substeps = sim.substeps
        self.control_period = sim.control_period
        self.period_ns = round(sim.control_period * 1e9)
        self.n_steps = sim.n_steps
        self.road = RoadProfile(params.road, params.geometry.a + params.geometry.b, sim.seed)
        self.engine = EngineExcitation(params.excitation)
        self.step = 0  #: current control step k
        self._chunk_start = 0
        self._chunk = self._inputs(0, _CHUNK)
        force0, road0 = self._chunk[0][0], self._chunk[1][:1]
        mean_engine = np.array([[0.0, params.excitation.M_e, 0.0]])
        static_load = generalised_force(self.model, road0, np.zeros_like(road0), mean_engine)[0]
        self.q_static = np.linalg.solve(self.model.K, static_load)  #: static equilibrium at t = 0
        a0 = np.linalg.solve(self.model.M, force0 - self.model.K @ self.q_static)
        self._x = np.zeros(4 * N_DOF)  # [q, v, a, F_next]
        self._x[:N_DOF] = self.q_static
        self._x[2 * N_DOF : 3 * N_DOF] = a0
        self._newmark = NewmarkMap(self.model, self.h)
        self._c_semi: list[float] | None = None  # the damping the step map was built for

    @property
    def t(self) -> float:
        """Simulation time of the current step, s."""
        return self.step * self.control_period

    @property
    def time_ns(self) -> int:
        """Simulation time of the current step, ns (exact)."""
        return self.step * self.period_ns

    @property
    def finished(self) -> bool:
        """True once all control periods have been integrated."""
        return self.step >= self.n_steps

    def _inputs(self, j0: int, count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Generalised forces, road heights and engine loads at integration steps j0..j0+count-1."""
        road, rate = self.road.sample(j0 * self.h, self.h, count)
        engine = self.engine.sample((j0 + np.arange(count)) * self.h)
        return generalised_force(self.model, road, rate, engine), road, engine

    def _input_at(self, j: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if not (0 <= j - self._chunk_start < _CHUNK):
            self._chunk_start = j
            self._chunk = self._inputs(j, _CHUNK)
        i = j - self._chunk_start
        force, road, engine = self._chunk
        return force[i], road[i], engine[i]

    def observe(self) -> tuple[MountState, BodyAccel, ExcitationSample]:
        """Samples of the current step k."""
        n = N_DOF
        q, v, a = self._x[:n], self._x[n : 2 * n], self._x[2 * n : 3 * n]
        g = self.model.G_mount
        _, road, engine = self._input_at(self.step * self.substeps)
        k, t = self.step, self.t
        return (
            MountState(k, t, g @ (q - self.q_static), g @ v, self.model.G_engine_point @ v),
            BodyAccel(k, t, a[BODY].copy(), a[ENGINE].copy()),
            ExcitationSample(k, t, road.copy(), engine.copy()),
        )

    def advance(self, c_semi: np.ndarray) -> None:
        """Integrate one control period with the semi-active damping ``c_semi`` (4,), N s/m.

        Raises:
            ValueError: wrong shape, non-finite, or outside [c_semi_min, c_semi_max].
            RuntimeError: the run is already finished.
        """
        c_semi = np.asarray(c_semi, dtype=float)
        key = check_damping(c_semi, self.model.c_semi_min, self.model.c_semi_max)
        if self.finished:
            raise RuntimeError("the run is finished")
        if key != self._c_semi:
            self._map = self._newmark(c_semi)
            self._c_semi = key
        x, n = self._x, N_DOF
        j0 = self.step * self.substeps
        for j in range(j0 + 1, j0 + self.substeps + 1):
            x[3 * n :] = self._input_at(j)[0]
            x[: 3 * n] = self._map @ x
        self.step += 1

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Copies of (q, q', q'') at the current step (SI units, see :mod:`shems_plant.model`)."""
        n = N_DOF
        return self._x[:n].copy(), self._x[n : 2 * n].copy(), self._x[2 * n : 3 * n].copy()


def check_damping(c_semi: np.ndarray, c_min: float, c_max: float) -> list[float]:
    """``c_semi`` as a list; ValueError naming the problem unless it is 4 finite values in [c_min, c_max]."""
    if c_semi.shape != (4,):
        raise ValueError(f"c_semi: expected 4 values, got shape {c_semi.shape}")
    values = c_semi.tolist()
    if not all(c_min <= c <= c_max for c in values):  # NaN fails every comparison
        if not all(math.isfinite(c) for c in values):
            raise ValueError(f"c_semi: non-finite value in {values}")
        raise ValueError(f"c_semi: {values} outside [{c_min}, {c_max}] N s/m")
    return values
