"""Plain Python model of the error dynamics and its RK4 step, written apart from the CasADi
definition (tsr_rt.baselines.model) so tests can check the generated C against an
independent path: the plant's right-hand side (tsr_rt.sim.plant.rates) in error coordinates."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import rotations
from .geometry import lever_arm, tm_axis
from .scenario import Scenario
from .sim.plant import rates

Arr = NDArray[np.float64]


def error_ode(x: ArrayLike, u: ArrayLike, s: Scenario, sigma_eq: ArrayLike | None = None,
              T: ArrayLike | None = None) -> Arr:
    """f(x, u) of Eq. 6 with omega_d = 0: x = [sigma_e, omega], u = [dl, tau_F]."""
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    seq = s.equilibrium_mrp() if sigma_eq is None else np.asarray(sigma_eq, dtype=float)
    Tl = s.T if T is None else np.asarray(T, dtype=float)
    # Eq. 4: R(sigma) = R(sigma_e) R(sigma_eq), so the plant's dynamics at sigma_e with the
    # tension R(sigma_eq) T in place of T (what the plant turns into the body frame).
    arm = lever_arm(s.C, s.alpha, s.beta, s.l0) + u[0] * tm_axis(s.alpha, s.beta)
    f = rates(s.J, np.linalg.inv(s.J), arm, u[1:])
    return np.array(f(*x, *(rotations.dcm(seq) @ Tl)))


def rk4_step(x: ArrayLike, u: ArrayLike, s: Scenario, sigma_eq: ArrayLike | None = None,
             T: ArrayLike | None = None) -> Arr:
    """x(n+1) of Eqs. 7-8: m RK4 substeps of dT/m with u held."""
    h = s.dT / s.m
    y = np.asarray(x, dtype=float).copy()
    for _ in range(s.m):
        k1 = h * error_ode(y, u, s, sigma_eq, T)
        k2 = h * error_ode(y + 0.5 * k1, u, s, sigma_eq, T)
        k3 = h * error_ode(y + 0.5 * k2, u, s, sigma_eq, T)
        k4 = h * error_ode(y + k3, u, s, sigma_eq, T)
        y = y + (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
    return y
