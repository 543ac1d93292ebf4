"""Equilibrium-set tracking (Params::track_equilibrium_set): the controller regulates to the
point of the equilibrium circle nearest to the attitude instead of one fixed point of it.

The circle is every attitude whose lever arm BN0 lies along R(sigma) T (Eq. 3): any twist about
the tether line. References here come from tests/rotations.py and tests/tether_reference.py
(docs/paper.md's formulas written independently of tsr_rt) and from physics: a twist costs no tension torque, so holding any
point of the circle needs no thrust.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rotations import mrp_dcm, skew
from tether_reference import cone_loop, lever_arm
from tsr_rt import Controller, Scenario
from tsr_rt.sim import simulate
from tsr_rt.studies import compare


def _tracking(s: Scenario, **kw) -> Scenario:
    return dataclasses.replace(s, track_equilibrium_set=True, **kw)


def _turn(axis: np.ndarray, angle: float) -> np.ndarray:
    """The active rotation by `angle` rad about the unit `axis`."""
    K = skew(axis / np.linalg.norm(axis))
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * K @ K


def _mrp(R: np.ndarray) -> np.ndarray:
    """The MRP (|s| <= 1) of a DCM, through the quaternion (independent of tsr_rt)."""
    q0 = 0.5 * np.sqrt(max(1.0 + np.trace(R), 0.0))
    if q0 > 1e-3:
        q = np.array([R[1, 2] - R[2, 1], R[2, 0] - R[0, 2], R[0, 1] - R[1, 0]]) / (4.0 * q0)
    else:  # near a half turn: the axis from R + R' (not needed by the attitudes used here)
        raise AssertionError("attitude too close to a half turn for this helper")
    return q / (1.0 + q0)


def _twisted(s: Scenario, deg: float) -> np.ndarray:
    """The scenario's equilibrium turned by `deg` about the lever arm (body axis): another
    point of the circle."""
    arm = lever_arm(s.C, s.alpha, s.beta, s.l0)
    return _mrp(_turn(arm, np.radians(deg)) @ mrp_dcm(s.equilibrium_mrp()))


def test_every_point_of_the_circle_is_held_without_thrust() -> None:
    """At rest on the circle, 60 deg of twist from sigma_eq: the tracking controller takes that
    point as its target (u = 0 at every step), the fixed-point one spends thrust to untwist."""
    r = Scenario.recommended()
    sigma0 = _twisted(r, 60.0)
    arm = lever_arm(r.C, r.alpha, r.beta, r.l0)
    np.testing.assert_allclose(np.cross(arm, mrp_dcm(sigma0) @ r.T), 0.0, atol=1e-9)  # on the circle
    track = simulate(_tracking(r), 20.0, sigma0, np.zeros(3))
    fixed = simulate(r, 20.0, sigma0, np.zeros(3))
    assert np.all(track.status == 0)
    assert np.abs(track.u).max() < 1e-9
    np.testing.assert_allclose(mrp_dcm(track.sigma_eq_t[-1]), mrp_dcm(sigma0), atol=1e-9)
    assert np.abs(fixed.u[:, 1:]).sum() * r.dT > 10.0  # [N m s]: untwisting costs thrust


def test_the_target_is_always_an_equilibrium_and_moves_no_faster_than_the_debris() -> None:
    """Along a tumbling run: every target satisfies Eq. 3 (BN0 x R(sigma_eq) T = 0), and it moves
    between samples by at most the angle the debris turns in two samples, so it does not chatter;
    once settled it stands still."""
    r = _tracking(Scenario.recommended())
    (sigma0, omega0), = compare.random_initial_conditions(1, seed=5)
    res = simulate(r, 200.0, sigma0, omega0)
    assert np.all(res.status == 0)
    arm = lever_arm(r.C, r.alpha, r.beta, r.l0)
    T = np.asarray(r.T)
    residual = [np.linalg.norm(np.cross(arm, mrp_dcm(q) @ T)) for q in res.sigma_eq_t]
    assert max(residual) < 1e-9 * np.linalg.norm(arm) * np.linalg.norm(T)
    moves = [np.arccos(np.clip((np.trace(mrp_dcm(b) @ mrp_dcm(a).T) - 1.0) / 2.0, -1.0, 1.0))
             for a, b in zip(res.sigma_eq_t[:-1], res.sigma_eq_t[1:])]
    turned = np.linalg.norm(res.omega, axis=1) * r.dT
    assert np.all(np.array(moves) <= 2.0 * (turned[:-1] + turned[1:]) + 1e-9)
    assert max(moves[-200:]) < 1e-6  # the last 20 s


def test_over_the_compare_set_it_saves_impulse_and_settles_no_later() -> None:
    """The issue's bar, on the paper's initial condition and 10 random ones of `tsr-rt compare`:
    median impulse at least 15 % below the recommended fixed-point preset, median and worst
    settling no later, every status 0."""
    rec = Scenario.recommended()
    ics = compare.standard_initial_conditions(10)
    rows = {}
    for name, s in (("fixed", rec), ("set", _tracking(rec))):
        m = [compare.case_metrics(simulate(s, 200.0, *ic), 200.0) for ic in ics]
        rows[name] = {k: np.array([c[k] for c in m], dtype=float)
                      for k in ("impulse_Nms", "settling_time_s", "nonzero_status_steps")}
        rows[name]["settled"] = all(c["settled"] for c in m)
    fixed, track = rows["fixed"], rows["set"]
    print({n: (np.median(r["impulse_Nms"]), np.median(r["settling_time_s"])) for n, r in rows.items()})
    assert track["settled"] and np.all(track["nonzero_status_steps"] == 0)
    assert np.median(track["impulse_Nms"]) <= 0.85 * np.median(fixed["impulse_Nms"])
    assert np.median(track["settling_time_s"]) <= np.median(fixed["settling_time_s"])
    assert track["settling_time_s"].max() <= fixed["settling_time_s"].max()


@pytest.mark.parametrize("N", [10, 20])
def test_both_qp_paths_give_the_same_tracking_loop(N) -> None:
    r = _tracking(Scenario.recommended(), N=N)
    (sigma0, omega0), = compare.random_initial_conditions(1, seed=9)
    a = simulate(dataclasses.replace(r, qp_path=1), 60.0, sigma0, omega0)
    b = simulate(dataclasses.replace(r, qp_path=2), 60.0, sigma0, omega0)
    assert np.all(a.status == 0) and np.all(b.status == 0)
    np.testing.assert_allclose(a.u, b.u, atol=1e-6)


def test_a_loop_of_the_tension_leaves_no_twist_when_tracking() -> None:
    """The fixed-point rule is path dependent (the loop's solid angle, test_envelope.py); with
    set tracking the target is a function of the tension direction and the attitude: after the
    same 40-deg cone loop, measured at the same attitude, it is where it started."""
    r = Scenario.recommended()
    sigma0 = _twisted(r, 25.0)
    path = cone_loop(r.T, 40.0, 50, 400)
    out = {}
    for name, s in (("fixed", r), ("set", _tracking(r))):
        ctrl = Controller(s)
        ctrl.step(sigma0, np.zeros(3))
        start = np.array(ctrl.sigma_eq)
        for d in path:
            ctrl.reset()
            ctrl.step(sigma0, np.zeros(3), tension=75.0 * d)
        out[name] = np.degrees(np.arccos(np.clip(
            (np.trace(mrp_dcm(ctrl.sigma_eq) @ mrp_dcm(start).T) - 1.0) / 2.0, -1.0, 1.0)))
    print(out)
    assert out["set"] < 1e-6
    assert out["fixed"] > 10.0


def test_the_twist_weight_sets_how_hard_a_twist_is_resisted() -> None:
    """On the circle, spinning slowly about the lever arm (0.2 deg/s, far from the thrust
    bounds): the first control's torque along the arm opposes the spin, and grows strictly with
    set_twist_weight (0: the twist angle is free and only its rate is weighted; 1: weighted as
    Q). Without set tracking the weight changes no bit."""
    r = Scenario.recommended()
    arm = lever_arm(r.C, r.alpha, r.beta, r.l0)
    axis = arm / np.linalg.norm(arm)
    omega0 = np.radians(0.2) * axis
    along = []
    for weight in (0.0, 0.25, 0.5, 1.0):
        u, info = Controller(_tracking(r, set_twist_weight=weight)).step(r.equilibrium_mrp(), omega0)
        assert info.status == 0
        along.append(float(u[1:] @ axis))
    assert all(a < 0.0 for a in along), along
    assert all(abs(b) > abs(a) for a, b in zip(along, along[1:])), along
    fixed = [Controller(dataclasses.replace(r, set_twist_weight=w)).step(r.equilibrium_mrp(), omega0)[0]
             for w in (0.0, 1.0)]
    np.testing.assert_array_equal(fixed[0], fixed[1])


def test_the_ipopt_baseline_refuses_it() -> None:
    pytest.importorskip("casadi")
    from tsr_rt.baselines.ipopt import IpoptController

    with pytest.raises(ValueError, match="track_equilibrium_set"):
        IpoptController(_tracking(Scenario.paper()))
