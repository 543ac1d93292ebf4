"""The committed generated C (cpp/generated/) is exactly what codegen writes, and is plain C."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

pytest.importorskip("casadi")

from codegen import layout  # noqa: E402
from codegen.export import generate  # noqa: E402
from codegen.model import exported_functions  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
COMMITTED = REPO / "cpp" / "generated"
FILES = ("tsr_model.c", "tsr_model.h", "tsr_model_layout.h")
REGEN = "cpp/generated is stale: run `python -m codegen` from the repo root and commit the result"


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("gen")
    paths = generate(out)
    assert sorted(p.name for p in paths) == sorted(FILES)
    return out


def test_generated_files_listed(regenerated):
    assert sorted(p.name for p in regenerated.iterdir()) == sorted(FILES)
    for name in FILES:
        assert (COMMITTED / name).is_file(), f"missing cpp/generated/{name}: {REGEN}"


@pytest.mark.parametrize("name", FILES)
def test_committed_matches_regenerated(regenerated, name):
    new = (regenerated / name).read_bytes()
    old = (COMMITTED / name).read_bytes()
    if new != old:
        a, b = old.decode(errors="replace").splitlines(), new.decode(errors="replace").splitlines()
        first = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
        pytest.fail(f"{name} differs from a fresh generation (first difference at line {first + 1}; "
                    f"{len(a)} vs {len(b)} lines). {REGEN}")


@pytest.mark.parametrize("name", FILES)
def test_no_heap_and_no_casadi_headers(name):
    text = (COMMITTED / name).read_text()
    code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)  # comments may mention anything
    code = re.sub(r"//[^\n]*", "", code)
    for fn in ("malloc", "calloc", "realloc", "free"):
        assert not re.search(rf"\b{fn}\s*\(", code), f"{name} calls {fn}()"
    includes = re.findall(r'#\s*include\s*[<"]([^>"]+)[>"]', code)
    assert not [i for i in includes if "casadi" in i.lower()], f"{name} includes {includes}"
    allowed = {"math.h", "string.h", "stdlib.h", "stdio.h", "stddef.h", "stdint.h"}
    assert set(includes) <= allowed, f"{name} includes {includes}"


def test_generated_c_includes_only_math():
    code = (COMMITTED / "tsr_model.c").read_text()
    assert re.findall(r'#\s*include\s*[<"]([^>"]+)[>"]', code) == ["math.h"]


def test_generated_entry_points_present():
    """Every function of codegen.model.exported_functions() is declared and defined."""
    c = (COMMITTED / "tsr_model.c").read_text()
    h = (COMMITTED / "tsr_model.h").read_text()
    names = [f.name() for f in exported_functions()]
    assert "tsr_ode" in names
    for fn in names:
        assert re.search(rf"\bint {fn}\(const casadi_real\*\* arg", h), fn
        assert re.search(rf"\b{fn}\(const casadi_real\*\* arg", c), fn


def test_layout_header_matches_layout():
    text = (COMMITTED / "tsr_model_layout.h").read_text()
    defs = dict(re.findall(r"#define (\w+) (.+)", text))
    assert int(defs["TSR_NX"]) == layout.NX
    assert int(defs["TSR_NU"]) == layout.NU
    assert int(defs["TSR_NP"]) == layout.NP
    for name, (off, size) in layout.offsets().items():
        assert int(defs[f"TSR_P_{name.upper()}"]) == off
        assert int(defs[f"TSR_P_{name.upper()}_SIZE"]) == size
    assert defs["TSR_P_NAMES"] == '"' + ",".join(f"{n}:{s}" for n, s in layout.PARAMS) + '"'
    assert sum(s for _, s in layout.PARAMS) == layout.NP
    core = pytest.importorskip("tsr_rt._core")
    assert core.PARAM_LAYOUT == defs["TSR_P_NAMES"].strip('"')  # the built extension uses this header
