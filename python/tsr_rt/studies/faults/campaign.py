"""The fault campaign: each case flown twice, with its fault and without (the same plant,
initial state and noise), on any ``concurrent.futures`` executor (local processes or Dask)."""

from __future__ import annotations

import math
import time
from concurrent.futures import Executor
from typing import Any, Sequence, TextIO

import numpy as np

from ... import metrics, rotations
from ...equilibria import tension_tracker
from ...progress import bar as progress_bar
from ...scenario import Scenario
from ..montecarlo.draw import Perturbations, draw_case
from ..montecarlo.run import DEFAULT_SUBSTEPS, check_campaign, chunk_size
from ..pool import run_jobs
from .fly import fly
from .schedule import KINDS, Fault, draw_fault

DEFAULT_DURATION = 600.0  # the "settle within 600 s"


def _metrics(scen: Scenario, case: dict[str, Any], rec: dict[str, np.ndarray], fault: Fault | None) -> dict[str, Any]:
    """What a run gives, judged as the Monte Carlo judges it: on the truth against the
    equilibrium of the true tension."""
    target = np.array(tension_tracker(scen).update(np.asarray(case["T"], dtype=float)))
    t = np.arange(rec["u"].shape[0]) * scen.dT
    x_norm = metrics.x_norm(rotations.relative_rows(rec["sigma"], np.broadcast_to(target, rec["sigma"].shape)),
                            rec["omega"])
    st = metrics.settling_time(t, x_norm)
    lo, hi = scen.u_min, scen.u_max
    in_bounds = bool(np.all(rec["u"] >= lo) and np.all(rec["u"] <= hi))
    if fault is not None and fault.kind in ("thruster_lost", "thruster_derated"):
        # From the reconfiguration on, the controller asks nothing beyond what the axis has.
        a, k = 1 + fault.axis, fault.onset + fault.detection
        in_bounds = in_bounds and bool(np.all(np.abs(rec["u"][k:, a]) <= fault.factor * max(-lo[a], hi[a]) + 1e-12))
    statuses, counts = np.unique(rec["status"], return_counts=True)
    return {
        "settled": bool(math.isfinite(st)),
        "settling_time_s": float(st) if math.isfinite(st) else None,
        "peak_rate_deg_s": float(np.degrees(np.linalg.norm(rec["omega"], axis=1).max())),
        "impulse_Nms": metrics.impulse(rec["u_plant"], scen.dT),
        "in_bounds": in_bounds,
        "finite": bool(all(np.all(np.isfinite(v)) for v in rec.values())),
        "statuses": {str(int(s)): int(n) for s, n in zip(statuses, counts) if s != 0},
    }


def run_fault_case(base: dict[str, Any], seed: int, index: int, pert: dict[str, Any],
                   duration: float = DEFAULT_DURATION, plant_substeps: int = DEFAULT_SUBSTEPS) -> dict[str, Any]:
    """Case ``index``: its fault (schedule.draw_fault) and the Monte Carlo draw of the same
    index, flown with the fault and without. Plain JSON-able values."""
    t0 = time.perf_counter()
    scen = Scenario.from_dict(base)
    p = Perturbations(**pert)
    fault = draw_fault(seed, index, scen.dT)
    out: dict[str, Any] = {"index": int(index), "kind": fault.kind, "fault": fault.to_dict()}
    try:
        case = draw_case(scen, seed, index, p)
        with_fault = fly(scen, case, p, fault, duration, plant_substeps)
        without = fly(scen, case, p, None, duration, plant_substeps)
    except Exception as e:  # a case that cannot run is a failed case, not a failed campaign
        out.update(error=f"{type(e).__name__}: {e}", wall_time_s=time.perf_counter() - t0)
        return out
    out["fault_run"] = _metrics(scen, case, with_fault, fault)
    out["baseline"] = _metrics(scen, case, without, None)
    out["identical_to_baseline"] = bool(np.array_equal(with_fault["u"], without["u"]))
    out["wall_time_s"] = time.perf_counter() - t0
    return out


def run_fault_cases(base: dict[str, Any], seed: int, indices: Sequence[int], pert: dict[str, Any],
                    duration: float, plant_substeps: int) -> list[dict[str, Any]]:
    """:func:`run_fault_case` for each index: one job of the campaign."""
    return [run_fault_case(base, seed, i, pert, duration, plant_substeps) for i in indices]


def run_fault_campaign(base: Scenario, K: int, seed: int = 0, executor: Executor | None = None, *,
                       perturbations: Perturbations | None = None, duration: float = DEFAULT_DURATION,
                       plant_substeps: int = DEFAULT_SUBSTEPS, max_workers: int | None = None,
                       progress: bool | TextIO = True) -> dict[str, Any]:
    """K cases (the kinds in turn), on ``executor`` (default: ``max_workers`` local processes;
    a Dask cluster's ``client.get_executor()`` works the same). Returns {"cases", "summary",
    "config"}; the summary is :func:`summarize`'s."""
    check_campaign(K, duration)
    p = Perturbations() if perturbations is None else perturbations
    base_d, pert_d = base.to_dict(), p.to_dict()
    stream = None if isinstance(progress, bool) else progress
    bar = progress_bar(int(K), "faults", enabled=bool(progress), unit="case", stream=stream)
    c = chunk_size(int(K))
    jobs = [(base_d, int(seed), list(range(i, min(i + c, int(K)))), pert_d, float(duration), int(plant_substeps))
            for i in range(0, int(K), c)]
    t0 = time.perf_counter()
    try:
        chunks = run_jobs(run_fault_cases, jobs, executor=executor, workers=max_workers,
                          on_result=lambda _, rs: bar.update(len(rs)))
    finally:
        bar.close()
    cases = [r for rs in chunks for r in rs]
    config = {"K": int(K), "seed": int(seed), "duration_s": float(duration), "plant_substeps": int(plant_substeps),
              "perturbations": pert_d, "scenario": base_d, "wall_time_s": time.perf_counter() - t0}
    return {"cases": cases, "summary": summarize(cases), "config": config}


def _pct(v: list[float], q: float) -> float | None:
    return float(np.percentile(v, q)) if v else None


def summarize(cases: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per fault kind: cases, settled share with and without the fault, settling p50/p90 of the
    settled cases, the worst peak rate, the median impulse ratio, violations and errors."""
    out: dict[str, dict[str, Any]] = {}
    for kind in KINDS:
        cs = [c for c in cases if c["kind"] == kind]
        if not cs:
            continue
        ok = [c for c in cs if "error" not in c]
        f = [c["fault_run"] for c in ok]
        b = [c["baseline"] for c in ok]
        ts_f = [r["settling_time_s"] for r in f if r["settled"]]
        ts_b = [r["settling_time_s"] for r in b if r["settled"]]
        ratio = [x["impulse_Nms"] / y["impulse_Nms"] for x, y in zip(f, b) if y["impulse_Nms"] > 0]
        out[kind] = {
            "cases": len(cs),
            "errors": len(cs) - len(ok),
            "settled_fault": sum(r["settled"] for r in f) / len(cs),
            "settled_baseline": sum(r["settled"] for r in b) / len(cs),
            "settling_p50_fault_s": _pct(ts_f, 50), "settling_p90_fault_s": _pct(ts_f, 90),
            "settling_p50_baseline_s": _pct(ts_b, 50), "settling_p90_baseline_s": _pct(ts_b, 90),
            "peak_rate_max_fault_deg_s": max((r["peak_rate_deg_s"] for r in f), default=None),
            "peak_rate_max_baseline_deg_s": max((r["peak_rate_deg_s"] for r in b), default=None),
            "impulse_ratio_median": _pct(ratio, 50),
            "out_of_bounds": sum(not r["in_bounds"] for r in f + b),
            "non_finite": sum(not r["finite"] for r in f + b),
            "identical_to_baseline": sum(c["identical_to_baseline"] for c in ok),
        }
    return out
