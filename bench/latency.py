"""Latency of the SQP-RTI step: closed loop from Python, the pure C++ bench, the real-time loop.

``run_latency``: the Python :class:`tsr_rt.Controller` drives the independent C++ plant
(:func:`tsr_rt.sim.simulate.make_plant`, 20 RK4 substeps a sample) from the initial conditions of
``report.INITIAL_RATES_DEG_S``. Every sample calls ``feedback`` then ``prepare`` (two Python
calls, the split a flight loop uses) and records

* C++: ``info.feedback_time`` and the time ``prepare()`` returns (C++ steady clock, inside the
  library), and their sum as the whole step;
* Python: ``time.perf_counter_ns`` around each of the two calls and around both (the whole
  step as a Python user pays it: argument checks, pybind11 conversion, the StepInfo object).

The plant is not timed. The first sample after each reset is a cold start (no prepared
linearisation: the feedback linearises at the measurement); it is part of the statistics and is
also reported alone.

``run_cpp`` builds (CMake, ``build/bench``) and runs ``tsr_rt_bench``; ``run_realtime`` runs
``tsr_rt_realtime`` (absolute-clock 10 Hz loop, pinned, SCHED_FIFO, load threads on the other
cores). Both programs are in ``bench/cpp``.
"""

from __future__ import annotations

import dataclasses
import gc
import re
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np

from . import report

HORIZONS = (2, 5, 10, 20, 50, 100)
BUILD_DIR = report.ROOT / "build" / "bench"


def _timer_overhead_ns(n: int = 20000) -> float:
    clock = time.perf_counter_ns
    d = [0] * n
    for i in range(n):
        t0 = clock()
        d[i] = clock() - t0
    return report.pct(d, 50)


def latency_for_horizon(N: int, steps_per_case: int = 2000, cases: int = 5, budget_s: float | None = None,
                        min_steps: int = 100) -> dict[str, Any]:
    """Closed-loop latency at horizon N. ``budget_s`` (None: no limit) caps the wall time by
    shortening every case, estimated after the first 20 samples; the result says so."""
    import tsr_rt
    from tsr_rt.sim.simulate import make_plant

    s = dataclasses.replace(tsr_rt.Scenario.paper(), N=N)
    ctrl = tsr_rt.Controller(s)
    ics = report.initial_conditions(cases)
    clock = time.perf_counter_ns
    n_max = steps_per_case * len(ics)
    c_fb = np.empty(n_max)
    c_pr = np.empty(n_max)
    p_fb = np.empty(n_max)
    p_pr = np.empty(n_max)
    p_st = np.empty(n_max)
    qp_it = np.empty(n_max, dtype=int)
    status = np.empty(n_max, dtype=int)
    cold_fb: list[float] = []
    steps = steps_per_case
    reduced = False
    i = 0
    t_start = time.perf_counter()
    gc.collect()
    for ci, (sig0, w0) in enumerate(ics):
        ctrl.reset()
        plant = make_plant(s, 20)
        sig, w = sig0.copy(), w0.copy()
        k = 0
        while k < steps:
            t0 = clock()
            u, info = ctrl.feedback(sig, w)
            t1 = clock()
            tp = ctrl.prepare()
            t2 = clock()
            c_fb[i] = info.feedback_time
            c_pr[i] = tp
            p_fb[i] = (t1 - t0) * 1e-9
            p_pr[i] = (t2 - t1) * 1e-9
            p_st[i] = (t2 - t0) * 1e-9
            qp_it[i] = info.qp_iterations
            status[i] = info.status
            if k == 0:
                cold_fb.append(info.feedback_time)
            i += 1
            k += 1
            sig, w = plant.advance(sig, w, u)
            if budget_s is not None and ci == 0 and k == 20:
                per_step = (time.perf_counter() - t_start) / 20
                fit = int(budget_s / (per_step * len(ics)))
                if fit < steps:
                    steps = max(min_steps, min(steps, fit))
                    reduced = steps < steps_per_case
    wall = time.perf_counter() - t_start
    sl = slice(0, i)
    c_st = c_fb[sl] + c_pr[sl]
    return {
        "N": N,
        "samples": i,
        "cases": len(ics),
        "steps_per_case": steps,
        "reduced_by_budget": reduced,
        "budget_s": budget_s,
        "initial_rates_deg_s": [list(r) for r in report.INITIAL_RATES_DEG_S[:cases]],
        "cpp": {"prepare": report.stats(c_pr[sl]), "feedback": report.stats(c_fb[sl]), "step": report.stats(c_st)},
        "python": {"prepare": report.stats(p_pr[sl]), "feedback": report.stats(p_fb[sl]),
                   "step": report.stats(p_st[sl])},
        "qp_iterations": {"median": report.pct(qp_it[sl], 50), "max": int(qp_it[sl].max())},
        "nonzero_status_steps": int(np.count_nonzero(status[sl])),
        "cold_first_feedback_s": cold_fb,
        "wall_s": wall,
        "_raw": {"cpp_step": c_st, "cpp_feedback": c_fb[sl].copy(), "cpp_prepare": c_pr[sl].copy(),
                 "py_step": p_st[sl].copy()},
    }


def run_latency(horizons: tuple[int, ...] = HORIZONS, steps_per_case: int = 2000, cases: int = 5,
                budget_s: float = 30.0, out: Path | None = None, log=print) -> dict[str, Any]:
    """The horizon sweep. The paper horizon (N = 2) always runs every sample (>= 10,000 with the
    defaults); the others are capped at ``budget_s`` seconds each."""
    res: dict[str, Any] = {"timer_overhead_ns": _timer_overhead_ns(), "per_N": []}
    for N in horizons:
        r = latency_for_horizon(N, steps_per_case, cases, None if N == 2 else budget_s)
        res["per_N"].append(r)
        log(f"  latency N={N}: {r['samples']} samples in {r['wall_s']:.1f} s"
            + (" (shortened by the time budget)" if r["reduced_by_budget"] else ""))
    if out is not None:
        res["histogram_png"] = str(histogram(res, out / "latency_hist.png"))
    for r in res["per_N"]:
        r.pop("_raw", None)
    return res


def histogram(res: dict[str, Any], path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.5))
    r2 = next((r for r in res["per_N"] if r["N"] == 2), res["per_N"][0])
    raw = r2["_raw"]
    allv = np.concatenate([raw[k] for k in ("cpp_feedback", "cpp_prepare", "cpp_step", "py_step")]) * 1e6
    allv = allv[allv > 0]
    bins = np.logspace(np.log10(max(allv.min(), 1e-2)), np.log10(allv.max()), 120)
    for key, lab in (("cpp_feedback", "feedback (C++)"), ("cpp_prepare", "prepare (C++)"),
                     ("cpp_step", "step (C++)"), ("py_step", "step (around Python calls)")):
        a1.hist(raw[key] * 1e6, bins=bins, histtype="step", label=lab)
    a1.set_xscale("log")
    a1.set_yscale("log")
    a1.set_xlabel("latency [us]")
    a1.set_ylabel("samples")
    a1.set_title(f"N = {r2['N']}, {r2['samples']} closed-loop samples")
    a1.legend(fontsize=8)
    steps = [r["_raw"]["cpp_step"] * 1e6 for r in res["per_N"]]
    lo = max(min(v.min() for v in steps), 1e-2)
    hi = max(v.max() for v in steps)
    bins = np.logspace(np.log10(lo), np.log10(hi), 150)
    for r, v in zip(res["per_N"], steps):
        a2.hist(v, bins=bins, histtype="step", label=f"N = {r['N']} ({r['samples']} samples)")
    a2.set_xscale("log")
    a2.set_yscale("log")
    a2.set_xlabel("whole step, prepare + feedback (C++ clock) [us]")
    a2.set_title("horizon sweep")
    a2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def latency_markdown(res: dict[str, Any]) -> str:
    parts = []
    for r in res["per_N"]:
        c, p = r["cpp"], r["python"]
        note = (f", {r['steps_per_case']} per case: shortened to fit {r['budget_s']:.0f} s"
                if r["reduced_by_budget"] else "")
        parts.append(
            f"**N = {r['N']}**: {r['samples']} closed-loop samples ({r['cases']} initial conditions"
            f"{note}); QP iterations median {r['qp_iterations']['median']:.0f}, max "
            f"{r['qp_iterations']['max']}; steps with nonzero status {r['nonzero_status_steps']}; "
            f"cold first feedback (after reset) median "
            f"{report.pct(r['cold_first_feedback_s'], 50) * 1e6:.1f} us\n\n"
            + report.md_table(
                ["latency [us]", "median", "p99", "p99.9", "max"],
                report.latency_rows([("prepare (C++)", c["prepare"]), ("feedback (C++)", c["feedback"]),
                                     ("step (C++)", c["step"]), ("prepare (Python call)", p["prepare"]),
                                     ("feedback (Python call)", p["feedback"]),
                                     ("step (Python, both calls)", p["step"])])))
    summary = report.md_table(
        ["N", "samples", "step median [us]", "step p99.9 [us]", "step max [us]", "feedback median [us]",
         "Python step median [us]", "QP it. median / max"],
        [[r["N"], r["samples"], r["cpp"]["step"]["median"] * 1e6, r["cpp"]["step"]["p99.9"] * 1e6,
          r["cpp"]["step"]["max"] * 1e6, r["cpp"]["feedback"]["median"] * 1e6,
          r["python"]["step"]["median"] * 1e6,
          f"{r['qp_iterations']['median']:.0f} / {r['qp_iterations']['max']}"] for r in res["per_N"]])
    return ("Horizon sweep (C++ clock unless marked Python):\n\n" + summary + "\n\n" + "\n\n".join(parts)
            + f"\n\nperf_counter_ns overhead (two back-to-back calls, median): {res['timer_overhead_ns']:.0f} ns")


# ------------------------------------------------------------------------------------------
def build(log=print) -> Path:
    """Configure (once) and build the two C++ bench programs under build/bench."""
    BUILD_DIR.mkdir(parents=True, exist_ok=True)
    if not (BUILD_DIR / "CMakeCache.txt").exists():
        log(f"  configuring {BUILD_DIR}")
        subprocess.run(["cmake", "-S", str(report.ROOT), "-B", str(BUILD_DIR), "-DTSR_RT_BUILD_BENCH=ON",
                        "-DCMAKE_BUILD_TYPE=Release"], check=True, capture_output=True, text=True)
    t0 = time.perf_counter()
    p = subprocess.run(["cmake", "--build", str(BUILD_DIR), "-j2", "--target", "tsr_rt_bench", "tsr_rt_realtime"],
                       capture_output=True, text=True)
    log(f"  cmake --build {BUILD_DIR}: {time.perf_counter() - t0:.1f} s")
    if p.returncode != 0:
        raise RuntimeError(f"building the C++ bench failed:\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}")
    return BUILD_DIR


_ROW = re.compile(r"^(prepare|feedback|step)\s+([-\d.]+)\s+([-\d.]+)\s+([-\d.]+)\s+([-\d.]+)\s*$")


def parse_cpp_bench(text: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for line in text.splitlines():
        m = _ROW.match(line.strip())
        if m:
            out[m.group(1)] = dict(zip(("median", "p99", "p99.9", "max"), (float(g) for g in m.groups()[1:])))
        m2 = re.match(r"N=(\d+) samples=(\d+)(?: qp_path=(\d))?", line)
        if m2:
            out["N"], out["samples"] = int(m2.group(1)), int(m2.group(2))
            if m2.group(3):
                out["qp_path"] = int(m2.group(3))
        m3 = re.match(r"qp_iterations median (\S+) max (\S+)", line)
        if m3:
            out["qp_iterations"] = {"median": float(m3.group(1)), "max": float(m3.group(2))}
    return out


def run_cpp(horizons: tuple[int, ...] = HORIZONS, steps_per_case: int = 2000, cases: int = 5,
            budget_s: float = 20.0, log=print, qp_paths: tuple[int, ...] = (0,)) -> dict[str, Any]:
    """``tsr_rt_bench N steps cases qp_path`` per horizon and QP path (0 auto, 1 dense,
    2 stagewise); N > 2 shortened to about ``budget_s`` s each, from a 20-sample probe run."""
    exe = build(log) / "tsr_rt_bench"
    res: dict[str, Any] = {"exe": str(exe), "per_N": []}
    for N in horizons:
        for path in qp_paths:
            steps = steps_per_case
            if N != 2:
                probe = parse_cpp_bench(subprocess.run([str(exe), str(N), "20", "1", str(path)], capture_output=True,
                                                       text=True, check=True).stdout)
                per = probe["step"]["median"] * 1e-6
                steps = int(max(20, min(steps_per_case, budget_s / max(per * cases, 1e-9))))
            t0 = time.perf_counter()
            p = subprocess.run([str(exe), str(N), str(steps), str(cases), str(path)], capture_output=True, text=True,
                               check=True)
            r = parse_cpp_bench(p.stdout)
            r.update({"steps_per_case": steps, "cases": cases, "stdout": p.stdout,
                      "wall_s": time.perf_counter() - t0, "reduced_by_budget": steps < steps_per_case})
            res["per_N"].append(r)
            log(f"  tsr_rt_bench N={N} qp_path={r.get('qp_path')}: {r.get('samples')} samples in {r['wall_s']:.1f} s")
    return res


def cpp_markdown(res: dict[str, Any]) -> str:
    rows = []
    path_name = {1: "dense", 2: "stagewise"}
    for r in res["per_N"]:
        for name in ("prepare", "feedback", "step"):
            st = r[name]
            first = name == "prepare"
            rows.append([r["N"] if first else "", path_name.get(r.get("qp_path"), "?") if first else "",
                         r["samples"] if first else "", name, st["median"], st["p99"], st["p99.9"], st["max"]])
        rows.append(["", "", "", "QP iterations median / max",
                     f"{r['qp_iterations']['median']:.0f} / {r['qp_iterations']['max']:.0f}", "", "", ""])
    summary = [[r["N"], path_name.get(r.get("qp_path"), "?"), r["samples"], r["step"]["median"],
                r["prepare"]["median"], r["feedback"]["median"]] for r in res["per_N"]]
    return ("Pure C++ (`tsr_rt_bench N steps cases qp_path`; its plant is the controller's own discrete model, "
            "initial rates of up to 0.05 rad/s). Step medians per N and QP path:\n\n"
            + report.md_table(["N", "QP path", "samples", "step median [us]", "prepare median [us]",
                               "feedback median [us]"], summary)
            + "\n\n" + report.md_table(["N", "QP path", "samples", "[us]", "median", "p99", "p99.9", "max"], rows))


def run_realtime(duration: float = 60.0, load: int = 1, cpu: int = 0, N: int = 2, log=print,
                 faults: bool = False) -> dict[str, Any]:
    """The 10 Hz loop of bench/cpp/realtime.cpp; ``faults``: with its cycle of FDIR calls
    (the soak)."""
    exe = build(log) / "tsr_rt_realtime"
    log(f"  tsr_rt_realtime {duration:g} s, {load} load thread(s), cpu {cpu}, N={N}, faults {int(faults)}")
    p = subprocess.run([str(exe), f"{duration:g}", str(load), str(cpu), str(N), str(int(faults))],
                       capture_output=True, text=True)
    text = p.stdout
    res: dict[str, Any] = {"args": {"duration_s": duration, "load_threads": load, "cpu": cpu, "N": N,
                                    "faults": bool(faults)},
                           "exit_code": p.returncode, "stdout": text, "stderr": p.stderr[-2000:]}
    m = re.search(r"step latency percentiles \[us\]: p50 (\S+) p99 (\S+) p99.9 (\S+) max (\S+)", text)
    if m:
        res["step_percentiles_us"] = dict(zip(("p50", "p99", "p99.9", "max"), map(float, m.groups())))
    m = re.search(r"faults: (\d+) predicted samples, (\d+) reconfigurations, (\d+) restores \((\d+) refused, "
                  r"max (\S+) us\), (\d+) samples", text)
    if m:
        res["faults"] = {"predicted": int(m.group(1)), "reconfigurations": int(m.group(2)),
                         "restores": int(m.group(3)), "refused": int(m.group(4)), "restore_max_us": float(m.group(5)),
                         "other_status_samples": int(m.group(6))}
    m = re.search(r"deadline misses: (\d+)", text)
    res["deadline_misses"] = int(m.group(1)) if m else None
    for key, pat in (("jitter_us", r"wake-up jitter \[us\]: median (\S+) p99 (\S+) max (\S+)"),
                     ("feedback_us", r"feedback latency \[us\]: median (\S+) p99.9 (\S+) max (\S+)"),
                     ("step_us", r"step latency \[us\]: median (\S+) p99.9 (\S+) max (\S+)")):
        m = re.search(pat, text)
        if m:
            names = ("median", "p99", "max") if key == "jitter_us" else ("median", "p99.9", "max")
            res[key] = dict(zip(names, (float(g) for g in m.groups())))
    return res


def realtime_markdown(res: dict[str, Any]) -> str:
    return ("Real-time loop (`tsr_rt_realtime`, exit code " + str(res["exit_code"]) + "):\n\n```\n"
            + res["stdout"].strip() + "\n```")
