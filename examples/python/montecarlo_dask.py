"""A Monte Carlo campaign on Dask: the same runner as ``tsr-rt montecarlo``, on any
``concurrent.futures`` executor, here a local Dask cluster (``pip install "tsr_rt[dask]"``).

For a cluster of your own, pass ``--address tcp://scheduler:8786``.

    python examples/python/montecarlo_dask.py [--cases 20] [--duration 400] [--workers 2]
"""

from __future__ import annotations

import argparse

import tsr_rt
from tsr_rt.studies.montecarlo import Perturbations, dask_executor, run_campaign


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=20, help="number of cases")
    ap.add_argument("--duration", type=float, default=400.0, help="simulated time per case [s]")
    ap.add_argument("--workers", type=int, default=2, help="workers of the local cluster")
    ap.add_argument("--address", default=None, help="scheduler of an existing Dask cluster")
    a = ap.parse_args()
    pert = Perturbations(rate_max_deg=5.0)  # milder initial tumbling than the CLI's default
    with dask_executor(a.address, n_workers=a.workers) as ex:
        res = run_campaign(tsr_rt.Scenario.recommended(), a.cases, seed=7, executor=ex,
                           perturbations=pert, duration=a.duration, engine="dask", progress=False)
    print(res.table())


if __name__ == "__main__":
    main()
