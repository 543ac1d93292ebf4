"""Test-side tether geometry, written from docs/paper.md independently of tsr_rt: the lever arm
BN0, the tension that makes an attitude an equilibrium (Eq. 3), and loops of tension directions."""

from __future__ import annotations

import numpy as np

from rotations import mrp_dcm


def lever_arm(C, alpha, beta, l0):
    """BN0 = C + l0 a, a = [cos b sin a, cos b cos a, sin b] (the paper's TM axis)."""
    a = np.array([np.cos(beta) * np.sin(alpha), np.cos(beta) * np.cos(alpha), np.sin(beta)])
    return np.asarray(C, dtype=float) + l0 * a


def tension_for(C, alpha, beta, l0, sigma_eq, magnitude):
    """The LVLH tension of the given magnitude for which sigma_eq is an equilibrium of Eq. 3
    on its stable branch: R(sigma_eq) T along +BN0."""
    arm = lever_arm(C, alpha, beta, l0)
    return magnitude * mrp_dcm(sigma_eq).T @ (arm / np.linalg.norm(arm))


def with_equilibrium(s, sigma_eq, **changes):
    """dataclasses.replace(s, sigma_eq=..., **changes) with T turned (same magnitude) so that
    sigma_eq is an equilibrium: a scenario may only hold an explicit sigma_eq that is one."""
    import dataclasses

    s = dataclasses.replace(s, sigma_eq=None, **changes)
    T = tension_for(s.C, s.alpha, s.beta, s.l0, sigma_eq, float(np.linalg.norm(s.T)))
    return dataclasses.replace(s, T=T, sigma_eq=np.asarray(sigma_eq, dtype=float))


def cone_loop(T0, cone_deg, n_out, n_around):
    """Unit tension directions: from T0 out to a cone of half-angle cone_deg about it
    (n_out steps), once around the cone (n_around), and back (n_out): a closed loop enclosing
    the solid angle 2 pi (1 - cos cone)."""
    e3 = np.asarray(T0, dtype=float) / np.linalg.norm(T0)
    e1 = np.cross(e3, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(e3, e1)
    cone = np.radians(cone_deg)
    path = [np.cos(a) * e3 + np.sin(a) * e1 for a in np.linspace(0.0, cone, n_out)]
    path += [np.cos(cone) * e3 + np.sin(cone) * (np.cos(p) * e1 + np.sin(p) * e2)
             for p in np.linspace(0.0, 2 * np.pi, n_around)]
    path += [np.cos(a) * e3 + np.sin(a) * e1 for a in np.linspace(cone, 0.0, n_out)]
    return path
