"""Undamped modal analysis of the vehicle model."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import COORDINATES, VehicleModel


@dataclass(frozen=True)
class Mode:
    frequency: float  #: undamped natural frequency, Hz
    dominant: str  #: coordinate holding the largest share of the modal kinetic energy
    share: float  #: that share, 0..1
    shape: np.ndarray  #: mass-normalised mode shape (10,)


def modes(model: VehicleModel) -> list[Mode]:
    """Undamped modes of ``M q'' + K q = 0``, sorted by frequency."""
    # the generalized symmetric problem K phi = lam M phi by a Cholesky reduction M = L L^T (NumPy only, so
    # a run's parameter check does not import SciPy): L^-1 K L^-T y = lam y, phi = L^-T y, phi^T M phi = I
    L_inv = np.linalg.inv(np.linalg.cholesky(model.M))
    eigenvalues, reduced = np.linalg.eigh(L_inv @ model.K @ L_inv.T)
    shapes = L_inv.T @ reduced
    out = []
    for lam, phi in zip(eigenvalues, shapes.T):
        energy = np.diag(model.M) * phi**2
        i = int(np.argmax(energy))
        out.append(
            Mode(float(np.sqrt(max(lam, 0.0)) / (2 * np.pi)), COORDINATES[i], float(energy[i] / energy.sum()), phi)
        )
    return out
