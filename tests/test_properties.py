"""Property tests over step(): the Python API (tsr_rt.Controller) and the C API (tsr_rt.h via
tsr_rt._testing.CApiController), on random valid scenarios and random, adversarial, stateful
measurement sequences (issue 6, item 2).

Properties checked on EVERY step() call:
  * no crash, no exception for finite input;
  * u is finite and inside the bounds exactly: 0 <= dl <= dl_max, tau_min <= tau <= tau_max
    per component (no tolerance), and |dl - dl_prev| <= dl_rate_max dT when the TM speed
    limit is on;
  * status 4 (invalid measurement) exactly when |omega| > 10 rad/s, and then u is the
    safe control [dl_prev, clip(0)] bit for bit; any other status is one of 0, 1, 2, 3, 5;
  * the C API and the Python binding agree exactly on the same scenario and inputs.

Inputs: sigma of any finite magnitude (down to subnormals, up to 1.7e308), on and around the
shadow-set boundary |sigma| = 1, the equilibrium's own aliases (-sigma_eq, its shadow),
near-singular |sigma| ~ 1e8; omega up to and beyond 10 rad/s incl. 10 exactly and 10 + 1 ulp;
tension vectors (Python) random, tiny (slack), zero, sign-flipped, huge. Scenarios are drawn
from wide valid ranges (inertia with products of inertia, any capture point / TM angles,
tension 1e-3..1e4 N, bounds that exclude zero thrust, N 1..50, every formulation option).

Two engines: long closed-loop / random-walk / jump sequences driven by numpy (most of the
count, because the controller has state), and hypothesis rule-based state machines (shrinkable
sequences, hypothesis-drawn floats). Hypothesis runs derandomised, without a database, so the
suite is deterministic. The number of step() calls is printed at the end of the module and
checked by each test (default tier: 85,000 over the two long-sequence tests; the campaign tier
runs ten times as many, times TSR_RT_CAMPAIGN_SIZE, and ten times the hypothesis examples).

Bugs this suite found are fixed; the tests at the end of the module, named after them, keep
them fixed.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import Counter

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, note, settings
from hypothesis import strategies as st
from hypothesis.stateful import (RuleBasedStateMachine, initialize, invariant, precondition, rule,
                                 run_state_machine_as_test)

from tsr_rt import _core, _testing, Controller, Scenario
from tsr_rt import rotations as rot
from tsr_rt.core_params import param_vector, to_params
from tsr_rt.geometry import lever_arm
from tsr_rt.scenario import ParameterRefusal
from tsr_rt.schema import BY_NAME

from bodies import moments_of, nearest_body
from c_fields import c_fields
from tether_reference import tension_for, with_equilibrium
from tiers import tiers
from rotations import unit as _unit

MAX_RATE = BY_NAME["max_measured_rate"].default  # [rad/s]: the scenarios here keep the default


def _valid_rate(omega: np.ndarray) -> bool:
    """|omega| <= MAX_RATE, as the controller decides it: a norm that overflows (|omega_i| near
    1e300, drawn on purpose) is inf, hence invalid, with no overflow warning."""
    with np.errstate(over="ignore"):
        return bool(np.linalg.norm(omega) <= MAX_RATE)
COUNT: Counter = Counter()   # step()/feedback() calls per API, for the report only
STATUS: Counter = Counter()  # (api, status)
ODD: Counter = Counter()     # valid measurements whose info.x was not finite (Python API)

PROFILE = dict(derandomize=True, database=None, deadline=None, print_blob=True,
               suppress_health_check=list(HealthCheck))


# --- scenarios ---------------------------------------------------------------------------------

def _logu(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def _rotation(rng: np.random.Generator) -> np.ndarray:
    return rot.dcm(rot.random_attitude(rng))


def random_scenario(rng: np.random.Generator, n_max: int = 50) -> Scenario:
    """A valid Scenario from wide ranges: every draw passes the field and cross-field rules;
    a draw the numerical envelope refuses is drawn again."""
    base = Scenario.paper()
    while True:
        a = np.array([_logu(rng, 5.0, 5e4) for _ in range(3)])  # second moments of the mass
        moments = moments_of(a)  # a body's: triangle inequality
        if rng.random() < 0.5:  # products of inertia: principal axes turned anywhere
            R = _rotation(rng)
            J = R @ np.diag(moments) @ R.T
            J = 0.5 * (J + J.T)
        else:
            J = np.diag(moments)
        C = rng.uniform(-5.0, 5.0, 3)
        alpha, beta = rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi / 2, np.pi / 2)
        l0 = _logu(rng, 0.1, 10.0)
        if np.linalg.norm(lever_arm(C, alpha, beta, l0)) < 1e-2:
            continue
        T = _unit(rng) * _logu(rng, 1e-3, 1e4)  # below 1 N the tether starts slack
        r = rng.random()
        if r < 0.4:
            sigma_eq = None  # the computed equilibrium
        elif r < 0.5:
            sigma_eq = _unit(rng)  # a 180 deg equilibrium: exactly on the shadow boundary
        elif r < 0.6:
            sigma_eq = _unit(rng) * rng.uniform(1.0, 30.0)  # a long MRP (its shadow is used)
        else:
            sigma_eq = _unit(rng) * rng.uniform(0.0, 1.0) ** (1 / 3)
        tau_max = np.array([_logu(rng, 1e-2, 1e3) for _ in range(3)])
        if rng.random() < 0.15:  # a box that excludes zero thrust
            tau_min = tau_max * rng.uniform(0.05, 0.9, 3)
            if rng.random() < 0.5:
                tau_min, tau_max = -tau_max, -tau_min
        else:
            tau_min = -tau_max * rng.uniform(0.1, 2.0, 3)
        p = rng.random()
        N = (int(rng.integers(1, 6)) if p < 0.75 else int(rng.integers(6, 16)) if p < 0.96
             else int(rng.integers(16, 51)))
        N = min(N, n_max)
        Q = np.diag([_logu(rng, 1e-2, 1e5) if rng.random() > 0.1 else 0.0 for _ in range(6)])
        if sigma_eq is not None:  # an explicit sigma_eq must be an equilibrium: turn T to it
            T = tension_for(C, alpha, beta, l0, sigma_eq, float(np.linalg.norm(T)))
        kw = dict(
            J=J, C=C, alpha=float(alpha), beta=float(beta), l0=l0, T=T, sigma_eq=sigma_eq,
            dl_max=_logu(rng, 1e-3, 10.0), tau_min=tau_min, tau_max=tau_max,
            dT=float(rng.uniform(0.01, 1.0)), m=int(rng.integers(1, 11)), N=N, Q=Q,
            R_l=_logu(rng, 1e-3, 1e3), R_tau=np.diag([_logu(rng, 1e-5, 10.0) for _ in range(3)]),
            S_l=0.0 if rng.random() < 0.6 else _logu(rng, 1e-3, 100.0),
            S_tau=(np.zeros((3, 3)) if rng.random() < 0.6
                   else np.diag([_logu(rng, 1e-4, 1.0) for _ in range(3)])),
            terminal_weight=0.0 if rng.random() < 0.6 else float(rng.uniform(0.0, 100.0)),
            terminal_soft=0.0 if rng.random() < 0.7 else _logu(rng, 1e-2, 1e4),
            terminal_riccati=bool(rng.random() < 0.08), stage_from_one=bool(rng.random() < 0.3),
            dl_rate_max=float("inf") if rng.random() < 0.6 else _logu(rng, 1e-3, 1.0),
        )
        try:
            return dataclasses.replace(base, **kw)
        except ParameterRefusal as e:
            # The numerical envelope (tests/test_envelope.py) refuses some draws: they are drawn
            # again. Any other refusal is a failure of the generator or of the validator.
            if e.kind != _core.Refusal.NUMERICAL:
                raise


def make_pair(s: Scenario):
    """(Python controller, C API controller) for s, or None if the scenario is rejected for
    the one known reason (the terminal Riccati iteration not converging)."""
    try:
        py = Controller(s)
    except ValueError as e:
        if s.terminal_riccati and "Riccati" in str(e):
            COUNT["rejected: Riccati did not converge"] += 1
            return None
        raise AssertionError(f"a validated Scenario was rejected by Controller(): {e}") from None
    return py, _testing.CApiController(c_fields(s))


# --- the per-step contract ----------------------------------------------------------------------

class Contract:
    """Expected-behaviour model of one controller: tracks the dl it holds."""

    def __init__(self, s: Scenario, api: str) -> None:
        self.s, self.api = s, api
        self.lo = np.concatenate([[0.0], s.tau_min])
        self.hi = np.concatenate([[s.dl_max], s.tau_max])
        self.rate_step = s.dl_rate_max * s.dT if math.isfinite(s.dl_rate_max) else math.inf
        self.dl_prev = 0.0

    def reset(self, u_prev) -> None:
        self.dl_prev = float(min(max(u_prev[0], 0.0), self.s.dl_max))

    def check(self, sigma, omega, u, status: int) -> None:
        COUNT[self.api] += 1
        STATUS[(self.api, int(status))] += 1
        u = np.asarray(u)
        with np.errstate(over="ignore"):  # chaotic rates of 1e200 and more: inf, invalid
            valid = _valid_rate(omega)
        ctx = f"{self.api}: sigma={list(sigma)!r} omega={list(omega)!r} u={list(u)!r} status={status}"
        assert u.shape == (4,), ctx
        assert np.all(np.isfinite(u)), "non-finite output: " + ctx
        assert np.all(self.lo <= u) and np.all(u <= self.hi), (
            f"bound violation: lo={self.lo.tolist()} hi={self.hi.tolist()} " + ctx)
        if self.rate_step < math.inf:
            tol = 1e-12 * (1.0 + abs(self.dl_prev) + self.rate_step)
            assert abs(u[0] - self.dl_prev) <= self.rate_step + tol, (
                f"TM rate limit: dl_prev={self.dl_prev!r} step={self.rate_step!r} " + ctx)
        if valid:
            assert status in (0, 1, 2, 3, 5), "valid measurement: " + ctx
        else:
            assert status == 4, "invalid measurement not flagged: " + ctx
            safe = np.minimum(np.maximum([self.dl_prev, 0.0, 0.0, 0.0], self.lo), self.hi)
            assert np.array_equal(u, safe), f"safe control {safe.tolist()} expected: " + ctx
        self.dl_prev = float(u[0])


def check_info(info, status: int, valid: bool) -> None:
    assert info.status == status and isinstance(info.status_text, str)
    assert info.qp_status in (0, 1, 2, 3, 4) and info.qp_iterations >= 0
    if valid and not np.all(np.isfinite(info.x)):
        ODD["python: non-finite info.x on a valid measurement"] += 1


# --- measurement sequences (numpy) --------------------------------------------------------------

SPECIAL_SIGMA_NORMS = [0.0, 5e-324, 1e-300, 1e-8, 0.5, 1.0 - 1e-12, 1.0, 1.0 + 1e-12, 1.0 + 1e-9,
                       2.0, 1e8, 1e154, 1e300, 1.7e308]
SPECIAL_RATES = [0.0, -0.0, 1e-300, 10.0, -10.0, 10.000000000000002, -10.000000000000002,
                 9.999999999999998, 12.0, 1e300]


def sequence(rng: np.random.Generator, s: Scenario, sigma_eq: np.ndarray, n: int):
    """n measurements (sigma, omega) mixing closed-loop-like drift, random walks, jumps of
    any magnitude and special values; yields arrays of shape (n, 3)."""
    S = np.empty((n, 3))
    W = np.empty((n, 3))
    k = 0
    sig, w = np.zeros(3), rng.normal(size=3) * 0.01
    while k < n:
        seg = min(n - k, int(rng.integers(3, 40)))
        mode = rng.random()
        if mode < 0.35:  # smooth motion (a rigid rotation at rate w), MRP reported raw
            rate = rng.normal(size=3) * 10 ** rng.uniform(-4, 0.3)
            for j in range(seg):
                sig = sig + s.dT * (rot.kinematics(sig) @ rate) + rng.normal(size=3) * 1e-4
                if sig @ sig > 1.0 and rng.random() < 0.7:
                    sig = rot.shadow(sig)  # navigation switches ... or does not (30%)
                S[k + j], W[k + j] = sig, rate + rng.normal(size=3) * 1e-4
        elif mode < 0.55:  # random walk around the equilibrium
            base = rot.shortest(sigma_eq)
            for j in range(seg):
                sig = base + rng.normal(size=3) * 10 ** rng.uniform(-6, -1)
                w = w + rng.normal(size=3) * 1e-3
                S[k + j], W[k + j] = sig, np.clip(w, -12.0, 12.0)
        elif mode < 0.8:  # jumps: any magnitude, any rate up to 16 rad/s
            mag = 10.0 ** rng.uniform(-300, 300, seg)
            S[k:k + seg] = rng.normal(size=(seg, 3)) * mag[:, None]
            W[k:k + seg] = rng.normal(size=(seg, 3)) * (10.0 ** rng.uniform(-6, 1.2, seg))[:, None]
        else:  # special values
            for j in range(seg):
                c = rng.integers(0, 5)
                if c == 0:
                    S[k + j] = _unit(rng) * SPECIAL_SIGMA_NORMS[rng.integers(len(SPECIAL_SIGMA_NORMS))]
                elif c == 1:  # the equilibrium's aliases: same attitude, other coordinates
                    q = np.asarray(sigma_eq, dtype=float)
                    S[k + j] = [q, -q, rot.shadow(q) if q @ q > 0 else q][rng.integers(3)]
                elif c == 2:
                    S[k + j] = -rot.shortest(sigma_eq) * (1.0 + rng.uniform(-1e-9, 1e-9))
                else:
                    S[k + j] = rng.normal(size=3) * rng.choice([1e-3, 0.3, 1.0, 3.0])
                W[k + j] = [SPECIAL_RATES[i] * rng.choice([1.0, -1.0])
                            for i in rng.integers(0, len(SPECIAL_RATES), 3)]
                if rng.random() < 0.6:
                    W[k + j, rng.integers(3)] = rng.normal() * 0.05
        k += seg
    return S, W


def tension_stream(rng: np.random.Generator, s: Scenario, n: int):
    """A tension value (or None = unchanged) for each step: random, slack, zero, flipped..."""
    T = np.array(s.T, dtype=float)
    out = []
    for _ in range(n):
        r = rng.random()
        if r < 0.9:
            out.append(None)
            continue
        c = rng.integers(0, 8)
        if c == 0:
            T = _unit(rng) * _logu(rng, 1e-3, 1e4)
        elif c == 1:
            T = T * _logu(rng, 1e-8, 0.99) / max(np.linalg.norm(T), 1e-300)  # slack: same direction
        elif c == 2:
            T = -T  # sign flip
        elif c == 3:
            T = np.zeros(3)
        elif c == 4:
            T = T.copy()
            T[rng.integers(3)] *= -1.0
        elif c == 5:
            T = np.array(s.T, dtype=float)
        elif c == 6:
            T = T * (1.0 + rng.normal() * 0.1)  # magnitude noise
        else:
            T = _unit(rng) * rng.choice([1e-300, 0.999999, 1.0, 1.000001, 1e6])
        out.append(T.copy())
    return out


def _steps_for(N: int) -> int:
    return int(np.clip(6000 // (N * N + 20), 6, 260))


@pytest.mark.parametrize("quota", tiers(20_000, 120_000))
def test_python_api_long_random_sequences(quota: int) -> None:
    """Python API: random scenarios x long stateful sequences with tension changes."""
    rng = np.random.default_rng(20240601 + quota)
    steps = n_scen = 0
    while steps < quota:
        s = random_scenario(rng)
        pair = make_pair(s)
        if pair is None:
            continue
        py, _ = pair
        n_scen += 1
        k = Contract(s, "python")
        n = _steps_for(s.N)
        steps += n
        S, W = sequence(rng, s, py.sigma_eq, n)
        tensions = tension_stream(rng, s, n)
        for i in range(n):
            if rng.random() < 0.01:
                u_prev = rng.normal(size=4) * rng.choice([0.1, 10.0, 1e6])
                py.reset(u_prev)
                k.reset(u_prev)
            if rng.random() < 0.1:  # feedback and prepare called separately
                u, info = py.feedback(S[i], W[i], tension=tensions[i])
                py.prepare()
            else:
                u, info = py.step(S[i], W[i], tension=tensions[i])
            k.check(S[i], W[i], u, info.status)
            check_info(info, info.status, _valid_rate(W[i]))
    print(f"\nPython API: {steps} step() calls over {n_scen} random scenarios")


@pytest.mark.parametrize("quota", tiers(20_000, 100_000))
def test_c_api_long_random_sequences_match_python(quota: int) -> None:
    """C API: the same kind of sequences (no tension: CApiController has step only), with the
    Python binding on the same inputs as a twin that must agree exactly."""
    rng = np.random.default_rng(777 + quota)
    steps = n_scen = 0
    while steps < quota:
        s = random_scenario(rng)
        pair = make_pair(s)
        if pair is None:
            continue
        py, c = pair
        n_scen += 1
        kc, kp = Contract(s, "c_api"), Contract(s, "python")
        n = _steps_for(s.N)
        steps += n
        S, W = sequence(rng, s, py.sigma_eq, n)
        for i in range(n):
            u_c, st_c = c.step(S[i], W[i])
            kc.check(S[i], W[i], u_c, st_c)
            u_p, info = py.step(S[i], W[i])
            kp.check(S[i], W[i], u_p, info.status)
            if not (np.array_equal(u_c, u_p) and st_c == info.status):
                raise AssertionError(f"C API and Python binding differ at step {i}: {u_c} ({st_c}) vs "
                                     f"{u_p} ({info.status}); scenario {s.to_dict()}")
    print(f"\nC API: {steps} step() calls over {n_scen} random scenarios "
          f"(+ as many Python twin steps), no mismatch")


def test_paper_scenario_closed_loop_with_disturbances() -> None:
    """The paper scenario in closed loop on the controller's own model (fast), with sensor
    noise, both MRP coordinates, rate spikes and tension steps, flips and slack intervals."""
    s = Scenario.paper()
    rng = np.random.default_rng(5)
    for run in range(6):
        py = Controller(s)
        k = Contract(s, "python")
        sig_true = _unit(rng) * rng.uniform(0.0, 1.0)
        w_true = rng.normal(size=3) * 0.1
        T = np.array(s.T, dtype=float)
        for i in range(1500):
            if i % 300 == 150:
                T = [-T, T * 1e-3, np.zeros(3), np.array(s.T, dtype=float), _unit(rng) * 75.0][rng.integers(5)]
            sig = sig_true + rng.normal(size=3) * 1e-5
            if rng.random() < 0.5 and sig @ sig > 1e-12:
                sig = rot.shadow(sig)
            w = w_true + rng.normal(size=3) * 1e-5
            if rng.random() < 0.01:
                w = w + rng.choice([-1.0, 1.0]) * 20.0  # a rate spike: invalid
            u, info = py.step(sig, w, tension=T)
            k.check(sig, w, u, info.status)
            seq = rot.shortest(py.sigma_eq)
            x = np.concatenate([rot.shortest(rot.relative(rot.shortest(sig_true), seq)), w_true])
            Tp = T if np.linalg.norm(T) > 0 else np.array(s.T) * 1e-12
            x = np.array(_core.step(x, u, param_vector(s, T=np.asarray(Tp, dtype=float), sigma_eq=seq)))
            assert np.all(np.isfinite(x))
            sig_true, w_true = rot.shortest(rot.compose(rot.shortest(x[:3]), seq)), x[3:]


# --- hypothesis: stateful machines ------------------------------------------------------------

ANY = st.floats(allow_nan=False, allow_infinity=False)
SMALL = st.floats(-2.0, 2.0, allow_nan=False)
RATE = st.one_of(st.floats(-0.3, 0.3), st.floats(-10.0, 10.0), st.floats(-16.0, 16.0),
                 st.sampled_from(SPECIAL_RATES + [-x for x in SPECIAL_RATES]), ANY)


def _vec(elems):
    return st.tuples(elems, elems, elems).map(lambda t: np.array(t, dtype=float))


@st.composite
def unit_ish(draw):
    v = draw(_vec(st.floats(-1.0, 1.0)))
    n = float(np.linalg.norm(v))
    assume(n > 1e-3)
    return v / n * draw(st.sampled_from([1.0, 1.0 - 1e-12, 1.0 + 1e-12, 1.0 - 1e-15, 1.0 + 1e-9]))


SIGMA = st.one_of(_vec(ANY), _vec(SMALL), unit_ish(), _vec(st.floats(-1e9, 1e9)))
OMEGA = _vec(RATE)
TENSION = st.one_of(
    st.none(), _vec(st.floats(-1e4, 1e4)), _vec(st.floats(-1.0, 1.0)),
    st.sampled_from([np.zeros(3), np.array([0.0, -75.0, 0.0]), np.array([0.0, 75.0, 0.0]),
                     np.array([0.0, 1e-300, 0.0]), np.array([75.0, 0.0, 0.0])]),
    _vec(ANY))
SCENARIO_SEED = st.one_of(st.just(-1), st.integers(0, 2**32 - 1))  # -1 = the paper scenario


def _scenario(seed: int) -> Scenario:
    return Scenario.paper() if seed < 0 else random_scenario(np.random.default_rng(seed), n_max=12)


class ControllerMachine(RuleBasedStateMachine):
    """One scenario, the Python and the C API controllers side by side, arbitrary calls."""

    def __init__(self) -> None:
        super().__init__()
        self.py = None

    @initialize(seed=SCENARIO_SEED)
    def setup(self, seed: int) -> None:
        self.s = _scenario(seed)
        note(f"scenario seed {seed}")
        pair = make_pair(self.s)
        assume(pair is not None)
        self.py, self.c = pair
        self.kp, self.kc = Contract(self.s, "python"), Contract(self.s, "c_api")
        self.in_sync = True  # C API and Python twin got the same inputs so far

    @precondition(lambda self: self.py is not None)
    @rule(sigma=SIGMA, omega=OMEGA)
    def step_both(self, sigma, omega) -> None:
        u_p, info = self.py.step(sigma, omega)
        self.kp.check(sigma, omega, u_p, info.status)
        check_info(info, info.status, _valid_rate(omega))
        u_c, st_c = self.c.step(sigma, omega)
        self.kc.check(sigma, omega, u_c, st_c)
        if self.in_sync:
            assert np.array_equal(u_p, u_c) and st_c == info.status, (u_p, u_c, st_c, info.status)

    @precondition(lambda self: self.py is not None)
    @rule(sigma=SIGMA, omega=OMEGA, tension=TENSION)
    def step_python_with_tension(self, sigma, omega, tension) -> None:
        self.in_sync = False  # only the Python controller steps here
        u, info = self.py.step(sigma, omega, tension=tension)
        self.kp.check(sigma, omega, u, info.status)

    @precondition(lambda self: self.py is not None)
    @rule(which=st.sampled_from(["eq", "neg", "shadow", "neg_shortest"]),
          eps=st.floats(-1e-9, 1e-9), omega=OMEGA)
    def step_at_an_alias_of_the_equilibrium(self, which, eps, omega) -> None:
        q = np.asarray(self.py.sigma_eq, dtype=float)
        qs = rot.shortest(q)
        sigma = {"eq": q, "neg": -q, "shadow": rot.shadow(q) if q @ q > 0 else q,
                 "neg_shortest": -qs}[which] * (1.0 + eps)
        u, info = self.py.step(sigma, omega)
        self.kp.check(sigma, omega, u, info.status)
        u_c, st_c = self.c.step(sigma, omega)
        self.kc.check(sigma, omega, u_c, st_c)
        if self.in_sync:
            assert np.array_equal(u, u_c) and st_c == info.status

    @precondition(lambda self: self.py is not None)
    @rule(arg=st.sampled_from(["sigma", "omega", "tension"]), bad=st.sampled_from([math.nan, math.inf, -math.inf]),
          i=st.integers(0, 2))
    def python_rejects_non_finite(self, arg, bad, i) -> None:
        v = {"sigma": np.zeros(3), "omega": np.zeros(3), "tension": np.array(self.s.T, dtype=float)}
        v[arg][i] = bad
        with pytest.raises(ValueError, match=rf"^{arg} must be finite"):
            self.py.step(v["sigma"], v["omega"], tension=v["tension"])

    @precondition(lambda self: self.py is not None)
    @rule(sigma=_vec(SMALL), bad=st.sampled_from([math.nan, math.inf, -math.inf]), i=st.integers(0, 5))
    def c_api_bad_measurement(self, sigma, bad, i) -> None:
        s, w = sigma.copy(), np.zeros(3)
        (s if i < 3 else w)[i % 3] = bad
        u, st_c = self.c.step(s, w)
        COUNT["c_api"] += 1
        assert st_c == 4
        safe = np.minimum(np.maximum([self.kc.dl_prev, 0.0, 0.0, 0.0], self.kc.lo), self.kc.hi)
        assert np.array_equal(u, safe)
        self.kc.dl_prev = float(u[0])
        self.in_sync = False

    @precondition(lambda self: self.py is not None)
    @rule(u_prev=_vec(st.floats(-1e3, 1e3)), tail=st.floats(-1e3, 1e3))
    def python_reset(self, u_prev, tail) -> None:
        up = np.append(u_prev, tail)
        self.py.reset(up)
        self.kp.reset(up)
        self.in_sync = False

    @invariant()
    def plan_in_bounds(self) -> None:
        if self.py is not None:
            P = self.py.plan()
            assert np.all(np.isfinite(P))
            assert np.all(self.kp.lo <= P) and np.all(P <= self.kp.hi)


@pytest.mark.parametrize("examples", tiers(80, 400))
def test_hypothesis_state_machine(examples: int) -> None:
    run_state_machine_as_test(
        ControllerMachine, settings=settings(max_examples=examples, stateful_step_count=50, **PROFILE))


def _long_lived(cache: dict, seed: int):
    if seed not in cache:
        s = Scenario.paper() if seed == 0 else random_scenario(np.random.default_rng(1000 + seed), n_max=10)
        pair = make_pair(s)
        while pair is None:
            s = dataclasses.replace(s, terminal_riccati=False)
            pair = make_pair(s)
        cache[seed] = (*pair, Contract(s, "python"), Contract(s, "c_api"))
    return cache[seed]


@pytest.mark.parametrize("examples", tiers(1500, 5000))
def test_hypothesis_single_steps_on_long_lived_controllers(examples: int) -> None:
    """Hypothesis-drawn inputs on 16 long-lived controllers (state carries over between
    examples, so these are interleaved sequences too)."""
    controllers: dict = {}  # this test's own: seed -> (python, C API, their contracts)

    @settings(max_examples=examples, **PROFILE)
    @given(sigma=SIGMA, omega=OMEGA, tension=TENSION, seed=st.integers(0, 15))
    def one_step(sigma, omega, tension, seed) -> None:
        py, c, kp, kc = _long_lived(controllers, seed)
        u, info = py.step(sigma, omega, tension=tension)
        kp.check(sigma, omega, u, info.status)
        u_c, st_c = c.step(sigma, omega)
        kc.check(sigma, omega, u_c, st_c)

    one_step()


# --- the error state (the measurement path) ----------------------------------------------------

def _attitude_error(a: np.ndarray, b: np.ndarray) -> float:
    """Angle [rad] of the rotation between the attitudes of MRPs a and b."""
    R = rot.dcm(a) @ rot.dcm(b).T
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


@pytest.mark.parametrize("examples", tiers(1000, 4000))
def test_error_state_is_the_relative_attitude(examples: int) -> None:
    """error_state's sigma_e is the attitude of sigma relative to sigma_eq, |sigma_e| <= 1,
    for equilibria away from the 180 deg boundary (the boundary is the test below)."""

    @settings(max_examples=examples, **PROFILE)
    @given(sigma=st.one_of(_vec(st.floats(-1e6, 1e6)), unit_ish(), _vec(SMALL)),
           sigma_eq=_vec(st.floats(-0.9, 0.9)).filter(lambda v: v @ v <= 0.81))
    def one(sigma, sigma_eq) -> None:
        ctrl = Controller(with_equilibrium(Scenario.paper(), sigma_eq))
        x = ctrl.error_state(sigma, np.zeros(3))
        assert np.all(np.isfinite(x))
        se = x[:3]
        assert se @ se <= 1.0 + 1e-12
        assert _attitude_error(rot.compose(se, sigma_eq), rot.shortest(sigma)) <= 1e-7

    one()


# --- bugs found by this suite, fixed: their regression tests -------------------------------------

def test_error_state_finite_and_right_next_to_a_180_degree_equilibrium() -> None:
    rng = np.random.default_rng(0)
    worst, bad = 0.0, 0
    for i in range(400):
        v = _unit(rng)
        seq = v * (1.0 if i % 2 else 1.0 - 10 ** rng.uniform(-16, -6))
        ctrl = Controller(with_equilibrium(Scenario.paper(), seq))
        sig = -seq * (1.0 - 10 ** rng.uniform(-16, -6)) + rng.normal(size=3) * 10 ** rng.uniform(-17, -8)
        x = ctrl.error_state(sig, np.zeros(3))
        if not np.all(np.isfinite(x)):
            bad += 1
            continue
        worst = max(worst, _attitude_error(rot.compose(x[:3], seq), sig))
    assert bad == 0 and worst < 1e-6, f"{bad}/400 non-finite, worst attitude error {worst:.3g} rad"


def test_step_at_the_negative_alias_of_a_180_degree_equilibrium() -> None:
    ctrl = Controller(with_equilibrium(Scenario.paper(), np.array([0.0, 0.0, 1.0])))
    for _ in range(3):
        u, info = ctrl.step(np.array([0.0, 0.0, -1.0]), np.zeros(3))
        assert info.status == 0 and np.all(np.isfinite(info.x)), info


def _residual_cos(s: Scenario, sigma_eq, T) -> float:
    """cos of the angle between the lever arm and the tether direction in body axes at
    sigma_eq: +1 on the stable branch of Eq. 3, -1 on the unstable one."""
    arm = lever_arm(s.C, s.alpha, s.beta, s.l0)
    v = rot.dcm(sigma_eq) @ np.asarray(T, dtype=float)
    return float(arm @ v / np.linalg.norm(arm) / np.linalg.norm(v))


def test_tension_sign_flip_moves_the_equilibrium() -> None:
    s = Scenario.paper()
    ctrl = Controller(s)
    ctrl.step(np.zeros(3), np.zeros(3), tension=-s.T)
    assert _residual_cos(s, ctrl.sigma_eq, -s.T) > 0.999


@pytest.mark.parametrize("slack", [[0.5, 0.0, 0.0], [0.0, 0.0, 0.0], [1e-300, 0.0, 0.0]],
                         ids=["slack_same_direction", "zero", "tiny"])
def test_tension_after_slack_moves_the_equilibrium(slack) -> None:
    s = Scenario.paper()
    ctrl = Controller(s)
    ctrl.step(np.zeros(3), np.zeros(3), tension=slack)
    T = np.array([75.0, 0.0, 0.0])
    ctrl.step(np.zeros(3), np.zeros(3), tension=T)
    assert _residual_cos(s, ctrl.sigma_eq, T) > 0.999


# A scenario from the property run (random_scenario, seed 2, case 41) and two measurements:
# the first makes the prediction over the horizon overflow (fast spin-up of a small inertia);
# the second is benign (a fresh controller gives status 0 on it).
_B4 = dict(
    J=[[6663.247733215396, -8686.910292444656, -10167.098315092488],
       [-8686.910292444656, 11442.596833303354, 13297.73638856212],
       [-10167.098315092488, 13297.73638856212, 15582.171992627746]],
    C=[-4.405529259269167, -2.7173782211597954, -4.622933608420258], alpha=-1.288872250286924,
    beta=1.2792598908597768, l0=7.43662186893634,
    T=[0.08157510830555127, 0.008676167282185692, 0.0021943119553836437], dl_max=0.0012971406467043093,
    tau_min=[-5.05788354585308, -5.467714189408478, -0.04776044428133442],
    tau_max=[4.88511633205788, 3.8688831363745186, 0.14575920851434626], dT=0.03354075569801103,
    m=5, N=25, Q=np.diag([52.33268764690603, 0.011929814985033595, 5567.231684926695, 33.67992110689897,
                          0.0, 23.404206578446804]),
    R_l=648.7846025748937, R_tau=np.diag([0.00016680041750016572, 0.009477398869032634, 0.0009969730149485246]),
    sigma_eq=None, S_l=0.0, S_tau=np.diag([0.008075469884607353, 0.20378122368142507, 0.7580033664227805]),
    terminal_weight=80.93094897509243, terminal_soft=344.57712568026153, terminal_riccati=False,
    stage_from_one=True, dl_rate_max=0.057910769068383466)
_B4_M1 = ([-66.87800803189977, 58.39010047001705, -93.17300442628941],
          [-0.6488058529899638, -1.243674671777194, -1.1427813971220053])
_B4_M2 = ([-0.0038534733798302164, -0.00086023992132586, -0.0007029345891612511],
          [0.012589587568161132, 0.06205168698955589, 0.2252994966053701])


def test_feedback_relinearises_after_a_non_finite_prediction() -> None:
    """As drawn, B4's J (principal moments 21, 60, 33607 kg m^2) is no rigid body's, and its
    spin-up, faster than any rate, overflowed the prediction at M1. Create now refuses it. With
    the nearest body's J, M2 after M1 is status 0, as on a fresh controller."""
    with pytest.raises(ValueError, match=r"^Scenario\.J is not a rigid body's inertia"):
        dataclasses.replace(Scenario.paper(), **_B4)
    s = dataclasses.replace(Scenario.paper(), **{**_B4, "J": nearest_body(_B4["J"])})
    fresh = Controller(s)
    assert fresh.step(*_B4_M2)[1].status == 0
    ctrl = Controller(s)
    ctrl.step(*_B4_M1)
    u, info = ctrl.step(*_B4_M2)
    assert info.status == 0, info


def test_b4_today_fails_safe() -> None:
    """B4's measurements on its body's J: every output finite and in bounds."""
    s = dataclasses.replace(Scenario.paper(), **{**_B4, "J": nearest_body(_B4["J"])})
    ctrl = Controller(s)
    k = Contract(s, "python")
    for m in (_B4_M1, _B4_M2, _B4_M2, _B4_M2):
        u, info = ctrl.step(*m)
        k.check(m[0], m[1], u, info.status)


# random_scenario(np.random.default_rng(20240601)), draw 99: a DARE that scipy solves
# (closed-loop spectral radius 0.73) but the controller's fixed-point iteration rejects.
_B6 = dict(
    J=[[4065.8897859250933, -3721.4520061102794, -10025.458393924402],
       [-3721.4520061102794, 3511.2051462511727, 9352.538895482428],
       [-10025.458393924402, 9352.538895482428, 25395.305155024296]],
    C=[2.922063700917131, -3.6170448475986214, 0.9944930027618692], alpha=-0.17257863005573437,
    beta=-0.8936409836525406, l0=0.7413649247585826, T=[-436.4229757287958, 2026.7273635709535, -3358.880650328623],
    dl_max=0.048459516041690236, tau_min=[-0.061497793544363334, -71.25632410157048, -97.66331759765825],
    tau_max=[0.031245008949217303, 48.845021653083585, 62.26693526462899], dT=0.8189698850490662, m=8, N=3,
    Q=np.diag([5471.376497134085, 4217.79089188648, 0.06221096142764107, 0.06793667144633489,
               257.81726014984804, 6949.62744836838]),
    R_l=67.43938795017486, R_tau=np.diag([0.3242750452608678, 0.012177492517003478, 0.0005581261489858175]),
    sigma_eq=[0.801340731740071, 0.45188947151189957, -0.39198078676254483], terminal_riccati=True)


def test_terminal_riccati_accepts_a_solvable_dare() -> None:
    """The case's DARE is solved at its equilibrium. Its J is no rigid body's (refused); with the
    nearest body's, its dT (0.82 s) aliases its fastest swing (0.36 s period) and is refused at
    create; at dT = 0.15 s it builds. Its drawn sigma_eq
    is not an equilibrium of this T (it was drawn before parameters had to hold one): the
    validator, in C++, refuses it by its residual torque."""
    with pytest.raises(ValueError, match=r"^Scenario\.J is not a rigid body's inertia"):
        dataclasses.replace(Scenario.paper(), **{**_B6, "sigma_eq": None})
    b6 = {**_B6, "J": nearest_body(_B6["J"]), "sigma_eq": None}  # as drawn, J is no body's
    with pytest.raises(ValueError, match=r"^Scenario\.dT = 0\.8189698850490662 s is too long .* dT <= 0\.1\d* s$"):
        dataclasses.replace(Scenario.paper(), **b6)
    s = dataclasses.replace(Scenario.paper(), **{**b6, "dT": 0.15})
    _core.Controller(to_params(s))
    with pytest.raises(ValueError, match=r"sigma_eq .* is not an equilibrium .* residual tension torque"):
        _core.Controller(to_params(s, sigma_eq=np.array(_B6["sigma_eq"])))


# --- the report ----------------------------------------------------------------------------------

@pytest.fixture(scope="module", autouse=True)
def _report(request):
    """Prints how many step() calls the module made and their statuses (no assertion)."""
    t0 = time.perf_counter()
    yield
    total = COUNT["python"] + COUNT["c_api"]
    lines = [
        f"test_properties: {total} step()/feedback() calls in {time.perf_counter() - t0:.1f} s "
        f"(Python API {COUNT['python']}, C API {COUNT['c_api']})",
        "  statuses: " + ", ".join(f"{api} {st}: {n}" for (api, st), n in sorted(STATUS.items())),
    ]
    for k, v in sorted(COUNT.items()):
        if k.startswith("rejected"):
            lines.append(f"  {k}: {v}")
    for k, v in ODD.items():
        lines.append(f"  {k}: {v}")
    tr = request.config.pluginmanager.get_plugin("terminalreporter")
    for line in lines:
        (tr.write_line if tr else print)(line)
