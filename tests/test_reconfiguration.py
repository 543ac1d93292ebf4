"""Run-time reconfiguration of the bounds (Controller.set_bounds, tsr_rt_set_bounds): an
actuator lost, derated or stuck, told to a running controller without re-creating it.

Reference values: the bounds themselves (exact), the other QP path on the same loop (the
dense active set and the stagewise interior point are separate solvers of the same QP), and
a twin controller left alone (a refused call must change nothing, bit for bit)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import tsr_rt
from tsr_rt import _core
from tsr_rt.scenario import ParameterRefusal
from tsr_rt.sim.simulate import make_plant

OMEGA0 = np.array([0.02, -0.03, 0.025])  # a tumble that keeps the thrusters busy [rad/s]


def run(s: tsr_rt.Scenario, K: int, events: dict[int, tuple[np.ndarray, np.ndarray]],
        ctrl: tsr_rt.Controller | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The closed loop on the C++ plant, set_bounds(lower, upper) before sample k for each
    k in events. Returns (u, status) per sample."""
    c = ctrl or tsr_rt.Controller(s)
    plant = make_plant(s, 20)
    sigma, omega = np.zeros(3), OMEGA0.copy()
    U, st = np.empty((K, 4)), np.empty(K, dtype=int)
    for k in range(K):
        if k in events:
            c.set_bounds(*events[k])
        U[k], info = c.step(sigma, omega)
        st[k] = info.status
        sigma, omega = plant.advance(sigma, omega, U[k], None)
    return U, st


def lost_axis(s: tsr_rt.Scenario, axis: int) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = s.u_min.copy(), s.u_max.copy()
    lo[1 + axis] = hi[1 + axis] = 0.0
    return lo, hi


@pytest.mark.parametrize("qp_path", [1, 2])
def test_a_lost_thruster_axis_gives_zero_on_it_from_the_next_sample_on_both_qp_paths(qp_path) -> None:
    s = dataclasses.replace(tsr_rt.Scenario.recommended(), qp_path=qp_path)
    U, st = run(s, 300, {100: lost_axis(s, 0)})
    assert np.abs(U[:100, 1]).max() > 1.0  # the axis was in use before
    assert (U[100:, 1] == 0.0).all()       # exactly 0 after: a bound, not a weight
    assert (st == 0).all()


def test_the_two_qp_paths_agree_after_a_reconfiguration() -> None:
    """Thruster y derated to 20 % at sample 60, the TM stuck at sample 120: the dense and the
    stagewise QP give the same controls (separate solvers of the same problem)."""
    base = tsr_rt.Scenario.recommended()
    U = {}
    for path in (1, 2):
        s = dataclasses.replace(base, qp_path=path)
        c = tsr_rt.Controller(s)
        lo, hi = s.u_min.copy(), s.u_max.copy()
        lo[2], hi[2] = 0.2 * lo[2], 0.2 * hi[2]
        U[path], _ = run(s, 120, {60: (lo, hi)}, c)
        dl = U[path][-1, 0]
        lo2, hi2 = lo.copy(), hi.copy()
        lo2[0] = hi2[0] = dl
        U2, st = run(s, 60, {0: (lo2, hi2)}, c)  # continues the same controller
        assert (U2[:, 0] == dl).all() and (st == 0).all()
        U[path] = np.vstack([U[path], U2])
    assert np.abs(U[1] - U[2]).max() < 1e-6


def test_bounds_in_use_are_reported_and_the_last_control_moves_into_the_new_box() -> None:
    s = tsr_rt.Scenario.recommended()
    c = tsr_rt.Controller(s)
    lo, hi = c.bounds
    assert np.array_equal(lo, s.u_min) and np.array_equal(hi, s.u_max)
    u, _ = c.step(np.zeros(3), OMEGA0)
    new_lo, new_hi = s.u_min.copy(), s.u_max.copy()
    new_lo[0] = new_hi[0] = 0.3  # the TM stuck at 0.3 m, away from where it was commanded
    c.set_bounds(new_lo, new_hi)
    assert np.array_equal(c.bounds[0], new_lo) and np.array_equal(c.bounds[1], new_hi)
    assert c._c.previous_control[0] == 0.3
    u2, info = c.step(np.zeros(3), OMEGA0)
    assert u2[0] == 0.3 and info.status == 0 and info.relinearized


def test_reconfiguration_survives_a_slack_tether() -> None:
    """Bounds are judged on the set create accepted, not on the tension in use (a slack
    tether's zero would break the 'T nonzero' rule)."""
    s = tsr_rt.Scenario.recommended()
    c = tsr_rt.Controller(s)
    c.step(np.zeros(3), OMEGA0, tension=np.zeros(3))
    c.set_bounds(*lost_axis(s, 2))
    u, info = c.step(np.zeros(3), OMEGA0, tension=np.zeros(3))
    assert u[3] == 0.0 and info.slack


@pytest.mark.parametrize("change, kind, text", [
    (lambda lo, hi: lo.__setitem__(1, hi[1] + 1.0), _core.Refusal.CROSS_FIELD, "tau_min[0] = 16 must be <= tau_max[0]"),
    (lambda lo, hi: lo.__setitem__(0, 0.8) or hi.__setitem__(0, 0.5), _core.Refusal.CROSS_FIELD,
     "dl_min = 0.8 must be <= dl_max = 0.5"),
    (lambda lo, hi: lo.__setitem__(0, -0.1), _core.Refusal.FIELD, "dl_min must be >= 0"),
    (lambda lo, hi: hi.__setitem__(2, np.nan), _core.Refusal.FIELD, "tau_max[1] must be finite"),
    (lambda lo, hi: hi.__setitem__(3, 1e9), _core.Refusal.NUMERICAL, "max_measured_rate"),
])
def test_a_refused_set_says_why_and_changes_nothing(change, kind, text) -> None:
    s = tsr_rt.Scenario.recommended()
    a, b = tsr_rt.Controller(s), tsr_rt.Controller(s)
    Ua, _ = run(s, 30, {}, a)
    run(s, 30, {}, b)
    lo, hi = s.u_min.copy(), s.u_max.copy()
    change(lo, hi)
    with pytest.raises(ParameterRefusal, match="set_bounds: ") as e:
        b.set_bounds(lo, hi)
    assert e.value.kind == kind and text in str(e.value), str(e.value)
    assert np.array_equal(b.bounds[0], s.u_min) and np.array_equal(b.bounds[1], s.u_max)
    # Both continue from the same state: b's controls are a's, bit for bit.
    x = (np.array([0.01, 0.02, -0.01]), OMEGA0)
    for _ in range(20):
        ua, _ = a.step(*x)
        ub, _ = b.step(*x)
        assert np.array_equal(ua, ub)


def test_malformed_bounds_are_a_value_error() -> None:
    c = tsr_rt.Controller(tsr_rt.Scenario.paper())
    with pytest.raises(ValueError, match=r"lower must have shape \(4,\)"):
        c.set_bounds(np.zeros(3), np.ones(4))
