"""A Scenario as the C++ parameters (``tsr_rt._core.Params``), field by field from the schema,
and the checks and packings the C++ core does on them."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .schema import PARAMS


Arr = NDArray[np.float64]

#: A tsr_rt.Scenario, or any object with the schema's fields as attributes and an
#: ``equilibrium_mrp()``: this module sits below tsr_rt.scenario, which imports it.
ScenarioLike = Any


def to_params(scenario: ScenarioLike, *, T: ArrayLike | None = None, sigma_eq: ArrayLike | None = None,
              **overrides: Any) -> "_core.Params":
    """The C++ parameters of a scenario; the computed equilibrium stands in for sigma_eq None.
    ``T``, ``sigma_eq`` and any other field name in ``overrides`` replace the scenario's."""
    values = {"T": T, "sigma_eq": sigma_eq, **overrides}
    unknown = set(overrides) - {p.name for p in PARAMS}
    if unknown:
        raise ValueError(f"unknown parameter(s) {sorted(unknown)}")
    out = _core.Params()
    for p in PARAMS:
        v = values.get(p.name)
        if v is None:
            v = scenario.equilibrium_mrp() if p.name == "sigma_eq" else getattr(scenario, p.name)
        setattr(out, p.name, v)
    return out


def validate(scenario: ScenarioLike) -> "tuple[_core.Refusal, str]":
    """tsr_rt::validate on a scenario: (Refusal.NONE, '') when a controller can be built, else
    the kind of the rule that refuses it and the reason. A computed equilibrium (sigma_eq None)
    is not computed for this: its rule is skipped."""
    params = _core.Params()
    for p in PARAMS:
        v = getattr(scenario, p.name)
        if v is not None:
            setattr(params, p.name, v)
    return _core.validate(params, check_equilibrium=scenario.sigma_eq is not None)


def param_vector(scenario: ScenarioLike, T: ArrayLike | None = None, sigma_eq: ArrayLike | None = None) -> Arr:
    """The generated model's parameter vector p (packed by the C++ core); ``T`` and
    ``sigma_eq`` replace the scenario's."""
    return np.array(_core.pack_params(to_params(scenario, T=T, sigma_eq=sigma_eq)))
