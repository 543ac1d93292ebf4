"""Model mismatch: the controller keeps the nominal model while the plant has another
inertia and capture point.

``tsr_rt.simulate(nominal, plant_scenario=true)`` integrates the true plant and runs the
controller on the nominal scenario; the table compares settling and the final state.

    python examples/python/model_mismatch.py [--duration 300]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

import tsr_rt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=300.0, help="simulated time per run [s]")
    a = ap.parse_args()
    nominal = tsr_rt.Scenario.recommended()
    cases = {
        "exact model": nominal,
        "inertia +20 %": dataclasses.replace(nominal, J=np.array(nominal.J) * 1.2),
        "inertia -20 %, products": dataclasses.replace(
            nominal, J=np.array(nominal.J) * 0.8 + np.array([[0, 40, 0], [40, 0, -30], [0, -30, 0]])),
        "capture point +5 cm in x": dataclasses.replace(nominal, C=np.array(nominal.C) + [0.05, 0, 0]),
    }
    print(f"{'plant':28s} {'settling [s]':>12s} {'final |x|':>10s} {'final dl [m]':>12s}")
    for name, plant in cases.items():
        res = tsr_rt.simulate(nominal, a.duration, plant_scenario=plant)
        st = res.settling_time()
        print(f"{name:28s} {st if np.isfinite(st) else float('nan'):12.1f} {res.x_norm[-1]:10.2e} {res.u[-1, 0]:12.4f}")


if __name__ == "__main__":
    main()
