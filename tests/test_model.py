"""The generated C model (tsr_rt._core.ode/step/step_jac) against independent paths.

References, never the code under test:
  * CasADi's own evaluation of the symbolic model: ``codegen.model.discrete_step(m)`` (whole
    m-substep RK4 with symbolic Jacobians), and the CasADi ``ode``;
  * the plain-numpy model ``tsr_rt.reference`` (error_ode, rk4_step);
  * central finite differences of ``_core.step`` for the Jacobians.
The parameter vector p is packed here from ``codegen.layout`` (not by tsr_rt.core_params.param_vector,
which is checked separately against this packing).

All draws use fixed seeds. Error measure: |a - b|_inf <= tol * max(1, |b|_inf).
B = dF/du is compared after scaling its columns by physical input scales (see _u_scale), so that
a unit of every input moves the state by O(1) and the relative measure is meaningful for B too.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

ca = pytest.importorskip("casadi")
core = pytest.importorskip("tsr_rt._core")

from codegen import layout  # noqa: E402
from codegen import model as cgm  # noqa: E402
from tsr_rt import reference  # noqa: E402
from tsr_rt.core_params import param_vector  # noqa: E402
from tsr_rt.scenario import Scenario  # noqa: E402

from bodies import moments_of  # noqa: E402
from tether_reference import tension_for  # noqa: E402
from rotations import unit as _unit

N_POINTS = 1200
M_MAX = 8
TOL_EXACT = 1e-12
TOL_FD = 1e-6
FD_H = 1e-6


# --------------------------------------------------------------------------------------
# random draws
# --------------------------------------------------------------------------------------
def _rot(rng: np.random.Generator) -> np.ndarray:
    """A random proper rotation (QR of a Gaussian matrix, sign-fixed)."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _inertia(rng: np.random.Generator) -> np.ndarray:
    """Physical inertia: principal moments b+c, a+c, a+b (triangle inequality), random axes,
    so the products of inertia are nonzero."""
    a, b, c = rng.uniform(300.0, 2500.0, size=3)
    Q = _rot(rng)
    J = Q @ np.diag(moments_of([a, b, c])) @ Q.T
    return 0.5 * (J + J.T)


def _draw_point(rng: np.random.Generator, i: int) -> dict:
    J = _inertia(rng)
    C = rng.uniform(-3.0, 3.0, size=3)
    alpha = rng.uniform(-np.pi, np.pi)
    beta = rng.uniform(-np.pi / 2, np.pi / 2)
    l0 = rng.uniform(0.2, 3.0)
    T = rng.uniform(1.0, 200.0) * _unit(rng)
    seq = rng.uniform(0.0, 1.0) * _unit(rng)
    # A Scenario holds only a sigma_eq that is an equilibrium: turn T (same magnitude) to it.
    T = tension_for(C, alpha, beta, l0, seq, float(np.linalg.norm(T)))
    dT = rng.uniform(0.02, 0.3)
    m = int(rng.integers(1, M_MAX + 1))
    # |sigma_e|: a third uniform on [0, 1], the rest in [0.95, 1], a few exactly 1.
    if i % 3 == 0:
        r = rng.uniform(0.0, 1.0)
    elif i % 50 == 1:
        r = 1.0
    else:
        r = rng.uniform(0.95, 1.0)
    sig = r * _unit(rng)
    w = rng.uniform(0.0, 0.5) * _unit(rng) if i % 4 else rng.uniform(-0.5, 0.5, size=3)
    # Controls inside and outside the paper's bounds (0 <= dl <= 1, |tau| <= 15).
    if i % 2:
        u = np.concatenate([[rng.uniform(0.0, 1.0)], rng.uniform(-15.0, 15.0, size=3)])
    else:
        u = np.concatenate([[rng.uniform(-1.0, 2.5)], rng.uniform(-40.0, 40.0, size=3)])
    return dict(J=J, C=C, alpha=alpha, beta=beta, l0=l0, T=T, sigma_eq=seq, dT=dT, m=m,
                x=np.concatenate([sig, w]), u=u)


def pack(pt: dict) -> np.ndarray:
    """Parameter vector from codegen.layout (independent of core_params.param_vector)."""
    J = pt["J"]
    vals = {
        "J": [J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2]],
        "C": pt["C"], "alpha": pt["alpha"], "beta": pt["beta"], "l0": pt["l0"], "T": pt["T"],
        "sigma_eq": pt["sigma_eq"], "dT": pt["dT"], "m": float(pt["m"]),
    }
    p = np.zeros(layout.NP)
    for name, (off, size) in layout.offsets().items():
        p[off:off + size] = np.atleast_1d(np.asarray(vals[name], dtype=float))
    return p


def scenario_of(pt: dict) -> Scenario:
    """The point's model as a Scenario. Its max_measured_rate is cut to m/dT so that the
    substep rule (dT/m (|lambda| + max_measured_rate) <= 2) holds for every drawn dT and m: the
    model is what these tests check, and their rates stay below 1 rad/s."""
    return dataclasses.replace(
        Scenario.paper(), J=pt["J"], C=pt["C"], alpha=pt["alpha"], beta=pt["beta"], l0=pt["l0"],
        T=pt["T"], sigma_eq=pt["sigma_eq"], dT=pt["dT"], m=pt["m"],
        max_measured_rate=min(Scenario.paper().max_measured_rate, pt["m"] / pt["dT"]),
    )


def _u_scale(pt: dict) -> np.ndarray:
    """Physical scales of u = [dl, tau]: the input change that moves omega by ~1 rad/s in one
    sample at the largest inertia. Used only to nondimensionalise B and the FD steps."""
    jmax = np.linalg.eigvalsh(pt["J"]).max()
    return np.array([jmax / (pt["dT"] * np.linalg.norm(pt["T"]))] + [jmax / pt["dT"]] * 3)


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


# --------------------------------------------------------------------------------------
# the data set, evaluated once
# --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def data() -> dict:
    rng = np.random.default_rng(20240611)
    pts = [_draw_point(rng, i) for i in range(N_POINTS)]
    P = np.array([pack(pt) for pt in pts])
    X = np.array([pt["x"] for pt in pts])
    U = np.array([pt["u"] for pt in pts])
    ms = np.array([pt["m"] for pt in pts])

    # CasADi: batched evaluation of the whole-step function per m, and of the ode.
    cas_xn = np.zeros((N_POINTS, 6))
    cas_A = np.zeros((N_POINTS, 6, 6))
    cas_B = np.zeros((N_POINTS, 6, 4))
    for m in range(1, M_MAX + 1):
        idx = np.flatnonzero(ms == m)
        if idx.size == 0:
            continue
        F = cgm.discrete_step(m).map(int(idx.size))
        xn, A, B = F(X[idx].T, U[idx].T, P[idx].T)
        cas_xn[idx] = np.asarray(xn).T
        cas_A[idx] = np.asarray(A).reshape(6, idx.size, 6).transpose(1, 0, 2)
        cas_B[idx] = np.asarray(B).reshape(6, idx.size, 4).transpose(1, 0, 2)
    x, u, p = cgm.symbols()
    f_ode = ca.Function("f", [x, u, p], [cgm.ode(x, u, p)]).map(N_POINTS)
    cas_ode = np.asarray(f_ode(X.T, U.T, P.T)).T

    core_ode = np.array([core.ode(X[k], U[k], P[k]) for k in range(N_POINTS)])
    core_step = np.array([core.step(X[k], U[k], P[k]) for k in range(N_POINTS)])
    jac = [core.step_jac(X[k], U[k], P[k]) for k in range(N_POINTS)]
    return dict(
        pts=pts, P=P, X=X, U=U, ms=ms, cas_xn=cas_xn, cas_A=cas_A, cas_B=cas_B, cas_ode=cas_ode,
        core_ode=core_ode, core_step=core_step,
        core_jxn=np.array([j[0] for j in jac]), core_A=np.array([j[1] for j in jac]),
        core_B=np.array([j[2] for j in jac]),
    )


def _worst(errs: list[float], what: str, tol: float) -> None:
    errs = np.asarray(errs)
    k = int(np.argmax(errs))
    print(f"{what}: worst {errs[k]:.2e}")
    assert errs[k] <= tol, f"{what}: worst relative error {errs[k]:.3e} > {tol:.0e} at point {k}"


# --------------------------------------------------------------------------------------
# coverage of the draw itself (so the tests below really exercise what they claim)
# --------------------------------------------------------------------------------------
def test_draw_covers_required_ranges(data):
    X, U, ms, P = data["X"], data["U"], data["ms"], data["P"]
    ns = np.linalg.norm(X[:, :3], axis=1)
    assert N_POINTS >= 1000
    assert np.sum((ns >= 0.95) & (ns <= 1.0 + 1e-15)) >= 300
    assert ns.max() <= 1.0 + 1e-15 and np.sum(np.isclose(ns, 1.0, rtol=0, atol=1e-15)) >= 5
    assert np.abs(X[:, 3:]).max() <= 0.5 and np.linalg.norm(X[:, 3:], axis=1).max() > 0.45
    assert set(ms.tolist()) == set(range(1, M_MAX + 1))
    outside = (U[:, 0] < 0) | (U[:, 0] > 1) | np.any(np.abs(U[:, 1:]) > 15, axis=1)
    assert 0.2 * N_POINTS < outside.sum() < 0.8 * N_POINTS
    jo = layout.offsets()["J"][0]
    assert np.abs(P[:, jo + 3:jo + 6]).min(axis=1).max() > 10.0  # products of inertia present


def test_layout_matches_core():
    assert core.NP == layout.NP
    assert core.PARAM_LAYOUT == ",".join(f"{n}:{s}" for n, s in layout.PARAMS)


def test_param_vector_matches_layout(data):
    for pt in data["pts"][:50]:
        s = scenario_of(pt)
        np.testing.assert_array_equal(param_vector(s), pack(pt))
        T2 = np.array([1.0, -2.0, 3.0])
        np.testing.assert_array_equal(param_vector(s, T=T2), pack({**pt, "T": T2}))


# --------------------------------------------------------------------------------------
# generated C vs CasADi
# --------------------------------------------------------------------------------------
def test_ode_matches_casadi(data):
    _worst([rel_err(a, b) for a, b in zip(data["core_ode"], data["cas_ode"])], "ode vs CasADi", TOL_EXACT)


def test_step_matches_casadi(data):
    _worst([rel_err(a, b) for a, b in zip(data["core_step"], data["cas_xn"])], "step vs CasADi", TOL_EXACT)
    _worst([rel_err(a, b) for a, b in zip(data["core_jxn"], data["cas_xn"])], "step_jac xn vs CasADi",
           TOL_EXACT)


def test_jacobians_match_casadi(data):
    _worst([rel_err(a, b) for a, b in zip(data["core_A"], data["cas_A"])], "A vs CasADi", TOL_EXACT)
    errs = []
    for pt, a, b in zip(data["pts"], data["core_B"], data["cas_B"]):
        s = _u_scale(pt)
        errs.append(rel_err(a * s, b * s))
    _worst(errs, "B (scaled) vs CasADi", TOL_EXACT)


def test_exported_functions_equal_plain_expressions_bit_for_bit(data):
    """codegen exports every model function through ca.cse (common subexpressions once): the
    same operations on the same operands, so the outputs must equal the plain expressions' bit
    for bit, not only to a tolerance."""
    from tsr_rt.baselines.model import NQ, ode_derived, rk4_substep_derived

    x, u, _p = cgm.symbols()
    q = ca.SX.sym("q", NQ)
    xdot = ode_derived(x, u, q)
    plain = {
        "tsr_ode": [xdot],
        "tsr_ode_jac": [xdot, ca.densify(ca.jacobian(xdot, x)), ca.densify(ca.jacobian(xdot, u))],
        "tsr_substep": [rk4_substep_derived(x, u, q)],
    }
    exported = {f.name(): f for f in cgm.exported_functions()}
    derived = exported["tsr_derived"]
    Q = np.column_stack([np.asarray(derived(p)).ravel() for p in data["P"]])
    for name, outs in plain.items():
        f = exported[name].map(N_POINTS)
        g = ca.Function("plain", [x, u, q], outs).map(N_POINTS)
        a = f(data["X"].T, data["U"].T, Q)
        b = g(data["X"].T, data["U"].T, Q)
        a, b = (a, b) if isinstance(a, (list, tuple)) else ([a], [b])
        for ai, bi in zip(a, b):
            np.testing.assert_array_equal(np.asarray(ai), np.asarray(bi), err_msg=name)


# --------------------------------------------------------------------------------------
# generated C vs the numpy reference
# --------------------------------------------------------------------------------------
def test_ode_matches_numpy_reference(data):
    errs = []
    for pt, got in zip(data["pts"], data["core_ode"]):
        ref = reference.error_ode(pt["x"], pt["u"], scenario_of(pt))
        errs.append(rel_err(got, ref))
    _worst(errs, "ode vs reference.error_ode", TOL_EXACT)


def test_step_matches_numpy_reference(data):
    errs = []
    for pt, got in zip(data["pts"], data["core_step"]):
        ref = reference.rk4_step(pt["x"], pt["u"], scenario_of(pt))
        errs.append(rel_err(got, ref))
    _worst(errs, "step vs reference.rk4_step", TOL_EXACT)


def test_reference_overrides_sigma_eq_and_T(data):
    """rk4_step(sigma_eq=, T=) must equal the step of a scenario holding those values."""
    rng = np.random.default_rng(7)
    errs = []
    for pt in data["pts"][:100]:
        seq2 = 0.9 * _unit(rng)
        T2 = 50.0 * _unit(rng)
        got = core.step(pt["x"], pt["u"], pack({**pt, "sigma_eq": seq2, "T": T2}))
        ref = reference.rk4_step(pt["x"], pt["u"], scenario_of(pt), sigma_eq=seq2, T=T2)
        errs.append(rel_err(got, ref))
    _worst(errs, "step vs reference.rk4_step(sigma_eq, T overrides)", TOL_EXACT)


# --------------------------------------------------------------------------------------
# Jacobians vs central finite differences of _core.step
# --------------------------------------------------------------------------------------
def test_jacobians_match_finite_differences(data):
    """Central differences in nondimensional inputs z = [x, u / u_scale], step 1e-6 * max(1,|z|).

    Truncation error ~ h^2 and rounding ~ eps/h are both << 1e-6 at h = 1e-6 for O(1) inputs."""
    errA, errB = [], []
    for k, pt in enumerate(data["pts"]):
        x, u, p = data["X"][k], data["U"][k], data["P"][k]
        us = _u_scale(pt)
        Afd = np.zeros((6, 6))
        Bfd = np.zeros((6, 4))  # d xn / d(u/us) = B * us
        for j in range(6):
            h = FD_H * max(1.0, abs(x[j]))
            e = np.zeros(6)
            e[j] = h
            Afd[:, j] = (core.step(x + e, u, p) - core.step(x - e, u, p)) / (2 * h)
        for j in range(4):
            h = FD_H * max(1.0, abs(u[j] / us[j]))
            e = np.zeros(4)
            e[j] = h * us[j]
            Bfd[:, j] = (core.step(x, u + e, p) - core.step(x, u - e, p)) / (2 * h)
        errA.append(rel_err(data["core_A"][k], Afd))
        errB.append(rel_err(data["core_B"][k] * us, Bfd))
    _worst(errA, "A vs central FD", TOL_FD)
    _worst(errB, "B (scaled) vs central FD", TOL_FD)


# --------------------------------------------------------------------------------------
# targeted cases
# --------------------------------------------------------------------------------------
def test_paper_scenario_step_and_m_rounding():
    """Paper scenario at its equilibrium, at rest, dl = 0, tau = 0: the state stays at 0
    (Eq. 3 holds for the computed equilibrium); and m is used as the substep count."""
    s = dataclasses.replace(Scenario.paper(), sigma_eq=None)
    pt = dict(J=s.J, C=s.C, alpha=s.alpha, beta=s.beta, l0=s.l0, T=s.T,
              sigma_eq=s.equilibrium_mrp(), dT=s.dT, m=s.m)
    p = pack(pt)
    xn = core.step(np.zeros(6), np.zeros(4), p)
    assert np.max(np.abs(xn)) <= 1e-15
    # A nontrivial state: m = 1 and m = 5 differ, and each equals its CasADi whole-step value.
    x0 = np.array([0.3, -0.2, 0.5, 0.05, -0.1, 0.2])
    u0 = np.array([0.4, 3.0, -5.0, 7.0])
    outs = {}
    for m in (1, 5):
        pm = pack({**pt, "m": m})
        outs[m] = core.step(x0, u0, pm)
        ref = np.asarray(cgm.discrete_step(m)(x0, u0, pm)[0]).ravel()
        assert rel_err(outs[m], ref) <= TOL_EXACT
    # RK4 truncation differs between 1 and 5 substeps (~5e-11 here), far above rounding (~1e-16).
    assert np.max(np.abs(outs[1] - outs[5])) > 1e-13


def test_wrong_parameter_size_rejected():
    with pytest.raises(Exception):
        core.step(np.zeros(6), np.zeros(4), np.zeros(layout.NP - 1))
