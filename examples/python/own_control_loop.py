"""Your own control loop: tsr_rt.Controller in a 10 Hz loop on a plant written here.

The plant is the rigid debris of the paper (Euler's equations, MRP kinematics, the tension
torque of the tethered manipulator) integrated with RK4; nothing of tsr_rt's simulator is
used. Each period: measure, ``step`` (feedback, then prepare for the next period), apply u.

    python examples/python/own_control_loop.py [--duration 200]
"""

from __future__ import annotations

import argparse

import numpy as np

import tsr_rt
from tsr_rt import rotations


def make_plant(s: tsr_rt.Scenario):
    """dx/dt of x = [sigma, omega] under u = [dl, tau_F] for the scenario's debris."""
    J = np.array(s.J)
    Jinv = np.linalg.inv(J)
    axis = np.array([np.cos(s.beta) * np.sin(s.alpha), np.cos(s.beta) * np.cos(s.alpha), np.sin(s.beta)])
    arm0 = np.array(s.C) + s.l0 * axis  # BN0: from the centre of mass to the tether attachment
    T = np.array(s.T)

    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        sig, w = x[:3], x[3:]
        tension_torque = np.cross(arm0 + u[0] * axis, rotations.dcm(sig) @ T)
        wdot = Jinv @ (tension_torque + u[1:] - np.cross(w, J @ w))
        return np.concatenate([rotations.kinematics(sig) @ w, wdot])

    return f


def rk4(f, x: np.ndarray, u: np.ndarray, h: float, n: int) -> np.ndarray:
    for _ in range(n):
        k1 = f(x, u)
        k2 = f(x + h / 2 * k1, u)
        k3 = f(x + h / 2 * k2, u)
        k4 = f(x + h * k3, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[:3] = rotations.shortest(x[:3])
    return x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=200.0, help="simulated time [s]")
    a = ap.parse_args()
    s = tsr_rt.Scenario.paper()
    ctrl = tsr_rt.Controller(s)
    f = make_plant(s)
    x = np.zeros(6)  # at rest, aligned with LVLH
    settled_at = None
    for k in range(int(round(a.duration / s.dT))):
        u, info = ctrl.step(sigma=x[:3], omega=x[3:])
        err = np.linalg.norm(info.x)
        if err < 1e-2 and settled_at is None:
            settled_at = k * s.dT
        elif err >= 1e-2:
            settled_at = None
        x = rk4(f, x, u, s.dT / 10, 10)
    print(f"final |x| = {np.linalg.norm(ctrl.error_state(x[:3], x[3:])):.2e}, final dl = {u[0]:.4f} m, "
          f"settled (|x| < 1e-2 for good) at {settled_at if settled_at is not None else 'never'} s")


if __name__ == "__main__":
    main()
