"""Attitude equilibria of Eq. 3: the tether pulls through the debris CoM."""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core, rotations
from .geometry import lever_arm


class TetherGeometry(Protocol):
    """What an equilibrium depends on (a tsr_rt.Scenario has it; this module sits below
    tsr_rt.scenario, which imports it)."""

    C: ArrayLike
    alpha: float
    beta: float
    l0: float
    T: ArrayLike


class TensionRule(TetherGeometry, Protocol):
    """And what the controller's tension rule starts from."""

    slack_tension: float
    follow_tension: bool

    def equilibrium_mrp(self) -> NDArray[np.float64]: ...



def equilibrium(scenario: TetherGeometry, twist: float | None = None,
                reference: ArrayLike | None = None) -> NDArray[np.float64]:
    """Solve Eq. 3, BN0 x R(sigma_eq) T = 0, on its stable branch (BN0 along +R(sigma_eq) T).

    The solutions form a circle: any rotation about the tether line keeps Eq. 3. This returns
    the one reached from ``reference`` (an MRP, LVLH-aligned by default) by the smallest
    rotation, then turned by ``twist`` radians about the tether line. Returns an MRP with
    |sigma| <= 1. Raises ValueError when BN0 or T is zero.
    """
    s = scenario
    arm = lever_arm(s.C, s.alpha, s.beta, s.l0)
    T = np.asarray(s.T, dtype=float)
    return equilibrium_from(arm, T, twist=twist, reference=reference)


def equilibrium_from(arm: ArrayLike, T: ArrayLike, twist: float | None = None,
                     reference: ArrayLike | None = None) -> NDArray[np.float64]:
    """equilibrium() from the lever arm BN0 (body) and the tension T (LVLH) directly."""
    arm = np.asarray(arm, dtype=float)
    T = np.asarray(T, dtype=float)
    na, nt = np.linalg.norm(arm), np.linalg.norm(T)
    if not (np.all(np.isfinite(arm)) and np.all(np.isfinite(T))):
        raise ValueError("equilibrium: lever arm and tension must be finite")
    if na < 1e-12:
        raise ValueError("equilibrium: the lever arm BN0 is zero; every attitude is an equilibrium")
    if nt < 1e-12:
        raise ValueError("equilibrium: the tension T is zero; the equilibrium is undefined")
    ref = np.zeros(3) if reference is None else np.asarray(reference, dtype=float)
    # The computation lives in C++ (tsr_rt::equilibrium), which the controller also uses
    # when a new tension direction is measured.
    return np.array(_core.equilibrium(arm, T, ref, float(twist or 0.0)))


def residual_torque(scenario: TetherGeometry, sigma_eq: ArrayLike) -> NDArray[np.float64]:
    """Tension torque BN0 x R(sigma_eq) T at Delta-l = 0 (zero at an equilibrium)."""
    s = scenario
    return np.cross(lever_arm(s.C, s.alpha, s.beta, s.l0), rotations.dcm(sigma_eq) @ np.asarray(s.T, float))


def tension_tracker(scenario: TensionRule) -> "_core.TensionTracker":
    """The controller's tension rule (C++ TensionTracker) started on the scenario's T and
    equilibrium: ``update(T)`` returns the equilibrium a controller regulates to after that
    tension measurement (a new taut direction moves it, a slack tether holds it)."""
    s = scenario
    return _core.TensionTracker(lever_arm(s.C, s.alpha, s.beta, s.l0), np.asarray(s.T, dtype=float),
                                rotations.shortest(s.equilibrium_mrp()), s.slack_tension, s.follow_tension)
