"""tsr_rt.metrics on hand-made runs whose figures are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tsr_rt import metrics

DT = 0.1


def _u() -> np.ndarray:
    """20 samples: dl ramps 0.1, 0.2, 0.3 then 0; tau_F = (2, -1, 0) for 10 samples, then (0, 0, -0.5)."""
    u = np.zeros((20, 4))
    u[:3, 0] = [0.1, 0.2, 0.3]
    u[:10, 1:] = [2.0, -1.0, 0.0]
    u[10:, 1:] = [0.0, 0.0, -0.5]
    return u


def test_settling_time():
    t = np.arange(6) * DT
    assert metrics.settling_time(t, [1.0, 0.5, 0.02, 0.005, 0.001, 0.0]) == pytest.approx(0.3)
    assert metrics.settling_time(t, [1.0, 0.0, 0.0, 0.02, 0.0, 0.0]) == pytest.approx(0.4)  # came back above
    assert metrics.settling_time(t, np.zeros(6)) == 0.0                                  # settled throughout
    assert math.isnan(metrics.settling_time(t, [0.0, 0.0, 0.0, 0.0, 0.0, 0.01]))          # at tol: not below
    assert metrics.settling_time(t, [0.5] * 3 + [0.05] * 3, tol=0.1) == pytest.approx(0.3)


def test_x_norm():
    se = np.array([[0.3, 0.0, 0.0], [0.0, 0.0, 0.0]])
    w = np.array([[0.0, 0.4, 0.0], [0.0, 0.0, -2.0]])
    np.testing.assert_allclose(metrics.x_norm(se, w), [0.5, 2.0], rtol=0, atol=1e-15)


def test_control_metrics():
    u = _u()
    assert metrics.impulse(u, DT) == pytest.approx((3.0 * 10 + 0.5 * 10) * DT)
    assert metrics.peak_thrust(u) == 2.0
    assert metrics.final_thrust(u) == 0.5
    assert metrics.final_dl(u) == 0.0
    assert metrics.standing_thrust(u, DT, window=0.5) == 0.5     # last 5 samples
    assert metrics.standing_thrust(u, DT, window=1.5) == 2.0     # last 15 samples reach tau = 2
    assert metrics.standing_thrust(u, DT, window=0.0) == 0.5     # at least the last sample
    assert metrics.max_dl_step(u) == pytest.approx(0.3)          # 0.3 -> 0
    assert metrics.peak_tm_speed(u, DT) == pytest.approx(3.0)
    v = u.copy()
    v[:, 0] = 0.05
    assert metrics.max_dl_step(v) == pytest.approx(0.05)         # from the previous control 0


def test_torques_counts_and_step_times():
    u = _u()
    tt = np.zeros((20, 3))
    tt[-1] = [0.0, 3.0, 4.0]
    assert metrics.final_tension_torque(tt) == pytest.approx(5.0)
    assert metrics.final_residual_torque(tt, u) == pytest.approx(math.hypot(3.0, 3.5))
    assert metrics.count([0, 3, 0, -1]) == 2 and metrics.count(np.array([True, False])) == 1
    prep, fb = np.full(100, 1e-6), np.arange(100) * 1e-6
    st = metrics.step_times_us(prep, fb)
    assert set(st) == {"worst_step_time_us", "median_step_time_us"}
    assert st["worst_step_time_us"] == pytest.approx(100.0) and st["median_step_time_us"] == pytest.approx(50.5)
    assert metrics.step_times_us(prep, fb, p99=True)["p99_step_time_us"] == pytest.approx(1.0 + 98.01)
