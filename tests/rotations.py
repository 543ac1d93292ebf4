"""Test-side rotation helpers, written from docs/paper.md independently of tsr_rt.rotations."""

from __future__ import annotations

import numpy as np


def R1(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, s], [0, -s, c]], float)


def R2(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]], float)


def R3(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]], float)


def unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def mrp_dcm(s):
    """R(sigma), LVLH -> body, from docs/paper.md's MRP formula."""
    s = np.asarray(s, dtype=float)
    ss = float(s @ s)
    S = skew(s)
    return np.eye(3) + (8.0 * S @ S - 4.0 * (1.0 - ss) * S) / (1.0 + ss) ** 2
