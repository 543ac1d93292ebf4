"""The one runner of the studies: a function applied to many argument tuples, in worker
processes or on any ``concurrent.futures`` executor, results in job order."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from typing import Any, Callable, Iterable, Sequence


def run_jobs(fn: Callable[..., Any], jobs: Iterable[Sequence[Any]], *, executor: Executor | None = None,
             workers: int | None = None, on_result: Callable[[int, Any], None] | None = None) -> list[Any]:
    """``[fn(*job) for job in jobs]``, computed in parallel.

    ``executor``: any ``concurrent.futures.Executor`` (``submit`` returning a Future, e.g.
    ``distributed.Client(...).get_executor()``); the caller's, so it is not shut down here.
    Without one, ``workers`` processes (default: all cores) started by ``spawn`` (a fresh
    interpreter: nothing inherited from the caller's state) and shut down at the end, pending
    jobs cancelled if one raises; ``workers`` <= 1 runs the jobs in this process. ``fn`` must
    be a module-level function (it is pickled). ``on_result(i, result)`` is called as each job
    finishes, in completion order.
    """
    jobs = [tuple(j) for j in jobs]
    results: list[Any] = [None] * len(jobs)

    def done(i: int, r: Any) -> None:
        results[i] = r
        if on_result is not None:
            on_result(i, r)

    n = int(workers) if workers is not None else (os.cpu_count() or 1)
    if executor is None and n <= 1:
        for i, j in enumerate(jobs):
            done(i, fn(*j))
        return results
    own = executor is None
    ex = ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn")) if own else executor
    try:
        futs = {ex.submit(fn, *j): i for i, j in enumerate(jobs)}
        for f in as_completed(futs):
            done(futs[f], f.result())
    finally:
        if own:
            ex.shutdown(cancel_futures=True)
    return results
