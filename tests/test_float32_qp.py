"""The float build's stagewise QP (tsr_rt._testing_f32) against daqp, in double, on the random
problems of test_stagewise_qp.

The float solver gets the problem rounded to float; daqp solves the double one, and the KKT
residuals of the float solution (with the solver's own multipliers) are evaluated in double on
the double problem. Each problem is either solved, status 0 with every residual within the
float build's acceptance tolerance (real.hpp's kIpTolAccept, read from the module), or it
returns a status: a float solution is never passed off as optimal when it is not.

Issue 24 asks for >= 99.9 % of the problems at the tolerance, and the test holds that, with 0
problems with status 0 outside the tolerance, and prints the rate. On the campaign's 2000
problems a way it is 99.95 %: 1 problem with rate rows returns status 1. It was 99.70 % before
the centring target stopped at a tenth of tol_comp (stagewise_qp.cpp): 6 problems with rate rows
at N = 30 or 60 returned status 1, their stationarity growing as float's barrier weights grew.
"""

from __future__ import annotations

import numpy as np
import pytest

daqp = pytest.importorskip("daqp")
_testing_f32 = pytest.importorskip("tsr_rt._testing_f32")
from tsr_rt import _core_f32  # noqa: E402

from test_qp import kkt_errors  # noqa: E402
from test_stagewise_qp import WAYS, random_problem  # noqa: E402
from tiers import tiers  # noqa: E402

TOL = _core_f32.TOLERANCES["ip_accept"]
OPTIMAL = 0
MIN_SOLVED = 0.999


def test_the_module_is_the_float_build() -> None:
    assert _testing_f32.REAL_BYTES == 4
    assert 1e-6 <= TOL <= 1e-3  # a float tolerance, not double's


@pytest.mark.parametrize("way", ["polish", "warm"])
@pytest.mark.parametrize("cases", tiers(quick=150, campaign=1000))
def test_random_stagewise_in_float_against_daqp(way, cases) -> None:
    solved, failures, statuses = 0, [], {}
    for rows in (True, False):
        rng = np.random.default_rng(1000 + rows)
        for case in range(cases):
            N = int(rng.choice([1, 2, 5, 10, 30, 60]))
            p = random_problem(rng, N, rows=rows, defects=case % 2 == 0, tight=rng.choice([0.1, 0.5, 2.0]))
            res = _testing_f32.stagewise_qp_solve(
                np.vstack(p.A), np.vstack(p.B), p.Q, p.QN, p.R, p.S, p.q, p.r, p.lb, p.ub, p.x0, p.p0,
                lo=p.lo, hi=p.hi, c=p.c, **WAYS[way])
            assert res["u"].dtype == np.float32
            u = res["u"].astype(float)
            assert np.all(np.isfinite(u)), (rows, case)
            statuses[res["status"]] = statuses.get(res["status"], 0) + 1
            if res["status"] != OPTIMAL:
                continue  # a failure with a status: allowed, counted
            dense = p.condensed()
            flag, z_ref = dense.daqp()
            assert flag == 1
            y = np.concatenate([res["y_box"].reshape(-1), res["y_rate"] if p.lo is not None else []]).astype(float)
            k = kkt_errors(dense, u.reshape(-1), y, inactive=10 * TOL)
            err = np.max(np.abs(u.reshape(-1) - z_ref)) / max(1.0, np.max(np.abs(z_ref)))
            if max(k.values()) > TOL or err > 10 * TOL:
                failures.append(f"rows={rows} case {case} N={N}: status 0 but kkt {k}, |u - u_daqp| {err:.1e}")
            solved += 1
    total = 2 * cases
    print(f"float stagewise QP ({way}): {solved}/{total} solved to {TOL:g} ({100 * solved / total:.2f} %), "
          f"statuses {statuses}")
    assert not failures, "\n".join(failures[:10])
    assert solved >= MIN_SOLVED * total, statuses
