"""Python face of the C++ SQP-RTI controller (tsr_rt._core.Controller)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .core_params import core, to_params
from .scenario import ParameterRefusal, Scenario

Arr = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class StepInfo:
    """What one control step did. Times are seconds, measured in C++ (steady clock).

    The fields of what :meth:`Controller.step` returns (:class:`tsr_rt._core.StepInfo`, the C++
    struct itself); this plain record is for other controllers (baselines, test doubles)."""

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
    predicted: int = 0      # samples in a row without a measurement, this one included
    tension_age: float = 0.0    # [s] since the last tension measurement
    tension_stale: bool = False  # older than the scenario's tension_timeout (status 8)

    @property
    def ok(self) -> bool:
        return self.status == 0


class Controller:
    """SQP real-time-iteration NMPC of the paper (Section 3) on a Scenario.

    ``step`` takes the navigation solution: sigma, the MRP of the debris body relative to
    LVLH, and omega, the body rate [rad/s]. The error state of Eq. 4 and the MRP shadow set
    are handled inside. ``overrides`` replace scenario fields by name (docs/parameters.md),
    for example ``max_sqp_iter=20`` to iterate each step to convergence (for checks).

    ``on_invalid`` says what a non-finite measurement does: "raise" (the default) raises
    ValueError; "status" takes the C API's path, status 4 (invalid measurement) with the safe
    control (hold dl, zero thrust, in bounds), so a flight loop written in Python can run it
    as the C one does. A rate above ``max_measured_rate`` is status 4 in both modes.

    ``precision`` is the scalar the C++ controller computes in: "float64" (the default build),
    or "float32", the build for single-precision FPUs (TSR_RT_REAL=float), to see its effect
    before flight. Arrays in and out are float64 either way.
    """

    def __init__(self, scenario: Scenario, *, on_invalid: str = "raise", precision: str = "float64",
                 **overrides: Any) -> None:
        if on_invalid not in ("raise", "status"):
            raise ValueError(f'on_invalid must be "raise" or "status", got {on_invalid!r}')
        self._finite = on_invalid == "raise"
        self._core = core(precision)
        self.precision = precision
        if overrides:
            scenario = dataclasses.replace(scenario, **overrides)
        self.scenario = scenario
        try:
            self._c = self._core.Controller(to_params(scenario, precision=precision))
        except (ValueError, RuntimeError) as e:  # std::invalid_argument arrives as ValueError
            raise ValueError(str(e)) from None

    def step(self, sigma: ArrayLike, omega: ArrayLike, tension: ArrayLike | None = None
             ) -> tuple[Arr, "_core.StepInfo"]:
        """Feedback on the measurement, then prepare the next sample. Returns (u, info): a new
        array of 4 and the step's :class:`tsr_rt._core.StepInfo` (the fields of
        :class:`StepInfo`; ``x`` and ``status_text`` are made when read). sigma: MRP LVLH ->
        body; omega: body rate [rad/s]; tension: measured T, LVLH [N] (None: no new one; given,
        it is set when it differs from the controller's). Raises ValueError on a malformed
        measurement, and on a non-finite one unless on_invalid="status", naming it (the C++
        binding reads and checks every argument, once)."""
        if tension is not None:
            self._c.measure_tension(tension)
        return self._c.step(sigma, omega, self._finite)

    def feedback(self, sigma: ArrayLike, omega: ArrayLike, tension: ArrayLike | None = None
                 ) -> tuple[Arr, "_core.StepInfo"]:
        """Only the measurement-dependent half: QP on the prepared linearisation (as step)."""
        if tension is not None:
            self._c.measure_tension(tension)
        return self._c.feedback(sigma, omega, self._finite)

    def step_predicted(self) -> tuple[Arr, "_core.StepInfo"]:
        """A sample with no navigation, then prepare the next: the controller flies its own
        prediction (status 6) for up to the scenario's ``max_predicted_samples`` in a row, then
        returns the safe control (status 7, navigation lost) until a measurement comes back.
        Returns (u, info) as :meth:`step`; ``info.predicted`` counts the samples in a row."""
        return self._c.step_predicted()

    def feedback_predicted(self) -> tuple[Arr, "_core.StepInfo"]:
        """Only the feedback half of :meth:`step_predicted`."""
        return self._c.feedback_predicted()

    def prepare(self) -> float:
        """Linearise along the shifted plan for the next feedback; returns its time [s]."""
        return float(self._c.prepare())

    def reset(self, u_prev: ArrayLike | None = None) -> None:
        """Forget the plan. ``u_prev`` is the control applied before the next step (default 0)."""
        self._c.reset(np.zeros(4) if u_prev is None else u_prev)

    def error_state(self, sigma: ArrayLike, omega: ArrayLike) -> Arr:
        """Eq. 4's error state [sigma_e, omega_e] with |sigma_e| <= 1."""
        return np.array(self._c.error_state(sigma, omega))

    def set_bounds(self, lower: ArrayLike, upper: ArrayLike) -> None:
        """New bounds on u = [dl m, tau_x, tau_y, tau_z N m] from the next step on, for an
        actuator lost (lower = upper = 0 on a thrust axis), derated, or stuck (lower = upper):
        the plan, warm start, tension state and estimate are kept, and the last applied control
        moves into the new box. Validated as the scenario's bounds are; raises
        :class:`~tsr_rt.scenario.ParameterRefusal` (a ValueError, with its ``kind``) and
        changes nothing if refused."""
        kind, message = self._c.set_bounds(lower, upper)
        if message:
            raise ParameterRefusal(f"set_bounds: {message}", kind)

    def snapshot(self) -> bytes:
        """Everything the next controls depend on, as bytes with a header and a CRC-32 (as
        ``tsr_rt_snapshot``): for a processor reset, or to branch a run."""
        return self._c.snapshot()

    def restore(self, data: bytes) -> None:
        """Take the state of :meth:`snapshot` (of a controller created with the same scenario):
        from the next step on, the controls are those of the controller it was taken from, bit
        for bit. Raises ValueError, changing nothing, if ``data`` is truncated, corrupt, of
        another version or layout, or of other parameters."""
        message = self._c.restore(bytes(data))
        if message:
            raise ValueError(f"restore: {message}")

    @property
    def bounds(self) -> tuple[Arr, Arr]:
        """(lower, upper) bounds of u in use, [m, N m x3]: the scenario's, or set_bounds' last."""
        lower, upper = self._c.bounds
        return np.array(lower), np.array(upper)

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

    @property
    def inertia_estimate(self) -> Arr:
        """The inertia the controller's model uses, (3, 3) [kg m^2] about the debris CoM in body
        axes: the scenario's ``J``, or with ``adaptive`` the online estimate as the estimator's
        guards let it through (a new array at each access)."""
        return np.array(self._c.inertia_estimate)

    @property
    def capture_point_estimate(self) -> Arr:
        """The capture point the controller's model uses, (3,) [m] in body axes: the scenario's
        ``C``, or with ``adaptive`` the online estimate (a new array at each access)."""
        return np.array(self._c.capture_point_estimate)

    @property
    def estimator_counts(self) -> dict[str, int]:
        """What the ``adaptive`` estimator did so far: ``updates`` (windows that updated the
        estimate), ``not_excited`` (windows too still to show J, skipped), ``rejected``
        (non-finite data), ``fallbacks`` (a guard failed: back to the nominal J and C). All 0
        when ``adaptive`` is off."""
        return {k: int(v) for k, v in self._c.estimator_counts.items()}

    def predicted_states(self) -> Arr | None:
        """The state trajectory x(0..N) of the last feedback's solution, shape (N+1, 6): the
        error states [sigma_e, omega_e] (Eq. 4), x(0) the measured one, then the controller's
        model driven by the applied control and the rest of the solution (acados'
        ``get(stage, "x")``). None before the first feedback, after ``reset`` or an invalid
        measurement."""
        x = self._c.predicted_states()
        return None if x is None else np.array(x)

    def plan(self) -> Arr:
        """The current control plan, shape (N, 4)."""
        return np.array(self._c.plan())
