"""tsr_rt against its peers, in one process, on the same OCP and initial conditions.

Pairing. A peer drives the plant (so its closed-loop cost is its own), and at every sample the
same measurement is also given to a tsr_rt Controller of the same horizon ("shadow"): each
pair of times is measured on the same state, one call after the other, the order alternating
from sample to sample (a call that follows a millisecond of IPOPT finds cold caches; the
split by order is in the JSON and the table). The ratio is
peer time / tsr_rt time per sample; the table gives the median of those ratios (and p10/p90).
The shadow keeps its own plan and previous control (its output is not applied), which stays
within the stated agreement of the applied control. tsr_rt's own closed-loop cost comes from a
run it drives itself from the same initial condition, for the same duration.

Closed-loop cost of a run: sum over the samples of x_k' Q x_k + du_k' R du_k, x_k the error
state (Eq. 4) of the plant at sample k, du_k = u_k - u_{k-1}, u_{-1} = 0.

(a) ``tsr_rt.baselines.IpoptController``: the OCP solved to convergence by CasADi + IPOPT
    every sample; its time is the wall time around the CasADi solver call.
(b) the condensed QP of each tsr_rt step (``Controller.last_qp()`` between ``feedback`` and
    ``prepare``), solved cold from the same data by daqp and by the project's own
    ``tsr_rt._testing.DenseQp``, both called from Python; each solver is timed ``reps`` times per
    QP, interleaved, and the minimum kept (the Python call overhead is in both).
(c) acados SQP-RTI (``bench/acados_peer.py``) when installed, else skipped with the reason.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from . import report


def _scen(N: int):
    import tsr_rt
    return dataclasses.replace(tsr_rt.Scenario.paper(), N=N)


def _err_state(s, sig, w):
    from tsr_rt import rotations as rot
    seq = rot.shortest(s.equilibrium_mrp())
    return np.concatenate([rot.shortest(rot.relative(rot.shortest(sig), seq)), w])


def _ratio_stats(r: np.ndarray) -> dict[str, float]:
    return {"median": report.pct(r, 50), "p10": report.pct(r, 10), "p90": report.pct(r, 90), "n": int(r.size)}


# ------------------------------------------------------------------------------------------
def tsr_own_run(N: int, sig0, w0, steps: int, qp_reps: int = 0) -> dict[str, Any]:
    """tsr_rt drives the plant. With qp_reps > 0, every step's condensed QP is also solved by
    DenseQp and daqp (b)."""
    import tsr_rt
    from tsr_rt import _core, _testing
    from tsr_rt.sim.simulate import make_plant

    s = _scen(N)
    ctrl = tsr_rt.Controller(s)
    plant = make_plant(s, 20)
    sig, w = sig0.copy(), w0.copy()
    X, U, t_step = [], [], []
    qp: dict[str, list] = {k: [] for k in ("dense", "daqp", "daqp_internal", "dz_dense_daqp", "dz_dense_ctrl",
                                           "it_dense", "it_daqp", "ok")}
    dense = None
    if qp_reps:
        import daqp
        n = 4 * N
        dense = _testing.DenseQp(n, 0)
        A0, e0 = np.zeros((0, n)), np.zeros(0)
    clock = time.perf_counter_ns
    for _ in range(steps):
        X.append(_err_state(s, sig, w))
        u, info = ctrl.feedback(sig, w)
        if qp_reps and info.ok:
            H, g, lb, ub, z = ctrl.last_qp()
            td, ta, tai = [], [], []
            for _r in range(qp_reps):
                t0 = clock()
                st_d, zd, _y, itd = dense.solve(H, g, lb, ub, A0, e0, e0, False, 1000)
                t1 = clock()
                za, _f, flag, dinfo = daqp.solve(H, g, A0, ub, lb)
                t2 = clock()
                td.append(t1 - t0)
                ta.append(t2 - t1)
                tai.append(dinfo["solve_time"] + dinfo["setup_time"])
            qp["dense"].append(min(td) * 1e-9)
            qp["daqp"].append(min(ta) * 1e-9)
            qp["daqp_internal"].append(min(tai))
            qp["dz_dense_daqp"].append(float(np.abs(np.asarray(zd) - np.asarray(za)).max()))
            qp["dz_dense_ctrl"].append(float(np.abs(np.asarray(zd) - z).max()))
            qp["it_dense"].append(int(itd))
            qp["it_daqp"].append(int(dinfo["iterations"]))
            qp["ok"].append(st_d == 0 and flag == 1)
        tp = ctrl.prepare()
        t_step.append(info.feedback_time + tp)
        U.append(u)
        sig, w = plant.advance(sig, w, u)
    X, U = np.array(X), np.array(U)
    return {"cost": report.closed_loop_cost(X, U, s.Q, s.R), "step": np.array(t_step),
            "qp": {k: np.array(v) for k, v in qp.items()} if qp_reps else None}


def shadow_run(peer, N: int, sig0, w0, steps: int, peer_times) -> dict[str, Any]:
    """``peer`` drives the plant; a tsr_rt Controller of horizon N is stepped on every state.
    ``peer_times(info, wall) -> dict`` extracts the peer's times [s] of one step."""
    import tsr_rt
    from tsr_rt.sim.simulate import make_plant

    s = _scen(N)
    shadow = tsr_rt.Controller(s)
    plant = make_plant(s, 20)
    sig, w = sig0.copy(), w0.copy()
    X, U, du = [], [], []
    rec: dict[str, list] = {}
    status_bad = 0
    clock = time.perf_counter_ns
    for i in range(steps):
        X.append(_err_state(s, sig, w))
        # The order alternates: what ran just before (the plant's Python, or a peer that sweeps
        # the caches for milliseconds) changes the next call's time.
        if i % 2 == 0:
            t0 = clock()
            u, pinfo = peer.step(sig, w)
            t1 = clock()
            ut, tinfo = shadow.step(sig, w)
            t2 = clock()
            tw_peer, tw_tsr = t1 - t0, t2 - t1
        else:
            t0 = clock()
            ut, tinfo = shadow.step(sig, w)
            t1 = clock()
            u, pinfo = peer.step(sig, w)
            t2 = clock()
            tw_peer, tw_tsr = t2 - t1, t1 - t0
        status_bad += int(pinfo.status != 0)
        for k, v in peer_times(pinfo, tw_peer * 1e-9).items():
            rec.setdefault("peer_" + k, []).append(v)
        rec.setdefault("tsr_step", []).append(tinfo.feedback_time + tinfo.prepare_time)
        rec.setdefault("tsr_feedback", []).append(tinfo.feedback_time)
        rec.setdefault("tsr_py_step", []).append(tw_tsr * 1e-9)
        rec.setdefault("peer_qp_iterations", []).append(pinfo.qp_iterations)
        du.append(float(np.abs(u - ut).max()))
        U.append(u)
        sig, w = plant.advance(sig, w, u)
    X, U = np.array(X), np.array(U)
    out = {k: np.array(v) for k, v in rec.items()}
    out.update(cost=report.closed_loop_cost(X, U, s.Q, s.R), du=np.array(du), nonzero_status=status_bad)
    return out


def _cat(runs: list[dict], key: str) -> np.ndarray:
    return np.concatenate([r[key] for r in runs])


# ------------------------------------------------------------------------------------------
def run_ipopt(ics, steps: int, own: dict[int, list], log=print) -> dict[str, Any]:
    try:
        from tsr_rt.baselines import IpoptController
    except ImportError as e:
        return {"skipped": f"tsr_rt.baselines does not import: {e}"}
    s = _scen(2)
    runs = []
    for ci, (sig0, w0) in enumerate(ics):
        peer = IpoptController(s)
        t0 = time.perf_counter()
        r = shadow_run(peer, 2, sig0, w0, steps, lambda info, wall: {"step": info.feedback_time, "wall": wall})
        runs.append(r)
        log(f"  IPOPT case {ci}: {steps} samples in {time.perf_counter() - t0:.1f} s, cost {r['cost']:.6g} "
            f"(tsr_rt own run {own[2][ci]['cost']:.6g})")
    ps, ts = _cat(runs, "peer_step"), _cat(runs, "tsr_step")
    return {
        "N": 2, "samples": int(ps.size), "what": "CasADi + IPOPT, converged (tol 1e-10), exact Hessian, warm start",
        "peer_step": report.stats(ps), "tsr_step": report.stats(ts),
        "ratio_step": _ratio_stats(ps / ts),
        "ratio_step_peer_first": _ratio_stats(_cat([{"r": (r["peer_step"] / r["tsr_step"])[0::2]} for r in runs], "r")),
        "ratio_step_tsr_first": _ratio_stats(_cat([{"r": (r["peer_step"] / r["tsr_step"])[1::2]} for r in runs], "r")),
        "ratio_step_vs_tsr_python_call": _ratio_stats(ps / _cat(runs, "tsr_py_step")),
        "qp_iterations": {"median": report.pct(_cat(runs, "peer_qp_iterations"), 50),
                          "max": int(_cat(runs, "peer_qp_iterations").max())},
        "nonzero_status_steps": int(sum(r["nonzero_status"] for r in runs)),
        "du_max": float(_cat(runs, "du").max()), "du_median": report.pct(_cat(runs, "du"), 50),
        "cost_peer": [r["cost"] for r in runs], "cost_tsr": [o["cost"] for o in own[2]],
    }


def run_qp(own: dict[int, list]) -> dict[str, Any]:
    try:
        import daqp  # noqa: F401
    except ImportError as e:
        return {"skipped": f"daqp is not installed ({e})"}
    qs = [o["qp"] for o in own[2]]
    d, a = np.concatenate([q["dense"] for q in qs]), np.concatenate([q["daqp"] for q in qs])
    ai = np.concatenate([q["daqp_internal"] for q in qs])
    ok = np.concatenate([q["ok"] for q in qs])
    return {
        "N": 2, "qps": int(d.size), "both_optimal": int(ok.sum()),
        "dense_call": report.stats(d), "daqp_call": report.stats(a), "daqp_internal": report.stats(ai),
        "ratio_daqp_over_dense": _ratio_stats(a / d),
        "dz_dense_daqp_max": float(np.concatenate([q["dz_dense_daqp"] for q in qs]).max()),
        "dz_dense_daqp_median": report.pct(np.concatenate([q["dz_dense_daqp"] for q in qs]), 50),
        "dz_dense_controller_max": float(np.concatenate([q["dz_dense_ctrl"] for q in qs]).max()),
        "iterations_dense": {"median": report.pct(np.concatenate([q["it_dense"] for q in qs]), 50),
                             "max": int(np.concatenate([q["it_dense"] for q in qs]).max())},
        "iterations_daqp": {"median": report.pct(np.concatenate([q["it_daqp"] for q in qs]), 50),
                            "max": int(np.concatenate([q["it_daqp"] for q in qs]).max())},
    }


def run_acados(ics, steps: int, own: dict[int, list], horizons=(2, 10),
               qp_solvers=("FULL_CONDENSING_HPIPM", "PARTIAL_CONDENSING_HPIPM"), log=print) -> dict[str, Any]:
    from . import acados_peer
    try:
        acados_peer.setup()
    except acados_peer.AcadosUnavailable as e:
        log(f"  acados skipped: {e}")
        return {"skipped": str(e)}
    out: dict[str, Any] = {"rows": [], "note": (
        "acados solves the same OCP with the state augmented by the previous control "
        "(x_aug = [x, u_prev], cost on x and on u - u_prev by LINEAR_LS), discrete RK4 dynamics "
        "(m substeps of the CasADi model's rk4_substep, p as acados parameters), Gauss-Newton, SQP_RTI "
        "split into preparation/feedback phases, shifted warm start")}
    for N in horizons:
        for qp in qp_solvers:
            try:
                peer = acados_peer.AcadosRti(_scen(N), qp_solver=qp, log=log)
            except acados_peer.AcadosUnavailable as e:
                log(f"  acados N={N} {qp} skipped: {e}")
                out["rows"].append({"N": N, "qp_solver": qp, "skipped": str(e)})
                continue
            runs = []
            t0 = time.perf_counter()
            for sig0, w0 in ics:
                peer.reset()
                runs.append(shadow_run(peer, N, sig0, w0, steps, lambda i, wall: {
                    "step": i.prepare_time + i.feedback_time, "feedback": i.feedback_time,
                    "prepare": i.prepare_time, "wall": i.prepare_wall + i.feedback_wall}))
            ps, ts = _cat(runs, "peer_step"), _cat(runs, "tsr_step")
            row = {
                "N": N, "qp_solver": qp, "samples": int(ps.size), "solver": peer.name,
                "build_s": peer.build_s, "from_cache": peer.cached,
                "peer_step": report.stats(ps), "peer_feedback": report.stats(_cat(runs, "peer_feedback")),
                "peer_prepare": report.stats(_cat(runs, "peer_prepare")),
                "peer_solve_calls_wall": report.stats(_cat(runs, "peer_wall")),
                "tsr_step": report.stats(ts), "tsr_feedback": report.stats(_cat(runs, "tsr_feedback")),
                "ratio_step": _ratio_stats(ps / ts),
                "ratio_step_peer_first": _ratio_stats(_cat([{"r": (r["peer_step"] / r["tsr_step"])[0::2]} for r in runs], "r")),
                "ratio_step_tsr_first": _ratio_stats(_cat([{"r": (r["peer_step"] / r["tsr_step"])[1::2]} for r in runs], "r")),
                "ratio_feedback": _ratio_stats(_cat(runs, "peer_feedback") / _cat(runs, "tsr_feedback")),
                "ratio_wall_vs_tsr_python_call": _ratio_stats(_cat(runs, "peer_wall") / _cat(runs, "tsr_py_step")),
                "qp_iterations": {"median": report.pct(_cat(runs, "peer_qp_iterations"), 50),
                                  "max": int(_cat(runs, "peer_qp_iterations").max())},
                "nonzero_status_steps": int(sum(r["nonzero_status"] for r in runs)),
                "du_max": float(_cat(runs, "du").max()), "du_median": report.pct(_cat(runs, "du"), 50),
                "cost_peer": [r["cost"] for r in runs], "cost_tsr": [o["cost"] for o in own[N]],
            }
            out["rows"].append(row)
            log(f"  acados N={N} {qp}: {ps.size} samples in {time.perf_counter() - t0:.1f} s, "
                f"median ratio {row['ratio_step']['median']:.2f}")
    return out


def run_peers(duration: float = 200.0, cases: int = 3, qp_reps: int = 5, acados_horizons=(2, 10),
              skip_ipopt: bool = False, skip_acados: bool = False, log=print) -> dict[str, Any]:
    s = _scen(2)
    steps = int(round(duration / s.dT))
    ics = report.initial_conditions(cases)
    horizons = sorted({2, *([] if skip_acados else acados_horizons)})
    own: dict[int, list] = {}
    for N in horizons:
        t0 = time.perf_counter()
        own[N] = [tsr_own_run(N, s0, w0, steps, qp_reps if N == 2 else 0) for s0, w0 in ics]
        log(f"  tsr_rt own runs N={N}: {cases} x {steps} samples in {time.perf_counter() - t0:.1f} s")
    res: dict[str, Any] = {
        "duration_s": duration, "steps_per_case": steps, "cases": cases, "qp_reps": qp_reps,
        "initial_rates_deg_s": [list(r) for r in report.INITIAL_RATES_DEG_S[:cases]],
        "tsr_own": {str(N): {"cost": [o["cost"] for o in own[N]], "step": report.stats(np.concatenate(
            [o["step"] for o in own[N]]))} for N in horizons},
    }
    res["qp"] = run_qp(own)
    res["ipopt"] = {"skipped": "--skip-ipopt"} if skip_ipopt else run_ipopt(ics, steps, own, log)
    res["acados"] = ({"skipped": "--skip-acados"} if skip_acados
                     else run_acados(ics, steps, own, acados_horizons, log=log))
    return res


# ------------------------------------------------------------------------------------------
def side_by_side(ac: dict[str, Any]) -> list[list[Any]]:
    """One row per horizon: tsr_rt's step median, acados' full and partial condensing step
    medians, and the ratio to the faster of the two (the one with the lower step median)."""
    us = 1e6
    by_n: dict[int, dict[str, dict[str, Any]]] = {}
    for r in ac.get("rows", []):
        if "skipped" not in r:
            by_n.setdefault(r["N"], {})[r["qp_solver"]] = r
    rows = []
    for N in sorted(by_n):
        opts = by_n[N]
        best = min(opts.values(), key=lambda r: r["peer_step"]["median"])
        full, part = opts.get("FULL_CONDENSING_HPIPM"), opts.get("PARTIAL_CONDENSING_HPIPM")
        rt = best["ratio_step"]
        rows.append([N, best["tsr_step"]["median"] * us,
                     full["peer_step"]["median"] * us if full else "-",
                     part["peer_step"]["median"] * us if part else "-",
                     "full" if best["qp_solver"].startswith("FULL") else "partial",
                     f"{rt['median']:.2f}x ({rt['p10']:.2f}-{rt['p90']:.2f})", "yes" if rt["median"] >= 3 else "NO"])
    return rows


def _costs(c_peer: list[float], c_tsr: list[float]) -> str:
    return " / ".join(f"{a:.5g} vs {b:.5g}" for a, b in zip(c_peer, c_tsr))


def peers_markdown(res: dict[str, Any]) -> str:
    us = 1e6
    rows = []
    ip = res["ipopt"]
    if "skipped" not in ip:
        rows.append(["IPOPT (converged)", 2, ip["samples"], ip["peer_step"]["median"] * us,
                     ip["peer_step"]["p99.9"] * us, ip["tsr_step"]["median"] * us,
                     f"{ip['ratio_step']['median']:.0f}x ({ip['ratio_step']['p10']:.0f}-{ip['ratio_step']['p90']:.0f})",
                     f"{ip['ratio_step_peer_first']['median']:.0f}x / {ip['ratio_step_tsr_first']['median']:.0f}x",
                     f"{ip['du_median']:.1e} / {ip['du_max']:.1e}", _costs(ip["cost_peer"], ip["cost_tsr"])])
    ac = res["acados"]
    if "skipped" not in ac:
        for r in ac["rows"]:
            if "skipped" in r:
                continue
            name = "acados SQP-RTI, " + ("full cond. HPIPM" if r["qp_solver"].startswith("FULL") else
                                         "partial cond. HPIPM (cond_N = N)")
            rows.append([name, r["N"], r["samples"], r["peer_step"]["median"] * us, r["peer_step"]["p99.9"] * us,
                         r["tsr_step"]["median"] * us,
                         f"{r['ratio_step']['median']:.2f}x ({r['ratio_step']['p10']:.2f}-{r['ratio_step']['p90']:.2f})",
                         f"{r['ratio_step_peer_first']['median']:.2f}x / {r['ratio_step_tsr_first']['median']:.2f}x",
                         f"{r['du_median']:.1e} / {r['du_max']:.1e}", _costs(r["cost_peer"], r["cost_tsr"])])
    text = [f"Peers: {res['cases']} initial conditions x {res['steps_per_case']} samples "
            f"({res['duration_s']:g} s closed loop each), peer drives the plant, tsr_rt stepped on the same states.\n",
            report.md_table(["peer", "N", "samples", "peer step median [us]", "peer step p99.9 [us]",
                             "tsr_rt step median [us]", "ratio peer/tsr_rt, median of pairs (p10-p90)",
                             "median ratio, peer called first / tsr_rt first",
                             "abs(u_peer - u_tsr) median / max",
                             "closed-loop cost per case: peer vs tsr_rt"], rows)]
    if "skipped" in ip:
        text.append(f"\nIPOPT skipped: {ip['skipped']}")
    else:
        text.append(f"\nIPOPT: {ip['what']}; time = wall around the CasADi solver call; iterations median "
                    f"{ip['qp_iterations']['median']:.0f}, max {ip['qp_iterations']['max']}; non-converged steps "
                    f"{ip['nonzero_status_steps']}; ratio to the tsr_rt *Python-call* step time: median "
                    f"{ip['ratio_step_vs_tsr_python_call']['median']:.0f}x.")
    if "skipped" in ac:
        text.append(f"\nacados skipped: {ac['skipped']}")
    else:
        side = side_by_side(ac)
        if side:
            text.append("\nSide by side (issue 12): step medians per horizon; the ratio is that of acados' faster "
                        "QP option at this N (lower step median), median of the per-sample ratios, and tsr_rt's "
                        "median is from the same paired run.\n\n" + report.md_table(
                            ["N", "tsr_rt step median [us]", "acados full cond. [us]", "acados partial cond. [us]",
                             "faster acados option", "ratio (median of pairs, p10-p90)", ">= 3x"], side))
        text.append("\nacados: " + ac["note"] + ". Times are acados' own `time_tot` of the two phases "
                    "(C clock), against tsr_rt's C++ clock.")
        ar = [r for r in ac["rows"] if "skipped" not in r]
        text.append("\n" + report.md_table(
            ["N", "QP solver", "acados feedback median [us]", "acados prepare median [us]",
             "tsr_rt feedback median [us]", "feedback ratio (median of pairs)",
             "ratio of Python-call times (acados solve() calls / tsr_rt step())", "acados QP it. median / max",
             "acados nonzero status"],
            [[r["N"], r["qp_solver"], r["peer_feedback"]["median"] * us, r["peer_prepare"]["median"] * us,
              r["tsr_feedback"]["median"] * us, f"{r['ratio_feedback']['median']:.1f}x",
              f"{r['ratio_wall_vs_tsr_python_call']['median']:.2f}x",
              f"{r['qp_iterations']['median']:.0f} / {r['qp_iterations']['max']}", r["nonzero_status_steps"]]
             for r in ar]))
        for r in ac["rows"]:
            if "skipped" in r:
                text.append(f"\nacados N={r['N']} {r['qp_solver']} skipped: {r['skipped']}")
    q = res["qp"]
    if "skipped" in q:
        text.append(f"\nQP peer skipped: {q['skipped']}")
    else:
        text.append(
            f"\nCondensed QP of every tsr_rt step (N = 2, n = 8, box constraints), {q['qps']} QPs, solved cold "
            f"from the same data (both optimal: {q['both_optimal']}); min of {res.get('qp_reps', 5)} "
            "interleaved Python calls each:\n\n"
            + report.md_table(
                ["solver", "median [us]", "p99 [us]", "p99.9 [us]", "max [us]", "iterations median / max"],
                [["tsr_rt DenseQp (Python call)", *(q["dense_call"][k] * us for k in ("median", "p99", "p99.9", "max")),
                  f"{q['iterations_dense']['median']:.0f} / {q['iterations_dense']['max']}"],
                 ["daqp (Python call)", *(q["daqp_call"][k] * us for k in ("median", "p99", "p99.9", "max")),
                  f"{q['iterations_daqp']['median']:.0f} / {q['iterations_daqp']['max']}"],
                 ["daqp (its setup + solve time)", *(q["daqp_internal"][k] * us
                                                     for k in ("median", "p99", "p99.9", "max")), ""]])
            + f"\n\nratio daqp / DenseQp (Python calls), median of pairs {q['ratio_daqp_over_dense']['median']:.2f}x "
              f"(p10 {q['ratio_daqp_over_dense']['p10']:.2f}, p90 {q['ratio_daqp_over_dense']['p90']:.2f}); "
              f"solution agreement max abs(z_DenseQp - z_daqp) {q['dz_dense_daqp_max']:.1e} (median "
              f"{q['dz_dense_daqp_median']:.1e}); DenseQp vs the controller's own (warm-started) solve: max "
              f"{q['dz_dense_controller_max']:.1e}.")
    return "\n".join(text)
