"""Detumbling from fast initial rates and any attitude, through the MRP singularity.

The paper scenario (thrusters +-15 N m, J = diag(1500, 2000, 3000) kg m^2) from 10 deg/s on
all three axes at once and on each single axis, from attitudes including ones near 180 deg
(|sigma| close to 1, where the plant and the controller switch to the shadow set), must settle
(|x| < 1e-2) with every status 0, no NaN and every control in bounds.

At 10 deg/s the paper's debris never makes a full revolution: the thrusters (+-15 N m) stop it
within about a turn, and the taut tether is a restoring spring of |BN0||T| ~ 206 N m/rad whose
well (~400 J) is deeper than the spin energy (~46 J about z). To drive it through several full
turns, a variant has weak thrusters (+-2 N m) and a slack tether for the first 300 s (a
tension profile): it spins 2-6 turns through the MRP singularity before it settles.

Run with ``-s`` for the settling times and switch counts.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tsr_rt import Controller, Scenario, SimResult, simulate
from tsr_rt import rotations as rot
from tsr_rt.metrics import SETTLE_TOL

from runs import assert_clean

W = math.radians(10.0)
RATES = {
    "xyz": [W, W, W],
    "x": [W, 0.0, 0.0],
    "y": [0.0, W, 0.0],
    "z": [0.0, 0.0, W],
    "-x+y-z": [-W, W, -W],
}


def _attitudes() -> dict[str, np.ndarray]:
    seq = Scenario.paper().equilibrium_mrp()
    return {
        "lvlh": np.zeros(3),
        "179deg_x": rot.from_euler123(np.radians([179.0, 0.0, 0.0])),   # |sigma| = tan(179/4 deg)
        "178deg_about_111": np.ones(3) / math.sqrt(3) * math.tan(math.radians(178.0) / 4.0),
        "180deg_from_eq": rot.shortest(rot.compose(np.array([0.0, 0.0, 0.999]), seq)),  # ~180 deg off sigma_eq
    }


ATTITUDES = _attitudes()
DURATION = 450.0


class Counting(Controller):
    """Counts the steps that re-linearised at the measurement (what the controller does when
    the error MRP jumps to the other set, or the prediction is off)."""

    relinearized = 0

    def step(self, sigma, omega, tension=None):
        u, info = super().step(sigma, omega, tension)
        self.relinearized += int(info.relinearized)
        return u, info


@pytest.mark.parametrize("att", list(ATTITUDES))
@pytest.mark.parametrize("rate", list(RATES))
def test_detumble_from_10_deg_s(paper, rate, att):
    s = paper
    c = Counting(s)
    r = simulate(s, DURATION, ATTITUDES[att], RATES[rate], controller=c)
    assert_clean(r, s)
    st = r.settling_time()
    print(f"\n{rate:>7} @ {att:<17}: settling {st:6.1f} s, plant shadow switches {r.shadow_switches}, "
          f"controller re-linearisations {c.relinearized}, peak |omega| {np.degrees(np.abs(r.omega).max()):.1f} deg/s, "
          f"final |x| {r.x_norm[-1]:.1e}")
    assert math.isfinite(st), f"not settled in {DURATION:g} s: final |x| {r.x_norm[-1]:.3g}"
    assert r.x_norm[-1] < SETTLE_TOL
    if att != "lvlh":
        # within a few degrees of a full turn (of the attitude or of the error): |sigma| ~ 1
        assert max(np.linalg.norm(r.sigma[0]), np.linalg.norm(r.sigma_e[0])) > 0.97


def test_per_axis_case_for_the_closing_note(paper):
    """10 deg/s on all three axes from near 180 deg about (1, 1, 1): the headline numbers."""
    s = paper
    c = Counting(s)
    r = simulate(s, DURATION, ATTITUDES["178deg_about_111"], RATES["xyz"], controller=c)
    assert_clean(r, s)
    st = r.settling_time()
    print(f"\nCLOSING NOTE: 10 deg/s per axis from 178 deg about (1,1,1): settled (|x| < 1e-2) at "
          f"{st:.1f} s, {r.shadow_switches} plant shadow-set switches, {c.relinearized} controller "
          f"re-linearisations, peak thrust {np.abs(r.u[:, 1:]).max():.1f} N m, worst step "
          f"{(r.prepare_time + r.feedback_time).max() * 1e6:.0f} us")
    assert math.isfinite(st)
    assert r.shadow_switches >= 1


@pytest.mark.parametrize("rate", ["z", "xyz"])
def test_full_turns_through_the_singularity(paper, rate):
    """Weak thrusters, slack tether for 300 s: the debris keeps spinning for several full turns,
    the plant switching shadow sets each turn and the controller's error MRP crossing
    |sigma_e| = 1, and still settles (on thrusters, then with the tether) without a numerical
    failure."""
    s = dataclasses.replace(paper, tau_min=np.full(3, -2.0), tau_max=np.full(3, 2.0),
                            tension_profile=[{"type": "slack", "start": 0, "end": 300}])
    c = Counting(s)
    r = simulate(s, 900.0, np.zeros(3), RATES[rate], controller=c)
    assert_clean(r, s)
    st = r.settling_time()
    # full turns: accumulated rotation angle (integral of |omega|) and the switches
    turns = np.sum(np.linalg.norm(r.omega, axis=1)) * s.dT / (2 * math.pi)
    se_flips = int(np.sum(np.linalg.norm(r.sigma_e[1:] - r.sigma_e[:-1], axis=1) > 0.5))
    print(f"\nweak thrusters (+-2 N m), slack 0..300 s, 10 deg/s {rate}: {turns:.1f} turns, {r.shadow_switches} plant "
          f"switches, {se_flips} error-MRP set switches, {c.relinearized} re-linearisations, "
          f"settled at {st:.1f} s")
    assert turns >= 2.0 and r.shadow_switches >= 2 and se_flips >= 2
    assert math.isfinite(st), f"not settled: final |x| {r.x_norm[-1]:.3g}"
