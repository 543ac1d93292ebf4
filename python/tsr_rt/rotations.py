"""Attitude representations, once: modified Rodrigues parameters (MRP, shadow set), DCMs,
Euler 1-2-3 angles, rotation vectors (Rodrigues' formula) and the uniform random attitude
(conventions of docs/paper.md).

R(sigma) is the DCM from LVLH to body: a vector's body components are R @ v_lvlh.
The ``*_rows`` functions apply the MRP formulas to every row of an (n, 3) array at once;
``compose_shortest`` and ``rotate`` work on plain floats (numpy's per-call overhead dominates
on 3-vectors in per-step loops).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Vec = NDArray[np.float64]


def skew(v: ArrayLike) -> Vec:
    """Cross-product matrix: skew(a) @ b == cross(a, b)."""
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def dcm(sigma: ArrayLike) -> Vec:
    """R(sigma) of Section 2.1 (LVLH -> body)."""
    s = np.asarray(sigma, dtype=float)
    s2 = s @ s
    S = skew(s)
    d = (1.0 + s2) ** 2
    return np.eye(3) - 4.0 * (1.0 - s2) / d * S + 8.0 / d * (S @ S)


def from_dcm(R: ArrayLike) -> Vec:
    """The MRP with |sigma| <= 1 whose dcm() is R (via the quaternion, Shepperd's method)."""
    C = np.asarray(R, dtype=float)
    tr = np.trace(C)
    # Quaternion (q0, q) with C = (q0^2 - q.q) I + 2 q q' - 2 q0 skew(q).
    cand = np.array([tr, C[0, 0], C[1, 1], C[2, 2]])
    i = int(np.argmax(cand))
    if i == 0:
        q0 = 0.5 * np.sqrt(1.0 + tr)
        q = np.array([C[1, 2] - C[2, 1], C[2, 0] - C[0, 2], C[0, 1] - C[1, 0]]) / (4.0 * q0)
    else:
        j, k = (i % 3) + 1, ((i + 1) % 3) + 1
        a = i - 1
        b, c = j - 1, k - 1
        qa = 0.5 * np.sqrt(max(1.0 + 2.0 * C[a, a] - tr, 0.0))
        q = np.zeros(3)
        q[a] = qa
        q0 = (C[b, c] - C[c, b]) / (4.0 * qa)
        q[b] = (C[a, b] + C[b, a]) / (4.0 * qa)
        q[c] = (C[a, c] + C[c, a]) / (4.0 * qa)
    if q0 < 0.0:
        q0, q = -q0, -q
    return q / (1.0 + q0)


def shadow(sigma: ArrayLike) -> Vec:
    """The shadow set -sigma/|sigma|^2: same attitude, the other way round."""
    s = np.asarray(sigma, dtype=float)
    return -s / (s @ s)


def shortest(sigma: ArrayLike) -> Vec:
    """The representation with |sigma| <= 1."""
    s = np.asarray(sigma, dtype=float)
    return shadow(s) if s @ s > 1.0 else s.copy()


def compose(a: ArrayLike, b: ArrayLike) -> Vec:
    """sigma with dcm(sigma) == dcm(a) @ dcm(b): rotation b, then a."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a2, b2 = a @ a, b @ b
    return ((1.0 - b2) * a + (1.0 - a2) * b - 2.0 * np.cross(a, b)) / (1.0 + a2 * b2 - 2.0 * (a @ b))


def relative(sigma: ArrayLike, sigma_ref: ArrayLike) -> Vec:
    """Eq. 5: sigma (x) sigma_ref^-1, so that dcm(sigma) == dcm(relative) @ dcm(sigma_ref)."""
    s = np.asarray(sigma, dtype=float)
    r = np.asarray(sigma_ref, dtype=float)
    a, b = r @ r, s @ s
    den = 1.0 + a * b + 2.0 * (r @ s)
    if den < 1e-6 and b > 0.0:
        # Same attitude in opposite MRP sets (|s| = |r| = 1, s = -r): the shadow of s is regular.
        s = -s / b
        b = s @ s
        den = 1.0 + a * b + 2.0 * (r @ s)
    return ((1.0 - a) * s + (b - 1.0) * r - 2.0 * np.cross(r, s)) / den


def kinematics(sigma: ArrayLike) -> Vec:
    """G(sigma) of Eq. 2: d sigma/dt = G(sigma) omega."""
    s = np.asarray(sigma, dtype=float)
    return 0.25 * ((1.0 - s @ s) * np.eye(3) + 2.0 * skew(s) + 2.0 * np.outer(s, s))


def _r1(a: float) -> Vec:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def _r2(a: float) -> Vec:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def _r3(a: float) -> Vec:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def euler123_to_dcm(angles: ArrayLike) -> Vec:
    """R = R3(psi) R2(theta) R1(phi) for angles (phi, theta, psi) in radians."""
    phi, theta, psi = np.asarray(angles, dtype=float)
    return _r3(psi) @ _r2(theta) @ _r1(phi)


def dcm_to_euler123(R: ArrayLike) -> Vec:
    """Inverse of euler123_to_dcm, theta in [-pi/2, pi/2]."""
    C = np.asarray(R, dtype=float)
    theta = np.arcsin(np.clip(C[2, 0], -1.0, 1.0))
    phi = np.arctan2(-C[2, 1], C[2, 2])
    psi = np.arctan2(-C[1, 0], C[0, 0])
    return np.array([phi, theta, psi])


def from_euler123(angles: ArrayLike) -> Vec:
    """MRP (|sigma| <= 1) of Euler 1-2-3 angles in radians."""
    return from_dcm(euler123_to_dcm(angles))


def to_euler123(sigma: ArrayLike) -> Vec:
    """Euler 1-2-3 angles in radians of an MRP."""
    return dcm_to_euler123(dcm(sigma))


def to_euler123_rows(S: ArrayLike) -> Vec:
    """to_euler123(S[k]) for each row k: Euler 1-2-3 angles [rad], shape (n, 3). Only the five
    DCM entries the angles need, from R = I - a [s]x + b [s]x^2 with [s]x^2 = s s' - |s|^2 I."""
    S = np.asarray(S, dtype=float).reshape(-1, 3)
    s1, s2, s3 = S[:, 0], S[:, 1], S[:, 2]
    ss = s1 * s1 + s2 * s2 + s3 * s3
    d = (1.0 + ss) ** 2
    a, b = 4.0 * (1.0 - ss) / d, 8.0 / d
    r00 = 1.0 - b * (s2 * s2 + s3 * s3)
    r10 = -a * s3 + b * s1 * s2
    r20 = a * s2 + b * s1 * s3
    r21 = -a * s1 + b * s2 * s3
    r22 = 1.0 - b * (s1 * s1 + s2 * s2)
    return np.stack([np.arctan2(-r21, r22), np.arcsin(np.clip(r20, -1.0, 1.0)), np.arctan2(-r10, r00)], axis=1)


def compose_shortest(a: ArrayLike, b: ArrayLike) -> Vec:
    """shortest(compose(a, b)) on floats."""
    a1, a2, a3 = (float(v) for v in a)
    b1, b2, b3 = (float(v) for v in b)
    aa, bb = a1 * a1 + a2 * a2 + a3 * a3, b1 * b1 + b2 * b2 + b3 * b3
    d = 1.0 + aa * bb - 2.0 * (a1 * b1 + a2 * b2 + a3 * b3)
    c1, c2, c3 = a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1
    r = [((1.0 - bb) * x + (1.0 - aa) * y - 2.0 * z) / d for x, y, z in ((a1, b1, c1), (a2, b2, c2), (a3, b3, c3))]
    n2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
    return np.array([-x / n2 for x in r] if n2 > 1.0 else r)


def relative_rows(S: ArrayLike, R: ArrayLike) -> Vec:
    """shortest(relative(S[k], R[k])) for each row k (Eq. 5)."""
    S = np.asarray(S, dtype=float)
    R = np.asarray(R, dtype=float)
    a = (R * R).sum(1, keepdims=True)
    b = (S * S).sum(1, keepdims=True)
    d = 1.0 + a * b + 2.0 * (R * S).sum(1, keepdims=True)
    e = ((1.0 - a) * S + (b - 1.0) * R - 2.0 * np.cross(R, S)) / d
    n2 = (e * e).sum(1, keepdims=True)
    return np.where(n2 > 1.0, -e / np.where(n2 > 1.0, n2, 1.0), e)


def rotate_rows(S: ArrayLike, V: ArrayLike) -> Vec:
    """dcm(S[k]) @ V[k] for each row k: V - a (s x V) + b s x (s x V)."""
    S = np.asarray(S, dtype=float)
    V = np.asarray(V, dtype=float)
    ss = (S * S).sum(1, keepdims=True)
    d = (1.0 + ss) ** 2
    c = np.cross(S, V)
    return V - 4.0 * (1.0 - ss) / d * c + 8.0 / d * np.cross(S, c)


def rotate(rotvec: ArrayLike, v: ArrayLike) -> Vec:
    """v turned by the rotation vector ``rotvec`` (axis times angle [rad], Rodrigues' formula),
    on floats."""
    r1, r2, r3 = (float(x) for x in rotvec)
    v1, v2, v3 = (float(x) for x in v)
    th = math.sqrt(r1 * r1 + r2 * r2 + r3 * r3)
    if th < 1e-15:
        return np.array([v1, v2, v3])
    k1, k2, k3 = r1 / th, r2 / th, r3 / th
    c, s = math.cos(th), math.sin(th)
    kv = (k1 * v1 + k2 * v2 + k3 * v3) * (1.0 - c)
    return np.array([v1 * c + (k2 * v3 - k3 * v2) * s + k1 * kv,
                     v2 * c + (k3 * v1 - k1 * v3) * s + k2 * kv,
                     v3 * c + (k1 * v2 - k2 * v1) * s + k3 * kv])


def rotate_by_rows(rotvecs: ArrayLike, V: ArrayLike) -> Vec:
    """rotate(rotvecs[k], V[k]) for each row k of (n, 3) arrays (Rodrigues' formula)."""
    Rv = np.asarray(rotvecs, dtype=float).reshape(-1, 3)
    V = np.asarray(V, dtype=float).reshape(-1, 3)
    th = np.sqrt((Rv * Rv).sum(1, keepdims=True))
    turn = th >= 1e-15
    k = Rv / np.where(turn, th, 1.0)
    c, s = np.cos(th), np.sin(th)
    out = V * c + np.cross(k, V) * s + k * ((k * V).sum(1, keepdims=True) * (1.0 - c))
    return np.where(turn, out, V)


def random_attitude(rng: np.random.Generator) -> Vec:
    """An attitude uniform over all rotations, as the MRP with |sigma| <= 1: a normalised
    Gaussian quaternion (four standard normal draws from ``rng``) on the q0 >= 0 sheet."""
    q = rng.standard_normal(4)
    q /= np.linalg.norm(q)
    if q[0] < 0.0:
        q = -q
    return q[1:] / (1.0 + q[0])
