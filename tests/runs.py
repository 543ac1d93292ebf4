"""Checks shared by the tests that fly closed loops."""

from __future__ import annotations

import numpy as np

from tsr_rt import Scenario, SimResult


def assert_clean(r: SimResult, s: Scenario) -> None:
    """No NaN in any recorded array, every control in the scenario's bounds, every status 0,
    and the plant's attitude and the error MRP in the |sigma| <= 1 set."""
    for name in ("sigma", "omega", "u", "sigma_e", "cost", "tension", "sigma_eq_t", "tension_torque"):
        assert np.all(np.isfinite(getattr(r, name))), name
    assert np.all(r.u >= s.u_min) and np.all(r.u <= s.u_max), "control out of bounds"
    assert not np.any(r.status), f"nonzero statuses {np.unique(r.status)}"
    assert np.all(np.linalg.norm(r.sigma, axis=1) <= 1.0 + 1e-12), "plant left the |sigma| <= 1 set"
    assert np.all(np.linalg.norm(r.sigma_e, axis=1) <= 1.0 + 1e-12), "error MRP left the |sigma| <= 1 set"
