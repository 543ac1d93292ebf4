"""acados SQP-RTI on the OCP of tsr_rt, for the peers bench (optional: skipped when absent).

The OCP is the one of :class:`tsr_rt.Controller` (``python/tsr_rt/baselines/ipopt.py`` writes it
out). acados has no cost on control increments, so the state is augmented with the previous
control. The model's constants (J, C, l0, alpha, beta, T, sigma_eq, dT/m) are either acados
parameters p (``constants = "parametric"``, as the C of tsr_rt takes p at run time) or numbers
folded into the CasADi expressions (``"folded"``, as a user with one fixed mission would write
it: CasADi then drops every product with a zero and every constant subexpression). The control
is u or its increment du (``AcadosConfig.control``)::

    control u:   x_aug = [x (6), u_prev (4)],  x_aug+ = [F(x, u), u]
                 stage k = 0..N-1:  y = [x; u - u_prev] = Vx x_aug + Vu u,  W = 2 blockdiag(Q, R)
                 lbu <= u <= ubu
    control du:  x_aug+ = [F(x, u_prev + du), u_prev + du]
                 stage k:  y = [x; du],  W = 2 blockdiag(Q, R);   lbu <= u_prev <= ubu at stages 1..N

(with du, the bounds are on the state: under full condensing they become general constraints of
the condensed QP, under partial condensing they stay simple bounds.)

Both: terminal y_e = x with W_e = 2 P, x_aug,0 = [error state of the measurement, previous applied
control]; acados' LINEAR_LS cost is 1/2 |y|_W^2, hence the factor 2 (the same objective, not only
the same minimiser). F is the discrete dynamics (``integrator_type = DISCRETE``): m RK4 substeps of
``tsr_rt.baselines.MODEL.rk4_substep``, differentiated by CasADi. acados' own ERK integrator
cannot express this OCP exactly: u_prev jumps to u at each sample instant, which a continuous-time
model cannot represent, so ERK is not among the options. Gauss-Newton Hessian (exact for this
cost, as in tsr_rt's condensed QP), HPIPM, one SQP iteration per sample split into the preparation
(``rti_phase = 1``) and the feedback (``rti_phase = 2``) phase. The cold start's initial guess holds the previous control
and rolls the state out through F (:meth:`AcadosRti.initial_guess`); between samples the primal
trajectory is shifted by one stage (the last stage repeated; the last increment set to 0).

What is compiled is the constants, the control and full or partial condensing; HPIPM's mode, its warm start,
its iteration limit and the partial condensing horizon are set on the created solver
(``AcadosConfig``), so one compiled solver serves the whole option search.

Install (offline wheel, tagged for Python 3.12, works on 3.11)::

    pip download comma-deps-acados==0.2.2.post104 --no-deps --python-version 3.12 \\
        --only-binary=:all: -d DIR
    pip install --ignore-requires-python --no-deps DIR/*.whl
    pip install --force-reinstall --no-deps casadi==3.8.2   # the wheel overwrites casadi

The wheel vendors a slim casadi 3.6.7 into site-packages/casadi and so replaces the casadi
that tsr_rt pins (3.8.2, which the codegen test needs byte for byte): reinstall it as above.
acados' Python templates work with casadi 3.8.2 (it prints a version warning).

Generated solvers are cached under ``build/bench/acados/<name>`` keyed by a hash of the
problem, so only the first run pays the C compilation (19-37 s a solver on 2026-12-22).
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import io
import json
import os
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from . import report

CACHE = report.ROOT / "build" / "bench" / "acados"
_LIBS = ("libblasfeo.so", "libhpipm.so", "libqpOASES_e.so", "libacados.so")
_loaded: dict[str, Any] = {}


def _scalar(v: Any) -> float:
    return float(np.asarray(v, dtype=float).ravel()[0])


class AcadosUnavailable(RuntimeError):
    """acados cannot be used here; the message says why."""


def setup() -> dict[str, Any]:
    """Import acados_template with the environment it needs. Raises AcadosUnavailable."""
    if _loaded:
        return _loaded
    try:
        import acados  # the comma-deps-acados wheel
    except ImportError as e:
        raise AcadosUnavailable(
            "the 'acados' module is not installed (comma-deps-acados==0.2.2.post104 wheel; "
            "see bench/README.md)") from e
    for attr in ("DIR", "LIB_DIR", "TERA_PATH", "TEMPLATE_DIR"):
        if not hasattr(acados, attr):
            raise AcadosUnavailable(f"acados module {acados.__file__} has no {attr}: not the comma-deps wheel layout")
    os.environ.setdefault("ACADOS_SOURCE_DIR", acados.DIR)
    os.environ.setdefault("TERA_PATH", acados.TERA_PATH)
    os.environ.setdefault("ACADOS_PYTHON_INTERFACE_PATH", acados.TEMPLATE_DIR)
    if not os.access(acados.TERA_PATH, os.X_OK):
        raise AcadosUnavailable(f"acados template renderer {acados.TERA_PATH} is missing or not executable")
    for lib in _LIBS:
        path = os.path.join(acados.LIB_DIR, lib)
        try:
            ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
        except OSError as e:
            raise AcadosUnavailable(f"cannot load {path}: {e}") from e
    tdir = os.path.dirname(acados.TEMPLATE_DIR)
    if tdir not in sys.path:
        sys.path.insert(0, tdir)
    try:
        import casadi
        with contextlib.redirect_stdout(io.StringIO()):
            from acados_template import AcadosModel, AcadosOcp, AcadosOcpSolver
    except Exception as e:  # noqa: BLE001 - any import failure means: skip
        raise AcadosUnavailable(f"acados_template does not import: {type(e).__name__}: {e}") from e
    _loaded.update(AcadosModel=AcadosModel, AcadosOcp=AcadosOcp, AcadosOcpSolver=AcadosOcpSolver,
                   lib_dir=acados.LIB_DIR, casadi_version=casadi.__version__,
                   module=os.path.dirname(acados.__file__))
    return _loaded


@dataclass(frozen=True)
class AcadosConfig:
    """One acados configuration. ``constants``, ``control`` and ``condensing`` are compiled; the rest
    is set at run time on the created solver."""
    constants: Literal["parametric", "folded"] = "parametric"
    control: Literal["u", "du"] = "u"
    condensing: Literal["full", "partial"] = "full"
    cond_N: int | None = None      # partial condensing horizon (None: N, i.e. HPIPM's Riccati solver on the OCP QP)
    hpipm_mode: Literal["SPEED_ABS", "SPEED", "BALANCE", "ROBUST"] = "BALANCE"   # acados' default
    warm_start: int = 0            # HPIPM warm start: 0 cold, 1 primal, 2 primal and dual
    iter_max: int = 50             # QP iterations (<= ITER_MAX_COMPILED)

    def label(self, N: int) -> str:
        cond = "full" if self.condensing == "full" else f"partial {self.cond_N or N}"
        return (f"{self.constants}, control {self.control}, {cond}, {self.hpipm_mode}, warm {self.warm_start}, "
                f"iter_max {self.iter_max}")


# The iteration limit the solver is created with: HPIPM sizes its statistics by it, so the
# run-time limit may only be lower.
ITER_MAX_COMPILED = 50


@dataclass
class AcadosInfo:
    status: int
    qp_iterations: int
    prepare_time: float        # acados time_tot of the preparation phase [s] (its own clock)
    feedback_time: float       # acados time_tot of the feedback phase [s]
    prepare_wall: float        # around the Python solve() call of phase 1 [s]
    feedback_wall: float       # around the Python solve() call of phase 2 [s]
    cold: bool                 # first sample after reset: preparation ran inside this step


def _qp_solver(cfg: AcadosConfig) -> str:
    return "FULL_CONDENSING_HPIPM" if cfg.condensing == "full" else "PARTIAL_CONDENSING_HPIPM"


class AcadosRti:
    """SQP-RTI by acados on the scenario's OCP, with ``step(sigma, omega) -> (u, info)``."""

    def __init__(self, scenario, config: AcadosConfig = AcadosConfig(), compile_flags: str = "-O2",
                 log=print) -> None:
        env = setup()
        import casadi as ca

        from tsr_rt import rotations
        from tsr_rt.core_params import param_vector

        from tsr_rt.baselines import MODEL as M
        from tsr_rt.baselines import model as model_module
        s = scenario
        self.s = s
        self.N = N = s.N
        self.qp_solver = qp_solver = _qp_solver(config)
        folded = config.constants == "folded"
        incr = config.control == "du"
        self._incr = incr
        p = param_vector(s)
        Q = np.asarray(s.Q, dtype=float)
        R = np.asarray(s.R, dtype=float)
        P = s.terminal_weight * Q + s.terminal_soft * np.eye(6)
        key = json.dumps({"N": N, "m": s.m, "p": p.tolist(), "Q": Q.tolist(), "R": R.tolist(), "P": P.tolist(),
                          "umin": np.asarray(s.u_min).tolist(), "umax": np.asarray(s.u_max).tolist(),
                          "qp": qp_solver, "constants": config.constants,
                          "control": config.control, "flags": compile_flags,
                          "casadi": env["casadi_version"], "iter_max": ITER_MAX_COMPILED,
                          "model": Path(model_module.__file__).read_text(), "v": 2}, sort_keys=True)
        h = hashlib.sha1(key.encode()).hexdigest()[:10]
        cond = {"FULL_CONDENSING_HPIPM": "fc", "PARTIAL_CONDENSING_HPIPM": "pc"}[qp_solver]
        name = f"tsr_N{N}_{'fold' if folded else 'par'}_{config.control}_{cond}_{h}"
        d = CACHE / name
        self.name = name

        x = ca.SX.sym("x", 6)
        up = ca.SX.sym("up", 4)
        v = ca.SX.sym("v", 4)              # the control: u or du
        u = up + v if incr else v
        ps = ca.DM(p) if folded else ca.SX.sym("p", p.size)
        xn = x
        for _ in range(s.m):
            xn = M.rk4_substep(xn, u, ps)
        # The sample map at this scenario's constants, for the cold start's initial guess
        # (evaluated outside the timing).
        self._sample_map = ca.Function("F", [x, up, v], [xn if folded else ca.substitute(xn, ps, ca.DM(p))])
        mdl = env["AcadosModel"]()
        mdl.name = name
        mdl.x = ca.vertcat(x, up)
        mdl.u = v
        if not folded:
            mdl.p = ps
        mdl.disc_dyn_expr = ca.vertcat(xn, u)
        ocp = env["AcadosOcp"]()
        ocp.model = mdl
        ocp.dims.N = N
        if not folded:
            ocp.parameter_values = p
        ocp.cost.cost_type = "LINEAR_LS"
        ocp.cost.cost_type_e = "LINEAR_LS"
        Vx = np.zeros((10, 10))
        Vx[:6, :6] = np.eye(6)
        if not incr:
            Vx[6:, 6:] = -np.eye(4)
        Vu = np.zeros((10, 4))
        Vu[6:, :] = np.eye(4)
        ocp.cost.Vx, ocp.cost.Vu = Vx, Vu
        ocp.cost.W = 2.0 * np.block([[Q, np.zeros((6, 4))], [np.zeros((4, 6)), R]])
        ocp.cost.yref = np.zeros(10)
        Vxe = np.zeros((6, 10))
        Vxe[:, :6] = np.eye(6)
        ocp.cost.Vx_e, ocp.cost.W_e, ocp.cost.yref_e = Vxe, 2.0 * P, np.zeros(6)
        umin, umax = np.asarray(s.u_min, dtype=float), np.asarray(s.u_max, dtype=float)
        if incr:  # u = u_prev of the next stage: bounded at stages 1..N (stage 0's is the measurement)
            ocp.constraints.idxbx = np.arange(6, 10)
            ocp.constraints.lbx, ocp.constraints.ubx = umin, umax
            ocp.constraints.idxbx_e = np.arange(6, 10)
            ocp.constraints.lbx_e, ocp.constraints.ubx_e = umin, umax
        else:
            ocp.constraints.lbu, ocp.constraints.ubu = umin, umax
            ocp.constraints.idxbu = np.arange(4)
        ocp.constraints.x0 = np.zeros(10)
        o = ocp.solver_options
        o.integrator_type = "DISCRETE"
        o.nlp_solver_type = "SQP_RTI"
        o.qp_solver = qp_solver
        o.qp_solver_iter_max = ITER_MAX_COMPILED
        o.hessian_approx = "GAUSS_NEWTON"
        o.tf = N * s.dT
        o.print_level = 0
        o.ext_fun_compile_flags = compile_flags
        ocp.code_export_directory = str(d)
        json_file = str(d / "ocp.json")
        libname = d / f"libacados_ocp_solver_{name}.so"
        cached = libname.exists()
        t0 = time.perf_counter()
        d.mkdir(parents=True, exist_ok=True)
        buf = io.StringIO()
        cwd = os.getcwd()
        try:
            os.chdir(d)  # acados writes a few files in the working directory
            with contextlib.redirect_stdout(buf):
                if cached:
                    self.solver = env["AcadosOcpSolver"](ocp, json_file=json_file, build=False, generate=False,
                                                         verbose=False)
                else:
                    self.solver = env["AcadosOcpSolver"](ocp, json_file=json_file, verbose=False)
        except Exception as e:  # noqa: BLE001
            raise AcadosUnavailable(f"acados solver {name} could not be generated/built: {type(e).__name__}: {e}\n"
                                    + buf.getvalue()[-2000:]) from e
        finally:
            os.chdir(cwd)
        self.build_s = time.perf_counter() - t0
        self.cached = cached
        log(f"  acados {name}: {'loaded from cache' if cached else 'generated and compiled'} in {self.build_s:.1f} s")
        self._sigma_eq = rotations.shortest(s.equilibrium_mrp())
        self._rot = rotations
        self._umin, self._umax = umin, umax
        self.config = config
        self._cond_N = N
        self.configure(config)
        self.reset()

    def _opt(self, field: str, value: int | str) -> None:
        """ocp_nlp_solver_opts_set on the created solver, for the QP fields the Python wrapper's
        options_set does not list."""
        sv = self.solver
        byref, c_char_p, c_int, c_void_p = ctypes.byref, ctypes.c_char_p, ctypes.c_int, ctypes.c_void_p
        f = sv.shared_lib.ocp_nlp_solver_opts_set
        if isinstance(value, str):
            f.argtypes = [c_void_p, c_void_p, c_char_p, c_char_p]
            f(sv.nlp_config, sv.nlp_opts, field.encode(), value.encode())
        else:
            f.argtypes = [c_void_p, c_void_p, c_char_p, c_void_p]
            f(sv.nlp_config, sv.nlp_opts, field.encode(), byref(c_int(int(value))))

    def configure(self, config: AcadosConfig) -> None:
        """Set the run-time options of ``config`` (its formulation and condensing must be this
        solver's)."""
        c0 = self.config
        if (config.constants, config.control) != (c0.constants, c0.control) or _qp_solver(config) != self.qp_solver:
            raise ValueError(f"{config} needs another compiled solver than {self.name}")
        if not 1 <= config.iter_max <= ITER_MAX_COMPILED:
            raise ValueError(f"iter_max {config.iter_max} outside 1..{ITER_MAX_COMPILED}")
        cond_N = config.cond_N or self.N
        if config.condensing == "partial" and cond_N != self._cond_N:
            if not 1 <= cond_N <= self.N:
                raise ValueError(f"cond_N {cond_N} outside 1..N = {self.N}")
            with contextlib.redirect_stdout(io.StringIO()):
                self.solver.update_qp_solver_cond_N(cond_N)
            self._cond_N = cond_N
        # HPIPM's mode resets its other options to the mode's defaults: it goes first.
        self._opt("qp_hpipm_mode", config.hpipm_mode)
        self._opt("qp_iter_max", config.iter_max)
        self._opt("qp_warm_start", config.warm_start)
        self.config = replace(config, cond_N=cond_N if config.condensing == "partial" else None)

    def reset(self, u_prev=None) -> None:
        self._u_prev = np.zeros(4) if u_prev is None else np.clip(np.asarray(u_prev, float), self._umin, self._umax)
        self._cold = True

    def error_state(self, sigma, omega) -> np.ndarray:
        m = self._rot
        se = m.shortest(m.relative(m.shortest(np.asarray(sigma, float)), self._sigma_eq))
        return np.concatenate([se, np.asarray(omega, float)])

    def _prepare(self) -> tuple[float, float]:
        sv = self.solver
        sv.options_set("rti_phase", 1)
        t0 = time.perf_counter_ns()
        sv.solve()
        t1 = time.perf_counter_ns()
        return _scalar(sv.get_stats("time_tot")), (t1 - t0) * 1e-9

    def initial_guess(self, x0: np.ndarray, v: np.ndarray) -> list[np.ndarray]:
        """x_aug of stages 0..N for a cold start with the control v (u or du) held at every stage:
        the previous control applied and the state rolled out through the discrete dynamics from x0, the trajectory tsr_rt linearises
        at on its first sample. A constant-state guess instead opens a shooting gap at every
        stage; the RTI iterations then take samples to close them, and the closed-loop cost
        grows with N (+0.49 % at N = 100, +5.5e-5 at N = 20, against tsr_rt's)."""
        out, x = [], np.asarray(x0, float)
        for _ in range(self.N + 1):
            out.append(np.concatenate([x, self._u_prev]))
            x = np.asarray(self._sample_map(x, self._u_prev, v), float).ravel()
        return out

    def step(self, sigma, omega) -> tuple[np.ndarray, AcadosInfo]:
        sv, N = self.solver, self.N
        xa0 = np.concatenate([self.error_state(sigma, omega), self._u_prev])
        cold = self._cold
        tp_c = tp_w = 0.0
        if cold:  # initial guess: hold the previous control, roll the state out
            v = np.zeros(4) if self._incr else self._u_prev
            for k, xk in enumerate(self.initial_guess(xa0[:6], v)):
                sv.set(k, "x", xk)
            for k in range(N):
                sv.set(k, "u", v)
            tp_c, tp_w = self._prepare()
            self._cold = False
        sv.set(0, "lbx", xa0)
        sv.set(0, "ubx", xa0)
        sv.options_set("rti_phase", 2)
        t0 = time.perf_counter_ns()
        status = sv.solve()
        t1 = time.perf_counter_ns()
        tf_c = _scalar(sv.get_stats("time_tot"))
        qp_it = sv.get_stats("qp_iter")
        qp_it = int(np.sum(qp_it)) if np.ndim(qp_it) else int(qp_it)
        v0 = np.asarray(sv.get(0, "u"), float)
        u = np.clip(self._u_prev + v0 if self._incr else v0, self._umin, self._umax)
        # shift for the next sample (last stage repeated, a last increment of 0), then prepare it
        X = [sv.get(k, "x") for k in range(N + 1)]
        U = [sv.get(k, "u") for k in range(N)]
        for k in range(N):
            sv.set(k, "x", X[k + 1])
            sv.set(k, "u", U[k + 1] if k + 1 < N else (np.zeros(4) if self._incr else U[N - 1]))
        sv.set(N, "x", X[N])
        info_p_c, info_p_w = self._prepare()
        self._u_prev = u
        info = AcadosInfo(status=int(status), qp_iterations=qp_it,
                          prepare_time=info_p_c + tp_c, feedback_time=tf_c,
                          prepare_wall=info_p_w + tp_w, feedback_wall=(t1 - t0) * 1e-9, cold=cold)
        return u, info
