"""Groundhook control of the semi-active engine mounts: the body side of each mount hooked to the ground.

Skyhook (built in) ties the engine to an inertial "sky"; groundhook is its dual on the other side of
the mount: an ideal damper ``c_ground`` between the body-side mount point and the inertial frame would
push the body with ``F_ideal = -c_ground zdot_body``. The real mount damper pushes the body with
``F = c_semi zdot_rel`` (zdot_rel = engine side minus body side, so a positive force lifts the body).
The mount can only dissipate, so it follows the ideal force where both have the same direction::

    zdot_body = zdot_engine - zdot_rel                          (m/s, body-side mount point, absolute)
    c_semi    = clip(-c_ground zdot_body / zdot_rel, c_min, c_max)   if zdot_body zdot_rel < 0
              = c_min                                                otherwise

It lowers the force the mounts transmit to the body when the body side moves (road-induced body
bounce and pitch), at the price of engine motion, the classic groundhook trade-off.
"""

from __future__ import annotations

import numpy as np

from shems_controller.laws import DampingLaw, Setting


class GroundhookLaw(DampingLaw):
    """Continuous groundhook on the body side of each mount (see the module docstring)."""

    name = "groundhook"
    SETTINGS = (
        Setting("c_ground", float, None, "damping of the ideal body-to-ground damper, N s/m (default: c_max)", 0.0),
    )
    # every operation broadcasts, so c_min, c_max and c_ground may be (N, 1) columns: stackable

    def setup(self) -> None:
        if self.c_ground is None:
            self.c_ground = self.c_max

    def damping_batch(self, z_rel: np.ndarray, zdot_rel: np.ndarray, zdot_engine: np.ndarray) -> np.ndarray:
        """c_semi (N, 4), N s/m, from the relative (m/s) and engine-side (m/s) velocities, each (N, 4)."""
        zdot_body = zdot_engine - zdot_rel
        agree = zdot_body * zdot_rel < 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            ideal = np.where(agree, -self.c_ground * zdot_body / np.where(agree, zdot_rel, 1.0), self.c_min)
        return np.clip(ideal, self.c_min, self.c_max)
