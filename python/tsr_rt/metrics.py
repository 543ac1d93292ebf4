"""Metrics of a closed-loop run, once: every figure that ``SimResult.summary``, the preset
comparison, the Monte Carlo campaign and the bench report is computed here.

Every function takes the per-sample arrays of a run (``SimResult`` fields: ``u`` (K, 4) =
[dl, tau_F], ``t`` (K,), the step times, ...), so the studies can apply them to states they
derive themselves (the Monte Carlo campaign judges settling against its own equilibrium).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from . import rotations

Arr = NDArray[np.float64]

SETTLE_TOL = 1e-2         # |x| below which the debris counts as settled
STANDING_WINDOW_S = 5.0   # standing thrust: max |tau_F| over the last 5 s of the run


def x_norm(sigma_e: ArrayLike, omega: ArrayLike) -> Arr:
    """|x| = |[sigma_e, omega]| per sample, from (K, 3) arrays."""
    se, w = np.asarray(sigma_e, dtype=float), np.asarray(omega, dtype=float)
    return np.sqrt((se ** 2).sum(1) + (w ** 2).sum(1))


def settling_time(t: ArrayLike, xn: ArrayLike, tol: float = SETTLE_TOL) -> float:
    """First sample time after which |x| (``xn``) stays below ``tol``; nan if it never does
    (still above at the last sample)."""
    t, xn = np.asarray(t, dtype=float), np.asarray(xn, dtype=float)
    bad = np.nonzero(xn >= tol)[0]
    if bad.size == 0:
        return float(t[0])
    k = bad[-1] + 1
    return float(t[k]) if k < t.size else float("nan")


def impulse(u: ArrayLike, dT: float) -> float:
    """Thruster impulse, the integral of ||tau_F||_1 dt with tau_F held over each sample [N m s]."""
    return float(np.abs(np.asarray(u)[:, 1:]).sum() * dT)


def peak_thrust(u: ArrayLike) -> float:
    """max over the run and the axes of |tau_F| [N m]."""
    return float(np.abs(np.asarray(u)[:, 1:]).max())


def final_thrust(u: ArrayLike) -> float:
    """max over the axes of |tau_F| at the last sample [N m]."""
    return float(np.abs(np.asarray(u)[-1, 1:]).max())


def final_dl(u: ArrayLike) -> float:
    """Delta-l applied at the last sample [m]."""
    return float(np.asarray(u)[-1, 0])


def standing_thrust(u: ArrayLike, dT: float, window: float = STANDING_WINDOW_S) -> float:
    """max |tau_F| (over the axes) over the last ``window`` seconds: the thrust still spent at
    the end of the run [N m]."""
    n_end = max(1, int(round(window / dT)))
    return float(np.abs(np.asarray(u)[-n_end:, 1:]).max())


def max_dl_step(u: ArrayLike) -> float:
    """max_n |dl(n) - dl(n-1)| with dl(-1) = 0 (the controller starts from the previous
    control 0) [m]."""
    dl = np.asarray(u)[:, 0]
    return float(np.abs(np.diff(np.concatenate([[0.0], dl]))).max())


def peak_tm_speed(u: ArrayLike, dT: float) -> float:
    """The tethered-manipulator speed the run demanded, max_dl_step / dT [m/s]."""
    return max_dl_step(u) / dT


def final_tension_torque(tension_torque: ArrayLike) -> float:
    """|tau_T| at the last sample [N m]."""
    return float(np.linalg.norm(np.asarray(tension_torque)[-1]))


def final_residual_torque(tension_torque: ArrayLike, u: ArrayLike) -> float:
    """|tau_T + tau_F| at the last sample: the torque the thrusters leave uncancelled [N m]."""
    return float(np.linalg.norm(np.asarray(tension_torque)[-1] + np.asarray(u)[-1, 1:]))


def count(flags: ArrayLike) -> int:
    """Samples where ``flags`` is nonzero (nonzero controller status, slack tether)."""
    return int(np.count_nonzero(flags))


def step_times_us(prepare_time: ArrayLike, feedback_time: ArrayLike, p99: bool = False) -> dict[str, float]:
    """``worst_step_time_us`` and ``median_step_time_us`` (and ``p99_step_time_us``) of the
    C++ prepare + feedback time of one step [us]."""
    step = np.asarray(prepare_time, dtype=float) + np.asarray(feedback_time, dtype=float)
    out = {"worst_step_time_us": float(step.max() * 1e6), "median_step_time_us": float(np.median(step) * 1e6)}
    if p99:
        out["p99_step_time_us"] = float(np.percentile(step, 99) * 1e6)
    return out


def swing_deg(sigma: ArrayLike, arm: ArrayLike, T: ArrayLike) -> Arr:
    """Per sample, the angle between the lever arm BN0 (body) and the tension line R(sigma) T:
    0 on the equilibrium circle (Eq. 3) [deg]. ``sigma`` (K, 3) MRP LVLH -> body, ``arm`` (3,)
    [m], ``T`` (3,) or (K, 3) LVLH [N]."""
    sigma = np.asarray(sigma, dtype=float)
    Tb = rotations.rotate_rows(sigma, np.broadcast_to(np.asarray(T, dtype=float), sigma.shape))
    b = np.asarray(arm, dtype=float)
    c = Tb @ b / (np.linalg.norm(Tb, axis=1) * np.linalg.norm(b))
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def momentum_along_tension(sigma: ArrayLike, omega: ArrayLike, J: ArrayLike, T: ArrayLike) -> Arr:
    """Per sample, the debris' angular momentum about its centre of mass along the tension
    line, (J omega) . R(sigma) T / |T| [N m s]: the tension can change every other component,
    not this one. Shapes as :func:`swing_deg`, ``omega`` (K, 3) [rad/s], ``J`` (3, 3) [kg m^2]."""
    sigma = np.asarray(sigma, dtype=float)
    Tb = rotations.rotate_rows(sigma, np.broadcast_to(np.asarray(T, dtype=float), sigma.shape))
    h = np.asarray(omega, dtype=float) @ np.asarray(J, dtype=float).T
    return (h * Tb).sum(1) / np.linalg.norm(Tb, axis=1)
