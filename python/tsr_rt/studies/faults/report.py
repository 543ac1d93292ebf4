"""What the fault campaign reports: a table per fault kind, the JSON of every case, a figure."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ...outputs import write_json
from .schedule import KINDS


def _f(v: float | None, fmt: str = "{:.1f}") -> str:
    return "-" if v is None else fmt.format(v)


def table(result: dict[str, Any]) -> str:
    """Markdown: one row a kind, the fault run beside the same cases without it."""
    s = result["summary"]
    head = ("| fault | cases | settled (fault / none) | settling p50 s (fault / none) | settling p90 s (fault / none) "
            "| peak rate max deg/s (fault / none) | impulse ratio median | out of bounds | non-finite "
            "| identical to none |")
    rows = [head, "|" + "---|" * 10]
    for kind in KINDS:
        if kind not in s:
            continue
        r = s[kind]
        rows.append(
            f"| {kind} | {r['cases']} | {100 * r['settled_fault']:.1f} % / {100 * r['settled_baseline']:.1f} % "
            f"| {_f(r['settling_p50_fault_s'])} / {_f(r['settling_p50_baseline_s'])} "
            f"| {_f(r['settling_p90_fault_s'])} / {_f(r['settling_p90_baseline_s'])} "
            f"| {_f(r['peak_rate_max_fault_deg_s'], '{:.2f}')} / {_f(r['peak_rate_max_baseline_deg_s'], '{:.2f}')} "
            f"| {_f(r['impulse_ratio_median'], '{:.3f}')} | {r['out_of_bounds']} | {r['non_finite']} "
            f"| {r['identical_to_baseline']} |")
    return "\n".join(rows)


def save(result: dict[str, Any], out: str | Path) -> list[Path]:
    """faults.json, faults.md and settling_fault_vs_none.png in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [write_json(out / "faults.json", result, indent=1)]
    (out / "faults.md").write_text(table(result) + "\n")
    paths.append(out / "faults.md")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 5))
    ax = fig.subplots()
    cases = [c for c in result["cases"] if "error" not in c]
    horizon = result["config"]["duration_s"]
    for i, kind in enumerate(KINDS):
        cs = [c for c in cases if c["kind"] == kind]
        if not cs:
            continue
        # A case that does not settle is drawn at the run's length.
        b = [c["baseline"]["settling_time_s"] or horizon for c in cs]
        f = [c["fault_run"]["settling_time_s"] or horizon for c in cs]
        ax.scatter(b, f, s=10, label=kind, color=f"C{i}")
    lim = [0.0, horizon * 1.02]
    ax.plot(lim, lim, "k-", lw=0.8)
    ax.set_xlim(lim)
    ax.set_ylim(lim)
    ax.set_xlabel("settling time without the fault [s]")
    ax.set_ylabel("settling time with the fault [s]")
    ax.set_title(f"{len(cases)} cases; unsettled cases at {horizon:g} s")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    paths.append(out / "settling_fault_vs_none.png")
    fig.savefig(paths[-1], dpi=120)
    return paths
