"""tsr_rt.rotations against independent constructions (axis-angle DCMs, elementary Euler rotations
written out here from docs/paper.md, DCM products, finite differences). Fixed seeds throughout."""

from __future__ import annotations

import numpy as np
import pytest

from tsr_rt import rotations as rot
from rotations import R1, R2, R3, unit  # noqa: E402

RNG_SEED = 1234
N = 400


# --------------------------------------------------------------------------------------
# independent constructions
# --------------------------------------------------------------------------------------
def cross_mat(v):
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def dcm_axis_angle(e, phi):
    """Frame (passive) rotation by phi about unit e: the LVLH->body DCM of a body turned by
    phi about e. R = cos(phi) I + (1 - cos(phi)) e e' - sin(phi) [e x]."""
    e = np.asarray(e, float)
    return np.cos(phi) * np.eye(3) + (1 - np.cos(phi)) * np.outer(e, e) - np.sin(phi) * cross_mat(e)


def mrp_axis_angle(e, phi):
    """sigma = e tan(phi / 4)."""
    return np.asarray(e, float) * np.tan(phi / 4.0)


def random_axis_angles(rng, n):
    """(axis, angle) pairs: angles uniform in [0, pi], plus many within 1e-3..1e-9 of pi."""
    out = []
    for i in range(n):
        e = unit(rng)
        if i % 3 == 0:
            phi = np.pi - 10.0 ** rng.uniform(-9, -3)
        elif i % 3 == 1:
            phi = rng.uniform(np.pi - 0.2, np.pi)
        else:
            phi = rng.uniform(0.0, np.pi)
        out.append((e, phi))
    return out


@pytest.fixture
def rng():
    return np.random.default_rng(RNG_SEED)


# --------------------------------------------------------------------------------------
# DCM of an MRP
# --------------------------------------------------------------------------------------
def test_skew_is_cross_product(rng):
    for _ in range(50):
        a, b = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(rot.skew(a) @ b, np.cross(a, b), rtol=0, atol=1e-14)


def test_dcm_matches_axis_angle(rng):
    for e, phi in random_axis_angles(rng, N):
        np.testing.assert_allclose(rot.dcm(mrp_axis_angle(e, phi)), dcm_axis_angle(e, phi), rtol=0, atol=1e-13)
    # Beyond a half turn (|sigma| > 1): still the same rotation.
    for _ in range(100):
        e, phi = unit(rng), rng.uniform(np.pi, 1.9 * np.pi)
        s = mrp_axis_angle(e, phi)
        assert s @ s > 1.0
        np.testing.assert_allclose(rot.dcm(s), dcm_axis_angle(e, phi), rtol=0, atol=1e-12)


def test_dcm_is_rotation(rng):
    for i in range(N):
        s = unit(rng) * (rng.uniform(0, 1) if i % 2 else rng.uniform(0.9, 20.0))
        R = rot.dcm(s)
        np.testing.assert_allclose(R @ R.T, np.eye(3), rtol=0, atol=1e-13)
        assert abs(np.linalg.det(R) - 1.0) <= 1e-13


def test_dcm_frame_convention():
    """LVLH->body: a body turned +90 deg about z sees the LVLH x axis along its -y axis."""
    s = mrp_axis_angle([0, 0, 1], np.pi / 2)
    np.testing.assert_allclose(rot.dcm(s) @ [1.0, 0, 0], [0, -1.0, 0], atol=1e-15)
    np.testing.assert_allclose(rot.dcm(s), R3(np.pi / 2), atol=1e-15)


# --------------------------------------------------------------------------------------
# DCM -> MRP, shadow set
# --------------------------------------------------------------------------------------
def test_from_dcm_round_trip(rng):
    for e, phi in random_axis_angles(rng, N):
        s = mrp_axis_angle(e, phi)
        R = dcm_axis_angle(e, phi)
        got = rot.from_dcm(R)
        assert got @ got <= 1.0 + 1e-12
        np.testing.assert_allclose(rot.dcm(got), R, rtol=0, atol=1e-13)
        if np.linalg.norm(s) < 1.0 - 1e-6:
            np.testing.assert_allclose(got, s, rtol=0, atol=1e-12)
        else:  # at a half turn sigma and its shadow both have norm ~1: either is correct
            assert min(np.abs(got - s).max(), np.abs(got - rot.shadow(s)).max()) <= 1e-6


def test_from_dcm_beyond_half_turn_returns_shadow(rng):
    for _ in range(100):
        e, phi = unit(rng), rng.uniform(np.pi + 1e-3, 2 * np.pi - 1e-3)
        s = mrp_axis_angle(e, phi)  # |s| > 1
        got = rot.from_dcm(dcm_axis_angle(e, phi))
        # the shadow is -s/|s|^2 = e tan((phi - 2 pi)/4): the same attitude the short way round
        np.testing.assert_allclose(got, mrp_axis_angle(e, phi - 2 * np.pi), rtol=0, atol=1e-12)
        np.testing.assert_allclose(got, rot.shadow(s), rtol=0, atol=1e-12)


def test_from_dcm_identity_and_half_turns():
    np.testing.assert_array_equal(rot.from_dcm(np.eye(3)), np.zeros(3))
    for k in range(3):
        e = np.eye(3)[k]
        got = rot.from_dcm(dcm_axis_angle(e, np.pi))
        assert np.isclose(np.linalg.norm(got), 1.0, atol=1e-14)
        np.testing.assert_allclose(np.abs(got), e, atol=1e-14)


def test_shadow_same_dcm_and_shortest(rng):
    for i in range(N):
        s = unit(rng) * (10.0 ** rng.uniform(-2, 2))
        sh = rot.shadow(s)
        np.testing.assert_allclose(rot.dcm(sh), rot.dcm(s), rtol=0, atol=1e-12)
        np.testing.assert_allclose(sh * (s @ s), -s, rtol=0, atol=1e-12 * (s @ s))
        np.testing.assert_allclose(rot.shadow(sh), s, rtol=1e-12, atol=0)
        short = rot.shortest(s)
        assert short @ short <= 1.0 + 1e-15
        np.testing.assert_array_equal(short, s if s @ s <= 1.0 else sh)


# --------------------------------------------------------------------------------------
# Eq. 5 (relative) and composition against DCM products
# --------------------------------------------------------------------------------------
def _pairs(rng, n):
    out = []
    for i in range(n):
        ra = rng.uniform(0, 1) if i % 4 else rng.uniform(0.95, 1.0)
        rb = rng.uniform(0, 1) if i % 5 else rng.uniform(0.95, 1.0)
        out.append((ra * unit(rng), rb * unit(rng)))
    return out


def test_relative_eq5_matches_dcm_product(rng):
    """Eq. 5: sigma_e = sigma (x) sigma_eq^-1 with R(sigma) = R(sigma_e) R(sigma_eq)."""
    for s, seq in _pairs(rng, N):
        se = rot.relative(s, seq)
        np.testing.assert_allclose(rot.dcm(se) @ rot.dcm(seq), rot.dcm(s), rtol=0, atol=1e-11)
        np.testing.assert_allclose(rot.dcm(se), rot.dcm(s) @ rot.dcm(seq).T, rtol=0, atol=1e-11)


def test_relative_eq5_formula_written_out(rng):
    """The paper's Eq. 5 typed in directly."""
    for s, r in _pairs(rng, 100):
        num = (1 - r @ r) * s + (s @ s - 1) * r - 2 * np.cross(r, s)
        den = 1 + (r @ r) * (s @ s) + 2 * (r @ s)
        np.testing.assert_allclose(rot.relative(s, r), num / den, rtol=1e-13, atol=1e-15)


def test_relative_special_cases(rng):
    for _ in range(20):
        s = rng.uniform(0, 1) * unit(rng)
        np.testing.assert_allclose(rot.relative(s, s), np.zeros(3), atol=1e-15)
        np.testing.assert_allclose(rot.relative(s, np.zeros(3)), s, atol=1e-15)
        np.testing.assert_allclose(rot.relative(np.zeros(3), s), -s, atol=1e-15)  # sigma^-1 = -sigma


def test_compose_matches_dcm_product(rng):
    for a, b in _pairs(rng, N):
        c = rot.compose(a, b)
        np.testing.assert_allclose(rot.dcm(c), rot.dcm(a) @ rot.dcm(b), rtol=0, atol=1e-11)
        # inverse relation: relative undoes compose (same attitude; pick the short representation)
        back = rot.shortest(rot.relative(c, b))
        np.testing.assert_allclose(rot.dcm(back), rot.dcm(a), rtol=0, atol=1e-11)


# --------------------------------------------------------------------------------------
# Euler 1-2-3 (docs/paper.md convention)
# --------------------------------------------------------------------------------------
def _angles(rng, n, theta_max=np.radians(85.0)):
    return np.column_stack([
        rng.uniform(-np.pi, np.pi, n), rng.uniform(-theta_max, theta_max, n), rng.uniform(-np.pi, np.pi, n)
    ])


def test_euler_convention_matches_notes(rng):
    for phi, theta, psi in _angles(rng, N, theta_max=np.pi / 2):
        np.testing.assert_allclose(
            rot.euler123_to_dcm([phi, theta, psi]), R3(psi) @ R2(theta) @ R1(phi), rtol=0, atol=1e-15
        )


def test_euler_inverse_formulas_of_notes(rng):
    for ang in _angles(rng, N):
        R = R3(ang[2]) @ R2(ang[1]) @ R1(ang[0])
        # docs/paper.md: theta = asin(R[2,0]), phi = atan2(-R[2,1], R[2,2]), psi = atan2(-R[1,0], R[0,0])
        expect = [np.arctan2(-R[2, 1], R[2, 2]), np.arcsin(R[2, 0]), np.arctan2(-R[1, 0], R[0, 0])]
        np.testing.assert_allclose(expect, ang, rtol=0, atol=1e-12)  # the formulas are a true inverse
        np.testing.assert_allclose(rot.dcm_to_euler123(R), ang, rtol=0, atol=1e-12)


def test_euler_mrp_round_trips(rng):
    for ang in _angles(rng, N):
        s = rot.from_euler123(ang)
        assert s @ s <= 1.0 + 1e-12
        np.testing.assert_allclose(rot.dcm(s), R3(ang[2]) @ R2(ang[1]) @ R1(ang[0]), rtol=0, atol=1e-13)
        np.testing.assert_allclose(rot.to_euler123(s), ang, rtol=0, atol=1e-11)
    # attitude -> Euler -> attitude, including near half turns
    for e, phi in random_axis_angles(rng, N):
        R = dcm_axis_angle(e, phi)
        ang = rot.dcm_to_euler123(R)
        if abs(abs(ang[1]) - np.pi / 2) > 1e-3:  # away from gimbal lock
            np.testing.assert_allclose(rot.euler123_to_dcm(ang), R, rtol=0, atol=1e-11)
        s = rot.from_euler123(ang)
        np.testing.assert_allclose(rot.dcm(rot.from_dcm(rot.dcm(s))), rot.dcm(s), rtol=0, atol=1e-12)


def test_paper_angles_to_mrp_values_of_notes():
    """docs/paper.md quotes both equilibria as Euler angles and as MRPs (6 decimals)."""
    got = rot.from_euler123(np.radians([-13.48, -5.78, 49.11]))
    np.testing.assert_allclose(got, [-0.067076, 0.001668, 0.219802], rtol=0, atol=1e-6)
    got = rot.from_euler123(np.radians([-13.489, -6.172, 49.016]))
    # the angles are given to 1e-3 deg (~1.7e-5 rad), so sigma is known to ~1e-5
    np.testing.assert_allclose(got, [-0.067847, 0.0, 0.219568], rtol=0, atol=1e-5)


# --------------------------------------------------------------------------------------
# kinematics G(sigma)
# --------------------------------------------------------------------------------------
def test_kinematics_against_rotating_body(rng):
    """For a body with rate omega (body frame), dR/dt = -[omega x] R. With sigma' = G(sigma) omega,
    d/dt R(sigma(t)) by central differences must equal -skew(omega) R(sigma)."""
    h = 1e-5
    for i in range(N):
        s = unit(rng) * (rng.uniform(0, 1) if i % 3 else rng.uniform(1.0, 3.0))
        w = rng.uniform(-0.5, 0.5, size=3)
        sdot = rot.kinematics(s) @ w
        dR = (rot.dcm(s + h * sdot) - rot.dcm(s - h * sdot)) / (2 * h)
        np.testing.assert_allclose(dR, -cross_mat(w) @ rot.dcm(s), rtol=0, atol=1e-8)


def test_kinematics_integrated_matches_exponential(rng):
    """Integrate sigma' = G(sigma) omega (constant omega) with fine RK4 over 1 s and compare with
    the exact R(t) = exp(-[omega x] t) R0 (Rodrigues' formula)."""
    for _ in range(20):
        s = rng.uniform(0, 0.8) * unit(rng)
        w = rng.uniform(-0.5, 0.5, size=3)
        R0 = rot.dcm(s)
        n, t = 200, 1.0
        dt = t / n
        y = s.copy()
        for _ in range(n):
            f = lambda z: rot.kinematics(z) @ w  # noqa: E731
            k1 = f(y); k2 = f(y + 0.5 * dt * k1); k3 = f(y + 0.5 * dt * k2); k4 = f(y + dt * k3)  # noqa: E702
            y = y + dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        wn = np.linalg.norm(w)
        exact = dcm_axis_angle(w / wn, wn * t) @ R0
        np.testing.assert_allclose(rot.dcm(y), exact, rtol=0, atol=1e-10)


def test_kinematics_formula():
    s = np.array([0.1, -0.2, 0.3])
    G = 0.25 * ((1 - s @ s) * np.eye(3) + 2 * cross_mat(s) + 2 * np.outer(s, s))
    np.testing.assert_allclose(rot.kinematics(s), G, rtol=0, atol=1e-16)


# --------------------------------------------------------------------------------------
# Rotation vectors, row-wise forms, float fast paths, the random attitude
# --------------------------------------------------------------------------------------
def test_rotate_is_the_axis_angle_rotation(rng):
    """rotate(phi e, v) turns v by phi about e: the transpose of the frame rotation."""
    for e, phi in random_axis_angles(rng, N):
        v = rng.normal(size=3)
        np.testing.assert_allclose(rot.rotate(phi * e, v), dcm_axis_angle(e, phi).T @ v, rtol=0, atol=1e-13)
    v = np.array([1.0, -2.0, 3.0])
    np.testing.assert_array_equal(rot.rotate(np.zeros(3), v), v)
    np.testing.assert_allclose(rot.rotate([0.0, 0.0, np.pi / 2], [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-15)


def test_row_forms_match_the_single_ones(rng):
    S = np.array([unit(rng) * rng.uniform(0.0, 1.0) for _ in range(50)])
    R = np.array([unit(rng) * rng.uniform(0.0, 1.0) for _ in range(50)])
    V = rng.normal(size=(50, 3))
    rel = rot.relative_rows(S, R)
    rv = rot.rotate_rows(S, V)
    for k in range(50):
        np.testing.assert_allclose(rel[k], rot.shortest(rot.relative(S[k], R[k])), rtol=0, atol=1e-13)
        np.testing.assert_allclose(rv[k], rot.dcm(S[k]) @ V[k], rtol=0, atol=1e-13)
    assert np.all(np.linalg.norm(rel, axis=1) <= 1.0 + 1e-12)


def test_compose_shortest_matches_compose(rng):
    for _ in range(200):
        a = unit(rng) * rng.uniform(0.0, 1.0)
        b = unit(rng) * rng.uniform(0.0, 1.0)
        c = rot.compose_shortest(a, b)
        np.testing.assert_allclose(c, rot.shortest(rot.compose(a, b)), rtol=0, atol=1e-13)
        np.testing.assert_allclose(rot.dcm(c), rot.dcm(a) @ rot.dcm(b), rtol=0, atol=1e-12)
        assert np.linalg.norm(c) <= 1.0 + 1e-12


def test_random_attitude_is_uniform_and_shortest():
    """Deterministic for a seed, |sigma| <= 1, and uniform over SO(3): the rotation angle of a
    uniform rotation has density (1 - cos a) / pi on [0, pi], so E[cos a] = -1/2, and the body
    axes point in no preferred direction (E[R] = 0)."""
    a = rot.random_attitude(np.random.default_rng(7))
    np.testing.assert_array_equal(a, rot.random_attitude(np.random.default_rng(7)))
    rng = np.random.default_rng(99)
    sig = np.array([rot.random_attitude(rng) for _ in range(20000)])
    assert np.all(np.linalg.norm(sig, axis=1) <= 1.0 + 1e-15)
    ang = 4.0 * np.arctan(np.linalg.norm(sig, axis=1))
    assert abs(np.cos(ang).mean() + 0.5) < 0.02
    Rm = np.mean([rot.dcm(s) for s in sig[:5000]], axis=0)
    assert np.abs(Rm).max() < 0.05


def test_row_versions_match_the_single_vector_functions() -> None:
    rng = np.random.default_rng(13)
    S = np.array([rot.random_attitude(rng) for _ in range(200)])
    S[0] = 0.0
    E = rot.to_euler123_rows(S)
    for k in range(S.shape[0]):
        np.testing.assert_allclose(E[k], rot.to_euler123(S[k]), rtol=0, atol=1e-12)
    Rv = rng.normal(0.0, 0.5, (200, 3))
    Rv[1] = 0.0  # no turn
    V = rng.normal(0.0, 70.0, (200, 3))
    out = rot.rotate_by_rows(Rv, V)
    for k in range(Rv.shape[0]):
        np.testing.assert_allclose(out[k], rot.rotate(Rv[k], V[k]), rtol=0, atol=1e-12)
