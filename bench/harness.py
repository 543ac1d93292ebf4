"""``python -m bench harness``: the fast closed-loop harness of issue 13, in one run.

- ``simulate`` of the paper scenario, 200 s (the C++ batch loop: controller, plant and
  recording in one call), wall time of the whole call (Controller construction and the
  derived arrays included): the median and the best of ``--sim-reps`` runs after a warm-up;
- the same run in the CLI's chunks (``progress=``, ~1 % each) and the ``tsr-rt simulate``
  command's whole process, each per simulated sample;
- the Python overhead of ``Controller.step``: per call, the wall time of the Python call
  (``time.perf_counter_ns`` around it) minus the C++ step's own time measured inside the same
  call (``info.feedback_time + info.prepare_time``), over a paper closed loop stepped from
  Python on the C++ plant; median and p90 over ``--step-samples`` calls;
- Monte Carlo, ``--mc-cases`` cases x ``--mc-duration`` s, on the local engine (``--workers``
  spawned processes) and on a Dask LocalCluster of as many single-threaded workers (or the
  scheduler at ``--dask-address``): wall time of each, and whether every case's deterministic
  metrics agree bit for bit between the two; ``--mc-large`` more cases on the local engine
  (10^4 by default; 0: skip).
"""

from __future__ import annotations

import math
import os
import time
from typing import Any, Callable

import numpy as np

from . import report

# Per-case fields that depend only on the draws (no timings): equal bit for bit between engines.
CASE_KEYS = ("index", "success", "settled", "settling_time_s", "nonzero_status_steps", "finite", "in_bounds",
             "peak_thrust_Nm", "final_thrust_Nm", "final_dl_m", "final_x_norm", "settling_time_vs_controller_eq_s",
             "max_x_norm_last_10pct", "controller_eq_drift", "shadow_switches", "initial_sigma", "inertia_diag")


def _spread(v: Any) -> dict[str, float]:
    """min, median, p90 of a sample (units of v)."""
    return {"min": float(np.min(v)), "median": report.pct(v, 50), "p90": report.pct(v, 90), "n": int(np.size(v))}


def time_simulate(reps: int) -> dict[str, Any]:
    """Wall time [s] of ``simulate(Scenario.paper(), 200.0)`` (one warm-up, then ``reps``)."""
    import tsr_rt

    s = tsr_rt.Scenario.paper()
    res = tsr_rt.simulate(s, 200.0)
    walls = []
    for _ in range(reps):
        t0 = time.perf_counter()
        res = tsr_rt.simulate(s, 200.0)
        walls.append(time.perf_counter() - t0)
    summ = res.summary()
    # The CLI's loop: the same batch loop in chunks of ~1 % that move its progress bar.
    chunked = []
    for _ in range(reps):
        t0 = time.perf_counter()
        tsr_rt.simulate(s, 200.0, progress=lambda _done: None)
        chunked.append(time.perf_counter() - t0)
    return {"reps": reps, "samples": len(res.t), "wall_s": _spread(walls), "chunked_wall_s": _spread(chunked),
            "settling_time_s": summ["settling_time_s"], "final_dl_m": summ["final_dl_m"],
            "cpp_step_sum_s": float(np.sum(res.prepare_time + res.feedback_time))}


def time_cli(reps: int) -> dict[str, Any]:
    """Wall time [s] of the command ``tsr-rt simulate --duration 200 --out DIR`` (with its bar):
    the process whole, interpreter start, import, figures and files included."""
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    exe = Path(sys.executable).with_name("tsr-rt")
    walls = []
    with tempfile.TemporaryDirectory() as d:
        for _ in range(reps):
            t0 = time.perf_counter()
            subprocess.run([str(exe), "simulate", "--duration", "200", "--out", d], check=True, capture_output=True)
            walls.append(time.perf_counter() - t0)
    return {"reps": reps, "samples": 2000, "wall_s": _spread(walls)}


def time_step_overhead(samples: int) -> dict[str, Any]:
    """Python overhead of Controller.step over its C++ step [s], on a paper closed loop."""
    import tsr_rt
    from tsr_rt.sim.simulate import make_plant

    s = tsr_rt.Scenario.paper()
    ctrl = tsr_rt.Controller(s)
    plant = make_plant(s, 20)
    clock = time.perf_counter_ns
    over, cpp = np.empty(samples), np.empty(samples)
    sig, w = np.zeros(3), np.zeros(3)
    for k in range(samples):
        if k % 2000 == 0:  # restart from the paper IC every 200 s: the transient, not the rest
            ctrl.reset()
            sig, w = np.zeros(3), np.zeros(3)
        t0 = clock()
        u, info = ctrl.step(sig, w)
        t1 = clock()
        c = info.feedback_time + info.prepare_time
        over[k], cpp[k] = (t1 - t0) * 1e-9 - c, c
        sig, w = plant.advance(sig, w, u)
    return {"samples": samples, "overhead_s": _spread(over), "cpp_step_s": _spread(cpp)}


def _deterministic(cases: list[dict[str, Any]]) -> list[tuple[Any, ...]]:
    return [tuple(repr(c.get(k)) for k in CASE_KEYS) for c in cases]


def time_montecarlo(cases: int, duration: float, workers: int, dask: bool, dask_address: str | None,
                    large: int, log: Callable[[str], None]) -> dict[str, Any]:
    """Wall times [s] of the campaign on the local engine and on Dask; bit-for-bit check."""
    import tsr_rt
    from tsr_rt.studies.montecarlo import dask_executor, run_campaign

    base = tsr_rt.Scenario.paper()
    out: dict[str, Any] = {"cases": cases, "duration_s": duration, "workers": workers}
    log(f"montecarlo local: {cases} x {duration:g} s on {workers} processes ...")
    local = run_campaign(base, cases, 0, duration=duration, max_workers=workers, engine="process")
    out["local"] = {"wall_s": local.config["wall_time_s"], "load_after": report.load_average(),
                    "success_rate": local.summary["success_rate"]}
    if dask:
        log("montecarlo dask ...")
        try:
            with dask_executor(dask_address, n_workers=workers) as ex:
                d = run_campaign(base, cases, 0, ex, duration=duration, engine="dask")
        except ImportError as e:
            out["dask"] = {"skipped": str(e)}
        else:
            out["dask"] = {"wall_s": d.config["wall_time_s"], "load_after": report.load_average(),
                           "address": dask_address or f"LocalCluster({workers} workers)",
                           "cases_identical": _deterministic(local.cases) == _deterministic(d.cases),
                           "summary_identical": local.deterministic_summary() == d.deterministic_summary()}
    if large > 0:
        log(f"montecarlo local, {large} cases ...")
        big = run_campaign(base, large, 0, duration=duration, max_workers=workers, engine="process")
        out["large"] = {"cases": large, "wall_s": big.config["wall_time_s"], "load_after": report.load_average(),
                        "success_rate": big.summary["success_rate"],
                        "first_cases_identical": _deterministic(big.cases[:cases]) == _deterministic(local.cases)}
    return out


def run_harness(sim_reps: int, step_samples: int, mc_cases: int, mc_duration: float, workers: int,
                dask: bool, dask_address: str | None, mc_large: int, log: Callable[[str], None]) -> dict[str, Any]:
    """Every figure of the harness bench (see the module docstring)."""
    res: dict[str, Any] = {"uptime_start": report.load_average()}
    log("simulate ...")
    res["simulate"] = time_simulate(sim_reps)
    log("tsr-rt simulate ...")
    res["cli"] = time_cli(max(1, sim_reps // 5))
    log("step overhead ...")
    res["step"] = time_step_overhead(step_samples)
    if mc_cases > 0:
        res["montecarlo"] = time_montecarlo(mc_cases, mc_duration, workers, dask, dask_address, mc_large, log)
    return res


def harness_markdown(r: dict[str, Any]) -> str:
    """The report's table: each figure with the issue's bound."""
    us = 1e6
    sim, st = r["simulate"], r["step"]
    rows = [["simulate, paper, 200 s (wall, median / best)", "<= 25 ms",
             f"{sim['wall_s']['median'] * 1e3:.1f} / {sim['wall_s']['min'] * 1e3:.1f} ms "
             f"(settling {sim['settling_time_s']:.1f} s, final dl {sim['final_dl_m']:.4f} m)"],
            ["simulate per sample: one call / the CLI's chunks of ~1 % (median)", "measured",
             f"{sim['wall_s']['median'] / sim['samples'] * us:.2f} / "
             f"{sim['chunked_wall_s']['median'] / sim['samples'] * us:.2f} us"],
            ["tsr-rt simulate --duration 200, whole process, per sample (median)", "measured",
             f"{r['cli']['wall_s']['median'] / r['cli']['samples'] * us:.1f} us "
             f"({r['cli']['wall_s']['median']:.2f} s: start, import, figures and files included)"],
            ["Controller.step overhead over the C++ step (median / p90)", "<= 2 us",
             f"{st['overhead_s']['median'] * us:.2f} / {st['overhead_s']['p90'] * us:.2f} us "
             f"(C++ step median {st['cpp_step_s']['median'] * us:.2f} us, {st['samples']} calls)"]]
    mc = r.get("montecarlo")
    if mc:
        n = f"{mc['cases']} x {mc['duration_s']:g} s"
        rows.append([f"Monte Carlo {n}, local ({mc['workers']} processes)", "<= 120 s",
                     f"{mc['local']['wall_s']:.1f} s (load after {mc['local']['load_after'][0]:.2f})"])
        dk = mc.get("dask")
        if dk and "skipped" in dk:
            rows.append([f"Monte Carlo {n}, Dask", "-", f"skipped: {dk['skipped']}"])
        elif dk:
            same = "identical" if dk["cases_identical"] and dk["summary_identical"] else "DIFFERENT"
            rows.append([f"Monte Carlo {n}, Dask {dk['address']}", "same results",
                         f"{dk['wall_s']:.1f} s, every case {same} to the local run"])
        lg = mc.get("large")
        if lg:
            rows.append([f"Monte Carlo {lg['cases']} x {mc['duration_s']:g} s, local", "measured",
                         f"{lg['wall_s']:.1f} s ({lg['wall_s'] / lg['cases'] * 1e3:.1f} ms a case; "
                         f"success {100 * lg['success_rate']:.1f} %)"])
    up = " / ".join(f"{v:.2f}" for v in r["uptime_start"])
    return f"Load average at the start: {up}\n\n" + report.md_table(["figure", "bound", "measured"], rows)
