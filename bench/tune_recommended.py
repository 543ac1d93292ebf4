"""Tuning of ``Scenario.recommended()`` by measurement: ``python -m bench.tune_recommended``.

What is tuned, and what is not
------------------------------
The recommended preset keeps the paper's plant, bounds, sample time, RK4 substeps and its
weights Q, R_l, R_tau (``Scenario.paper()``); it changes only the formulation options of
issue 7. Two of them are fixed by argument, not by the search:

* ``dl_rate_max = 0.1 m/s`` (:data:`TM_SPEED`). The paper names a limit on the velocity of the
  tether attachment point but gives no value, and its formulation demands 0.5-2.8 m/s from the
  tethered manipulator (TM), a linear actuator pulling against the 75 N tension: 2.8 m/s is
  210 W of mechanical power and the whole 1 m stroke in 0.4 s. 0.1 m/s is the whole stroke in
  10 s and 7.5 W at 75 N, within what a space-rated linear actuator or tether reel delivers
  (they are specified in cm/s to a few dm/s). 0.05 and 0.2 m/s are measured as a sensitivity.
* ``sigma_eq = None``: the computed equilibrium (``tsr_rt.equilibrium``, residual tension
  torque 0). The paper's reported equilibrium, rounded to 0.01 deg, leaves 3e-3 N m that the
  thrusters must hold forever. Measured as a sensitivity too.

Searched (a coordinate search, not a full grid): ``S_tau`` (scalar times I), ``S_l``, the
terminal cost (the DARE solution at the equilibrium, 10 Q, or none), the stage index
convention and the horizon N in {2, 5, 10}: :data:`GRID`, from :data:`START`. Each sweep of one
coordinate runs every value not yet measured with the others held at the current point; the
best value becomes current if it fails fewer requirements, or as many and scores at least
:data:`MIN_GAIN` lower (smaller differences are ties, which keep the current value, so that
the search does not flip between near-equal options such as the two stage-cost conventions);
passes repeat until a whole pass changes nothing (at most ``--passes``). All points measured
are kept and printed.

How a candidate is measured and scored
--------------------------------------
Every candidate and the paper-exact preset run the closed loop (``tsr_rt.simulate``, the C++
SQP-RTI controller on the independent Python plant) for ``--duration`` s (300) from the same
initial conditions: the paper's (at rest, LVLH-aligned, docs/paper.md) plus ``--cases`` (20) random
ones (``tsr_rt.studies.compare.random_initial_conditions``: uniform random attitudes, rates of random
direction and magnitude uniform up to 5 deg/s, fixed seed). The metrics are those of
``tsr_rt.studies.compare``; a run that has not settled (|x| < 1e-2 and stays) by the end counts as
settling time = duration, i.e. no better than the slowest possible settled run. (With 300 s the
paper-exact formulation settles from all 21 initial conditions of the default seed; its
slowest takes 293 s.)

A candidate is *feasible* when it meets all the hard requirements of issue 7 (:func:`checks`):

1. final |dl| <= 1 cm on every initial condition;
2. standing thrust (max |tau_F| over the last 5 s) < 0.1 N m on every initial condition;
3. median impulse (integral of ||tau_F||_1) at least 30% below the paper-exact median;
4. median settling time not above the paper-exact median;
5. TM speed limit never exceeded: |dl(n) - dl(n-1)| <= dl_rate_max dT + 1e-9 at every step;
6. controller status 0 at every step of every run.

Candidates are ranked by the number of requirements failed, then by the score
``median impulse / paper median impulse + median settling / paper median settling`` (equal
weight on propellant and time; lower is better), then by the smaller N (cheaper step). The
search's final point is the recommendation. Finally the chosen point is measured with the TM speed at 0.05 and
0.2 m/s, with the paper's sigma_eq, and on a held-out set of 20 other random initial conditions
(seed + 1), none of which feed back into the choice.

The result of the last full run is ``Scenario.recommended()``, the "recommended" column of the
parameter schema (python/tsr_rt/schema.py); the script prints whether its run agrees.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from tsr_rt import Scenario
from tsr_rt.schema import BY_NAME
from tsr_rt.studies import compare as C

TM_SPEED = BY_NAME["dl_rate_max"].recommended  # m/s, the schema's (see the module docstring)
IMPULSE_CUT = 0.30  # required median impulse reduction against the paper-exact formulation
FINAL_DL_TOL = 0.01  # m
STANDING_TOL = 0.1  # N m
RATE_SLACK = 1e-9  # m, on |dl(n) - dl(n-1)| <= dl_rate_max dT
MIN_GAIN = 0.005  # a sweep moves off the current value only for a score this much lower

# The searched coordinates, in sweep order, and the starting point.
GRID: dict[str, tuple[Any, ...]] = {
    "S_tau": (0.0, 0.03, 0.1, 0.3, 1.0),
    "S_l": (10.0, 50.0, 200.0, 1000.0, 5000.0),
    "terminal": ("riccati", "10Q", "none"),
    "stage_from_one": (False, True),
    "N": (2, 5, 10),
}
START: dict[str, Any] = {"S_tau": 0.1, "S_l": 50.0, "terminal": "riccati", "stage_from_one": False, "N": 2}
FIXED: dict[str, Any] = {"dl_rate_max": TM_SPEED, "sigma_eq": None}

def scenario_of(point: dict[str, Any], **override: Any) -> Scenario:
    """The Scenario of a search point (over Scenario.paper() and :data:`FIXED`)."""
    term = point["terminal"]
    kw: dict[str, Any] = dict(FIXED)
    kw.update(S_tau=float(point["S_tau"]) * np.eye(3), S_l=float(point["S_l"]),
              terminal_riccati=term == "riccati",
              terminal_weight=float(term[:-1]) if term.endswith("Q") else 0.0,
              stage_from_one=bool(point["stage_from_one"]), N=int(point["N"]))
    kw.update(override)
    return dataclasses.replace(Scenario.paper(), **kw)


def label(point: dict[str, Any]) -> str:
    return (f"S_tau={point['S_tau']:g} S_l={point['S_l']:g} term={point['terminal']}"
            f"{' x1..N' if point['stage_from_one'] else ''} N={point['N']}")


def _key(point: dict[str, Any]) -> tuple:
    return tuple(point[k] for k in GRID)


# ---------------------------------------------------------------------------------------------
def checks(per_case: Sequence[dict[str, Any]], paper_med: dict[str, Any], scenario: Scenario
           ) -> dict[str, bool]:
    """The hard requirements (module docstring) of one candidate's runs."""
    agg = C.aggregate(per_case)["median"]
    dl_step = scenario.dl_rate_max * scenario.dT + RATE_SLACK
    return {
        "final_dl": all(abs(m["final_dl_m"]) <= FINAL_DL_TOL for m in per_case),
        "standing": all(m["standing_thrust_Nm"] < STANDING_TOL for m in per_case),
        "impulse": agg["impulse_Nms"] <= (1.0 - IMPULSE_CUT) * paper_med["impulse_Nms"],
        "settling": agg["settling_time_s"] <= paper_med["settling_time_s"],
        "tm_speed": (not np.isfinite(scenario.dl_rate_max)) or all(m["max_dl_step_m"] <= dl_step
                                                                   for m in per_case),
        "status": all(m["nonzero_status_steps"] == 0 for m in per_case),
    }


def score(per_case: Sequence[dict[str, Any]], paper_med: dict[str, Any]) -> float:
    agg = C.aggregate(per_case)["median"]
    return agg["impulse_Nms"] / paper_med["impulse_Nms"] + agg["settling_time_s"] / paper_med["settling_time_s"]


@dataclasses.dataclass
class Measured:
    name: str
    point: dict[str, Any] | None
    scenario: Scenario
    per_case: list[dict[str, Any]]
    checks: dict[str, bool]
    score: float

    @property
    def failed(self) -> list[str]:
        return [k for k, ok in self.checks.items() if not ok]

    def rank_key(self) -> tuple:
        return (len(self.failed), self.score, self.scenario.N)

    def row(self, paper_med: dict[str, Any]) -> list[str]:
        agg = C.aggregate(self.per_case)
        med, worst = agg["median"], agg["worst"]
        return [
            self.name,
            "all met" if not self.failed else "fails " + ", ".join(self.failed),
            f"{self.score:.3f}",
            f"{med['settled']}/{len(self.per_case)}",
            f"{med['settling_time_s']:.1f}",
            f"{worst['settling_time_s']:.1f}",
            f"{med['impulse_Nms']:.0f}",
            f"{100.0 * (1.0 - med['impulse_Nms'] / paper_med['impulse_Nms']):+.1f}%",
            f"{abs(worst['final_dl_m']):.3g}",
            f"{worst['standing_thrust_Nm']:.3g}",
            f"{worst['peak_tm_speed_m_s']:.3f}",
            f"{worst['nonzero_status_steps']}",
        ]


HEADER = ["candidate", "requirements", "score", "settled", "settling median [s]", "settling worst [s]",
          "impulse median [N m s]", "impulse vs paper", "max |final Δl| [m]", "max standing thrust [N m]",
          "max TM speed [m/s]", "status≠0 steps"]


def md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


# ---------------------------------------------------------------------------------------------
def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.tune_recommended", description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=300.0, help="seconds per run (default 300)")
    ap.add_argument("--cases", type=int, default=20, help="random initial conditions besides the paper's")
    ap.add_argument("--seed", type=int, default=C.DEFAULT_SEED)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--passes", type=int, default=3, help="max coordinate-search passes (default 3)")
    ap.add_argument("--no-extra", action="store_true", help="skip the sensitivity and held-out runs")
    ap.add_argument("--out", type=Path, default=Path("bench_results"))
    a = ap.parse_args(argv)

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    ics = C.standard_initial_conditions(a.cases, a.seed)
    log(f"tune: {len(ics)} initial conditions, {a.duration:g} s runs, {a.processes} processes")

    def measure(named: dict[str, Scenario], ic_set=ics) -> dict[str, list[dict[str, Any]]]:
        t = time.perf_counter()
        cr = C.run(named, ic_set, a.duration, processes=a.processes, keep_case=None)
        log(f"  measured {', '.join(named)} ({time.perf_counter() - t:.0f} s)")
        return cr.metrics

    paper = Scenario.paper()
    paper_per = measure({"paper": paper})["paper"]
    paper_med = C.aggregate(paper_per)["median"]
    log(f"paper-exact: median settling {paper_med['settling_time_s']:.1f} s "
        f"({paper_med['settled']}/{len(ics)} settled), median impulse {paper_med['impulse_Nms']:.0f} N m s")

    measured: dict[tuple, Measured] = {}

    def evaluate(points: list[dict[str, Any]]) -> None:
        todo = [p for p in points if _key(p) not in measured]
        if not todo:
            return
        named = {label(p): scenario_of(p) for p in todo}
        res = measure(named)
        for p in todo:
            n = label(p)
            s = named[n]
            measured[_key(p)] = Measured(n, dict(p), s, res[n], checks(res[n], paper_med, s), score(res[n], paper_med))

    best = dict(START)
    evaluate([best])
    history = []
    for pas in range(1, a.passes + 1):
        changed = False
        for coord, values in GRID.items():
            pts = [dict(best, **{coord: v}) for v in values]
            evaluate(pts)
            cand = min((measured[_key(p)] for p in pts), key=Measured.rank_key)
            cur = measured[_key(best)]
            better = (len(cand.failed) < len(cur.failed)
                      or (len(cand.failed) == len(cur.failed) and cand.score < cur.score - MIN_GAIN))
            if better and _key(cand.point) != _key(best):
                history.append(f"pass {pas}, {coord}: {best[coord]!r} -> {cand.point[coord]!r}")
                best = dict(cand.point)
                changed = True
            log(f"pass {pas}, {coord}: best {label(best)} (score {measured[_key(best)].score:.3f}, "
                f"fails {measured[_key(best)].failed or 'none'})")
        if not changed:
            break
    chosen = measured[_key(best)]
    ranked = sorted(measured.values(), key=Measured.rank_key)

    extra: list[Measured] = []
    held_out_rows: list[list[str]] = []
    if not a.no_extra:
        named = {f"chosen, TM speed {v:g} m/s": scenario_of(best, dl_rate_max=v) for v in (0.05, 0.2)}
        named["chosen, paper's sigma_eq"] = scenario_of(best, sigma_eq=paper.sigma_eq)
        res = measure(named)
        for n, s in named.items():
            extra.append(Measured(n, None, s, res[n], checks(res[n], paper_med, s), score(res[n], paper_med)))
        ho = C.random_initial_conditions(20, a.seed + 1)
        res = measure({"paper": paper, "chosen": chosen.scenario}, ho)
        ho_med = C.aggregate(res["paper"])["median"]
        for n, s in (("paper", paper), ("chosen", chosen.scenario)):
            m = Measured(f"held-out (seed {a.seed + 1}): {n}", None, s, res[n], checks(res[n], ho_med, s),
                         score(res[n], ho_med))
            held_out_rows.append(m.row(ho_med))

    wall = time.perf_counter() - t0
    paper_m = Measured("paper-exact (Scenario.paper())", None, paper, paper_per,
                       checks(paper_per, paper_med, paper), score(paper_per, paper_med))
    rows = [paper_m.row(paper_med)] + [m.row(paper_med) for m in ranked]
    chosen_dict = {k: v for k, v in chosen.scenario.to_dict().items() if v != paper.to_dict()[k]}
    agrees = chosen.scenario == Scenario.recommended()
    text = [
        "# Tuning of Scenario.recommended()",
        "",
        f"{len(ics)} initial conditions (paper's + {a.cases} random, seed {a.seed}), {a.duration:g} s runs; "
        f"unsettled runs count as {a.duration:g} s. Method: bench/tune_recommended.py docstring. "
        f"Wall time {wall:.0f} s with {a.processes} processes.",
        "",
        "Score = median impulse / paper's + median settling / paper's (lower is better); ranked by "
        "requirements failed, then score, then N. The chosen point is where the coordinate search "
        f"stopped (a move needs a score {MIN_GAIN:g} lower), not necessarily the top row.",
        "",
        "## Candidates (best first; the paper-exact row is the reference)",
        "",
        md_table(HEADER, rows),
        "",
        "Search path: " + ("; ".join(history) if history else "the start point stayed best"),
        "",
        f"## Chosen: {chosen.name}",
        "",
        "```python\n" + json.dumps(chosen_dict, indent=2) + "\n```",
        "",
        f"Agrees with Scenario.recommended() (the schema's recommended column): {'yes' if agrees else 'NO'}",
    ]
    if extra:
        text += ["", "## Sensitivity of the chosen point (not used for the choice)", "",
                 md_table(HEADER, [m.row(paper_med) for m in extra])]
    if held_out_rows:
        text += ["", "## Held-out initial conditions (20 random, seed + 1; references: paper on the same)", "",
                 md_table(HEADER, held_out_rows)]
    md = "\n".join(text) + "\n"
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "tune_recommended.md").write_text(md)
    data = {
        "duration_s": a.duration, "cases": a.cases, "seed": a.seed, "wall_s": wall,
        "paper_median": paper_med, "chosen": chosen_dict, "agrees_with_recommended": agrees, "history": history,
        "candidates": [{"name": m.name, "point": m.point, "checks": m.checks, "score": m.score,
                        "median": C.aggregate(m.per_case)["median"], "worst": C.aggregate(m.per_case)["worst"],
                        "per_case": m.per_case} for m in [paper_m, *ranked, *extra]],
    }
    (a.out / "tune_recommended.json").write_text(json.dumps(C._jsonable(data), indent=2) + "\n")
    print(md)
    log(f"wrote {a.out / 'tune_recommended.md'} and {a.out / 'tune_recommended.json'} ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
