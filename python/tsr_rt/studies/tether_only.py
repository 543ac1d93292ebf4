"""What the tether alone can and cannot do: ``python -m tsr_rt.studies.tether_only [--out DIR]``.

``Scenario.tether_only()`` turns the thrusters off (tau_F = 0 at every sample) and damps with
the TM length dl alone. Three runs on the C++ plant, each ``--duration`` seconds (default 600):

* a swing of 10 deg, and one of 20 deg, of the lever arm about the tension line, from rest: the
  tension torque (BN0 + dl a) x R T lies in the swing plane, so dl can damp the swing;
* a spin of 1 deg/s about the tension line, from the equilibrium: the tension gives no torque
  about its own line, so the angular momentum along it is conserved and the spin stays.

It prints the swing's periods at the equilibrium (swing_periods), the swing (metrics.swing_deg) over time, when it falls below 1 deg for good, the
thrust used, and the momentum along the tension line (metrics.momentum_along_tension) at the
start and the end; with ``--out`` it writes ``tether_only.png`` and ``tether_only.json``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _core, metrics, rotations
from ..core_params import param_vector
from ..geometry import lever_arm
from ..outputs import write_json
from ..scenario import Scenario
from ..sim import simulate
from ..sim.simulate import SimResult

Arr = NDArray[np.float64]

SWING_TOL_DEG = 1.0  # "damped": the swing stays below this


def _turn(axis: Arr, angle: float) -> Arr:
    """The DCM of the active rotation by ``angle`` [rad] about the unit ``axis``."""
    K = rotations.skew(axis)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def swing_start(s: Scenario, deg: float) -> Arr:
    """sigma0: the equilibrium turned by ``deg`` about a body axis normal to the lever arm
    (the one in the plane of the arm and the body z axis), at rest."""
    b = lever_arm(s.C, s.alpha, s.beta, s.l0)
    b = b / np.linalg.norm(b)
    n = np.cross(b, [0.0, 0.0, 1.0])
    n /= np.linalg.norm(n)
    R = _turn(n, np.radians(deg)).T @ rotations.dcm(s.equilibrium_mrp())
    return rotations.from_dcm(R)


def spin_start(s: Scenario, deg_s: float) -> tuple[Arr, Arr]:
    """(sigma0, omega0): at the equilibrium, spinning at ``deg_s`` [deg/s] about the tension line."""
    b = lever_arm(s.C, s.alpha, s.beta, s.l0)
    return np.asarray(s.equilibrium_mrp(), dtype=float), np.radians(deg_s) * b / np.linalg.norm(b)


def swing_periods(s: Scenario) -> list[float]:
    """The periods [s] of the oscillatory modes of the model linearised at the equilibrium
    (x = 0, u = 0; one sample's Jacobian, its eigenvalues' angles over dT), one per pair: the
    swing of the lever arm about the tension line, in two planes."""
    _, A, _ = _core.step_jac(np.zeros(6), np.zeros(4), param_vector(s, sigma_eq=s.equilibrium_mrp()))
    angles = np.angle(np.linalg.eigvals(np.asarray(A)))
    return sorted(float(2.0 * np.pi * s.dT / a) for a in angles if a > 1e-9)  # 0: not a swing


def summarise(s: Scenario, res: SimResult) -> dict[str, Any]:
    arm = lever_arm(s.C, s.alpha, s.beta, s.l0)
    sw = metrics.swing_deg(res.sigma, arm, s.T)
    h = metrics.momentum_along_tension(res.sigma, res.omega, s.J, s.T)
    at = {f"swing_at_{x:g}_s_deg": float(sw[min(int(round(x / s.dT)), sw.size - 1)])
          for x in (100.0, 200.0, 300.0, 400.0, 600.0) if x <= res.t[-1] + s.dT}
    return {
        "swing_start_deg": float(sw[0]),
        **at,
        "below_1_deg_from_s": metrics.settling_time(res.t, sw, SWING_TOL_DEG),
        "max_abs_thrust_Nm": metrics.peak_thrust(res.u),
        "dl_range_m": [float(res.u[:, 0].min()), float(res.u[:, 0].max())],
        "nonzero_status_steps": metrics.count(res.status),
        "h_along_T_start_Nms": float(h[0]),
        "h_along_T_end_Nms": float(h[-1]),
        "final_rate_deg_s": float(np.degrees(np.linalg.norm(res.omega[-1]))),
    }


def run(duration: float = 600.0) -> tuple[dict[str, dict[str, Any]], dict[str, SimResult]]:
    s = Scenario.tether_only()
    cases = {"swing 10 deg": (swing_start(s, 10.0), np.zeros(3)),
             "swing 20 deg": (swing_start(s, 20.0), np.zeros(3)),
             "spin 1 deg/s about the tension line": spin_start(s, 1.0)}
    results = {name: simulate(s, duration, sigma0, omega0) for name, (sigma0, omega0) in cases.items()}
    return {name: summarise(s, r) for name, r in results.items()}, results


def save_figure(results: dict[str, SimResult], path: Path) -> Path:
    from matplotlib.figure import Figure

    s = Scenario.tether_only()
    arm = lever_arm(s.C, s.alpha, s.beta, s.l0)
    fig = Figure(figsize=(9, 6.5))
    ax_sw, ax_dl, ax_h = fig.subplots(3, 1, sharex=True)
    for name, r in results.items():
        ax_sw.plot(r.t, metrics.swing_deg(r.sigma, arm, s.T), label=name, lw=1.0)
        ax_dl.plot(r.t, r.u[:, 0], lw=1.0)
        ax_h.plot(r.t, metrics.momentum_along_tension(r.sigma, r.omega, s.J, s.T), lw=1.0)
    ax_sw.axhline(SWING_TOL_DEG, color="k", lw=0.6, ls="--")
    ax_sw.set_yscale("log")
    ax_sw.set_ylabel("swing [deg]")
    ax_sw.legend(fontsize=8)
    ax_dl.set_ylabel("Δl [m]")
    ax_h.set_ylabel("h along T [N m s]")
    ax_h.set_xlabel("t [s]")
    fig.suptitle("Tether-only detumbling (τF = 0): Scenario.tether_only()")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tsr_rt.studies.tether_only", description=__doc__.split("\n")[0])
    p.add_argument("--duration", type=float, default=600.0, help="seconds per run (default 600)")
    p.add_argument("--out", type=Path, default=None, help="write tether_only.png and tether_only.json here")
    a = p.parse_args(argv)
    if not (np.isfinite(a.duration) and a.duration > 0):
        p.error(f"--duration must be > 0, got {a.duration}")
    table, results = run(a.duration)
    periods = ", ".join(f"{T:.1f}" for T in swing_periods(Scenario.tether_only()))
    print(f"swing periods at the equilibrium (linearised): {periods} s")
    for name, row in table.items():
        print(f"{name}:")
        for k, v in row.items():
            print(f"  {k}: {v:.6g}" if isinstance(v, float) else f"  {k}: {v}")
    if a.out is not None:
        a.out.mkdir(parents=True, exist_ok=True)
        write_json(a.out / "tether_only.json", table, indent=1)
        print(f"wrote {save_figure(results, a.out / 'tether_only.png')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
