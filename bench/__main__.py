"""``python -m bench [latency|cpp|realtime|peers|all] [--out DIR]``: the real-time bench.

latency (default)  closed loop from Python, N = 2, 5, 10, 20, 50; C++ and Python-call times
cpp                builds and runs the pure C++ bench (bench/cpp/bench_step.cpp)
realtime           builds and runs the 10 Hz absolute-clock loop (bench/cpp/realtime.cpp)
soak               that loop for --minutes (default 60) with a cycle of faults (FDIR calls) on
peers              IPOPT, daqp vs DenseQp, acados SQP-RTI (if installed), pair by pair
harness            issue 13: simulate 200 s wall, Controller.step overhead, Monte Carlo local and Dask
targets            the flight targets under qemu: instructions per step, stack bound, sizes
all                latency, cpp, realtime, peers; results.json and results.md in --out;
                   --record also writes bench/results/all-YYYY-MM-DD.md to commit

See bench/README.md for what every figure means.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

from . import report


def _ints(s: str) -> tuple[int, ...]:
    return tuple(int(v) for v in s.split(",") if v.strip())


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def targets(res: dict[str, Any]) -> list[list[Any]]:
    """The issue's targets against what this run measured."""
    rows: list[list[Any]] = []
    lat = {r["N"]: r for r in res.get("latency", {}).get("per_N", [])}
    # per N, the run of the path that auto takes there (when several paths were run)
    from tsr_rt import schema

    cpp: dict[int, dict[str, Any]] = {}
    for r in res.get("cpp", {}).get("per_N", []):
        auto = 2 if r["N"] >= schema.STAGEWISE_FROM_N else 1
        if r["N"] not in cpp or r.get("qp_path") == auto:
            cpp[r["N"]] = r

    def row(name, target, value, ok, src):
        rows.append([name, target, value, "yes" if ok else "NO", src])

    if 2 in lat:
        v = lat[2]["cpp"]["step"]["median"] * 1e6
        row("whole step median, N = 2", "<= 15 us", f"{v:.2f} us", v <= 15, "latency (Python loop, C++ clock)")
        v = lat[2]["cpp"]["feedback"]["median"] * 1e6
        row("feedback median, N = 2", "<= 3 us", f"{v:.2f} us", v <= 3, "latency (Python loop, C++ clock)")
    if 2 in cpp:
        v = cpp[2]["step"]["median"]
        row("whole step median, N = 2", "<= 15 us", f"{v:.2f} us", v <= 15, "cpp bench")
        v = cpp[2]["feedback"]["median"]
        row("feedback median, N = 2", "<= 3 us", f"{v:.2f} us", v <= 3, "cpp bench")
    rt = res.get("realtime")
    if rt and rt.get("step_us"):
        v = rt["step_us"]["p99.9"]
        row("whole step p99.9, other core loaded", "<= 60 us", f"{v:.2f} us", v <= 60,
            f"realtime ({rt['args']['load_threads']} load thread(s))")
        row("deadline misses at 10 Hz", "0", str(rt["deadline_misses"]), rt["deadline_misses"] == 0,
            f"realtime {rt['args']['duration_s']:g} s")
    ac = res.get("peers", {}).get("acados", {})
    ar = [r for r in ac.get("rows", []) if "skipped" not in r and r["N"] == 2]
    if ar:
        best = min(ar, key=lambda r: r["ratio_step"]["median"])
        v = best["ratio_step"]["median"]
        row("faster than acados SQP-RTI (its fastest QP option), N = 2", ">= 3x", f"{v:.2f}x", v >= 3,
            f"peers, {best['qp_solver']}, median of pairs")
    elif "skipped" in ac or ac.get("rows"):
        rows.append(["faster than acados SQP-RTI, N = 2", ">= 3x", "not measured", "-",
                     ac.get("skipped", "acados rows skipped")])
    ip = res.get("peers", {}).get("ipopt", {})
    if ip and "skipped" not in ip:
        v = ip["ratio_step"]["median"]
        row("faster than converged IPOPT, N = 2", ">= 1000x", f"{v:.0f}x", v >= 1000, "peers, median of pairs")
    if 50 in lat:
        v = lat[50]["cpp"]["step"]["median"] * 1e6
        row("whole step median, N = 50", "<= 1000 us", f"{v:.0f} us", v <= 1000,
            f"latency ({lat[50]['samples']} samples)")
    if 50 in cpp:
        v = cpp[50]["step"]["median"]
        row("whole step median, N = 50", "<= 1000 us", f"{v:.0f} us", v <= 1000, f"cpp bench ({cpp[50]['samples']} samples)")
        row("whole step median, N = 50 (issue 12)", "<= 450 us", f"{v:.0f} us", v <= 450,
            f"cpp bench ({cpp[50]['samples']} samples)")
    # issue 12: >= 3x acados' faster QP option at every horizon it was run at
    by_n: dict[int, list[dict[str, Any]]] = {}
    for r in ac.get("rows", []):
        if "skipped" not in r:
            by_n.setdefault(r["N"], []).append(r)
    for N in sorted(by_n):
        best = min(by_n[N], key=lambda r: r["ratio_step"]["median"])
        v = best["ratio_step"]["median"]
        row(f"faster than acados' faster QP option, N = {N} (issue 12)", ">= 3x", f"{v:.2f}x", v >= 3,
            f"peers, {best['qp_solver']}, median of pairs")
    return rows


def render(res: dict[str, Any]) -> str:
    from . import latency, peers
    parts = [f"# tsr_rt bench\n\nMachine: {report.machine_line(res['machine'])}"]
    if "machine_end" in res:
        parts[0] += f"\n\nLoad average at the end: {' / '.join(str(v) for v in res['machine_end']['load_average_1_5_15min'])}"
    t = targets(res)
    if t:
        parts.append("## Targets\n\n" + report.md_table(["target", "bound", "measured", "met", "from"], t))
    if "latency" in res:
        parts.append("## Latency, closed loop from Python\n\n" + latency.latency_markdown(res["latency"])
                     + (f"\n\nHistogram: `{Path(res['latency']['histogram_png']).name}`"
                        if res["latency"].get("histogram_png") else ""))
    if "cpp" in res:
        parts.append("## Pure C++ bench\n\n" + latency.cpp_markdown(res["cpp"]))
    if "realtime" in res:
        parts.append("## Real-time mode\n\n" + latency.realtime_markdown(res["realtime"]))
    if "harness" in res:
        from . import harness
        parts.append("## Closed-loop harness (issue 13)\n\n" + harness.harness_markdown(res["harness"]))
    if "peers" in res:
        parts.append("## Peers\n\n" + peers.peers_markdown(res["peers"]))
    if "targets" in res:
        from . import flight_targets
        parts.append("## Flight targets\n\n" + flight_targets.targets_markdown(res["targets"]))
    return "\n\n".join(parts) + "\n"


def _paths(text: str) -> tuple[int, ...]:
    names = {"auto": 0, "dense": 1, "stagewise": 2}
    try:
        return tuple(names[t.strip()] for t in text.split(",") if t.strip())
    except KeyError as e:
        raise argparse.ArgumentTypeError(f"unknown QP path {e} (auto, dense, stagewise)") from None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench", description=__doc__.splitlines()[0])
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--out", type=Path, default=Path("bench_results"),
                        help="folder for the JSON, markdown and figure (default bench_results/)")
    sub = ap.add_subparsers(dest="cmd")

    def add_latency_args(p, budget=30.0):
        p.add_argument("--horizons", type=_ints, default=(2, 5, 10, 20, 50, 100), help="comma list")
        p.add_argument("--steps", type=int, default=2000, help="samples per initial condition (2000 = 200 s)")
        p.add_argument("--cases", type=int, default=5, help="initial conditions (<= 5)")
        p.add_argument("--budget", type=float, default=budget,
                       help=f"seconds per horizon N > 2, default {budget:g} (fewer samples if needed; "
                            "N = 2 always runs all)")

    p_lat = sub.add_parser("latency", parents=[common], help="closed-loop latency from Python, horizon sweep")
    add_latency_args(p_lat)
    p_cpp = sub.add_parser("cpp", parents=[common], help="pure C++ bench")
    add_latency_args(p_cpp, 20.0)
    p_cpp.add_argument("--qp-paths", type=_paths, default=(0,),
                       help="QP paths to run per N: comma list of auto, dense, stagewise (default auto)")
    p_rt = sub.add_parser("realtime", parents=[common], help="10 Hz absolute-clock loop with CPU load")
    p_rt.add_argument("--duration", type=float, default=60.0)
    p_rt.add_argument("--load", type=int, default=1, help="busy threads on the other core(s)")
    p_rt.add_argument("--cpu", type=int, default=0, help="core of the control loop")
    p_rt.add_argument("--N", type=int, default=2)
    p_soak = sub.add_parser("soak", parents=[common], help="the 10 Hz loop with the fault cycle, other core loaded")
    p_soak.add_argument("--minutes", type=float, default=60.0, help="length of the soak (default 60)")
    p_soak.add_argument("--N", type=int, default=2)
    p_h = sub.add_parser("harness", parents=[common], help="simulate wall, step overhead, Monte Carlo at scale")
    p_h.add_argument("--sim-reps", type=int, default=20, help="timed simulate runs (default 20)")
    p_h.add_argument("--step-samples", type=int, default=20000, help="timed Controller.step calls")
    p_h.add_argument("--mc-cases", type=int, default=1000, help="Monte Carlo cases (0: skip; default 1000)")
    p_h.add_argument("--mc-duration", type=float, default=400.0, help="seconds per case (default 400)")
    p_h.add_argument("--mc-large", type=int, default=0, help="then this many cases on the local engine (0: skip)")
    p_h.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes / Dask workers")
    p_h.add_argument("--no-dask", action="store_true", help="skip the Dask run")
    p_h.add_argument("--dask-address", default=None, help="scheduler of an existing Dask cluster")
    p_tg = sub.add_parser("targets", parents=[common], help="flight targets under qemu: instructions, stack, sizes")
    p_tg.add_argument("--only", default="", help="comma list of targets (default: all of cmake/toolchains/)")
    p_tg.add_argument("--real", default="double",
                      help="comma list of the controller's scalar types to build (TSR_RT_REAL): double, float")
    p_peers = sub.add_parser("peers", parents=[common], help="IPOPT, daqp, acados against tsr_rt")

    def add_peer_args(p):
        p.add_argument("--peer-duration", type=float, default=200.0, help="closed-loop seconds per case")
        p.add_argument("--peer-cases", type=int, default=3)
        p.add_argument("--qp-reps", type=int, default=5)
        p.add_argument("--acados-horizons", type=_ints, default=(2, 10))
        p.add_argument("--skip-ipopt", action="store_true")
        p.add_argument("--skip-acados", action="store_true")

    add_peer_args(p_peers)
    p_all = sub.add_parser("all", parents=[common], help="everything, results.json + results.md")
    add_latency_args(p_all)
    add_peer_args(p_all)
    p_all.add_argument("--duration", type=float, default=60.0, help="real-time mode seconds")
    p_all.add_argument("--load", type=int, default=1)
    p_all.add_argument("--cpu", type=int, default=0)
    p_all.add_argument("--record", action="store_true",
                       help="also write results.md as bench/results/all-YYYY-MM-DD.md, the dated record to commit")

    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0] not in sub.choices and argv[0] not in ("-h", "--help")):
        argv = ["latency", *argv]  # latency is the default mode
    args = ap.parse_args(argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    res: dict[str, Any] = {"machine": report.machine(), "command": " ".join(["python -m bench", *argv])}
    t0 = time.perf_counter()
    from . import latency, peers

    cmd = args.cmd
    exit_code = 0
    if cmd in ("latency", "all"):
        _log("latency ...")
        res["latency"] = latency.run_latency(args.horizons, args.steps, args.cases, args.budget, out, _log)
    if cmd in ("cpp", "all"):
        _log("cpp ...")
        res["cpp"] = latency.run_cpp(args.horizons, args.steps, args.cases,
                                     args.budget if cmd == "cpp" else 20.0, _log,
                                     qp_paths=getattr(args, "qp_paths", (0,)))
    if cmd in ("realtime", "all"):
        _log("realtime ...")
        res["realtime"] = latency.run_realtime(args.duration, args.load, args.cpu,
                                               getattr(args, "N", 2), _log)
        exit_code = max(exit_code, 0 if res["realtime"]["exit_code"] == 0 else 1)
    if cmd == "soak":
        _log("soak ...")
        res["realtime"] = latency.run_realtime(60.0 * args.minutes, 1, 0, args.N, _log, faults=True)
        exit_code = max(exit_code, 0 if res["realtime"]["exit_code"] == 0 else 1)
    if cmd == "harness":
        from . import harness
        res["harness"] = harness.run_harness(args.sim_reps, args.step_samples, args.mc_cases, args.mc_duration,
                                             args.workers, not args.no_dask, args.dask_address, args.mc_large, _log)
    if cmd == "targets":
        from . import flight_targets
        reals = tuple(r for r in args.real.split(",") if r)
        if not reals or set(reals) - {"double", "float"}:
            raise SystemExit(f"--real: a comma list of double and float, got {args.real!r}")
        res["targets"] = flight_targets.run_targets([n for n in args.only.split(",") if n] or None, _log, reals)
    if cmd in ("peers", "all"):
        _log("peers ...")
        res["peers"] = peers.run_peers(args.peer_duration, args.peer_cases, args.qp_reps, args.acados_horizons,
                                       args.skip_ipopt, args.skip_acados, _log)
    res["wall_s"] = time.perf_counter() - t0
    res["machine_end"] = {"load_average_1_5_15min": report.load_average()}
    text = render(res)
    name = "results" if cmd == "all" else cmd
    report.write_json(out / f"{name}.json", res)
    report.write_text(out / f"{name}.md", text)
    print(text)
    _log(f"wrote {out / (name + '.json')} and {out / (name + '.md')} ({res['wall_s']:.0f} s)")
    if getattr(args, "record", False):
        _log(f"recorded {report.record(res, text, cmd)}")
    return exit_code


if __name__ == "__main__":
    sys.exit(main())
