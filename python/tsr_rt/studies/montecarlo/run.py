"""Running Monte Carlo cases: one case (draw, closed loop, metrics), the campaign on any
``concurrent.futures`` executor, and the Dask executor."""

from __future__ import annotations

import contextlib
import math
import time
from concurrent.futures import Executor
from pathlib import Path
from typing import Any, Iterator, Sequence, TextIO

import numpy as np

from ... import metrics, rotations
from ...equilibria import tension_tracker
from ...scenario import Scenario
from ..pool import run_jobs
from .draw import Navigation, Perturbations, draw_case
from ...progress import bar as progress_bar
from .report import CampaignResult
from .stats import summarize

DEFAULT_DURATION = 400.0
DEFAULT_SUBSTEPS = 20


def _none_if_nan(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def run_case(base: dict[str, Any], seed: int, index: int, pert: dict[str, Any],
             duration: float = DEFAULT_DURATION, plant_substeps: int = DEFAULT_SUBSTEPS,
             precision: str = "float64") -> dict[str, Any]:
    """Run case ``index`` and return its metrics (plain JSON-able values). ``base`` and
    ``pert`` are ``Scenario.to_dict()`` and ``Perturbations.to_dict()`` (plain data travels
    to any worker). ``precision``: the controller's (:class:`tsr_rt.Controller`); the plant is
    float64 either way."""
    from ...controller import Controller
    from ...sim.simulate import simulate

    t0 = time.perf_counter()
    scen = Scenario.from_dict(base)
    p = Perturbations(**pert)
    out: dict[str, Any] = {"index": int(index)}
    try:
        c = draw_case(scen, seed, index, p)
        res = simulate(scen, duration, c["sigma0"], c["omega0"], controller=Controller(scen, precision=precision),
                       plant_substeps=plant_substeps, plant_scenario=c["plant"],
                       measurement=Navigation(c["noise_seed"], p))
    except Exception as e:  # a case that cannot run is a failed case, not a failed campaign
        out.update(success=False, error=f"{type(e).__name__}: {e}", wall_time_s=time.perf_counter() - t0)
        return out
    # Settling is judged on the truth against the equilibrium the controller regulates to with
    # a noise-free tension measurement (nominal lever arm, true T, nearest to the nominal
    # sigma_eq): fixed, unlike res.sigma_eq_t, which jitters with the tension noise.
    target = np.array(tension_tracker(scen).update(np.asarray(c["T"], dtype=float)))
    se = rotations.relative_rows(res.sigma, np.broadcast_to(target, res.sigma.shape))
    x_norm = metrics.x_norm(se, res.omega)
    st = metrics.settling_time(res.t, x_norm)
    finite = bool(np.all(np.isfinite(res.u)) and np.all(np.isfinite(res.sigma)) and np.all(np.isfinite(res.omega)))
    in_bounds = bool(np.all(res.u >= scen.u_min) and np.all(res.u <= scen.u_max))
    out.update(
        success=bool(np.isfinite(st) and not np.any(res.status) and finite and in_bounds),
        settled=bool(np.isfinite(st)),
        settling_time_s=float(st) if np.isfinite(st) else None,
        nonzero_status_steps=metrics.count(res.status),
        finite=finite,
        in_bounds=in_bounds,
        peak_thrust_Nm=metrics.peak_thrust(res.u),
        final_thrust_Nm=metrics.final_thrust(res.u),
        final_dl_m=metrics.final_dl(res.u),
        final_x_norm=float(x_norm[-1]),
        settling_time_vs_controller_eq_s=_none_if_nan(res.settling_time()),
        max_x_norm_last_10pct=float(x_norm[int(0.9 * x_norm.size):].max()),
        controller_eq_drift=float(np.linalg.norm(rotations.relative(res.sigma_eq_t[-1], target))),
        **metrics.step_times_us(res.prepare_time, res.feedback_time, p99=True),
        shadow_switches=int(res.shadow_switches),
        initial_rate_deg_s=[float(x) for x in np.degrees(c["omega0"])],
        initial_sigma=[float(x) for x in c["sigma0"]],
        inertia_diag=[float(x) for x in np.diag(c["J"])],
        inertia_products=[float(c["J"][0, 1]), float(c["J"][0, 2]), float(c["J"][1, 2])],
        capture_point_error_m=[float(x) for x in c["C"] - np.array(scen.C)],
        tension_scale=c["T_scale"],
        tension_tilt_deg=c["tilt_deg"],
        wall_time_s=time.perf_counter() - t0,
    )
    return out


def run_cases(base: dict[str, Any], seed: int, indices: Sequence[int], pert: dict[str, Any],
              duration: float = DEFAULT_DURATION, plant_substeps: int = DEFAULT_SUBSTEPS,
              precision: str = "float64") -> list[dict[str, Any]]:
    """:func:`run_case` for each index: one job of a campaign (fewer, larger jobs for the pool
    or the cluster to schedule)."""
    return [run_case(base, seed, i, pert, duration, plant_substeps, precision) for i in indices]


def chunk_size(K: int) -> int:
    """Cases per job: 1 for small campaigns, up to 10 from 1000 cases on (at most K/100, so
    the progress bar still moves in steps of 1 %)."""
    return max(1, min(10, int(K) // 100))


def check_campaign(K: int, duration: float) -> None:
    """ValueError unless K (cases) is a positive integer and duration [s] is finite and > 0;
    shared by the fault campaign."""
    if not (isinstance(K, (int, np.integer)) and K >= 1):
        raise ValueError(f"K must be a positive integer, got {K!r}")
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be > 0, got {duration}")


def run_campaign(base: Scenario, K: int, seed: int = 0, executor: Executor | None = None, *,
                 perturbations: Perturbations | None = None, duration: float = DEFAULT_DURATION,
                 plant_substeps: int = DEFAULT_SUBSTEPS, max_workers: int | None = None,
                 progress: bool | TextIO = True, engine: str | None = None,
                 precision: str = "float64") -> CampaignResult:
    """Run K cases (indices 0..K-1) and gather them.

    ``executor``: anything with the ``concurrent.futures.Executor`` interface (``submit``
    returning a ``concurrent.futures.Future``): e.g. ``distributed.Client(...).get_executor()``
    for a Dask cluster. Default: ``max_workers`` local processes (default: all cores; 1: this
    process; :func:`tsr_rt.studies.pool.run_jobs`). ``progress``: a tqdm bar (cases done,
    failures, ETA) on stderr, or on the given stream; False: none. ``engine`` only labels the result. Results do not depend
    on the executor. The cases go out in jobs of :func:`chunk_size` consecutive indices; each
    case's closed loop runs in C++ (:func:`tsr_rt.simulate`'s batch path, the navigation
    noise drawn in advance), so a thread pool runs cases in parallel too. ``precision``: the
    controller's, "float64" or "float32" (:class:`tsr_rt.Controller`).
    """
    check_campaign(K, duration)
    from ...core_params import core as core_of

    core_of(precision)  # an unknown or unbuilt precision fails here, not in every case
    p = Perturbations() if perturbations is None else perturbations
    base_d, pert_d = base.to_dict(), p.to_dict()
    own = executor is None
    label = engine or ("process" if own else type(executor).__name__)
    stream = None if isinstance(progress, bool) else progress
    bar = progress_bar(int(K), f"montecarlo ({label})", enabled=bool(progress), unit="case",
                       stream=stream, **({} if stream is None else {"delay": 0.0}))  # a given stream: at once
    failed = 0
    core = _core_id()
    t0 = time.perf_counter()
    c = chunk_size(int(K))
    jobs = [(base_d, int(seed), list(range(i, min(i + c, int(K)))), pert_d, float(duration), int(plant_substeps),
             precision) for i in range(0, int(K), c)]

    def one_job_done(_: int, rs: list[dict[str, Any]]) -> None:
        nonlocal failed
        for r in rs:
            failed += 0 if r.get("success") else 1
        bar.set_postfix(failed=failed, refresh=False)
        bar.update(len(rs))

    try:
        chunks = run_jobs(run_cases, jobs, executor=executor, workers=max_workers, on_result=one_job_done)
    finally:
        bar.close()
    cases = [r for rs in chunks for r in rs]
    config = {"K": int(K), "seed": int(seed), "duration_s": float(duration), "plant_substeps": int(plant_substeps),
              "precision": precision,
              "perturbations": pert_d, "engine": label, "wall_time_s": time.perf_counter() - t0,
              "workers": max_workers if own else None, "scenario": base_d, "core": core}
    return CampaignResult(cases=cases, summary=summarize(cases), config=config)


def _core_id() -> str:
    """sha256 (first 16 hex digits) of the compiled core that the driver imports: results are
    comparable between campaigns only on the same build."""
    import hashlib

    from ... import _core

    try:
        return hashlib.sha256(Path(_core.__file__).read_bytes()).hexdigest()[:16]
    except OSError:  # pragma: no cover
        return "unknown"


@contextlib.contextmanager
def dask_executor(address: str | None = None, n_workers: int = 2) -> Iterator[Executor]:
    """A concurrent.futures executor on Dask: the scheduler at ``address``, or a
    ``LocalCluster(n_workers, threads_per_worker=1)`` started (and stopped) here.
    Needs the optional extra ``dask[distributed]``."""
    try:
        from distributed import Client, LocalCluster
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("the dask engine needs the optional extra: pip install 'tsr_rt[dask]' "
                          "(dask[distributed])") from e
    if address:
        with Client(address) as client:
            yield client.get_executor()
    else:
        with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            yield client.get_executor()
