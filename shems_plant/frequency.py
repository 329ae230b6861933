"""Frequency responses of the linear 10-DOF model for a constant semi-active damping.

For a damping set ``c_semi`` held constant the model ``M q'' + C(c_semi) q' + K q = F(t)`` is linear and
time-invariant, so a harmonic input ``u e^{j omega t}`` gives the steady-state response ``X e^{j omega t}``
with ``(K + j omega C - omega^2 M) X = B(j omega) u``. The inputs are, in :data:`INPUTS` order:

- the road heights under the four wheels (m), which enter through the tyre stiffness and, with
  ``j omega``, through the tyre damping: ``B = B_road + j omega B_road_rate``;
- the engine force F_ez (N) on z_e and the moments M_ex (N m, roll) on theta_e and M_ey (N m, pitch)
  on phi_e, mapped exactly as the plant maps them (:func:`shems_plant.plant.generalised_force`).

The outputs are the generalised displacements X, the body and engine accelerations ``-omega^2 X`` of
the six rigid-body coordinates, the mount relative displacements ``G_mount X`` (engine side minus body
side) and the force each mount transmits to the body, ``(k_en + j omega (c_en + c_semi,n)) G_mount X``
(positive up on the body, eq. 11).

``step=h`` gives instead the steady state of the plant's Newmark average-acceleration integrator
(:class:`shems_plant.plant.NewmarkMap`) sampled at the integration steps. That scheme is the trapezoidal
rule, i.e. the bilinear map ``s -> 2/h (z - 1)/(z + 1)``: at ``z = e^{j omega h}`` the model responds as
the continuous one at the warped angular frequency ``omega_w = 2/h tan(omega h / 2)`` (its period error,
``omega_w / omega - 1 ~ (omega h)^2 / 12``), while the road rate keeps its exact ``j omega`` because the
plant evaluates the road rate analytically. This is the exact expected value of a simulation and what
the validation against time-domain runs compares with.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .model import BODY, ENGINE, assemble
from .params import VehicleParameters
from .plant import input_matrices  # the plant owns the input mapping; used here as is

#: Input names, in column order: road heights under the wheels (m), engine force (N) and moments (N m).
INPUTS = ("road_fl", "road_fr", "road_rl", "road_rr", "F_ez", "M_ex", "M_ey")
ROAD_INPUTS, ENGINE_INPUTS = slice(0, 4), slice(4, 7)
#: The six rigid-body coordinates whose accelerations are reported, in order.
RIGID_BODY = ("z_b", "phi", "theta", "z_e", "phi_e", "theta_e")
RIGID = slice(BODY.start, ENGINE.stop)


#: A rigid-body acceleration counts as zero by symmetry when its largest |H| over frequency is below this share
#: of the largest |H| of any rigid-body acceleration to the same input. Couplings that the model's left/right
#: symmetry cancels (engine roll moment to body bounce and pitch, engine force and pitch moment to body roll)
#: come out of the solve as round-off, <= 2e-16 of that largest response for the shipped data, while the
#: weakest real coupling is ~3e-3 of it: 1e-9 sits six decades from both, so neither the grid nor the
#: damping moves a response across it, and a genuine asymmetry would have to be tiny to be hidden.
SYMMETRY_ZERO = 1e-9


def zero_by_symmetry(acceleration: np.ndarray) -> np.ndarray:
    """Which responses of ``acceleration`` (..., n, 6, inputs), e.g. :attr:`FrequencyResponse.acceleration`
    or several of them stacked, are zero by symmetry: (6, inputs) bool, see :data:`SYMMETRY_ZERO`."""
    a = np.abs(acceleration)
    peak = a.reshape(-1, *a.shape[-2:]).max(axis=0)  # (6, inputs): largest over dampings and frequencies
    return peak < SYMMETRY_ZERO * peak.max(axis=0)


def as_damping(c_semi: float | Sequence[float] | np.ndarray) -> np.ndarray:
    """``c_semi`` as four finite values >= 0 (N s/m); a scalar applies to all mounts.

    Raises:
        ValueError: not 1 or 4 values, non-finite or negative.
    """
    c = np.asarray(c_semi, dtype=float)
    if c.ndim == 0:
        c = np.full(4, float(c))
    if c.shape != (4,):
        raise ValueError(f"c_semi: expected one value or 4 values, got shape {c.shape}")
    if not np.all(np.isfinite(c)) or np.any(c < 0):
        raise ValueError(f"c_semi: need finite values >= 0 N s/m, got {c.tolist()}")
    return c


@dataclass(frozen=True)
class FrequencyResponse:
    """Complex steady-state responses per unit input, for one constant ``c_semi``.

    Array layout ``[frequency, output, input]`` with the inputs of :data:`INPUTS` (units per m of road
    height, per N of F_ez, per N m of M_ex and M_ey).

    Attributes:
        f: frequencies, Hz (n,).
        c_semi: semi-active damping per mount, N s/m (4,).
        displacement: generalised displacements X (n, 10, 7), m or rad per unit input.
        acceleration: accelerations of :data:`RIGID_BODY` (n, 6, 7), m/s^2 or rad/s^2 per unit input.
        mount_displacement: mount relative displacements ``G_mount X`` (n, 4, 7), m per unit input.
        mount_force: force transmitted to the body per mount (n, 4, 7), N per unit input, positive up.
        step: integration step the responses are those of (None: the continuous model), s.
    """

    f: np.ndarray
    c_semi: np.ndarray
    displacement: np.ndarray
    acceleration: np.ndarray
    mount_displacement: np.ndarray
    mount_force: np.ndarray
    step: float | None


def frequency_response(
    params: VehicleParameters, c_semi: float | Sequence[float] | np.ndarray, f: np.ndarray, step: float | None = None
) -> FrequencyResponse:
    """Responses of the model of ``params`` with constant damping ``c_semi`` (N s/m) at frequencies ``f`` (Hz).

    The matrices come from :func:`shems_plant.model.assemble`; the mount stiffness k_en and passive
    damping c_en for the transmitted force from ``params.mounts``. One batched solve of the 10 x 10 dynamic
    stiffness for all frequencies. With ``step`` (s) the
    responses are those of the Newmark integrator with that step (see the module docstring); every
    frequency must then lie below the integration Nyquist frequency ``1 / (2 step)``.

    Raises:
        ValueError: invalid ``c_semi``, frequencies not finite and >= 0, or at/above the Nyquist frequency.
    """
    model = assemble(params)
    c = as_damping(c_semi)
    f = np.atleast_1d(np.asarray(f, dtype=float))
    if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ValueError("f: need a 1-D array of finite frequencies >= 0 Hz")
    omega = 2.0 * np.pi * f
    if step is None:
        s = 1j * omega
    else:
        if not step > 0:
            raise ValueError(f"step: must be > 0 s, got {step}")
        if np.any(omega * step >= np.pi):
            raise ValueError(f"f: {f.max():g} Hz at or above the integration Nyquist frequency {0.5 / step:g} Hz")
        s = 1j * (2.0 / step) * np.tan(0.5 * omega * step)  # bilinear (trapezoidal) warping
    B0, B1 = input_matrices(model)
    dynamic = (
        model.K[None] + s[:, None, None] * model.damping(c)[None] + (s**2)[:, None, None] * model.M[None]
    )  # (n, 10, 10)
    inputs = B0[None] + (1j * omega)[:, None, None] * B1[None]  # exact road rate j omega in both cases
    X = np.linalg.solve(dynamic, inputs)  # (n, 10, 7)
    mount = model.G_mount @ X  # (n, 4, 7)
    mount_impedance = params.mounts.k_en + s[:, None] * (params.mounts.c_en + c)[None]  # (n, 4)
    return FrequencyResponse(
        f=f,
        c_semi=c,
        displacement=X,
        acceleration=(s**2)[:, None, None] * X[:, RIGID],
        mount_displacement=mount,
        mount_force=mount_impedance[:, :, None] * mount,
        step=step,
    )
