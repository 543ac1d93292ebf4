"""The vocabulary every ``tsr-rt`` subcommand shares: the scenario argument (a preset name or a
TOML file), the parallelism flag, ``--quiet``, and strict value types whose errors are one
line naming the flag and the valid range.

Errors: :class:`Parser` prints ``tsr-rt SUBCOMMAND: error: argument --flag: ...`` on one line
(no usage block) and exits with status 2.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import Callable, NoReturn

from .scenario import Scenario

#: The preset names every subcommand accepts for ``--scenario`` (else: a TOML file).
PRESETS: dict[str, Callable[[], Scenario]] = {
    "paper": Scenario.paper,
    "recommended": Scenario.recommended,
    "tether_only": Scenario.tether_only,
}

SCENARIO_HELP = ("'paper', 'recommended' (docs/parameters.md), 'tether_only' (no thrust) or the path "
                 "of a scenario TOML file")


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``PROG: error: MESSAGE`` and exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def scenario(arg: str) -> Scenario:
    """A preset by name, or a scenario TOML file (ValueError naming it otherwise)."""
    if arg in PRESETS:
        return PRESETS[arg]()
    if not Path(arg).is_file():
        raise ValueError(f"--scenario: {arg!r} is neither a preset ({', '.join(PRESETS)}) "
                         f"nor a scenario TOML file")
    return Scenario.from_toml(arg)


def _fmt(x: float) -> str:
    return f"{x:g}"


def _range_text(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool, unit: str) -> str:
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        return f"{_fmt(lo)} {'<' if lo_open else '<='} value {'<' if hi_open else '<='} {_fmt(hi)}{u}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {_fmt(lo)}{u}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {_fmt(hi)}{u}"
    return "any finite number" + (f" [{unit}]" if unit else "")


def _checked(what: str, rng: str, convert: Callable[[str], float], ok: Callable[[float], bool],
             name: str) -> Callable[[str], float]:
    """An argparse type: ``convert(text)``, refused unless ``ok``; the error names the range."""

    def parse(text: str) -> float:
        try:
            v = convert(text)
        except ValueError:
            v = None
        if v is None or not ok(v):
            raise argparse.ArgumentTypeError(f"must be {what}, {rng}; got {text!r}")
        return v

    parse.__name__ = name
    parse.range_text = rng  # type: ignore[attr-defined]
    return parse


def real(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
         hi_open: bool = False, unit: str = "") -> Callable[[str], float]:
    """An argparse type: a finite real number in the range (bounds inclusive unless open)."""
    def ok(v: float) -> bool:
        return (math.isfinite(v) and (lo is None or (v > lo if lo_open else v >= lo))
                and (hi is None or (v < hi if hi_open else v <= hi)))

    return _checked("a finite number", _range_text(lo, hi, lo_open, hi_open, unit), float, ok, "number")


def integer(lo: int | None = None, hi: int | None = None, *, unit: str = "") -> Callable[[str], int]:
    """An argparse type: an integer in [lo, hi]."""
    def ok(v: float) -> bool:
        return (lo is None or v >= lo) and (hi is None or v <= hi)

    return _checked("an integer", _range_text(lo, hi, False, False, unit), int, ok, "integer")  # type: ignore[return-value]


_TRUE = ("true", "yes", "on", "1")
_FALSE = ("false", "no", "off", "0")


def boolean(text: str) -> bool:
    """An argparse type: true/false (also yes/no, on/off, 1/0); anything else is an error."""
    t = text.strip().lower()
    if t in _TRUE:
        return True
    if t in _FALSE:
        return False
    raise argparse.ArgumentTypeError(f"must be true or false (or yes/no, on/off, 1/0); got {text!r}")


boolean.__name__ = "boolean"


def vector3(unit: str) -> Callable[[str], list[float]]:
    """An argparse type: three finite numbers separated by commas, e.g. ``0,0.1,-2``."""

    def parse(text: str) -> list[float]:
        parts = text.split(",")
        try:
            v = [float(p) for p in parts]
        except ValueError:
            v = []
        if len(v) != 3 or not all(math.isfinite(x) for x in v):
            raise argparse.ArgumentTypeError(
                f"must be three finite numbers separated by commas, e.g. 0,0,1 [{unit}]; got {text!r}")
        return v

    parse.__name__ = "vector"
    return parse


#: --duration of every subcommand: positive, at most a day of simulated time.
MAX_DURATION_S = 86400.0
duration = real(0.0, MAX_DURATION_S, lo_open=True, unit="s")
#: --workers of every subcommand.
workers = integer(1, 1024)


def add_scenario(p: argparse.ArgumentParser, help: str = SCENARIO_HELP, default: str = "paper") -> None:
    p.add_argument("--scenario", default=default, metavar="PRESET|FILE", help=f"{help} (default: {default})")


def add_duration(p: argparse.ArgumentParser, default: float, what: str = "simulated time") -> None:
    p.add_argument("--duration", type=duration, default=default, metavar="SECONDS",
                   help=f"{what} [s], 0 < value <= {MAX_DURATION_S:g} (default {default:g})")


def add_workers(p: argparse.ArgumentParser, default: int, what: str) -> None:
    p.add_argument("--workers", type=workers, default=default, metavar="N",
                   help=f"{what}, 1 <= N <= 1024 (1: in this process; default {default})")


def add_out(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument("--out", default=default, metavar="DIR",
                   help=f"output folder, created if needed (default ./{default})")


def add_quiet(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quiet", "-q", action="store_true",
                   help="no progress bar and no log lines on stderr (results and errors still print)")


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def log(quiet: bool) -> Callable[[str], None]:
    """A logger to stderr, or a no-op when quiet."""
    if quiet:
        return lambda _m: None
    return lambda m: print(m, file=sys.stderr, flush=True)


def fail(prog: str, message: str) -> int:
    """Print ``prog: error: message`` on stderr; return the exit status 1 (a run that failed)."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    return 1

