"""Latency of the generated model as seen from Python: ``python -m bench.model_timing``.

Times single calls of ``tsr_rt._core.step`` (one sample: m RK4 substeps) and
``tsr_rt._core.step_jac`` (the same plus A = dF/dx, B = dF/du) for the paper scenario, each call
wrapped by ``time.perf_counter_ns``. What this measures is the *Python-call latency*: pybind11
argument conversion (numpy -> Eigen), constructing the C++ Model and packing its parameters,
the generated C itself, and returning new numpy arrays. It is an upper bound on the cost of
the C code, not a measurement of it (the C++ benchmark under bench/cpp does that). The timer
overhead (two back-to-back perf_counter_ns calls) is printed so it can be judged.

Options: ``--calls N`` (default 20000) timed calls per function after ``--warmup W`` (2000).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from tsr_rt import _core
from tsr_rt.core_params import param_vector
from tsr_rt.scenario import Scenario

from .report import cpu_model


def time_calls(fn: Callable[[], object], calls: int, warmup: int) -> list[int]:
    """Nanoseconds of each of ``calls`` calls of fn, after ``warmup`` untimed calls."""
    for _ in range(warmup):
        fn()
    clock = time.perf_counter_ns
    out = [0] * calls
    for i in range(calls):
        t0 = clock()
        fn()
        out[i] = clock() - t0
    return out


def summary(ns: list[int]) -> str:
    us = np.asarray(ns, dtype=float) / 1e3
    return (f"median {statistics.median(us):8.2f} us   p99 {np.percentile(us, 99):8.2f} us   "
            f"max {us.max():8.2f} us   mean {us.mean():8.2f} us")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20000)
    ap.add_argument("--warmup", type=int, default=2000)
    args = ap.parse_args(argv)

    s = Scenario.paper()
    p = param_vector(s)
    # A state away from equilibrium and a control inside the bounds (cost does not depend on it).
    x = np.array([0.2, -0.1, 0.3, 0.05, -0.02, 0.04])
    u = np.array([0.3, 5.0, -2.0, 1.0])

    print("tsr_rt model timing (Python-call latency of _core.step / _core.step_jac)")
    print(f"date     : {_dt.datetime.now().astimezone().isoformat(timespec='seconds')}")
    print(f"machine  : {platform.platform()} ({platform.machine()})")
    print(f"cpu      : {cpu_model()}")
    print(f"python   : {platform.python_version()}  numpy {np.__version__}  tsr_rt {_core.__version__}")
    print(f"scenario : paper, m = {s.m} RK4 substeps of {s.dT / s.m:g} s per call")
    print(f"calls    : {args.calls} timed per function after {args.warmup} warm-up calls")
    overhead = time_calls(lambda: None, args.calls, args.warmup)
    print(f"{'empty lambda':13s}: {summary(overhead)}")
    for name, fn in (("step", lambda: _core.step(x, u, p)), ("step_jac", lambda: _core.step_jac(x, u, p))):
        print(f"{name:13s}: {summary(time_calls(fn, args.calls, args.warmup))}")


if __name__ == "__main__":
    main()
