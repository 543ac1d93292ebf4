"""Python face of the C++ SQP-RTI controller (tsr_rt._core.Controller)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .core_params import to_params
from .scenario import Scenario

Arr = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class StepInfo:
    """What one control step did. Times are seconds, measured in C++ (steady clock)."""

    status: int             # 0 ok; see status_text (C++ tsr_rt::Status)
    status_text: str
    qp_status: int
    qp_iterations: int
    sqp_iterations: int
    cost: float             # Eq. 9 (+ terminal terms) along the predicted trajectory
    prepare_time: float     # of the preparation run by this call (0 if none)
    feedback_time: float
    relinearized: bool      # the feedback had to linearise at the measurement
    clipped: bool           # the output was clipped to the bounds or the TM rate limit
    slack: bool             # the last tension is below the slack threshold: thrusters only
    x: Arr                  # the error state [sigma_e, omega_e] used

    @property
    def ok(self) -> bool:
        return self.status == 0


def _meas(name: str, v: ArrayLike) -> Arr:
    """A measurement 3-vector for the binding, which itself raises ValueError if not finite."""
    if type(v) is np.ndarray and v.dtype == np.float64 and v.shape == (3,):
        return v  # fast path: the per-step Python overhead is most of a step's cost
    return _vec(name, v, 3)


def _vec(name: str, v: ArrayLike, n: int) -> Arr:
    a = np.asarray(v)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
    if a.dtype.kind not in "fiu":  # float, signed or unsigned int; not bool, complex, timedelta
        raise ValueError(f"{name} must be real numbers, got dtype {a.dtype}")
    a = a.astype(float)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a}")
    return a


class Controller:
    """SQP real-time-iteration NMPC of the paper (Section 3) on a Scenario.

    ``step`` takes the navigation solution: sigma, the MRP of the debris body relative to
    LVLH, and omega, the body rate [rad/s]. The error state of Eq. 4 and the MRP shadow set
    are handled inside. ``overrides`` replace scenario fields by name (docs/parameters.md),
    for example ``max_sqp_iter=20`` to iterate each step to convergence (for checks).
    """

    def __init__(self, scenario: Scenario, **overrides: Any) -> None:
        if overrides:
            scenario = dataclasses.replace(scenario, **overrides)
        self.scenario = scenario
        try:
            self._c = _core.Controller(to_params(scenario))
        except (ValueError, RuntimeError) as e:  # std::invalid_argument arrives as ValueError
            raise ValueError(str(e)) from None
        self._tension = np.array(scenario.T, dtype=float)

    def _set_tension(self, tension: ArrayLike | None) -> None:
        if tension is None:
            return
        T = _vec("tension", tension, 3)
        if not np.array_equal(T, self._tension):
            self._tension = T.copy()
            self._c.set_tension(T)


    def step(self, sigma: ArrayLike, omega: ArrayLike, tension: ArrayLike | None = None
             ) -> tuple[Arr, StepInfo]:
        """Feedback on the measurement, then prepare the next sample. Returns (u, info)."""
        s, w = _meas("sigma", sigma), _meas("omega", omega)
        self._set_tension(tension)
        u, t = self._c.step(s, w)
        return u, StepInfo(*t)

    def feedback(self, sigma: ArrayLike, omega: ArrayLike, tension: ArrayLike | None = None
                 ) -> tuple[Arr, StepInfo]:
        """Only the measurement-dependent half: QP on the prepared linearisation."""
        s, w = _meas("sigma", sigma), _meas("omega", omega)
        self._set_tension(tension)
        u, t = self._c.feedback(s, w)
        return u, StepInfo(*t)

    def prepare(self) -> float:
        """Linearise along the shifted plan for the next feedback; returns its time [s]."""
        return float(self._c.prepare())

    def reset(self, u_prev: ArrayLike | None = None) -> None:
        """Forget the plan. ``u_prev`` is the control applied before the next step (default 0)."""
        self._c.reset(np.zeros(4) if u_prev is None else _vec("u_prev", u_prev, 4))

    def error_state(self, sigma: ArrayLike, omega: ArrayLike) -> Arr:
        """Eq. 4's error state [sigma_e, omega_e] with |sigma_e| <= 1."""
        return np.array(self._c.error_state(_vec("sigma", sigma, 3), _vec("omega", omega, 3)))

    @property
    def qp_path(self) -> int:
        """The QP path in use: 1 dense condensed, 2 stagewise (``qp_path`` resolved for N)."""
        return int(self._c.qp_path)

    def last_qp(self) -> tuple[Arr, Arr, Arr, Arr, Arr]:
        """(H, g, lb, ub, z) of the QP solved by the last feedback (valid until prepare):
        min 1/2 z'Hz + g'z s.t. lb <= z <= ub over the stacked control corrections. Dense path
        only (RuntimeError on the stagewise one)."""
        return tuple(np.array(a) for a in self._c.last_qp())  # type: ignore[return-value]

    @property
    def memory_bytes(self) -> int:
        """Bytes of the C++ controller instance and all its buffers."""
        return int(self._c.memory_bytes)

    @property
    def sigma_eq(self) -> Arr:
        """The equilibrium the controller regulates to (moves with the tension direction)."""
        return np.array(self._c.sigma_eq)

    def plan(self) -> Arr:
        """The current control plan, shape (N, 4)."""
        return np.array(self._c.plan())
