"""``tsr-rt faults``: the fault campaign (arguments, run, outputs). The arguments are the Monte
Carlo's (the same perturbations, engines and workers). Exit status 0 when every case ran with
its controls finite and in bounds; 1 otherwise (the outputs are written either way); 2 for bad
arguments."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from ... import cli_args as ca
from ...outputs import write_run_record
from ..montecarlo.cli import build_parser as _montecarlo_parser
from ..montecarlo.cli import campaign_args, on_engine
from .campaign import DEFAULT_DURATION, run_fault_campaign
from .report import save, table
from .schedule import KINDS

PROG = "tsr-rt faults"


def build_parser(p: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    """The arguments of ``tsr-rt faults`` (added to ``p`` if given)."""
    p = p or ca.Parser(prog=PROG, description="fault campaign: " + ", ".join(KINDS))
    return _montecarlo_parser(p, cases=90, duration=DEFAULT_DURATION, out="faults_out", scenario="recommended",
                              precision=False)


def run_faults_cli(args: argparse.Namespace | Sequence[str] | None = None, argv: Sequence[str] | None = None) -> int:
    """Run, print the table, write faults.json, faults.md, the figure and the run record."""
    a, argv, base, kw = campaign_args(args, argv, build_parser, "faults")
    res = on_engine(a, PROG, lambda ex, workers: run_fault_campaign(base, a.cases, a.seed, ex, max_workers=workers,
                                                                    **kw))
    if res is None:
        return 2
    out = Path(a.out)
    paths = save(res, out)
    s = res["summary"]
    bad = sum(r["out_of_bounds"] + r["non_finite"] + r["errors"] for r in s.values())
    record = write_run_record(out, base, argv, kind="faults", result={"cases": a.cases, "violations": bad})
    print(table(res))
    print(f"wrote {', '.join(str(x) for x in [*paths, *record])}")
    if bad:
        return ca.fail(PROG, f"{bad} runs raised, left the bounds or gave a non-finite value")
    return 0
