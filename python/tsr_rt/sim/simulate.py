"""Closed-loop simulation of the controller on the independently integrated plant."""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from types import ModuleType
from typing import Any, Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _core, metrics, rotations
from ..controller import Controller
from ..equilibria import tension_tracker
from ..geometry import lever_arm, tm_axis
from ..metrics import SETTLE_TOL
from ..scenario import Scenario
from .plant import Plant
from ..tension_profile import TensionProfile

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

PLANTS = ("cpp", "numpy")


def make_plant(ps: Scenario, substeps: int, plant: str = "cpp", core: ModuleType = _core) -> "_core.Plant | Plant":
    """The simulated debris of scenario ``ps`` with ``substeps`` RK4 substeps a sample:
    ``"cpp"`` the C++ plant (``tsr_rt._core.Plant``, the default), ``"numpy"`` the numpy
    reference (:class:`tsr_rt.sim.plant.Plant`). Both have ``advance(sigma, omega, u, T)`` and
    ``switches``. ``core``: the compiled module whose C++ plant it is (float64 either way;
    the batch loop takes the plant of its controller's module)."""
    if plant == "numpy":
        return Plant(ps, substeps)
    if plant != "cpp":
        raise ValueError(f"plant must be one of {PLANTS}, got {plant!r}")
    if not (isinstance(substeps, (int, np.integer)) and substeps >= 1):
        raise ValueError(f"plant_substeps must be an integer >= 1, got {substeps!r}")
    return core.Plant(np.asarray(ps.J, dtype=float), np.asarray(ps.C, dtype=float), float(ps.alpha),
                       float(ps.beta), float(ps.l0), np.asarray(ps.T, dtype=float), float(ps.dT), int(substeps))


def simulate(scenario: Scenario, duration: float = 200.0, sigma0: ArrayLike | None = None,
             omega0: ArrayLike | None = None, *, controller: Controller | None = None,
             plant_substeps: int = 20, plant_scenario: Scenario | None = None,
             measurement: Measurement | None = None, plant: str = "cpp", record_prediction: bool = False,
             on_step: Callable[[int], None] | None = None,
             progress: Callable[[int], None] | None = None, precision: str | None = None) -> SimResult:
    """Run the closed loop for ``duration`` seconds from sigma0 and omega0 [rad/s] (default:
    the scenario's ``sigma0`` and ``omega0``, which are 0, LVLH-aligned at rest, unless set),
    previous control 0. ``controller`` may be any object with
    ``step(sigma, omega[, tension=T]) -> (u, info)`` (e.g. a baseline); default:
    tsr_rt.Controller on ``scenario``.

    The plant integrates ``plant_scenario`` (default: ``scenario``; give a perturbed one for
    model error: the controller keeps the nominal ``scenario``). Its tension follows
    ``plant_scenario.tension_profile`` (tsr_rt.tension_profile): T(t) is sampled at the start of each
    plant substep (``plant_substeps`` per sample) and held over that substep. ``plant``:
    ``"cpp"`` (default) the C++ plant, ``"numpy"`` the numpy reference (:func:`make_plant`).

    Each step the controller gets the measurement: the true sigma, omega and T(t_k), passed
    through ``measurement(k, t_k, sigma, omega, T) -> (sigma, omega, T)`` when given (e.g.
    navigation noise; the plant keeps the truth). The tension is passed as
    ``step(..., tension=T)`` whenever the tension is not the scenario's constant T (a
    profile, a plant scenario or a measurement hook is given); otherwise ``step(sigma, omega)``.

    With a :class:`tsr_rt.Controller`, the C++ plant and no measurement hook, or one that gives
    its noise as arrays in advance (``noise_arrays(K, T)``, e.g. the Monte Carlo
    :class:`~tsr_rt.studies.montecarlo.draw.Navigation`), the whole run is one C++ call
    (``tsr_rt._core.closed_loop``: no Python per sample); otherwise the loop steps from Python.

    ``record_prediction``: keep ``controller.predicted_states()`` after each step
    (``SimResult.predicted``). ``on_step(k)``: called after step k. Either one takes the loop
    stepped from Python. ``progress(done)``: called with the samples done so far after each
    chunk of about 1 % of the run (progress bars); the batch loop then runs in those chunks,
    which give the same run as one call.

    ``precision``: the default controller's ("float64" or "float32", :class:`Controller`); the
    plant is float64 either way. Given with a ``controller``, it must be that one's.
    """
    s = scenario
    ps = s if plant_scenario is None else plant_scenario
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be > 0, got {duration}")
    if controller is None:
        ctrl = Controller(s, precision=precision or "float64")
    else:
        ctrl = controller
        if precision is not None and getattr(ctrl, "precision", None) != precision:
            raise ValueError(f"precision={precision!r} but the controller given computes in "
                             f"{getattr(ctrl, 'precision', 'an unknown precision')}")
    mod = ctrl._core if isinstance(ctrl, Controller) else _core
    pl = make_plant(ps, plant_substeps, plant, mod)
    profile = TensionProfile.of(ps)
    feed_tension = not profile.constant or plant_scenario is not None or measurement is not None
    sig = np.array(s.sigma0, dtype=float) if sigma0 is None else np.asarray(sigma0, dtype=float).copy()
    w = np.array(s.omega0, dtype=float) if omega0 is None else np.asarray(omega0, dtype=float).copy()
    if sig.shape != (3,) or w.shape != (3,) or not (np.all(np.isfinite(sig)) and np.all(np.isfinite(w))):
        raise ValueError("sigma0 and omega0 must be finite arrays of shape (3,)")
    sig = rotations.shortest(sig)
    K = int(round(duration / s.dT))
    n = int(plant_substeps)
    h = s.dT / n
    # The true tension at every plant substep (None: the plant's constant T) and at each sample.
    if profile.constant:
        T_sub, T_k = None, np.empty((K, 3))
        T_k[:] = np.asarray(ps.T, dtype=float)
    else:
        T_sub = profile.sample((np.arange(K)[:, None] * s.dT + h * np.arange(n)[None, :]).ravel())
        T_k = T_sub[::n].copy()
    batch = (isinstance(ctrl, Controller) and isinstance(pl, mod.Plant)
             and (measurement is None or hasattr(measurement, "noise_arrays"))
             and not record_prediction and on_step is None)
    if batch:
        rec = _run_batch(ctrl, pl, K, sig, w, T_sub, T_k, feed_tension, measurement, progress)
    else:
        rec = _run_per_sample(s, ctrl, pl, K, sig, w, T_sub, T_k, feed_tension, measurement,
                              record_prediction, on_step, progress)
    return _result(s, ps, rec, T_k, pl.switches)


def _run_batch(ctrl: Controller, pl: "_core.Plant", K: int, sig: Arr, w: Arr, T_sub: Arr | None, T_k: Arr,
               feed_tension: bool, measurement: Any, progress: Callable[[int], None] | None = None) -> dict[str, Arr]:
    """The closed loop in C++ calls, no Python per sample: one call, or with ``progress`` chunks
    of about 1 % of the run, each starting where the last ended (the controller and the plant
    carry their own state across); the noise of ``measurement`` drawn in advance."""
    sn = wn = None
    Tm = T_k if feed_tension else None
    if measurement is not None:
        sn, wn, Tm = measurement.noise_arrays(K, T_k)
    n = pl.substeps
    chunk = K if progress is None else max(1, -(-K // 100))
    parts: list[dict[str, Arr]] = []
    for a in range(0, K, chunk):
        b = min(K, a + chunk)
        part = (lambda arr, lo=a, hi=b: None if arr is None else arr[lo:hi])
        r = ctrl._core.closed_loop(ctrl._c, pl, b - a, sig, w, None if T_sub is None else T_sub[a * n:b * n],
                              part(Tm), part(sn), part(wn))
        if r["samples"] < b - a:  # as the per-sample path: the controller refuses a non-finite measurement
            raise ValueError(f"sigma, omega or tension must be finite (measurement at sample {a + r['samples']} is not)")
        parts.append(r)
        sig, w = r["end_state"][:3], r["end_state"][3:]
        if progress is not None:
            progress(b)
    if len(parts) == 1:
        return parts[0]
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0] if k not in ("samples", "end_state")}


def _run_per_sample(s: Scenario, ctrl: Any, pl: Any, K: int, sig: Arr, w: Arr, T_sub: Arr | None, T_k: Arr,
                    feed_tension: bool, measurement: Measurement | None, record_prediction: bool = False,
                    on_step: Callable[[int], None] | None = None,
                    progress: Callable[[int], None] | None = None) -> dict[str, Arr]:
    """The closed loop stepped from Python: any controller, any measurement hook, either plant."""
    # A controller without ``sigma_eq`` is recorded with the C++ controller's tension rule.
    tracker = None if hasattr(ctrl, "sigma_eq") else tension_tracker(s)
    n = pl.substeps if hasattr(pl, "substeps") else pl.n
    keys = ("sigma", "omega", "u", "prepare_time", "feedback_time", "status", "qp_iterations", "cost",
            "slack", "sigma_eq")
    rec: dict[str, list[Any]] = {k: [] for k in keys}
    pred: list[Arr] = []
    for k in range(K):
        tk = k * s.dT
        Tk = T_k[k]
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
        rec["sigma_eq"].append(eq_k)
        rec["u"].append(np.array(u, dtype=float))  # a copy: never alias a buffer of the controller
        rec["slack"].append(bool(getattr(info, "slack", False)))
        rec["prepare_time"].append(info.prepare_time)
        rec["feedback_time"].append(info.feedback_time)
        rec["status"].append(info.status)
        rec["qp_iterations"].append(info.qp_iterations)
        rec["cost"].append(info.cost)
        if record_prediction:
            xp = ctrl.predicted_states()
            pred.append(np.full((s.N + 1, 6), np.nan) if xp is None else np.asarray(xp, float))
        sig, w = pl.advance(sig, w, u, None if T_sub is None else T_sub[k * n:(k + 1) * n])
        if on_step is not None:
            on_step(k)
        if progress is not None and ((k + 1) % max(1, -(-K // 100)) == 0 or k + 1 == K):
            progress(k + 1)
    shapes = {"sigma": 3, "omega": 3, "u": 4, "sigma_eq": 3}
    out = {k: (np.array(v, dtype=float).reshape(-1, shapes[k]) if k in shapes else np.array(v))
           for k, v in rec.items()}
    if record_prediction:
        out["predicted"] = np.array(pred).reshape(-1, s.N + 1, 6)
    return out


def _result(s: Scenario, ps: Scenario, rec: dict[str, Arr], T_k: Arr, switches: int) -> SimResult:
    """SimResult of a recorded run, with the per-sample derived quantities (vectorised)."""
    sigma, U, seq_t = rec["sigma"], rec["u"], rec["sigma_eq"]
    K = sigma.shape[0]
    arm = lever_arm(ps.C, ps.alpha, ps.beta, ps.l0)[None, :] + U[:, :1] * tm_axis(ps.alpha, ps.beta)[None, :]
    return SimResult(
        t=np.arange(K) * s.dT,
        sigma=sigma,
        omega=rec["omega"],
        sigma_e=rotations.relative_rows(sigma, seq_t),
        euler_deg=np.degrees(rotations.to_euler123_rows(sigma)),
        u=U,
        tension_torque=np.cross(arm, rotations.rotate_rows(sigma, T_k)),
        prepare_time=np.asarray(rec["prepare_time"], dtype=float),
        feedback_time=np.asarray(rec["feedback_time"], dtype=float),
        status=np.asarray(rec["status"], dtype=int),
        qp_iterations=np.asarray(rec["qp_iterations"], dtype=int),
        cost=np.asarray(rec["cost"], dtype=float),
        sigma_eq=np.asarray(s.equilibrium_mrp()),
        dT=float(s.dT),
        shadow_switches=int(switches),
        tension=T_k,
        slack=np.asarray(rec["slack"], dtype=bool),
        sigma_eq_t=seq_t,
        predicted=rec.get("predicted"),
    )
