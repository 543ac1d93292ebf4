"""What a Monte Carlo campaign reports: its result (table, JSON, plots)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...outputs import write_json
from .stats import DETERMINISTIC_KEYS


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
        return write_json(path, {"config": self.config, "summary": self.summary, "cases": self.cases},
                          indent=1)

    def save_plots(self, outdir: str | Path) -> list[Path]:
        """settling_hist.png (settling times; unsettled cases counted in the title) and
        peak_thrust_hist.png."""
        from matplotlib.figure import Figure
        from matplotlib.ticker import MaxNLocator

        out = Path(outdir)
        out.mkdir(parents=True, exist_ok=True)
        paths = []
        st = np.array([c["settling_time_s"] for c in self.cases if c.get("settling_time_s") is not None])
        fig = Figure(figsize=(7, 4))
        ax = fig.subplots()
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # counts of cases: whole numbers
        ax.hist(st, bins=40, color="tab:blue", edgecolor="white")
        ax.set_ylim(0, max(1.0, ax.get_ylim()[1]))  # whole counts even with no settled case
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
        pk = np.array([c["peak_thrust_Nm"] for c in self.cases if "peak_thrust_Nm" in c])
        fig = Figure(figsize=(7, 4))
        ax = fig.subplots()
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.hist([c["final_thrust_Nm"] for c in self.cases if "final_thrust_Nm" in c], bins=40,
                color="tab:orange", edgecolor="white", label="final max |tau_F|")
        ax.set_ylim(0, max(1.0, ax.get_ylim()[1]))
        ax.axvline(pk.max() if pk.size else 0.0, color="k", lw=1, label="peak over the campaign")
        ax.set_xlabel("thrust [N m]")
        ax.set_ylabel("cases")
        ax.legend()
        fig.tight_layout()
        paths.append(out / "thrust_hist.png")
        fig.savefig(paths[-1], dpi=120)
        return paths

