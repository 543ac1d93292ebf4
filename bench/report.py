"""Shared pieces of the bench: percentiles, the initial conditions, machine facts, output files.

Percentiles follow the C++ bench (``bench/cpp/bench_step.cpp``): the sample at sorted index
``min(n - 1, floor(p / 100 * n))``, so p100 is the maximum and every figure is a sample that
was measured, never an interpolation.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import subprocess
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np
from tsr_rt.jsonable import jsonable as _jsonable

ROOT = Path(__file__).resolve().parents[1]

# Initial conditions of the paper scenario: at rest aligned with LVLH (sigma = 0, i.e. 52 deg
# from the equilibrium, docs/paper.md) plus initial body rates of a few deg/s.
INITIAL_RATES_DEG_S: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.0, 0.0),
    (3.0, 0.0, 0.0),
    (0.0, -3.0, 2.0),
    (2.0, 2.0, -4.0),
    (-4.0, 1.0, 3.0),
)


def initial_conditions(n: int | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """(sigma0, omega0 [rad/s]) pairs, the first ``n`` of INITIAL_RATES_DEG_S."""
    rates = INITIAL_RATES_DEG_S if n is None else INITIAL_RATES_DEG_S[:n]
    return [(np.zeros(3), np.radians(np.array(r, dtype=float))) for r in rates]


def pct(v: Sequence[float] | np.ndarray, p: float) -> float:
    """The sample at sorted index min(n-1, floor(p/100 n)) (same rule as the C++ bench)."""
    a = np.sort(np.asarray(v, dtype=float))
    if a.size == 0:
        return float("nan")
    return float(a[min(a.size - 1, int(p / 100.0 * a.size))])


def ratio_stats(r: Sequence[float] | np.ndarray) -> dict[str, float]:
    """median, p10 and p90 of a sample of ratios (by :func:`pct`), and its size."""
    return {"median": pct(r, 50), "p10": pct(r, 10), "p90": pct(r, 90), "n": int(np.asarray(r).size)}


def stats(v: Sequence[float] | np.ndarray) -> dict[str, float]:
    """median, p99, p99.9, max of a sample (same units as v)."""
    return {"median": pct(v, 50), "p99": pct(v, 99), "p99.9": pct(v, 99.9), "max": pct(v, 100),
            "n": int(np.asarray(v).size)}


def closed_loop_cost(x: np.ndarray, u: np.ndarray, Q: np.ndarray, R: np.ndarray,
                     u_prev0: np.ndarray | None = None) -> float:
    """sum_k x_k' Q x_k + du_k' R du_k over a run; x (K, 6) error states at the samples, u (K, 4)
    the applied controls, du_k = u_k - u_{k-1} with u_{-1} = u_prev0 (default 0)."""
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    up = np.zeros(u.shape[1]) if u_prev0 is None else np.asarray(u_prev0, dtype=float)
    du = np.diff(np.vstack([up[None, :], u]), axis=0)
    return float(np.einsum("ki,ij,kj->", x, Q, x) + np.einsum("ki,ij,kj->", du, R, du))


# ---------------------------------------------------------------------------------------------
def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def git_commit() -> str:
    try:
        c = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                           text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return c + ("+dirty" if dirty else "") if c else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def load_average() -> list[float]:
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:
        return []


def machine() -> dict[str, Any]:
    """CPU model, cores, date, commit, load average: printed with every table."""
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "commit": git_commit(),
        "python": platform.python_version(),
        "kernel": platform.release(),
        "load_average_1_5_15min": load_average(),
    }


def machine_line(m: dict[str, Any]) -> str:
    la = m.get("load_average_1_5_15min") or []
    return (f"{m['date']}, {m['cpu']}, {m['cores']} cores, commit {m['commit']}, Python {m['python']}, "
            f"load average {' / '.join(f'{v:.2f}' for v in la) if la else 'n/a'}")


# ---------------------------------------------------------------------------------------------
def md_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    def cell(v: Any) -> str:
        if isinstance(v, float):
            if not np.isfinite(v):
                return "n/a"
            if abs(v) >= 1000.0:
                return f"{v:.0f}"
            return f"{v:.2g}" if (abs(v) < 1e-2 and v != 0.0) else f"{v:.2f}"
        return str(v)
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


def latency_rows(named: Sequence[tuple[str, dict[str, float]]], scale: float = 1e6) -> list[list[Any]]:
    """Rows [name, median, p99, p99.9, max] of stats dicts in seconds, shown in us."""
    return [[name, st["median"] * scale, st["p99"] * scale, st["p99.9"] * scale, st["max"] * scale]
            for name, st in named]


def write_json(path: Path, data: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_jsonable(data), indent=2) + "\n")


def write_text(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text if text.endswith("\n") else text + "\n")


RESULTS = ROOT / "bench" / "results"


def record(res: dict[str, Any], text: str, name: str, folder: Path = RESULTS) -> Path:
    """Write a run's markdown report as folder/NAME-YYYY-MM-DD.md (``--record``), the day the run
    started, with the command line under its title: a dated results file to commit beside the
    manual. A second run that day gets -2, -3, ...: a record is never overwritten, since the docs
    cite a committed one as the evidence for their figures."""
    day = res["machine"]["date"][:10]
    path, k = folder / f"{name}-{day}.md", 2
    while path.exists():
        path, k = folder / f"{name}-{day}-{k}.md", k + 1
    title, _, rest = text.partition("\n")
    write_text(path, f"{title}\n\nPrinted by `{res['command']}` ({res['wall_s']:.0f} s wall).\n{rest}")
    return path
