"""The closed loops whose controls tests/test_adaptive.py compares bit for bit with
adaptive = false against tests/data/adaptive_off_reference.npz, recorded by this module on the
build before the adaptive option was merged (main at 6187738, gcc 12.2 x86-64, the pip wheel;
first recorded at 2136e2f, re-recorded after the stagewise QP's restart moved its controls by
2e-9, inside its tolerance; re-recorded again on 6187738 with only the stagewise QP's active-set
polish and warm start applied to it, cpp/src/stagewise_qp.cpp and its header copied and the
controller's one line `sd_.warm = have_last_ && warm;`, which moved the stagewise loop by
1.7e-9, and with STAGEWISE_FROM_N = 3 (codegen rerun), which moved the recommended N = 10 loop
onto the stagewise path):

    python tests/adaptive_reference.py --record     # on that commit's build only

Three loops cover the paths the option touches: the C++ batch loop with a measured tension
(set_tension every step), the per-sample Python loop, and the stagewise QP with a tension
profile; each with a plant that is not the controller's model."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

import tsr_rt
from tsr_rt.studies.compare import standard_initial_conditions

REFERENCE = Path(__file__).parent / "data" / "adaptive_off_reference.npz"


def _mismatched_plant(s: tsr_rt.Scenario) -> tsr_rt.Scenario:
    J = np.array(s.J) * 1.3
    J[0, 1] = J[1, 0] = 120.0
    return dataclasses.replace(s, J=J, C=np.array(s.C) + np.array([0.2, 0.0, 0.0]), sigma_eq=None)


def loops(**controller_fields) -> dict[str, np.ndarray]:
    """Controls (K, 4) of the three loops; ``controller_fields`` go to every controller."""
    ics = standard_initial_conditions(2)
    rec = tsr_rt.Scenario.recommended()
    paper = tsr_rt.Scenario.paper()
    out = {}
    s = dataclasses.replace(rec, **controller_fields)
    r = tsr_rt.simulate(s, 30.0, *ics[1], plant_scenario=_mismatched_plant(rec))
    out["batch_recommended"] = r.u
    s = dataclasses.replace(paper, **controller_fields)
    r = tsr_rt.simulate(s, 20.0, *ics[0], plant_scenario=_mismatched_plant(paper), on_step=lambda k: None)
    out["per_sample_paper"] = r.u
    s = dataclasses.replace(rec, N=20, qp_path=2, **controller_fields)
    prof = [{"type": "step", "start": 8.0, "magnitude": 60.0},
            {"type": "direction", "start": 12.0, "end": 16.0, "direction": [0.1, 1.0, 0.05]}]
    plant = dataclasses.replace(_mismatched_plant(rec), tension_profile=prof)
    r = tsr_rt.simulate(s, 20.0, *ics[2], plant_scenario=plant)
    out["stagewise_profile"] = r.u
    return out


if __name__ == "__main__":
    if "--record" not in sys.argv[1:]:
        sys.exit("usage: python tests/adaptive_reference.py --record")
    data = loops()
    np.savez_compressed(REFERENCE, commit=np.array(tsr_rt._core.__commit__), **data)
    print(f"wrote {REFERENCE}: " + ", ".join(f"{k} {v.shape}" for k, v in data.items()))
