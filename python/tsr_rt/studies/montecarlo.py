"""Monte Carlo robustness campaign: K closed-loop cases with model error and noise.

Each case draws, from ``numpy.random.default_rng([seed, index])`` only (so a case is a pure
function of (base scenario, seed, index, perturbations, duration), whatever runs it):

- inertia error: each principal moment scaled by U(1 - a, 1 + a) (a = ``inertia_rel``, 20%),
  plus products of inertia J_ij = U(-p, p) sqrt(J_ii J_jj) (p = ``inertia_products_rel``);
  redrawn until J is positive definite and physically realisable (triangle inequality of its
  principal moments);
- capture-point error: C + U(-c, c) per axis [m] (which also moves the true equilibrium);
- tension error: true |T| scaled by U(1 - t, 1 + t) and its direction tilted by U(0, d) deg
  about a random axis; per-step measurement noise on the tension fed to the controller
  (relative magnitude and direction, Gaussian);
- navigation noise: the controller sees sigma composed with a random small rotation (MRP
  components N(0, s)) and omega + N(0, w) [rad/s] each step; the plant keeps the truth;
- initial state: attitude uniform over SO(3), rates U(-r, r) deg/s per axis.

Settling is judged on the true state: the attitude relative to the equilibrium that the
controller regulates to given a noise-free tension (nominal lever arm, true T, the point of
that circle nearest the nominal sigma_eq) and the true rate; |x| < 1e-2 from some time on.
(The controller's own sigma_eq follows the noisy tension measurement and jitters by about
the tension noise; measured against it, noise alone would push |x| over the tolerance.)

The controller is built on the nominal ``base`` scenario; the plant integrates the perturbed
one (``simulate(..., plant_scenario=...)``): that is the model error. A case succeeds when it
settles (|x| < 1e-2 for good before the end, x = the true state relative to the equilibrium
the controller regulates to) and every step returned status 0.

``run_campaign`` runs the cases on any executor with the ``concurrent.futures`` interface:
by default a local ``ProcessPoolExecutor``; a Dask cluster through
``distributed.Client(...).get_executor()`` (see :func:`dask_executor`) runs the same code.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import sys
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Sequence, TextIO

import numpy as np

from .. import rotations
from ..equilibria import tension_tracker
from ..jsonable import jsonable as _jsonable
from ..scenario import Scenario

DEFAULT_DURATION = 400.0
DEFAULT_SUBSTEPS = 20


@dataclass(frozen=True)
class Perturbations:
    """Sizes of the random perturbations (see the module docstring). 0 switches one off."""

    inertia_rel: float = 0.20            # principal moments x U(1 -/+ this)
    inertia_products_rel: float = 0.05   # J_ij = U(-p, p) sqrt(J_ii J_jj)
    capture_point_m: float = 0.05        # C error U(-c, c) per axis [m]
    tension_magnitude_rel: float = 0.20  # true |T| x U(1 -/+ this)
    tension_direction_deg: float = 5.0   # true T tilted by U(0, this) deg
    tension_noise_rel: float = 0.02      # measured |T| x (1 + N(0, this)) each step
    tension_noise_deg: float = 0.5       # measured T tilted by N(0, this) deg per axis each step
    sigma_noise: float = 1e-3            # MRP components of the navigation attitude error, N(0, this)
    omega_noise: float = 1e-4            # navigation rate error N(0, this) per axis [rad/s]
    rate_max_deg: float = 10.0           # initial rates U(-r, r) deg/s per axis
    random_attitude: bool = True         # initial attitude uniform over SO(3) (else LVLH-aligned)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


# --------------------------------------------------------------------------------------------
# One case: draw, run, measure. Module-level functions so that any executor can pickle them.
# --------------------------------------------------------------------------------------------
def _draw_inertia(rng: np.random.Generator, J0: np.ndarray, a: float, p: float) -> np.ndarray:
    for _ in range(1000):
        s = np.sqrt(rng.uniform(1.0 - a, 1.0 + a, 3))
        J = J0 * np.outer(s, s)  # principal (diagonal) moments scaled by s_i^2 in U(1 -/+ a)
        d = np.sqrt(np.diag(J))
        for i, j in ((0, 1), (0, 2), (1, 2)):
            J[i, j] = J[j, i] = J[i, j] + rng.uniform(-p, p) * d[i] * d[j]
        ev = np.linalg.eigvalsh(J)
        if ev[0] > 0.0 and 2.0 * ev.max() <= ev.sum():  # PD, and I_max <= I_mid + I_min
            return J
    raise ValueError("Perturbations: could not draw a physical inertia (perturbations too large)")


def draw_case(base: Scenario, seed: int, index: int, pert: Perturbations) -> dict[str, Any]:
    """The random draw of case ``index``: the plant scenario, the initial state and the seed of
    the per-step noise. Pure: depends only on its arguments."""
    rng = np.random.default_rng([int(seed), int(index)])
    J = _draw_inertia(rng, np.array(base.J), pert.inertia_rel, pert.inertia_products_rel)
    C = np.array(base.C) + rng.uniform(-1.0, 1.0, 3) * pert.capture_point_m
    T0 = np.array(base.T, dtype=float)
    mag = rng.uniform(1.0 - pert.tension_magnitude_rel, 1.0 + pert.tension_magnitude_rel)
    axis = np.cross(T0, rng.normal(size=3))
    axis /= np.linalg.norm(axis)
    tilt = np.radians(rng.uniform(0.0, pert.tension_direction_deg))
    T = mag * rotations.rotate(axis * tilt, T0)
    if pert.random_attitude:
        sigma0 = rotations.random_attitude(rng)
    else:
        sigma0 = np.zeros(3)
    omega0 = np.radians(rng.uniform(-pert.rate_max_deg, pert.rate_max_deg, 3))
    noise_seed = int(rng.integers(0, 2**63 - 1))
    plant = dataclasses.replace(base, J=J, C=C, T=T)
    return {"plant": plant, "sigma0": sigma0, "omega0": omega0, "noise_seed": noise_seed,
            "J": J, "C": C, "T": T, "tilt_deg": float(np.degrees(tilt)), "T_scale": float(mag)}


class _Navigation:
    """The measurement hook of simulate(): noisy sigma, omega and tension; truth untouched."""

    def __init__(self, seed: int, pert: Perturbations) -> None:
        self.rng = np.random.default_rng(seed)
        self.p = pert

    def __call__(self, k: int, t: float, sigma: np.ndarray, omega: np.ndarray, T: np.ndarray):
        p, rng = self.p, self.rng
        s = sigma
        if p.sigma_noise > 0:
            s = rotations.compose_shortest(rng.normal(0.0, p.sigma_noise, 3), sigma)
        w = omega + (rng.normal(0.0, p.omega_noise, 3) if p.omega_noise > 0 else 0.0)
        if p.tension_noise_deg > 0 or p.tension_noise_rel > 0:
            rv = np.radians(rng.normal(0.0, p.tension_noise_deg, 3))
            T = (1.0 + rng.normal(0.0, p.tension_noise_rel)) * rotations.rotate(rv, T)
        return s, w, T


def _settling_time(t: np.ndarray, x_norm: np.ndarray, tol: float = 1e-2) -> float:
    bad = np.nonzero(x_norm >= tol)[0]
    if bad.size == 0:
        return float(t[0])
    k = bad[-1] + 1
    return float(t[k]) if k < t.size else float("nan")


def _none_if_nan(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def run_case(base: dict[str, Any], seed: int, index: int, pert: dict[str, Any],
             duration: float = DEFAULT_DURATION, plant_substeps: int = DEFAULT_SUBSTEPS) -> dict[str, Any]:
    """Run case ``index`` and return its metrics (plain JSON-able values). ``base`` and
    ``pert`` are ``Scenario.to_dict()`` and ``Perturbations.to_dict()`` (plain data travels
    to any worker)."""
    from ..controller import Controller
    from ..sim.simulate import simulate

    t0 = time.perf_counter()
    scen = Scenario.from_dict(base)
    p = Perturbations(**pert)
    out: dict[str, Any] = {"index": int(index)}
    try:
        c = draw_case(scen, seed, index, p)
        res = simulate(scen, duration, c["sigma0"], c["omega0"], controller=Controller(scen),
                       plant_substeps=plant_substeps, plant_scenario=c["plant"],
                       measurement=_Navigation(c["noise_seed"], p))
    except Exception as e:  # a case that cannot run is a failed case, not a failed campaign
        out.update(success=False, error=f"{type(e).__name__}: {e}", wall_time_s=time.perf_counter() - t0)
        return out
    # Settling is judged on the truth against the equilibrium the controller regulates to with
    # a noise-free tension measurement (nominal lever arm, true T, nearest to the nominal
    # sigma_eq): fixed, unlike res.sigma_eq_t, which jitters with the tension noise.
    target = np.array(tension_tracker(scen).update(np.asarray(c["T"], dtype=float)))
    se = rotations.relative_rows(res.sigma, np.broadcast_to(target, res.sigma.shape))
    x_norm = np.sqrt((se ** 2).sum(1) + (res.omega ** 2).sum(1))
    st = _settling_time(res.t, x_norm)
    finite = bool(np.all(np.isfinite(res.u)) and np.all(np.isfinite(res.sigma)) and np.all(np.isfinite(res.omega)))
    in_bounds = bool(np.all(res.u >= scen.u_min) and np.all(res.u <= scen.u_max))
    step = res.prepare_time + res.feedback_time
    out.update(
        success=bool(np.isfinite(st) and not np.any(res.status) and finite and in_bounds),
        settled=bool(np.isfinite(st)),
        settling_time_s=float(st) if np.isfinite(st) else None,
        nonzero_status_steps=int(np.count_nonzero(res.status)),
        finite=finite,
        in_bounds=in_bounds,
        peak_thrust_Nm=float(np.abs(res.u[:, 1:]).max()),
        final_thrust_Nm=float(np.abs(res.u[-1, 1:]).max()),
        final_dl_m=float(res.u[-1, 0]),
        final_x_norm=float(x_norm[-1]),
        settling_time_vs_controller_eq_s=_none_if_nan(res.settling_time()),
        max_x_norm_last_10pct=float(x_norm[int(0.9 * x_norm.size):].max()),
        controller_eq_drift=float(np.linalg.norm(rotations.relative(res.sigma_eq_t[-1], target))),
        worst_step_time_us=float(step.max() * 1e6),
        median_step_time_us=float(np.median(step) * 1e6),
        p99_step_time_us=float(np.percentile(step, 99) * 1e6),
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


# --------------------------------------------------------------------------------------------
# The campaign
# --------------------------------------------------------------------------------------------
#: Statistics that depend only on the draws (identical whatever executes the cases); the
#: step times are measured on the machine that ran them and differ from run to run.
DETERMINISTIC_KEYS = ("cases", "success", "success_rate", "settled", "nonzero_status_cases",
                      "settling_p50_s", "settling_p90_s", "settling_p99_s", "settling_max_s",
                      "peak_thrust_max_Nm", "peak_thrust_p50_Nm", "final_thrust_p50_Nm",
                      "final_thrust_max_Nm", "errors")


def _percentile(x: np.ndarray, q: float) -> float:
    """A sample of x (no interpolation, so inf for a case that never settled stays exact)."""
    return float(np.percentile(x, q, method="inverted_cdf")) if x.size else float("nan")


def summarize(cases: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Campaign statistics. Settling percentiles are over all cases, a case that never settled
    counting as +inf (so a percentile beyond the success rate reads 'not settled')."""
    ok = [c for c in cases if "error" not in c]
    st = np.array([c["settling_time_s"] if c.get("settling_time_s") is not None else np.inf for c in ok])
    if len(ok) < len(cases):
        st = np.concatenate([st, np.full(len(cases) - len(ok), np.inf)])
    pk = np.array([c["peak_thrust_Nm"] for c in ok])
    ft = np.array([c["final_thrust_Nm"] for c in ok])
    ws = np.array([c["worst_step_time_us"] for c in ok])
    md = np.array([c["median_step_time_us"] for c in ok])
    p99 = np.array([c.get("p99_step_time_us", np.nan) for c in ok])
    n = len(cases)
    nsucc = sum(bool(c.get("success")) for c in cases)
    return {
        "cases": n,
        "success": nsucc,
        "success_rate": nsucc / n if n else float("nan"),
        "settled": int(np.isfinite(st).sum()),
        "nonzero_status_cases": sum(1 for c in ok if c["nonzero_status_steps"] > 0),
        "errors": len(cases) - len(ok),
        "settling_p50_s": _percentile(st, 50),
        "settling_p90_s": _percentile(st, 90),
        "settling_p99_s": _percentile(st, 99),
        "settling_max_s": float(st.max()) if st.size else float("nan"),
        "peak_thrust_max_Nm": float(pk.max()) if pk.size else float("nan"),
        "peak_thrust_p50_Nm": _percentile(pk, 50),
        "final_thrust_p50_Nm": _percentile(ft, 50),
        "final_thrust_max_Nm": float(ft.max()) if ft.size else float("nan"),
        "worst_step_time_us": float(ws.max()) if ws.size else float("nan"),
        "median_step_time_us": float(np.median(md)) if md.size else float("nan"),
        # the worst step is a wall-clock maximum: on a loaded machine it is the OS preempting
        # the process; the per-case 99th percentile (its max over the cases) is robust to that
        "p99_step_time_us_max": float(np.max(p99)) if p99.size else float("nan"),
    }


@dataclass
class CampaignResult:
    """Per-case metrics (sorted by index), their statistics and how the campaign ran."""

    cases: list[dict[str, Any]]
    summary: dict[str, Any]
    config: dict[str, Any] = field(default_factory=dict)

    def deterministic_summary(self) -> dict[str, Any]:
        """The statistics that must agree between engines (no timings)."""
        return {k: self.summary[k] for k in DETERMINISTIC_KEYS}

    def table(self) -> str:
        s = self.summary

        def sec(v: float) -> str:
            return f"{v:8.1f} s" if math.isfinite(v) else "not settled"

        rows = [
            ("cases", f"{s['cases']}"),
            ("success rate", f"{100.0 * s['success_rate']:.1f} % ({s['success']}/{s['cases']})"),
            ("settled within duration", f"{s['settled']}"),
            ("cases with nonzero status", f"{s['nonzero_status_cases']}"),
            ("cases that raised", f"{s['errors']}"),
            ("settling time p50", sec(s["settling_p50_s"])),
            ("settling time p90", sec(s["settling_p90_s"])),
            ("settling time p99", sec(s["settling_p99_s"])),
            ("settling time max", sec(s["settling_max_s"])),
            ("peak thrust (max over cases)", f"{s['peak_thrust_max_Nm']:.3f} N m"),
            ("final thrust p50 / max", f"{s['final_thrust_p50_Nm']:.3f} / {s['final_thrust_max_Nm']:.3f} N m"),
            ("worst step time (C++)", f"{s['worst_step_time_us']:.1f} us"),
            ("median step time (C++)", f"{s['median_step_time_us']:.1f} us"),
            ("step time p99 (worst case)", f"{s.get('p99_step_time_us_max', float('nan')):.1f} us"),
        ]
        if "wall_time_s" in self.config:
            rows.append(("campaign wall time", f"{self.config['wall_time_s']:.1f} s ({self.config.get('engine', '?')})"))
        w = max(len(r[0]) for r in rows)
        return "\n".join(f"{a:<{w}}  {b}" for a, b in rows)

    def to_json(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(json.dumps(_jsonable({"config": self.config, "summary": self.summary,
                                              "cases": self.cases}), indent=1) + "\n")
        return path

    def save_plots(self, outdir: str | Path) -> list[Path]:
        """settling_hist.png (settling times; unsettled cases counted in the title) and
        peak_thrust_hist.png."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        out = Path(outdir)
        out.mkdir(parents=True, exist_ok=True)
        paths = []
        st = np.array([c["settling_time_s"] for c in self.cases if c.get("settling_time_s") is not None])
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.hist(st, bins=40, color="tab:blue", edgecolor="white")
        s = self.summary
        ax.set_xlabel("settling time (|x| < 1e-2) [s]")
        ax.set_ylabel("cases")
        ax.set_title(f"{s['cases']} cases: {100 * s['success_rate']:.1f} % success, "
                     f"{s['cases'] - s['settled']} not settled in {self.config.get('duration_s', '?')} s")
        for q, ls in (("settling_p50_s", "-"), ("settling_p90_s", "--"), ("settling_p99_s", ":")):
            if math.isfinite(s[q]):
                ax.axvline(s[q], color="k", ls=ls, lw=1, label=q.split("_")[1])
        if ax.get_legend_handles_labels()[0]:
            ax.legend()
        fig.tight_layout()
        paths.append(out / "settling_hist.png")
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
        pk = np.array([c["peak_thrust_Nm"] for c in self.cases if "peak_thrust_Nm" in c])
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.hist([c["final_thrust_Nm"] for c in self.cases if "final_thrust_Nm" in c], bins=40,
                color="tab:orange", edgecolor="white", label="final max |tau_F|")
        ax.axvline(pk.max() if pk.size else 0.0, color="k", lw=1, label="peak over the campaign")
        ax.set_xlabel("thrust [N m]")
        ax.set_ylabel("cases")
        ax.legend()
        fig.tight_layout()
        paths.append(out / "thrust_hist.png")
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
        return paths


class _Progress:
    """A text progress bar on a stream (stderr). Redraws in place on a terminal; elsewhere
    (a log file) prints a line every 10%."""

    def __init__(self, total: int, stream: TextIO | None = None, label: str = "") -> None:
        self.total, self.done, self.fail = total, 0, 0
        self.stream = sys.stderr if stream is None else stream
        self.label = label
        self.t0 = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.last_draw = -1.0
        self.last_decile = -1

    def update(self, success: bool) -> None:
        self.done += 1
        self.fail += 0 if success else 1
        now = time.perf_counter()
        if self.tty:
            if now - self.last_draw >= 0.2 or self.done == self.total:
                self.last_draw = now
                self.stream.write("\r" + self._line(now))
                if self.done == self.total:
                    self.stream.write("\n")
                self.stream.flush()
        else:
            dec = (10 * self.done) // max(self.total, 1)
            if dec != self.last_decile:
                self.last_decile = dec
                self.stream.write(self._line(now) + "\n")
                self.stream.flush()

    def _line(self, now: float) -> str:
        width = 30
        frac = self.done / max(self.total, 1)
        bar = "#" * int(width * frac) + "." * (width - int(width * frac))
        el = now - self.t0
        eta = el / self.done * (self.total - self.done) if self.done else float("nan")
        return (f"{self.label}[{bar}] {self.done}/{self.total} {100 * frac:5.1f}%  failed {self.fail}  "
                f"{el:6.0f} s elapsed, ETA {eta:5.0f} s")


def run_campaign(base: Scenario, K: int, seed: int = 0, executor: Executor | None = None, *,
                 perturbations: Perturbations | None = None, duration: float = DEFAULT_DURATION,
                 plant_substeps: int = DEFAULT_SUBSTEPS, max_workers: int | None = None,
                 progress: bool | TextIO = True, engine: str | None = None) -> CampaignResult:
    """Run K cases (indices 0..K-1) and gather them.

    ``executor``: anything with the ``concurrent.futures.Executor`` interface (``submit``
    returning a ``concurrent.futures.Future``): e.g. ``distributed.Client(...).get_executor()``
    for a Dask cluster. Default: a ``ProcessPoolExecutor(max_workers)`` (default: all cores),
    shut down at the end. ``progress``: a text bar on stderr (or on the given stream); False:
    none. ``engine`` only labels the result. Results do not depend on the executor.
    """
    if not (isinstance(K, (int, np.integer)) and K >= 1):
        raise ValueError(f"K must be a positive integer, got {K!r}")
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be > 0, got {duration}")
    p = Perturbations() if perturbations is None else perturbations
    base_d, pert_d = base.to_dict(), p.to_dict()
    own = executor is None
    ex = ProcessPoolExecutor(max_workers=max_workers) if own else executor
    label = engine or ("process" if own else type(ex).__name__)
    bar = None
    if progress:
        bar = _Progress(int(K), None if progress is True else progress, label=f"montecarlo ({label}) ")
    core = _core_id()
    t0 = time.perf_counter()
    cases: list[dict[str, Any]] = []
    try:
        futs = [ex.submit(run_case, base_d, int(seed), i, pert_d, float(duration), int(plant_substeps))
                for i in range(int(K))]
        for f in as_completed(futs):
            r = f.result()
            cases.append(r)
            if bar:
                bar.update(bool(r.get("success")))
    finally:
        if own:
            ex.shutdown(cancel_futures=True)
    cases.sort(key=lambda c: c["index"])
    config = {"K": int(K), "seed": int(seed), "duration_s": float(duration), "plant_substeps": int(plant_substeps),
              "perturbations": pert_d, "engine": label, "wall_time_s": time.perf_counter() - t0,
              "workers": max_workers if own else None, "scenario": base_d, "core": core}
    return CampaignResult(cases=cases, summary=summarize(cases), config=config)


def _core_id() -> str:
    """sha256 (first 16 hex digits) of the compiled core that the driver imports: results are
    comparable between campaigns only on the same build."""
    import hashlib

    from .. import _core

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


# --------------------------------------------------------------------------------------------
# Command line: tsr-rt montecarlo
# --------------------------------------------------------------------------------------------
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


if __name__ == "__main__":  # python -m tsr_rt.studies.montecarlo
    sys.exit(run_montecarlo_cli())
