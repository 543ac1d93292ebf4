"""The error model that codegen exports, on ``layout``'s parameter layout.

The CasADi definition itself is part of the package, ``python/tsr_rt/baselines/model.py``
(the IPOPT baseline needs it in an installed wheel too). It is loaded here by its file path:
importing ``tsr_rt`` would import the compiled core, which is built from what codegen writes.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from .layout import NU, NX, PARAMS

PATH = Path(__file__).resolve().parent.parent / "python" / "tsr_rt" / "baselines" / "model.py"


def _load(path: Path):
    name = "codegen._casadi_model"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


casadi_model = _load(PATH)
MODEL = casadi_model.Model(PARAMS, NX, NU)
NQ = casadi_model.NQ
NP = MODEL.NP

symbols = MODEL.symbols
ode = MODEL.ode
rk4_substep = MODEL.rk4_substep
exported_functions = MODEL.exported_functions
discrete_step = MODEL.discrete_step
