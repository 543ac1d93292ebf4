"""The C API (tsr_rt.h), driven through _core.CApiController, against the Python binding."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import tsr_rt
from tsr_rt import _core
from tsr_rt.sim.plant import Plant


def _fields(s: tsr_rt.Scenario) -> dict:
    """tsr_rt_params fields of a Scenario (row-major matrices), built here independently of
    tsr_rt.core_params.to_params so a mistake in either shows."""
    return {
        "J": s.J.ravel().tolist(), "C": s.C.tolist(), "alpha": s.alpha, "beta": s.beta, "l0": s.l0,
        "T": s.T.tolist(), "sigma_eq": s.equilibrium_mrp().tolist(), "dT": s.dT, "m": s.m, "N": s.N,
        "Q": s.Q.ravel().tolist(), "R_l": s.R_l, "R_tau": s.R_tau.ravel().tolist(), "dl_max": s.dl_max,
        "tau_min": s.tau_min.tolist(), "tau_max": s.tau_max.tolist(),
        "terminal_weight": s.terminal_weight, "terminal_soft": s.terminal_soft,
        "S_l": s.S_l, "S_tau": s.S_tau.ravel().tolist(), "terminal_riccati": int(s.terminal_riccati),
        "stage_from_one": int(s.stage_from_one), "dl_rate_max": s.dl_rate_max,
    }


@pytest.mark.parametrize("variant", [
    {},
    {"N": 5, "terminal_weight": 3.0},
    {"N": 10, "S_l": 5.0, "S_tau": np.eye(3) * 0.01, "terminal_riccati": True, "stage_from_one": True,
     "dl_rate_max": 0.05},
    {"J": np.array([[1500.0, 30.0, -20.0], [30.0, 2000.0, 10.0], [-20.0, 10.0, 3000.0]]), "sigma_eq": None},
])
def test_c_api_matches_python_binding(variant: dict) -> None:
    s = dataclasses.replace(tsr_rt.Scenario.paper(), **variant)
    py_ctrl = tsr_rt.Controller(s)
    c_ctrl = _core.CApiController(_fields(s))
    plant = Plant(s)
    sig, w = np.zeros(3), np.array([0.02, -0.03, 0.05])
    worst = 0.0
    for _ in range(300):
        u_py, info = py_ctrl.step(sig, w)
        u_c, status = c_ctrl.step(sig, w)
        assert status == info.status == 0
        worst = max(worst, float(np.abs(u_py - u_c).max()))
        sig, w = plant.advance(sig, w, u_py)
    print(f"max |u_C - u_Python| over 300 steps: {worst:.3e}")
    assert worst <= 1e-12


def test_c_api_paper_defaults_are_the_paper_scenario() -> None:
    """tsr_rt_params_paper() (C++ paper_config) against Scenario.paper(): identical controls."""
    s = tsr_rt.Scenario.paper()
    py_ctrl, c_ctrl = tsr_rt.Controller(s), _core.CApiController()
    plant = Plant(s)
    sig, w = np.zeros(3), np.zeros(3)
    for _ in range(100):
        u_py, _ = py_ctrl.step(sig, w)
        u_c, _ = c_ctrl.step(sig, w)
        assert np.abs(u_py - u_c).max() <= 1e-12
        sig, w = plant.advance(sig, w, u_py)


@pytest.mark.parametrize("field, value, words", [
    ("N", 0, "N must be"), ("N", 51, "N must be"), ("l0", -1.0, "l0"),
    ("J", [1.0, 0, 0, 0, -1.0, 0, 0, 0, 1.0], "positive definite"),
    ("tau_min", [20.0, -15.0, -15.0], "u_min"), ("dT", 0.0, "dT"), ("m", 0, "m"),
])
def test_c_api_rejects_bad_params_with_a_message(field: str, value, words: str) -> None:
    with pytest.raises(ValueError, match="invalid parameters.*" + words):
        _core.CApiController({field: value})


def test_c_api_bad_measurement_is_safe() -> None:
    c = _core.CApiController()
    u, status = c.step(np.array([np.nan, 0.0, 0.0]), np.zeros(3))
    assert status == 4  # TSR_RT_INVALID_MEASUREMENT
    assert np.all(np.isfinite(u)) and u[0] == 0.0 and np.all(u[1:] == 0.0)
    u, status = c.step(np.zeros(3), np.zeros(3))
    assert status == 0 and np.all(np.isfinite(u))
