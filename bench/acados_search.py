"""acados at its best: the fastest configuration of ``bench/acados_peer.py`` per horizon (issue 26).

Per horizon N, from the paper's start (the first initial condition of bench/report.py):

1. **Screening.** Each configuration runs alone, ``steps`` samples on its own plant: the compiled
   variants (constants parametric or folded, control u or du, full or partial condensing), each
   with HPIPM's modes BALANCE, SPEED, SPEED_ABS and warm start 0 or 1; then, on the best
   partial-condensing configuration, the condensing horizons N/2 and N/5; then, on the best
   configuration so far, the QP iteration limits 20 and 10. A configuration is eligible when its
   closed-loop cost is within ``COST_TOLERANCE`` of tsr_rt's over the same samples.
2. **Paired.** The ``finalists`` eligible configurations with the lowest screening medians run
   against tsr_rt (the Python Controller) by the block protocol of bench/paired.py; the peer at N
   is the one with the lowest median ratio (the one most favourable to acados). If no
   configuration is eligible, the fastest ones run all the same, and the table says so.
3. **The two models.** The peer runs again by the same protocol against tsr_rt through its C
   API (bench/c_api_peer.py), once on the generic model and once on the paper mission's
   specialised model (cpp/generated/fixed_paper).

Times are each side's own clock: acados' ``time_tot`` of its two phases (1 us resolution),
tsr_rt's steady clock (``info.feedback_time + info.prepare_time``).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

from . import acados_peer as ap
from . import paired, report

# The criterion: the peer's closed loop must be as good as tsr_rt's, to 0.1 %.
COST_TOLERANCE = 1e-3
MODES = ("BALANCE", "SPEED", "SPEED_ABS")
COMPILED = (("parametric", "u", "full"), ("parametric", "u", "partial"), ("folded", "u", "full"),
            ("folded", "u", "partial"), ("folded", "du", "full"), ("folded", "du", "partial"))


def tsr_step(scenario):
    """A tsr_rt Controller of the scenario as a paired.Step."""
    import tsr_rt
    c = tsr_rt.Controller(scenario)

    def step(sig, w):
        u, i = c.step(sig, w)
        return u, i.feedback_time + i.prepare_time, i.status
    return step


def acados_step(peer: ap.AcadosRti):
    peer.reset()

    def step(sig, w):
        u, i = peer.step(sig, w)
        return u, i.prepare_time + i.feedback_time, i.status
    return step


def _scenario(N: int):
    import tsr_rt
    return dataclasses.replace(tsr_rt.Scenario.paper(), N=N)


def search(N: int, steps: int = 1000, block: int = 25, finalists: int = 3, c_api_libs=None,
           log=print) -> dict[str, Any]:
    """Screen acados' configurations at horizon N, then pair the finalists with tsr_rt, then the
    peer with tsr_rt's C API on each library of ``c_api_libs`` ({model name: stepper library})."""
    s = _scenario(N)
    sig0, w0 = report.initial_conditions(1)[0]
    tsr = paired.solo(tsr_step(s), s, sig0, w0, steps)
    solvers: dict[tuple[str, str, str], ap.AcadosRti] = {}
    rows: list[dict[str, Any]] = []

    def screen(cfg: ap.AcadosConfig) -> dict[str, Any]:
        key = (cfg.constants, cfg.control, cfg.condensing)
        if key not in solvers:
            solvers[key] = ap.AcadosRti(s, dataclasses.replace(cfg), log=log)
        peer = solvers[key]
        peer.configure(cfg)
        r = paired.solo(acados_step(peer), s, sig0, w0, steps)
        row = {"config": dataclasses.asdict(peer.config), "label": peer.config.label(N), "solver": peer.name,
               "build_s": peer.build_s, "from_cache": peer.cached, "step": r["step"], "cost": r["cost"],
               "cost_rel": r["cost"] / tsr["cost"] - 1.0, "nonzero_status": r["nonzero_status"]}
        row["eligible"] = abs(row["cost_rel"]) <= COST_TOLERANCE
        rows.append(row)
        return row

    t0 = time.perf_counter()
    for const, ctrl, cond in COMPILED:
        for mode in MODES:
            for warm in (0, 1):
                screen(ap.AcadosConfig(constants=const, control=ctrl, condensing=cond, hpipm_mode=mode,
                                       warm_start=warm))

    def best(cands):
        ok = [r for r in cands if r["eligible"]]
        return min(ok, key=lambda r: r["step"]["median"]) if ok else None

    bp = best([r for r in rows if r["config"]["condensing"] == "partial"])
    if bp:
        for cn in sorted({max(1, N // 2), max(1, N // 5)} - {N}):
            screen(ap.AcadosConfig(**{**bp["config"], "cond_N": cn}))
    b = best(rows)
    if b:
        for it in (20, 10):
            screen(ap.AcadosConfig(**{**b["config"], "iter_max": it}))
    log(f"  acados N={N}: {len(rows)} configurations screened in {time.perf_counter() - t0:.0f} s")

    # With none within the cost tolerance the fastest still runs, flagged: a slower closed loop
    # is still the peer's time, and the table must say what was found.
    pool = [r for r in rows if r["eligible"]] or rows
    fin = sorted(pool, key=lambda r: r["step"]["median"])[:finalists]
    pairs_n = max(1, steps // block)
    results = []
    for r in fin:
        cfg = ap.AcadosConfig(**r["config"])
        peer = solvers[(cfg.constants, cfg.control, cfg.condensing)]
        peer.configure(cfg)
        pr = paired.paired_blocks(acados_step(peer), tsr_step(s), s, sig0, w0, block, pairs_n)
        pr.update(label=r["label"], config=r["config"], solver=r["solver"], eligible=r["eligible"])
        results.append(pr)
        log(f"  acados N={N} paired, {r['label']}: ratio {pr['ratio']['median']:.2f}x "
            f"(p10-p90 {pr['ratio']['p10']:.2f}-{pr['ratio']['p90']:.2f}), p99 {pr['ratio_p99']:.2f}x")
    peer_row = min(results, key=lambda p: p["ratio"]["median"]) if results else None
    models: dict[str, Any] = {}
    if peer_row is not None:
        from .c_api_peer import CApiStepper
        cfg = ap.AcadosConfig(**peer_row["config"])
        peer = solvers[(cfg.constants, cfg.control, cfg.condensing)]
        for name, lib in (c_api_libs or {}).items():
            peer.configure(cfg)
            pr = paired.paired_blocks(acados_step(peer), CApiStepper(lib, N), s, sig0, w0, block, pairs_n)
            models[name] = pr
            log(f"  acados N={N} against the C API on the {name} model: ratio {pr['ratio']['median']:.2f}x "
                f"(p10-p90 {pr['ratio']['p10']:.2f}-{pr['ratio']['p90']:.2f}), p99 {pr['ratio_p99']:.2f}x")
    return {"N": N, "steps": steps, "tsr_solo": tsr, "screened": rows, "paired": results, "peer": peer_row,
            "models": models}
