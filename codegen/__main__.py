"""Regenerate the committed C model: ``python -m codegen [OUTDIR]`` (default cpp/generated)."""

from __future__ import annotations

import sys
from pathlib import Path

from .export import generate

if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent / "cpp" / "generated"
    for path in generate(out):
        print(path)
