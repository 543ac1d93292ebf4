"""Equilibria of Eq. 3 (BN0 x R(sigma_eq) T = 0) on the stable branch.

The residual torque is recomputed here from the paper's formulas (TM axis, Section 2.1 DCM)
written out in this file, besides checking tsr_rt.equilibria.residual_torque itself. Reference
numbers are those of docs/paper.md. Fixed seeds throughout.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import tsr_rt
from tsr_rt import rotations as rot
from tsr_rt.equilibria import equilibrium, equilibrium_from, residual_torque
from tsr_rt.scenario import Scenario
from rotations import R1, R2, R3, unit  # noqa: E402

RES_TOL = 1e-10  # N m


# --------------------------------------------------------------------------------------
# independent helpers (paper formulas typed in)
# --------------------------------------------------------------------------------------
def _skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]], float)


def R_of(s):
    """Section 2.1: R = I - 4(1-s^2)/(1+s^2)^2 [s x] + 8/(1+s^2)^2 [s x]^2."""
    s = np.asarray(s, float)
    s2 = s @ s
    S = _skew(s)
    return np.eye(3) - 4 * (1 - s2) / (1 + s2) ** 2 * S + 8 / (1 + s2) ** 2 * S @ S


def arm_of(s: Scenario):
    a = np.array([np.cos(s.beta) * np.sin(s.alpha), np.cos(s.beta) * np.cos(s.alpha), np.sin(s.beta)])
    return np.asarray(s.C) + s.l0 * a


def torque(arm, T, sig):
    return np.cross(arm, R_of(sig) @ np.asarray(T, float))


def rot_angle(Ra, Rb):
    """Angle of the rotation Ra Rb^T (in [0, pi])."""
    c = (np.trace(Ra @ Rb.T) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def euler123_deg(R):
    """docs/paper.md inverse formulas for R = R3(psi) R2(theta) R1(phi)."""
    return np.degrees([np.arctan2(-R[2, 1], R[2, 2]), np.arcsin(R[2, 0]), np.arctan2(-R[1, 0], R[0, 0])])


def random_geometry(rng) -> Scenario:
    """The paper scenario with a random capture point, TM angles, length and tension (and no
    sigma_eq): the equilibrium's inputs only, unlike test_properties.random_scenario's whole
    valid envelope."""
    return dataclasses.replace(
        Scenario.paper(),
        C=rng.uniform(-3, 3, size=3), alpha=rng.uniform(-np.pi, np.pi), beta=rng.uniform(-np.pi / 2, np.pi / 2),
        l0=rng.uniform(0.1, 3.0), T=rng.uniform(0.5, 300.0) * unit(rng), sigma_eq=None,
    )


# --------------------------------------------------------------------------------------
# the paper scenario
# --------------------------------------------------------------------------------------
def test_namespace():
    assert tsr_rt.equilibrium is equilibrium  # the package exports the function


def test_paper_equilibrium_residual_and_branch():
    s = Scenario.paper()
    seq = equilibrium(s)
    tau = torque(arm_of(s), s.T, seq)
    assert np.linalg.norm(tau) <= RES_TOL, tau
    np.testing.assert_allclose(residual_torque(s, seq), tau, rtol=0, atol=1e-12)
    assert arm_of(s) @ (R_of(seq) @ s.T) > 0.0  # stable branch: CoM trailing
    assert seq @ seq <= 1.0


def test_paper_smallest_rotation_equilibrium_values():
    seq = equilibrium(Scenario.paper())
    np.testing.assert_allclose(euler123_deg(R_of(seq)), [-13.489, -6.172, 49.016], rtol=0, atol=1e-3)
    np.testing.assert_allclose(seq, [-0.067847, 0.0, 0.219568], rtol=0, atol=1e-6)


def test_paper_reported_equilibrium_residual():
    """The paper's [-13.48, -5.78, 49.11] deg: on the circle up to rounding (docs/paper.md: 3.25e-3 N m)."""
    s = Scenario.paper()
    R_paper = R3(np.radians(49.11)) @ R2(np.radians(-5.78)) @ R1(np.radians(-13.48))
    np.testing.assert_allclose(R_of(s.sigma_eq), R_paper, rtol=0, atol=1e-12)
    tau = torque(arm_of(s), s.T, s.sigma_eq)
    assert np.linalg.norm(tau) <= 5e-3
    assert np.linalg.norm(tau) > 1e-4  # rounding of the printed angles really leaves a residual
    np.testing.assert_allclose(residual_torque(s, s.sigma_eq), tau, rtol=0, atol=1e-12)
    # and it is a fraction of a degree from the smallest-rotation point
    assert np.degrees(rot_angle(R_of(s.sigma_eq), R_of(equilibrium(s)))) < 1.0


def test_paper_equilibrium_is_smallest_rotation():
    s = Scenario.paper()
    R0 = R_of(equilibrium(s))
    a0 = rot_angle(R0, np.eye(3))
    # minimal rotation taking the tether direction T/|T| onto BN0/|BN0| has the angle between them
    b = arm_of(s) / np.linalg.norm(arm_of(s))
    np.testing.assert_allclose(a0, np.arccos(b @ (s.T / np.linalg.norm(s.T))), rtol=0, atol=1e-12)
    for tw in np.linspace(-np.pi, np.pi, 721):
        assert rot_angle(R_of(equilibrium(s, twist=tw)), np.eye(3)) >= a0 - 1e-12


# --------------------------------------------------------------------------------------
# random geometries and tension directions
# --------------------------------------------------------------------------------------
def test_random_geometries_residual_and_branch():
    rng = np.random.default_rng(42)
    for _ in range(300):
        s = random_geometry(rng)
        seq = equilibrium(s)
        arm = arm_of(s)
        tau = torque(arm, s.T, seq)
        assert np.linalg.norm(tau) <= RES_TOL, (s, tau)
        np.testing.assert_allclose(residual_torque(s, seq), tau, rtol=0, atol=1e-12)
        tb = R_of(seq) @ s.T
        # stable branch, and exactly aligned: arm . R T = |arm| |T|
        np.testing.assert_allclose(arm @ tb, np.linalg.norm(arm) * np.linalg.norm(s.T), rtol=1e-12)
        assert seq @ seq <= 1.0 + 1e-12
        # equilibrium() is equilibrium_from() on the scenario's lever arm
        np.testing.assert_allclose(equilibrium_from(arm, s.T), seq, rtol=0, atol=1e-14)
        # smallest rotation from LVLH: its angle is the angle between T and BN0
        ang = np.arccos(np.clip(arm @ s.T / np.linalg.norm(arm) / np.linalg.norm(s.T), -1, 1))
        np.testing.assert_allclose(rot_angle(R_of(seq), np.eye(3)), ang, rtol=0, atol=1e-7)
        # computed equilibrium via the scenario's derived accessor
        np.testing.assert_allclose(s.equilibrium_mrp(), seq, rtol=0, atol=0)


def test_only_direction_of_T_matters():
    rng = np.random.default_rng(3)
    for _ in range(50):
        arm, T = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(equilibrium_from(arm, 37.0 * T), equilibrium_from(arm, T), rtol=0, atol=1e-14)
        np.testing.assert_allclose(equilibrium_from(0.01 * arm, T), equilibrium_from(arm, T), rtol=0, atol=1e-14)


def test_parallel_and_antiparallel_tension():
    rng = np.random.default_rng(5)
    for _ in range(20):
        b = unit(rng)
        np.testing.assert_allclose(equilibrium_from(2.0 * b, 5.0 * b), np.zeros(3), atol=1e-15)
        seq = equilibrium_from(2.0 * b, -5.0 * b)  # already aligned, but on the unstable branch
        tb = R_of(seq) @ (-5.0 * b)
        assert np.linalg.norm(np.cross(2.0 * b, tb)) <= RES_TOL
        assert b @ tb > 0.0
        np.testing.assert_allclose(rot_angle(R_of(seq), np.eye(3)), np.pi, atol=1e-7)
    # exactly antiparallel along a coordinate axis
    seq = equilibrium_from([0.0, 1.0, 0.0], [0.0, -75.0, 0.0])
    assert np.linalg.norm(torque([0, 1.0, 0], [0, -75.0, 0], seq)) <= RES_TOL
    assert (R_of(seq) @ [0, -75.0, 0])[1] > 0


# --------------------------------------------------------------------------------------
# twist and reference
# --------------------------------------------------------------------------------------
def test_twist_keeps_eq3_and_turns_about_tether():
    rng = np.random.default_rng(11)
    for _ in range(100):
        s = random_geometry(rng)
        arm = arm_of(s)
        R0 = R_of(equilibrium(s))
        for tw in rng.uniform(-2 * np.pi, 2 * np.pi, size=4):
            seq = equilibrium(s, twist=tw)
            assert np.linalg.norm(torque(arm, s.T, seq)) <= RES_TOL
            assert arm @ (R_of(seq) @ s.T) > 0.0
            assert seq @ seq <= 1.0 + 1e-12
            Rt = R_of(seq)
            # a pure turn by |tw| (mod 2 pi) about BN0 relative to the untwisted one
            expect = abs((tw + np.pi) % (2 * np.pi) - np.pi)
            np.testing.assert_allclose(rot_angle(Rt, R0), expect, rtol=0, atol=1e-6)
            D = Rt @ R0.T
            np.testing.assert_allclose(D @ arm, arm, rtol=0, atol=1e-12 * np.linalg.norm(arm))
        np.testing.assert_allclose(R_of(equilibrium(s, twist=2 * np.pi)), R0, rtol=0, atol=1e-12)
        # twist = 0 is no twist
        np.testing.assert_array_equal(equilibrium(s, twist=0.0), equilibrium(s))


def test_twist_traces_whole_circle():
    """Twists in [0, 2 pi) give distinct equilibria; the paper's reported one is near one of them."""
    s = Scenario.paper()
    twists = np.linspace(0, 2 * np.pi, 3600, endpoint=False)
    Rs = [R_of(equilibrium(s, twist=t)) for t in twists]
    assert rot_angle(Rs[0], Rs[1800]) == pytest.approx(np.pi, abs=1e-9)
    d = [rot_angle(R, R_of(s.sigma_eq)) for R in Rs]
    assert min(d) < np.radians(0.05)


def test_reference_attitude():
    rng = np.random.default_rng(13)
    for _ in range(100):
        s = random_geometry(rng)
        arm = arm_of(s)
        ref = rng.uniform(0, 1) * unit(rng)
        Rref = R_of(ref)
        seq = equilibrium(s, reference=ref)
        assert np.linalg.norm(torque(arm, s.T, seq)) <= RES_TOL
        assert arm @ (R_of(seq) @ s.T) > 0.0
        # smallest rotation from the reference: the angle between R_ref T and BN0
        v = Rref @ s.T / np.linalg.norm(s.T)
        ang = np.arccos(np.clip(v @ arm / np.linalg.norm(arm), -1, 1))
        np.testing.assert_allclose(rot_angle(R_of(seq), Rref), ang, rtol=0, atol=1e-7)
        # no larger than from any twisted point of the circle
        for tw in np.linspace(-np.pi, np.pi, 37):
            assert rot_angle(R_of(equilibrium(s, twist=tw, reference=ref)), Rref) >= rot_angle(R_of(seq), Rref) - 1e-9
        # a reference on the circle is its own nearest point
        np.testing.assert_allclose(R_of(equilibrium(s, reference=seq)), R_of(seq), rtol=0, atol=1e-12)
    # reference None and reference 0 coincide
    s = Scenario.paper()
    np.testing.assert_allclose(equilibrium(s, reference=np.zeros(3)), equilibrium(s), atol=1e-15)


# --------------------------------------------------------------------------------------
# bad geometry
# --------------------------------------------------------------------------------------
def test_zero_lever_arm_rejected():
    s = Scenario.paper()
    a = np.array([np.cos(s.beta) * np.sin(s.alpha), np.cos(s.beta) * np.cos(s.alpha), np.sin(s.beta)])
    with pytest.raises(ValueError, match=r"(?i)lever arm"):
        dataclasses.replace(s, C=-s.l0 * a)
    with pytest.raises(ValueError, match=r"(?i)lever arm BN0 is zero"):
        equilibrium_from(-s.l0 * a + s.l0 * a, s.T)  # BN0 of C = -l0 a
    with pytest.raises(ValueError, match=r"(?i)lever arm"):
        equilibrium_from(np.zeros(3), s.T)


def test_zero_tension_rejected():
    s = Scenario.paper()
    with pytest.raises(ValueError, match=r"Scenario\.T"):
        dataclasses.replace(s, T=np.zeros(3))
    with pytest.raises(ValueError, match=r"(?i)tension T is zero"):
        equilibrium_from(arm_of(s), np.zeros(3))


def test_non_finite_rejected():
    s = Scenario.paper()
    with pytest.raises(ValueError, match=r"(?i)finite"):
        equilibrium_from([np.nan, 0, 1], s.T)
    with pytest.raises(ValueError, match=r"(?i)finite"):
        equilibrium_from(arm_of(s), [0, np.inf, 0])
