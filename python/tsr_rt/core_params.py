"""A Scenario as the C++ parameters (``tsr_rt._core.Params``), field by field from the schema,
and the checks and packings the C++ core does on them."""

from __future__ import annotations

from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .schema import PARAMS


Arr = NDArray[np.float64]

#: The controller's precisions: the scalar its C++ core computes in (tsr_rt_real_bytes in C).
#: Every array in and out of it is float64 either way.
PRECISIONS = ("float64", "float32")


def core(precision: str = "float64") -> ModuleType:
    """The compiled core of a precision: ``tsr_rt._core`` (float64) or ``tsr_rt._core_f32``
    (float32, the controller as a single-precision FPU's build computes it, against the same
    float64 plant). Raises ValueError for another name, ImportError naming the build option
    when the float32 module was not built."""
    if precision == "float64":
        return _core
    if precision != "float32":
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    try:
        from . import _core_f32
    except ImportError:
        raise ImportError("precision='float32' needs tsr_rt._core_f32, which this install was built without "
                          "(-Ccmake.define.TSR_RT_PYTHON_FLOAT32=OFF): reinstall with it ON, the default") from None
    return _core_f32

#: A tsr_rt.Scenario, or any object with the schema's fields as attributes and an
#: ``equilibrium_mrp()``: this module sits below tsr_rt.scenario, which imports it.
ScenarioLike = Any


def to_params(scenario: ScenarioLike, *, T: ArrayLike | None = None, sigma_eq: ArrayLike | None = None,
              precision: str = "float64", **overrides: Any) -> "_core.Params":
    """The C++ parameters of a scenario (of the ``precision``'s core); the computed equilibrium
    stands in for sigma_eq None. ``T``, ``sigma_eq`` and any other field name in ``overrides``
    replace the scenario's."""
    values = {"T": T, "sigma_eq": sigma_eq, **overrides}
    unknown = set(overrides) - {p.name for p in PARAMS}
    if unknown:
        raise ValueError(f"unknown parameter(s) {sorted(unknown)}")
    mod = core(precision)
    out = mod.Params()
    given = {}
    for p in PARAMS:
        v = values.get(p.name)
        if v is None:
            v = scenario.equilibrium_mrp() if p.name == "sigma_eq" else getattr(scenario, p.name)
        given[p.name] = v
        setattr(out, p.name, v)
    # The box from the doubles, as the C API's create holds it (inward in float32).
    mod.hold_box(out, np.concatenate([[given["dl_min"]], given["tau_min"]]),
                 np.concatenate([[given["dl_max"]], given["tau_max"]]), float(given["dl_rate_max"]))
    return out


def validate(scenario: ScenarioLike, precision: str = "float64") -> "tuple[_core.Refusal, str]":
    """tsr_rt::validate on a scenario, as the ``precision``'s core checks it: (Refusal.NONE, '')
    when a controller can be built, else the kind of the rule that refuses it and the reason.
    A computed equilibrium (sigma_eq None) is not computed for this: its rule is skipped."""
    mod = core(precision)
    params = mod.Params()
    for p in PARAMS:
        v = getattr(scenario, p.name)
        if v is not None:
            setattr(params, p.name, v)
    return mod.validate(params, check_equilibrium=scenario.sigma_eq is not None)


def param_vector(scenario: ScenarioLike, T: ArrayLike | None = None, sigma_eq: ArrayLike | None = None) -> Arr:
    """The generated model's parameter vector p (packed by the C++ core); ``T`` and
    ``sigma_eq`` replace the scenario's."""
    return np.array(_core.pack_params(to_params(scenario, T=T, sigma_eq=sigma_eq)))
