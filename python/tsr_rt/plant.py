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
        self.J = np.array(s.J).tolist()
        self.Jinv = np.linalg.inv(s.J).tolist()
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
        """d/dt [sigma, omega]. Scalar arithmetic: numpy call overhead dominates at this size."""
        s1, s2, s3, w1, w2, w3 = (float(v) for v in y)
        ss = s1 * s1 + s2 * s2 + s3 * s3
        d = (1.0 + ss) ** 2
        a, b = 4.0 * (1.0 - ss) / d, 8.0 / d
        t1, t2, t3 = (float(v) for v in T)
        # R(sigma) T = T - a (sigma x T) + b sigma x (sigma x T)
        c1, c2, c3 = s2 * t3 - s3 * t2, s3 * t1 - s1 * t3, s1 * t2 - s2 * t1
        e1, e2, e3 = s2 * c3 - s3 * c2, s3 * c1 - s1 * c3, s1 * c2 - s2 * c1
        r1, r2, r3 = t1 - a * c1 + b * e1, t2 - a * c2 + b * e2, t3 - a * c3 + b * e3
        dl = float(u[0])
        l1, l2, l3 = (float(v) for v in self.arm0 + dl * self.axis)
        J = self.J
        h1 = J[0][0] * w1 + J[0][1] * w2 + J[0][2] * w3
        h2 = J[1][0] * w1 + J[1][1] * w2 + J[1][2] * w3
        h3 = J[2][0] * w1 + J[2][1] * w2 + J[2][2] * w3
        m1 = l2 * r3 - l3 * r2 + float(u[1]) - (w2 * h3 - w3 * h2)
        m2 = l3 * r1 - l1 * r3 + float(u[2]) - (w3 * h1 - w1 * h3)
        m3 = l1 * r2 - l2 * r1 + float(u[3]) - (w1 * h2 - w2 * h1)
        Ji = self.Jinv
        sw = s1 * w1 + s2 * w2 + s3 * w3
        q = 1.0 - ss
        return np.array([
            0.25 * (q * w1 + 2.0 * (s2 * w3 - s3 * w2) + 2.0 * s1 * sw),
            0.25 * (q * w2 + 2.0 * (s3 * w1 - s1 * w3) + 2.0 * s2 * sw),
            0.25 * (q * w3 + 2.0 * (s1 * w2 - s2 * w1) + 2.0 * s3 * sw),
            Ji[0][0] * m1 + Ji[0][1] * m2 + Ji[0][2] * m3,
            Ji[1][0] * m1 + Ji[1][1] * m2 + Ji[1][2] * m3,
            Ji[2][0] * m1 + Ji[2][1] * m2 + Ji[2][2] * m3,
        ])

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
