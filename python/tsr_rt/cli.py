"""Command line: ``tsr-rt simulate`` runs the closed loop and writes figures, data and a summary."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from . import rotations
from .scenario import Scenario


def _scenario(arg: str) -> Scenario:
    if arg == "paper":
        return Scenario.paper()
    if arg == "recommended":
        return Scenario.recommended()
    return Scenario.from_toml(arg)


def _cmd_simulate(a: argparse.Namespace) -> int:
    from .plots import save_figures
    from .sim.simulate import simulate

    s = _scenario(a.scenario)
    res = simulate(s, duration=a.duration)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    res.save(out / "result.npz")
    figs = save_figures(res, out)
    summ = res.summary()
    (out / "summary.json").write_text(json.dumps(summ, indent=2) + "\n")
    eq = np.degrees(rotations.to_euler123(res.sigma_eq))
    print(f"scenario: {a.scenario}, duration {a.duration:g} s, N = {s.N}, dT = {s.dT:g} s")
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
    print(f"wrote {out / 'result.npz'}, {out / 'summary.json'} and {len(figs)} figures in {out}")
    return 0


def _cmd_scenario(a: argparse.Namespace) -> int:
    from .equilibria import equilibrium, residual_torque

    s = _scenario(a.scenario)
    for k, v in s.to_dict().items():
        print(f"{k} = {v}")
    for name, seq in (("scenario sigma_eq", s.equilibrium_mrp()), ("smallest rotation", equilibrium(s))):
        eul = np.degrees(rotations.to_euler123(seq))
        print(f"{name}: sigma = {np.array2string(seq, precision=6)}, Euler 1-2-3 = "
              f"{np.array2string(eul, precision=3)} deg, residual torque "
              f"{np.linalg.norm(residual_torque(s, seq)):.2e} N m")
    return 0


def _cmd_compare(a: argparse.Namespace) -> int:
    from .studies.compare import run_compare_cli

    return run_compare_cli(a)


def _cmd_montecarlo(a: argparse.Namespace) -> int:
    from .studies.montecarlo import run_montecarlo_cli

    return run_montecarlo_cli(a)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``tsr-rt`` command."""
    p = argparse.ArgumentParser(prog="tsr-rt", description=__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    ps = sub.add_parser("simulate", help="closed loop on a scenario; figures, data, summary")
    ps.add_argument("--scenario", default="paper", help="'paper', 'recommended' or a TOML file")
    ps.add_argument("--duration", type=float, default=200.0, help="seconds (default 200)")
    ps.add_argument("--out", default="out", help="output folder (default ./out)")
    ps.set_defaults(func=_cmd_simulate)
    pc = sub.add_parser("scenario", help="print a scenario and its equilibria")
    pc.add_argument("--scenario", default="paper", help="'paper', 'recommended' or a TOML file")
    pc.set_defaults(func=_cmd_scenario)
    from .studies.montecarlo import build_parser as _montecarlo_parser

    pm = sub.add_parser("montecarlo", help="robustness campaign: K randomised closed-loop cases; table, JSON, plots")
    _montecarlo_parser(pm)
    pm.set_defaults(func=_cmd_montecarlo)
    from .studies.compare import build_parser as _compare_parser

    pk = sub.add_parser("compare", help="paper, recommended and variants on the same initial conditions; table, JSON, figure")
    _compare_parser(pk)
    pk.set_defaults(func=_cmd_compare)
    a = p.parse_args(argv)
    try:
        return a.func(a)
    except (ValueError, OSError) as e:
        print(f"tsr-rt: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
