"""Regenerate the committed generated files: ``python -m codegen [CPP_OUTDIR [DOCS_OUTDIR]]``
(default cpp/generated and docs): the CasADi model's C, the faces of the parameter table, and the FMU's value references.

``python -m codegen --fixed MISSION.toml OUTDIR``: the model specialised for one mission
(codegen/fixed.py), for a build with ``-DTSR_RT_MODEL_DIR=OUTDIR``."""

from __future__ import annotations

import sys
from pathlib import Path

from . import fmu_ports, params
from .export import generate
from .fixed import HEADER, fixed_header, generate_fixed

if __name__ == "__main__":
    root = Path(__file__).resolve().parent.parent
    args = sys.argv[1:]
    if args[:1] == ["--fixed"]:
        if len(args) != 3:
            sys.exit("usage: python -m codegen --fixed MISSION.toml OUTDIR")
        paths = generate_fixed(Path(args[1]), Path(args[2]))
    else:
        cpp = Path(args[0]) if args else root / "cpp" / "generated"
        docs = Path(args[1]) if len(args) > 1 else root / "docs"
        fixed = cpp / HEADER
        cpp.mkdir(parents=True, exist_ok=True)
        fixed.write_text(fixed_header(None, ""))
        paths = [*generate(cpp), fixed, *params.generate(cpp, docs), *fmu_ports.generate(cpp)]
    for path in paths:
        print(path)
