"""Two controllers timed in alternating blocks, each driving its own plant (issue 26's protocol).

Each controller runs one closed loop from the same initial condition on its own plant (so each
sees its own trajectory and its own cost). They advance in blocks of ``block`` samples, A then
B, then B then A, and so on: both run with warm caches (a block is long enough for its code to
stay in cache), the order cancels, and the machine's drift over a run is the same for both.
The ratio of a pair is median(A's block) / median(B's block); the figure is the median of those
ratios over the pairs, with their p10-p90 (every median and percentile by report.pct's sorted-index
rule, the C++ bench's). The worst case is compared too: A's p99 and max over
all its samples against B's.

A controller is a callable ``step(sigma, omega) -> (u, seconds, status)``: the control, the
step's time by the controller's own clock, and its status (0 = solved).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from . import report

Step = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, float, int]]


class Loop:
    """One controller's closed loop on its own plant, advanced block by block."""

    def __init__(self, step: Step, scenario, sigma0: np.ndarray, omega0: np.ndarray) -> None:
        from tsr_rt.sim.simulate import make_plant
        from .peers import _err_state
        self._step, self._s = step, scenario
        self._plant = make_plant(scenario, 20)
        self._err = _err_state
        self.sig, self.w = np.array(sigma0, float), np.array(omega0, float)
        self.X: list[np.ndarray] = []
        self.U: list[np.ndarray] = []
        self.times: list[float] = []
        self.nonzero = 0

    def advance(self, n: int) -> list[float]:
        """n samples; returns their step times [s]."""
        out = []
        for _ in range(n):
            self.X.append(self._err(self._s, self.sig, self.w))
            u, t, st = self._step(self.sig, self.w)
            out.append(t)
            self.nonzero += int(st != 0)
            self.U.append(u)
            self.sig, self.w = self._plant.advance(self.sig, self.w, u)
        self.times.extend(out)
        return out

    def cost(self) -> float:
        return report.closed_loop_cost(np.array(self.X), np.array(self.U), self._s.Q, self._s.R)


def paired_blocks(step_a: Step, step_b: Step, scenario, sigma0, omega0, block: int = 25,
                  pairs: int = 40) -> dict[str, Any]:
    """A against B by the protocol above; ratios are A / B."""
    a = Loop(step_a, scenario, sigma0, omega0)
    b = Loop(step_b, scenario, sigma0, omega0)
    ratios = []
    for i in range(pairs):
        if i % 2 == 0:
            ta, tb = a.advance(block), b.advance(block)
        else:
            tb, ta = b.advance(block), a.advance(block)
        ratios.append(report.pct(ta, 50) / report.pct(tb, 50))
    sa, sb = report.stats(a.times), report.stats(b.times)
    return {"block": block, "pairs": pairs, "ratio": report.ratio_stats(ratios),
            "ratio_p99": sa["p99"] / sb["p99"], "ratio_max": sa["max"] / sb["max"],
            "a_step": sa, "b_step": sb, "a_cost": a.cost(), "b_cost": b.cost(),
            "a_nonzero_status": a.nonzero, "b_nonzero_status": b.nonzero}


def solo(step: Step, scenario, sigma0, omega0, steps: int) -> dict[str, Any]:
    """One controller alone for ``steps`` samples: its step statistics, cost and status count."""
    loop = Loop(step, scenario, sigma0, omega0)
    loop.advance(steps)
    return {"step": report.stats(loop.times), "cost": loop.cost(), "nonzero_status": loop.nonzero}
