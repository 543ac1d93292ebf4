"""The random part of a Monte Carlo case: the perturbed plant and initial state drawn from
``numpy.random.default_rng([seed, index])`` only, and the per-step navigation noise."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from ... import rotations
from ...scenario import Scenario


@dataclass(frozen=True)
class Perturbations:
    """Sizes of the random perturbations (see the module docstring). 0 switches one off."""

    inertia_rel: float = 0.20            # principal moments x U(1 -/+ this)
    inertia_products_rel: float = 0.05   # J_ij = U(-p, p) sqrt(J_ii J_jj)
    capture_point_m: float = 0.05        # C error U(-c, c) per axis [m]
    tension_magnitude_rel: float = 0.20  # true |T| x U(1 -/+ this)
    tension_direction_deg: float = 5.0   # true T tilted by U(0, this) deg
    tension_noise_rel: float = 0.02      # measured |T| x (1 + N(0, this)) each step
    tension_noise_deg: float = 0.5       # measured T tilted by N(0, this) deg per axis each step
    sigma_noise: float = 1e-3            # MRP components of the navigation attitude error, N(0, this)
    omega_noise: float = 1e-4            # navigation rate error N(0, this) per axis [rad/s]
    rate_max_deg: float = 10.0           # initial rates U(-r, r) deg/s per axis
    random_attitude: bool = True         # initial attitude uniform over SO(3) (else LVLH-aligned)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def draw_inertia(rng: np.random.Generator, J0: np.ndarray, a: float, p: float) -> np.ndarray:
    """A physical inertia [kg m^2] near ``J0``: principal moments scaled by U(1 - a, 1 + a),
    products of inertia J_ij += U(-p, p) sqrt(J_ii J_jj), redrawn until positive definite with
    I_max <= I_mid + I_min (at most 1000 draws, else ValueError)."""
    for _ in range(1000):
        s = np.sqrt(rng.uniform(1.0 - a, 1.0 + a, 3))
        J = J0 * np.outer(s, s)  # principal (diagonal) moments scaled by s_i^2 in U(1 -/+ a)
        d = np.sqrt(np.diag(J))
        for i, j in ((0, 1), (0, 2), (1, 2)):
            J[i, j] = J[j, i] = J[i, j] + rng.uniform(-p, p) * d[i] * d[j]
        ev = np.linalg.eigvalsh(J)
        if ev[0] > 0.0 and 2.0 * ev.max() <= ev.sum():  # PD, and I_max <= I_mid + I_min
            return J
    raise ValueError("Perturbations: could not draw a physical inertia (perturbations too large)")


def draw_case(base: Scenario, seed: int, index: int, pert: Perturbations) -> dict[str, Any]:
    """The random draw of case ``index``: the plant scenario, the initial state and the seed of
    the per-step noise. Pure: depends only on its arguments."""
    rng = np.random.default_rng([int(seed), int(index)])
    J = draw_inertia(rng, np.array(base.J), pert.inertia_rel, pert.inertia_products_rel)
    C = np.array(base.C) + rng.uniform(-1.0, 1.0, 3) * pert.capture_point_m
    T0 = np.array(base.T, dtype=float)
    mag = rng.uniform(1.0 - pert.tension_magnitude_rel, 1.0 + pert.tension_magnitude_rel)
    axis = np.cross(T0, rng.normal(size=3))
    axis /= np.linalg.norm(axis)
    tilt = np.radians(rng.uniform(0.0, pert.tension_direction_deg))
    T = mag * rotations.rotate(axis * tilt, T0)
    if pert.random_attitude:
        sigma0 = rotations.random_attitude(rng)
    else:
        sigma0 = np.zeros(3)
    omega0 = np.radians(rng.uniform(-pert.rate_max_deg, pert.rate_max_deg, 3))
    noise_seed = int(rng.integers(0, 2**63 - 1))
    plant = dataclasses.replace(base, J=J, C=C, T=T)
    return {"plant": plant, "sigma0": sigma0, "omega0": omega0, "noise_seed": noise_seed,
            "J": J, "C": C, "T": T, "tilt_deg": float(np.degrees(tilt)), "T_scale": float(mag)}


class Navigation:
    """The measurement hook of simulate(): noisy sigma, omega and tension; truth untouched."""

    def __init__(self, seed: int, pert: Perturbations) -> None:
        self.rng = np.random.default_rng(seed)
        self.p = pert

    def __call__(self, k: int, t: float, sigma: np.ndarray, omega: np.ndarray, T: np.ndarray):
        p, rng = self.p, self.rng
        s = sigma
        if p.sigma_noise > 0:
            s = rotations.compose_shortest(rng.normal(0.0, p.sigma_noise, 3), sigma)
        w = omega + (rng.normal(0.0, p.omega_noise, 3) if p.omega_noise > 0 else 0.0)
        if p.tension_noise_deg > 0 or p.tension_noise_rel > 0:
            rv = np.radians(rng.normal(0.0, p.tension_noise_deg, 3))
            T = (1.0 + rng.normal(0.0, p.tension_noise_rel)) * rotations.rotate(rv, T)
        return s, w, T

    def noise_arrays(self, K: int, T: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray]:
        """The noise of the next K calls at once, for the batch closed loop: (sigma_noise MRPs
        (K, 3) or None, omega_noise [rad/s] (K, 3) or None, measured tension [N] (K, 3)) for the
        true tensions ``T`` (K, 3). The same draws from the same stream as K calls of the hook
        (each call's normals in its order: sigma, omega, tension direction, tension magnitude)."""
        p, rng = self.p, self.rng
        parts = [3 if p.sigma_noise > 0 else 0, 3 if p.omega_noise > 0 else 0,
                 4 if (p.tension_noise_deg > 0 or p.tension_noise_rel > 0) else 0]
        z = rng.standard_normal((int(K), sum(parts)))
        a, b = parts[0], parts[0] + parts[1]
        sn = p.sigma_noise * z[:, :a] if parts[0] else None
        wn = p.omega_noise * z[:, a:b] if parts[1] else None
        T = np.asarray(T, dtype=float)
        if parts[2]:
            rv = np.radians(p.tension_noise_deg * z[:, b:b + 3])
            T = (1.0 + p.tension_noise_rel * z[:, b + 3:b + 4]) * rotations.rotate_by_rows(rv, T)
        return sn, wn, T
