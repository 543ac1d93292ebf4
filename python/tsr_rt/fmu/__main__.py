"""``python -m tsr_rt.fmu build [--scenario PRESET|FILE] [--duration S] --out FILE``."""

from __future__ import annotations

import sys

from .. import cli_args
from .package import build_fmu


def main(argv: list[str] | None = None) -> int:
    parser = cli_args.Parser(prog="python -m tsr_rt.fmu", description="Build the controller as an FMI 2.0 "
                             "co-simulation FMU (linux64).")
    sub = parser.add_subparsers(dest="command", required=True)
    pb = sub.add_parser("build", help="write the FMU of a scenario")
    cli_args.add_scenario(pb)
    cli_args.add_duration(pb, 200.0, "the default experiment's stop time")
    pb.add_argument("--out", default="tsr_rt.fmu", metavar="FILE", help="the FMU to write (default tsr_rt.fmu)")
    args = parser.parse_args(argv)
    try:
        scenario = cli_args.scenario(args.scenario)
        path = build_fmu(args.out, scenario, duration=args.duration)
    except (ValueError, FileNotFoundError, RuntimeError) as e:
        return cli_args.fail(parser.prog, str(e))
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
