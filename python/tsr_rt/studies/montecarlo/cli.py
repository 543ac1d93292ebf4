"""Monte Carlo robustness campaign: K closed-loop cases with model error and noise.

The command line, ``tsr-rt montecarlo``: arguments, run, outputs. Exit status 0 when every
case ran and at least one succeeded; 1 when a case raised or none succeeded (the outputs are
written either way); 2 for bad arguments.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from concurrent.futures import Executor
from typing import Callable, Sequence, TypeVar

from ... import cli_args as ca
from ...outputs import write_run_record
from .draw import Perturbations
from ...core_params import PRECISIONS
from .run import DEFAULT_DURATION, DEFAULT_SUBSTEPS, dask_executor, run_campaign

PROG = "tsr-rt montecarlo"
T = TypeVar("T")

# Every perturbation flag: (lower, upper, upper open, unit, meaning). Relative sizes below 1
# keep the scaled quantities positive.
PERTURBATION_FLAGS: dict[str, tuple[float, float | None, bool, str, str]] = {
    "inertia_rel": (0.0, 1.0, True, "", "principal moments scaled by U(1 - a, 1 + a)"),
    "inertia_products_rel": (0.0, 1.0, True, "", "products of inertia U(-p, p) sqrt(J_ii J_jj)"),
    "capture_point_m": (0.0, None, False, "m", "capture point error U(-c, c) per axis"),
    "tension_magnitude_rel": (0.0, 1.0, True, "", "true |T| scaled by U(1 - t, 1 + t)"),
    "tension_direction_deg": (0.0, 180.0, False, "deg", "true T tilted by U(0, d)"),
    "tension_noise_rel": (0.0, 1.0, True, "", "measured |T| times 1 + N(0, this) each step"),
    "tension_noise_deg": (0.0, 180.0, False, "deg", "measured T tilted by N(0, this) per axis each step"),
    "sigma_noise": (0.0, 1.0, False, "", "navigation attitude error, MRP components N(0, this)"),
    "omega_noise": (0.0, None, False, "rad/s", "navigation rate error N(0, this) per axis"),
    "rate_max_deg": (0.0, 500.0, False, "deg/s", "initial rates U(-r, r) per axis"),
}


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def build_parser(p: argparse.ArgumentParser | None = None, *, cases: int = 1000, duration: float = DEFAULT_DURATION,
                 out: str = "montecarlo_out", scenario: str = "paper", precision: bool = True) -> argparse.ArgumentParser:
    """The arguments of ``tsr-rt montecarlo`` (added to ``p`` if given; ``tsr-rt faults``
    shares them with its own defaults of ``cases``, ``duration`` [s], ``out`` and ``scenario``,
    and without ``--precision``)."""
    p = p or ca.Parser(prog=PROG, description=__doc__.splitlines()[0])
    if precision:
        p.add_argument("--precision", choices=PRECISIONS, default="float64",
                       help="the scalar the controller computes in: float64, or float32 as a single-precision "
                            "FPU's build (tsr-rt simulate --precision); the plant is float64 either way")
    ca.add_scenario(p, help="the nominal model: " + ca.SCENARIO_HELP, default=scenario)
    p.add_argument("--cases", "-K", type=ca.integer(1, 10_000_000), default=cases, metavar="K",
                   help=f"number of cases, 1 <= K (default {cases})")
    p.add_argument("--seed", type=ca.integer(0, 2**63 - 1), default=0, help="campaign seed, >= 0 (default 0)")
    ca.add_duration(p, duration, "simulated time per case")
    p.add_argument("--plant-substeps", type=ca.integer(1, 10_000), default=DEFAULT_SUBSTEPS, metavar="N",
                   help=f"plant RK4 substeps per control sample, 1 <= N <= 10000 (default {DEFAULT_SUBSTEPS})")
    p.add_argument("--engine", choices=("process", "dask"), default="process",
                   help="local processes (default) or Dask distributed")
    ca.add_workers(p, ca.default_workers(),
                   "local processes, or workers of the local Dask cluster (default: all cores)")
    p.add_argument("--dask-address", default=None, metavar="ADDRESS",
                   help="scheduler address of an existing Dask cluster (default: start a LocalCluster)")
    ca.add_out(p, out)
    ca.add_quiet(p)
    g = p.add_argument_group("perturbations (0 switches one off)")
    defaults = {f.name: f.default for f in dataclasses.fields(Perturbations)}
    for name, (lo, hi, hi_open, unit, meaning) in PERTURBATION_FLAGS.items():
        t = ca.real(lo, hi, hi_open=hi_open, unit=unit)
        g.add_argument(_flag(name), type=t, default=defaults[name], metavar="X",
                       help=f"{meaning}{f' [{unit}]' if unit else ''}; {t.range_text} "  # type: ignore[attr-defined]
                            f"(default {defaults[name]:g})")
    g.add_argument("--random-attitude", type=ca.boolean, default=defaults["random_attitude"], metavar="BOOL",
                   help="initial attitude uniform over SO(3), else LVLH-aligned: true or false "
                        f"(default {str(defaults['random_attitude']).lower()})")
    return p


def campaign_args(args: argparse.Namespace | Sequence[str] | None, argv: Sequence[str] | None,
                  parser: Callable[[], argparse.ArgumentParser], name: str):
    """The prologue of a campaign command: (namespace, the command line for the manifest, the
    nominal scenario, the keyword arguments of the campaign run: perturbations, duration,
    plant substeps, progress). ``args``: a parsed namespace, or the arguments to parse."""
    if not isinstance(args, argparse.Namespace):
        argv = list(args) if args is not None else sys.argv[1:]
        a = parser().parse_args(argv)
        argv = [name, *argv]
    else:
        a = args
    pert = Perturbations(**{f.name: getattr(a, f.name) for f in dataclasses.fields(Perturbations)})
    kw = dict(perturbations=pert, duration=a.duration, plant_substeps=a.plant_substeps, progress=not a.quiet)
    return a, argv, ca.scenario(a.scenario), kw


def on_engine(a: argparse.Namespace, prog: str, run: Callable[[Executor | None, int | None], T]) -> T | None:
    """``run(executor, workers)`` on the engine ``a.engine`` names: local processes (``a.workers``
    of them) or Dask (``a.dask_address``, or a local cluster of ``a.workers``). None, after
    printing why, when the Dask extra is missing. Shared by ``tsr-rt faults``."""
    if a.engine != "dask":
        return run(None, a.workers)
    try:
        cm = dask_executor(a.dask_address, n_workers=a.workers)
        ex = cm.__enter__()
    except ImportError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return None
    try:
        return run(ex, None)
    finally:
        cm.__exit__(None, None, None)


def run_montecarlo_cli(args: argparse.Namespace | Sequence[str] | None = None,
                       argv: Sequence[str] | None = None) -> int:
    """``tsr-rt montecarlo``: run, print the table, write campaign.json, the plots,
    scenario.toml and manifest.json. ``argv``: the command line recorded in the manifest."""
    a, argv, base, kw = campaign_args(args, argv, build_parser, "montecarlo")
    res = on_engine(a, PROG, lambda ex, workers: run_campaign(base, a.cases, a.seed, ex, max_workers=workers,
                                                              engine=a.engine, precision=a.precision, **kw))
    if res is None:
        return 2
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    js = res.to_json(out / "campaign.json")
    figs = res.save_plots(out)
    (out / "table.txt").write_text(res.table() + "\n")
    s = res.summary
    record = write_run_record(out, base, argv, kind="montecarlo",
                              result={"cases": s["cases"], "success": s["success"], "errors": s["errors"]})
    print(res.table())
    print(f"wrote {js}, {out / 'table.txt'}, {', '.join(str(f) for f in [*figs, *record])}")
    if s["errors"]:
        first = next(c["error"] for c in res.cases if "error" in c)
        return ca.fail(PROG, f"{s['errors']} of {s['cases']} cases raised (first: {first})")
    if s["success"] == 0:
        return ca.fail(PROG, f"no case succeeded ({s['settled']} of {s['cases']} settled within "
                             f"{a.duration:g} s)")
    return 0
