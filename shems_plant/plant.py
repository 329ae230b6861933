"""The plant core: model + excitations + fixed-step integrator, advanced one control period at a time.

Integration uses Newmark's average-acceleration method (trapezoidal rule, gamma = 1/2, beta = 1/4):
second order, unconditionally stable and exactly energy-conserving for the undamped linear model,
which matters because the road reaches 60 Hz and the engine orders 59 Hz at the default speeds. For
a damping set c_semi held over the control period (zero-order hold) the period's integration steps are
one linear map ``s_{k+1} = T(c_semi) [s_k; F_0 .. F_m]`` on the state ``s = [q, q', f]`` (the acceleration
is the equilibrium's, f the semi-active mount forces), applied in factored form whose damping block
(4 x 4 per scenario) is rebuilt only when c_semi changes.

:class:`BatchPlant` advances N scenarios together (each with its own parameters, road, engine speed
and damping); :class:`Plant` is its N = 1 case with per-scenario samples. Every operation of a batch
step is per scenario (stacked matrix products, per-item LAPACK solves, element-wise arithmetic), so
a scenario's numbers do not depend on which other scenarios share its batch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from shems_msgs_py.samples import BodyAccel, ExcitationSample, MountState

from .excitation import EngineExcitation, RoadProfile, road_profile
from .model import BODY, COORDINATES, ENGINE, N_DOF, VehicleModel, assemble
from .params import VehicleParameters

#: Integration steps of input computed at once (one chirp-z transform of the road harmonics). Memory of a
#: batch's inputs is _CHUNK * N * 17 * 8 bytes (1.1 MB per scenario); the chunk length is the same for
#: every batch size, so the road samples of a scenario do not depend on its batch.
_CHUNK = 8192


#: Input columns per scenario and integration step: generalised forces (N_DOF), road heights (4), engine loads (3).
_INPUTS = N_DOF + 7

#: Largest magnitude of a state value (SI units) before the run counts as diverged. No state of a car comes
#: near it (accelerations of a crash are 1e3 m/s^2); below it the squares of 1e8 samples still sum to less
#: than float64's 1.8e308, so r.m.s. figures of the run stay finite.
DIVERGENCE_LIMIT = 1e100


try:  # np.linalg.inv's own LAPACK kernel (gesv on the identity), without the error-state set-up around it, which
    # is about half the time of a 4 x 4 inverse; the matrix inverted is never singular (see NewmarkMap)
    from numpy.linalg._umath_linalg import inv as _gufunc_inverse  # type: ignore[import-not-found]

    def _inverse(a: np.ndarray) -> np.ndarray:
        return _gufunc_inverse(a, signature="d->d")

except ImportError:  # (a NumPy without the private module)
    _inverse = np.linalg.inv


class DivergenceError(ArithmeticError):
    """The state of a scenario became NaN, infinite or beyond :data:`DIVERGENCE_LIMIT` (an unstable or
    absurd parameter set).

    Attributes:
        scenario: index of the scenario in its batch (0 for :class:`Plant`).
        step: control step k whose state diverged.
        coordinate: name of the first such generalised coordinate (``model.COORDINATES``).
        quantity: 'q' or "q'" (displacement or velocity; the acceleration follows from them and the input).
    """

    def __init__(self, scenario: int, step: int, coordinate: str, quantity: str) -> None:
        super().__init__(
            f"scenario {scenario} diverged at step {step}: {quantity} of {coordinate} is not finite "
            f"or beyond {DIVERGENCE_LIMIT:g}"
        )
        self.scenario = scenario
        self.step = step
        self.coordinate = coordinate
        self.quantity = quantity


def _stack(models: Sequence[VehicleModel], name: str) -> np.ndarray:
    return np.stack([getattr(m, name) for m in models])


#: Columns of the carried state [q, q', f] per scenario: displacements and velocities (N_DOF each) and the
#: semi-active mount forces f = c_semi G q' (4) of the damping that produced it.
_STATE = 2 * N_DOF + 4


class NewmarkMap:
    """The average-acceleration map of one control period, ``substeps`` (m) integration steps of h with c_semi held:
    ``[q; v; f]_{k+1} = T(c_semi) [q; v; f; sigma_1; ...; sigma_m]_k``, ``sigma_i = F_{i-1} + F_i`` the sum of the
    generalised forces at the ends of the period's step i (F_0 at t_k).

    Newmark (beta = 1/4, gamma = 1/2) imposes equilibrium ``M a + C v + K q = F`` at every step, so the acceleration
    is no state of its own: ``a = M^-1 (F - K q - C0 v - G^T f)`` with ``f = D' G v``, D' = diag(c_semi) of the
    damping in force during the step that produced the state (the previous control period's; the reference damping
    at t = 0). The state is [q, v, f] (24) instead of [q, v, a] (30), and the m steps of a period are composed into
    one map (issue 18). One step from (q, v) with ``S = K + 2/h C + 4/h^2 M``: ``S q_{i+1} = R_i + G^T D e_i`` and
    ``v_{i+1} = 2/h (q_{i+1} - q_i) - v_i``, where ``R_i = F_i + F_{i+1} + (4/h^2 M + 2/h C0 - K) q_i + 4/h M v_i``
    (``F_i + F_{i+1}`` is sigma_{i+1}; ``- G^T f`` in the first step) and ``e_i = G (2/h q_i + v_i)`` in the first
    step, ``2/h G q_i`` in the later ones (their ``G^T D G v_i`` cancels against the acceleration's, both of the
    same D). The semi-active damping enters only
    through the rank-4 term ``G^T D G`` of the mount dampers, ``S = S0 + G^T D (2/h) G``; with P = S0^-1,
    H = 2/h G P G^T and W = (I + H D)^-1 the Woodbury identity gives ``S^-1 (R + G^T D e) = P R + P G^T s`` with
    ``s = D W (e - 2/h G P R)``: a new damping costs a 4 x 4 inverse instead of a 10 x 10 factorisation (the
    controller changes c_semi every period). ``D W = D^1/2 (I + D^1/2 H D^1/2)^-1 D^1/2``: the matrix inverted is
    symmetric positive definite with eigenvalues >= 1 (H is), so it is well conditioned for any damping >= 0.

    Composed over the period, the end state and the m Woodbury arguments are affine in the period's inputs x and
    the earlier s: one product of the fixed ``[T(0); r]`` ((24 + 4m) x (24 + 10 m), :attr:`fixed`), then per
    step ``s_i = D W (r_i + Z_i s_{<i})`` (Z = :attr:`coupling`), i.e. ``s = Lambda r`` with the (4m x 4m) block
    of :meth:`damping_block` built once per damping from the 4 x 4 D W, and the rank-4m correction
    ``[q; v; G v] += U s`` (:attr:`correction`); f = c_semi G v of the end state closes the period. Per period of
    two steps that is about 1,700 multiply-adds (and 11 kB of matrix per scenario read) against 3,000 (22 kB) of the
    two (34 x 40) steps on [q; v; a; F] it replaces; the observation's q'' costs 6 rows of (10 + 24) instead of 6
    selections.

    Args:
        model: assembled vehicle model, or a sequence of N models (one per scenario).
        h: integration step, s.
        substeps: integration steps per control period (m >= 1).
    """

    def __init__(self, model: VehicleModel | Sequence[VehicleModel], h: float, substeps: int = 1) -> None:
        if substeps < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps}")
        self._single = isinstance(model, VehicleModel)
        models = [model] if isinstance(model, VehicleModel) else list(model)
        n, m, G = N_DOF, substeps, _stack(models, "G_mount")  # G (N, 4, 10)
        M, C0, K = _stack(models, "M"), _stack(models, "C_passive"), _stack(models, "K")
        Gt = G.transpose(0, 2, 1)
        S0 = K + (2.0 / h) * C0 + (4.0 / h**2) * M
        PG = np.linalg.solve(S0, Gt)  # P G^T (N, 10, 4)
        H = (2.0 / h) * G @ PG
        self._H = 0.5 * (H + H.transpose(0, 2, 1))  # symmetric to rounding: make it exactly so
        self.substeps = m
        self.width = _STATE + n * m  #: columns of x = [q; v; f; sigma_1 .. sigma_m]
        # every quantity of the period as a linear form in [x; s_0 .. s_{m-1}]
        basis = np.eye(self.width + 4 * m)
        sigma = [basis[_STATE + i * n : _STATE + (i + 1) * n] for i in range(m)]
        q, v, f = basis[:n], basis[n : 2 * n], basis[2 * n : _STATE]
        stiffness, mass = (4.0 / h**2) * M + (2.0 / h) * C0 - K, (4.0 / h) * M
        arguments = []
        for i in range(m):
            R = sigma[i] + stiffness @ q + mass @ v
            e = (2.0 / h) * G @ q
            if i == 0:
                R, e = R - Gt @ f, e + G @ v
            PR = np.linalg.solve(S0, R)
            arguments.append(e - (2.0 / h) * G @ PR)  # r_i: s_i = D W r_i
            q_next = PR + PG @ basis[self.width + 4 * i : self.width + 4 * (i + 1)]
            q, v = q_next, (2.0 / h) * (q_next - q) - v
        end = np.concatenate([q, v, G @ v], axis=1)  # (N, 24, width + 4m): [q; v; G v] at the period's end
        r = np.concatenate(arguments, axis=1)  # (N, 4m, width + 4m)
        #: (N, 24 + 4m, width): [q; v; G v] of T(0) over the Woodbury arguments r, the fixed part of every period
        self.fixed = np.ascontiguousarray(np.concatenate([end, r], axis=1)[..., : self.width])
        #: (N, 24, 4m) U: the end state's part P G^T s of each step, carried through the later steps
        self.correction = np.ascontiguousarray(end[..., self.width :])
        #: (N, 4m, 4m) Z: r_i's dependence on the earlier s (strictly lower block triangular)
        self.coupling = np.ascontiguousarray(r[..., self.width :])
        #: (N, 10, 10 + 24) the acceleration of equilibrium, a = M^-1 (F - K q - C0 v - G^T f), on [F; q; v; f]
        self.acceleration = np.linalg.solve(M, np.concatenate([np.broadcast_to(np.eye(n), M.shape), -K, -C0, -Gt], 2))

    def __call__(self, c_semi: np.ndarray) -> np.ndarray:
        """T for the semi-active damping ``c_semi`` >= 0, N s/m, dense: (4,) -> (24, width) for a single model,
        (N, 4) -> (N, 24, width) for a sequence; ``[q; v; f]_{k+1} = T [q; v; f; sigma_1; ...; sigma_m]_k``."""
        c = np.asarray(c_semi, dtype=float)
        c2 = c[None] if self._single else c
        identity = np.broadcast_to(np.eye(self.width), (len(c2), self.width, self.width))
        T = self.apply(identity, self.damping_block(c2))
        T[:, 2 * N_DOF :] *= c2[:, :, None]  # f = c_semi G v
        return T[0] if self._single else T

    def apply(self, x: np.ndarray, block: np.ndarray | None, out: np.ndarray | None = None) -> np.ndarray:
        """``[q; v; G v]`` (N, 24, k) at the end of the period from k columns x (N, width, k) of
        ``[q; v; f; sigma_1 .. sigma_m]``, with the damping block (N, 4m, 4m) of :meth:`damping_block` (None:
        c_semi = 0, so s = 0 exactly); written into ``out`` (N, 24, k) if given."""
        y = self.fixed @ x
        if block is not None:
            return np.add(y[:, :_STATE], self.correction @ (block @ y[:, _STATE:]), out=out)
        if out is None:
            return y[:, :_STATE]
        out[...] = y[:, :_STATE]
        return out

    def damping_block(self, c_semi: np.ndarray) -> np.ndarray:
        """The damping block (N, 4m, 4m) with ``s = block r`` for ``c_semi`` (N, 4) >= 0, N s/m: block lower
        triangular, D W on the diagonal, ``D W Z_i block`` below it (``s_i = D W (r_i + Z_i s)``, see the class)."""
        root = np.sqrt(c_semi)
        outer = root[:, :, None] * root[:, None, :]  # D^1/2 (.) D^1/2 as an element-wise factor
        A = self._H * outer
        A.reshape(-1, 16)[:, ::5] += 1.0  # + I
        # one LAPACK inverse per scenario (numpy loops over the stack): a scenario's block is its own
        DW = _inverse(A) * outer
        if self.substeps == 1:
            return DW
        block = np.zeros((len(DW), 4 * self.substeps, 4 * self.substeps))
        for i in range(0, 4 * self.substeps, 4):
            block[:, i : i + 4, i : i + 4] = DW
            if i:
                np.matmul(DW, self.coupling[:, i : i + 4, :i] @ block[:, :i, :i], out=block[:, i : i + 4, :i])
        return block


def generalised_force(model: VehicleModel, road: np.ndarray, road_rate: np.ndarray, engine: np.ndarray) -> np.ndarray:
    """Generalised input forces (n, 10) from road heights/rates (n, 4) and engine F_ez, M_ex, M_ey (n, 3)."""
    return _generalised_force(model.B_road, model.B_road_rate, road, road_rate, engine)


def _generalised_force(
    B_road: np.ndarray, B_road_rate: np.ndarray, road: np.ndarray, road_rate: np.ndarray, engine: np.ndarray
) -> np.ndarray:
    """:func:`generalised_force` for stacked scenarios: B (..., 10, 4), inputs (..., n, 4|3) -> (..., n, 10)."""
    force = road @ np.ascontiguousarray(np.swapaxes(B_road, -1, -2)) + road_rate @ np.ascontiguousarray(
        np.swapaxes(B_road_rate, -1, -2)
    )
    force[..., 3] += engine[..., 0]  # F_ez on z_e
    force[..., 4] += engine[..., 2]  # M_ey (pitch) on phi_e
    force[..., 5] += engine[..., 1]  # M_ex (roll) on theta_e
    return force


def input_matrices(model: VehicleModel) -> tuple[np.ndarray, np.ndarray]:
    """Input matrices (10 x 7) ``B0`` and ``B1`` with ``B(j omega) = B0 + j omega B1``.

    The inputs of :data:`shems_plant.frequency.INPUTS`: road heights (4) and engine F_ez, M_ex, M_ey (3). Built
    with :func:`generalised_force`, so the mapping of each input to the coordinates cannot differ from the
    time-domain model.
    """
    eye4, zero4, zero3 = np.eye(4), np.zeros((4, 4)), np.zeros((4, 3))
    road = generalised_force(model, eye4, zero4, zero3).T  # (10, 4), N per m
    road_rate = generalised_force(model, zero4, eye4, zero3).T  # (10, 4), N per m/s
    engine = generalised_force(model, np.zeros((3, 4)), np.zeros((3, 4)), np.eye(3)).T  # (10, 3)
    B0 = np.hstack([road, engine])
    B1 = np.hstack([road_rate, np.zeros_like(engine)])
    return B0, B1


def reference_damping(params: VehicleParameters) -> float:
    """The constant semi-active damping (N s/m, every mount) whose stationary state a run starts in: the middle
    of ``[mounts.c_semi_min, mounts.c_semi_max]``.

    Choice: the plant core does not know the law, and a law's mean damping lies inside its range (the fuzzy
    laws of Tables 1 and 2 average 700-1000 N s/m of the default 0-2000), so the middle is never more than half
    the range from it. A law whose damping differs from it excites only the difference, whose transient lives
    in the mount-damped modes (the engine's, ~10 Hz, decay time ~0.2 s): measured on the default car over 8
    seeds of 10 s, the passive law (c_semi = 0, the largest mismatch) reads its own stationary figures to
    +0.02 % (a_wb), -0.10 % (pitch) and +0.006 % (roll), where the start from rest read 0.3-0.45 % (a_wb),
    0.8 % (pitch) and 1.7 % (roll) low (tests/test_stationary_start.py).
    """
    return 0.5 * (params.mounts.c_semi_min + params.mounts.c_semi_max)


def stationary_state(
    model: VehicleModel, road: RoadProfile, engine: EngineExcitation, h: float, c_semi: float
) -> np.ndarray:
    """The state ``[q, q', q'']`` (30,) at t = 0 of the plant's steady state under the constant damping ``c_semi``
    (N s/m): the discrete stationary response of the Newmark integrator (step ``h``, s) to the whole excitation.

    Why not start from rest: the road of eq. (12) and the engine loads of eqs. (13)-(15) are sums of harmonics
    that have been acting forever; a run from rest lacks the response to their past and its figures read low
    (on the default car by 0.3-0.45 % on a_wb, 0.8 % on pitch and 1.7 % on roll over 10 s against the
    stationary figures of the same seed and samples, shrinking as 1/T). Why not a lead-in
    before t = 0: it costs simulated time on every run and leaves a decaying remainder, while the steady state
    of a linear time-invariant step map under harmonic input is exact and costs one solve per line. For the
    excitation ``Re(u e^{j omega t})`` the trapezoidal rule's steady state is ``q = Re(X)``, ``q' = Re(s X)``,
    ``q'' = Re(s^2 X)`` with ``s = j 2/h tan(omega h / 2)`` and ``(K + s C + s^2 M) X = B(j omega) u`` (the
    warped frequency response of :mod:`shems_plant.frequency`; the road rate keeps its exact ``j omega``):
    equilibrium holds at every step, so it is a fixed point of the step map. Summed over the road lines of the
    four wheels, the engine's 2nd-order line and the static part of the mean torque M_e
    (:func:`stationary_lines`). A run under constant ``c_semi`` stays in it (tests/test_stationary_start.py: its
    body samples are the stationary series to 6e-12 of the peak), so its samples have the spectral expectation
    from the first on. The ISO 2631-1 weighting filters of the analysis start in the same stationary state
    (:func:`body_lines`, :func:`shems_analysis.iso2631.stationary_zi`), so the weighted figures carry no
    start bias either.
    """
    return _summed_state(*stationary_lines(model, road, engine, h, c_semi))


def _summed_state(_omega: np.ndarray, sigma: np.ndarray, X_re: np.ndarray, X_im: np.ndarray) -> np.ndarray:
    """The state [q, q', q''] (30,) at t = 0 of the lines of :func:`stationary_lines`."""
    # q = Re(X), q' = Re(j sigma X) = -sigma Im(X), q'' = Re(-sigma^2 X) = -sigma^2 Re(X), summed over the lines
    return np.concatenate(
        [np.sum(X_re, axis=0), -np.sum(sigma[:, None] * X_im, axis=0), -np.sum((sigma**2)[:, None] * X_re, axis=0)]
    )


def stationary_lines(
    model: VehicleModel, road: RoadProfile, engine: EngineExcitation, h: float, c_semi: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The lines of :func:`stationary_state`: ``(omega, sigma, X_re, X_im)``, per line its true angular
    frequency omega (rad/s; the road lines, the engine's 2nd order, then the static line omega = 0), the warped
    one ``sigma = 2/h tan(omega h / 2)`` (rad/s) and the real and imaginary parts (lines, 10) of the phasor X of
    q at t = 0 (SI units of :data:`~shems_plant.model.COORDINATES`): at integration step j the steady state is
    ``q = Re(X e^{j omega j h})``, ``q'' = Re(-sigma^2 X e^{j omega j h})``."""
    return batch_stationary_lines([model], [road], [engine], h, [c_semi])[0]


def batch_stationary_lines(
    models: Sequence[VehicleModel],
    roads: Sequence[RoadProfile],
    engines: Sequence[EngineExcitation],
    h: float,
    c_semi: Sequence[float],
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """:func:`stationary_lines` of several scenarios (integration step ``h``, s; reference damping ``c_semi``,
    N s/m, per scenario), their lines solved together: the same bits as one scenario at a time, a line's
    arithmetic being its own, at a fraction of the time for many scenarios (1000 cases of a study). Memory:
    about 0.35 kB per line of the batch while it runs (the loads and phasors of every line), against the road
    sampler's ~1 kB per harmonic and scenario (:func:`~shems_plant.plausibility.memory_estimate`)."""
    omegas, sigmas, loads = [], [], []
    for model, road, engine in zip(models, roads, engines):
        f_engine, engine_u = engine.line_phasors()
        omega = np.append(road.omega, [2.0 * np.pi * f_engine, 0.0])
        u = np.zeros((omega.size, 7), dtype=complex)
        u[:-2, :4] = road.phasors().T
        u[-2, 4:] = engine_u
        u[-1, 5] = engine.M_e  # M_ex's mean: the static line
        B0, B1 = input_matrices(model)
        omegas.append(omega)
        sigmas.append((2.0 / h) * np.tan(0.5 * omega * h))  # warped omega: s = j sigma; 0 at the static line
        loads.append(
            np.concatenate(
                [_load_phasors(B0, B1, omega[i : i + _LINES], u[i : i + _LINES]) for i in range(0, omega.size, _LINES)]
            )
        )
    # In real arithmetic only: NumPy's complex products and quotients round differently in its SIMD loops and in
    # their scalar remainders, so their bits depend on the data's alignment (measured: 1 process in 12 gave a
    # start 1e-16 apart), while a scenario's start must be the same bits in any batch and process (a study's
    # rows equal bit for bit in and out of process). Element-wise real products and short sums round alike
    # everywhere. (K - sigma^2 M + j sigma C) X = (B0 + j omega B1) u, as the real system of twice the size:
    owner = np.concatenate([np.full(omega.size, i) for i, omega in enumerate(omegas)])
    sigma, load = np.concatenate(sigmas), np.concatenate(loads)
    K, M = _stack(models, "K"), _stack(models, "M")
    C = np.stack([m.damping(np.full(4, c)) for m, c in zip(models, c_semi)])
    X = np.concatenate(  # (lines, 20): real and imaginary parts of the phasor of q per line at t = 0
        [
            _line_phasors(K, M, C, owner[i : i + _LINES], sigma[i : i + _LINES], load[i : i + _LINES])
            for i in range(0, sigma.size, _LINES)
        ]
    )
    ends = np.cumsum([omega.size for omega in omegas])
    return [
        (omega, sigma_i, X_i[:, :N_DOF], X_i[:, N_DOF:])
        for omega, sigma_i, X_i in zip(omegas, sigmas, np.split(X, ends[:-1]))
    ]


#: Lines handled at a time by :func:`batch_stationary_lines`: bounds its temporaries (a few MB) at any
#: n_harmonics and any number of scenarios; a line's arithmetic is its own, so the blocks give the same bits as
#: one solve.
_LINES = 1024


def _load_phasors(B0: np.ndarray, B1: np.ndarray, omega: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(lines, 20) real and imaginary parts of the load phasors ``(B0 + j omega B1) u`` of the lines ``omega``."""
    u_re, u_im = u.real[:, None, :], u.imag[:, None, :]
    w = omega[:, None]
    return np.concatenate(
        [
            np.sum(B0[None] * u_re, axis=2) - w * np.sum(B1[None] * u_im, axis=2),
            np.sum(B0[None] * u_im, axis=2) + w * np.sum(B1[None] * u_re, axis=2),
        ],
        axis=1,
    )


def _line_phasors(
    K: np.ndarray, M: np.ndarray, C: np.ndarray, owner: np.ndarray, sigma: np.ndarray, load: np.ndarray
) -> np.ndarray:
    """(lines, 20) real and imaginary parts of X for lines of warped frequency ``sigma`` and loads ``load``,
    each line of scenario ``owner`` (its stiffness ``K``, mass ``M`` and damping ``C`` matrices)."""
    stiffness = K[owner] - (sigma**2)[:, None, None] * M[owner]  # (lines, 10, 10)
    damping = sigma[:, None, None] * C[owner]
    dynamic = np.block([[stiffness, -damping], [damping, stiffness]])  # (lines, 20, 20)
    return _solve(dynamic, load)


def stationary_body(params: VehicleParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The body accelerations of the run's start as lines (:func:`body_lines` of the run's
    :func:`stationary_lines` under :func:`reference_damping`), rebuilt from its parameters (e.g. a log's)."""
    model, road, engine = assemble(params), road_profile(params), EngineExcitation(params.excitation)
    return body_lines(stationary_lines(model, road, engine, params.simulation.step, reference_damping(params)))


def body_lines(
    lines: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The body accelerations of :func:`stationary_lines`' ``lines`` as ``(omega, A_re, A_im)``: per line its
    angular frequency (rad/s) and the real and imaginary parts (lines, 3) of the phasor ``A = -sigma^2 X`` of
    z_b'' (m/s^2), phi'', theta'' (rad/s^2): the run's body sample n (at t = n control_period) is
    ``sum_k Re(A_k e^{j omega_k t})`` while the damping stays at the one of the lines (the weighting filters'
    stationary start, :func:`shems_analysis.iso2631.stationary_zi`)."""
    omega, sigma, X_re, X_im = lines
    gain = -(sigma**2)[:, None]
    return omega, gain * X_re[:, BODY], gain * X_im[:, BODY]


#: How every run's plant starts, recorded in its run_info as ``plant_start``: in the stationary state of its
#: excitation under :func:`reference_damping` (:func:`stationary_state`); the analysis starts the weighting
#: filters in the same state only for a log that says so (older logs started from rest).
PLANT_START = "stationary"


def _solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with ``A x = b`` for real stacks A (n, m, m) and b (n, m): Gaussian elimination with partial pivoting in
    element-wise NumPy. Not LAPACK: it rounds differently with the BLAS thread count (measured on the complex
    solve: 1e-16 apart with 1 and 2 OpenBLAS threads), and a run's figures must not depend on the process
    running it (a study's rows equal bit for bit in and out of process)."""
    A, b = A.copy(), b.copy()
    n, m = b.shape
    rows = np.arange(n)
    for j in range(m):
        p = j + np.argmax(np.abs(A[:, j:, j]), axis=1)
        A[rows, j], A[rows, p] = A[rows, p], A[rows, j].copy()
        b[rows, j], b[rows, p] = b[rows, p], b[rows, j].copy()
        factor = A[:, j + 1 :, j] / A[:, j, j][:, None]
        A[:, j + 1 :, j:] -= factor[:, :, None] * A[:, j, None, j:]
        b[:, j + 1 :] -= factor * b[:, j, None]
    x = np.empty_like(b)
    for j in range(m - 1, -1, -1):
        x[:, j] = (b[:, j] - np.sum(A[:, j, j + 1 :] * x[:, j + 1 :], axis=1)) / A[:, j, j]
    return x


#: Fields of a row of :attr:`BatchObservation.values`, in order: (name, size); SI units as in BatchObservation.
OBSERVATION_FIELDS: tuple[tuple[str, int], ...] = (
    ("z_rel", 4),
    ("zdot_rel", 4),
    ("zdot_engine", 4),
    ("body", 3),
    ("engine_accel", 3),
    ("road", 4),
    ("engine_load", 3),
)
_ENDS = np.cumsum([size for _, size in OBSERVATION_FIELDS]).tolist()
#: Columns of each field of :data:`OBSERVATION_FIELDS` in an observation row.
OBSERVATION_SLICES = {name: slice(end - size, end) for (name, size), end in zip(OBSERVATION_FIELDS, _ENDS)}
#: Width of an observation row.
OBSERVATION_SIZE: int = _ENDS[-1]
#: Columns of a row computed from [F, q, q', f] by the observation matrix (the rest are inputs).
_STATE_OUTPUTS = OBSERVATION_SLICES["engine_accel"].stop


#: The observation columns of each sample after step and t: z_rel..zdot_engine, body..engine_accel, road..engine_load
_MOUNT_COLUMNS = slice(OBSERVATION_SLICES["z_rel"].start, OBSERVATION_SLICES["zdot_engine"].stop)
_BODY_COLUMNS = slice(OBSERVATION_SLICES["body"].start, OBSERVATION_SLICES["engine_accel"].stop)
_EXCITATION_COLUMNS = slice(OBSERVATION_SLICES["road"].start, OBSERVATION_SLICES["engine_load"].stop)


class _Column:
    """A field of :data:`OBSERVATION_FIELDS` read from ``BatchObservation.values`` as a view."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.part = OBSERVATION_SLICES[name]

    def __get__(self, observation: BatchObservation, owner: type | None = None) -> np.ndarray:
        return observation.values[:, self.part]


@dataclass(frozen=True)
class BatchObservation:
    """Samples of the current step k of all N scenarios: one (N, OBSERVATION_SIZE) array, SI units.

    Attributes:
        step: control step k. t: its simulation time, s.
        values: (N, 25) rows of :data:`OBSERVATION_FIELDS`; the properties are views of it:
        z_rel: (N, 4) mount relative displacements, engine side minus body side, from static, m.
        zdot_rel: (N, 4) mount relative velocities, m/s.
        zdot_engine: (N, 4) absolute vertical velocities of the engine-side mount points, m/s.
        body: (N, 3) body z_b'' (m/s^2), phi'' and theta'' (rad/s^2).
        engine_accel: (N, 3) engine z_e'' (m/s^2), phi_e'' and theta_e'' (rad/s^2).
        road: (N, 4) road heights at FL, FR, RL, RR, m.
        engine_load: (N, 3) engine F_ez (N), M_ex (roll), M_ey (pitch) (N m).
    """

    step: int
    t: float
    values: np.ndarray

    z_rel = _Column()
    zdot_rel = _Column()
    zdot_engine = _Column()
    body = _Column()
    engine_accel = _Column()
    road = _Column()
    engine_load = _Column()


def _observation_matrix(G_mount: np.ndarray, G_engine_point: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
    """(N, 18, 34) map of [F, q, q', f] (:class:`NewmarkMap`) onto the first 18 observation columns: G q (z_rel, still
    to be taken from the static equilibrium's), G q' (zdot_rel), G_e q' (zdot_engine), then q'' of BODY and ENGINE
    (rows of ``acceleration``, (N, 10, 34), the equilibrium's)."""
    n_scenarios, n = G_mount.shape[0], N_DOF
    observer = np.zeros((n_scenarios, _STATE_OUTPUTS, n + _STATE))
    observer[:, OBSERVATION_SLICES["z_rel"], n : 2 * n] = G_mount
    observer[:, OBSERVATION_SLICES["zdot_rel"], 2 * n : 3 * n] = G_mount
    observer[:, OBSERVATION_SLICES["zdot_engine"], 2 * n : 3 * n] = G_engine_point
    for name, coordinates in (("body", BODY), ("engine_accel", ENGINE)):
        observer[:, OBSERVATION_SLICES[name]] = acceleration[:, np.arange(n)[coordinates]]
    return observer


class BatchPlant:
    """N vehicle plants advanced together in control periods, one NumPy step for all.

    ``observe()`` gives the samples of the current step k of every scenario; ``advance(c_semi)``
    integrates all from ``t_k`` to ``t_{k+1}`` with each scenario's c_semi (N, 4) held. Each run starts
    in the stationary state of its excitation under the reference damping (:func:`stationary_state`,
    :func:`reference_damping`), not from rest, so its figures carry no start transient of the plant; the
    mount displacements are deviations from the static equilibrium of the inputs at t = 0 with the mean
    engine torque. Scenarios may differ in any vehicle, road, excitation parameter or seed, but must share
    ``simulation.step``, ``simulation.control_period`` and ``simulation.duration`` (group scenarios by
    these three before batching; ValueError otherwise).
    A non-finite state raises :class:`DivergenceError` naming the scenario, step and coordinate.

    Memory: the input chunk takes about 1.1 MB per scenario (see ``_CHUNK``); batch accordingly.

    Args:
        params: the N >= 1 scenarios' parameter sets.
    """

    def __init__(self, params: Sequence[VehicleParameters]) -> None:
        self.params = list(params)
        if not self.params:
            raise ValueError("a batch needs at least one scenario")
        sim = self.params[0].simulation
        for i, p in enumerate(self.params):
            for name in ("step", "control_period", "duration"):
                if getattr(p.simulation, name) != getattr(sim, name):
                    raise ValueError(
                        f"scenario {i}: simulation.{name} {getattr(p.simulation, name)} differs from "
                        f"scenario 0's {getattr(sim, name)}; batch only scenarios that share it"
                    )
        self.n_scenarios = len(self.params)
        self.models = [assemble(p) for p in self.params]
        self.h = sim.step  #: integration step, s
        self.substeps = sim.substeps
        self.control_period = sim.control_period
        self.period_ns = round(sim.control_period * 1e9)
        self.n_steps = sim.n_steps
        self.roads = [road_profile(p) for p in self.params]
        self.engines = [EngineExcitation(p.excitation) for p in self.params]
        self.c_semi_min = np.array([m.c_semi_min for m in self.models])  #: (N,) N s/m
        self.c_semi_max = np.array([m.c_semi_max for m in self.models])  #: (N,) N s/m
        self._c_semi_min_column, self._c_semi_max_column = self.c_semi_min[:, None], self.c_semi_max[:, None]
        self._B_road, self._B_road_rate = _stack(self.models, "B_road"), _stack(self.models, "B_road_rate")
        self._road_rates = [bool(m.B_road_rate.any()) for m in self.models]  # rates only with tyre damping
        self.step = 0  #: current control step k
        self._chunk_start = 0
        self._chunk = self._inputs(0, self._chunk_length(0))  # inputs of the current chunk
        road0 = self._chunk[:1, :, N_DOF : N_DOF + 4].transpose(1, 0, 2)
        mean_engine = np.zeros((self.n_scenarios, 1, 3))
        mean_engine[:, 0, 1] = [p.excitation.M_e for p in self.params]
        static_load = _generalised_force(self._B_road, self._B_road_rate, road0, np.zeros_like(road0), mean_engine)
        K = _stack(self.models, "K")
        #: (N, 10) static equilibrium at t = 0: the reference of the published mount displacements
        self.q_static = np.linalg.solve(K, static_load.transpose(0, 2, 1))[..., 0]
        self._newmark = NewmarkMap(self.models, self.h, self.substeps)
        n = N_DOF
        #: [F, q, v, f, sigma_1, ..., sigma_m] per scenario: the input and state of step k (the observation's columns,
        #: its acceleration the equilibrium's), then the force sums of its period's steps (NewmarkMap: x[:, 10:])
        self._x = np.zeros((self.n_scenarios, n + self._newmark.width))
        self._sigma = self._x[:, n + _STATE :].reshape(self.n_scenarios, self.substeps, n).transpose(1, 0, 2)  # a view
        #: per scenario the body accelerations of its start as lines (:func:`body_lines` of its
        #: :func:`stationary_lines` under :func:`reference_damping`; the lines of every coordinate are not kept)
        self.start_body = []
        references = [reference_damping(p) for p in self.params]
        all_lines = batch_stationary_lines(self.models, self.roads, self.engines, self.h, references)
        for i, (model, lines, reference) in enumerate(zip(self.models, all_lines, references)):
            self.start_body.append(body_lines(lines))
            state = _summed_state(*lines)  # stationary_state
            self._x[i, n : 3 * n] = state[: 2 * n]  # its acceleration is the equilibrium's under the reference damping:
            self._x[i, 3 * n : n + _STATE] = reference * (model.G_mount @ state[n : 2 * n])  # f of it
        self._x[:, :n] = self._chunk[0, :, :n]
        G = _stack(self.models, "G_mount")
        self._observer = _observation_matrix(G, _stack(self.models, "G_engine_point"), self._newmark.acceleration)
        self._observer_offset = np.zeros((self.n_scenarios, _STATE_OUTPUTS))  # z_rel from the static equilibrium
        self._observer_offset[:, OBSERVATION_SLICES["z_rel"]] = (G @ self.q_static[..., None])[..., 0]
        self._block: np.ndarray | None = None  # damping block of the period map (None: no semi-active damping)
        self._c_semi = np.full((self.n_scenarios, 4), np.nan)  # the damping the block was built for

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

    def _chunk_length(self, j0: int) -> int:
        """Input steps to compute from integration step j0: a chunk (at least a period), or what is left of the run."""
        return min(max(_CHUNK, self.substeps + 1), self.n_steps * self.substeps + 1 - j0)

    def _inputs(self, j0: int, count: int) -> np.ndarray:
        """Inputs (count, N, 17) at integration steps j0..j0+count-1, step-major: per scenario the generalised
        forces (10, N and N m), road heights at FL, FR, RL, RR (4, m) and engine F_ez, M_ex, M_ey (3, N and N m)."""
        times = (j0 + np.arange(count)) * self.h
        inputs = np.empty((count, self.n_scenarios, _INPUTS))
        for i, (profile, excitation, rates) in enumerate(zip(self.roads, self.engines, self._road_rates)):
            road, rate = profile.sample(j0 * self.h, self.h, count, rates)  # one scenario at a time:
            engine = excitation.sample(times)  # no second copy of the batch's inputs
            inputs[:, i, N_DOF:] = np.hstack([road, engine])
            inputs[:, i, :N_DOF] = _generalised_force(self._B_road[i], self._B_road_rate[i], road, rate, engine)
        return inputs

    def _inputs_from(self, j: int, count: int) -> np.ndarray:
        """Inputs (count, N, 17) at integration steps j..j+count-1 (see :meth:`_inputs`)."""
        i = j - self._chunk_start
        if i < 0 or i + count > len(self._chunk):
            self._chunk = np.empty((0, self.n_scenarios, _INPUTS))  # free the old chunk before the next one
            self._chunk_start, i = j, 0
            self._chunk = self._inputs(j, self._chunk_length(j))
        return self._chunk[i : i + count]

    def observe(self) -> BatchObservation:
        """Samples of the current step k of every scenario (a new array each call)."""
        values = np.empty((self.n_scenarios, OBSERVATION_SIZE))
        np.subtract(
            (self._observer @ self._x[:, : N_DOF + _STATE, None])[..., 0],
            self._observer_offset,
            out=values[:, :_STATE_OUTPUTS],
        )
        values[:, _STATE_OUTPUTS:] = self._inputs_from(self.step * self.substeps, 1)[0, :, N_DOF:]  # road, engine
        return BatchObservation(self.step, self.t, values)

    def advance(self, c_semi: np.ndarray) -> None:
        """Integrate one control period with the semi-active damping ``c_semi`` (N, 4), N s/m.

        Raises:
            ValueError: wrong shape, non-finite, or outside a scenario's [c_semi_min, c_semi_max].
            RuntimeError: the run is already finished.
            DivergenceError: a scenario's state became non-finite.
        """
        c_semi = np.asarray(c_semi, dtype=float)
        self.check_damping(c_semi)
        self._integrate(c_semi)

    def _integrate(self, c_semi: np.ndarray) -> None:
        """:meth:`advance` with ``c_semi`` (N, 4) already checked."""
        if self.finished:
            raise RuntimeError("the run is finished")
        if not (c_semi == self._c_semi).all():  # rebuilt for all: per-row arithmetic, same values
            # no semi-active damping anywhere (the passive mount): s = 0 exactly, so T = T(0)
            self._block = self._newmark.damping_block(c_semi) if c_semi.any() else None
            self._c_semi = c_semi.copy()
        x, n = self._x, N_DOF
        forces = self._inputs_from(self.step * self.substeps, self.substeps + 1)[:, :, :n]  # F_0 .. F_m of the period
        np.add(forces[:-1], forces[1:], out=self._sigma)
        state = x[:, n : n + _STATE, None]
        self._newmark.apply(x[:, n:, None], self._block, out=state)  # [q; v; G v] at t_{k+1} (x read before written)
        x[:, :n] = forces[-1]
        x[:, 3 * n : n + _STATE] *= c_semi  # f of the damping that produced the state
        self.step += 1
        if not np.abs(x[:, n : 3 * n]).max() <= DIVERGENCE_LIMIT:  # max is NaN if any value is; NaN fails <=
            scenario, index = np.argwhere(~(np.abs(x[:, n : 3 * n]) <= DIVERGENCE_LIMIT))[0]
            raise DivergenceError(int(scenario), self.step, COORDINATES[index % n], ("q", "q'")[index // n])

    def check_damping(self, c_semi: np.ndarray) -> None:
        """ValueError naming the scenario unless ``c_semi`` is (N, 4) finite values within each range."""
        if c_semi.shape != (self.n_scenarios, 4):
            raise ValueError(f"c_semi: expected shape ({self.n_scenarios}, 4), got {c_semi.shape}")
        ok = c_semi >= self._c_semi_min_column  # NaN fails both comparisons
        ok &= c_semi <= self._c_semi_max_column
        if not ok.all():
            i = int(np.flatnonzero(~ok.all(axis=1))[0])
            check_damping(c_semi[i], self.c_semi_min[i], self.c_semi_max[i], f"scenario {i}: ")

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Copies of (q, q', q'') (N, 10) each at the current step (SI units, see :mod:`shems_plant.model`); q'' is
        the equilibrium's under the damping in force during the step that produced the state (:class:`NewmarkMap`)."""
        n = N_DOF
        a = (self._newmark.acceleration @ self._x[:, : n + _STATE, None])[..., 0]
        return self._x[:, n : 2 * n].copy(), self._x[:, 2 * n : 3 * n].copy(), a


class Plant:
    """The vehicle plant of one scenario advanced in control periods: the N = 1 case of :class:`BatchPlant`.

    ``observe()`` gives the samples of the current step k; ``advance(c_semi)`` integrates from
    ``t_k`` to ``t_{k+1}`` with c_semi held. The run has ``n_steps`` control periods; it starts in the
    stationary state of its excitation (:func:`stationary_state`), and the published mount
    displacements are deviations from the static equilibrium of the inputs at t = 0 with the mean
    engine torque.
    """

    def __init__(self, params: VehicleParameters) -> None:
        self.params = params
        self._batch = BatchPlant([params])
        self.model = self._batch.models[0]
        self.h = self._batch.h  #: integration step, s
        self.substeps = self._batch.substeps
        self.control_period = self._batch.control_period
        self.period_ns = self._batch.period_ns
        self.n_steps = self._batch.n_steps
        self.road = self._batch.roads[0]
        self.engine = self._batch.engines[0]
        self.q_static = self._batch.q_static[0]  #: static equilibrium at t = 0

    @property
    def step(self) -> int:
        """Current control step k."""
        return self._batch.step

    @property
    def t(self) -> float:
        """Simulation time of the current step, s."""
        return self._batch.t

    @property
    def time_ns(self) -> int:
        """Simulation time of the current step, ns (exact)."""
        return self._batch.time_ns

    @property
    def finished(self) -> bool:
        """True once all control periods have been integrated."""
        return self._batch.finished

    def observe(self) -> tuple[MountState, BodyAccel, ExcitationSample]:
        """Samples of the current step k."""
        o = self._batch.observe()
        return (
            MountState(o.step, o.t, o.z_rel[0], o.zdot_rel[0], o.zdot_engine[0]),
            BodyAccel(o.step, o.t, o.body[0], o.engine_accel[0]),
            ExcitationSample(o.step, o.t, o.road[0], o.engine_load[0]),
        )

    def observe_encoded(self) -> tuple[bytes, bytes, bytes]:
        """The CDR messages of :meth:`observe`'s samples (mount state, body accelerations, excitation): the same
        bytes as their ``encode()``, cut from the observation row without building the samples (the node's
        per-step path)."""
        o = self._batch.observe()
        row = o.values[0]
        return (
            MountState.codec.encode_after_head(o.step, o.t, row[_MOUNT_COLUMNS]),
            BodyAccel.codec.encode_after_head(o.step, o.t, row[_BODY_COLUMNS]),
            ExcitationSample.codec.encode_after_head(o.step, o.t, row[_EXCITATION_COLUMNS]),
        )

    def advance(self, c_semi: np.ndarray) -> None:
        """Integrate one control period with the semi-active damping ``c_semi`` (4,), N s/m.

        Raises:
            ValueError: wrong shape, non-finite, or outside [c_semi_min, c_semi_max].
            RuntimeError: the run is already finished.
            DivergenceError: the state became non-finite or beyond :data:`DIVERGENCE_LIMIT`.
        """
        c_semi = np.asarray(c_semi, dtype=float)
        check_damping(c_semi, self.model.c_semi_min, self.model.c_semi_max)
        self._batch._integrate(c_semi[None])  # (checked: the batch's own check would repeat it)

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Copies of (q, q', q'') at the current step (SI units, see :mod:`shems_plant.model`)."""
        q, v, a = self._batch.state
        return q[0], v[0], a[0]


def check_damping(c_semi: np.ndarray, c_min: float, c_max: float, where: str = "") -> list[float]:
    """``c_semi`` as a list; ValueError naming the problem unless it is 4 finite values in [c_min, c_max]."""
    if c_semi.shape != (4,):
        raise ValueError(f"{where}c_semi: expected 4 values, got shape {c_semi.shape}")
    values = c_semi.tolist()
    if not all(c_min <= c <= c_max for c in values):  # NaN fails every comparison
        if not all(math.isfinite(c) for c in values):
            raise ValueError(f"{where}c_semi: non-finite value in {values}")
        raise ValueError(f"{where}c_semi: {values} outside [{c_min}, {c_max}] N s/m")
    return values
