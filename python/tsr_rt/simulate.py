"""Closed-loop simulation of the controller on the independently integrated plant."""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import mrp
from .controller import Controller
from .plant import Plant
from .scenario import Scenario

Arr = NDArray[np.float64]
SETTLE_TOL = 1e-2  # |x| below which the debris counts as settled


@dataclass
class SimResult:
    """Arrays over the K control samples (t[k] is the sample time, u[k] applied after it)."""

    t: Arr              # (K,) [s]
    sigma: Arr          # (K, 3) MRP LVLH -> body
    omega: Arr          # (K, 3) [rad/s]
    sigma_e: Arr        # (K, 3) error MRP (Eq. 4), |sigma_e| <= 1
    euler_deg: Arr      # (K, 3) Euler 1-2-3 [deg]
    u: Arr              # (K, 4) [dl, tau_x, tau_y, tau_z]
    tension_torque: Arr  # (K, 3) Eq. 1 at the sample, with the applied dl [N m]
    prepare_time: Arr   # (K,) [s]
    feedback_time: Arr  # (K,) [s]
    status: Arr         # (K,) int
    qp_iterations: Arr  # (K,) int
    cost: Arr           # (K,)
    sigma_eq: Arr       # (3,)
    dT: float
    shadow_switches: int

    @property
    def x_norm(self) -> Arr:
        """|[sigma_e, omega]| per sample."""
        return np.sqrt((self.sigma_e ** 2).sum(1) + (self.omega ** 2).sum(1))

    def settling_time(self, tol: float = SETTLE_TOL) -> float:
        """First time after which |x| stays below tol (nan if it never does)."""
        bad = np.nonzero(self.x_norm >= tol)[0]
        if bad.size == 0:
            return float(self.t[0])
        k = bad[-1] + 1
        return float(self.t[k]) if k < self.t.size else float("nan")

    def summary(self) -> dict[str, float]:
        """Headline figures of the run."""
        step_time = self.prepare_time + self.feedback_time
        return {
            "settling_time_s": self.settling_time(),
            "peak_thrust_Nm": float(np.abs(self.u[:, 1:]).max()),
            "final_dl_m": float(self.u[-1, 0]),
            "final_thrust_Nm": float(np.abs(self.u[-1, 1:]).max()),
            "final_tension_torque_Nm": float(np.linalg.norm(self.tension_torque[-1])),
            "final_residual_torque_Nm": float(np.linalg.norm(self.tension_torque[-1] + self.u[-1, 1:])),
            "final_x_norm": float(self.x_norm[-1]),
            "worst_step_time_us": float(step_time.max() * 1e6),
            "median_step_time_us": float(np.median(step_time) * 1e6),
            "nonzero_status_steps": int(np.count_nonzero(self.status)),
            "shadow_switches": int(self.shadow_switches),
        }

    def save(self, path: str | Path) -> None:
        """Write all arrays to a .npz file."""
        np.savez(path, **{f.name: getattr(self, f.name) for f in fields(self)})

    @classmethod
    def load(cls, path: str | Path) -> "SimResult":
        with np.load(path) as d:
            kw = {f.name: d[f.name] for f in fields(cls)}
        kw["dT"] = float(kw["dT"])
        kw["shadow_switches"] = int(kw["shadow_switches"])
        return cls(**kw)


def simulate(scenario: Scenario, duration: float = 200.0, sigma0: ArrayLike | None = None,
             omega0: ArrayLike | None = None, *, controller: Controller | None = None,
             plant_substeps: int = 20) -> SimResult:
    """Run the closed loop for ``duration`` seconds from sigma0 (default 0: LVLH-aligned) and
    omega0 (default 0), previous control 0. ``controller`` may be any object with
    ``step(sigma, omega) -> (u, info)`` (e.g. a baseline); default: tsr_rt.Controller."""
    s = scenario
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be > 0, got {duration}")
    ctrl = controller if controller is not None else Controller(s)
    plant = Plant(s, plant_substeps)
    sig = np.zeros(3) if sigma0 is None else np.asarray(sigma0, dtype=float).copy()
    w = np.zeros(3) if omega0 is None else np.asarray(omega0, dtype=float).copy()
    if sig.shape != (3,) or w.shape != (3,) or not (np.all(np.isfinite(sig)) and np.all(np.isfinite(w))):
        raise ValueError("sigma0 and omega0 must be finite arrays of shape (3,)")
    sig = mrp.shortest(sig)
    seq = s.equilibrium_mrp()
    K = int(round(duration / s.dT))
    rec = {k: [] for k in ("sigma", "omega", "sigma_e", "u", "tt", "tp", "tf", "st", "it", "cost")}
    for _ in range(K):
        u, info = ctrl.step(sig, w)
        rec["sigma"].append(sig)
        rec["omega"].append(w)
        rec["sigma_e"].append(mrp.shortest(mrp.relative(sig, seq)))
        rec["u"].append(u)
        rec["tt"].append(plant.tension_torque(sig, u[0]))
        rec["tp"].append(info.prepare_time)
        rec["tf"].append(info.feedback_time)
        rec["st"].append(info.status)
        rec["it"].append(info.qp_iterations)
        rec["cost"].append(info.cost)
        sig, w = plant.advance(sig, w, u)
    sigma = np.array(rec["sigma"])
    return SimResult(
        t=np.arange(K) * s.dT,
        sigma=sigma,
        omega=np.array(rec["omega"]),
        sigma_e=np.array(rec["sigma_e"]),
        euler_deg=np.degrees(np.array([mrp.to_euler123(x) for x in sigma])),
        u=np.array(rec["u"]),
        tension_torque=np.array(rec["tt"]),
        prepare_time=np.array(rec["tp"]),
        feedback_time=np.array(rec["tf"]),
        status=np.array(rec["st"], dtype=int),
        qp_iterations=np.array(rec["it"], dtype=int),
        cost=np.array(rec["cost"]),
        sigma_eq=np.asarray(seq),
        dT=float(s.dT),
        shadow_switches=plant.switches,
    )
