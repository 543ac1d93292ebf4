"""Equilibrium-set tracking against the fixed point: ``python -m tsr_rt.studies.set_tracking``.

Runs ``Scenario.recommended()`` and the same with ``track_equilibrium_set`` on the initial
conditions of ``tsr-rt compare`` (the paper's and ``--cases`` random ones, its seed), each for
``--duration`` seconds, and prints per preset the median and worst impulse and settling time
and the nonzero statuses; with ``--out`` it writes ``set_tracking.png`` (impulse and settling per
case) and ``set_tracking.json``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..outputs import write_json
from . import compare

PRESETS = ("recommended", "recommended + track_equilibrium_set")


def run(cases: int = 20, duration: float = 200.0, seed: int = compare.DEFAULT_SEED) -> dict[str, list[dict[str, Any]]]:
    """Per preset, the compare metrics (compare.case_metrics) of every initial condition."""
    presets = compare.standard_presets()
    scen = {name: presets[name] for name in PRESETS}
    ics = compare.standard_initial_conditions(cases, seed)
    return compare.run(scen, ics, duration, keep_case=None).metrics


def summary(per_case: dict[str, list[dict[str, Any]]]) -> dict[str, dict[str, float]]:
    out = {}
    for name, rows in per_case.items():
        imp = np.array([c["impulse_Nms"] for c in rows])
        st = np.array([c["settling_time_s"] for c in rows])
        out[name] = {"impulse_median_Nms": float(np.median(imp)), "impulse_max_Nms": float(imp.max()),
                     "settling_median_s": float(np.median(st)), "settling_max_s": float(st.max()),
                     "settled": int(sum(c["settled"] for c in rows)), "cases": len(rows),
                     "nonzero_status_steps": int(sum(c["nonzero_status_steps"] for c in rows))}
    return out


def save_figure(per_case: dict[str, list[dict[str, Any]]], path: Path) -> Path:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 5))
    ax_i, ax_s = fig.subplots(2, 1, sharex=True)
    k = np.arange(len(next(iter(per_case.values()))))
    for j, (name, rows) in enumerate(per_case.items()):
        off = (j - 0.5) * 0.4
        ax_i.bar(k + off, [c["impulse_Nms"] for c in rows], width=0.4, label=name)
        ax_s.bar(k + off, [c["settling_time_s"] for c in rows], width=0.4)
    ax_i.set_ylabel("impulse ∫‖τF‖₁dt [N m s]")
    ax_s.set_ylabel("settling [s]")
    ax_s.set_xlabel("initial condition (0: the paper's)")
    ax_i.legend(fontsize=8)
    fig.suptitle("Equilibrium-set tracking against the fixed equilibrium (tsr-rt compare set)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tsr_rt.studies.set_tracking", description=__doc__.split("\n")[0])
    p.add_argument("--cases", type=int, default=20, help="random initial conditions besides the paper's (default 20)")
    p.add_argument("--duration", type=float, default=200.0, help="seconds per run (default 200)")
    p.add_argument("--out", type=Path, default=None, help="write set_tracking.png and set_tracking.json here")
    a = p.parse_args(argv)
    if a.cases < 0 or not (np.isfinite(a.duration) and a.duration > 0):
        p.error("--cases must be >= 0 and --duration > 0")
    per_case = run(a.cases, a.duration)
    table = summary(per_case)
    for name, row in table.items():
        print(f"{name}: " + ", ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items()))
    base, track = (table[n]["impulse_median_Nms"] for n in PRESETS)
    print(f"median impulse {100.0 * (track / base - 1.0):+.1f} % with set tracking")
    if a.out is not None:
        a.out.mkdir(parents=True, exist_ok=True)
        write_json(a.out / "set_tracking.json", {"summary": table, "per_case": per_case}, indent=1)
        print(f"wrote {save_figure(per_case, a.out / 'set_tracking.png')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
