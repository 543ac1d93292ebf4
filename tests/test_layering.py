"""The Python layer is one-way. The modules below tsr_rt.scenario (the schema, the C++
parameters, the equilibria, the tension profiles, rotations and geometry) never import it,
the controller or the simulator. tsr_rt.scenario imports nothing of the controller, the
simulator, the studies or the CLI. Checked on the source's import statements (function-level
ones included), transitively, since importing a submodule at run time runs tsr_rt/__init__,
which imports everything."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "python" / "tsr_rt"

BELOW_SCENARIO = ["tsr_rt.schema", "tsr_rt.core_params", "tsr_rt.equilibria", "tsr_rt.tension_profile",
                  "tsr_rt.rotations", "tsr_rt.geometry"]
ABOVE_SCENARIO = ("tsr_rt.scenario", "tsr_rt.controller", "tsr_rt.sim", "tsr_rt.studies", "tsr_rt.cli",
                  "tsr_rt.baselines", "tsr_rt.plots", "tsr_rt.fmu")


def _module_file(name: str) -> Path | None:
    parts = name.split(".")[1:]
    if not parts:
        return PKG / "__init__.py"
    rel = Path(*parts)
    for p in (PKG / rel.with_suffix(".py"), PKG / rel / "__init__.py"):
        if p.is_file():
            return p
    return None


def _imports(name: str) -> set[str]:
    """The tsr_rt modules module `name` imports (absolute or relative, at any depth)."""
    path = _module_file(name)
    if path is None:
        return set()
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("tsr_rt")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not mod.startswith("tsr_rt"):
                continue
            submodules = {f"{mod}.{a.name}" for a in node.names if _module_file(f"{mod}.{a.name}") is not None}
            # `from . import rotations` imports the module rotations; `from .x import f`, module x.
            out |= submodules if submodules else {mod}
    # The package's own __init__ runs before any of its modules: it is the public face, which
    # imports everything, and not an edge of the layering.
    return out - {name, "tsr_rt"}


def _closure(name: str) -> set[str]:
    seen, todo = set(), [name]
    while todo:
        for m in _imports(todo.pop()):
            if m not in seen:
                seen.add(m)
                todo.append(m)
    return seen


@pytest.mark.parametrize("module", BELOW_SCENARIO)
def test_the_layer_below_the_scenario_does_not_import_it(module) -> None:
    assert _module_file(module) is not None, module
    up = sorted(m for m in _closure(module) if m.startswith(ABOVE_SCENARIO))
    assert up == [], f"{module} imports {up}"


def test_the_scenario_imports_only_the_layer_below() -> None:
    up = sorted(m for m in _closure("tsr_rt.scenario") if m.startswith(ABOVE_SCENARIO[1:]))
    assert up == [], up
    assert {"tsr_rt.core_params", "tsr_rt.equilibria", "tsr_rt.tension_profile"} <= _imports("tsr_rt.scenario")
