"""The stagewise QP (interior point with Riccati, cpp/src/stagewise_*.cpp) against daqp.

Each random stagewise problem is also condensed here, in numpy, into a dense QP over the
stacked controls (the same objective, the box and the rate rows as general rows); daqp solves
that one. The stagewise solution must match daqp's and satisfy the condensed problem's KKT
conditions with the stagewise solver's own multipliers, to 1e-9 (and u agree to 1e-6).
"""

from __future__ import annotations

import numpy as np
import pytest

daqp = pytest.importorskip("daqp")
from tsr_rt import _testing  # noqa: E402

from test_qp import Qp, kkt_errors  # noqa: E402  (tests/ is on the path)

TOL = 1e-9
INF = np.inf
NX, NU = 6, 4
OPTIMAL, ITER_LIMIT, INFEASIBLE, NUMERICAL = 0, 1, 2, 3


class Stagewise:
    """One stagewise problem (stagewise_qp.hpp's form) and its condensed dense twin."""

    def __init__(self, A, B, c, Q, QN, R, S, q, r, lb, ub, lo, hi, x0, p0):
        self.__dict__.update(A=A, B=B, c=c, Q=Q, QN=QN, R=R, S=S, q=q, r=r, lb=lb, ub=ub,
                             lo=lo, hi=hi, x0=x0, p0=p0)
        self.N = len(A)

    def solve(self, **kw):
        return _testing.stagewise_qp_solve(
            np.vstack(self.A), np.vstack(self.B), self.Q, self.QN, self.R, self.S, self.q, self.r,
            self.lb, self.ub, self.x0, self.p0, lo=self.lo, hi=self.hi, c=self.c, **kw)

    def condensed(self) -> Qp:
        """x = x_free + G u; cost in u alone (constants dropped)."""
        N, n = self.N, NU * self.N
        xf = [self.x0]
        G = [np.zeros((NX, n))]
        for k in range(N):
            ck = self.c[k] if self.c is not None else 0.0
            xf.append(self.A[k] @ xf[k] + ck)
            Gk = self.A[k] @ G[k]
            Gk[:, NU * k:NU * (k + 1)] += self.B[k]
            G.append(Gk)
        H = np.zeros((n, n))
        g = np.zeros(n)
        for k in range(1, N + 1):
            W = self.QN if k == N else self.Q
            H += G[k].T @ W @ G[k]
            g += G[k].T @ (W @ xf[k] + self.q[k])
        # increments: D u - e, e = [p0, 0, ...]; cost 1/2 (Du - e)' R (Du - e) per block
        D = np.eye(n) - np.eye(n, k=-NU)
        Rb = np.kron(np.eye(N), self.R)
        e = np.zeros(n)
        e[:NU] = self.p0
        H += D.T @ Rb @ D + np.kron(np.eye(N), self.S)
        g += -D.T @ Rb @ e + self.r.reshape(-1)
        if self.lo is not None:
            Ar = np.zeros((N, n))
            for k in range(N):
                Ar[k, NU * k] = 1.0
                if k > 0:
                    Ar[k, NU * (k - 1)] = -1.0
            lbA = self.lo.copy()
            ubA = self.hi.copy()
            lbA[0] += self.p0[0]
            ubA[0] += self.p0[0]
        else:
            Ar, lbA, ubA = np.zeros((0, n)), np.zeros(0), np.zeros(0)
        return Qp(0.5 * (H + H.T), g, self.lb.reshape(-1), self.ub.reshape(-1), Ar, lbA, ubA)


def random_problem(rng, N, rows=True, defects=True, tight=1.0):
    """Stable-ish random dynamics, PSD state weights, PD R; bounds that bind (tight scales
    them down) and rate rows around a feasible sequence."""
    A = []
    for _ in range(N):
        Ak = np.eye(NX) + 0.1 * rng.standard_normal((NX, NX))
        A.append(Ak / max(1.0, np.max(np.abs(np.linalg.eigvals(Ak)))) * 1.02)  # spectral radius <= 1.02
    B = [0.3 * rng.standard_normal((NX, NU)) for _ in range(N)]
    c = [0.05 * rng.standard_normal(NX) for _ in range(N)] if defects else None
    M = rng.standard_normal((NX, NX))
    Q = M @ M.T / NX * rng.uniform(0.1, 3.0)
    Q[:, 0] = Q[0, :] = 0.0  # a singular (PSD only) state weight
    QN = 2.0 * Q + np.eye(NX)
    Mr = rng.standard_normal((NU, NU))
    R = Mr @ Mr.T / NU + 0.05 * np.eye(NU)
    S = np.diag(rng.uniform(0.0, 1.0, NU)) * (rng.random() < 0.5)
    q = rng.standard_normal((N + 1, NX))
    r = rng.standard_normal((N, NU))
    lb = -tight * rng.uniform(0.05, 1.0, (N, NU))
    ub = tight * rng.uniform(0.05, 1.0, (N, NU))
    lb[rng.random((N, NU)) < 0.1] = -INF
    ub[rng.random((N, NU)) < 0.1] = INF
    x0 = rng.standard_normal(NX)
    p0 = np.clip(rng.standard_normal(NU) * 0.1, np.where(np.isfinite(lb[0]), lb[0], -1),
                 np.where(np.isfinite(ub[0]), ub[0], 1))
    p0[0] = 0.0  # u[0] = 0 throughout is feasible: every box holds 0
    lo = hi = None
    if rows:
        step = rng.uniform(0.02, 0.3, N) * tight
        lo, hi = -step, step
    return Stagewise(A, B, c, Q, QN, R, S, q, r, lb, ub, lo, hi, x0, p0)


def check(p: Stagewise, label, failures, **solve_options):
    res = p.solve(**solve_options)
    dense = p.condensed()
    flag, z_ref = dense.daqp()
    assert flag == 1, f"{label}: daqp exitflag {flag}"
    assert res["status"] == OPTIMAL, f"{label}: status {res['status']} after {res['iterations']} it."
    z = res["u"].reshape(-1)
    y = np.concatenate([res["y_box"].reshape(-1), res["y_rate"] if p.lo is not None else []])
    k = kkt_errors(dense, z, y)
    err = np.max(np.abs(z - z_ref)) / max(1.0, np.max(np.abs(z_ref)))
    # KKT to 1e-9 with the solver's own multipliers; the controls agree with daqp's to 1e-6
    # (an interior point stops at its tolerance, and on a flat direction of the objective a
    # KKT residual of 1e-10 leaves the point itself less determined)
    if max(k.values()) > TOL or err > 1e-6:
        failures.append(f"{label}: |u - u_daqp| = {err:.2e}, kkt {k}")
    # x is the simulated trajectory of u (the dynamics hold exactly)
    x = [p.x0]
    for j in range(p.N):
        x.append(p.A[j] @ x[j] + p.B[j] @ res["u"][j] + (p.c[j] if p.c is not None else 0.0))
    assert np.max(np.abs(np.array(x) - res["x"])) <= 1e-9 * max(1.0, np.max(np.abs(x)))
    return res, k


# The solver's three ways to the solution: the interior point alone (no polish), with the
# active-set polish near the solution (the default), and first from the zero step's active set
# (warm; on a random problem that guess is arbitrary, so this is the wrong-guess path).
WAYS = {"interior point": dict(polish_rounds=0), "polish": {}, "warm": dict(warm=True)}


@pytest.mark.parametrize("way", WAYS)
@pytest.mark.parametrize("rows", [True, False])
def test_random_stagewise_against_daqp(rows, way):
    rng = np.random.default_rng(12 + rows)
    failures, active, its = [], 0, []
    for case in range(60):
        N = int(rng.choice([1, 2, 5, 10, 30, 60]))
        p = random_problem(rng, N, rows=rows, defects=case % 2 == 0, tight=rng.choice([0.1, 0.5, 2.0]))
        res, _ = check(p, f"case {case} N={N}", failures, **WAYS[way])
        its.append(res["iterations"])
        yb = np.abs(res["y_box"]) > 1e-6
        active += int(yb.any())
        if rows:
            active += int((np.abs(res["y_rate"]) > 1e-6).any())
    assert not failures, "\n".join(failures)
    assert active >= 40, f"too few problems with active constraints ({active}): the test would be weak"
    # the iteration count does not grow with N (the point of the method)
    assert max(its) <= 40, its


def shifted_to(p: Stagewise, res) -> Stagewise:
    """The same QP in the variables v = u - u*, xi = x - x* around its solution (u*, x*), as the
    controller's QP is posed around its plan: v = 0 is its solution, and the constraints active at
    the solution are those that v = 0 meets with equality."""
    N, us, xs = p.N, res["u"], res["x"]
    prev = np.vstack([p.p0, us[:-1]])
    inc = us - prev  # the increments u*_k - u*_{k-1}
    r = p.r + us @ p.S.T + inc @ p.R.T
    r[:-1] -= inc[1:] @ p.R.T  # u_k is also the previous control of stage k+1
    q = p.q + np.vstack([np.zeros(NX)] + [xs[k] @ p.Q.T for k in range(1, N)] + [xs[N] @ p.QN.T])
    lo = hi = None
    if p.lo is not None:
        lo, hi = p.lo - inc[:, 0], p.hi - inc[:, 0]
    return Stagewise(p.A, p.B, None, p.Q, p.QN, p.R, p.S, q, r, p.lb - us, p.ub - us, lo, hi,
                     np.zeros(NX), np.zeros(NU))


@pytest.mark.parametrize("rows", [True, False])
def test_warm_start_from_the_solutions_active_set(rows):
    """Posed around its own solution (the controller's situation after a perfect prediction),
    a QP with active bounds and rate rows is solved by the warm start in one factorisation, to
    daqp's solution; with the initial state moved (the active set changes), warm and cold agree
    with daqp as well."""
    rng = np.random.default_rng(30 + rows)
    failures, its, moved_its = [], [], []
    for case in range(20):
        N = int(rng.choice([2, 10, 30, 60]))
        p = random_problem(rng, N, rows=rows, defects=True, tight=0.5)
        res, _ = check(p, f"case {case} N={N}", failures)
        sp = shifted_to(p, res)
        warm, _ = check(sp, f"case {case} N={N} shifted, warm", failures, warm=True)
        assert np.max(np.abs(warm["u"])) <= 1e-9 * max(1.0, np.max(np.abs(res["u"])))
        its.append(warm["iterations"])
        sp.x0 = 0.05 * rng.standard_normal(NX)
        moved, _ = check(sp, f"case {case} N={N} shifted and moved, warm", failures, warm=True)
        check(sp, f"case {case} N={N} shifted and moved, cold", failures)
        moved_its.append(moved["iterations"])
    assert not failures, "\n".join(failures)
    assert its == [1] * len(its), its
    assert np.median(moved_its) < 9, moved_its  # the cold interior point's median on these is 9-13


def test_all_bounds_active():
    """Every control sits at a bound: a gradient that pushes each component out of its box."""
    rng = np.random.default_rng(3)
    p = random_problem(rng, 8, rows=False, defects=False)
    p.Q = np.zeros((NX, NX))
    p.QN = np.zeros((NX, NX))
    p.q[:] = 0.0
    p.r = 1e3 * np.sign(rng.standard_normal((8, NU)))
    p.lb[:] = -0.5
    p.ub[:] = 0.5
    failures = []
    res, _ = check(p, "all active", failures)
    assert not failures, failures
    expected = np.where(p.r > 0, -0.5, 0.5)
    assert np.max(np.abs(res["u"] - expected)) <= 1e-10
    assert np.all(np.abs(res["y_box"]) > 1.0)


def test_equal_bounds():
    """lb == ub on some components (a fixed control): an empty interior is handled."""
    rng = np.random.default_rng(4)
    p = random_problem(rng, 6, rows=True, defects=True)
    p.lb[:, 2] = p.ub[:, 2] = 0.1
    failures = []
    res, _ = check(p, "equal bounds", failures)
    assert not failures, failures
    assert np.max(np.abs(res["u"][:, 2] - 0.1)) <= 1e-9


@pytest.mark.parametrize("fixed", [(1, 2, 3), (0,), (0, 2)], ids=["thrust", "dl", "dl+tau_y"])
def test_fixed_components_are_eliminated(fixed):
    """lb == ub on whole channels at every stage (tether-only control: thrust bounds 0; dl_max = 0
    fixes dl under its rate rows): against daqp, KKT to 1e-9 with the multipliers the solver
    reports for the fixed components, and no more iterations than the free problems take."""
    rng = np.random.default_rng(40 + len(fixed))
    failures, its = [], []
    for case in range(12):
        N = int(rng.choice([2, 10, 30, 60]))
        p = random_problem(rng, N, rows=case % 2 == 0, defects=case % 3 == 0)
        for j in fixed:
            v = 0.0 if j == 0 else float(rng.uniform(-0.05, 0.05))
            p.lb[:, j] = p.ub[:, j] = v
        p.p0[list(fixed)] = p.lb[0, list(fixed)]
        res, _ = check(p, f"case {case} N={N}", failures)
        its.append(res["iterations"])
        assert np.max(np.abs(res["u"][:, list(fixed)] - p.lb[:, list(fixed)])) == 0.0
    assert not failures, "\n".join(failures)
    assert max(its) <= 30, its


def test_degenerate_hessian_direction():
    """Q = Q_N = 0 and S = 0, R almost singular (1e-8 in one direction), no bounds on that
    direction: the reduced Hessian is barely definite, the solution still exact."""
    rng = np.random.default_rng(5)
    p = random_problem(rng, 10, rows=True, defects=False)
    p.Q = np.zeros((NX, NX))
    p.QN = np.zeros((NX, NX))
    V, _ = np.linalg.qr(rng.standard_normal((NU, NU)))
    p.R = V @ np.diag([1.0, 1.0, 1.0, 1e-8]) @ V.T
    p.S = np.zeros((NU, NU))
    p.r = 1e-9 * rng.standard_normal((10, NU))
    failures = []
    check(p, "degenerate", failures)
    assert not failures, failures


def test_infeasible_rate_rows():
    """The rate rows cannot reach the box: u_2[0] must be >= 1 but u[0] starts at 0 and moves
    at most 0.1 a stage: proved infeasible before any iteration."""
    rng = np.random.default_rng(6)
    p = random_problem(rng, 3, rows=True)
    p.p0[:] = 0.0
    p.lb[:, 0] = 0.0
    p.lb[2, 0] = 1.0
    p.ub[:, 0] = 2.0
    p.lo[:] = -0.1
    p.hi[:] = 0.1
    res = p.solve()
    assert res["status"] == INFEASIBLE and res["iterations"] == 0
    flag, _ = p.condensed().daqp(expect_feasible=False)
    assert flag < 0  # daqp agrees
    # one more stage of reach makes it feasible: then it solves
    p.hi[:] = 0.5
    assert p.solve()["status"] == OPTIMAL
    # lo > hi on one row, and a crossed box
    p.lo[1], p.hi[1] = 0.2, 0.1
    assert p.solve()["status"] == INFEASIBLE
    p = random_problem(rng, 3, rows=False)
    p.lb[1, 3], p.ub[1, 3] = 1.0, 0.5
    assert p.solve()["status"] == INFEASIBLE


def test_iteration_cap_and_bad_input():
    rng = np.random.default_rng(7)
    p = random_problem(rng, 20, rows=True, tight=0.1)
    res = p.solve(max_iter=2)
    assert res["status"] == ITER_LIMIT and res["iterations"] == 2
    p.q[3, 1] = np.nan
    assert p.solve()["status"] == 4
    p = random_problem(rng, 5, rows=False)
    p.R = -np.eye(NU)  # not positive definite: the Riccati block fails
    p.S = np.zeros((NU, NU))
    p.Q = np.zeros((NX, NX))
    p.QN = np.zeros((NX, NX))
    assert p.solve()["status"] == NUMERICAL


def test_controller_paths_from_python():
    """The Python face: qp_path picks the path (auto by N), both give the same controls, and
    last_qp exists on the dense path only."""
    import dataclasses

    import tsr_rt
    from tsr_rt import schema
    from tsr_rt.sim.plant import Plant

    s = dataclasses.replace(tsr_rt.Scenario.recommended(), N=12)
    assert tsr_rt.Controller(dataclasses.replace(s, N=schema.STAGEWISE_FROM_N - 1)).qp_path == 1
    assert tsr_rt.Controller(dataclasses.replace(s, N=schema.STAGEWISE_FROM_N)).qp_path == 2
    dense = tsr_rt.Controller(dataclasses.replace(s, qp_path=1))
    stage = tsr_rt.Controller(dataclasses.replace(s, qp_path=2))
    assert (dense.qp_path, stage.qp_path) == (1, 2)
    plant = Plant(s)
    sig, w = np.array([0.3, -0.2, 0.25]), np.array([0.05, -0.06, 0.04])
    worst = 0.0
    for _ in range(200):
        u, info = dense.step(sig, w)
        u2, info2 = stage.step(sig, w)
        assert info.status == info2.status == 0
        worst = max(worst, float(np.max(np.abs(u - u2))))
        sig, w = plant.advance(sig, w, u)
    assert worst <= 1e-6, worst
    dense.feedback(sig, w)
    assert dense.last_qp()[0].shape == (4 * s.N, 4 * s.N)
    stage.feedback(sig, w)
    with pytest.raises(RuntimeError, match="dense path only"):
        stage.last_qp()


def test_degenerate_bounds_cost_the_warm_polish_no_rounds() -> None:
    """The paper scenario at N = 20 nears its thrust bound from 80 s on: the warm start's guess
    holds bounds whose multipliers are 0 at the solution, and rounding gave some of them the
    wrong sign (4e-12 to 1e-11). The polish dropped them one a round, and the QPs of 90-120 s
    took 4 and 5 factorisations; a multiplier that small is now zeroed and the bound kept
    (stagewise_polish.cpp). The plant and controller are the product's own."""
    import dataclasses

    import tsr_rt
    from tsr_rt.sim.simulate import simulate

    r = simulate(dataclasses.replace(tsr_rt.Scenario.paper(), N=20, qp_path=2), duration=130.0)
    it = np.asarray(r.qp_iterations)[800:]
    assert np.all(np.asarray(r.status) == 0)
    assert it.max() <= 3, np.bincount(it).tolist()
