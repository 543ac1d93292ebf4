"""The one table of every controller parameter, and of the compiled limits.

Everything else is made from this table: ``python -m codegen`` writes the C struct
``tsr_rt_params`` (``tsr_rt_params.h``), the C++ ``tsr_rt::Params`` with its field list
(``tsr_rt_params.hpp``) and ``docs/parameters.md``; the Python :class:`~tsr_rt.Scenario` takes
its fields, defaults, TOML keys and coercion from it at import; the C++ validator checks the
element bounds and matrix rules below and the pybind11 binding exposes the fields by name.

This module is pure data (no numpy, no compiled extension), so codegen can read it from a
source tree with nothing built.

Adding an option: one row here, the code that uses it, and its test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

# --- compiled limits (C macros TSR_RT_*, C++ tsr_rt::k*, Python tsr_rt.schema.*) -------------
MAX_HORIZON = 100         # longest horizon N the controller accepts [samples]
MAX_SUBSTEPS = 1000       # most RK4 substeps m per sample
# An explicit sigma_eq must be an equilibrium of Eq. 3 for its geometry: the residual tension
# torque |BN0 x R(sigma_eq) T| at dl = 0 at most this fraction of |BN0| |T| (about 0.06 deg
# off the tether line). The paper's reported value sits at 1.6e-5 (3.25e-3 N m).
SIGMA_EQ_RESIDUAL_TOL = 1e-3
# A matrix counts as symmetric when |M - M'| <= this times max(1, max |M|).
SYMMETRY_TOL = 1e-12
# A rigid body's principal moments obey the triangle inequality, the largest at most the sum of
# the other two (equal for a flat plate); J may exceed it by this fraction of that sum (round-off
# in J and its eigenvalues). Past it Euler's equation has spins that grow faster than the rate
# itself, which no substep rule at the equilibrium bounds.
INERTIA_TRIANGLE_TOL = 1e-9
# RK4 substep h = dT/m against the fastest the state moves at a valid measurement: the fastest
# mode of the linearisation at the equilibrium plus max_measured_rate (the attitude and Euler's
# gyroscopic term move at up to |omega| for a rigid body's inertia; 0.97 of that sum at most, on
# the 1e4 envelope sets of seed 10016). h (|lambda|max + max_measured_rate) at most this. RK4's
# stability interval reaches 2.78 on the negative real axis and 2.83 on the imaginary one (the
# undamped swing about the tether line): a 28 % margin.
RK4_STEP_LIMIT = 2.0
# The sample time against the same mode: dT |lambda|max at most this (pi: the Nyquist limit;
# a faster swing aliases and no sampled controller can damp it).
SAMPLE_MODE_LIMIT = 3.141592653589793
# qp_path = 0 (auto) takes the stagewise QP from this horizon on, the dense condensed one below
# it: where the two step medians cross (bench/results/long-horizons.md: since the stagewise
# warm start, dense 4.13 vs 4.33 us at N = 2 and 7.8 vs 7.4 us at N = 3, paper preset).
STAGEWISE_FROM_N = 3
# The stagewise path's own cap on interior-point iterations (the count does not grow with N:
# 9-16 from scratch on the controller's QPs from N = 2 to 100), whatever a larger qp_max_iter
# says; the active-set polish adds at most 3 x 4 factorisations (stagewise_qp.hpp).
STAGEWISE_MAX_ITER = 50

LIMITS: dict[str, float | int] = {
    "MAX_HORIZON": MAX_HORIZON,
    "MAX_SUBSTEPS": MAX_SUBSTEPS,
    "SIGMA_EQ_RESIDUAL_TOL": SIGMA_EQ_RESIDUAL_TOL,
    "SYMMETRY_TOL": SYMMETRY_TOL,
    "INERTIA_TRIANGLE_TOL": INERTIA_TRIANGLE_TOL,
    "RK4_STEP_LIMIT": RK4_STEP_LIMIT,
    "SAMPLE_MODE_LIMIT": SAMPLE_MODE_LIMIT,
    "STAGEWISE_FROM_N": STAGEWISE_FROM_N,
    "STAGEWISE_MAX_ITER": STAGEWISE_MAX_ITER,
}


@dataclass(frozen=True)
class Param:
    """One parameter. ``shape`` () is a scalar; matrices are row-major in C and TOML.

    kind: "real" (double), "int" or "bool" (int 0/1 in C).
    default: the paper's value (Scenario.paper(), tsr_rt_params_init, tsr_rt::Params{}),
        a number or a flat row-major list.
    recommended: the value of Scenario.recommended() where it differs from the paper;
        "computed" for sigma_eq means the computed equilibrium.
    lower/upper: element bounds, None for none; ``*_open`` makes the bound strict.
    finite: elements must be finite; "+inf" also admits +infinity (meaning "off").
    matrix: "spd" symmetric positive definite, "psd" symmetric positive semidefinite,
        "inertia" a rigid body's inertia (spd, principal moments obeying the triangle inequality).
    upper_limit: the upper bound is this LIMITS entry (written by name in C and C++).
    """

    name: str
    kind: str
    shape: tuple[int, ...]
    default: Any
    unit: str
    doc: str
    group: str
    lower: float | None = None
    lower_open: bool = False
    upper: float | None = None
    upper_limit: str | None = None
    finite: str = "yes"
    matrix: str | None = None
    recommended: Any = None

    @property
    def size(self) -> int:
        return math.prod(self.shape) if self.shape else 1


def _diag(*v: float) -> list[float]:
    n = len(v)
    return [float(v[i]) if i == j else 0.0 for i in range(n) for j in range(n)]


# The paper's reported equilibrium, Euler 1-2-3 [-13.48, -5.78, 49.11] deg (docs/paper.md), as the
# MRP rotations.from_euler123 gives for it (tests/test_scenario.py recomputes it).
PAPER_SIGMA_EQ_EULER_DEG = (-13.48, -5.78, 49.11)
_PAPER_SIGMA_EQ = [-0.06707575127298279, 0.0016679625692543182, 0.21980244429055765]

INF = math.inf

PARAMS: tuple[Param, ...] = (
    # --- plant: the debris, the capture and the tether (paper Section 2) ----------------------
    Param("J", "real", (3, 3), _diag(1500.0, 2000.0, 3000.0), "kg m^2",
          "debris inertia about its centre of mass, body frame", "plant", matrix="inertia"),
    Param("C", "real", (3,), [2.0, 0.0, 0.577], "m",
          "capture point (the TM base) in the body frame", "plant"),
    Param("alpha", "real", (), math.radians(2.0), "rad", "TM axis angle alpha (docs/paper.md)", "plant"),
    Param("beta", "real", (), math.radians(2.0), "rad", "TM axis angle beta (docs/paper.md)", "plant"),
    Param("l0", "real", (), 1.7, "m", "initial TM length |CN0|", "plant", lower=0.0, lower_open=True),
    Param("T", "real", (3,), [0.0, 75.0, 0.0], "N",
          "tether tension in LVLH (its direction defines the equilibrium)", "plant"),
    Param("sigma_eq", "real", (3,), _PAPER_SIGMA_EQ, "",
          "equilibrium attitude, MRP LVLH -> body (Eq. 3); the paper's reported value by "
          "default, whose residual torque is 3.25e-3 N m", "plant", recommended="computed"),
    # --- bounds (Eq. 10) ----------------------------------------------------------------------
    Param("dl_min", "real", (), 0.0, "m",
          "TM stroke, lower end: dl_min <= dl <= dl_max (0: the paper's; above 0 for a TM held or "
          "stuck out, e.g. by set_bounds)", "bounds", lower=0.0),
    Param("dl_max", "real", (), 1.0, "m", "TM stroke: dl_min <= dl <= dl_max", "bounds", lower=0.0),
    Param("tau_min", "real", (3,), [-15.0] * 3, "N m", "thruster torque lower bounds", "bounds"),
    Param("tau_max", "real", (3,), [15.0] * 3, "N m", "thruster torque upper bounds", "bounds"),
    Param("dl_rate_max", "real", (), INF, "m/s",
          "TM speed limit |dl(n) - dl(n-1)| <= dl_rate_max dT as hard QP rows; inf = off",
          "bounds", lower=0.0, lower_open=True, finite="+inf", recommended=0.1),
    # --- discretisation -----------------------------------------------------------------------
    Param("dT", "real", (), 0.1, "s", "MPC sample time", "discretisation", lower=0.0, lower_open=True),
    Param("m", "int", (), 5, "", "RK4 substeps per sample (substep dT/m)", "discretisation",
          lower=1, upper_limit="MAX_SUBSTEPS"),
    Param("N", "int", (), 2, "samples", "prediction horizon", "discretisation",
          lower=1, upper_limit="MAX_HORIZON", recommended=10),
    # --- cost (Eq. 9) and formulation options beyond the paper ---------------------------------
    Param("Q", "real", (6, 6), _diag(1.2e4, 1.5e4, 1e4, 2500.0, 2500.0, 2500.0), "",
          "stage weight on x = [sigma_e, omega_e]", "cost", matrix="psd"),
    Param("R_l", "real", (), 5.0, "1/m^2", "weight on dl increments", "cost", lower=0.0, lower_open=True),
    Param("R_tau", "real", (3, 3), _diag(1e-3, 1e-3, 1e-3), "1/(N m)^2",
          "weight on thrust increments", "cost", matrix="spd"),
    Param("S_l", "real", (), 0.0, "1/m^2",
          "weight on dl itself (its deviation from the equilibrium value 0)", "cost", lower=0.0,
          recommended=1000.0),
    Param("S_tau", "real", (3, 3), _diag(0.0, 0.0, 0.0), "1/(N m)^2",
          "weight on the thrust itself", "cost", matrix="psd", recommended=_diag(0.1, 0.1, 0.1)),
    Param("terminal_weight", "real", (), 0.0, "", "adds terminal_weight * Q on x(N)", "cost", lower=0.0),
    Param("terminal_soft", "real", (), 0.0, "",
          "soft terminal condition x(N) = 0: adds terminal_soft * I on x(N)", "cost", lower=0.0),
    Param("terminal_riccati", "bool", (), False, "",
          "adds the discrete Riccati solution at the equilibrium on x(N)", "cost", recommended=True),
    Param("stage_from_one", "bool", (), False, "",
          "stage cost on x(1..N) instead of Eq. 9's x(0..N-1)", "cost"),
    Param("track_equilibrium_set", "bool", (), False, "",
          "regulate to the nearest point of the equilibrium circle (any twist about the tether "
          "line), re-chosen every sample from the predicted attitude, instead of the fixed "
          "sigma_eq; Q's weight on the twist is scaled by set_twist_weight", "cost"),
    Param("set_twist_weight", "real", (), 0.0, "",
          "with track_equilibrium_set: the fraction of Q's attitude weight kept on the twist "
          "about the lever arm (0 free, 1 as Q)", "cost", lower=0.0, upper=1.0),
    # --- solver -------------------------------------------------------------------------------
    Param("max_sqp_iter", "int", (), 1, "", "SQP iterations per step; 1 = real-time iteration",
          "solver", lower=1),
    Param("sqp_tol", "real", (), 1e-10, "",
          "with max_sqp_iter > 1: stop when max |du| is below this", "solver", lower=0.0),
    Param("qp_max_iter", "int", (), 500, "",
          "cap per QP solve: active-set changes on the dense path; on the stagewise path the "
          "interior-point iterations, at most STAGEWISE_MAX_ITER", "solver", lower=1),
    Param("qp_path", "int", (), 0, "",
          "QP of each step: 0 auto (dense below N = STAGEWISE_FROM_N, stagewise from it), 1 dense "
          "condensed (dual active set, O(N^3)), 2 stagewise (interior point with a Riccati "
          "recursion, O(N)); both give the same solution", "solver", lower=0, upper=2),
    Param("qp_warm_start", "bool", (), True, "",
          "start each QP from the last active set, shifted one stage; false solves every QP cold",
          "solver"),
    Param("relinearize_threshold", "real", (), 0.25, "",
          "max |sigma_e - predicted| before feedback re-linearises at the measurement", "solver",
          lower=0.0),
    # --- measurements and tension handling ----------------------------------------------------
    Param("slack_tension", "real", (), 1.0, "N",
          "below this |T| the tether counts as slack: the equilibrium is held, thrusters only",
          "measurements", lower=0.0),
    Param("follow_tension", "bool", (), True, "",
          "a new tension direction moves sigma_eq to the nearest equilibrium of that direction",
          "measurements"),
    Param("max_predicted_samples", "int", (), 10, "samples",
          "samples in a row with no navigation (feedback_predicted) that the controller flies on "
          "its own prediction (status 6); past them the safe control (status 7); 0: none",
          "measurements", lower=0),
    Param("tension_timeout", "real", (), INF, "s",
          "longest a tension measurement stays current: past it (no set_tension or measure_tension "
          "for longer) the controller keeps the last one and reports it stale (status 8, "
          "info.tension_stale); inf = never stale", "measurements", lower=0.0, lower_open=True,
          finite="+inf"),
    Param("max_measured_rate", "real", (), 10.0, "rad/s",
          "a measured |omega| above this is invalid (status 4, safe control)", "measurements",
          lower=0.0, lower_open=True),
    # --- uncertain dynamics: the online estimate of J and C (inertia_estimator.hpp) -----------
    Param("adaptive", "bool", (), False, "",
          "estimate J (all six entries) and C online by recursive least squares on Euler's equation, "
          "from the measured sigma, omega and tension and the applied control, and give the model the "
          "estimate and the equilibrium of its lever arm (on the prepared path)", "adaptive"),
    Param("adapt_window", "int", (), 10, "samples",
          "Euler's equation is integrated (trapezoid per sample) over this many sample intervals; one "
          "estimator update per window", "adaptive", lower=1),
    Param("adapt_forgetting", "real", (), 0.99, "",
          "forgetting factor per update (memory about 1/(1 - this) windows); the covariance trace "
          "never exceeds the prior's, so a still debris cannot wind it up", "adaptive",
          lower=0.0, lower_open=True, upper=1.0),
    Param("adapt_residual_std", "real", (), 0.3, "N m s",
          "standard deviation of the residual of Euler's equation integrated over one window, besides "
          "the rate noise: integration error and the tension and attitude measurement errors", "adaptive",
          lower=0.0, lower_open=True),
    Param("adapt_rate_noise", "real", (), 1e-4, "rad/s",
          "standard deviation of the measured body rate, per axis: the window's weight counts the noise "
          "it puts on J (omega_end - omega_start), and adapt_excitation gates on it; 0 = noise-free",
          "adaptive", lower=0.0),
    Param("adapt_excitation", "real", (), 10.0, "",
          "a window updates the estimate only if its rate regressor (Frobenius norm of the J columns, "
          "rad/s) is at least this times adapt_rate_noise: no update and no forgetting while the "
          "debris is too still to show J", "adaptive", lower=0.0),
    Param("adapt_J_range", "real", (), 0.5, "",
          "trust region: every entry of the J the model uses stays within +/- this times the largest "
          "principal moment of the nominal J; the prior standard deviation is half of it", "adaptive",
          lower=0.0, lower_open=True, upper=1.0),
    Param("adapt_C_range", "real", (), 0.5, "m",
          "trust region: every axis of the C the model uses stays within +/- this of the nominal C; "
          "the prior standard deviation is half of it", "adaptive", lower=0.0, lower_open=True),
    Param("adapt_max_step", "real", (), 0.2, "",
          "largest change per update of any entry of the J and C the model uses, as a fraction of its "
          "trust region (the least-squares estimate itself is not held back)", "adaptive",
          lower=0.0, lower_open=True, upper=1.0),
)

BY_NAME: dict[str, Param] = {p.name: p for p in PARAMS}

# Scenario.tether_only(): the recommended preset with the thrusters off, damping with dl alone
# (the paper's open problem). The TM stroke dl_max and speed limit dl_rate_max stay the
# recommended ones. Chosen by measurement (docs/studies.md, "Tether-only detumbling"): the swing is slow
# (period ~75 s), so a 6-s horizon, a light dl increment weight and no weight on dl itself;
# the twist about the tether line and the angular momentum along it are out of reach of the
# tension, so the target is the equilibrium circle and there is no Riccati terminal weight (the
# linearisation is not stabilisable).
TETHER_ONLY: dict[str, Any] = {
    "tau_min": [0.0, 0.0, 0.0],
    "tau_max": [0.0, 0.0, 0.0],
    "S_tau": _diag(0.0, 0.0, 0.0),
    "S_l": 0.0,
    "R_l": 0.1,
    "N": 60,
    "terminal_riccati": False,
    "track_equilibrium_set": True,
}


def layout_string() -> str:
    """Names, kinds and sizes in order: what a caller's tsr_rt_params layout depends on."""
    return ";".join(f"{p.name}:{p.kind}:{p.size}" for p in PARAMS)


def layout_version() -> int:
    """A 32-bit fingerprint of :func:`layout_string` (FNV-1a), written into tsr_rt_params
    so that tsr_rt_create can tell a caller built against another layout."""
    h = 0x811C9DC5
    for byte in layout_string().encode():
        h = ((h ^ byte) * 0x01000193) & 0xFFFFFFFF
    return h
