"""Regenerate the committed generated files: ``python -m codegen [CPP_OUTDIR [DOCS_OUTDIR]]``
(default cpp/generated and docs): the CasADi model's C, the faces of the parameter table, and the FMU's value references."""

from __future__ import annotations

import sys
from pathlib import Path

from . import fmu_ports, params
from .export import generate

if __name__ == "__main__":
    root = Path(__file__).resolve().parent.parent
    cpp = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "cpp" / "generated"
    docs = Path(sys.argv[2]) if len(sys.argv) > 2 else root / "docs"
    for path in [*generate(cpp), *params.generate(cpp, docs), *fmu_ports.generate(cpp)]:
        print(path)
