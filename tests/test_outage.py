"""Samples with no navigation (Controller.step_predicted, tsr_rt_feedback_predicted): the
controller flies its own prediction for up to max_predicted_samples in a row (status 6), then
returns the safe control (status 7) until a measurement comes back.

References: the model's own prediction (predicted_states, computed on its own path), the
bounds, and the same closed loop with every sample measured."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import tsr_rt
from tsr_rt import metrics, rotations
from tsr_rt.sim.simulate import make_plant

PREDICTED, NAVIGATION_LOST = 6, 7


def loop(s: tsr_rt.Scenario, K: int, outage: range = range(0), omega0=(0.02, -0.03, 0.025)) -> dict:
    """The closed loop on the C++ plant with no navigation over the samples in ``outage``."""
    c = tsr_rt.Controller(s)
    plant = make_plant(s, 20)
    sigma, omega = np.zeros(3), np.array(omega0, dtype=float)
    rec = {"u": np.empty((K, 4)), "status": np.empty(K, dtype=int), "sigma": np.empty((K, 3)),
           "omega": np.empty((K, 3)), "sigma_eq": np.empty((K, 3)), "predicted": np.empty(K, dtype=int)}
    for k in range(K):
        u, info = c.step_predicted() if k in outage else c.step(sigma, omega)
        rec["u"][k], rec["status"][k], rec["predicted"][k] = u, info.status, info.predicted
        rec["sigma"][k], rec["omega"][k], rec["sigma_eq"][k] = sigma, omega, c.sigma_eq
        sigma, omega = plant.advance(sigma, omega, u, None)
    return rec


def settling(rec: dict, dT: float) -> float:
    xn = metrics.x_norm(rotations.relative_rows(rec["sigma"], rec["sigma_eq"]), rec["omega"])
    return metrics.settling_time(np.arange(len(xn)) * dT, xn)


def test_a_predicted_sample_uses_the_models_own_prediction() -> None:
    s = tsr_rt.Scenario.recommended()
    c = tsr_rt.Controller(s)
    plant = make_plant(s, 20)
    sigma, omega = np.zeros(3), np.array([0.02, -0.03, 0.025])
    for _ in range(30):
        u, _ = c.step(sigma, omega)
        sigma, omega = plant.advance(sigma, omega, u, None)
    for k in range(5):
        expected = c.predicted_states()[1]  # x(1) of the last solution: the model, under u
        u, info = c.step_predicted()
        assert info.status == PREDICTED and info.predicted == k + 1
        assert np.array_equal(info.x, expected)
        assert np.all(u >= s.u_min) and np.all(u <= s.u_max)


@pytest.mark.parametrize("preset, length", [("paper", 10), ("recommended", 10), ("recommended", 3)])
def test_an_outage_within_the_limit_is_flown_and_the_loop_settles_as_without_it(preset, length) -> None:
    s = getattr(tsr_rt.Scenario, preset)()
    K = int(200 / s.dT)
    base = loop(s, K)
    out = loop(s, K, range(200, 200 + length))
    assert (out["status"][200:200 + length] == PREDICTED).all()
    assert (np.delete(out["status"], range(200, 200 + length)) == 0).all()
    assert out["predicted"][200 + length - 1] == length and out["predicted"][200 + length] == 0
    assert np.all(out["u"] >= s.u_min) and np.all(out["u"] <= s.u_max)
    t_base, t_out = settling(base, s.dT), settling(out, s.dT)
    assert np.isfinite(t_base) and abs(t_out - t_base) <= 0.1 * t_base, (t_base, t_out)


def test_past_the_limit_the_safe_control_then_a_measurement_recovers() -> None:
    s = dataclasses.replace(tsr_rt.Scenario.recommended(), max_predicted_samples=4)
    rec = loop(s, 400, range(100, 110))
    assert (rec["status"][100:104] == PREDICTED).all()
    assert (rec["status"][104:110] == NAVIGATION_LOST).all()
    assert (rec["u"][104:110, 1:] == 0.0).all()            # no thrust
    assert (rec["u"][104:110, 0] == rec["u"][103, 0]).all()  # dl held where it was
    assert (rec["status"][110:] == 0).all()


def test_no_navigation_before_any_measurement_is_navigation_lost() -> None:
    c = tsr_rt.Controller(tsr_rt.Scenario.paper())
    u, info = c.step_predicted()
    assert info.status == NAVIGATION_LOST and info.status_text == "navigation lost"
    assert np.array_equal(u, np.zeros(4))


def test_an_outage_with_the_adaptive_estimate_on_settles_as_without_it() -> None:
    s = dataclasses.replace(tsr_rt.Scenario.recommended(), adaptive=True)
    base, out = loop(s, 2000), loop(s, 2000, range(250, 258))
    assert set(np.unique(out["status"]).tolist()) <= {0, PREDICTED}
    t_base, t_out = settling(base, s.dT), settling(out, s.dT)
    assert np.isfinite(t_base) and abs(t_out - t_base) <= 0.1 * t_base, (t_base, t_out)


TENSION_STALE = 8


def test_a_tension_dropout_keeps_the_last_tension_and_says_so_past_the_timeout() -> None:
    """With tension_timeout = 0.5 s the tension stops coming at sample 50 for 12 samples: the
    controls are those of a twin that keeps measuring the same tension (the last one is kept),
    statuses are 0 while its age is <= 0.5 s and 8 past it, and the next tension clears it."""
    s = dataclasses.replace(tsr_rt.Scenario.recommended(), tension_timeout=0.5)
    a, b = tsr_rt.Controller(s), tsr_rt.Controller(s)
    plant = make_plant(s, 20)
    sigma, omega = np.zeros(3), np.array([0.02, -0.03, 0.025])
    T = np.asarray(s.T, dtype=float)
    for k in range(100):
        dropout = 50 <= k < 62
        ua, ia = a.step(sigma, omega, tension=T)
        ub, ib = b.step(sigma, omega) if dropout else b.step(sigma, omega, tension=T)
        assert np.array_equal(ua, ub), k
        age = (k - 49) * s.dT if dropout else 0.0
        assert ib.tension_age == pytest.approx(age, abs=1e-12), k
        assert ib.tension_stale == (age > 0.5) and ib.status == (TENSION_STALE if age > 0.5 else 0), k
        assert ia.status == 0 and not ia.tension_stale
        sigma, omega = plant.advance(sigma, omega, ua, None)


def test_no_timeout_by_default_and_the_status_text() -> None:
    c = tsr_rt.Controller(tsr_rt.Scenario.paper())
    for _ in range(30):
        _, info = c.step(np.zeros(3), np.array([0.01, 0.0, 0.0]))
        assert info.status == 0 and not info.tension_stale
    s = dataclasses.replace(tsr_rt.Scenario.paper(), tension_timeout=0.05)
    c = tsr_rt.Controller(s)
    c.step(np.zeros(3), np.zeros(3))
    _, info = c.step(np.zeros(3), np.zeros(3))
    assert info.status == TENSION_STALE and info.status_text == "tension stale"
