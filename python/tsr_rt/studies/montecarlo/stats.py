"""Statistics of a Monte Carlo campaign over its cases."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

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
