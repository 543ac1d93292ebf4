"""Randomised and targeted tests of the dense Goldfarb-Idnani QP solver (tsr_rt._testing.DenseQp).

Problem:  min 1/2 z'Hz + g'z   s.t.  lb <= z <= ub,  lbA <= A z <= ubA.

Reference values come only from daqp (an independent dual active-set solver) and from KKT
checks computed here from the problem data; the solver under test is never its own reference.
Every random draw uses a fixed seed.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

daqp = pytest.importorskip("daqp")
from tsr_rt import _testing  # noqa: E402 (after the optional peers above)

OPTIMAL, ITER_LIMIT, INFEASIBLE, NUM_FAIL, INVALID = 0, 1, 2, 3, 4
TOL = 1e-9  # agreement with daqp and KKT residuals (relative)
N_MAX, M_MAX = 200, 600
INF = np.inf


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------
def new_solver():
    return _testing.DenseQp(N_MAX, M_MAX)


def rand_spd(rng, n, cond=30.0):
    """Symmetric positive definite with eigenvalues spread over [1/sqrt(cond), sqrt(cond)]."""
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    ev = np.logspace(-0.5, 0.5, n) ** (np.log10(cond)) if n > 1 else np.ones(1)
    rng.shuffle(ev)
    h = (q * ev) @ q.T
    return 0.5 * (h + h.T)


def small_n(rng):
    """Mostly small sizes: 4..15 with high probability, up to 40 otherwise."""
    return int(rng.integers(4, 16)) if rng.random() < 0.8 else int(rng.integers(16, 41))


class Qp:
    __slots__ = ("H", "g", "lb", "ub", "A", "lbA", "ubA")

    def __init__(self, H, g, lb, ub, A, lbA, ubA):
        n = len(g)
        self.H = np.asfortranarray(H, dtype=float)
        self.g = np.asarray(g, dtype=float)
        self.lb = np.asarray(lb, dtype=float)
        self.ub = np.asarray(ub, dtype=float)
        self.A = np.asfortranarray(np.asarray(A, dtype=float).reshape(-1, n))
        self.lbA = np.asarray(lbA, dtype=float)
        self.ubA = np.asarray(ubA, dtype=float)

    @property
    def n(self):
        return len(self.g)

    @property
    def m(self):
        return self.A.shape[0]

    def solve(self, solver, warm=False, max_iter=1000):
        return solver.solve(self.H, self.g, self.lb, self.ub, self.A, self.lbA, self.ubA,
                            warm_start=warm, max_iter=max_iter)

    def daqp(self, expect_feasible=True):
        """(exitflag, x) from daqp with tight tolerances. Equal bounds are passed as equalities.
        On a problem built to be feasible a too tight primal tolerance can make daqp give up
        on a degenerate vertex; then the tolerance is relaxed step by step (never above 1e-9).
        """
        bu = np.concatenate([self.ub, self.ubA])
        bl = np.concatenate([self.lb, self.lbA])
        sense = np.where((bu == bl) & np.isfinite(bu), 5, 0).astype(np.int32)
        for ptol in (1e-12, 1e-11, 1e-10, 1e-9):
            x, _, flag, _ = daqp.solve(self.H, self.g, np.ascontiguousarray(self.A), bu, bl,
                                       sense.copy(), primal_tol=ptol, dual_tol=1e-13,
                                       iter_limit=100000)
            if flag == -6:  # daqp: "overdetermined" equality set; retry them as two-sided rows
                x, _, flag, _ = daqp.solve(self.H, self.g, np.ascontiguousarray(self.A), bu, bl,
                                           np.zeros_like(sense), primal_tol=ptol,
                                           dual_tol=1e-13, iter_limit=100000)
            if flag == 1 or not expect_feasible:
                break
        if flag == -6 and expect_feasible:
            # consistent but dependent equalities: give daqp a maximal independent subset
            # (the others are implied by it) and leave the rest unbounded
            N = np.vstack([np.eye(self.n), self.A])
            keep = []
            for i in np.flatnonzero(bu == bl):
                if np.linalg.matrix_rank(N[keep + [i]], tol=1e-9 * np.abs(N).max()) > len(keep):
                    keep.append(i)
                else:
                    bu[i], bl[i], sense[i] = INF, -INF, 0
            x, _, flag, _ = daqp.solve(self.H, self.g, np.ascontiguousarray(self.A), bu, bl,
                                       sense, primal_tol=1e-11, dual_tol=1e-13,
                                       iter_limit=100000)
        if flag == -6 and not expect_feasible:
            # daqp always treats lb == ub as an equality and refuses a dependent equality set.
            # Widen the equalities slightly: if this relaxation is infeasible, so is the problem.
            eq = bu == bl
            w = 1e-9 * np.maximum(1.0, np.abs(bu[eq]))
            bu[eq] += w
            bl[eq] -= w
            x, _, flag, _ = daqp.solve(self.H, self.g, np.ascontiguousarray(self.A), bu, bl,
                                       np.zeros_like(sense), primal_tol=1e-12, dual_tol=1e-13,
                                       iter_limit=100000)
        return flag, np.asarray(x)


def kkt_errors(p: Qp, z, y, inactive: float = 1e-6):
    """Relative KKT residuals: primal feasibility, stationarity, dual sign / complementarity.
    inactive: the relative slack beyond which a constraint is clearly inactive (its multiplier
    must be 0); a float solution sits on its bounds only to float's rounding."""
    n = p.n
    N = np.vstack([np.eye(n), p.A])  # constraint normals a_i as rows
    lo = np.concatenate([p.lb, p.lbA])
    hi = np.concatenate([p.ub, p.ubA])
    az = N @ z
    zs = max(1.0, np.max(np.abs(z)))
    scale_c = np.maximum(1.0, np.abs(N).sum(axis=1) * zs)  # size of a_i'z terms
    with np.errstate(invalid="ignore"):
        s_lo = np.where(np.isfinite(lo), az - lo, INF) / scale_c  # >= 0 if satisfied
        s_hi = np.where(np.isfinite(hi), hi - az, INF) / scale_c
    primal = max(0.0, -np.min(s_lo), -np.min(s_hi))
    r = p.H @ z + p.g - N.T @ y
    scale_s = max(1.0, np.max(np.abs(p.H @ z)), np.max(np.abs(p.g)),
                  np.max(np.abs(N * y[:, None])))
    stat = np.max(np.abs(r)) / scale_s
    ys = y / scale_s
    yp, ym = np.maximum(ys, 0.0), np.maximum(-ys, 0.0)
    # y > 0 needs an active lower side, y < 0 an active upper side; both give complementarity.
    with np.errstate(invalid="ignore"):
        comp_lo = np.where(yp > 0, yp * np.minimum(s_lo, 1e300), 0.0)
        comp_hi = np.where(ym > 0, ym * np.minimum(s_hi, 1e300), 0.0)
    comp = max(np.max(np.abs(comp_lo)), np.max(np.abs(comp_hi)))
    # sign: a multiplier on a side that is absent (infinite) or clearly inactive must be 0
    inactive_lo = s_lo > inactive
    inactive_hi = s_hi > inactive
    sign = max(np.max(np.where(inactive_lo, yp, 0.0)), np.max(np.where(inactive_hi, ym, 0.0)))
    return dict(primal=primal, stat=stat, comp=comp, sign=sign)


def check_feasible(p: Qp, solver, label, failures, tol=TOL, max_iter=1000, use_daqp=True):
    """Status optimal, KKT to tol, and (if use_daqp) z equal to daqp's to tol."""
    if use_daqp:
        flag, x_ref = p.daqp()
        assert flag == 1, f"{label}: daqp exitflag {flag} on a problem built to be feasible"
    st, z, y, it = p.solve(solver, max_iter=max_iter)
    if st != OPTIMAL:
        failures.append(f"{label}: status {st} (expected 0), n={p.n} m={p.m}")
        return None
    if not use_daqp:
        x_ref = z
    err_z = np.max(np.abs(z - x_ref)) / max(1.0, np.max(np.abs(x_ref)))
    k = kkt_errors(p, z, y)
    bad = {key: v for key, v in k.items() if not v <= tol}
    if not err_z <= tol or bad:
        failures.append(f"{label}: n={p.n} m={p.m} |z-z_daqp|={err_z:.2e} kkt={k}")
    return it


def check_infeasible(p: Qp, solver, label, failures):
    flag, _ = p.daqp(expect_feasible=False)
    assert flag == -1, f"{label}: daqp exitflag {flag}, problem was built to be infeasible"
    st, _, _, _ = p.solve(solver)
    if st != INFEASIBLE:
        failures.append(f"{label}: status {st} (expected 2), n={p.n} m={p.m}")


def report(failures, total, name):
    msg = f"{name}: {len(failures)}/{total} failed\n" + "\n".join(failures[:15])
    assert not failures, msg


# --------------------------------------------------------------------------------------
# generators (each returns a Qp; feasible ones contain the point zf)
# --------------------------------------------------------------------------------------
def box_around(rng, zf, p_inf=0.0):
    n = len(zf)
    lb = zf - rng.uniform(0.05, 2.0, n)
    ub = zf + rng.uniform(0.05, 2.0, n)
    lb[rng.random(n) < p_inf] = -INF
    ub[rng.random(n) < p_inf] = INF
    return lb, ub


def rows_around(rng, A, zf, p_inf=0.0, p_tight=0.0):
    m = A.shape[0]
    az = A @ zf
    lbA = az - rng.uniform(0.0, 2.0, m)
    ubA = az + rng.uniform(0.0, 2.0, m)
    tight = rng.random(m) < p_tight
    lbA[tight] = az[tight]
    lbA[rng.random(m) < p_inf] = -INF
    ubA[rng.random(m) < p_inf] = INF
    return lbA, ubA


def gen_generic(rng, n=None, p_inf=0.1):
    n = n or small_n(rng)
    m = int(rng.integers(0, 2 * n + 1))
    H = rand_spd(rng, n)
    zf = rng.standard_normal(n)
    lb, ub = box_around(rng, zf, p_inf)
    A = rng.standard_normal((m, n))
    lbA, ubA = rows_around(rng, A, zf, p_inf)
    g = rng.standard_normal(n) * rng.choice([0.3, 3.0, 10.0])
    return Qp(H, g, lb, ub, A, lbA, ubA)


def gen_duplicate(rng):
    p = gen_generic(rng)
    n, m = p.n, p.m
    rows, lo, hi = [p.A], [p.lbA], [p.ubA]
    if m > 0:
        idx = rng.integers(0, m, int(rng.integers(1, m + 1)))
        kind = rng.integers(0, 4, len(idx))
        for i, kd in zip(idx, kind):
            a, l, u = p.A[i], p.lbA[i], p.ubA[i]
            if kd == 0:  # exact copy, same bounds
                rows.append(a[None]), lo.append([l]), hi.append([u])
            elif kd == 1:  # copy with looser bounds
                rows.append(a[None]), lo.append([l - 0.5]), hi.append([u + 0.5])
            elif kd == 2:  # negated copy
                rows.append(-a[None]), lo.append([-u]), hi.append([-l])
            else:  # scaled copy
                s = rng.uniform(0.1, 10.0)
                rows.append(s * a[None]), lo.append([s * l]), hi.append([s * u])
    # general rows that duplicate simple bounds
    for j in rng.integers(0, n, int(rng.integers(1, n + 1))):
        e = np.zeros((1, n))
        e[0, j] = rng.choice([1.0, 2.0, -1.0])
        l, u = p.lb[j], p.ub[j]
        if e[0, j] < 0:
            l, u = -u, -l
        s = abs(e[0, j])
        rows.append(e), lo.append([s * l]), hi.append([s * u])
    return Qp(p.H, p.g, p.lb, p.ub, np.vstack(rows), np.concatenate(lo), np.concatenate(hi))


def gen_equality(rng):
    n = small_n(rng)
    H = rand_spd(rng, n)
    zf = rng.standard_normal(n)
    lb, ub = box_around(rng, zf, 0.05)
    ne_b = int(rng.integers(1, n // 2 + 1))
    jb = rng.choice(n, ne_b, replace=False)
    lb[jb] = ub[jb] = zf[jb]
    m = int(rng.integers(1, n + 1))
    A = rng.standard_normal((m, n))
    lbA, ubA = rows_around(rng, A, zf, 0.05)
    ne_r = int(rng.integers(1, max(2, n - ne_b)))
    ir = rng.choice(m, min(ne_r, m), replace=False)
    lbA[ir] = ubA[ir] = A[ir] @ zf
    g = rng.standard_normal(n) * 3.0
    return Qp(H, g, lb, ub, A, lbA, ubA)


def gen_all_active(rng):
    """Optimum at a vertex of the box, unconstrained minimiser far outside; optional rows
    through that vertex (weakly active) or far away (inactive)."""
    n = small_n(rng)
    H = rand_spd(rng, n)
    lb = -rng.uniform(0.1, 2.0, n)
    ub = rng.uniform(0.1, 2.0, n)
    side = rng.random(n) < 0.5
    v = np.where(side, lb, ub)
    y = np.where(side, 1.0, -1.0) * rng.uniform(5.0, 50.0, n)
    g = y - H @ v  # KKT at v with every bound active
    m = int(rng.integers(0, n + 1))
    A = rng.standard_normal((m, n))
    av = A @ v
    lbA = av - rng.uniform(0.0, 1.0, m) * (rng.random(m) < 0.5)
    ubA = av + rng.uniform(0.0, 1.0, m) * (rng.random(m) < 0.5)
    return Qp(H, g, lb, ub, A, lbA, ubA)


def gen_lincomb(rng):
    n = small_n(rng)
    H = rand_spd(rng, n)
    zf = rng.standard_normal(n)
    lb, ub = box_around(rng, zf, 0.2)
    k = int(rng.integers(1, n))
    A1 = rng.standard_normal((k, n))
    nc = int(rng.integers(1, 2 * n + 1))
    C = rng.standard_normal((nc, k))
    if rng.random() < 0.5:
        # optimum at zf: base rows active at their lower bound with positive multipliers;
        # nonnegative combinations are implied and tight (weakly active, degenerate vertex)
        C = np.abs(C) * (rng.random((nc, k)) < 0.6)
        A = np.vstack([A1, C @ A1])
        az = A @ zf
        lbA = az.copy()
        ubA = az + rng.uniform(0.1, 2.0, len(az))
        ubA[rng.random(len(az)) < 0.3] = INF
        y = np.zeros(n + len(az))
        y[n:n + k] = rng.uniform(0.5, 5.0, k)
        g = -H @ zf + A.T @ y[n:]
    else:
        A = np.vstack([A1, C @ A1])
        lbA, ubA = rows_around(rng, A, zf, 0.2, p_tight=0.3)
        g = rng.standard_normal(n) * 3.0
    perm = rng.permutation(A.shape[0])
    return Qp(H, g, lb, ub, A[perm], lbA[perm], ubA[perm])


def gen_dependent_equalities(rng):
    """Base rows plus many linear combinations of them, about half of all rows equalities
    through zf (an over-determined but consistent equality set), the rest one- or two-sided.
    In half the cases |zf| ~ 100 and the base rows are orthogonal to zf, so the row bounds are
    near zero by cancellation (|b| << sum_l |a_l z_l|): rounding in a'z then exceeds a
    tolerance relative to |b| alone."""
    n = int(rng.integers(4, 30))
    H = rand_spd(rng, n)
    big = rng.random() < 0.5
    zf = rng.standard_normal(n) * (100.0 if big else 1.0)
    lb, ub = box_around(rng, zf, 0.2)
    k = int(rng.integers(1, n + 1))
    A1 = rng.standard_normal((k, n))
    if big:
        A1 -= np.outer(A1 @ zf, zf) / (zf @ zf)
    C = rng.standard_normal((int(rng.integers(1, 3 * n)), k)) * rng.choice([1.0, 10.0])
    A = np.vstack([A1, C @ A1])
    az = A @ zf
    lbA, ubA = az.copy(), az.copy()
    loose = rng.random(len(az)) < 0.5
    lbA[loose] -= 1.0
    ubA[loose] += rng.choice([1.0, INF])
    g = rng.standard_normal(n) * 3.0
    perm = rng.permutation(len(az))
    return Qp(H, g, lb, ub, A[perm], lbA[perm], ubA[perm])


def gen_integer_ties(rng):
    """Small integer data (H = I, integer diagonal, or B B' + I with B in {-1,0,1}): exact ties
    between step lengths, exact zeros in the factors, many degenerate vertices."""
    n = int(rng.integers(4, 12))
    kind = rng.integers(0, 3)
    if kind == 0:
        H = np.eye(n)
    elif kind == 1:
        H = np.diag(rng.integers(1, 4, n).astype(float))
    else:
        B = rng.integers(-1, 2, (n, n)).astype(float)
        H = B @ B.T + np.eye(n)
    m = int(rng.integers(0, 2 * n + 1))
    A = rng.integers(-1, 2, (m, n)).astype(float)
    lb = -rng.integers(0, 3, n).astype(float)  # z = 0 is feasible
    ub = rng.integers(0, 3, n).astype(float)
    lbA = -rng.integers(0, 3, m).astype(float)
    ubA = rng.integers(0, 3, m).astype(float)
    lbA[rng.random(m) < 0.3] = -INF
    ubA[rng.random(m) < 0.3] = INF
    g = rng.integers(-6, 7, n).astype(float)
    return Qp(H, g, lb, ub, A, lbA, ubA)


def gen_infinite(rng):
    p = gen_generic(rng, p_inf=0.5)
    n = p.n
    lb, ub = p.lb.copy(), p.ub.copy()
    free = rng.random(n) < 0.2
    lb[free], ub[free] = -INF, INF
    lbA, ubA = p.lbA.copy(), p.ubA.copy()
    if p.m:
        freer = rng.random(p.m) < 0.2
        lbA[freer], ubA[freer] = -INF, INF
    return Qp(p.H, p.g, lb, ub, p.A, lbA, ubA)


def gen_infeasible(rng, kind):
    n = small_n(rng)
    H = rand_spd(rng, n)
    zf = rng.standard_normal(n)
    lb, ub = box_around(rng, zf, 0.1)
    m = int(rng.integers(0, n + 1))
    A = rng.standard_normal((m, n))
    lbA, ubA = rows_around(rng, A, zf, 0.1)
    g = rng.standard_normal(n) * 3.0
    a = rng.standard_normal(n)
    extra_A, extra_l, extra_u = [], [], []
    if kind == "contradictory_rows":  # a'z >= c + d and s*a'z <= s*c
        c, d, s = a @ zf, rng.uniform(1e-3, 1.0), rng.uniform(0.2, 5.0)
        extra_A += [a, s * a]
        extra_l += [c + d, -INF]
        extra_u += [INF, s * c]
    elif kind == "crossed_bounds":
        j = int(rng.integers(0, n))
        lb[j], ub[j] = zf[j] + 0.1, zf[j] - rng.uniform(0.0, 1.0)
    elif kind == "crossed_rows":
        c = a @ zf
        extra_A += [a]
        extra_l += [c + 0.5]
        extra_u += [c - rng.uniform(0.0, 1.0)]
    elif kind == "unreachable_row":  # a'z >= more than the maximum of a'z over the box
        lbf, ubf = np.where(np.isfinite(lb), lb, zf - 1), np.where(np.isfinite(ub), ub, zf + 1)
        lb, ub = lbf, ubf
        vmax = np.sum(np.maximum(a * lb, a * ub))
        if rng.random() < 0.5:
            extra_A += [a]
            extra_l += [vmax + rng.uniform(1e-3, 1.0)]
            extra_u += [INF]
        else:
            extra_A += [-a]
            extra_l += [-INF]
            extra_u += [-vmax - rng.uniform(1e-3, 1.0)]
    elif kind == "combination":  # r1 >= b1, r2 >= b2, r1 + r2 <= b1 + b2 - d (dependent)
        a2 = rng.standard_normal(n)
        b1, b2, d = a @ zf, a2 @ zf, rng.uniform(1e-3, 1.0)
        w1, w2 = rng.uniform(0.2, 3.0, 2)
        extra_A += [a, a2, w1 * a + w2 * a2]
        extra_l += [b1, b2, -INF]
        extra_u += [INF, INF, w1 * b1 + w2 * b2 - d]
    elif kind == "equalities":  # bound z_j = c and row e_j'z = c + d
        j = int(rng.integers(0, n))
        lb[j] = ub[j] = zf[j]
        e = np.zeros(n)
        e[j] = 1.0
        extra_A += [e + 0.0 * a]
        d = rng.uniform(1e-3, 1.0)
        extra_l += [zf[j] + d]
        extra_u += [zf[j] + d]
    else:
        raise ValueError(kind)
    if extra_A:
        A = np.vstack([A, np.array(extra_A)])
        lbA = np.concatenate([lbA, extra_l])
        ubA = np.concatenate([ubA, extra_u])
        perm = rng.permutation(A.shape[0])
        A, lbA, ubA = A[perm], lbA[perm], ubA[perm]
    return Qp(H, g, lb, ub, A, lbA, ubA)


# --------------------------------------------------------------------------------------
# random classes
# --------------------------------------------------------------------------------------
FEASIBLE_CLASSES = {
    # name: (generator, count, seed)
    "generic": (gen_generic, 3000, 1),
    "duplicate_rows": (gen_duplicate, 1200, 2),
    "equalities": (gen_equality, 1200, 3),
    "all_bounds_active": (gen_all_active, 1000, 4),
    "linear_combinations": (gen_lincomb, 1200, 5),
    "infinite_bounds": (gen_infinite, 1000, 6),
    "integer_ties": (gen_integer_ties, 2000, 8),
    "dependent_equalities": (gen_dependent_equalities, 1500, 9),
}

INFEASIBLE_KINDS = ["contradictory_rows", "crossed_bounds", "crossed_rows", "unreachable_row",
                    "combination", "equalities"]
N_INFEASIBLE_EACH = 250


@pytest.mark.parametrize("name", list(FEASIBLE_CLASSES))
def test_random_feasible(name):
    gen, count, seed = FEASIBLE_CLASSES[name]
    rng = np.random.default_rng(seed)
    solver = new_solver()
    failures = []
    for i in range(count):
        check_feasible(gen(rng), solver, f"{name}[{i}]", failures)
    report(failures, count, name)


@pytest.mark.parametrize("kind", INFEASIBLE_KINDS)
def test_random_infeasible(kind):
    rng = np.random.default_rng(100 + INFEASIBLE_KINDS.index(kind))
    solver = new_solver()
    failures = []
    for i in range(N_INFEASIBLE_EACH):
        check_infeasible(gen_infeasible(rng, kind), solver, f"{kind}[{i}]", failures)
    report(failures, N_INFEASIBLE_EACH, kind)


def test_random_large():
    """Fewer, larger problems (n = 50..200), generic and degenerate."""
    rng = np.random.default_rng(7)
    solver = new_solver()
    failures = []
    count = 0
    for n in [50, 80, 120, 200]:
        for _ in range({50: 20, 80: 12, 120: 6, 200: 3}[n]):
            m = int(rng.integers(0, n + 1))
            H = rand_spd(rng, n)
            zf = rng.standard_normal(n)
            lb, ub = box_around(rng, zf, 0.1)
            A1 = rng.standard_normal((m, n))
            A = np.vstack([A1, A1[: m // 4], rng.random((m // 4, m)) @ A1]) if m else A1
            lbA, ubA = rows_around(rng, A, zf, 0.1, p_tight=0.2)
            g = rng.standard_normal(n) * 3.0
            check_feasible(Qp(H, g, lb, ub, A, lbA, ubA), solver, f"large n={n}", failures,
                           max_iter=20000)
            count += 1
    report(failures, count, "large")


def test_random_ill_conditioned_kkt_only():
    """cond(H) = 1e6 and row norms spread over 1e-3..1e3. daqp is not a reliable reference
    here (it returns points violating constraints by O(1) with exitflag 1 on a few of these),
    so only the KKT conditions are checked; they certify the unique optimum on their own."""
    rng = np.random.default_rng(10)
    solver = new_solver()
    failures = []
    count = 1000
    for i in range(count):
        p = gen_generic(rng) if i % 2 else gen_lincomb(rng)
        sc = 10.0 ** rng.uniform(-3.0, 3.0, p.m)
        p = Qp(rand_spd(rng, p.n, cond=1e6), p.g, p.lb, p.ub, p.A * sc[:, None], p.lbA * sc,
               p.ubA * sc)
        check_feasible(p, solver, f"ill[{i}]", failures, use_daqp=False)
    report(failures, count, "ill-conditioned")


# --------------------------------------------------------------------------------------
# warm start
# --------------------------------------------------------------------------------------
def test_warm_start_sequences():
    rng = np.random.default_rng(11)
    cold, warm = new_solver(), new_solver()
    it_cold = it_warm = 0
    failures = []
    nseq, nstep = 60, 20
    for s in range(nseq):
        n = int(rng.integers(4, 31))
        base = gen_generic(rng, n=n, p_inf=0.05) if s % 2 else gen_lincomb(rng)
        g, lb, ub, lbA, ubA = base.g.copy(), base.lb.copy(), base.ub.copy(), base.lbA.copy(), \
            base.ubA.copy()
        for k in range(nstep):
            # small drift of g and of the feasible set (translated by dz: stays feasible)
            g += 0.02 * rng.standard_normal(len(g))
            dz = 0.01 * rng.standard_normal(len(lb))
            lb, ub = lb + dz, ub + dz
            lbA, ubA = lbA + base.A @ dz, ubA + base.A @ dz
            p = Qp(base.H, g, lb, ub, base.A, lbA, ubA)
            flag, x_ref = p.daqp()
            assert flag == 1
            sc, zc, yc, ic = p.solve(cold, warm=False)
            sw, zw, yw, iw = p.solve(warm, warm=True)
            it_cold += ic
            it_warm += iw
            label = f"seq {s} step {k}"
            if sc != OPTIMAL or sw != OPTIMAL:
                failures.append(f"{label}: status cold {sc} warm {sw}")
                continue
            sz = max(1.0, np.max(np.abs(x_ref)))
            e_wc = np.max(np.abs(zw - zc)) / sz
            e_wr = np.max(np.abs(zw - x_ref)) / sz
            k_w = kkt_errors(p, zw, yw)
            if not (e_wc <= TOL and e_wr <= TOL and max(k_w.values()) <= TOL):
                failures.append(f"{label}: |zw-zc|={e_wc:.2e} |zw-zdaqp|={e_wr:.2e} kkt={k_w}")
    total = nseq * nstep
    print(f"\nwarm start: {total} solves, iterations cold {it_cold} ({it_cold / total:.2f}/solve)"
          f", warm {it_warm} ({it_warm / total:.2f}/solve)")
    report(failures, total, "warm start")
    assert it_warm <= it_cold


def test_warm_start_after_size_change_and_failure():
    """A stale warm set from a different problem (or a failed solve) must not spoil the answer."""
    rng = np.random.default_rng(12)
    solver = new_solver()
    failures = []
    for i in range(200):
        p = gen_generic(rng) if i % 3 else gen_infeasible(rng, "combination")
        p.solve(solver, warm=True)
        q = gen_lincomb(rng) if i % 2 else gen_equality(rng)
        flag, x_ref = q.daqp()
        st, z, y, _ = q.solve(solver, warm=True)
        if st != OPTIMAL:
            failures.append(f"[{i}] status {st}")
            continue
        e = np.max(np.abs(z - x_ref)) / max(1.0, np.max(np.abs(x_ref)))
        k = kkt_errors(q, z, y)
        if not (e <= TOL and max(k.values()) <= TOL):
            failures.append(f"[{i}] |z-zdaqp|={e:.2e} kkt={k}")
    report(failures, 200, "warm after change")


# --------------------------------------------------------------------------------------
# statuses
# --------------------------------------------------------------------------------------
def test_iteration_limit():
    rng = np.random.default_rng(21)
    solver = new_solver()
    for _ in range(50):
        p = gen_all_active(rng)  # needs at least n >= 4 additions
        st, z, y, it = p.solve(solver, max_iter=1)
        assert st == ITER_LIMIT
        st, z, y, it = p.solve(solver)
        assert st == OPTIMAL and it >= p.n
        st, *_ = p.solve(solver, max_iter=it - 1)
        assert st == ITER_LIMIT
        st, *_ = p.solve(solver, max_iter=it)
        assert st == OPTIMAL


def test_non_pd_hessian():
    rng = np.random.default_rng(31)
    solver = new_solver()
    for _ in range(50):
        n = small_n(rng)
        p = gen_generic(rng, n=n)
        q, _ = np.linalg.qr(rng.standard_normal((n, n)))
        ev = rng.uniform(0.5, 5.0, n)
        ev[int(rng.integers(0, n))] = -rng.uniform(1e-3, 1.0)
        p.H = np.asfortranarray((q * ev) @ q.T)
        assert p.solve(solver)[0] == NUM_FAIL
    n = 6
    p = gen_generic(rng, n=n)
    p.H = np.asfortranarray(np.zeros((n, n)))
    assert p.solve(solver)[0] == NUM_FAIL
    p.H = np.asfortranarray(-np.eye(n))
    assert p.solve(solver)[0] == NUM_FAIL
    # the solver recovers on a valid problem afterwards
    p = gen_generic(rng, n=n)
    failures = []
    check_feasible(p, solver, "after failure", failures)
    report(failures, 1, "after non-PD")


def test_invalid_input():
    rng = np.random.default_rng(41)
    solver = new_solver()
    for field in ["g", "H", "A", "lb", "ub", "lbA", "ubA"]:
        for bad in [np.nan, np.inf]:
            p = gen_generic(rng, n=8)
            while p.m == 0:
                p = gen_generic(rng, n=8)
            arr = getattr(p, field).copy()
            if bad == np.inf and field in ("lb", "ub", "lbA", "ubA"):
                continue  # infinite bounds are legal
            arr.flat[int(rng.integers(0, arr.size))] = bad
            setattr(p, field, np.asfortranarray(arr) if arr.ndim == 2 else arr)
            st = p.solve(solver)[0]
            assert st == INVALID, f"{bad} in {field}: status {st}"
    # the canonical case asked for: NaN in g
    p = gen_generic(rng, n=5)
    p.g[2] = np.nan
    assert p.solve(solver)[0] == INVALID


# --------------------------------------------------------------------------------------
# small hand-made degenerate cases
# --------------------------------------------------------------------------------------
def test_handmade_degenerate():
    solver = new_solver()
    failures = []
    H = np.eye(2)
    cases = [
        # same row twice, equality
        (np.array([-3.0, -3.0]), [-5, -5], [5, 5], [[1, 1], [1, 1]], [1, 1], [1, 1]),
        # row equal to a bound, equal bounds on both
        (np.array([4.0, -1.0]), [0.5, -5], [0.5, 5], [[1, 0]], [0.5], [0.5]),
        # three rows through one point in 2-D, all tight
        (np.array([-4.0, -4.0]), [-INF, -INF], [INF, INF], [[1, 0], [0, 1], [1, 1]],
         [-INF, -INF, -INF], [1, 1, 2]),
        # equality row and bound with lb == ub making the point unique
        (np.array([1.0, 1.0]), [2, -INF], [2, INF], [[1, 1]], [3], [3]),
        # row that is (numerically) a bound duplicated with scaling
        (np.array([-10.0, 0.0]), [-1, -1], [1, 1], [[1e-3, 0], [1e3, 0]], [-1e-3, -1e3],
         [1e-3, 1e3]),
    ]
    for i, (g, lb, ub, A, lbA, ubA) in enumerate(cases):
        check_feasible(Qp(H, g, lb, ub, A, lbA, ubA), solver, f"hand[{i}]", failures)
    # regression: a partial step whose length ties with the full step (t1 == t2 up to
    # rounding) leaves the new constraint exactly at its bound; it must still be added with
    # its multiplier (dropping it broke stationarity)
    A = [[0, 1, 0, 1, 1, -1, -1, 1, -1], [0, -1, 1, 1, 0, 0, 1, 0, 0],
         [0, 0, 0, 1, 0, 0, -1, 0, 1], [-1, -1, -1, -1, -1, 0, 0, 1, 0],
         [0, -1, -1, 1, -1, 0, 0, 0, 1], [-1, 1, 1, 0, -1, 0, -1, 0, 0],
         [-1, -1, 0, 0, 0, 0, 1, -1, -1], [-1, 0, 1, 1, -1, -1, 1, -1, 1],
         [1, 0, 1, 1, 0, 1, 1, -1, -1], [0, -1, 0, -1, 0, 0, 0, 1, 0]]
    check_feasible(Qp(np.eye(9), [1, -5, 3, -2, 3, -4, -2, 3, -5], [-2, 0, -1, -2, 0, -1, -2, 0, 0],
                      [0, 2, 2, 1, 2, 2, 1, 0, 1], A,
                      [-2, -INF, -2, 0, -INF, -INF, -INF, 0, -1, -INF],
                      [2, 2, INF, 0, 1, 0, INF, 0, INF, 0]), solver, "tie", failures)
    # unconstrained / no rows at all
    check_feasible(Qp(np.eye(4) * 2, np.ones(4), [-INF] * 4, [INF] * 4, np.zeros((0, 4)), [], []),
                   solver, "free", failures)
    report(failures, len(cases) + 2, "handmade")


def test_timing_summary():
    """Not a check: prints the solve time of a mid-size problem for the record."""
    rng = np.random.default_rng(51)
    solver = new_solver()
    p = gen_generic(rng, n=40)
    t0 = time.perf_counter()
    for _ in range(20):
        p.solve(solver)
    print(f"\nn=40 m={p.m}: {(time.perf_counter() - t0) / 20 * 1e6:.0f} us per solve (incl. binding)")
