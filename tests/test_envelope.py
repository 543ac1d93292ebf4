"""The validated envelope: every parameter set is refused at create with a message, or works.

Random parameter sets, drawn from the extremes (inertias of 1e-12 to 1e12 kg m^2, tensions of
1e-3 to 1e10 N, samples of 1 ms to 100 s, lever arms of mm to Mm, weights over twelve decades)
down to the ordinary. Each set is either refused by tsr_rt::validate (through tsr_rt_create,
the one validator) with a message, or it must run a closed loop from a perturbed equilibrium
with every output finite and within the bounds and status 0 on at least 99 % of the steps whose
measurement is valid, return status 0 on five fresh measurements at fast valid rates (0.3-0.99
max_measured_rate, which the loop itself never visits), and recover after chaotic input: after
NaN and huge measurements, zero and reversed tensions, reset() and the original tension, every
step of a fresh loop from the equilibrium is status 0 again. Inertias are mostly a body's
(principal moments from second moments of a mass, in a random frame); one in ten draws three
independent moments, which create refuses when they break the triangle inequality.

Steps whose measurement is invalid (|omega| above max_measured_rate) are the contract working,
not a failure: a closed loop can diverge, since Eq. 9 with arbitrary weights and no terminal
ingredient has no stability guarantee (set #675 of the CI draw, where one sample of full
control moves the rate by 8.4 of the valid 10 rad/s, leaves it after 4 samples on either QP
path, and with max_sqp_iter = 10 after 7). Such sets are counted and
printed ("diverged", and how many within ten samples); their valid steps meet the same 99 %
rule. An earlier version also failed a set that diverged within ten samples, so that a short
loop could not pass unchecked; the fast-rate probe now checks every accepted set away from
its loop.

The plant is the controller's own discrete model (_core.step), so a failure is the
controller's, not a model mismatch. The default tier runs a small draw; the campaign tier
1000 x TSR_RT_CAMPAIGN_SIZE sets, and prints the refusal reasons by kind.
"""

from __future__ import annotations

import collections
import concurrent.futures
import dataclasses
import functools
import multiprocessing
import os
import re

import numpy as np
import pytest

from tsr_rt import _core, _testing, rotations
from tsr_rt.core_params import core
from bodies import moments_of, nearest_body
from tether_reference import lever_arm
from tiers import tiers

_NOT_FINITE = re.compile(r"(?i)(?<!or )(?<![a-z+-])[-+]?(nan|inf)(?![a-z])")
STEPS = 120        # closed-loop samples per accepted set
RECOVERY = 30      # samples after the chaos, all of which must be status 0
MIN_OK = 0.99      # fraction of status-0 steps an accepted set must reach


def _log(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(10.0 ** rng.uniform(np.log10(lo), np.log10(hi)))


def draw(rng: np.random.Generator) -> dict:
    """One parameter set as tsr_rt_params fields (row-major lists); extremes in some fields,
    the paper's values in the others, with ~1/3 of the sets wholly ordinary."""
    wild = rng.random() < 0.67
    f: dict = {}
    if wild or rng.random() < 0.5:
        scale = _log(rng, 1e-12, 1e12) if wild else _log(rng, 10.0, 1e5)
        d = np.array([scale * _log(rng, 0.3, 3.0) for _ in range(3)])
        if rng.random() < 0.9:  # a body's: principal moments from second moments of its mass
            d = moments_of(d)
        # else three independent moments: about half break the triangle inequality (refused)
        q = rng.normal(size=4)
        R = rotations.dcm(q[1:] / (abs(q[0]) + np.linalg.norm(q)))  # a random body frame
        J = R @ np.diag(d) @ R.T
        f["J"] = (0.5 * (J + J.T)).ravel().tolist()
    if rng.random() < 0.5:
        scale = _log(rng, 1e-3, 1e6) if wild else _log(rng, 0.5, 5.0)
        f["C"] = (rng.uniform(-1, 1, 3) * scale).tolist()
        f["l0"] = _log(rng, 1e-3, 1e6) if wild else _log(rng, 0.5, 5.0)
        f["alpha"], f["beta"] = float(rng.uniform(-np.pi, np.pi)), float(rng.uniform(-1.5, 1.5))
    if rng.random() < 0.5:
        t = rng.normal(size=3)
        f["T"] = (t / np.linalg.norm(t) * (_log(rng, 1e-3, 1e10) if wild else _log(rng, 5.0, 500.0))).tolist()
    if rng.random() < 0.5:
        f["dT"] = _log(rng, 1e-3, 100.0) if wild else _log(rng, 0.02, 0.5)
        f["m"] = int(rng.integers(1, 40)) if rng.random() < 0.8 else int(rng.integers(1, 1001))
    u = rng.random()
    f["N"] = int(rng.integers(1, 6)) if u < 0.7 else int(rng.integers(6, 21)) if u < 0.95 else 50
    if rng.random() < 0.5:
        lo, hi = (1e-8, 1e8) if wild else (1e-1, 1e5)
        f["Q"] = np.diag([_log(rng, lo, hi) for _ in range(6)]).ravel().tolist()
        f["R_l"] = _log(rng, lo, hi)
        f["R_tau"] = np.diag([_log(rng, lo * 1e-3, hi) for _ in range(3)]).ravel().tolist()
    if rng.random() < 0.4:
        f["dl_max"] = _log(rng, 1e-4, 1e3)
        hi = np.array([_log(rng, 1e-3, 1e4) for _ in range(3)])
        f["tau_max"], f["tau_min"] = hi.tolist(), (-hi * rng.uniform(0.0, 1.5, 3)).tolist()
    if rng.random() < 0.3:
        f["S_l"] = _log(rng, 1e-3, 1e4)
        f["S_tau"] = (np.eye(3) * _log(rng, 1e-4, 10.0)).ravel().tolist()
    if rng.random() < 0.2:
        f["terminal_riccati"] = 1
    if rng.random() < 0.2:
        f["terminal_weight"] = _log(rng, 0.1, 100.0)
    if rng.random() < 0.2:
        f["stage_from_one"] = 1
    if rng.random() < 0.3:
        f["dl_rate_max"] = _log(rng, 1e-4, 10.0)
    return f


def _params(fields: dict) -> "_core.Params":
    p = _core.Params()
    for k, v in fields.items():
        shape = np.asarray(getattr(p, k)).shape
        setattr(p, k, np.reshape(np.asarray(v, dtype=float), shape) if shape else v)
    return p


def _set_equilibrium(p: "_core.Params") -> None:
    """p.sigma_eq: the computed equilibrium of p's geometry and tension (ValueError if none)."""
    arm = lever_arm(p.C, p.alpha, p.beta, p.l0)
    p.sigma_eq = np.array(_core.equilibrium(arm, np.asarray(p.T), np.zeros(3), 0.0))


def _with_equilibrium(fields: dict) -> "_core.Params":
    p = _params(fields)
    _set_equilibrium(p)
    return p


def _in(mod, p: "_core.Params"):
    """p as the Params of the core module mod (_core itself, or _core_f32's float ones)."""
    if mod is _core:
        return p
    q = mod.Params()
    for name in _core.PARAM_FIELDS:
        setattr(q, name, getattr(p, name))
    mod.hold_box(q, np.concatenate([[p.dl_min], p.tau_min]), np.concatenate([[p.dl_max], p.tau_max]), p.dl_rate_max)
    return q


def _kind(code: str, message: str) -> str:
    """The validator's refusal kind (code), then its message without the numbers."""
    return f"{code:<11}  " + re.sub(r"-?\d[\d.e+-]*", "#", message)[:90]


class Run:
    """One accepted set in closed loop on the controller's own model (in double: a float
    controller, of the core module ``mod``, runs against it as against any plant)."""

    def __init__(self, p: "_core.Params", rng: np.random.Generator, mod=_core) -> None:
        self.p, self.rng = p, rng
        self.pvec = np.array(_core.pack_params(p))
        self.ctrl = mod.Controller(_in(mod, p))
        self.lo = np.concatenate([[0.0], np.asarray(p.tau_min)])
        self.hi = np.concatenate([[p.dl_max], np.asarray(p.tau_max)])

    def perturbation(self, direction: np.ndarray) -> np.ndarray:
        """The initial attitude error [MRP]: 0.03 direction (a normal draw), shorter when the
        free swing it starts would come near the valid measured rate. That swing's rate
        amplitude is its angle, 4 |sigma| for an MRP, times the fastest mode's frequency: it is
        kept to 0.1 max_measured_rate. (Set #5320 of seed 10016 was started at 0.0073 direction
        with |direction| = 2.5 and a 137-rad/s mode: its free swing alone reached 10.4 rad/s, past
        the 10 the controller accepts, and the set was counted as a failing controller.)"""
        _, A, _ = _core.step_jac(np.zeros(6), np.zeros(4), self.pvec)
        mu = np.linalg.eigvals(np.asarray(A))
        fastest = float(np.max(np.abs(np.log(mu.astype(complex))))) / self.p.dT
        length = float(np.linalg.norm(direction))
        cap = 0.1 * self.p.max_measured_rate / max(4.0 * fastest, 1e-300)
        return direction * (min(0.03 * length, cap) / max(length, 1e-300))

    def loop(self, steps: int, sigma_e0: np.ndarray) -> tuple[list[int], list[bool]]:
        """Statuses of a closed loop, and whether each step's measurement was valid."""
        x = np.concatenate([sigma_e0, np.zeros(3)])
        seq = np.asarray(self.ctrl.sigma_eq)
        statuses, valid = [], []
        self.qp_iterations = []  # each step's, for the tests that print them
        for _ in range(steps):
            if not (np.all(np.isfinite(x)) and np.linalg.norm(x[3:]) <= self.p.max_measured_rate):
                valid += [False] * (steps - len(valid))  # diverged: the rest is invalid too
                statuses += [4] * (steps - len(statuses))
                break
            sigma = rotations.shortest(rotations.compose(x[:3], seq))
            u, info = self.ctrl.step(sigma, x[3:])
            u = np.asarray(u)
            assert np.all(np.isfinite(u)) and np.all(u >= self.lo) and np.all(u <= self.hi), (u, info)
            statuses.append(int(info.status))
            self.qp_iterations.append(int(info.qp_iterations))
            valid.append(True)
            with np.errstate(all="ignore"):  # a diverging loop may overflow the model
                x = np.array(_core.step(x, u, self.pvec))
                x[:3] = rotations.shortest(x[:3])
        return statuses, valid

    def probe(self, n: int = 5) -> list[int]:
        """Statuses of n fresh steps (each after reset) on valid measurements far from the loop's:
        |omega| 0.3-0.99 max_measured_rate in a random direction, 0.1 rad-sized attitude errors.
        The contract covers every valid measurement; the loop from a small perturbation visits
        only slow ones (1e4 sets of seed 10016 before the substep rule counted the valid rate:
        149 of the 5601 accepted returned status 3 here, the prediction overflowing)."""
        seq = np.asarray(self.ctrl.sigma_eq)
        statuses = []
        for _ in range(n):
            w = self.rng.normal(size=3)
            w *= self.p.max_measured_rate * self.rng.uniform(0.3, 0.99) / np.linalg.norm(w)
            sigma = rotations.shortest(rotations.compose(0.1 * self.rng.normal(size=3), seq))
            self.ctrl.reset(np.zeros(4))
            _, info = self.ctrl.step(sigma, w)
            statuses.append(int(info.status))
        return statuses

    def chaos(self) -> None:
        T0 = np.asarray(self.p.T)
        for k in range(40):
            r = self.rng.random()
            if r < 0.3:
                self.ctrl.set_tension(T0 * self.rng.choice([0.0, -1.0, 1e-6, 1e6]))
            s = self.rng.normal(size=3) * 10.0 ** self.rng.uniform(-3, 300)
            w = self.rng.normal(size=3) * 10.0 ** self.rng.uniform(-3, 300)
            if r > 0.8:
                s[0] = np.nan
            try:
                self.ctrl.step(s, w)
            except ValueError:  # the Python binding refuses non-finite measurements
                pass

    def recover(self) -> list[int]:
        self.ctrl.set_tension(np.asarray(self.p.T))
        self.ctrl.reset(np.zeros(4))
        return self.loop(RECOVERY, np.zeros(3))[0]


def _one_set(seed: int, i: int, precision: str = "float64") -> tuple[str, tuple]:
    """Set i of the draw seeded `seed`, judged: ("refused", (kind, message)), or an accepted
    set's outcome ("ok", "dead", "fast", "unrecoverable"; with (diverged, diverged early)
    and, for a failure, (i, fields, statuses)). Its own generator, so any set reruns alone.
    precision: the controller's, which validates and runs the set."""
    mod = core(precision)
    rng = np.random.default_rng([seed, i])
    fields = draw(rng)
    p = _params(fields)
    # sigma_eq: the drawn geometry's equilibrium (a stale one is refused: tested elsewhere).
    try:
        _set_equilibrium(p)
    except ValueError:
        pass  # no equilibrium: the validator must refuse the set
    kind, message = mod.validate(_in(mod, p))
    if kind != mod.Refusal.NONE:
        try:
            mod.Controller(_in(mod, p))
        except ValueError as e:  # the controller refuses it with the same message
            assert message[:40] in str(e), (i, message, str(e))
        else:
            raise AssertionError(f"set #{i}: validate refuses ({message}) but the controller is built")
        return "refused", (_kind(kind.name, message), message)
    try:
        run = Run(p, rng, mod)
    except ValueError as e:  # refused at construction, after validation: the DARE has no solution
        message = str(e).removeprefix("tsr_rt::Controller: ")
        return "refused", (_kind("(build)", message), message)
    st, valid = run.loop(STEPS, run.perturbation(rng.normal(size=3)))
    st, valid = np.array(st), np.array(valid)
    diverged = (not valid.all(), not valid[:10].all())
    if np.mean(st[valid] == 0) < MIN_OK:
        return "dead", (diverged, (i, fields, collections.Counter(st.tolist())))
    fast = run.probe()
    if any(s != 0 for s in fast):
        return "fast", (diverged, (i, fields, collections.Counter(fast)))
    run.chaos()
    rec = run.recover()
    if any(s != 0 for s in rec):
        return "unrecoverable", (diverged, (i, fields, collections.Counter(rec)))
    return "ok", (diverged, None)


def campaign(n_sets: int, seed: int, precision: str = "float64") -> dict:
    """The judged sets 0..n_sets-1 of the draw `seed`, in counts; the sets run on every core
    (each is independent of the others), in order of i in the lists."""
    out = {"sets": n_sets, "refused": 0, "accepted": 0, "diverged": 0, "diverged_early": 0, "dead": [], "fast": [],
           "unrecoverable": [], "kinds": collections.Counter(), "messages": []}
    workers = min(os.cpu_count() or 1, 4)
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
        judged = list(pool.map(functools.partial(_one_set, seed, precision=precision), range(n_sets), chunksize=8))
    for outcome, payload in judged:
        if outcome == "refused":
            out["refused"] += 1
            out["kinds"][payload[0]] += 1
            out["messages"].append(payload[1])
            continue
        out["accepted"] += 1
        (diverged, early), failure = payload
        out["diverged"] += int(diverged)
        out["diverged_early"] += int(early)
        if outcome != "ok":
            out[outcome].append(failure)
    return out


def _report(r: dict) -> str:
    lines = [f"{r['sets']} sets: {r['refused']} refused at create, {r['accepted']} accepted "
             f"({r['diverged']} of them diverged, an unstable tuning, {r['diverged_early']} within ten samples); "
             f"{len(r['dead'])} accepted but "
             f"failing, {len(r['fast'])} failing at fast valid rates, {len(r['unrecoverable'])} unrecoverable",
             "refusals by kind:"]
    lines += [f"  {n:5d}  {k}" for k, n in r["kinds"].most_common()]
    for name in ("dead", "fast", "unrecoverable"):
        for i, fields, counts in r[name][:20]:
            lines.append(f"{name} #{i}: statuses {dict(counts)} fields {fields}")
    return "\n".join(lines)


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("n_sets", tiers(quick=80, campaign=1000))  # tiers() applies the size knob
def test_every_set_is_refused_with_a_message_or_works(n_sets, precision) -> None:
    # The float controller on the same draw: its controls within the doubles' bounds (Run.loop),
    # every accepted set recovering, no nan in a message. The rest of the contract (0 accepted
    # sets failing, in the loop or at fast valid rates) it does not meet yet: its QPs hit their
    # iteration limit (status 1) or fail (3) on sets of extreme scale, which its validator
    # does not refuse (issue 24). That is an expected failure, with the counts, until it holds.
    r = campaign(n_sets, seed=16 + n_sets, precision=precision)
    print(_report(r))
    assert r["accepted"] > 0.2 * n_sets and r["refused"] > 0.1 * n_sets  # both sides exercised
    assert not r["unrecoverable"], _report(r)
    # Every drawn field is finite, so a nan or inf in a message is a computed quantity that
    # overflowed: a refusal says what is not finite and why instead ("or +inf" is a rule's text).
    printed = [m for m in r["messages"] if _NOT_FINITE.search(m)]
    assert not printed, printed[:5]
    if precision == "float32" and (r["dead"] or r["fast"]):
        pytest.xfail(f"float32: {len(r['dead'])} accepted sets failing and {len(r['fast'])} failing at fast "
                     f"valid rates of {r['accepted']} accepted (issue 24)")
    assert not r["dead"], _report(r)
    assert not r["fast"], _report(r)


# --- the findings of the adversarial review, one plain regression each --------------------------

def _paper_with(**kw):
    from tsr_rt import Scenario

    return dataclasses.replace(Scenario.paper(), sigma_eq=None, **kw)


@pytest.mark.parametrize("change, message", [
    ({"J": np.diag([1500.0, 2000.0, 3000.0]) * 1e-6}, r"^Scenario\.dT = 0\.1 s is too long .* dT <= 0\.00\d+ s$"),
    ({"J": np.diag([1500.0, 2000.0, 3000.0]) * 1e-6, "m": 20}, r"^Scenario\.dT = 0\.1 s is too long"),
    ({"T": [0.0, 1e9, 0.0]}, r"^Scenario\.dT = 0\.1 s is too long for this inertia and tension"),
    ({"l0": 1e9}, r"^Scenario\.dT = 0\.1 s is too long"),
    ({"dT": 1e3}, r"^Scenario\.dT = 1000 s is too long"),
    ({"J": np.eye(3) * 1e-110}, r"^Scenario\.dT = 0\.1 s is too long"),
    # A substep of 8 s is past RK4's limit for the swing alone: no max_measured_rate is offered.
    ({"dT": 8.0, "m": 1}, r"^Scenario\.m = 1 is too few RK4 substeps .*: m >= \d+ \(or a shorter dT\)$"),
    ({"dT": 8.0, "m": 1, "max_measured_rate": 1000.0},
     r"^Scenario\.m = 1 is too few RK4 substeps .*: m >= \d{4}, above MAX_SUBSTEPS \(or a shorter dT\)$"),
    ({"J": np.eye(3), "tau_max": [20.0] * 3, "tau_min": [-20.0] * 3},
     r"^Scenario: one sample of full control can change \|omega\| by .* more than max_measured_rate"),
], ids=["J*1e-6", "J*1e-6,m=20", "T=1e9", "l0=1e9", "dT=1e3", "J=1e-110", "dT=8,m=1", "dT=8,m=1,fast",
        "authority"])
def test_dead_on_arrival_sets_are_refused_with_a_message(change, message) -> None:
    """Each set the review found accepted but dead (every step status 3 with u = 0) is now
    refused at create, and the message names the quantity and the change it needs."""
    with pytest.raises(ValueError, match=message) as refused:
        _paper_with(**change)
    assert refused.value.kind == _core.Refusal.NUMERICAL


def _ode_jacobian(s, J: np.ndarray, x: np.ndarray) -> np.ndarray:
    """df/dx of the numpy reference model (tsr_rt.reference, written apart from the generated C)
    at x, u = 0, for scenario s with inertia J, by central differences."""
    from types import SimpleNamespace
    from tsr_rt import reference

    body = SimpleNamespace(J=J, C=np.asarray(s.C), alpha=s.alpha, beta=s.beta, l0=s.l0, T=np.asarray(s.T))
    seq = s.equilibrium_mrp()  # J does not move the equilibrium of a tension
    cols = []
    for e in np.eye(6) * 1e-6 * max(1.0, float(np.abs(x).max())):
        cols.append((reference.error_ode(x + e, np.zeros(4), body, seq) -
                     reference.error_ode(x - e, np.zeros(4), body, seq)) / (2.0 * e.max()))
    return np.column_stack(cols)


def test_a_rigid_body_moves_no_faster_than_its_rate_plus_the_tether_swing() -> None:
    """The premise of the substep rule, on the reference model with the paper's tether: at a
    rate |omega| = max_measured_rate, a body's linearisation has no eigenvalue above the
    equilibrium's fastest mode plus that rate, in any frame and for moments over four decades.
    Three moments that break the triangle inequality (refused at create) spin up faster."""
    from tsr_rt import Scenario

    s, rng = Scenario.paper(), np.random.default_rng(7)
    W = s.max_measured_rate

    def ratio(moments: np.ndarray) -> float:
        q = rng.normal(size=4)
        R = rotations.dcm(q[1:] / (abs(q[0]) + np.linalg.norm(q)))
        J = R @ np.diag(moments) @ R.T
        lam = np.abs(np.linalg.eigvals(_ode_jacobian(s, J, np.zeros(6)))).max()
        worst = 0.0
        for _ in range(4):
            w = rng.normal(size=3)
            x = np.concatenate([0.3 * rng.normal(size=3) / np.sqrt(3), W * w / np.linalg.norm(w)])
            worst = max(worst, np.abs(np.linalg.eigvals(_ode_jacobian(s, J, x))).max())
        return worst / (lam + W)

    bodies = []
    for _ in range(40):
        a = 10.0 ** rng.uniform(0.0, 4.0, 3)  # second moments of a mass distribution
        bodies.append(ratio(moments_of(a)))
    not_a_body = ratio(np.array([1000.0, 1000.0, 5000.0]))
    print(f"bodies: max ratio {max(bodies):.3f}; moments 1000, 1000, 5000: {not_a_body:.3f}")
    assert max(bodies) <= 1.0
    assert not_a_body > 1.2


def test_an_inertia_that_breaks_the_triangle_inequality_is_refused() -> None:
    """A flat plate (largest moment the sum of the other two) is a body and is accepted; a J
    whose largest principal moment passes that sum, in any frame, is refused as a field with
    its principal moments in the message (checked against numpy's)."""
    assert _core.validate(_params({"J": np.diag([1000.0, 2000.0, 3000.0]).ravel().tolist()}))[0] == \
        _core.Refusal.NONE
    R = rotations.dcm([0.2, -0.4, 0.1])
    for J in (np.diag([1000.0, 2000.0, 3000.01]), R @ np.diag([1500.0, 400.0, 2000.0]) @ R.T):
        J = 0.5 * (J + J.T)
        kind, message = _core.validate(_params({"J": J.ravel().tolist()}))
        assert kind == _core.Refusal.FIELD, message
        moments = [float(v) for v in re.findall(r"moments ([^ ]+), ([^ ]+), ([^ ]+) kg", message)[0]]
        np.testing.assert_allclose(moments, np.linalg.eigvalsh(J), rtol=1e-5)
        assert "triangle inequality" in message


def test_the_fastest_mode_in_the_refusal_is_numpys() -> None:
    """The validator's fastest mode at the equilibrium (its own spectral radius of the model's
    Jacobian) is the largest |eigenvalue| numpy finds on the reference model's Jacobian, to the
    4 digits the message prints, for bodies over four decades of moments in any frame and
    tethers over three decades of tension. dT = 1e3 s makes the sample rule refuse them all."""
    from tsr_rt import Scenario

    s, rng = Scenario.paper(), np.random.default_rng(11)
    for _ in range(25):
        q = rng.normal(size=4)
        R = rotations.dcm(q[1:] / (abs(q[0]) + np.linalg.norm(q)))
        J = R @ np.diag(moments_of(10.0 ** rng.uniform(0.0, 4.0, 3))) @ R.T
        J = 0.5 * (J + J.T)
        T = np.asarray(s.T) * 10.0 ** rng.uniform(-1.0, 2.0)
        ref = dataclasses.replace(s, T=T)
        lam = np.abs(np.linalg.eigvals(_ode_jacobian(ref, J, np.zeros(6)))).max()
        kind, message = _core.validate(_with_equilibrium({"J": J.ravel().tolist(), "T": T.tolist(), "dT": 1e3}))
        assert kind == _core.Refusal.NUMERICAL, message
        got = float(re.search(r"\|lambda\| = ([^ ]+) 1/s", message).group(1))
        assert got == pytest.approx(lam, rel=6e-4), message


def test_the_substep_rule_counts_the_valid_rate_and_its_remedies_work() -> None:
    """dT = 2 s with the paper's m = 5: at the valid rate 10 rad/s a substep of 0.4 s turns 4 rad,
    past RK4's stability interval. The m the message asks for is ceil(dT (|lambda| + W) / 2), with
    |lambda| from the reference model; that m is accepted and one fewer is not; the
    max_measured_rate it offers instead is accepted at m = 5."""
    from tsr_rt import Scenario
    from tsr_rt.schema import RK4_STEP_LIMIT

    s = Scenario.paper()
    lam = np.abs(np.linalg.eigvals(_ode_jacobian(s, np.asarray(s.J, dtype=float), np.zeros(6)))).max()
    fields = {"dT": 2.0, "m": 5}
    kind, message = _core.validate(_with_equilibrium(fields))
    assert kind == _core.Refusal.NUMERICAL
    need = int(re.search(r"m >= (\d+)", message).group(1))
    assert need == int(np.ceil(2.0 * (lam + s.max_measured_rate) / RK4_STEP_LIMIT))
    assert _core.validate(_with_equilibrium({**fields, "m": need}))[0] == _core.Refusal.NONE
    assert _core.validate(_with_equilibrium({**fields, "m": need - 1}))[0] == _core.Refusal.NUMERICAL
    rate = float(re.search(r"max_measured_rate <= ([^ ]+) rad/s", message).group(1))
    assert rate < s.max_measured_rate
    assert _core.validate(_with_equilibrium({**fields, "max_measured_rate": rate}))[0] == _core.Refusal.NONE


def test_huge_inertia_is_accepted_and_works() -> None:
    """The inverse of J no longer over- or underflows (the model inverts J / s, then / s):
    J = 1e110 I passes and steps with status 0 and a finite error state."""
    from tsr_rt import Controller

    ctrl = Controller(_paper_with(J=np.eye(3) * 1e110))
    for _ in range(5):
        _, info = ctrl.step(np.array([0.05, 0.0, 0.0]), np.zeros(3))
        assert info.status == 0 and np.all(np.isfinite(info.x))


def test_overflowing_tension_leaves_sigma_eq_finite_and_the_instance_recovers() -> None:
    """Finite tensions whose norm overflows still have a direction (taken scaled), a subnormal
    one is slack: sigma_eq stays finite and an equilibrium of the last taut direction, and the
    original tension and a reset bring back status-0 steps at an equilibrium of it."""
    from tsr_rt import Controller, Scenario
    from rotations import mrp_dcm

    s = Scenario.paper()
    arm = lever_arm(s.C, s.alpha, s.beta, s.l0)
    ctrl = Controller(s)
    for T in ([1e308, 1e308, 0.0], [-1.7e308, 1.7e308, 1.7e308], [1e-320, 0.0, 0.0]):
        _, info = ctrl.step(np.zeros(3), np.zeros(3), tension=T)
        assert np.all(np.isfinite(ctrl.sigma_eq)) and np.all(np.isfinite(info.x))
    d = np.array([-1.0, 1.0, 1.0]) / np.sqrt(3.0)  # the last taut direction
    np.testing.assert_allclose(np.cross(arm, mrp_dcm(ctrl.sigma_eq) @ d), 0.0, atol=1e-12)
    ctrl.reset()
    for _ in range(5):
        _, info = ctrl.step(np.zeros(3), np.zeros(3), tension=s.T)
        assert info.status == 0
    np.testing.assert_allclose(np.cross(arm, mrp_dcm(ctrl.sigma_eq) @ s.T), 0.0, atol=1e-9)


def test_the_equilibrium_after_a_loop_of_the_tension_is_turned_by_its_solid_angle() -> None:
    """The tension rule is path dependent, as stated in tension_tracker.hpp: each new direction
    moves sigma_eq by the smallest rotation, so a closed loop of the tension direction leaves
    it turned about the lever arm by the loop's solid angle (the holonomy of parallel
    transport): 2 pi (1 - cos 40 deg) = 84.25 deg for a 40-deg cone. Still an equilibrium."""
    from tsr_rt import Scenario
    from tsr_rt.equilibria import tension_tracker
    from rotations import mrp_dcm
    from tether_reference import cone_loop

    s = Scenario.recommended()
    tracker = tension_tracker(s)
    s0 = np.array(tracker.sigma_eq)
    T0 = np.asarray(s.T)
    cone = np.radians(40.0)
    for d in cone_loop(T0, 40.0, 200, 4000):
        tracker.update(75.0 * d)
    s1 = np.array(tracker.sigma_eq)
    R = mrp_dcm(s1) @ mrp_dcm(s0).T  # body(after) from body(before)
    turn = np.degrees(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    arm = lever_arm(s.C, s.alpha, s.beta, s.l0)
    off = np.arccos(np.clip(abs(axis @ arm) / np.linalg.norm(axis) / np.linalg.norm(arm), 0.0, 1.0))
    print(f"turned {turn:.3f} deg about an axis {np.degrees(off):.2e} deg off the lever arm")
    assert abs(turn - np.degrees(2 * np.pi * (1 - np.cos(cone)))) < 0.3
    assert abs(axis @ arm) / np.linalg.norm(axis) / np.linalg.norm(arm) > 1.0 - 1e-6
    np.testing.assert_allclose(np.cross(arm, mrp_dcm(s1) @ T0), 0.0, atol=1e-9 * np.linalg.norm(arm) * 75.0)


# Set #4532 of the 1e4-set campaign (seed 10016): weights over sixteen decades (Q from 1e-8 to
# 5e7, R_tau 1e-8), a 3e4-m lever arm, N = 16 (the stagewise path). From unit multipliers the
# interior point's Newton steps overshot the thrust box by ~1e3 and its step lengths collapsed
# to ~1e-3: every one of 120 steps stopped at the cap (status 1). The restart centred on the
# gradient's scale (StagewiseQp::initial_point) solves each QP.
_SET_4532 = {
    "J": [4.442756903341715, -0.5812139586940761, -0.3557230440262498, -0.5812139586940761, 4.591895949464143,
          -0.9973437478676392, -0.3557230440262498, -0.9973437478676392, 8.529521596344779],
    "C": [-17114.78530283024, -14232.814486098578, 16540.25427914435], "l0": 99.79263371609203,
    "alpha": -2.2757197080900036, "beta": -0.4789593332533273,
    "T": [0.014786724050988074, -0.1188066005731705, -0.04062619044452811], "dT": 0.01222074396199972, "m": 7,
    "N": 16, "Q": np.diag([72579.40072693194, 0.0003438449789690875, 0.0006686794445324917, 1.227577614978062e-07,
                           46033910.22474411, 1.1480723468551303e-08]).ravel().tolist(),
    "R_l": 1.2543886669096669,
    "R_tau": np.diag([3.598556918743064e-08, 1.1541352815857643e-08, 0.002298016189563592]).ravel().tolist(),
    "stage_from_one": 1, "dl_rate_max": 0.6822373816504275,
}


@pytest.mark.parametrize("qp_path", [1, 2], ids=["dense", "stagewise"])
def test_a_set_with_weights_over_sixteen_decades_works_on_both_paths(qp_path) -> None:
    p = _with_equilibrium({**_SET_4532, "qp_path": qp_path})
    assert _core.validate(p) == (_core.Refusal.NONE, "")
    run = Run(p, np.random.default_rng(0))
    st, valid = run.loop(STEPS, run.perturbation(np.random.default_rng(1).normal(size=3)))
    assert all(valid) and collections.Counter(st) == {0: STEPS}


# --- issue 16's accepted-but-failing sets of the 1e4 run (seed 10016) ----------------------------

# Set #5558: dT = 14.6 s, J ~ 1e5 kg m^2, thrust below 1 N m. The loop swings up to
# |omega| ~ 0.4 rad/s (a valid rate), a turn of 5.5 rad a sample: the prediction's substeps ran
# into the MRP singularity at 360 deg and overflowed, and 8 steps returned status 3 on finite,
# valid measurements before the (model) plant itself gave NaN. The model now continues each
# substep from the shadow set past |sigma|^2 = 3 (model.hpp).
_SET_5558 = {
    "J": [178911.59831585755, 16164.595633504772, -17579.58525958637, 16164.595633504772, 67392.78992338391,
          -3691.840390641895, -17579.58525958637, -3691.840390641895, 51190.41592135771],
    "dT": 14.562994482636658, "m": 21, "N": 17,
    "Q": np.diag([35675.86827982031, 911457.0885403479, 6.429091955230952e-07, 316.35154111430364,
                  935.8908988396117, 1.9466349482373313e-06]).ravel().tolist(),
    "R_l": 6.921215990582005e-07,
    "R_tau": np.diag([6.044608954192911e-08, 66132.21483654053, 61738.16851118327]).ravel().tolist(),
    "dl_max": 21.13099241306453,
    "tau_max": [0.006685482370615061, 0.525274049907355, 0.12975365524771013],
    "tau_min": [-0.0060163326524854625, -0.7323748795659905, -0.19235468519811988],
}


def test_a_set_that_turns_more_than_a_full_turn_a_sample_runs_without_numerical_failure() -> None:
    """As drawn, the set is no rigid body (180e3 > 67e3 + 51e3 kg m^2) and too few substeps for
    its valid rates: create refuses it for both, J first. With a body's J and the m that the
    substep message asks for, it turns 5.9 rad a sample and works."""
    kind, message = _core.validate(_with_equilibrium(_SET_5558))
    assert kind == _core.Refusal.FIELD and message.startswith("J is not a rigid body's inertia")
    kind, message = _core.validate(_with_equilibrium({**_SET_5558, "J": nearest_body(_SET_5558["J"])}))
    need = re.search(r"m >= (\d+)", message)
    assert kind == _core.Refusal.NUMERICAL and need, message
    p = _with_equilibrium({**_SET_5558, "J": nearest_body(_SET_5558["J"]), "m": int(need.group(1))})
    assert _core.validate(p) == (_core.Refusal.NONE, "")
    run = Run(p, np.random.default_rng(0))
    st, valid = run.loop(STEPS, run.perturbation(np.array([-1.292846214808013, -1.438681963016062,
                                                           -1.056609319073146])))
    print(collections.Counter(st))
    assert all(valid) and 3 not in st and np.mean(np.array(st) == 0) >= MIN_OK


def test_a_sample_of_more_than_a_full_turn_matches_the_plant() -> None:
    """The model's step across the MRP singularity against the simulator's plant (its own RK4,
    written apart, shadow set at |sigma| > 1): the paper's debris spun at 70 rad/s turns 7 rad
    in a sample of 0.1 s. Compared as attitudes (the two may end in either MRP set). The
    Jacobians of the step, with the shadow map composed in, against central differences."""
    from tsr_rt import Scenario
    from rotations import mrp_dcm

    s = Scenario.paper()
    p = _with_equilibrium({"m": 400})
    pvec = np.array(_core.pack_params(p))
    seq = np.asarray(p.sigma_eq)
    sigma_e, omega = np.array([0.01, 0.0, 0.05]), np.array([0.0, 1.0, 70.0])  # about the major axis
    x = np.array(_core.step(np.concatenate([sigma_e, omega]), np.zeros(4), pvec))
    assert np.all(np.isfinite(x))
    plant = _core.Plant(np.asarray(s.J, dtype=float), np.asarray(s.C, dtype=float), float(s.alpha), float(s.beta),
                        float(s.l0), np.asarray(s.T, dtype=float), float(s.dT), 400)
    body = rotations.compose(sigma_e, seq)  # LVLH -> body
    s1, w1 = plant.advance(body, omega, np.zeros(4))
    np.testing.assert_allclose(mrp_dcm(rotations.compose(x[:3], seq)), mrp_dcm(np.asarray(s1)), atol=1e-8)
    np.testing.assert_allclose(x[3:], np.asarray(w1), rtol=1e-8)
    x0, u0 = np.concatenate([sigma_e, omega]), np.zeros(4)
    _, A, B = _core.step_jac(x0, u0, pvec)
    z0, eps = np.concatenate([x0, u0]), 1e-6
    fd = np.column_stack([(np.array(_core.step((z0 + d)[:6], (z0 + d)[6:], pvec)) -
                           np.array(_core.step((z0 - d)[:6], (z0 - d)[6:], pvec))) / (2 * eps)
                          for d in np.eye(10) * eps])
    np.testing.assert_allclose(np.hstack([A, B]), fd, atol=1e-5 * np.abs(fd).max())


# Set #5320: J ~ 0.4 kg m^2 on a 150-m lever arm, a 137-rad/s swing. The campaign started it at
# 0.0073 times a normal draw of length 2.5: its free swing alone reached 10.4 rad/s, past the
# valid 10, and the set was counted as a failing controller. The perturbation now keeps the free
# swing's rate to 0.1 max_measured_rate (Run.perturbation), and the closed loop works.
_SET_5320 = {
    "J": [0.42414549436923155, 0.16262870332992388, 0.08404122675948948, 0.16262870332992388, 3.4007855793867816,
          0.5761007547096606, 0.08404122675948948, 0.5761007547096606, 3.0331595451451405],
    "C": [-89.24479173878616, 2.9664103839051412, -118.07565429214714], "l0": 1.282944122543366,
    "alpha": -2.8725739581903063, "beta": 0.8289476810173944, "dT": 0.0018462890001068894, "m": 33, "N": 10,
}


def test_the_perturbation_starts_a_free_swing_well_below_the_valid_rate() -> None:
    p = _with_equilibrium({**_SET_5320, "J": nearest_body(_SET_5320["J"])})
    run = Run(p, np.random.default_rng(0))
    sigma_e0 = run.perturbation(np.array([-2.294429328408877, 0.6636175250387829, 0.6235537062687729]))
    x, peak = np.concatenate([sigma_e0, np.zeros(3)]), 0.0
    for _ in range(STEPS):  # the swing, uncontrolled
        x = np.array(_core.step(x, np.zeros(4), run.pvec))
        x[:3] = rotations.shortest(x[:3])
        peak = max(peak, float(np.linalg.norm(x[3:])))
    print(f"free swing peak {peak:.3g} rad/s")
    assert peak <= 0.2 * p.max_measured_rate
    st, valid = run.loop(STEPS, sigma_e0)
    assert all(valid) and np.mean(np.array(st) == 0) >= MIN_OK


# Two sets of the 1e4 run (seed 10016) that the stagewise QP left at its cap once the auto path
# took it from N = 3 (1cce407), each with weights over 13-16 decades:
# - #2148 (N = 4, R_l 2.6e6 against Q down to 3e-7): a degenerate QP whose interior point
#   converges linearly; each failed polish took 4 factorisations of its 50-iteration budget, and
#   94 of 120 steps stopped at the cap. The polish now comes on top of the budget, twice at most.
# - #2823 (N = 50, Q from 1.5e-8 to 2.9e7): from unit multipliers the merit sat at 1.000 for 29
#   iterations (each a hair better, so no stall), and 72 steps stopped at the cap. A start whose
#   merit does not halve in 10 iterations now restarts from the scaled point. Its QPs still took
#   up to 62 iterations (the cap of 50 plus the polish), and a model of fewer operations tipped
#   one step over: it now starts scaled (a gradient of 1e10 against unit multipliers), its
#   restarted iterates are no longer measured against the unit start's merit, and safe steps end
#   once the merit improves.
_SET_2148 = {
    "J": [8.678902294585301, -0.23521669676196677, -1.2378722968010973, -0.23521669676196677, 72.39972041631385,
          8.689480592242777, -1.2378722968010973, 8.689480592242777, 49.19459748386046],
    "C": [3.4385920080039782, 2.611300504612856, 2.9175304240170177], "l0": 0.003097258685221197,
    "alpha": -0.9303062414631853, "beta": -0.4968798545584989,
    "T": [0.013801387810440052, 0.024085689355374654, 0.03606531415547135], "N": 4,
    "Q": np.diag([3.489483768060746e-07, 7.00356518010878e-07, 0.07365696859908365, 1.0079698781191423e-06,
                  1.158266267063621, 2.851050097916305e-07]).ravel().tolist(),
    "R_l": 2584267.9838213706,
    "R_tau": np.diag([1.8975021292233165e-11, 9.01644215645493e-08, 8.555278278377627e-09]).ravel().tolist(),
    "dl_max": 1.370098537330451, "tau_max": [18.190445350184596, 0.016533900849981253, 40.0471883947191],
    "tau_min": [-26.7872332598409, -0.0002869951276807032, -14.274455431312157], "S_l": 7604.0355291852275,
    "S_tau": (0.10674795362492154 * np.eye(3)).ravel().tolist(), "terminal_weight": 4.999544520308196,
    "dl_rate_max": 0.34265839014685917,
}
_SET_2823 = {
    "J": [36.25673890484468, 0.46615836810462996, 5.005843483895027, 0.46615836810462996, 74.0530269210522,
          -6.0603692572863705, 5.005843483895027, -6.0603692572863705, 67.12572425061484],
    "dT": 0.58774474068089, "m": 7, "N": 50,
    "Q": np.diag([505.85060835292484, 0.0064096378631817155, 1.535760165685523e-08, 28826134.41247924,
                  0.8800686857414765, 11.117950078071551]).ravel().tolist(),
    "R_l": 0.031779361222310926,
    "R_tau": np.diag([4.301512073349392e-09, 0.00036794084925057837, 6.840472819614768e-11]).ravel().tolist(),
    "stage_from_one": 1,
}


@pytest.mark.parametrize("fields, direction", [
    (_SET_2148, [-0.06254267188275943, -0.1601085877456819, 1.1510201983549186]),
    (_SET_2823, [0.2841954041412018, -0.306944951255488, -0.13960846482999073]),
], ids=["2148", "2823"])
@pytest.mark.parametrize("warm", [True, False], ids=["warm", "cold"])
def test_badly_scaled_sets_solve_on_the_stagewise_path(fields, direction, warm) -> None:
    p = _with_equilibrium({**fields, "J": nearest_body(fields["J"]), "qp_path": 2, "qp_warm_start": warm})
    assert _core.validate(p) == (_core.Refusal.NONE, "")
    run = Run(p, np.random.default_rng(0))
    st, valid = run.loop(STEPS, run.perturbation(np.array(direction)))
    its = np.array(run.qp_iterations)
    print(f"QP iterations (the polish's included) median {np.median(its):.0f}, p90 {np.percentile(its, 90):.0f}, "
          f"max {its.max()}")
    assert all(valid) and collections.Counter(st) == {0: STEPS}


# --- status 0 is a KKT point: the stagewise QPs of two sets of the 1e4 run (seed 10016) -----------
# With weights over 18 decades the stagewise interior point's stationarity, relative to the
# gradient's sum, stops at the rounding of its terms (1e-7 to 1e-9): the best iterate was
# returned as status 1 though it is the QP's solution to 1e-15. It now counts as optimal when
# its stationarity relative to the largest term meets tol_accept (stagewise_residuals.cpp).
# - #7882 (N = 3): 2 of 120 closed-loop steps at the cap (54, 55 iterations).
# - #7217 (N = 50, J ~ 0.01 kg m^2): fast valid measurements stalled at 23-24 iterations.
_SET_7882 = {
    "J": [5.071715767562674, 0.36503149602405505, 0.19467574777401964, 0.36503149602405505, 6.310115949046551,
          0.4703240601169823, 0.19467574777401964, 0.4703240601169823, 6.114279598725549],
    "dT": 0.14490577803842722, "m": 28, "N": 3,
    "Q": np.diag([26266409.71357102, 0.3639426674781373, 8.728780947862253e-08, 0.0005773602547722885,
                  22663.866660922955, 56297519.3153866]).ravel().tolist(),
    "R_l": 34317.28167280004,
    "R_tau": np.diag([44723.29503335966, 3.8641191092439195e-11, 1311669.9648498453]).ravel().tolist(),
    "S_l": 1.1719518637724804, "S_tau": (0.00017857658625547616 * np.eye(3)).ravel().tolist(),
}
_SET_7217 = {
    "J": [0.009358523332941663, -0.0003210291771581301, 0.001716046811569717, -0.0003210291771581301,
          0.009393592387645039, 0.0011986735923380796, 0.001716046811569717, 0.0011986735923380796,
          0.011813020988825055],
    "T": [0.700701733129224, -0.44481430579485287, 0.7482461503932689], "dT": 0.0014279675812520025, "m": 17,
    "N": 50,
    "Q": np.diag([0.0005303959972401782, 86.36695949096953, 0.044552683272586595, 0.0040770011881973356,
                  25650727.35134519, 705.1257583655268]).ravel().tolist(),
    "R_l": 6.472055097638411e-07,
    "R_tau": np.diag([0.7640849973603799, 4.7513294883335945e-07, 2.3252932450006829e-10]).ravel().tolist(),
    "S_l": 188.1761244319536, "S_tau": (0.0009722244661274977 * np.eye(3)).ravel().tolist(),
}


def _as_stagewise(d: dict):
    """_testing.stagewise_qp()'s dict as test_stagewise_qp's Stagewise (the numpy problem)."""
    from test_stagewise_qp import Stagewise

    N = d["A"].shape[0] // 6
    return Stagewise([d["A"][6 * k:6 * k + 6] for k in range(N)], [d["B"][6 * k:6 * k + 6] for k in range(N)],
                     list(d["c"]) if "c" in d else None, d["Q"], d["QN"], d["R"], d["S"], d["q"], d["r"],
                     d["lb"], d["ub"], d.get("lo"), d.get("hi"), d["x0"], d["p0"])


def _replayed_kkt(ctrl: "_core.Controller") -> tuple[int, float]:
    """The last feedback()'s stagewise QP solved again by the same solver and settings, and
    the largest KKT residual of that solution in numpy (test_qp.kkt_errors on the QP condensed
    by test_stagewise_qp, both written apart from the C++)."""
    from test_qp import kkt_errors
    from tsr_rt.schema import STAGEWISE_MAX_ITER

    d = _testing.stagewise_qp(ctrl)
    qp = _as_stagewise(d)
    res = qp.solve(max_iter=STAGEWISE_MAX_ITER, warm=d["warm"])
    y = np.concatenate([res["y_box"].reshape(-1), res["y_rate"] if qp.lo is not None else []])
    return res["status"], max(kkt_errors(qp.condensed(), res["u"].reshape(-1), y).values())


def test_a_set_with_weights_over_eighteen_decades_runs_at_status_0_on_kkt_points() -> None:
    p = _with_equilibrium(_SET_7882)
    run = Run(p, np.random.default_rng(0))
    x = np.concatenate([run.perturbation(np.array([-0.6961477176888918, -0.1326865948751622,
                                                   0.29459719584658717])), np.zeros(3)])
    seq = np.asarray(run.ctrl.sigma_eq)
    worst = 0.0
    for _ in range(STEPS):
        u, info = run.ctrl.feedback(rotations.shortest(rotations.compose(x[:3], seq)), x[3:])
        assert info.status == 0, info
        status, kkt = _replayed_kkt(run.ctrl)
        assert status == 0 and kkt <= 1e-9, (status, kkt)
        worst = max(worst, kkt)
        run.ctrl.prepare()
        x = np.array(_core.step(x, np.asarray(u), run.pvec))
        x[:3] = rotations.shortest(x[:3])
    print(f"largest KKT residual of {STEPS} steps: {worst:.2e}")


def test_fast_valid_measurements_on_a_badly_scaled_long_horizon_give_kkt_points() -> None:
    """Two of Run.probe's measurements of the set (|omega| 9.8 and 7.6 rad/s), through
    feedback() so that the QP replayed is the one solved."""
    p = _with_equilibrium(_SET_7217)
    for sigma, omega in [
        ([0.04725338282515933, -0.004188627077070233, -0.17686008191805672],
         [4.359439494282188, -7.601002400329239, -4.522673039536069]),
        ([0.25832997572781835, -0.039378233922260135, -0.42109514574200757],
         [-7.548553743757627, 0.5892772141613556, -0.64029356750802]),
    ]:
        ctrl = _core.Controller(p)
        _, info = ctrl.feedback(np.array(sigma), np.array(omega))
        status, kkt = _replayed_kkt(ctrl)
        assert info.status == 0 and status == 0 and kkt <= 1e-9, (info, status, kkt)


def test_the_stagewise_qp_of_a_dense_path_controller_is_refused() -> None:
    p = _with_equilibrium({"qp_path": 1})
    with pytest.raises(ValueError, match="dense path"):
        _testing.stagewise_qp(_core.Controller(p))


# --- float at the edge of its rounding: sets of the CI draw (seed 1016) and the 1e4 run (10016) --
# Weights over 10 and 14 decades make the adjoint of the dynamics a sum of terms of 1e4 to 1e7
# (Q x) that cancel to a gradient of 1e-3 to 1e2. In float no iterate's stationarity can be
# computed to tol_accept of that gradient, and 6 and 7 of the sets' 120 steps returned status 1.
# A stationarity residual under 16 units of roundoff of the terms it is made of is rounding
# (stagewise_detail.hpp's kRoundingFloor), and those steps now return status 0. That this is
# the optimum, to float: the float solutions of set #878's QPs (taken from the double
# controller's loop) cost what the double solution does to 1e-7, that solution checked a KKT
# point in numpy (daqp stops at its iteration limit on these QPs).
_SETS_FLOAT_EDGE = {
    231: ({"J": [1.2312016035656372, -0.14579741048760805, -0.08197980113332219, -0.14579741048760805,
                 1.3832549562273257, 0.23538203165472138, -0.08197980113332219, 0.23538203165472138,
                 1.5772793786177217], "N": 4,
           "Q": np.diag([13.78185586032418, 1.4038474952523801e-05, 0.031073199851978203, 11282.24701567498,
                         0.002526195888361849, 1.0221014945660158e-06]).ravel().tolist(),
           "R_l": 888.193898788103,
           "R_tau": np.diag([4.2487534448739147e-07, 471346.3623648743, 832339.6300311597]).ravel().tolist(),
           "stage_from_one": 1},
          [1.3421176726863573, -0.07293652609526638, 0.7135327741036565]),
    878: ({"J": [0.28221809712573726, 0.014379300977366989, 0.012766166519421134, 0.014379300977366989,
                 0.25185797873173105, 0.004732955807538068, 0.012766166519421134, 0.004732955807538068,
                 0.24895256832608093], "N": 8,
           "Q": np.diag([0.5780069303751157, 4.5861770734706916e-07, 9.616660972090628e-08, 0.8053375800669178,
                         40199.207971511314, 9372426.404150212]).ravel().tolist(),
           "R_l": 1.2012408327232709,
           "R_tau": np.diag([4.359426713052767e-05, 31904053.5443658, 2.0303725829794494]).ravel().tolist(),
           "dl_max": 0.0002690356196941121, "tau_max": [0.996853323036238, 1.0269144081888324, 1.876361359556757],
           "tau_min": [-0.7683845025013215, -1.1417258812089428, -2.1299224169351483],
           "dl_rate_max": 0.0038853177684902837},
          [1.2549948746513966, -0.4225854681042426, -0.11657388583759089]),
}


# Set #4123 of the 1e4 run (seed 10016): R_l of 1e-5 beside a terminal weight of 1e8 on omega_y.
# The first stage's u-block then has eigenvalues from 7e-5 to 2.8e6, past what float's Cholesky
# resolves, and its factorisation failed on 3 of 120 steps (status 3). A u-block that fails is
# shifted by 16 units of roundoff of its largest diagonal entry and factored again
# (stagewise_detail.hpp's kFactorShift).
_SETS_FLOAT_EDGE[4123] = (
    {"J": [6.598067286182966, -0.542564129937928, -1.0114306754909976, -0.542564129937928, 7.678255015143408,
           0.5366770545218539, -1.0114306754909976, 0.5366770545218539, 6.314504200906375], "N": 4,
     "Q": np.diag([2.59518331274142e-07, 50.42482741999906, 7749211.795605838, 0.0013285618748159714,
                   2.6718756018292157e-06, 0.00013512766277037864]).ravel().tolist(),
     "R_l": 9.928095373656832e-06,
     "R_tau": np.diag([19.961103362334168, 2829672.067132662, 4.117714310360474e-11]).ravel().tolist(),
     "terminal_weight": 13.946269964210796, "dl_rate_max": 2.3802120097794797},
    [0.04392914743635828, -1.0098152283259616, -1.962387131044834])


@pytest.mark.parametrize("i", sorted(_SETS_FLOAT_EDGE))
def test_float_runs_sets_at_the_edge_of_its_rounding_at_status_0(i) -> None:
    fields, direction = _SETS_FLOAT_EDGE[i]
    p = _with_equilibrium(fields)
    f32 = core("float32")
    assert f32.validate(_in(f32, p))[0] == f32.Refusal.NONE
    run = Run(p, np.random.default_rng(0), f32)
    st, valid = run.loop(STEPS, run.perturbation(np.array(direction)))
    assert all(valid) and collections.Counter(st) == {0: STEPS}


def test_float_solutions_at_the_rounding_floor_cost_what_the_double_optimum_does() -> None:
    from test_qp import kkt_errors

    f32 = pytest.importorskip("tsr_rt._testing_f32")
    fields, direction = _SETS_FLOAT_EDGE[878]
    p = _with_equilibrium(fields)
    run = Run(p, np.random.default_rng(0))
    x = np.concatenate([run.perturbation(np.array(direction)), np.zeros(3)])
    seq = np.asarray(run.ctrl.sigma_eq)
    worst = 0.0
    for _ in range(STEPS):
        u, _info = run.ctrl.feedback(rotations.shortest(rotations.compose(x[:3], seq)), x[3:])
        d = _testing.stagewise_qp(run.ctrl)
        res = f32.stagewise_qp_solve(**d)
        assert res["status"] == 0, res["status"]
        qp = _as_stagewise(d).condensed()
        ref_res = _testing.stagewise_qp_solve(**d)
        y = np.concatenate([ref_res["y_box"].reshape(-1), ref_res["y_rate"] if "lo" in d else []])
        z_ref = ref_res["u"].reshape(-1)
        assert ref_res["status"] == 0 and max(kkt_errors(qp, z_ref, y).values()) <= 1e-9
        z = res["u"].astype(float).reshape(-1)
        cost = 0.5 * z @ qp.H @ z + qp.g @ z
        ref = 0.5 * z_ref @ qp.H @ z_ref + qp.g @ z_ref
        worst = max(worst, (cost - ref) / abs(ref))
        run.ctrl.prepare()
        x = np.array(_core.step(x, np.asarray(u), run.pvec))
        x[:3] = rotations.shortest(x[:3])
    print(f"largest cost excess of the float solutions over the double optimum, relative: {worst:.2e}")
    assert worst <= 1e-7


# Set #7659 of the 1e4 run (seed 10016; N = 50, Q from 2e-8 to 5e6, dl_max 0.23 mm): in
# float the Riccati recursion's P lost its definiteness on the way back (a u-block diagonal of
# -2.8e6 at stage 19), and every sample of a loop from the equilibrium after a reset failed
# (status 3; the loop from a perturbation, which the campaign runs first, did not). A failed
# factorisation is tried again with P projected onto the positive semidefinite matrices at each
# stage (StagewiseQp::riccati, clamp): none fails now, but some of these QPs still end at the
# iteration limit (status 1: 13 of the 30 samples here, 7 of 30 in the 1e4 campaign on
# 2026-12-25), which issue 24 leaves open.
_SET_7659 = {
    "J": [5.98250620144631, -0.09750193493020888, -0.17125731213797285, -0.09750193493020888, 5.572856517485368,
          0.06346406871187055, -0.17125731213797285, 0.06346406871187055, 5.495578284482236],
    "C": [-0.2826069370828552, 0.08992521104098021, -0.3630681229508801], "l0": 0.0077723222586655975,
    "alpha": -0.20450797662326092, "beta": -0.5535146053965229,
    "T": [-118.94370801049028, 124.52821173765525, 339.09382812499956], "N": 50,
    "Q": np.diag([2.33132615513735e-08, 5275852.654230008, 1.3705607633864048e-07, 17.550608355583527,
                  203142.1432335172, 3.223723427307918e-07]).ravel().tolist(),
    "R_l": 0.0004907689940218987,
    "R_tau": np.diag([1.4436789636645256e-05, 0.0002696187201186571, 1.2985916767780671e-08]).ravel().tolist(),
    "dl_max": 0.00022977540655305198, "tau_max": [0.12477404654570971, 10.910730759621533, 129.3759893750028],
    "tau_min": [-0.012214075002866389, -7.623774604829897, -126.66730324016099],
}


def test_float_factors_the_qps_where_its_riccati_recursion_loses_definiteness() -> None:
    p = _with_equilibrium(_SET_7659)
    f32 = core("float32")
    run = Run(p, np.random.default_rng(0), f32)
    statuses = collections.Counter(run.recover())
    print(f"statuses of {RECOVERY} samples from the equilibrium: {dict(statuses)}")
    assert 3 not in statuses and statuses[0] > 0
