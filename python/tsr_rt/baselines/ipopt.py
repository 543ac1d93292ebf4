"""Reference controllers for checking the SQP-RTI controller.

:class:`IpoptController` solves the same optimal control problem as :class:`tsr_rt.Controller`
(``cpp/src/controller.cpp``) to full convergence with CasADi + IPOPT at every sample:

    min   [x_0' Q x_0] + sum_{k=1}^{N-1} x_k' Q x_k + x_N' P x_N
          + sum_{k=0}^{N-1} (u_k - u_{k-1})' R (u_k - u_{k-1}) + u_k' S u_k,   u_{-1} = previous control
    s.t.  x_{k+1} = F(x_k, u_k, p)   (m RK4 substeps of dT/m, ``tsr_rt.baselines.model``)
          u_min <= u_k <= u_max,     x_0 = error state of the measurement (Eq. 4),
          |dl_k - dl_{k-1}| <= dl_rate_max dT   (when dl_rate_max is finite),

with P = terminal_weight * Q + terminal_soft * I (+ Q with stage_from_one, which also drops the
x_0 term), R = blockdiag(R_l, R_tau) and S = blockdiag(S_l, S_tau). The x_0 term is a constant;
it is kept so that ``info.cost`` is the same quantity the C++ controller reports. Every option
of the scenario's OCP is implemented except ``terminal_riccati``, which is refused (ValueError):
its weight would have to come from the controller under test; and ``track_equilibrium_set``,
also refused: the baseline regulates to the fixed equilibrium of the tension rule.

It is slow (milliseconds per step) and allocates; it exists only as a converged reference.
casadi is an optional dependency (the ``test`` extra: ``pip install -e .[test]``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _core
from ..core_params import param_vector
from ..equilibria import tension_tracker
from ..scenario import Scenario

Arr = NDArray[np.float64]

try:
    import casadi as ca
except ImportError as _e:  # pragma: no cover - depends on the environment
    raise ImportError(
        "tsr_rt.baselines needs casadi, an optional dependency of tsr_rt: "
        "install the 'test' extra (pip install -e '.[test]' or pip install 'tsr_rt[test]')"
    ) from _e

from .model import Model  # noqa: E402 - after the casadi check, for its message


# The one CasADi definition of the dynamics, on the compiled core's parameter layout.
MODEL = Model.from_layout_string(_core.PARAM_LAYOUT, _core.NX, _core.NU)

# IPOPT return statuses reported as success. Only a full convergence to ``tol`` counts.
_OK = {"Solve_Succeeded"}


@dataclass(frozen=True)
class IpoptInfo:
    """What one IPOPT step did (the fields of :class:`tsr_rt.StepInfo` that apply)."""

    status: int              # 0 converged to tol; 1 IPOPT stopped otherwise (see status_text)
    status_text: str         # IPOPT's return_status
    qp_iterations: int       # IPOPT iterations
    sqp_iterations: int      # 1: one NLP solve
    cost: float              # the OCP objective at the solution (x_0 term included)
    prepare_time: float      # 0.0: nothing is prepared in advance
    feedback_time: float     # wall time of the solve [s]
    relinearized: bool       # always False
    clipped: bool            # always False (the output is only rounded into the bounds)
    x: Arr                   # the error state [sigma_e, omega_e] used

    @property
    def ok(self) -> bool:
        return self.status == 0


class IpoptController:
    """Fully converged NMPC on the OCP of :class:`tsr_rt.Controller`, by CasADi + IPOPT.

    Multiple shooting: decision variables u_0..u_{N-1} and x_1..x_N, parameters
    (x_0, u_prev, p) so that the NLP is built once. Each step warm-starts from the previous
    solution shifted by one sample (last move repeated), the states of the guess being
    rolled out from the new x_0. Exact Hessian, ``tol`` on IPOPT's scaled NLP error and on
    the constraint and dual infeasibilities, a much tighter complementarity tolerance and no
    bound relaxation, so the returned control is the converged optimum within the bounds
    (it matches a converged SQP to ~1e-12 on the paper scenario). One interior-point limit
    remains: a move on a bound with a zero multiplier (e.g. u_1 = u_0 when N = 2 and u_0 is
    saturated) stops ~sqrt(1e-3 tol / (2 R_tau)), ~7e-6 for the paper, inside the bound.
    """

    def __init__(self, scenario: Scenario, tol: float = 1e-10, print_level: int = 0) -> None:
        """Build the NLP of ``scenario``. ``print_level`` is IPOPT's (0 silent .. 12)."""
        if not (np.isfinite(tol) and tol > 0.0):
            raise ValueError(f"tol must be > 0, got {tol}")
        if scenario.terminal_riccati:
            raise ValueError("IpoptController does not implement terminal_riccati (the DARE weight "
                             "would come from the controller under test); use terminal_weight or "
                             "terminal_soft for a terminal cost")
        if scenario.track_equilibrium_set:
            raise ValueError("IpoptController does not implement track_equilibrium_set (it regulates "
                             "to the fixed sigma_eq of the tension rule)")
        self.scenario = s = scenario
        self.tol = float(tol)
        N, m = s.N, s.m
        nx, nu = MODEL.NX, MODEL.NU
        self._N, self._nx, self._nu = N, nx, nu
        self._u_min = np.asarray(s.u_min, dtype=float)
        self._u_max = np.asarray(s.u_max, dtype=float)
        self._tracker = tension_tracker(s)  # the C++ controller's tension rule
        self._p = param_vector(s)
        if self._p.size != MODEL.NP:
            raise ValueError(f"param_vector has {self._p.size} entries, the model expects {MODEL.NP}")

        # Discrete step F(x, u, p): m RK4 substeps, exactly as the generated C chains them.
        xs, us, ps = MODEL.symbols()
        xn = xs
        for _ in range(m):
            xn = MODEL.rk4_substep(xn, us, ps)
        self._F = ca.Function("F", [xs, us, ps], [xn], ["x", "u", "p"], ["xn"])

        Q = ca.DM(s.Q)
        R = ca.DM(s.R)
        S = ca.DM(s.S)
        P = ca.DM(s.terminal_weight * s.Q + s.terminal_soft * np.eye(nx) + (s.Q if s.stage_from_one else 0.0))

        U = ca.SX.sym("U", nu, N)
        X = ca.SX.sym("X", nx, N)          # x_1 .. x_N
        x0 = ca.SX.sym("x0", nx)
        up = ca.SX.sym("u_prev", nu)
        p = ca.SX.sym("p", MODEL.NP)

        J = 0 if s.stage_from_one else ca.bilin(Q, x0, x0)
        g, g_rate = [], []
        x_k, u_km1 = x0, up
        for k in range(N):
            du = U[:, k] - u_km1
            J += ca.bilin(R, du, du) + ca.bilin(S, U[:, k], U[:, k])
            g.append(X[:, k] - self._F(x_k, U[:, k], p))
            g_rate.append(du[0])
            x_k, u_km1 = X[:, k], U[:, k]
            J += ca.bilin(P if k == N - 1 else Q, x_k, x_k)
        rate_limited = bool(np.isfinite(s.dl_rate_max))
        if rate_limited:  # the TM speed limit as general constraints, as the controller's QP rows
            g += g_rate
        # Variables interleaved per stage [u_k, x_{k+1}] keep the KKT matrix banded.
        w = ca.vertcat(*[ca.vertcat(U[:, k], X[:, k]) for k in range(N)])
        nlp = {"x": w, "p": ca.vertcat(x0, up, p), "f": J, "g": ca.vertcat(*g)}
        opts = {
            "print_time": False,
            "ipopt": {
                "tol": self.tol,
                "acceptable_tol": self.tol,
                "acceptable_iter": 0,  # 0 disables IPOPT's "acceptable" early stop
                "constr_viol_tol": self.tol,
                "dual_inf_tol": self.tol,
                # The complementarity test is absolute: with the default (1e-4) or even tol, a
                # control a little above a bound it does not touch (dl ~ 1e-4 m near dl = 0) is
                # pushed off its optimum by mu/dl. These two make that error negligible.
                # mu_min acts on the scaled problem, the test on the unscaled one: it is set
                # well below so that the test can be met whatever the objective scaling.
                "compl_inf_tol": 1e-3 * self.tol,
                "mu_min": 1e-7 * self.tol,
                "bound_relax_factor": 0.0,
                "max_iter": 500,
                "print_level": int(print_level),
                "sb": "yes",
                "hessian_approximation": "exact",
                "mu_strategy": "adaptive",
                # Warm start of the multipliers as well as of the primal point (shifted
                # solution): ~2.5x fewer iterations than a primal-only warm start. After a
                # reset the multipliers start at 0 (pushed off zero by IPOPT).
                "warm_start_init_point": "yes",
                "warm_start_bound_push": 1e-9,
                "warm_start_mult_bound_push": 1e-9,
                "warm_start_slack_bound_push": 1e-9,
            },
        }
        self._solver = ca.nlpsol("tsr_ipopt", "ipopt", nlp, opts)
        self._nw = (nu + nx) * N
        lb = np.tile(np.concatenate([self._u_min, np.full(nx, -np.inf)]), N)
        ub = np.tile(np.concatenate([self._u_max, np.full(nx, np.inf)]), N)
        self._lbw, self._ubw = lb, ub
        step = s.dl_rate_max * s.dT if rate_limited else 0.0
        self._lbg = np.concatenate([np.zeros(nx * N), np.full(N if rate_limited else 0, -step)])
        self._ubg = np.concatenate([np.zeros(nx * N), np.full(N if rate_limited else 0, step)])
        self.reset()

    # ------------------------------------------------------------------------------------
    def reset(self, u_prev: ArrayLike | None = None) -> None:
        """Forget the plan. ``u_prev`` is the control applied before the next step (default 0),
        clipped into the bounds like the C++ controller does."""
        up = np.zeros(self._nu) if u_prev is None else _core.read_vector("u_prev", u_prev, self._nu)
        self._u_prev = np.clip(up, self._u_min, self._u_max)
        self._U = np.tile(self._u_prev, (self._N, 1))  # (N, nu) guess for the next solve
        self._lam_x = np.zeros(self._nw)                 # bound multipliers, per stage [u, x]
        self._lam_g = np.zeros(self._lbg.size)           # dynamics, then TM rate multipliers

    def error_state(self, sigma: ArrayLike, omega: ArrayLike) -> Arr:
        """Eq. 4's error state [sigma_e, omega_e] with |sigma_e| <= 1 (as the C++ one)."""
        return np.array(_core.error_state(_core.read_vector("sigma", sigma, 3), _core.read_vector("omega", omega, 3),
                                          self._tracker.sigma_eq))

    @property
    def sigma_eq(self) -> Arr:
        """The equilibrium MRP regulated to now (moves with the tension direction)."""
        return np.array(self._tracker.sigma_eq)

    def plan(self) -> Arr:
        """The control plan of the last solve, shifted (the next warm start), shape (N, 4)."""
        return self._U.copy()

    def _set_tension(self, tension: ArrayLike | None) -> None:
        if tension is None:
            return
        T = _core.read_vector("tension", tension, 3)
        if not np.array_equal(T, self._tracker.tension):
            self._tracker.update(T)
            self._p = param_vector(self.scenario, T=T, sigma_eq=self._tracker.sigma_eq)

    def _rollout(self, x0: Arr, U: Arr) -> Arr:
        X = np.empty((self._N, self._nx))
        x = x0
        for k in range(self._N):
            x = np.asarray(self._F(x, U[k], self._p)).ravel()
            X[k] = x
        return X

    def step(self, sigma: ArrayLike, omega: ArrayLike, tension: ArrayLike | None = None
             ) -> tuple[Arr, IpoptInfo]:
        """Solve the OCP at the measurement; returns (u, info). ``tension`` (LVLH, N) replaces
        the scenario's from this step on."""
        self._set_tension(tension)  # first: a new direction moves sigma_eq, hence x0
        x0 = self.error_state(sigma, omega)
        U0 = self._U
        X0 = self._rollout(x0, U0)
        w0 = np.hstack([U0, X0]).ravel()
        t0 = time.perf_counter()
        sol = self._solver(
            x0=w0, p=np.concatenate([x0, self._u_prev, self._p]),
            lbx=self._lbw, ubx=self._ubw, lbg=self._lbg, ubg=self._ubg,
            lam_x0=self._lam_x, lam_g0=self._lam_g,
        )
        elapsed = time.perf_counter() - t0
        st = self._solver.stats()
        text = str(st.get("return_status", "unknown"))
        W = np.asarray(sol["x"]).ravel().reshape(self._N, self._nu + self._nx)
        Usol = W[:, : self._nu]
        status = 0 if text in _OK and np.all(np.isfinite(Usol)) else 1
        if not np.all(np.isfinite(Usol)):
            Usol = np.tile(self._u_prev, (self._N, 1))
        Usol = np.clip(Usol, self._u_min, self._u_max)  # removes rounding only (no relaxation)
        u = Usol[0].copy()
        info = IpoptInfo(
            status=status,
            status_text=text,
            qp_iterations=int(st.get("iter_count", 0)),
            sqp_iterations=1,
            cost=float(sol["f"]),
            prepare_time=0.0,
            feedback_time=elapsed,
            relinearized=False,
            clipped=False,
            x=x0,
        )
        # Shift for the next warm start; the last stage is repeated.
        self._U = np.vstack([Usol[1:], Usol[-1:]])
        lam_x = np.asarray(sol["lam_x"]).ravel().reshape(self._N, -1)
        lam_g = np.asarray(sol["lam_g"]).ravel()
        n_dyn = self._nx * self._N
        lam_dyn, lam_rate = lam_g[:n_dyn].reshape(self._N, -1), lam_g[n_dyn:]  # rate rows: one per stage
        if status == 0:
            self._lam_x = np.vstack([lam_x[1:], lam_x[-1:]]).ravel()
            self._lam_g = np.concatenate([np.vstack([lam_dyn[1:], lam_dyn[-1:]]).ravel(),
                                          np.concatenate([lam_rate[1:], lam_rate[-1:]])])
        else:
            self._lam_x = np.zeros(self._nw)
            self._lam_g = np.zeros(self._lbg.size)
        self._u_prev = u
        return u, info


__all__ = ["MODEL", "IpoptController", "IpoptInfo"]
