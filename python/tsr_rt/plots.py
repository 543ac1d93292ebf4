"""Figures of a closed-loop run, in the layout of the paper's Figs. 4-8.

The figures are drawn on ``matplotlib.figure.Figure`` objects with the Agg canvas: nothing
here selects a backend or touches pyplot's global state, so an interactive session keeps its
own backend.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from . import rotations
from .sim.simulate import SimResult

FIGURES = {
    "fig4_euler_angles.png": "Euler angles of debris",
    "fig5_angular_velocity.png": "Angular velocity of debris",
    "fig6_thruster_torque.png": "Thruster control torque",
    "fig7_tm_length_change.png": "TM length change",
    "fig8_tension_torque.png": "Tension torque",
}

#: With ``prediction=True``: one predicted trajectory drawn every this many seconds.
PREDICTION_EVERY_S = 5.0


def equilibrium_euler_deg(result: SimResult) -> np.ndarray:
    """(K, 3) Euler 1-2-3 angles [deg] of the equilibrium the controller regulated to at each
    sample (it moves when the tension direction does)."""
    return np.degrees(np.array([rotations.to_euler123(s) for s in result.sigma_eq_t])).reshape(-1, 3)


def predicted_euler_deg(result: SimResult, k: int) -> np.ndarray:
    """(N+1, 3) Euler 1-2-3 angles [deg] of the attitude the controller predicted at sample k
    (its error states composed with that sample's equilibrium)."""
    assert result.predicted is not None
    seq = result.sigma_eq_t[k]
    sig = [rotations.compose(x[:3], seq) for x in result.predicted[k]]
    return np.degrees(np.array([rotations.to_euler123(s) for s in sig])).reshape(-1, 3)


def save_figures(result: SimResult, outdir: str | Path, prediction: bool = False) -> list[Path]:
    """Write the five PNG figures into ``outdir``; return their paths.

    Fig. 4 draws, dashed, the equilibrium the controller regulated to at each sample.
    ``prediction``: overlay, thin and dotted on Figs. 4 and 5, the controller's predicted
    trajectory x(0..N) every ``PREDICTION_EVERY_S`` seconds (needs a result of
    ``simulate(..., record_prediction=True)``).
    """
    if prediction and result.predicted is None:
        raise ValueError("save_figures(prediction=True) needs simulate(..., record_prediction=True)")
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    t = result.t
    eq_deg = equilibrium_euler_deg(result)
    names = list(FIGURES)
    axes3 = ("x", "y", "z")
    series = [
        (result.euler_deg, ("φ", "θ", "ψ"), "Euler angle 1-2-3 [deg]"),
        (np.degrees(result.omega), tuple(f"ω{a}" for a in axes3), "angular velocity [deg/s]"),
        (result.u[:, 1:], tuple(f"τF{a}" for a in axes3), "thruster torque [N m]"),
        (result.u[:, :1], ("Δl",), "TM length change Δl [m]"),
        (result.tension_torque, tuple(f"τT{a}" for a in axes3), "tension torque [N m]"),
    ]
    every = max(1, int(round(PREDICTION_EVERY_S / result.dT)))
    paths = []
    for i, (name, (data, labels, ylabel)) in enumerate(zip(names, series)):
        fig = Figure(figsize=(7, 4))
        ax = fig.subplots()
        for j, lab in enumerate(labels):
            (line,) = ax.plot(t, data[:, j], label=lab)
            if i == 0:
                ax.plot(t, eq_deg[:, j], color=line.get_color(), ls="--", lw=0.8)
            if prediction and i in (0, 1):
                for k in range(0, t.size, every):
                    tp = t[k] + result.dT * np.arange(result.predicted.shape[1])
                    yp = (predicted_euler_deg(result, k)[:, j] if i == 0
                          else np.degrees(result.predicted[k, :, 3 + j]))
                    ax.plot(tp, yp, color=line.get_color(), ls=":", lw=1.2, marker=".", ms=2)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        notes = (["dashed: equilibrium"] if i == 0 else []) + (["dotted: prediction"] if prediction and i < 2 else [])
        ax.set_title(FIGURES[name] + (f" ({', '.join(notes)})" if notes else ""))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=110)
        paths.append(path)
    return paths
