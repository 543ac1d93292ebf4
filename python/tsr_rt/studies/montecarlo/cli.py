"""Monte Carlo robustness campaign: K closed-loop cases with model error and noise.

The command line, ``tsr-rt montecarlo``: arguments, run, outputs.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path
from typing import Sequence

from ...scenario import Scenario
from .draw import Perturbations
from .run import DEFAULT_DURATION, DEFAULT_SUBSTEPS, dask_executor, run_campaign


def build_parser(p: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    """The arguments of ``tsr-rt montecarlo`` (added to ``p`` if given)."""
    p = p or argparse.ArgumentParser(prog="tsr-rt montecarlo", description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="paper", help="'paper' or a TOML file (the nominal model)")
    p.add_argument("--cases", "-K", type=int, default=1000, help="number of cases (default 1000)")
    p.add_argument("--seed", type=int, default=0, help="campaign seed (default 0)")
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION,
                   help=f"seconds per case (default {DEFAULT_DURATION:g})")
    p.add_argument("--plant-substeps", type=int, default=DEFAULT_SUBSTEPS,
                   help=f"plant RK4 substeps per sample (default {DEFAULT_SUBSTEPS})")
    p.add_argument("--engine", choices=("process", "dask"), default="process",
                   help="local processes (default) or Dask distributed")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                   help="local processes, or workers of the local Dask cluster (default: all cores)")
    p.add_argument("--dask-address", default=None,
                   help="scheduler address of an existing Dask cluster (default: start a LocalCluster)")
    p.add_argument("--out", default="montecarlo_out", help="output folder (default ./montecarlo_out)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    g = p.add_argument_group("perturbations")
    for f in dataclasses.fields(Perturbations):
        flag = "--" + f.name.replace("_", "-")
        if f.type in (bool, "bool"):
            g.add_argument(flag, type=lambda v: v.lower() in ("1", "true", "yes", "on"), default=f.default,
                           metavar="BOOL", help=f"(default {f.default})")
        else:
            g.add_argument(flag, type=float, default=f.default, help=f"(default {f.default:g})")
    return p


def run_montecarlo_cli(args: argparse.Namespace | Sequence[str] | None = None) -> int:
    """``tsr-rt montecarlo``: run, print the table, write campaign.json and the plots."""
    a = args if isinstance(args, argparse.Namespace) else build_parser().parse_args(args)
    base = Scenario.paper() if a.scenario == "paper" else Scenario.from_toml(a.scenario)
    pert = Perturbations(**{f.name: getattr(a, f.name) for f in dataclasses.fields(Perturbations)})
    kw = dict(perturbations=pert, duration=a.duration, plant_substeps=a.plant_substeps,
              progress=not a.no_progress)
    if a.engine == "dask":
        try:
            cm = dask_executor(a.dask_address, n_workers=a.workers)
            ex = cm.__enter__()
        except ImportError as e:
            print(f"tsr-rt montecarlo: error: {e}", file=sys.stderr)
            return 2
        try:
            res = run_campaign(base, a.cases, a.seed, ex, engine="dask", **kw)
        finally:
            cm.__exit__(None, None, None)
    else:
        res = run_campaign(base, a.cases, a.seed, max_workers=a.workers, engine="process", **kw)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    js = res.to_json(out / "campaign.json")
    figs = res.save_plots(out)
    (out / "table.txt").write_text(res.table() + "\n")
    print(res.table())
    print(f"wrote {js}, {out / 'table.txt'} and {', '.join(str(f) for f in figs)}")
    return 0

