"""tsr-rt: the paper's detumbling NMPC from the command line.

simulate runs the closed loop and writes figures, data and a summary; scenario prints a
scenario and its equilibria, or writes it as TOML; compare, montecarlo and adaptive run the
studies.
Every subcommand takes the same --scenario (paper, recommended or a TOML file), --workers,
--out and --quiet, and writes scenario.toml and manifest.json beside its results.
Exit status: 0 success, 1 a run failed (or nothing succeeded), 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from . import cli_args as ca
from . import rotations
from .core_params import PRECISIONS

DESCRIPTION = __doc__


def _initial_state(a: argparse.Namespace, s):
    """The scenario with the initial state of the flags (MRP/rad/s or degrees), if given."""
    import dataclasses

    changes = {}
    if a.sigma0 is not None:
        changes["sigma0"] = a.sigma0
    if a.euler0_deg is not None:
        changes["sigma0"] = rotations.from_euler123(np.radians(a.euler0_deg))
    if a.omega0 is not None:
        changes["omega0"] = a.omega0
    if a.rate0_deg_s is not None:
        changes["omega0"] = np.radians(a.rate0_deg_s)
    return dataclasses.replace(s, **changes) if changes else s


def _cmd_simulate(a: argparse.Namespace, argv: list[str]) -> int:
    from .outputs import write_json, write_run_record
    from .plots import save_figures
    from .progress import bar
    from .sim.simulate import simulate

    s = _initial_state(a, ca.scenario(a.scenario))
    steps = int(round(a.duration / s.dT))
    if steps < 1:
        raise ValueError(f"--duration must cover at least one control sample (dT = {s.dT:g} s), "
                         f"got {a.duration:g} s")
    if a.quiet:  # no bar to draw: the batch C++ loop in one call
        res = simulate(s, duration=a.duration, record_prediction=a.prediction, precision=a.precision)
    else:  # the batch loop in chunks of ~1 %, the bar moved after each
        with bar(steps, "simulate", unit="step") as pb:
            res = simulate(s, duration=a.duration, record_prediction=a.prediction, precision=a.precision,
                           progress=lambda done: pb.update(done - pb.n))
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    res.save(out / "result.npz")
    figs = save_figures(res, out, prediction=a.prediction)
    summ = res.summary()
    write_json(out / "summary.json", summ)
    record = write_run_record(out, s, argv, kind="simulate", duration_s=a.duration, precision=a.precision)
    eq = np.degrees(rotations.to_euler123(res.sigma_eq))
    e0 = np.degrees(rotations.to_euler123(s.sigma0)) + 0.0  # + 0.0: no "-0.000" printed
    print(f"scenario: {a.scenario}, duration {a.duration:g} s, N = {s.N}, dT = {s.dT:g} s, "
          f"controller in {a.precision}")
    print(f"initial state: Euler 1-2-3 [{e0[0]:.3f}, {e0[1]:.3f}, {e0[2]:.3f}] deg, rate "
          f"{np.array2string(np.degrees(s.omega0) + 0.0, precision=3)} deg/s")
    print(f"equilibrium (Euler 1-2-3): [{eq[0]:.3f}, {eq[1]:.3f}, {eq[2]:.3f}] deg")
    st = summ["settling_time_s"]
    print(f"settling time (|x| < 1e-2): {st:.1f} s" if np.isfinite(st) else "settling time: not settled")
    print(f"peak thrust: {summ['peak_thrust_Nm']:.3f} N m")
    print(f"final dl: {summ['final_dl_m']:.4f} m, final thrust (max |tau_F|): {summ['final_thrust_Nm']:.3f} N m")
    print(f"final tension torque |tau_T|: {summ['final_tension_torque_Nm']:.3f} N m, "
          f"residual |tau_T + tau_F|: {summ['final_residual_torque_Nm']:.3f} N m")
    print(f"step time (prepare + feedback, C++): median {summ['median_step_time_us']:.1f} us, "
          f"worst {summ['worst_step_time_us']:.1f} us")
    print(f"steps with nonzero status: {summ['nonzero_status_steps']}")
    print(f"wrote {out / 'result.npz'}, {out / 'summary.json'}, {', '.join(r.name for r in record)} "
          f"and {len(figs)} figures in {out}")
    if not np.all(np.isfinite(res.sigma)) or not np.all(np.isfinite(res.omega)):
        return ca.fail("tsr-rt simulate", "the run diverged (non-finite state)")
    return 0


def _cmd_scenario(a: argparse.Namespace, argv: list[str]) -> int:
    from .equilibria import equilibrium, residual_torque

    s = ca.scenario(a.scenario)
    if a.write is not None:
        s.to_toml(a.write)
        print(f"wrote {a.write}")
        return 0
    print(s.toml_text(), end="")
    for name, seq in (("scenario sigma_eq", s.equilibrium_mrp()), ("smallest rotation", equilibrium(s))):
        eul = np.degrees(rotations.to_euler123(seq))
        print(f"# {name}: sigma = {np.array2string(seq, precision=6)}, Euler 1-2-3 = "
              f"{np.array2string(eul, precision=3)} deg, residual torque "
              f"{np.linalg.norm(residual_torque(s, seq)):.2e} N m")
    return 0


def _cmd_compare(a: argparse.Namespace, argv: list[str]) -> int:
    from .studies.compare import run_compare_cli

    return run_compare_cli(a, argv=argv)


def _cmd_montecarlo(a: argparse.Namespace, argv: list[str]) -> int:
    from .studies.montecarlo import run_montecarlo_cli

    return run_montecarlo_cli(a, argv=argv)


def _cmd_faults(a: argparse.Namespace, argv: list[str]) -> int:
    from .studies.faults import run_faults_cli

    return run_faults_cli(a, argv=argv)


def _cmd_adaptive(a: argparse.Namespace, argv: list[str]) -> int:
    from .studies.adaptive import run_adaptive_cli

    return run_adaptive_cli(a, argv=argv)


def build_parser() -> argparse.ArgumentParser:
    """The ``tsr-rt`` parser with its subcommands."""
    from . import __version__

    p = ca.Parser(prog="tsr-rt", description=DESCRIPTION,
                  formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"tsr-rt {__version__}")
    sub = p.add_subparsers(dest="cmd", required=True, metavar="COMMAND")
    ps = sub.add_parser("simulate", help="closed loop on a scenario; figures, data, summary")
    ca.add_scenario(ps)
    ca.add_duration(ps, 200.0)
    ca.add_out(ps, "out")
    ca.add_quiet(ps)
    ps.add_argument("--precision", choices=PRECISIONS, default="float64",
                    help="the scalar the controller computes in: float64, or float32 as a single-precision "
                         "FPU's build (TSR_RT_REAL=float); the plant is float64 either way")
    g = ps.add_mutually_exclusive_group()
    g.add_argument("--sigma0", type=ca.vector3("MRP"), metavar="S1,S2,S3",
                   help="initial attitude, MRP LVLH -> body (default: the scenario's sigma0, 0 = LVLH-aligned)")
    g.add_argument("--euler0-deg", type=ca.vector3("deg"), metavar="PHI,THETA,PSI",
                   help="initial attitude as Euler 1-2-3 angles [deg]")
    g = ps.add_mutually_exclusive_group()
    g.add_argument("--omega0", type=ca.vector3("rad/s"), metavar="WX,WY,WZ",
                   help="initial body rate [rad/s] (default: the scenario's omega0, 0 = at rest)")
    g.add_argument("--rate0-deg-s", type=ca.vector3("deg/s"), metavar="WX,WY,WZ",
                   help="initial body rate [deg/s]")
    ps.add_argument("--prediction", action="store_true",
                    help="overlay the controller's predicted trajectory on Figs. 4 and 5")
    ps.set_defaults(func=_cmd_simulate)
    pc = sub.add_parser("scenario", help="print a scenario as TOML with its equilibria, or write it")
    ca.add_scenario(pc)
    pc.add_argument("--write", metavar="FILE", default=None,
                    help="write the scenario to FILE as TOML (loads back equal) instead of printing it")
    pc.set_defaults(func=_cmd_scenario)
    from .studies.montecarlo import build_parser as _montecarlo_parser

    pm = sub.add_parser("montecarlo", help="robustness campaign: K randomised closed-loop cases; table, JSON, plots")
    _montecarlo_parser(pm)
    pm.set_defaults(func=_cmd_montecarlo)
    from .studies.faults import build_parser as _faults_parser

    pf = sub.add_parser("faults", help="fault campaign: the Monte Carlo's cases with one fault each and without; table, JSON, figure")
    _faults_parser(pf)
    pf.set_defaults(func=_cmd_faults)
    from .studies.compare import build_parser as _compare_parser

    pk = sub.add_parser("compare", help="paper, recommended and variants on the same initial conditions; table, JSON, figure")
    _compare_parser(pk)
    pk.set_defaults(func=_cmd_compare)
    from .studies.adaptive import build_parser as _adaptive_parser

    pa = sub.add_parser("adaptive", help="the adaptive option on plants off in J and C, adaptation off and on; table, JSON, figure")
    _adaptive_parser(pa)
    pa.set_defaults(func=_cmd_adaptive)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``tsr-rt`` command; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    p = build_parser()
    a = p.parse_args(argv)
    try:
        return a.func(a, argv)
    except (ValueError, OSError) as e:
        print(f"tsr-rt {a.cmd}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
