"""The scenarios every target runs, from rest at the LVLH attitude: the paper's closed loop
(N = 2) and the recommended preset over the whole transient (200 s), and the paper's at
N = 10 and 50 over its first 30 s and 10 s, where the bounds are active and the steps the
dearest (the soft-float Cortex-M4F runs about 160 million emulated instructions a second:
200 s at N = 50 would take it an hour)."""

from __future__ import annotations

import dataclasses

import tsr_rt

TRANSIENT_S = 200.0


# paper_short: the first 10 s, for checks that need a run, not the transient (the counts'
# repeatability).
WINDOW_S = {"paper": TRANSIENT_S, "recommended": TRANSIENT_S, "paper_N10": 30.0, "paper_N50": 10.0,
            "paper_short": 10.0}


def pil_scenarios() -> dict[str, tuple[tsr_rt.Scenario, int]]:
    """name -> (scenario, samples)."""
    paper, rec = tsr_rt.Scenario.paper(), tsr_rt.Scenario.recommended()
    out = {"paper": paper, "recommended": rec, "paper_N10": dataclasses.replace(paper, N=10),
           "paper_N50": dataclasses.replace(paper, N=50), "paper_short": paper}
    return {k: (s, round(WINDOW_S[k] / s.dT)) for k, s in out.items()}
