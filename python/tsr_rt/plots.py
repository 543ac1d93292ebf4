"""Figures of a closed-loop run, in the layout of the paper's Figs. 4-8."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import rotations
from .sim.simulate import SimResult

FIGURES = {
    "fig4_euler_angles.png": "Euler angles of debris",
    "fig5_angular_velocity.png": "Angular velocity of debris",
    "fig6_thruster_torque.png": "Thruster control torque",
    "fig7_tm_length_change.png": "TM length change",
    "fig8_tension_torque.png": "Tension torque",
}


def save_figures(result: SimResult, outdir: str | Path) -> list[Path]:
    """Write the five PNG figures into ``outdir``; return their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    t = result.t
    eq_deg = np.degrees(rotations.to_euler123(result.sigma_eq))
    names = list(FIGURES)
    axes3 = ("x", "y", "z")
    series = [
        (result.euler_deg, ("φ", "θ", "ψ"), "Euler angle 1-2-3 [deg]"),
        (np.degrees(result.omega), tuple(f"ω{a}" for a in axes3), "angular velocity [deg/s]"),
        (result.u[:, 1:], tuple(f"τF{a}" for a in axes3), "thruster torque [N m]"),
        (result.u[:, :1], ("Δl",), "TM length change Δl [m]"),
        (result.tension_torque, tuple(f"τT{a}" for a in axes3), "tension torque [N m]"),
    ]
    paths = []
    for i, (name, (data, labels, ylabel)) in enumerate(zip(names, series)):
        fig, ax = plt.subplots(figsize=(7, 4))
        for j, lab in enumerate(labels):
            (line,) = ax.plot(t, data[:, j], label=lab)
            if i == 0:
                ax.axhline(eq_deg[j], color=line.get_color(), ls="--", lw=0.8)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(FIGURES[name] + (" (dashed: equilibrium)" if i == 0 else ""))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths
