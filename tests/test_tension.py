"""Tension profiles (tsr_rt.tension_profile) and the closed loop under them.

The plant feels T(t) sampled at each plant substep's start (held over the substep); the
controller gets T(t_k) each step as a measurement (``step(..., tension=T)``). Closed-loop
runs start from the paper's initial state (rest, LVLH-aligned) and put the tension event
after the first detumbling (~130 s) unless said otherwise. Run with ``-s`` for the figures.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest

from tsr_rt import Controller, Scenario, SimResult, simulate
from tsr_rt import rotations as rot
from tsr_rt.equilibria import equilibrium_from
from tsr_rt.geometry import lever_arm
from tsr_rt.sim.plant import Plant
from tsr_rt.metrics import SETTLE_TOL
from tsr_rt.tension_profile import SLACK_TENSION, TensionProfile, TensionProfileError

from runs import assert_clean

DURATION = 400.0


def with_profile(s: Scenario, *segments: dict) -> Scenario:
    return dataclasses.replace(s, tension_profile=list(segments))


def arm(s: Scenario) -> np.ndarray:
    return lever_arm(s.C, s.alpha, s.beta, s.l0)


def settled(r: SimResult) -> float:
    """The settling time (|x| < 1e-2 from then to the end), which must exist. It is the last
    crossing of the tolerance: before an event when the event does not unsettle the debris
    (a magnitude change keeps the equilibrium), after it otherwise."""
    st = r.settling_time()
    assert math.isfinite(st), f"not settled by {r.t[-1] + r.dT:.0f} s (final |x| {r.x_norm[-1]:.3g})"
    return st


# --------------------------------------------------------------------------------------
# The profile itself
# --------------------------------------------------------------------------------------
def test_profile_values(paper):
    s = with_profile(
        paper,
        {"type": "step", "start": 10, "magnitude": 50},
        {"type": "ramp", "start": 20, "end": 30, "T": [0, 100, 0]},
        {"type": "sinusoid", "start": 40, "end": 60, "amplitude": 20, "period": 8},
        {"type": "slack", "start": 70, "end": 80},
        {"type": "direction", "start": 90, "end": 100, "direction": [1, 1, 0]},
    )
    P = TensionProfile.of(s)
    np.testing.assert_array_equal(P(0.0), [0, 75, 0])
    np.testing.assert_array_equal(P(9.999), [0, 75, 0])
    np.testing.assert_allclose(P(10.0), [0, 50, 0])
    np.testing.assert_allclose(P(25.0), [0, 75, 0])      # halfway from 50 to 100
    np.testing.assert_allclose(P(35.0), [0, 100, 0])
    np.testing.assert_allclose(P(42.0), [0, 120, 0])     # quarter period: +amplitude
    np.testing.assert_allclose(P(46.0), [0, 80, 0], atol=1e-12)
    np.testing.assert_allclose(P(65.0), [0, 100, 0])
    np.testing.assert_array_equal(P(75.0), [0, 0, 0])
    np.testing.assert_allclose(P(80.0), [0, 100, 0])     # taut again at the level
    mid = P(95.0)                                        # halfway through a 45 deg turn
    assert np.linalg.norm(mid) == pytest.approx(100.0)
    np.testing.assert_allclose(mid / 100.0, [math.sin(math.pi / 8), math.cos(math.pi / 8), 0], atol=1e-12)
    np.testing.assert_allclose(P(1e6), [100 / math.sqrt(2), 100 / math.sqrt(2), 0])
    assert TensionProfile.of(paper).constant and np.array_equal(TensionProfile.of(paper)(5.0), paper.T)


BAD = [
    ({"type": "jerk", "start": 0}, "'type' must be one of"),
    ({"type": "step", "start": 0}, "exactly one of 'T'"),
    ({"type": "step", "start": 0, "T": [0, 1, 0], "magnitude": 3}, "exactly one of 'T'"),
    ({"type": "step", "start": 0, "T": [0, 1]}, "'T' must be 3 numbers"),
    ({"type": "step", "start": 0, "T": [0, float("nan"), 1]}, "'T' must be finite"),
    ({"type": "step", "start": -1, "T": [0, 1, 0]}, "'start' must be >= 0"),
    ({"type": "step", "start": float("inf"), "T": [0, 1, 0]}, "'start' must be finite"),
    ({"type": "step", "start": "soon", "T": [0, 1, 0]}, "'start' must be a number"),
    ({"type": "step", "start": 0, "magnitude": -5}, "'magnitude' must be >= 0"),
    ({"type": "step", "start": 0, "T": [0, 1, 0], "end": 3}, "unknown key(s) ['end']"),
    ({"type": "ramp", "start": 5, "T": [0, 1, 0]}, "missing key 'end'"),
    ({"type": "ramp", "start": 5, "end": 5, "T": [0, 1, 0]}, "'end' (5.0) must be after 'start' (5.0)"),
    ({"type": "sinusoid", "start": 0, "amplitude": 80, "period": 5}, "a tether cannot push"),
    ({"type": "sinusoid", "start": 0, "amplitude": 10, "period": 0}, "'period' must be > 0"),
    ({"type": "sinusoid", "start": 0, "period": 3}, "missing key 'amplitude'"),
    ({"type": "slack", "start": 0, "end": 5, "magnitude": 2.0}, "slack threshold"),
    ({"type": "slack", "start": 0}, "missing key 'end'"),
    ({"type": "direction", "start": 0, "direction": [0, -1, 0]}, "180 deg turn"),
    ({"type": "direction", "start": 0, "direction": [0, 0, 0]}, "'direction' must be nonzero"),
    ({"type": "direction", "start": 5, "end": 4, "direction": [1, 0, 0]}, "must not be before"),
    ("step", "a segment must be a table"),
]


@pytest.mark.parametrize("seg,msg", BAD, ids=[f"bad{i}" for i in range(len(BAD))])
def test_invalid_segment(paper, seg, msg):
    with pytest.raises(TensionProfileError) as e:
        with_profile(paper, seg)
    assert msg in str(e.value)
    assert str(e.value).startswith("tension_profile[0]")
    assert isinstance(e.value, ValueError)  # what Scenario's callers already catch


def test_invalid_profile_order_and_context(paper):
    with pytest.raises(ValueError, match=r"tension_profile\[1\] \(step\): starts at 2.0 s, before the previous"):
        with_profile(paper, {"type": "slack", "start": 0, "end": 5}, {"type": "step", "start": 2, "T": [0, 9, 0]})
    # a magnitude (or a turn) needs a direction: not after a step to zero
    with pytest.raises(ValueError, match=r"tension_profile\[1\].*tension before it is zero"):
        with_profile(paper, {"type": "step", "start": 0, "T": [0, 0, 0]}, {"type": "step", "start": 2, "magnitude": 9})
    with pytest.raises(ValueError, match="list of segments"):
        dataclasses.replace(paper, tension_profile={"type": "step"})
    # nothing after an open-ended segment
    with pytest.raises(ValueError, match=r"tension_profile\[1\]"):
        with_profile(paper, {"type": "sinusoid", "start": 0, "amplitude": 1, "period": 9},
                     {"type": "step", "start": 100, "magnitude": 9})


def test_toml_round_trip_and_tables(tmp_path, paper):
    s = with_profile(
        paper,
        {"type": "ramp", "start": 1, "end": 2.5, "magnitude": 60},
        {"type": "sinusoid", "start": 3, "amplitude": 5, "period": 7, "end": 20, "phase": 0.25},
        {"type": "direction", "start": 20, "direction": [0.1, 0.7, 0.05]},
        {"type": "slack", "start": 30, "end": float("inf"), "magnitude": 0.5},
    )
    p = tmp_path / "profile.toml"
    s.to_toml(p)
    text = p.read_text()
    assert len(tomllib.loads(text)["tension_profile"]) == 4  # an array of (inline) tables
    back = Scenario.from_toml(p)
    assert back == s and back.tension_profile == s.tension_profile
    back.to_toml(tmp_path / "again.toml")
    assert (tmp_path / "again.toml").read_text() == text  # canonical: a fixed point
    assert tomllib.loads(text)["tension_profile"][2]["direction"] == [0.1, 0.7, 0.05]
    # hand-written tables over the paper defaults
    q = tmp_path / "hand.toml"
    q.write_text('N = 2\n\n[[tension_profile]]\ntype = "step"\nstart = 50\nmagnitude = 40\n\n'
                 '[[tension_profile]]\ntype = "slack"\nstart = 60\nend = 70\n')
    h = Scenario.from_toml(q)
    assert [d["type"] for d in h.tension_profile] == ["step", "slack"]
    assert h.tension_profile[1]["magnitude"] == 0.0
    # the paper scenario is unchanged: no profile, written as an empty array
    assert Scenario.paper().tension_profile == ()
    paper.to_toml(tmp_path / "paper.toml")
    assert "tension_profile = []" in (tmp_path / "paper.toml").read_text()
    assert Scenario.from_toml(tmp_path / "paper.toml") == paper


def test_plant_tension_per_substep(paper):
    """(n, 3) tensions, one per substep, equal a constant (3,) one when they are equal, and
    differ from it otherwise."""
    pl = Plant(paper, 20)
    s0, w0, u = np.array([0.1, -0.2, 0.3]), np.array([0.05, 0.02, -0.03]), np.array([0.2, 1.0, -2.0, 3.0])
    a = pl.advance(s0, w0, u, paper.T)
    b = pl.advance(s0, w0, u, np.tile(paper.T, (20, 1)))
    np.testing.assert_array_equal(a[1], b[1])
    c = pl.advance(s0, w0, u, np.tile([0.0, 10.0, 0.0], (20, 1)))
    assert np.abs(c[1] - a[1]).max() > 1e-6
    with pytest.raises(ValueError, match=r"shape \(3,\) or \(20, 3\)"):
        pl.advance(s0, w0, u, np.zeros((5, 3)))


# --------------------------------------------------------------------------------------
# Closed loop
# --------------------------------------------------------------------------------------
PROFILES = {
    "step_down": ({"type": "step", "start": 150, "magnitude": 30},),
    "step_up": ({"type": "step", "start": 150, "magnitude": 150},),
    "ramp": ({"type": "ramp", "start": 140, "end": 180, "magnitude": 30},),
    "sinusoid": ({"type": "sinusoid", "start": 140, "amplitude": 25, "period": 20},),
    "slack": ({"type": "slack", "start": 140, "end": 170},),
    # during the detumbling itself
    "sinusoid_from_start": ({"type": "sinusoid", "start": 0, "amplitude": 30, "period": 15},),
    "ramp_during": ({"type": "ramp", "start": 30, "end": 90, "magnitude": 120},),
    "steps_during": ({"type": "step", "start": 10, "magnitude": 40}, {"type": "step", "start": 40, "magnitude": 110}),
}


@pytest.mark.parametrize("name", list(PROFILES))
def test_profile_closed_loop(paper, name):
    s = with_profile(paper, *PROFILES[name])
    r = simulate(s, DURATION)
    assert_clean(r, s)
    np.testing.assert_allclose(r.tension, TensionProfile.of(s).sample(r.t))  # what it recorded
    st = settled(r)
    print(f"\n{name}: settling {st:.1f} s, final |x| {r.x_norm[-1]:.2e}, final dl {r.u[-1, 0]:.3f} m, "
          f"final max|tau_F| {np.abs(r.u[-1, 1:]).max():.2f} N m, slack steps {r.slack.sum()}")
    assert r.x_norm[-1] < SETTLE_TOL
    if name != "slack":
        assert not r.slack.any()


def test_slack_thrusters_only_then_settles(paper):
    """Slack while still tumbling (20..60 s): info.slack is True exactly then, the tension
    torque is zero, the thrusters still act (and the rates still come down on them alone);
    after the tether snaps taut the debris settles."""
    t0, t1 = 20.0, 60.0
    s = with_profile(paper, {"type": "slack", "start": t0, "end": t1})
    r = simulate(s, DURATION, omega0=np.radians([3.0, -2.0, 4.0]))
    assert_clean(r, s)
    during = (r.t >= t0) & (r.t < t1)
    np.testing.assert_array_equal(r.slack, during)
    assert np.all(np.linalg.norm(r.tension[during], axis=1) < SLACK_TENSION)
    np.testing.assert_array_equal(r.tension_torque[during], 0.0)
    thrust = np.abs(r.u[during, 1:]).max(axis=1)
    assert np.mean(thrust > 1.0) > 0.5, "thrusters idle while slack"
    # angular momentum (body) falls across the slack interval: the thrusters alone detumble
    k0, k1 = np.searchsorted(r.t, [t0, t1])
    H = lambda k: np.linalg.norm(s.J @ r.omega[k])  # noqa: E731
    assert H(k1) < H(k0)
    st = settled(r)
    assert st > t1
    print(f"\nslack {t0:g}..{t1:g} s: |H| {H(k0):.1f} -> {H(k1):.1f} N m s, mean max|tau_F| "
          f"{thrust.mean():.2f} N m while slack, settled at {st:.1f} s")
    # the controller with a slack tension reports it right away
    c = Controller(paper)
    _, info = c.step(np.zeros(3), np.zeros(3), tension=[0.0, 0.5, 0.0])
    assert info.slack and info.ok
    _, info = c.step(np.zeros(3), np.zeros(3), tension=[0.0, 75.0, 0.0])
    assert not info.slack


@pytest.mark.parametrize("turn", [{"start": 150, "end": 170}, {"start": 150}], ids=["turn_20s", "turn_at_once"])
def test_direction_change_moves_equilibrium(paper, turn):
    new_dir = [0.3, 1.0, 0.2]
    s = with_profile(paper, {"type": "direction", "direction": new_dir, **turn})
    c = Controller(s)
    r = simulate(s, DURATION, controller=c)
    assert_clean(r, s)
    T_new = TensionProfile.of(s)(1e9)
    np.testing.assert_allclose(T_new / np.linalg.norm(T_new), np.array(new_dir) / np.linalg.norm(new_dir))
    np.testing.assert_allclose(r.tension[-1], T_new)
    # the equilibrium moved, to the nearest point of the new circle, and is one (Eq. 3)
    seq = c.sigma_eq
    assert np.linalg.norm(rot.relative(seq, r.sigma_eq)) > 0.02
    before = r.sigma_eq_t[np.searchsorted(r.t, turn["start"]) - 1]
    np.testing.assert_array_equal(before, r.sigma_eq_t[0])  # unmoved before the turn
    if "end" not in turn:  # at once: one jump, from the old point to the nearest of the new circle
        np.testing.assert_allclose(seq, equilibrium_from(arm(s), T_new, reference=before), atol=1e-12)
    torque_eq = np.linalg.norm(np.cross(arm(s), rot.dcm(seq) @ T_new))
    assert torque_eq < 1e-9
    # the debris settles on the new equilibrium: residual tension torque at the final
    # attitude (dl = 0) small against the torque per radian |BN0| |T| of the restoring pull
    assert settled(r) > turn["start"]
    final_torque = np.linalg.norm(np.cross(arm(s), rot.dcm(r.sigma[-1]) @ T_new))
    scale = np.linalg.norm(arm(s)) * np.linalg.norm(T_new)
    angle = 4.0 * math.atan(np.linalg.norm(rot.relative(r.sigma[-1], seq)))
    print(f"\ndirection {turn}: sigma_eq moved by {np.degrees(4 * math.atan(np.linalg.norm(rot.relative(seq, r.sigma_eq)))):.2f} deg; "
          f"final attitude {np.degrees(angle):.3f} deg from it, residual torque {final_torque:.3f} N m "
          f"(|BN0||T| = {scale:.0f} N m/rad), at the equilibrium {torque_eq:.1e} N m")
    assert angle < math.radians(1.0)
    assert final_torque < 0.01 * scale
    # and away from the old equilibrium
    assert np.linalg.norm(rot.relative(r.sigma[-1], r.sigma_eq)) > 0.01


def test_save_load_keeps_tension_arrays(tmp_path, paper):
    s = with_profile(paper, {"type": "slack", "start": 1, "end": 2})
    r = simulate(s, 4.0)
    r.save(tmp_path / "r.npz")
    b = SimResult.load(tmp_path / "r.npz")
    for f in dataclasses.fields(SimResult):
        np.testing.assert_array_equal(getattr(b, f.name), getattr(r, f.name), err_msg=f.name)
    assert b.slack.dtype == bool and b.slack.sum() == 10


def test_measurement_hook_sees_truth_and_controller_gets_its_output(paper):
    seen = []

    class Spy:
        sigma_eq = paper.equilibrium_mrp()

        def step(self, sigma, omega, tension=None):
            seen.append((np.array(sigma), np.array(omega), np.array(tension)))
            from tsr_rt.controller import StepInfo
            return np.zeros(4), StepInfo(0, "ok", 0, 0, 1, 0.0, 0.0, 0.0, False, False, False, np.zeros(6))

    def meas(k, t, sigma, omega, T):
        return sigma + 0.01, omega * 0 + k, T * 2

    s = with_profile(paper, {"type": "step", "start": 0.25, "magnitude": 10})
    r = simulate(s, 0.5, controller=Spy(), measurement=meas)
    np.testing.assert_allclose(seen[0][0], r.sigma[0] + 0.01)
    np.testing.assert_array_equal([x[1][0] for x in seen], np.arange(5))
    np.testing.assert_allclose(seen[1][2], 2 * paper.T)
    np.testing.assert_allclose(seen[3][2], [0, 20, 0])
    np.testing.assert_allclose(r.tension[3], [0, 10, 0])  # the record keeps the truth


def test_one_tension_rule_in_controller_simulator_record_and_baseline(paper):
    """T -> -T, a slack spell whose tension points a new way, then a taut tether in that new
    direction: the C++ controller, the simulator's record for a controller that has no
    sigma_eq, and the IPOPT baseline follow the same equilibrium. The expected sequence is the
    rule written out here, each point checked against Eq. 3 on its stable branch."""
    baselines = pytest.importorskip("tsr_rt.baselines")
    paper = dataclasses.replace(paper, sigma_eq=None)  # the exact equilibrium to start from
    d_new = np.array([0.3, 1.0, 0.2]) / np.linalg.norm([0.3, 1.0, 0.2])
    T0 = np.array(paper.T)
    seq_T = [T0, -T0, -T0, 0.5 * d_new, 75.0 * d_new, 75.0 * d_new, T0]
    moves = [False, True, False, False, True, False, True]  # the rule, by hand
    # Expected: a taut tether whose direction differs from the one sigma_eq belongs to moves
    # it to the nearest equilibrium of the new direction; slack holds it.
    expected, cur = [], rot.shortest(paper.equilibrium_mrp())
    for T, mv in zip(seq_T, moves):
        if mv:
            cur = equilibrium_from(arm(paper), T, reference=cur)
        expected.append(cur)
    for T, mv, e in zip(seq_T, moves, expected):
        if np.linalg.norm(T) >= SLACK_TENSION:
            RT = rot.dcm(e) @ T
            assert np.linalg.norm(np.cross(arm(paper), RT)) < 1e-9 * np.linalg.norm(T)
            assert arm(paper) @ RT > 0  # stable branch: BN0 along +R(sigma_eq) T
    assert np.linalg.norm(rot.relative(expected[1], expected[0])) > 0.1  # T -> -T moved it
    assert np.linalg.norm(rot.relative(expected[4], expected[3])) > 0.01  # taut again: moved

    rng = np.random.default_rng(3)
    meas = [(rng.uniform(-0.2, 0.2, 3), rng.uniform(-0.05, 0.05, 3)) for _ in seq_T]
    ctrl = Controller(paper)
    ipopt = baselines.IpoptController(paper)
    for k, T in enumerate(seq_T):
        ctrl.step(*meas[k], tension=T)
        ipopt.step(*meas[k], tension=T)
        np.testing.assert_allclose(ctrl.sigma_eq, expected[k], rtol=0, atol=1e-12, err_msg=f"controller, step {k}")
        np.testing.assert_allclose(ipopt.sigma_eq, expected[k], rtol=0, atol=1e-12, err_msg=f"baseline, step {k}")

    class NoSigmaEq:  # a controller that does not report its equilibrium
        def __init__(self) -> None:
            self._c = Controller(paper)

        def step(self, sigma, omega, tension=None):
            return self._c.step(sigma, omega, tension=tension)

    r = simulate(paper, len(seq_T) * paper.dT, controller=NoSigmaEq(),
                 measurement=lambda k, t, s, w, T: (s, w, seq_T[k]))
    np.testing.assert_allclose(r.sigma_eq_t, np.array(expected), rtol=0, atol=1e-12)
