"""The FMU file: modelDescription.xml, the binary and the start values, zipped."""

from __future__ import annotations

import platform
import zipfile
from pathlib import Path

from ..core_params import validate
from ..scenario import Scenario
from .model_description import MODEL_IDENTIFIER, model_description, start_values

#: Where the wheel installs the binary (CMake target tsr_rt_fmi2).
BINARY = Path(__file__).resolve().parent / "binaries" / f"{MODEL_IDENTIFIER}.so"


def _platform_folder() -> str:
    """FMI 2.0's folder for this machine's binary."""
    if platform.system() == "Linux" and platform.machine() in ("x86_64", "AMD64"):
        return "linux64"
    raise RuntimeError(f"the FMU binary is built for 64-bit x86 Linux (FMI 2.0's linux64) only, not "
                       f"{platform.system()} {platform.machine()}")


def build_fmu(out: str | Path, scenario: Scenario | None = None, *, duration: float = 200.0,
              binary: str | Path | None = None) -> Path:
    """Write the FMI 2.0 co-simulation FMU of ``scenario`` (default: the paper's) to ``out``.

    The scenario's values are the parameters' start values; every one stays settable before
    initialisation. ``duration`` [s] is the default experiment's stop time. ``binary``: the
    FMI layer's shared object (default: the one installed with tsr_rt). Returns ``out``.
    Raises FileNotFoundError without a binary, ValueError for a scenario tsr_rt refuses."""
    s = Scenario.paper() if scenario is None else scenario
    so = BINARY if binary is None else Path(binary)
    if not so.is_file():
        raise FileNotFoundError(f"no FMU binary at {so}: the wheel builds it on Linux (CMake option TSR_RT_BUILD_FMU)")
    kind, why = validate(s)
    if why:
        raise ValueError(f"the scenario is refused ({kind.name}): {why}")
    folder = _platform_folder()
    xml = model_description(s, duration)
    values = start_values(s)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", xml)
        z.write(so, f"binaries/{folder}/{MODEL_IDENTIFIER}.so")
        z.writestr("resources/start_values.txt", values)
        z.writestr("resources/scenario.toml", s.toml_text())
    return out
