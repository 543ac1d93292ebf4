"""What every output folder holds besides its results: ``scenario.toml`` (loads back to an
equal :class:`~tsr_rt.Scenario`) and ``manifest.json`` (the tsr_rt version, the commit the
compiled core was built from when known, the command line, the date), and JSON that is
always valid (undefined values are null, never NaN)."""

from __future__ import annotations

import datetime
import json
import platform
import sys
from pathlib import Path
from typing import Any, Sequence

from .jsonable import jsonable
from .scenario import Scenario


def write_json(path: str | Path, data: Any, indent: int = 2) -> Path:
    """``data`` as strict JSON (non-finite floats as null; NaN is refused, not written)."""
    path = Path(path)
    path.write_text(json.dumps(jsonable(data), indent=indent, allow_nan=False) + "\n")
    return path


def commit() -> str | None:
    """The git commit the compiled core was built from ("-dirty": with uncommitted changes),
    or None when it was not built from a git checkout."""
    from . import _core

    c = getattr(_core, "__commit__", "")
    return c or None


def manifest(argv: Sequence[str] | None = None, **extra: Any) -> dict[str, Any]:
    """The record of a run: version, commit, command line, date (UTC, ISO 8601), Python."""
    from . import __version__

    return {
        "tsr_rt_version": __version__,
        "commit": commit(),
        "command": ["tsr-rt", *argv] if argv is not None else list(sys.argv),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "platform": platform.platform(),
        **extra,
    }


def write_run_record(out: str | Path, scenario: Scenario, argv: Sequence[str] | None = None,
                     **extra: Any) -> list[Path]:
    """Write ``scenario.toml`` and ``manifest.json`` into ``out``; return their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    scenario.to_toml(out / "scenario.toml")
    return [out / "scenario.toml", write_json(out / "manifest.json", manifest(argv, **extra))]
