"""Closed-loop simulation of the controller on the independently integrated plant."""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import metrics, rotations
from ..controller import Controller
from ..equilibria import tension_tracker
from ..metrics import SETTLE_TOL
from ..scenario import Scenario
from .plant import Plant
from .tension import TensionProfile

Arr = NDArray[np.float64]


@dataclass
class SimResult:
    """Arrays over the K control samples (t[k] is the sample time, u[k] applied after it)."""

    t: Arr              # (K,) [s]
    sigma: Arr          # (K, 3) MRP LVLH -> body
    omega: Arr          # (K, 3) [rad/s]
    sigma_e: Arr        # (K, 3) error MRP (Eq. 4) w.r.t. sigma_eq_t, |sigma_e| <= 1
    euler_deg: Arr      # (K, 3) Euler 1-2-3 [deg]
    u: Arr              # (K, 4) [dl, tau_x, tau_y, tau_z]
    tension_torque: Arr  # (K, 3) Eq. 1 at the sample, with the applied dl [N m]
    prepare_time: Arr   # (K,) [s]
    feedback_time: Arr  # (K,) [s]
    status: Arr         # (K,) int
    qp_iterations: Arr  # (K,) int
    cost: Arr           # (K,)
    sigma_eq: Arr       # (3,) the scenario's equilibrium (where the run starts regulating to)
    dT: float
    shadow_switches: int
    tension: Arr        # (K, 3) true tension at the sample, LVLH [N] (what the plant feels)
    slack: Arr          # (K,) bool: the controller reported a slack tether (info.slack)
    sigma_eq_t: Arr     # (K, 3) the equilibrium the controller regulated to at each step
    # (K, N+1, 6) Controller.predicted_states() after each step, when simulate(...,
    # record_prediction=True); None otherwise.
    predicted: Arr | None = None

    @property
    def x_norm(self) -> Arr:
        """|[sigma_e, omega]| per sample."""
        return metrics.x_norm(self.sigma_e, self.omega)

    def settling_time(self, tol: float = SETTLE_TOL) -> float:
        """First time after which |x| stays below tol (nan if it never does)."""
        return metrics.settling_time(self.t, self.x_norm, tol)

    def summary(self) -> dict[str, float]:
        """Headline figures of the run (:mod:`tsr_rt.metrics`)."""
        return {
            "settling_time_s": self.settling_time(),
            "peak_thrust_Nm": metrics.peak_thrust(self.u),
            "final_dl_m": metrics.final_dl(self.u),
            "final_thrust_Nm": metrics.final_thrust(self.u),
            "final_tension_torque_Nm": metrics.final_tension_torque(self.tension_torque),
            "final_residual_torque_Nm": metrics.final_residual_torque(self.tension_torque, self.u),
            "final_x_norm": float(self.x_norm[-1]),
            **metrics.step_times_us(self.prepare_time, self.feedback_time),
            "nonzero_status_steps": metrics.count(self.status),
            "shadow_switches": int(self.shadow_switches),
            "slack_steps": metrics.count(self.slack),
        }

    def save(self, path: str | Path) -> None:
        """Write all arrays to a .npz file."""
        np.savez(path, **{f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None})

    @classmethod
    def load(cls, path: str | Path) -> "SimResult":
        with np.load(path) as d:
            kw = {f.name: d[f.name] for f in fields(cls) if f.name in d}
        kw["dT"] = float(kw["dT"])
        kw["shadow_switches"] = int(kw["shadow_switches"])
        K = kw["t"].shape[0]  # files written before the tension fields: constant-tension runs
        kw.setdefault("tension", np.full((K, 3), np.nan))
        kw.setdefault("slack", np.zeros(K, dtype=bool))
        kw.setdefault("sigma_eq_t", np.tile(kw["sigma_eq"], (K, 1)))
        return cls(**kw)


# measurement(k, t, sigma, omega, T) -> (sigma, omega, T) as the controller sees them.
Measurement = Callable[[int, float, Arr, Arr, Arr], tuple[ArrayLike, ArrayLike, ArrayLike]]


def simulate(scenario: Scenario, duration: float = 200.0, sigma0: ArrayLike | None = None,
             omega0: ArrayLike | None = None, *, controller: Controller | None = None,
             plant_substeps: int = 20, plant_scenario: Scenario | None = None,
             measurement: Measurement | None = None, record_prediction: bool = False,
             on_step: Callable[[int], None] | None = None) -> SimResult:
    """Run the closed loop for ``duration`` seconds from sigma0 and omega0 [rad/s] (default:
    the scenario's ``sigma0`` and ``omega0``, which are 0, LVLH-aligned at rest, unless set),
    previous control 0. ``controller`` may be any object with
    ``step(sigma, omega[, tension=T]) -> (u, info)`` (e.g. a baseline); default:
    tsr_rt.Controller on ``scenario``.

    The plant integrates ``plant_scenario`` (default: ``scenario``; give a perturbed one for
    model error: the controller keeps the nominal ``scenario``). Its tension follows
    ``plant_scenario.tension_profile`` (tsr_rt.sim.tension): T(t) is sampled at the start of each
    plant substep (``plant_substeps`` per sample) and held over that substep.

    Each step the controller gets the measurement: the true sigma, omega and T(t_k), passed
    through ``measurement(k, t_k, sigma, omega, T) -> (sigma, omega, T)`` when given (e.g.
    navigation noise; the plant keeps the truth). The tension is passed as
    ``step(..., tension=T)`` whenever the tension is not the scenario's constant T (a
    profile, a plant scenario or a measurement hook is given); otherwise ``step(sigma, omega)``.

    ``record_prediction``: keep ``controller.predicted_states()`` after each step
    (``SimResult.predicted``). ``on_step(k)``: called after step k (progress bars).
    """
    s = scenario
    ps = s if plant_scenario is None else plant_scenario
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be > 0, got {duration}")
    ctrl = controller if controller is not None else Controller(s)
    plant = Plant(ps, plant_substeps)
    profile = TensionProfile.of(ps)
    feed_tension = not profile.constant or plant_scenario is not None or measurement is not None
    sig = np.array(s.sigma0, dtype=float) if sigma0 is None else np.asarray(sigma0, dtype=float).copy()
    w = np.array(s.omega0, dtype=float) if omega0 is None else np.asarray(omega0, dtype=float).copy()
    if sig.shape != (3,) or w.shape != (3,) or not (np.all(np.isfinite(sig)) and np.all(np.isfinite(w))):
        raise ValueError("sigma0 and omega0 must be finite arrays of shape (3,)")
    sig = rotations.shortest(sig)
    seq = s.equilibrium_mrp()
    # A controller without ``sigma_eq`` is recorded with the C++ controller's tension rule.
    tracker = None if hasattr(ctrl, "sigma_eq") else tension_tracker(s)
    K = int(round(duration / s.dT))
    n = plant.n
    h = s.dT / n
    T_const = np.array(ps.T, dtype=float)
    rec = {k: [] for k in ("sigma", "omega", "u", "tp", "tf", "st", "it", "cost", "T", "slack", "seq", "pred")}
    for k in range(K):
        tk = k * s.dT
        if profile.constant:
            T_sub = T_const
            Tk = T_const
        else:
            T_sub = profile.sample(tk + h * np.arange(n))
            Tk = T_sub[0]
        if measurement is not None:
            sm, wm, Tm = measurement(k, tk, sig.copy(), w.copy(), Tk.copy())
        else:
            sm, wm, Tm = sig, w, Tk
        if feed_tension:
            u, info = ctrl.step(sm, wm, tension=Tm)
        else:
            u, info = ctrl.step(sm, wm)
        eq_k = np.array(ctrl.sigma_eq) if tracker is None else np.array(tracker.update(np.asarray(Tm, float)))
        rec["sigma"].append(sig)
        rec["omega"].append(w)
        rec["seq"].append(eq_k)
        rec["u"].append(np.array(u, dtype=float))  # a copy: never alias a buffer of the controller
        rec["T"].append(np.array(Tk))
        rec["slack"].append(bool(getattr(info, "slack", False)))
        rec["tp"].append(info.prepare_time)
        rec["tf"].append(info.feedback_time)
        rec["st"].append(info.status)
        rec["it"].append(info.qp_iterations)
        rec["cost"].append(info.cost)
        if record_prediction:
            xp = ctrl.predicted_states()
            rec["pred"].append(np.full((s.N + 1, 6), np.nan) if xp is None else np.asarray(xp, float))
        sig, w = plant.advance(sig, w, u, T_sub)
        if on_step is not None:
            on_step(k)
    sigma = np.array(rec["sigma"]).reshape(-1, 3)
    U = np.array(rec["u"]).reshape(-1, 4)
    Tr = np.array(rec["T"]).reshape(-1, 3)
    seq_t = np.array(rec["seq"]).reshape(-1, 3)
    # Per-sample derived quantities, vectorised over the run (np.cross per step is slow).
    sigma_e = rotations.relative_rows(sigma, seq_t)
    arm = plant.arm0[None, :] + U[:, :1] * plant.axis[None, :]
    tension_torque = np.cross(arm, rotations.rotate_rows(sigma, Tr))
    return SimResult(
        t=np.arange(K) * s.dT,
        sigma=sigma,
        omega=np.array(rec["omega"]).reshape(-1, 3),
        sigma_e=sigma_e,
        euler_deg=np.degrees(np.array([rotations.to_euler123(x) for x in sigma])).reshape(-1, 3),
        u=U,
        tension_torque=tension_torque,
        prepare_time=np.array(rec["tp"]),
        feedback_time=np.array(rec["tf"]),
        status=np.array(rec["st"], dtype=int),
        qp_iterations=np.array(rec["it"], dtype=int),
        cost=np.array(rec["cost"]),
        sigma_eq=np.asarray(seq),
        dT=float(s.dT),
        shadow_switches=plant.switches,
        tension=Tr,
        slack=np.array(rec["slack"], dtype=bool),
        sigma_eq_t=seq_t,
        predicted=np.array(rec["pred"]).reshape(-1, s.N + 1, 6) if record_prediction else None,
    )
