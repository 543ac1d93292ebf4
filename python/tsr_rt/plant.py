"""The simulated debris: full attitude dynamics (Eq. 2) with its own fine RK4 integration.

Deliberately separate from the controller's model: it integrates sigma (LVLH -> body) and
omega, not the error state, with a finer step, and switches to the MRP shadow set itself.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import mrp
from .geometry import lever_arm, tm_axis
from .scenario import Scenario

Arr = NDArray[np.float64]


class Plant:
    """Rigid debris towed by the tether; u = [dl, tau_F] held over each step (ZOH)."""

    def __init__(self, scenario: Scenario, substeps_per_sample: int = 20) -> None:
        s = scenario
        self.J = np.array(s.J)
        self.Jinv = np.linalg.inv(self.J)
        self.arm0 = lever_arm(s.C, s.alpha, s.beta, s.l0)
        self.axis = tm_axis(s.alpha, s.beta)
        self.T = np.array(s.T, dtype=float)
        self.dT = s.dT
        self.n = int(substeps_per_sample)
        self.switches = 0  # shadow-set switches performed

    def tension_torque(self, sigma: ArrayLike, dl: float, T: ArrayLike | None = None) -> Arr:
        Tl = self.T if T is None else np.asarray(T, dtype=float)
        return np.cross(self.arm0 + dl * self.axis, mrp.dcm(sigma) @ Tl)

    def rates(self, y: Arr, u: Arr, T: Arr) -> Arr:
        sig, w = y[:3], y[3:]
        tau = self.tension_torque(sig, u[0], T) + u[1:]
        return np.concatenate([mrp.kinematics(sig) @ w, self.Jinv @ (tau - np.cross(w, self.J @ w))])

    def advance(self, sigma: ArrayLike, omega: ArrayLike, u: ArrayLike, T: ArrayLike | None = None,
                duration: float | None = None) -> tuple[Arr, Arr]:
        """Integrate over one sample (or ``duration``) with u held; returns (sigma, omega)."""
        Tl = self.T if T is None else np.asarray(T, dtype=float)
        u = np.asarray(u, dtype=float)
        y = np.concatenate([sigma, omega]).astype(float)
        h = (self.dT if duration is None else duration) / self.n
        for _ in range(self.n):
            k1 = self.rates(y, u, Tl)
            k2 = self.rates(y + 0.5 * h * k1, u, Tl)
            k3 = self.rates(y + 0.5 * h * k2, u, Tl)
            k4 = self.rates(y + h * k3, u, Tl)
            y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if y[:3] @ y[:3] > 1.0:
                y[:3] = mrp.shadow(y[:3])
                self.switches += 1
        return y[:3].copy(), y[3:].copy()
