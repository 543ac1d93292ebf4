"""Uncertain dynamics: the ``adaptive`` option against a plant whose J and C are not the nominal.

The controller keeps the nominal scenario (``--scenario``, default ``recommended``); the plant
(:func:`tsr_rt.simulate`'s ``plant_scenario``) is off in J and C. Two mismatch sets, each run
from the ``tsr-rt compare`` initial conditions (the paper's plus K random ones,
:func:`tsr_rt.studies.compare.standard_initial_conditions`), with ``adaptive`` off and on:

* ``J x 1.3, C + 0.2 m``: the plant's J is 1.3 times the nominal (products of inertia
  included) and its C is the nominal plus 0.2 m on every axis (|dC| = 0.35 m): the case of
  issue 14's done-when.
* ``random +/-30 %, |dC| = 0.2 m``: for initial condition i, a plant drawn from
  ``numpy.random.default_rng([seed, i])``: principal moments scaled by U(0.7, 1.3) and products
  of inertia U(-0.3, 0.3) sqrt(J_ii J_jj), redrawn until physical
  (:func:`~tsr_rt.studies.montecarlo.draw.draw_inertia`), and C moved by 0.2 m in a uniformly
  random direction.

Settling is judged on the true state against the true plant's equilibrium: the point of the
plant's equilibrium circle (its lever arm) nearest to the nominal target, as the controller's
own rule gives it (``TensionTracker.set_arm``), so the settled state is the one where the
tether pulls through the true centre of mass. |x| = |[sigma_e, omega]| < 1e-2
(:data:`tsr_rt.metrics.SETTLE_TOL`); an unsettled run counts as the whole duration. A run
succeeds when it settles with status 0 at every step. Per set and option the table gives the
success rate, settling p50/p90, impulse p50/p90 (the integral of ||tau_F||_1 dt), the median
final estimation error (adaptive: the estimate the model uses) and the estimator's fallbacks.

``--navigation-noise``: the controller sees the Monte Carlo campaign's navigation noise
(:class:`~tsr_rt.studies.montecarlo.draw.Navigation` with the default
:class:`~tsr_rt.studies.montecarlo.draw.Perturbations`: attitude, rate and tension noise, a
stream per run); the plant keeps the truth. Off by default: the done-when of issue 14 is stated
without noise.

The figure follows the first case of the first set (paper initial condition) sample by sample:
the error of the J and C the model uses, and |x| against the true equilibrium with and without
adaptation.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from .. import _core, metrics, rotations
from ..geometry import lever_arm
from ..equilibria import tension_tracker
from ..scenario import Scenario
from .compare import DEFAULT_SEED, MAX_RATE_DEG_S, standard_initial_conditions
from .montecarlo.draw import Navigation, Perturbations, draw_inertia
from .pool import run_jobs

Arr = NDArray[np.float64]

NAMED = "J x 1.3, C + 0.2 m"
RANDOM = "random +/-30 %, |dC| = 0.2 m"
SETS = (NAMED, RANDOM)
NAMED_J_SCALE = 1.3      # plant J = this x nominal J
NAMED_C_OFFSET_M = 0.2   # plant C = nominal C + this on every axis [m]
RANDOM_J_REL = 0.3       # principal moments U(1 -/+ this), products U(-this, this) sqrt(J_ii J_jj)
RANDOM_C_OFFSET_M = 0.2  # |plant C - nominal C| [m], random direction
DEFAULT_DURATION = 300.0


def plant_for(nominal: Scenario, which: str, index: int, seed: int = DEFAULT_SEED) -> Scenario:
    """The plant of set ``which`` (:data:`NAMED` or :data:`RANDOM`) for initial condition
    ``index``: ``nominal`` with J and C replaced (the equilibrium recomputed for its geometry)."""
    J0, C0 = np.array(nominal.J), np.array(nominal.C)
    if which == NAMED:
        J, C = NAMED_J_SCALE * J0, C0 + NAMED_C_OFFSET_M
    elif which == RANDOM:
        rng = np.random.default_rng([int(seed), int(index)])
        J = draw_inertia(rng, J0, RANDOM_J_REL, RANDOM_J_REL)
        d = rng.standard_normal(3)
        C = C0 + RANDOM_C_OFFSET_M * d / np.linalg.norm(d)
    else:
        raise ValueError(f"unknown mismatch set {which!r}; one of {SETS}")
    return dataclasses.replace(nominal, J=J, C=C, sigma_eq=None, adaptive=False)


def true_target(nominal: Scenario, plant: Scenario) -> Arr:
    """The plant's equilibrium nearest to the nominal target (MRP): the controller's tension
    rule (C++ ``TensionTracker``) moved to the plant's lever arm."""
    tracker = tension_tracker(nominal)
    return np.array(tracker.set_arm(lever_arm(plant.C, plant.alpha, plant.beta, plant.l0)))


def noise_seed(seed: int, index: int) -> int:
    """The navigation-noise stream of initial condition ``index`` (the same with adaptive off
    and on)."""
    return int(np.random.SeedSequence([int(seed), int(index), 1]).generate_state(1, np.uint64)[0])


def _run_one(which: str, index: int, adaptive: bool, nominal: Scenario, plant: Scenario, sigma0: Arr,
             omega0: Arr, duration: float, record: bool, noise: int | None = None) -> dict[str, Any]:
    """One closed loop and its metrics; ``record``: also the per-sample estimation errors;
    ``noise``: the seed of the navigation noise (None: none)."""
    from ..controller import Controller
    from ..sim.simulate import simulate

    scen = dataclasses.replace(nominal, adaptive=adaptive)
    ctrl = Controller(scen)
    J_true, C_true = np.array(plant.J), np.array(plant.C)
    j_ref = float(np.linalg.eigvalsh(J_true).max())
    series: dict[str, list[float]] = {"J_error_rel": [], "C_error_m": []}

    def note(_k: int) -> None:
        series["J_error_rel"].append(float(np.abs(ctrl.inertia_estimate - J_true).max() / j_ref))
        series["C_error_m"].append(float(np.linalg.norm(ctrl.capture_point_estimate - C_true)))

    nav = None if noise is None else Navigation(noise, Perturbations())
    res = simulate(scen, duration, sigma0, omega0, controller=ctrl, plant_scenario=plant,
                   measurement=nav, on_step=note if record else None)
    target = true_target(nominal, plant)
    se = rotations.relative_rows(res.sigma, np.broadcast_to(target, res.sigma.shape))
    xn = metrics.x_norm(se, res.omega)
    st = metrics.settling_time(res.t, xn)
    settled = bool(np.isfinite(st))
    finite = bool(np.all(np.isfinite(res.u)) and np.all(np.isfinite(res.sigma)) and np.all(np.isfinite(res.omega)))
    out: dict[str, Any] = {
        "set": which, "case": int(index), "adaptive": bool(adaptive),
        "settled": settled,
        "settling_time_s": float(st) if settled else float(duration),
        "success": bool(settled and finite and not np.any(res.status)),
        "impulse_Nms": metrics.impulse(res.u, res.dT),
        "standing_thrust_Nm": metrics.standing_thrust(res.u, res.dT),
        "final_x_norm": float(xn[-1]),
        "max_x_norm_last_10pct": float(xn[int(0.9 * xn.size):].max()),
        "nonzero_status_steps": metrics.count(res.status),
        "final_J_error_rel": float(np.abs(ctrl.inertia_estimate - J_true).max() / j_ref),
        "final_C_error_m": float(np.linalg.norm(ctrl.capture_point_estimate - C_true)),
        "estimator": ctrl.estimator_counts,
        "plant_J": J_true, "plant_C": C_true,
    }
    if record:
        out["t"] = res.t
        out["x_norm"] = xn
        out.update({k: np.array(v) for k, v in series.items()})
    return out


def aggregate(runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Success rate, settling and impulse percentiles, median final estimation errors and the
    summed fallbacks of one (set, option) group of runs."""
    st = np.array([r["settling_time_s"] for r in runs], dtype=float)
    imp = np.array([r["impulse_Nms"] for r in runs], dtype=float)
    return {
        "runs": len(runs),
        "success": int(sum(r["success"] for r in runs)),
        "settled": int(sum(r["settled"] for r in runs)),
        "settling_p50_s": float(np.percentile(st, 50)),
        "settling_p90_s": float(np.percentile(st, 90)),
        "impulse_p50_Nms": float(np.percentile(imp, 50)),
        "impulse_p90_Nms": float(np.percentile(imp, 90)),
        "standing_thrust_p50_Nm": float(np.median([r["standing_thrust_Nm"] for r in runs])),
        "final_J_error_rel_p50": float(np.median([r["final_J_error_rel"] for r in runs])),
        "final_C_error_m_p50": float(np.median([r["final_C_error_m"] for r in runs])),
        "fallbacks": int(sum(r["estimator"]["fallbacks"] for r in runs)),
        "nonzero_status_steps": int(sum(r["nonzero_status_steps"] for r in runs)),
    }


def run(nominal: Scenario, initial_conditions: Sequence[tuple[Arr, Arr]], duration: float = DEFAULT_DURATION,
        *, seed: int = DEFAULT_SEED, sets: Sequence[str] = SETS, workers: int = 2, progress: Any = None,
        navigation_noise: bool = False) -> dict[str, Any]:
    """Every set x initial condition x {adaptive off, on}. Returns ``runs`` (per-run metrics),
    ``summary`` ({set: {"off": ..., "on": ...}} of :func:`aggregate`) and ``figure_runs`` (the
    recorded pair of the first case of the first set)."""
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be > 0, got {duration}")
    ics = [(np.asarray(s, float).copy(), np.asarray(w, float).copy()) for s, w in initial_conditions]
    if not ics:
        raise ValueError("adaptive study: no initial conditions")
    jobs = []
    for which in sets:
        for i, (s0, w0) in enumerate(ics):
            plant = plant_for(nominal, which, i, seed)
            for ad in (False, True):
                jobs.append((which, i, ad, nominal, plant, s0, w0, float(duration), which == sets[0] and i == 0,
                             noise_seed(seed, i) if navigation_noise else None))

    def done(_i: int, _r: Any) -> None:
        if progress is not None:
            progress.update(1)

    results = run_jobs(_run_one, jobs, workers=workers, on_result=done)
    summary = {which: {("on" if ad else "off"): aggregate([r for r in results if r["set"] == which and r["adaptive"] == ad])
                       for ad in (False, True)} for which in sets}
    figure_runs = {("on" if r["adaptive"] else "off"): r for r in results if "t" in r}
    runs = [{k: v for k, v in r.items() if k not in ("t", "x_norm", "J_error_rel", "C_error_m")} for r in results]
    return {"runs": runs, "summary": summary, "figure_runs": figure_runs}


def format_table(summary: dict[str, dict[str, dict[str, Any]]], fmt: str = "markdown") -> str:
    """The summary as a markdown or plain-text table, one row per set and option."""
    header = ["plant", "adaptive", "success", "settling p50 [s]", "settling p90 [s]", "impulse p50 [N m s]",
              "impulse p90 [N m s]", "standing thrust p50 [N m]", "final J error p50 [% of I_max]",
              "final C error p50 [m]", "fallbacks"]
    body = []
    for which, by in summary.items():
        for key in ("off", "on"):
            a = by[key]
            body.append([which, key, f"{a['success']}/{a['runs']}", f"{a['settling_p50_s']:.1f}",
                         f"{a['settling_p90_s']:.1f}", f"{a['impulse_p50_Nms']:.0f}", f"{a['impulse_p90_Nms']:.0f}",
                         f"{a['standing_thrust_p50_Nm']:.3g}",
                         f"{100 * a['final_J_error_rel_p50']:.3g}", f"{a['final_C_error_m_p50']:.3g}",
                         str(a["fallbacks"])])
    if fmt == "markdown":
        out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
        return "\n".join(out + ["| " + " | ".join(b) + " |" for b in body])
    widths = [max(len(h), *(len(b[j]) for b in body)) for j, h in enumerate(header)]
    out = ["  ".join(h.ljust(w) for h, w in zip(header, widths)), "  ".join("-" * w for w in widths)]
    return "\n".join(out + ["  ".join(c.ljust(w) for c, w in zip(b, widths)) for b in body])


def save_estimation_figure(figure_runs: dict[str, dict[str, Any]], path: str | Path, title: str) -> Path:
    """Estimation error over time of the recorded pair (:func:`run`): max |J_model - J_true|
    over the entries in % of the plant's largest principal moment, |C_model - C_true| [m], and
    |x| against the true equilibrium, with adaptation (solid) and without (dashed)."""
    from matplotlib.figure import Figure

    if set(figure_runs) != {"off", "on"}:
        raise ValueError("save_estimation_figure needs the recorded runs with adaptive off and on")
    fig = Figure(figsize=(8, 8))
    axes = fig.subplots(3, 1, sharex=True)
    floor = {"J": 1e-4, "C": 1e-5, "x": 1e-6}
    for key, style in (("on", dict(color="C0", lw=1.8, label="adaptive")),
                       ("off", dict(color="C1", lw=1.2, ls="--", label="nominal (adaptive off)"))):
        r = figure_runs[key]
        axes[0].semilogy(r["t"], np.maximum(100 * r["J_error_rel"], floor["J"]), **style)
        axes[1].semilogy(r["t"], np.maximum(r["C_error_m"], floor["C"]), **style)
        axes[2].semilogy(r["t"], np.maximum(r["x_norm"], floor["x"]), **style)
    axes[2].axhline(metrics.SETTLE_TOL, color="k", ls=":", lw=0.8)
    axes[0].set_ylabel(f"max |J - J_true| [% of I_max]\n(floor {floor['J']:g})")
    axes[1].set_ylabel(f"|C - C_true| [m]\n(floor {floor['C']:g})")
    axes[2].set_ylabel("|x| vs true equilibrium\n(dotted: settling tolerance)")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3, which="both")
    axes[0].legend(loc="upper right", fontsize=9)
    axes[0].set_title(title)
    fig.tight_layout()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110)
    return p


# ---------------------------------------------------------------------------------------------
PROG = "tsr-rt adaptive"


def build_parser(p: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    """The arguments of ``tsr-rt adaptive`` (added to ``p`` if given)."""
    from .. import cli_args as ca

    p = p or ca.Parser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="recommended", metavar="PRESET|FILE",
                   help="the controller's nominal model: 'paper', 'recommended' (docs/parameters.md) or "
                        "the path of a scenario TOML file (default: recommended)")
    ca.add_duration(p, DEFAULT_DURATION, "simulated time per run")
    p.add_argument("--cases", type=ca.integer(0, 100_000), default=20, metavar="K",
                   help="random initial conditions besides the paper's, 0 <= K (default 20)")
    p.add_argument("--seed", type=ca.integer(0, 2**63 - 1), default=DEFAULT_SEED,
                   help=f"of the random initial conditions and plants, >= 0 (default {DEFAULT_SEED})")
    p.add_argument("--navigation-noise", type=ca.boolean, default=False, metavar="BOOL",
                   help="the Monte Carlo campaign's navigation noise on the controller's measurements "
                        "(attitude, rate, tension), true/false (default false)")
    ca.add_workers(p, min(2, ca.default_workers()), "worker processes")
    ca.add_out(p, "adaptive_out")
    ca.add_quiet(p)
    return p


def run_adaptive_cli(args: argparse.Namespace | Sequence[str] | None = None,
                     argv: Sequence[str] | None = None) -> int:
    """``tsr-rt adaptive [--scenario S] [--duration S] [--cases K] [--seed S]
    [--navigation-noise BOOL] [--workers N] [--out DIR] [--quiet]``: both mismatch sets from the paper's initial condition plus K random
    ones, adaptive off and on; prints the table and writes adaptive.md, adaptive.json,
    adaptive_estimation.png, scenario.toml (the nominal model) and manifest.json in DIR. Exit
    status 1 when no run succeeded."""
    from .. import __version__
    from .. import cli_args as ca
    from ..outputs import write_json, write_run_record
    from ..progress import bar

    if args is None or not isinstance(args, argparse.Namespace):
        argv = list(sys.argv[1:] if args is None else args)
        args = build_parser().parse_args(argv)
        argv = ["adaptive", *argv]
    nominal = dataclasses.replace(ca.scenario(args.scenario), adaptive=False)
    ics = standard_initial_conditions(args.cases, args.seed)
    log = ca.log(args.quiet)
    n_runs = len(SETS) * len(ics) * 2
    log(f"adaptive: {len(SETS)} plants x {len(ics)} initial conditions x adaptive off/on, "
        f"{args.duration:g} s, {args.workers} worker process(es)")
    t0 = time.perf_counter()
    with bar(n_runs, "adaptive", enabled=not args.quiet, unit="run") as pb:
        out_data = run(nominal, ics, args.duration, seed=args.seed, workers=args.workers, progress=pb,
                       navigation_noise=args.navigation_noise)
    wall = time.perf_counter() - t0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig = save_estimation_figure(out_data["figure_runs"], out / "adaptive_estimation.png",
                                 f"Plant {NAMED}, paper initial condition: error of the model's J and C")
    head = (f"tsr-rt adaptive: nominal model '{args.scenario}', {len(ics)} initial conditions (paper's + "
            f"{args.cases} random, seed {args.seed}, rates <= {MAX_RATE_DEG_S:g} deg/s), {args.duration:g} s "
            f"runs, {'the Monte Carlo navigation noise' if args.navigation_noise else 'no measurement noise'}; settling (|x| < {metrics.SETTLE_TOL:g}) against the true plant's equilibrium, an unsettled "
            f"run counted as {args.duration:g} s. tsr_rt {__version__}, wall {wall:.0f} s.")
    table_md = format_table(out_data["summary"], "markdown")
    (out / "adaptive.md").write_text(f"# Uncertain dynamics: adaptive off and on\n\n{head}\n\n{table_md}\n\n"
                                     f"Figure: `{fig.name}`\n")
    write_json(out / "adaptive.json", {"duration_s": args.duration, "seed": args.seed, "cases": args.cases,
                                       "navigation_noise": args.navigation_noise,
                                       "wall_s": wall, "summary": out_data["summary"], "runs": out_data["runs"]})
    success = sum(r["success"] for r in out_data["runs"])
    record = write_run_record(out, nominal, argv, kind="adaptive",
                              result={"runs": n_runs, "success": success})
    print(head)
    print(format_table(out_data["summary"], "plain"))
    print(f"wrote {out / 'adaptive.md'}, {out / 'adaptive.json'}, {fig}, {', '.join(str(r) for r in record)}")
    if success == 0:
        return ca.fail(PROG, "no run succeeded")
    return 0


if __name__ == "__main__":
    sys.exit(run_adaptive_cli(sys.argv[1:]))
