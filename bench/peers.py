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
(c) acados SQP-RTI (``bench/acados_peer.py``) when installed, else skipped with the reason: not
    paired sample by sample but at its best, per horizon (``bench/acados_search.py``), and timed
    by the block protocol of ``bench/paired.py``.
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


# ------------------------------------------------------------------------------------------
def tsr_own_run(N: int, sig0, w0, steps: int, qp_reps: int = 0) -> dict[str, Any]:
    """tsr_rt drives the plant. With qp_reps > 0, every step's condensed QP is also solved by
    DenseQp and daqp (b)."""
    import tsr_rt
    from tsr_rt import _testing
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
        "ratio_step": report.ratio_stats(ps / ts),
        "ratio_step_peer_first": report.ratio_stats(_cat([{"r": (r["peer_step"] / r["tsr_step"])[0::2]} for r in runs], "r")),
        "ratio_step_tsr_first": report.ratio_stats(_cat([{"r": (r["peer_step"] / r["tsr_step"])[1::2]} for r in runs], "r")),
        "ratio_step_vs_tsr_python_call": report.ratio_stats(ps / _cat(runs, "tsr_py_step")),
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
        "ratio_daqp_over_dense": report.ratio_stats(a / d),
        "dz_dense_daqp_max": float(np.concatenate([q["dz_dense_daqp"] for q in qs]).max()),
        "dz_dense_daqp_median": report.pct(np.concatenate([q["dz_dense_daqp"] for q in qs]), 50),
        "dz_dense_controller_max": float(np.concatenate([q["dz_dense_ctrl"] for q in qs]).max()),
        "iterations_dense": {"median": report.pct(np.concatenate([q["it_dense"] for q in qs]), 50),
                             "max": int(np.concatenate([q["it_dense"] for q in qs]).max())},
        "iterations_daqp": {"median": report.pct(np.concatenate([q["it_daqp"] for q in qs]), 50),
                            "max": int(np.concatenate([q["it_daqp"] for q in qs]).max())},
    }


def run_acados(horizons=(2, 10), steps: int = 1000, block: int = 25, finalists: int = 3,
               log=print) -> dict[str, Any]:
    """acados at its best per horizon (bench/acados_search.py): screening, then the paired block
    protocol (bench/paired.py) against tsr_rt."""
    from . import acados_peer, acados_search, c_api_peer
    try:
        acados_peer.setup()
    except acados_peer.AcadosUnavailable as e:
        log(f"  acados skipped: {e}")
        return {"skipped": str(e)}
    libs = {name: c_api_peer.build(name, log) for name in c_api_peer.MODELS}
    out: dict[str, Any] = {"rows": [], "searches": [], "steps": steps, "block": block, "finalists": finalists,
                           "cost_tolerance": acados_search.COST_TOLERANCE}
    for N in horizons:
        try:
            r = acados_search.search(N, steps, block, finalists, libs, log)
        except acados_peer.AcadosUnavailable as e:
            log(f"  acados N={N} skipped: {e}")
            out["rows"].append({"N": N, "skipped": str(e)})
            continue
        out["searches"].append(r)
        pk = r["peer"]
        if pk is None:
            out["rows"].append({"N": N, "skipped": "no acados configuration ran"})
            continue
        out["rows"].append({"N": N, "qp_solver": pk["label"] + ("" if pk["eligible"] else
                                                                  f" (cost outside {acados_search.COST_TOLERANCE * 100:g} % of tsr_rt's)"), "solver": pk["solver"], "ratio_step": pk["ratio"],
                            "ratio_p99": pk["ratio_p99"], "ratio_max": pk["ratio_max"], "peer_step": pk["a_step"],
                            "tsr_step": pk["b_step"], "cost_peer": pk["a_cost"], "cost_tsr": pk["b_cost"],
                            "peer_nonzero_status": pk["a_nonzero_status"],
                            "models": {k: {"ratio_step": m["ratio"], "ratio_p99": m["ratio_p99"],
                                           "ratio_max": m["ratio_max"], "tsr_step": m["b_step"],
                                           "peer_step": m["a_step"], "cost_tsr": m["b_cost"],
                                           "nonzero_status": m["b_nonzero_status"]}
                                       for k, m in r["models"].items()}})
    return out


def run_peers(duration: float = 200.0, cases: int = 3, qp_reps: int = 5, acados_horizons=(2, 10),
              skip_ipopt: bool = False, skip_acados: bool = False, log=print) -> dict[str, Any]:
    s = _scen(2)
    steps = int(round(duration / s.dT))
    ics = report.initial_conditions(cases)
    horizons = [2]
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
                     else run_acados(acados_horizons, log=log))
    return res


# ------------------------------------------------------------------------------------------
def side_by_side(ac: dict[str, Any]) -> list[list[Any]]:
    """One row per horizon: acados' fastest configuration against tsr_rt, by the paired protocol."""
    us = 1e6
    rows = []
    for r in ac.get("rows", []):
        if "skipped" in r:
            rows.append([r["N"], "-", "-", r["skipped"], "-", "-", "-", "-"])
            continue
        rt = r["ratio_step"]
        rows.append([r["N"], r["tsr_step"]["median"] * us, r["peer_step"]["median"] * us, r["qp_solver"],
                     f"{rt['median']:.2f}x ({rt['p10']:.2f}-{rt['p90']:.2f})",
                     f"{r['tsr_step']['p99'] * us:.0f} / {r['peer_step']['p99'] * us:.0f} ({r['ratio_p99']:.2f}x)",
                     f"{r['tsr_step']['max'] * us:.0f} / {r['peer_step']['max'] * us:.0f} ({r['ratio_max']:.2f}x)",
                     f"{r['cost_peer'] / r['cost_tsr'] - 1:+.1e}"])
    return rows


def screening_table(search: dict[str, Any]) -> str:
    """Every configuration screened at one N, fastest first."""
    us = 1e6
    rows = [[r["label"], r["step"]["median"] * us, r["step"]["p99"] * us, r["step"]["max"] * us,
             f"{r['cost_rel']:+.1e}", r["nonzero_status"], "yes" if r["eligible"] else "no"]
            for r in sorted(search["screened"], key=lambda r: r["step"]["median"])]
    t = search["tsr_solo"]["step"]
    rows.insert(0, ["**tsr_rt**", t["median"] * us, t["p99"] * us, t["max"] * us, "0", search["tsr_solo"]
                    ["nonzero_status"], "-"])
    return report.md_table(["configuration", "step median [us]", "p99 [us]", "max [us]",
                            "cost vs tsr_rt", "nonzero status", "eligible"], rows)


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
        text.append(
            f"\nacados at its best (bench/acados_search.py): per N, every configuration screened alone for "
            f"{ac['steps']} samples from the paper's start; the {ac['finalists']} fastest whose closed-loop cost is "
            f"within {ac['cost_tolerance'] * 100:g} % of tsr_rt's then run against tsr_rt in alternating blocks of {ac['block']} samples, each "
            "on its own plant (bench/paired.py); the peer is the finalist with the lowest median ratio. Ratio = "
            "acados / tsr_rt, median of the block-pair ratios (p10-p90); times are each side's own clock.\n\n"
            + report.md_table(["N", "tsr_rt step median [us]", "acados step median [us]", "acados configuration",
                               "ratio (median of block pairs, p10-p90)", "p99 tsr_rt / acados [us] (ratio)",
                               "max tsr_rt / acados [us] (ratio)", "acados cost vs tsr_rt"], side_by_side(ac)))
        mrows = []
        for r in ac["rows"]:
            for name, m in r.get("models", {}).items():
                rt = m["ratio_step"]
                mrows.append([r["N"], name, m["tsr_step"]["median"] * 1e6, m["peer_step"]["median"] * 1e6,
                              f"{rt['median']:.2f}x ({rt['p10']:.2f}-{rt['p90']:.2f})", f"{m['ratio_p99']:.2f}x",
                              f"{m['ratio_max']:.2f}x", m["nonzero_status"]])
        if mrows:
            text.append("\nThe same peer against tsr_rt through its C API (bench/c_api_peer.py), on the generic "
                        "model and on the paper mission's specialised one (cpp/generated/fixed_paper), by the "
                        "same protocol:\n\n" + report.md_table(
                            ["N", "tsr_rt model", "tsr_rt step median [us]", "acados step median [us]",
                             "ratio (median of block pairs, p10-p90)", "p99 ratio", "max ratio",
                             "tsr_rt nonzero status"], mrows))
        for sr in ac["searches"]:
            text.append(f"\nScreening at N = {sr['N']} ({sr['steps']} samples each):\n\n" + screening_table(sr))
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
