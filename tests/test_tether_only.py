"""Tether-only detumbling (Scenario.tether_only(): thrust bounds 0, damping with dl alone).

References are physics: the swing is the angle between the lever arm and the tension line
(0 on the equilibrium circle, computed here with tests/tether_reference.py), and the tension gives no
torque about its own line, so the angular momentum along it is conserved whatever dl does.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotations import mrp_dcm
from tether_reference import lever_arm
from tsr_rt import Scenario
from tsr_rt.sim import simulate
from tsr_rt.studies.tether_only import spin_start, swing_start


def _swing(s: Scenario, sigma: np.ndarray) -> np.ndarray:
    arm = lever_arm(s.C, s.alpha, s.beta, s.l0)
    T = np.asarray(s.T)
    c = [arm @ (mrp_dcm(q) @ T) / (np.linalg.norm(arm) * np.linalg.norm(T)) for q in sigma]
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def test_the_preset_has_no_thrust_and_keeps_the_tm_limits() -> None:
    s, r = Scenario.tether_only(), Scenario.recommended()
    assert np.all(np.asarray(s.tau_min) == 0.0) and np.all(np.asarray(s.tau_max) == 0.0)
    assert (s.dl_max, s.dl_rate_max) == (r.dl_max, r.dl_rate_max)


@pytest.mark.parametrize("deg", [10.0])
def test_a_swing_decays_below_one_degree_within_600_s_with_no_thrust(deg) -> None:
    s = Scenario.tether_only()
    sigma0 = swing_start(s, deg)
    res = simulate(s, 600.0, sigma0, np.zeros(3))
    sw = _swing(s, res.sigma)
    assert abs(sw[0] - deg) < 1e-9
    assert np.all(res.u[:, 1:] == 0.0)  # tau_F = 0 at every sample
    assert np.all((res.u[:, 0] >= 0.0) & (res.u[:, 0] <= s.dl_max))
    below = np.nonzero(sw >= 1.0)[0]
    settled = res.t[below[-1] + 1]
    print(f"swing below 1 deg from {settled:.1f} s; statuses != 0: {int(np.count_nonzero(res.status))}")
    assert settled <= 600.0 and sw[-1] < 1.0
    assert np.count_nonzero(res.status) <= 0.001 * res.status.size


def test_the_momentum_along_the_tension_line_is_conserved() -> None:
    """A spin about the tension line: dl moves the attachment point, the torque stays normal to
    the line, so (J omega) . R T / |T| keeps its value (to the plant's RK4) and the spin stays."""
    s = Scenario.tether_only()
    sigma0, omega0 = spin_start(s, 1.0)
    res = simulate(s, 200.0, sigma0, omega0)
    T = np.asarray(s.T)
    h = np.array([(np.asarray(s.J) @ w) @ (mrp_dcm(q) @ T) / np.linalg.norm(T)
                  for q, w in zip(res.sigma, res.omega)])
    assert abs(h[0]) > 10.0  # [N m s]: a real spin
    np.testing.assert_allclose(h, h[0], rtol=1e-9)
    assert np.linalg.norm(res.omega[-1]) > 0.99 * np.linalg.norm(omega0)


def test_the_printed_swing_periods_are_those_of_the_reference_model() -> None:
    """swing_periods (the C++ model's Jacobian) against the numpy reference model, linearised
    by central differences at the equilibrium: the same two oscillatory pairs."""
    from tsr_rt import reference
    from tsr_rt.studies.tether_only import swing_periods

    s = Scenario.tether_only()
    seq = s.equilibrium_mrp()
    h = 1e-6
    A = np.column_stack([(reference.rk4_step(h * e, np.zeros(4), s, seq) - reference.rk4_step(-h * e, np.zeros(4), s, seq))
                         / (2.0 * h) for e in np.eye(6)])
    angles = np.angle(np.linalg.eigvals(A))
    expected = sorted(2.0 * np.pi * s.dT / a for a in angles if a > 1e-6)  # differences split the 0 pair
    assert len(expected) == 2
    np.testing.assert_allclose(swing_periods(s), expected, rtol=1e-6)
