"""Compare formulations (presets) of the controller on the same initial conditions.

Every preset runs the closed loop (:func:`tsr_rt.simulate`: the C++ SQP-RTI controller on the
independent Python plant) from every initial condition for the same duration, and the run is
reduced to the metrics of :data:`METRICS`:

* ``settling_time_s``: first time after which |x| = |[sigma_e, omega]| stays below 1e-2
  (``SimResult.settling_time``). A run that is not settled at the end counts as the whole
  ``duration`` in the statistics (``settled`` says which runs did), so an unsettled run is never
  better than a settled one and the median stays defined.
* ``impulse_Nms``: thruster impulse, the integral of ||tau_F||_1 dt (sum over the samples of
  the held control times dT).
* ``peak_thrust_Nm``: max over the run and the axes of |tau_F|.
* ``final_dl_m``: Delta-l applied at the last sample.
* ``standing_thrust_Nm``: max |tau_F| (over axes) over the last 5 s: the thrust still spent at
  the end of the run.
* ``peak_tm_speed_m_s``: max_n |dl(n) - dl(n-1)| / dT, with dl(-1) = 0 (the controller starts
  from the previous control 0), the tethered-manipulator speed the run demanded.
* ``worst_step_time_us``: max over the run of the C++ prepare + feedback time of one step.
  Measured while other runs may load the other core (``processes`` > 1): a jitter figure, not
  the latency bench (``python -m bench``).
* ``nonzero_status_steps``: steps whose controller status was not 0.

Per preset the rows give every initial condition and two aggregates over them: ``median``
(the median of each metric; ``settled`` is the count of settled runs) and ``worst`` (the
largest settling time, impulse, peak thrust, |final dl|, standing thrust, TM speed and step
time; the total of the nonzero status steps).

``run_compare_cli`` runs the standard comparison behind ``tsr-rt compare``: the paper preset,
the recommended preset and variants, on the paper's initial condition (at rest aligned with
LVLH, docs/paper.md) plus K random ones (:func:`random_initial_conditions`).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import metrics, rotations
from ..scenario import Scenario
from ..schema import PARAMS
from ..metrics import SETTLE_TOL, STANDING_WINDOW_S
from ..sim.simulate import SimResult, simulate
from .pool import run_jobs

Arr = NDArray[np.float64]
InitialCondition = tuple[Arr, Arr]  # (sigma0 MRP LVLH -> body, omega0 [rad/s])

DEFAULT_SEED = 20240607  # of the random initial conditions of the standard comparison
MAX_RATE_DEG_S = 5.0     # random initial body rates: |omega0| uniform in [0, 5] deg/s

# (key, column header, unit) in table order.
METRICS: tuple[tuple[str, str, str], ...] = (
    ("settling_time_s", "settling", "s"),
    ("impulse_Nms", "impulse ∫‖τF‖₁dt", "N m s"),
    ("peak_thrust_Nm", "peak thrust", "N m"),
    ("final_dl_m", "final Δl", "m"),
    ("standing_thrust_Nm", "standing thrust", "N m"),
    ("peak_tm_speed_m_s", "peak TM speed", "m/s"),
    ("worst_step_time_us", "worst step", "us"),
    ("nonzero_status_steps", "status≠0", "steps"),
)


# ---------------------------------------------------------------------------------------------
# Initial conditions
def paper_initial_condition() -> InitialCondition:
    """At rest, aligned with LVLH (sigma = 0, omega = 0): 52 deg from the equilibrium (docs/paper.md)."""
    return np.zeros(3), np.zeros(3)


def random_initial_conditions(k: int, seed: int = DEFAULT_SEED,
                              max_rate_deg_s: float = MAX_RATE_DEG_S) -> list[InitialCondition]:
    """k random (sigma0, omega0): attitudes uniform over all rotations (a normalised Gaussian
    quaternion, as the MRP with |sigma| <= 1), body rates of uniformly random direction and
    magnitude uniform in [0, max_rate_deg_s] deg/s. Deterministic for a seed."""
    if k < 0:
        raise ValueError(f"k must be >= 0, got {k}")
    rng = np.random.default_rng(seed)
    out: list[InitialCondition] = []
    for _ in range(k):
        sigma0 = rotations.random_attitude(rng)
        d = rng.standard_normal(3)
        d /= np.linalg.norm(d)
        omega0 = np.radians(rng.uniform(0.0, max_rate_deg_s)) * d
        out.append((sigma0, omega0))
    return out


def standard_initial_conditions(k: int, seed: int = DEFAULT_SEED) -> list[InitialCondition]:
    """The paper's initial condition followed by k random ones."""
    return [paper_initial_condition(), *random_initial_conditions(k, seed)]


def describe_initial_condition(ic: InitialCondition) -> str:
    """'att 123.4 deg from LVLH, |w| 3.21 deg/s'."""
    sigma0, omega0 = ic
    ang = np.degrees(4.0 * np.arctan(np.linalg.norm(rotations.shortest(sigma0))))
    return f"att {ang:.1f} deg from LVLH, |w| {np.degrees(np.linalg.norm(omega0)):.2f} deg/s"


# ---------------------------------------------------------------------------------------------
# Presets
def recommended() -> Scenario:
    """``Scenario.recommended()``; a clear error while the package does not define it yet."""
    f = getattr(Scenario, "recommended", None)
    if f is None:
        raise RuntimeError("Scenario.recommended() is not defined in this version of tsr_rt "
                           "(see bench/tune_recommended.py for how it is chosen)")
    return f()


def standard_presets(rec: Scenario | None = None) -> dict[str, Scenario]:
    """The presets of ``tsr-rt compare``: paper, recommended, each field in which the
    recommended preset differs from the paper (other than N) alone on the paper preset
    ("paper + <field>"), the recommended preset at the other horizons of N = 2, 10, 50, and the
    recommended preset with equilibrium-set tracking.

    ``rec`` defaults to :func:`recommended`."""
    p = Scenario.paper()
    r = recommended() if rec is None else rec
    rep = dataclasses.replace
    out = {"paper": p, "recommended": r}
    paper_values, rec_values = p.to_dict(), r.to_dict()
    for name in (f.name for f in PARAMS):
        if name != "N" and rec_values[name] != paper_values[name]:
            out[f"paper + {name}"] = rep(p, **{name: getattr(r, name)})
    for n in (2, 10, 50):
        if n != r.N:
            out[f"recommended N = {n}"] = rep(r, N=n)
    # Beyond the paper, off in both presets: the target is any point of the equilibrium circle.
    out["recommended + track_equilibrium_set"] = rep(r, track_equilibrium_set=True)
    return out


# ---------------------------------------------------------------------------------------------
# One run
def case_metrics(res: SimResult, duration: float | None = None,
                 standing_window: float = STANDING_WINDOW_S) -> dict[str, Any]:
    """The metrics of one closed-loop run (see the module docstring; :mod:`tsr_rt.metrics`)."""
    dT = float(res.dT)
    u = res.u
    st = res.settling_time(SETTLE_TOL)
    settled = bool(np.isfinite(st))
    dur = float(res.t.size * dT) if duration is None else float(duration)
    return {
        "settled": settled,
        "settling_time_s": float(st) if settled else dur,
        "impulse_Nms": metrics.impulse(u, dT),
        "peak_thrust_Nm": metrics.peak_thrust(u),
        "final_dl_m": metrics.final_dl(u),
        "standing_thrust_Nm": metrics.standing_thrust(u, dT, standing_window),
        "peak_tm_speed_m_s": metrics.peak_tm_speed(u, dT),
        "max_dl_step_m": metrics.max_dl_step(u),
        **metrics.step_times_us(res.prepare_time, res.feedback_time),
        "nonzero_status_steps": metrics.count(res.status),
        "final_x_norm": float(res.x_norm[-1]),
    }


def _run_one(name: str, scen: Scenario, i: int, sigma0: Arr, omega0: Arr, duration: float, keep: bool
             ) -> tuple[str, int, dict[str, Any], SimResult | None]:
    res = simulate(scen, duration, sigma0, omega0)
    return name, i, case_metrics(res, duration), (res if keep else None)


# ---------------------------------------------------------------------------------------------
@dataclass
class CompareRun:
    """What :func:`run` measured: ``metrics[name][i]`` per preset and initial condition,
    ``results[name]`` the full SimResult of the kept initial condition, ``rows`` the table."""

    names: list[str]
    initial_conditions: list[InitialCondition]
    duration: float
    metrics: dict[str, list[dict[str, Any]]]
    results: dict[str, SimResult] = field(default_factory=dict)
    wall_s: float = 0.0
    rows: list[dict[str, Any]] = field(default_factory=list)


def aggregate(per_case: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """{'median': ..., 'worst': ...} over the initial conditions of one preset."""
    med: dict[str, Any] = {"settled": int(sum(m["settled"] for m in per_case))}
    worst: dict[str, Any] = {"settled": med["settled"]}
    for k, _, _ in METRICS:
        v = np.array([m[k] for m in per_case], dtype=float)
        if k == "nonzero_status_steps":
            med[k] = int(np.median(v))
            worst[k] = int(v.sum())
        elif k == "final_dl_m":
            med[k] = float(np.median(v))
            worst[k] = float(v[np.argmax(np.abs(v))])
        else:
            med[k] = float(np.median(v))
            worst[k] = float(v.max())
    return {"median": med, "worst": worst}


def _rows(names: Sequence[str], per: dict[str, list[dict[str, Any]]], scen: dict[str, Scenario]
          ) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    for name in names:
        agg = aggregate(per[name])
        n_cases = len(per[name])
        for case, m in [*enumerate(per[name]), ("median", agg["median"]), ("worst", agg["worst"])]:
            row = {"preset": name, "case": case, "N": scen[name].N, "cases": n_cases}
            row.update(m)
            rows.append(row)
    return rows


def run(scenarios: dict[str, Scenario], initial_conditions: Sequence[tuple[ArrayLike, ArrayLike]],
        duration: float = 300.0, *, processes: int = 2, keep_case: int | None = 0,
        log=None, progress=None) -> CompareRun:
    """Run every preset from every initial condition (in ``processes`` worker processes; 1 =
    in this process). ``keep_case``: index of the initial condition whose full results are kept
    (for the overlay figure), or None. ``log``: called with a line per finished run;
    ``progress``: a tqdm bar advanced by one per finished run."""
    if not scenarios:
        raise ValueError("compare: no scenarios")
    ics = [(np.asarray(s, float).copy(), np.asarray(w, float).copy()) for s, w in initial_conditions]
    if not ics:
        raise ValueError("compare: no initial conditions")
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be > 0, got {duration}")
    names = list(scenarios)
    jobs = [(n, scenarios[n], i, s, w, float(duration), i == keep_case)
            for i, (s, w) in enumerate(ics) for n in names]
    per: dict[str, list[dict[str, Any] | None]] = {n: [None] * len(ics) for n in names}
    results: dict[str, SimResult] = {}
    t0 = time.perf_counter()
    done = 0

    def collect(_job: int, item) -> None:
        nonlocal done
        n, i, m, res = item
        per[n][i] = m
        if res is not None:
            results[n] = res
        done += 1
        if progress is not None:
            progress.update(1)
        if log is not None:
            log(f"  [{done}/{len(jobs)}] {n}, case {i}: settling {m['settling_time_s']:.1f} s"
                f"{'' if m['settled'] else ' (not settled)'}, impulse {m['impulse_Nms']:.0f} N m s "
                f"({time.perf_counter() - t0:.0f} s)")

    run_jobs(_run_one, jobs, workers=processes, on_result=collect)
    per_done = {n: [m for m in v if m is not None] for n, v in per.items()}
    out = CompareRun(names, ics, float(duration), per_done, results, time.perf_counter() - t0)
    out.rows = _rows(names, per_done, scenarios)
    return out


def compare(scenarios: dict[str, Scenario], initial_conditions: Sequence[tuple[ArrayLike, ArrayLike]],
            duration: float = 300.0, *, processes: int = 2) -> list[dict[str, Any]]:
    """Table rows: per preset, one row per initial condition (``case`` = its index) and the
    aggregates ``case = 'median'`` and ``case = 'worst'`` (see the module docstring)."""
    return run(scenarios, initial_conditions, duration, processes=processes, keep_case=None).rows


# ---------------------------------------------------------------------------------------------
# Output
def _fmt(v: Any, key: str) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, float):
        if not math.isfinite(v):
            return "n/a"
        if key == "settling_time_s":
            return f"{v:.1f}"
        if key == "impulse_Nms":
            return f"{v:.0f}"
        if key in ("final_dl_m", "standing_thrust_Nm", "peak_tm_speed_m_s"):
            return f"{v:.3g}" if abs(v) < 1e-3 and v != 0.0 else f"{v:.3f}"
        if key == "worst_step_time_us":
            return f"{v:.0f}"
        return f"{v:.2f}"
    return str(v)


def format_table(rows: Iterable[dict[str, Any]], fmt: str = "markdown", cases: str = "median") -> str:
    """The rows as a markdown or plain-text table. ``cases``: 'median' (one row per preset:
    medians over the initial conditions; 'settled' is a count), 'worst', 'all' (every row)."""
    if fmt not in ("markdown", "plain"):
        raise ValueError(f"fmt must be 'markdown' or 'plain', got {fmt!r}")
    if cases not in ("median", "worst", "all"):
        raise ValueError(f"cases must be 'median', 'worst' or 'all', got {cases!r}")
    sel = [r for r in rows if cases == "all" or r["case"] == cases]
    header = ["preset", "N"] + (["case"] if cases == "all" else []) + ["settled"]
    header += [f"{h} [{u}]" for _, h, u in METRICS]
    body = []
    for r in sel:
        settled = (f"{r['settled']}/{r['cases']}" if r["case"] in ("median", "worst")
                   else _fmt(r["settled"], "settled"))
        line = [str(r["preset"]), str(r["N"])] + ([str(r["case"])] if cases == "all" else []) + [settled]
        line += [_fmt(r[k], k) for k, _, _ in METRICS]
        body.append(line)
    if fmt == "markdown":
        out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
        out += ["| " + " | ".join(b) + " |" for b in body]
        return "\n".join(out)
    widths = [max(len(h), *(len(b[j]) for b in body)) if body else len(h) for j, h in enumerate(header)]
    out = ["  ".join(h.ljust(w) for h, w in zip(header, widths)),
           "  ".join("-" * w for w in widths)]
    out += ["  ".join(c.ljust(w) for c, w in zip(b, widths)) for b in body]
    return "\n".join(out)


def save_overlay_figure(results: dict[str, SimResult], path: str | Path, title: str | None = None) -> Path:
    """One figure overlaying the presets' runs from one initial condition: |x| (log), the
    attitude error angle, Delta-l and max |tau_F| over the axes, against time."""
    from matplotlib.figure import Figure

    if not results:
        raise ValueError("save_overlay_figure: no results")
    fig = Figure(figsize=(9, 11))
    axes = fig.subplots(4, 1, sharex=True)
    main = ("paper", "recommended")
    # Variants thin and underneath; the paper and recommended presets thick, on top.
    order = [n for n in results if n not in main] + [n for n in main if n in results]
    colors = {n: f"C{i}" for i, n in enumerate(results)}
    for name in order:
        r = results[name]
        ang = np.degrees(4.0 * np.arctan(np.linalg.norm(r.sigma_e, axis=1)))
        kw = dict(lw=2.2, alpha=1.0, zorder=3) if name in main else dict(lw=1.0, alpha=0.75, zorder=2)
        kw["color"] = colors[name]
        axes[0].semilogy(r.t, np.maximum(r.x_norm, 1e-8), label=name, **kw)
        axes[1].plot(r.t, ang, label=name, **kw)
        axes[2].plot(r.t, r.u[:, 0], label=name, **kw)
        axes[3].plot(r.t, np.abs(r.u[:, 1:]).max(axis=1), label=name, **kw)
    axes[0].axhline(SETTLE_TOL, color="k", ls=":", lw=0.8)
    axes[0].set_ylabel("|x| = |[σe, ω]| (floor 1e-8)")
    axes[1].set_ylabel("attitude error [deg]")
    axes[2].set_ylabel("TM length change Δl [m]")
    axes[3].set_ylabel("max |τF| over axes [N m]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    by = dict(zip(labels, handles))
    axes[0].legend([by[n] for n in results], list(results), loc="upper right", fontsize=8, ncol=2)
    axes[0].set_title(title or "Presets from one initial condition (dotted: settling tolerance)")
    fig.tight_layout()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110)
    return p


def scenario_options(s: Scenario) -> dict[str, Any]:
    """The fields where a scenario differs from the paper's, and its horizon N."""
    d, paper = s.to_dict(), Scenario.paper().to_dict()
    return {k: v for k, v in d.items() if k == "N" or v != paper[k]}


# ---------------------------------------------------------------------------------------------
PROG = "tsr-rt compare"


def build_parser(p: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    """The arguments of ``tsr-rt compare`` (added to ``p`` if given)."""
    from .. import cli_args as ca

    p = p or ca.Parser(prog=PROG, description=__doc__.splitlines()[0])
    ca.add_duration(p, 300.0, "simulated time per run")
    p.add_argument("--cases", type=ca.integer(0, 100_000), default=20, metavar="K",
                   help="random initial conditions besides the paper's, 0 <= K (default 20)")
    p.add_argument("--seed", type=ca.integer(0, 2**63 - 1), default=DEFAULT_SEED,
                   help=f"of the random initial conditions, >= 0 (default {DEFAULT_SEED})")
    ca.add_workers(p, min(2, ca.default_workers()), "worker processes")
    ca.add_out(p, "compare_out")
    ca.add_quiet(p)
    return p


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name).strip("_").replace("__", "_")


def run_compare_cli(args: argparse.Namespace | Sequence[str] | None = None,
                    rec: Scenario | None = None, argv: Sequence[str] | None = None) -> int:
    """``tsr-rt compare [--duration S] [--cases K] [--seed S] [--workers N] [--out DIR] [--quiet]``:
    the standard presets on the paper's initial condition plus K random ones; prints the table
    of medians and writes compare.md, compare.json, compare_overlay.png (paper IC), the
    presets as presets/NAME.toml, scenario.toml (the paper preset, the base of every variant)
    and manifest.json in DIR. ``args``: a parsed namespace (from :func:`build_parser`) or an
    argv list. Exit status 1 when no run settled."""
    from .. import cli_args as ca
    from ..outputs import write_json, write_run_record
    from ..progress import bar

    if args is None or not isinstance(args, argparse.Namespace):
        argv = list(sys.argv[1:] if args is None else args)
        args = build_parser().parse_args(argv)
        argv = ["compare", *argv]
    presets = standard_presets(rec)
    ics = standard_initial_conditions(args.cases, args.seed)
    log = ca.log(args.quiet)
    log(f"compare: {len(presets)} presets x {len(ics)} initial conditions x {args.duration:g} s, "
        f"{args.workers} worker process(es)")
    with bar(len(presets) * len(ics), "compare", enabled=not args.quiet, unit="run") as pb:
        cr = run(presets, ics, args.duration, processes=args.workers, keep_case=0, progress=pb)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig = save_overlay_figure(cr.results, out / "compare_overlay.png",
                              "Paper initial condition (at rest, LVLH-aligned); dotted: settling tolerance")
    from .. import __version__

    head = (f"tsr-rt compare: {len(ics)} initial conditions (paper's + {args.cases} random, seed "
            f"{args.seed}, rates <= {MAX_RATE_DEG_S:g} deg/s), {args.duration:g} s runs, medians over them; "
            f"a run not settled counts as {args.duration:g} s. tsr_rt {__version__}, wall {cr.wall_s:.0f} s.")
    md = [f"# Preset comparison\n\n{head}\n", "## Median over the initial conditions\n",
          format_table(cr.rows, "markdown", "median"), "\n## Worst over the initial conditions\n",
          format_table(cr.rows, "markdown", "worst"), "\n## Paper initial condition\n",
          format_table([r for r in cr.rows if r["case"] == 0], "markdown", "all"),
          f"\nFigure: `{fig.name}`\n"]
    (out / "compare.md").write_text("\n".join(md) + "\n")
    (out / "presets").mkdir(exist_ok=True)
    files = {}
    for n, s in presets.items():
        files[n] = f"presets/{_slug(n)}.toml"
        s.to_toml(out / files[n])
    data = {
        "duration_s": args.duration, "seed": args.seed, "cases": args.cases, "wall_s": cr.wall_s,
        "initial_conditions": [{"sigma0": s, "omega0_rad_s": w, "describe": describe_initial_condition((s, w))}
                               for s, w in ics],
        "presets": {n: scenario_options(s) for n, s in presets.items()},
        "preset_files": files,
        "rows": cr.rows,
    }
    write_json(out / "compare.json", data)
    settled = sum(m["settled"] for per in cr.metrics.values() for m in per)
    record = write_run_record(out, presets["paper"], argv, kind="compare",
                              result={"runs": len(presets) * len(ics), "settled": settled})
    print(head)
    print(format_table(cr.rows, "plain", "median"))
    print(f"wrote {out / 'compare.md'}, {out / 'compare.json'}, {fig}, {out / 'presets'}/, "
          f"{', '.join(str(r) for r in record)}")
    if settled == 0:
        return ca.fail(PROG, f"no run settled within {args.duration:g} s")
    return 0


if __name__ == "__main__":
    sys.exit(run_compare_cli(sys.argv[1:]))
