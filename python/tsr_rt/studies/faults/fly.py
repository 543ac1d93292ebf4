"""One closed loop with a fault (or none): the Monte Carlo case's plant, initial state and
navigation noise, stepped from Python on the C++ plant so that the fault can reach the plant,
the measurements and the controller at the samples it strikes.

What each fault does, and what the caller (the FDIR this loop stands for) does about it:

- thruster_lost / thruster_derated: from the onset the plant gets 0 (or the derated share of
  the bounds) on that axis; ``detection`` samples later the controller is told (set_bounds).
- tm_stuck: the TM holds the length it had at the onset for ``length`` samples; the
  controller is told after ``detection`` samples (lower = upper = that length), and the
  bounds are given back when it frees.
- nav_outage: no navigation for ``length`` samples (step_predicted).
- tension_dropout: no tension measurement for ``length`` samples (the last one is kept).
- slack: the tether slack (T = 0 in the plant and the sensor) for ``length`` samples.
- snap: T = 0 from the onset on, for good.
- reset_restore / reset_cold: the processor resets before the onset sample, and a new
  controller takes the last snapshot (taken after every sample) or starts cold from the last
  applied TM length.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ... import rotations
from ...controller import Controller
from ...scenario import Scenario
from ...sim.simulate import make_plant
from ..montecarlo.draw import Navigation, Perturbations
from .schedule import Fault


def fly(scen: Scenario, case: dict[str, Any], pert: Perturbations, fault: Fault | None, duration: float,
        plant_substeps: int) -> dict[str, np.ndarray]:
    """The closed loop of ``case`` (montecarlo.draw.draw_case's) with ``fault`` (None: none).
    Returns per sample: sigma, omega (true), u (the controller's), u_plant (what the
    actuators gave), status, sigma_eq (the controller's)."""
    dT = scen.dT
    K = int(round(duration / dT))
    ctrl = Controller(scen)
    plant = make_plant(case["plant"], plant_substeps)
    nav = Navigation(case["noise_seed"], pert)
    T_true = np.asarray(case["plant"].T, dtype=float)
    no_tension = np.zeros((plant_substeps, 3))
    sigma = rotations.shortest(np.asarray(case["sigma0"], dtype=float))
    omega = np.asarray(case["omega0"], dtype=float).copy()
    rec = {"sigma": np.empty((K, 3)), "omega": np.empty((K, 3)), "u": np.empty((K, 4)),
           "u_plant": np.empty((K, 4)), "status": np.empty(K, dtype=int), "sigma_eq": np.empty((K, 3))}
    kind = fault.kind if fault is not None else None
    lo0, hi0 = scen.u_min, scen.u_max
    snapshot: bytes | None = None
    dl_stuck = 0.0
    u = np.zeros(4)
    for k in range(K):
        on = fault is not None and fault.active(k)
        slack = on and kind in ("slack", "snap")
        sm, wm, Tm = nav(k, k * dT, sigma.copy(), omega.copy(), np.zeros(3) if slack else T_true.copy())
        if kind in ("reset_restore", "reset_cold") and k == fault.onset:
            ctrl = Controller(scen)
            if kind == "reset_restore":
                ctrl.restore(snapshot)
            else:
                ctrl.reset(np.array([u[0], 0.0, 0.0, 0.0]))
        if kind == "tm_stuck" and k == fault.onset:
            dl_stuck = float(u[0])
        told = fault is not None and k == fault.onset + fault.detection
        if told and kind in ("thruster_lost", "thruster_derated"):
            lo, hi = lo0.copy(), hi0.copy()
            lo[1 + fault.axis] *= fault.factor
            hi[1 + fault.axis] *= fault.factor
            ctrl.set_bounds(lo, hi)
        if told and kind == "tm_stuck" and fault.detection < fault.length:  # seen stuck before it frees
            lo, hi = lo0.copy(), hi0.copy()
            lo[0] = hi[0] = dl_stuck
            ctrl.set_bounds(lo, hi)
        if (kind == "tm_stuck" and fault.detection < fault.length
                and k == fault.onset + fault.length + fault.detection):
            ctrl.set_bounds(lo0, hi0)  # seen free again
        if on and kind == "nav_outage":
            u, info = ctrl.step_predicted()
        elif on and kind == "tension_dropout":
            u, info = ctrl.step(sm, wm)
        else:
            u, info = ctrl.step(sm, wm, tension=Tm)
        if kind == "reset_restore":
            snapshot = ctrl.snapshot()
        up = np.array(u, dtype=float)
        if on and kind in ("thruster_lost", "thruster_derated"):
            a = 1 + fault.axis
            up[a] = min(max(up[a], fault.factor * lo0[a]), fault.factor * hi0[a])
        if on and kind == "tm_stuck":
            up[0] = dl_stuck
        rec["sigma"][k], rec["omega"][k], rec["u"][k], rec["u_plant"][k] = sigma, omega, u, up
        rec["status"][k], rec["sigma_eq"][k] = info.status, ctrl.sigma_eq
        sigma, omega = plant.advance(sigma, omega, up, no_tension if slack else None)
    return rec
