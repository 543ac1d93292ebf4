"""Every class of bad input, through the Python API and the C API, with the exact error or
status it must give (issue 6, item 1).

Python API (tsr_rt.Controller, tsr_rt.Scenario): non-finite or malformed arguments raise
ValueError naming the argument, before anything reaches C++, and leave the controller as it
was; inconsistent scenarios raise ValueError at construction naming the field.

C API (tsr_rt.h, driven through tsr_rt._testing.CApiController): a bad measurement returns
TSR_RT_INVALID_MEASUREMENT (4) with the safe control (hold dl, zero thrust, clipped into the
bounds) and the next good measurement recovers with TSR_RT_OK; bad parameters make
tsr_rt_create return TSR_RT_INVALID_PARAMS (101) with a message (CApiController raises
ValueError "invalid parameters: <message>", the text of tsr_rt_status_string(101) and of the
message tsr_rt_create wrote). NULL pointers, non-finite reset/set_tension arguments and the
message buffer contract (INVALID_ARGUMENT = 100) need C: fuzz/fuzz_c_api.c checks them at
start-up, run by tests/test_fuzz.py.

Tests marked xfail(strict=True) pin a bug found here (see the reason); they turn into a
failure (XPASS) once the bug is fixed, so the marker gets removed with the fix.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tsr_rt import _core, _testing, Controller, Scenario
from tsr_rt.geometry import tm_axis

NAN, INF = float("nan"), float("inf")
STATUS_OK, STATUS_INVALID_MEASUREMENT = 0, 4
W_GOOD = np.array([0.01, -0.02, 0.015])  # a quiet tumble [rad/s]
S_GOOD = np.array([0.05, -0.02, 0.1])


def _in_bounds(u: np.ndarray, s: Scenario) -> bool:
    return (u.shape == (4,) and bool(np.all(np.isfinite(u))) and 0.0 <= u[0] <= s.dl_max
            and bool(np.all(s.tau_min <= u[1:])) and bool(np.all(u[1:] <= s.tau_max)))


def _warm(ctrl, n: int = 5) -> np.ndarray:
    """A few good steps so the controller holds a plan and a nonzero dl."""
    u = None
    for _ in range(n):
        u, _ = ctrl.step(S_GOOD, W_GOOD)
    return u


# --- Python API: measurements --------------------------------------------------------------

BAD_VALUES = [NAN, INF, -INF]


@pytest.mark.parametrize("arg", ["sigma", "omega", "tension"])
@pytest.mark.parametrize("bad", BAD_VALUES, ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("index", [0, 2])
def test_python_nonfinite_measurement_raises_naming_the_argument(paper, arg, bad, index) -> None:
    ctrl, twin = Controller(paper), Controller(paper)
    _warm(ctrl), _warm(twin)
    v = {"sigma": S_GOOD.copy(), "omega": W_GOOD.copy(), "tension": np.array(paper.T, dtype=float)}
    v[arg][index] = bad
    with pytest.raises(ValueError, match=rf"^{arg} must be finite"):
        ctrl.step(v["sigma"], v["omega"], tension=v["tension"])
    with pytest.raises(ValueError, match=rf"^{arg} must be finite"):
        ctrl.feedback(v["sigma"], v["omega"], tension=v["tension"])
    # Nothing reached the controller: it continues exactly like its twin that saw no bad input.
    u, info = ctrl.step(S_GOOD, W_GOOD)
    u_twin, _ = twin.step(S_GOOD, W_GOOD)
    assert info.status == STATUS_OK
    np.testing.assert_array_equal(u, u_twin)


@pytest.mark.parametrize("bad", BAD_VALUES, ids=["nan", "inf", "-inf"])
def test_python_nonfinite_reset_and_error_state_raise(paper, bad) -> None:
    ctrl = Controller(paper)
    with pytest.raises(ValueError, match=r"^u_prev must be finite"):
        ctrl.reset([0.1, bad, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"^sigma must be finite"):
        ctrl.error_state([bad, 0.0, 0.0], W_GOOD)
    with pytest.raises(ValueError, match=r"^omega must be finite"):
        ctrl.error_state(S_GOOD, [0.0, 0.0, bad])


# Malformed arrays: (value, expected message after "<arg> must ").
MALFORMED = {
    "complex": (np.array([0.1, 0.0, 0.0]) + 1e-3j, r"be real numbers, got dtype complex128"),
    "complex_zero_imag": (np.zeros(3, dtype=complex), r"be real numbers, got dtype complex128"),
    "strings": (["0.1", "0", "0"], r"be real numbers, got dtype <U3"),
    "bytes": (np.array([b"a", b"b", b"c"]), r"be real numbers, got dtype \|S1"),
    "object": (np.array([0.1, 0.0, 0.0], dtype=object), r"be real numbers, got dtype object"),
    "object_mixed": (np.array([0.1, None, 0.0], dtype=object), r"be real numbers, got dtype object"),
    "bool": (np.array([True, False, True]), r"be real numbers, got dtype bool"),
    "huge_int": ([10**400, 0, 0], r"be real numbers, got dtype object"),
    "column_3x1": (np.zeros((3, 1)), r"have shape \(3,\), got \(3, 1\)"),
    "row_1x3": (np.zeros((1, 3)), r"have shape \(3,\), got \(1, 3\)"),
    "short": (np.zeros(2), r"have shape \(3,\), got \(2,\)"),
    "long": (np.zeros(4), r"have shape \(3,\), got \(4,\)"),
    "empty": ([], r"have shape \(3,\), got \(0,\)"),
    "scalar": (0.1, r"have shape \(3,\), got \(\)"),
    "none": (None, r"have shape \(3,\), got \(\)"),
    "string_scalar": ("abc", r"have shape \(3,\), got \(\)"),
    "dict": ({"x": 1.0}, r"have shape \(3,\), got \(\)"),
}


# tension=None is not malformed: it means "no new tension measurement".
@pytest.mark.parametrize("arg, kind", [(a, k) for k in MALFORMED for a in ("sigma", "omega", "tension")
                                       if not (a == "tension" and k == "none")])
def test_python_malformed_measurement_raises_naming_the_argument(paper, arg, kind) -> None:
    value, message = MALFORMED[kind]
    ctrl = Controller(paper)
    args = {"sigma": S_GOOD, "omega": W_GOOD, "tension": None}
    args[arg] = value
    with pytest.raises(ValueError, match=rf"^{arg} must {message}"):
        ctrl.step(args["sigma"], args["omega"], tension=args["tension"])
    u, info = ctrl.step(S_GOOD, W_GOOD)  # and nothing changed
    assert info.status == STATUS_OK and _in_bounds(u, paper)


@pytest.mark.parametrize("arg", ["sigma", "omega"])
def test_python_ragged_measurement_raises_value_error(paper, arg) -> None:
    # numpy itself refuses a ragged list (ValueError "inhomogeneous shape"); it is still a
    # ValueError, though its text does not name the argument.
    ctrl = Controller(paper)
    args = {"sigma": S_GOOD, "omega": W_GOOD}
    args[arg] = [[0.1, 0.2], [0.3]]
    with pytest.raises(ValueError):
        ctrl.step(args["sigma"], args["omega"])


def test_python_timedelta_measurement_is_rejected(paper) -> None:
    ctrl = Controller(paper)
    with pytest.raises(ValueError, match=r"^sigma must be real numbers"):
        ctrl.step(np.array([1, 2, 3], dtype="m8[s]"), W_GOOD)


@pytest.mark.parametrize("sigma", [
    [1e300, 0.0, 0.0], [1e300, -1e300, 1e300], [-1.7e308, 1.7e308, 0.0], [1e154, 1e154, 1e154],
    [1e20, 3e19, -1e19],
], ids=["1e300_x", "1e300_xyz", "dbl_max", "1e154", "1e20"])
def test_python_huge_finite_sigma_is_a_valid_attitude(paper, sigma) -> None:
    """A huge MRP is a rotation of nearly 360 deg: its shadow set -s/|s|^2 is ~0, so the
    controller must treat it as the attitude sigma ~ 0 (finite, in-bounds control)."""
    ctrl, twin = Controller(paper), Controller(paper)
    for _ in range(3):
        u, info = ctrl.step(sigma, W_GOOD)
        u_zero, _ = twin.step(np.zeros(3), W_GOOD)
        assert info.status == STATUS_OK, info
        assert _in_bounds(u, paper)
        np.testing.assert_allclose(u, u_zero, rtol=0, atol=1e-9)
        assert np.all(np.isfinite(info.x))


@pytest.mark.parametrize("omega", [
    [1e300, 0.0, 0.0], [0.0, -1e300, 0.0], [0.0, 0.0, 1.7e308], [10.000000000000002, 0.0, 0.0],
    [0.0, -10.5, 0.0], [11.0, 11.0, 11.0],
], ids=["1e300", "-1e300", "dbl_max", "10+ulp", "-10.5", "11_each"])
def test_python_implausible_rate_gives_status_4_safe_control_and_recovers(paper, omega) -> None:
    """|omega_i| > 10 rad/s is an invalid measurement (Params::max_measured_rate):
    finite, so Python passes it on and the C++ status is 4 with the safe control."""
    ctrl = Controller(paper)
    u_prev = _warm(ctrl)
    assert u_prev[0] > 0.0  # a held dl that is not trivially 0
    u, info = ctrl.step(S_GOOD, omega)
    assert info.status == STATUS_INVALID_MEASUREMENT and info.status_text == "invalid measurement"
    np.testing.assert_array_equal(u, [u_prev[0], 0.0, 0.0, 0.0])  # hold dl, zero thrust
    u, info = ctrl.step(S_GOOD, W_GOOD)
    assert info.status == STATUS_OK and info.relinearized and _in_bounds(u, paper)


def test_python_rate_limit_is_the_norm_and_inclusive(paper) -> None:
    """|omega| > 10 rad/s (Euclidean norm, as tsr_rt.h says) is invalid; exactly 10 is valid."""
    ctrl = Controller(paper)
    for w, invalid in (([10.0, 0.0, 0.0], False), ([6.0, 8.0, 0.0], False), ([8.0, 8.0, 0.0], True),
                       ([-10.0, 10.0, -10.0], True)):
        u, info = ctrl.step(np.zeros(3), w)
        assert (info.status == STATUS_INVALID_MEASUREMENT) == invalid, (w, info)
        assert _in_bounds(u, paper)


@pytest.mark.parametrize("T", [[0.0, 1e300, 0.0], [1e300, 1e300, 1e300], [-1.7e308, 0.0, 0.0]],
                         ids=["1e300", "1e300_xyz", "-dbl_max"])
def test_python_huge_tension_is_safe_and_recovers(paper, T) -> None:
    """A finite but absurd tension is accepted (no ValueError); the model then overflows, so
    the QP fails (status 3, QP numerical failure) and the output must still be finite and in
    bounds; a normal tension afterwards recovers with status 0."""
    ctrl = Controller(paper)
    _warm(ctrl)
    for _ in range(3):
        u, info = ctrl.step(S_GOOD, W_GOOD, tension=T)
        assert _in_bounds(u, paper), (u, info)
        assert info.status in (0, 1, 3, 5)
    u, info = ctrl.step(S_GOOD, W_GOOD, tension=paper.T)
    assert info.status == STATUS_OK and _in_bounds(u, paper)


def test_python_tiny_and_zero_tension_are_slack_not_errors(paper) -> None:
    ctrl = Controller(paper)
    for T in ([0.0, 0.0, 0.0], [0.0, 1e-300, 0.0], [5e-324, 0.0, 0.0], [0.0, -0.5, 0.0]):
        u, info = ctrl.step(S_GOOD, W_GOOD, tension=T)
        assert info.slack and info.status == STATUS_OK and _in_bounds(u, paper), (T, info)
    u, info = ctrl.step(S_GOOD, W_GOOD, tension=paper.T)
    assert not info.slack and info.status == STATUS_OK


# --- Python API: scenarios -----------------------------------------------------------------

FIELD_ARRAYS = ["J", "C", "T", "tau_min", "tau_max", "Q", "R_tau", "S_tau"]
FIELD_FLOATS = ["alpha", "beta", "l0", "dl_max", "dT", "R_l", "S_l", "terminal_weight",
                "terminal_soft"]


def _with(s: Scenario, name: str, bad: float):
    v = getattr(s, name)
    if isinstance(v, np.ndarray):
        a = np.array(v, dtype=float)
        a.flat[0] = bad
        return a
    return bad


@pytest.mark.parametrize("name", FIELD_ARRAYS + FIELD_FLOATS + ["sigma_eq"])
@pytest.mark.parametrize("bad", BAD_VALUES, ids=["nan", "inf", "-inf"])
def test_scenario_nonfinite_field_raises_naming_it(paper, name, bad) -> None:
    value = _with(paper, name, bad) if name != "sigma_eq" else np.array([bad, 0.0, 0.0])
    with pytest.raises(ValueError, match=rf"^Scenario\.{name}(\[0\])? must be finite, got -?(nan|inf)$"):
        dataclasses.replace(paper, **{name: value})


@pytest.mark.parametrize("bad", [NAN, -INF, 0.0, -1.0], ids=["nan", "-inf", "zero", "negative"])
def test_scenario_bad_dl_rate_max(paper, bad) -> None:
    with pytest.raises(ValueError, match=r"^Scenario\.dl_rate_max must be (> 0|finite or \+inf), got "):
        dataclasses.replace(paper, dl_rate_max=bad)
    dataclasses.replace(paper, dl_rate_max=INF)  # +inf is "no limit"


def _zero_lever_C(s: Scenario) -> np.ndarray:
    return -s.l0 * tm_axis(s.alpha, s.beta)


INCONSISTENT = {
    # name: (field values, regex of the message)
    "tau_crossed": ({"tau_min": [20.0, -15.0, -15.0]}, r"^Scenario\.tau_min\[0\] = 20 must be <= tau_max\[0\] = 15$"),
    "tau_crossed_z": ({"tau_max": [15.0, 15.0, -16.0]}, r"^Scenario\.tau_min\[2\] = -15 must be <= tau_max\[2\] = -16$"),
    "dl_max_negative": ({"dl_max": -1.0}, r"^Scenario\.dl_max must be >= 0, got -1$"),
    "J_indefinite": ({"J": np.diag([1500.0, -2000.0, 3000.0])}, r"^Scenario\.J must be symmetric positive definite: smallest eigenvalue -2000$"),
    "J_singular": ({"J": np.diag([1500.0, 0.0, 3000.0])}, r"^Scenario\.J must be symmetric positive definite: smallest eigenvalue 0$"),
    "J_zero": ({"J": np.zeros((3, 3))}, r"^Scenario\.J must be symmetric positive definite"),
    "J_asymmetric": ({"J": np.array([[1500.0, 10.0, 0], [0, 2000.0, 0], [0, 0, 3000.0]])},
                     r"^Scenario\.J must be symmetric positive definite: max \|J - J'\| = 10$"),
    "J_triangle_npd": ({"J": np.array([[1.0, 2.0, 0], [2.0, 1.0, 0], [0, 0, 1.0]])},
                       r"^Scenario\.J must be symmetric positive definite: smallest eigenvalue -(1|0\.99+\d*)$"),
    "lever_arm_zero": ({"C": None}, r"^Scenario: the lever arm BN0 = C \+ l0 a is zero"),
    "T_zero": ({"T": [0.0, 0.0, 0.0]}, r"^Scenario\.T must be nonzero"),
    "l0_zero": ({"l0": 0.0}, r"^Scenario\.l0 must be > 0"),
    "l0_negative": ({"l0": -1.7}, r"^Scenario\.l0 must be > 0"),
    "N_zero": ({"N": 0}, r"^Scenario\.N must be >= 1, got 0$"),
    "N_101": ({"N": 101}, r"^Scenario\.N must be <= 100, got 101$"),
    "N_negative": ({"N": -3}, r"^Scenario\.N must be >= 1, got -3$"),
    "N_fractional": ({"N": 2.5}, r"^Scenario\.N must be an integer, got 2\.5"),
    "N_string": ({"N": "2"}, r"^Scenario\.N must be an integer, got '2'"),
    "N_bool": ({"N": True}, r"^Scenario\.N must be an integer, got True"),
    "m_zero": ({"m": 0}, r"^Scenario\.m must be >= 1, got 0$"),
    "m_negative": ({"m": -1}, r"^Scenario\.m must be >= 1, got -1$"),
    "m_huge": ({"m": 1001}, r"^Scenario\.m must be <= 1000, got 1001$"),
    "m_fractional": ({"m": 1.5}, r"^Scenario\.m must be an integer, got 1\.5"),
    "dT_zero": ({"dT": 0.0}, r"^Scenario\.dT must be > 0, got 0$"),
    "dT_negative": ({"dT": -0.1}, r"^Scenario\.dT must be > 0, got -0\.1$"),
    "Q_indefinite": ({"Q": -np.eye(6)}, r"^Scenario\.Q must be symmetric positive semidefinite: smallest eigenvalue -1$"),
    "Q_asymmetric": ({"Q": np.eye(6) + np.eye(6, k=1)}, r"^Scenario\.Q must be symmetric positive semidefinite"),
    "R_l_zero": ({"R_l": 0.0}, r"^Scenario\.R_l must be > 0"),
    "R_tau_singular": ({"R_tau": np.zeros((3, 3))}, r"^Scenario\.R_tau must be symmetric positive definite"),
    "S_l_negative": ({"S_l": -1.0}, r"^Scenario\.S_l must be >= 0"),
    "S_tau_indefinite": ({"S_tau": -np.eye(3)}, r"^Scenario\.S_tau must be symmetric positive semidefinite"),
    "terminal_weight_negative": ({"terminal_weight": -1.0}, r"^Scenario\.terminal_weight must be >= 0, got -1$"),
    "terminal_soft_negative": ({"terminal_soft": -1.0}, r"^Scenario\.terminal_soft must be >= 0, got -1$"),
    "J_shape": ({"J": np.eye(2)}, r"^Scenario\.J must have shape \(3, 3\), got \(2, 2\)"),
    "C_shape": ({"C": [1.0, 2.0]}, r"^Scenario\.C must have shape \(3,\), got \(2,\)"),
    "T_column": ({"T": np.zeros((3, 1))}, r"^Scenario\.T must have shape \(3,\), got \(3, 1\)"),
    "sigma_eq_shape": ({"sigma_eq": [0.1, 0.2]}, r"^Scenario\.sigma_eq must have shape \(3,\) or be None"),
    "J_strings": ({"J": [["a"] * 3] * 3}, r"^Scenario\.J must be an array of real numbers"),
    "alpha_string": ({"alpha": "0.1"}, r"^Scenario\.alpha must be a number, got '0\.1'"),
    "dT_bool": ({"dT": True}, r"^Scenario\.dT must be a number, got True"),
    "riccati_int": ({"terminal_riccati": 1}, r"^Scenario\.terminal_riccati must be true or false, got 1"),
}


@pytest.mark.parametrize("case", list(INCONSISTENT))
def test_scenario_inconsistent_raises_naming_the_field(paper, case) -> None:
    fields, message = INCONSISTENT[case]
    fields = {k: (_zero_lever_C(paper) if (case == "lever_arm_zero" and k == "C") else v) for k, v in fields.items()}
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(paper, **fields)


def test_scenario_nearly_zero_lever_arm(paper) -> None:
    # 1e-12 m of lever arm (rounding of C = -l0 a) still counts as zero.
    C = _zero_lever_C(paper) + np.array([1e-12, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"lever arm BN0 = C \+ l0 a is zero"):
        dataclasses.replace(paper, C=C)


def test_scenario_complex_field_is_rejected(paper) -> None:
    with pytest.raises(ValueError, match=r"^Scenario\.J must be"):
        dataclasses.replace(paper, J=np.diag([1500.0, 2000.0, 3000.0]) * (1 + 1j))


def test_scenario_rejects_what_the_controller_rejects(paper) -> None:
    Q = np.array(paper.Q)
    Q[0, 1], Q[1, 0] = 1.0, 1.0 + 1e-6
    with pytest.raises(ValueError, match=r"^Scenario\.Q must be symmetric"):
        dataclasses.replace(paper, Q=Q)


def test_controller_rejects_slightly_asymmetric_Q_naming_it(paper) -> None:
    """Today's behaviour for the case above: a ValueError naming Q, from Controller()."""
    Q = np.array(paper.Q)
    Q[0, 1], Q[1, 0] = 1.0, 1.0 + 1e-6
    with pytest.raises(ValueError, match=r"Q must be symmetric"):
        Controller(dataclasses.replace(paper, Q=Q))


def test_huge_m_message_names_the_limit(paper) -> None:
    with pytest.raises(ValueError, match=r"m must be .*(<=|at most|1e6|1000000)"):
        Controller(dataclasses.replace(paper, m=10**7))


# --- C API: measurements ---------------------------------------------------------------------

def _c_warm(c, n: int = 5) -> np.ndarray:
    u = None
    for _ in range(n):
        u, st = c.step(S_GOOD, W_GOOD)
        assert st == STATUS_OK
    return np.array(u)


C_BAD_MEASUREMENTS = {
    "sigma_nan": ([NAN, 0.0, 0.0], W_GOOD),
    "sigma_inf": ([0.0, INF, 0.0], W_GOOD),
    "sigma_-inf": ([0.0, 0.0, -INF], W_GOOD),
    "omega_nan": (S_GOOD, [0.0, NAN, 0.0]),
    "omega_inf": (S_GOOD, [INF, 0.0, 0.0]),
    "omega_-inf": (S_GOOD, [0.0, 0.0, -INF]),
    "omega_1e300": (S_GOOD, [1e300, 0.0, 0.0]),
    "omega_-1e300": (S_GOOD, [0.0, -1e300, 0.0]),
    "omega_dbl_max": (S_GOOD, [0.0, 0.0, 1.7976931348623157e308]),
    "omega_10+ulp": (S_GOOD, [0.0, 0.0, 10.000000000000002]),
    "omega_-10.5": (S_GOOD, [-10.5, 0.0, 0.0]),
    "all_nan": ([NAN] * 3, [NAN] * 3),
}


@pytest.mark.parametrize("case", list(C_BAD_MEASUREMENTS))
def test_c_api_bad_measurement_status_4_safe_control_recovery(case) -> None:
    sigma, omega = C_BAD_MEASUREMENTS[case]
    c = _testing.CApiController()
    u_prev = _c_warm(c)
    assert u_prev[0] > 0.0
    for _ in range(2):  # repeated bad measurements keep holding the same dl
        u, st = c.step(np.array(sigma, dtype=float), np.array(omega, dtype=float))
        assert st == STATUS_INVALID_MEASUREMENT
        np.testing.assert_array_equal(u, [u_prev[0], 0.0, 0.0, 0.0])
    u, st = c.step(S_GOOD, W_GOOD)
    assert st == STATUS_OK and _in_bounds(np.array(u), Scenario.paper())


def test_c_api_safe_control_is_clipped_into_bounds_excluding_zero_thrust() -> None:
    """With a thrust box that excludes 0 the 'zero thrust' of the safe control is clipped
    to the nearest bound; with dl_rate_max the held dl is also within the rate limit."""
    c = _testing.CApiController({"tau_min": [1.0, -3.0, -2.0], "tau_max": [2.0, -1.0, 2.0],
                              "dl_rate_max": 0.05})
    u_prev = np.array(c.step(S_GOOD, W_GOOD)[0])
    u, st = c.step(S_GOOD, np.array([NAN, 0.0, 0.0]))
    assert st == STATUS_INVALID_MEASUREMENT
    np.testing.assert_array_equal(u, [u_prev[0], 1.0, -1.0, 0.0])
    u, st = c.step(S_GOOD, W_GOOD)
    assert st == STATUS_OK


@pytest.mark.parametrize("sigma", [[1e300, 0.0, 0.0], [1e300, -1e300, 1e300], [-1.7e308, 1.7e308, 0.0]],
                         ids=["1e300_x", "1e300_xyz", "dbl_max"])
def test_c_api_huge_finite_sigma_is_valid(sigma) -> None:
    c, twin = _testing.CApiController(), _testing.CApiController()
    for _ in range(3):
        u, st = c.step(np.array(sigma), W_GOOD)
        u_zero, _ = twin.step(np.zeros(3), W_GOOD)
        assert st == STATUS_OK and _in_bounds(np.array(u), Scenario.paper())
        np.testing.assert_allclose(u, u_zero, rtol=0, atol=1e-9)


# --- C API: tsr_rt_create ---------------------------------------------------------------------

_PAPER = Scenario.paper()
_LEVER0 = (-_PAPER.l0 * tm_axis(_PAPER.alpha, _PAPER.beta)).tolist()
_E6 = np.eye(6).ravel().tolist()
MSG = r"^invalid parameters: "
C_BAD_PARAMS = {
    "N_0": ({"N": 0}, r"N must be >= 1, got 0$"),
    "N_101": ({"N": 101}, r"N must be <= 100, got 101$"),
    "N_-1": ({"N": -1}, r"N must be >= 1, got -1$"),
    "m_0": ({"m": 0}, r"m must be >= 1, got 0$"),
    "m_-3": ({"m": -3}, r"m must be >= 1, got -3$"),
    "m_1001": ({"m": 1001}, r"m must be <= 1000, got 1001$"),
    "dT_0": ({"dT": 0.0}, r"dT must be > 0, got 0$"),
    "dT_-0.1": ({"dT": -0.1}, r"dT must be > 0, got -0\.1$"),
    "dT_nan": ({"dT": NAN}, r"dT must be finite, got nan$"),
    "dT_inf": ({"dT": INF}, r"dT must be finite, got inf$"),
    "l0_0": ({"l0": 0.0}, r"l0 must be > 0, got 0$"),
    "l0_-1": ({"l0": -1.0}, r"l0 must be > 0, got -1$"),
    "l0_nan": ({"l0": NAN}, r"l0 must be finite, got nan$"),
    "J_indefinite": ({"J": [1.0, 0, 0, 0, -1.0, 0, 0, 0, 1.0]}, r"J must be symmetric positive definite: smallest eigenvalue -1$"),
    "J_singular": ({"J": [1.0, 0, 0, 0, 0.0, 0, 0, 0, 1.0]}, r"J must be symmetric positive definite: smallest eigenvalue 0$"),
    "J_asymmetric": ({"J": [1500.0, 1.0, 0, 0, 2000.0, 0, 0, 0, 3000.0]}, r"J must be symmetric positive definite: max \|J - J'\| = 1$"),
    "J_nan": ({"J": [NAN, 0, 0, 0, 1.0, 0, 0, 0, 1.0]}, r"J\[0\] must be finite, got nan$"),
    "J_inf": ({"J": [1.0, 0, 0, 0, 1.0, INF, 0, 0, 1.0]}, r"J\[5\] must be finite, got inf$"),
    "C_nan": ({"C": [NAN, 0.0, 0.0]}, r"C\[0\] must be finite, got nan$"),
    "lever_arm_zero": ({"C": _LEVER0}, r"the lever arm BN0 = C \+ l0 a is zero$"),
    "T_nan": ({"T": [0.0, NAN, 0.0]}, r"T\[1\] must be finite, got nan$"),
    "T_inf": ({"T": [0.0, INF, 0.0]}, r"T\[1\] must be finite, got inf$"),
    "sigma_eq_nan": ({"sigma_eq": [NAN, 0.0, 0.0]}, r"sigma_eq\[0\] must be finite, got nan$"),
    "sigma_eq_huge": ({"sigma_eq": [1e154, 0.0, 0.0]}, r"sigma_eq \[1e\+154, 0, 0\] is not a finite MRP once "
                      r"normalised: its rotation's \(1 \+ \|sigma_eq\|\^2\)\^2 overflows a double; give the same attitude with "
                      r"\|sigma_eq\| <= 1 \(its shadow, -sigma/\|sigma\|\^2\), or the computed equilibrium"),
    "sigma_eq_overflow": ({"sigma_eq": [0.0, 1e180, 0.0]}, r"sigma_eq \[0, 1e\+180, 0\] is not a finite MRP once "
                          r"normalised: its rotation's \(1 \+ \|sigma_eq\|\^2\)\^2 overflows a double"),
    "sigma_eq_off": ({"sigma_eq": [0.0, 0.0, 0.0]}, r"sigma_eq \[0, 0, 0\] is not an equilibrium of this geometry: "
                     r"residual tension torque \|BN0 x R\(sigma_eq\) T\| = \d+(\.\d+)? N m, above .*; use the "
                     r"computed equilibrium \(sigma_eq = \"computed\", or tsr_rt_equilibrium in C\)$"),
    "alpha_inf": ({"alpha": INF}, r"alpha must be finite, got inf$"),
    "beta_nan": ({"beta": NAN}, r"beta must be finite, got nan$"),
    "Q_nan": ({"Q": [NAN] + [0.0] * 35}, r"Q\[0\] must be finite, got nan$"),
    "Q_asymmetric": ({"Q": (np.eye(6) + np.eye(6, k=1)).ravel().tolist()}, r"Q must be symmetric positive semidefinite: max"),
    "Q_indefinite": ({"Q": (-np.eye(6)).ravel().tolist()}, r"Q must be symmetric positive semidefinite: smallest eigenvalue -1$"),
    "R_l_0": ({"R_l": 0.0}, r"R_l must be > 0, got 0$"),
    "R_l_-1": ({"R_l": -1.0}, r"R_l must be > 0, got -1$"),
    "R_l_nan": ({"R_l": NAN}, r"R_l must be finite, got nan$"),
    "R_tau_singular": ({"R_tau": [0.0] * 9}, r"R_tau must be symmetric positive definite: smallest eigenvalue 0$"),
    "R_tau_nan": ({"R_tau": [NAN] + [0.0] * 8}, r"R_tau\[0\] must be finite, got nan$"),
    "S_l_-1": ({"S_l": -1.0}, r"S_l must be >= 0, got -1$"),
    "S_l_nan": ({"S_l": NAN}, r"S_l must be finite, got nan$"),
    "S_tau_nan": ({"S_tau": [NAN] + [0.0] * 8}, r"S_tau\[0\] must be finite, got nan$"),
    "S_tau_indefinite": ({"S_tau": (-np.eye(3)).ravel().tolist()}, r"S_tau must be symmetric positive semidefinite: smallest eigenvalue -1$"),
    "dl_max_-1": ({"dl_max": -1.0}, r"dl_max must be >= 0, got -1$"),
    "dl_max_nan": ({"dl_max": NAN}, r"dl_max must be finite, got nan$"),
    "dl_max_inf": ({"dl_max": INF}, r"dl_max must be finite, got inf$"),
    "tau_crossed": ({"tau_min": [20.0, -15.0, -15.0]}, r"tau_min\[0\] = 20 must be <= tau_max\[0\] = 15$"),
    "tau_max_nan": ({"tau_max": [NAN, 15.0, 15.0]}, r"tau_max\[0\] must be finite, got nan$"),
    "tau_min_-inf": ({"tau_min": [-INF, -15.0, -15.0]}, r"tau_min\[0\] must be finite, got -inf$"),
    "terminal_weight_-1": ({"terminal_weight": -1.0}, r"terminal_weight must be >= 0, got -1$"),
    "terminal_weight_nan": ({"terminal_weight": NAN}, r"terminal_weight must be finite, got nan$"),
    "terminal_soft_-1": ({"terminal_soft": -1.0}, r"terminal_soft must be >= 0, got -1$"),
    "terminal_soft_nan": ({"terminal_soft": NAN}, r"terminal_soft must be finite, got nan$"),
    "dl_rate_max_0": ({"dl_rate_max": 0.0}, r"dl_rate_max must be > 0, got 0$"),
    "dl_rate_max_-1": ({"dl_rate_max": -1.0}, r"dl_rate_max must be > 0, got -1$"),
    "dl_rate_max_nan": ({"dl_rate_max": NAN}, r"dl_rate_max must be finite or \+inf, got nan$"),
    "dl_rate_max_-inf": ({"dl_rate_max": -INF}, r"dl_rate_max must be finite or \+inf, got -inf$"),
    "max_sqp_iter_0": ({"max_sqp_iter": 0}, r"max_sqp_iter must be >= 1, got 0$"),
    "qp_max_iter_0": ({"qp_max_iter": 0}, r"qp_max_iter must be >= 1, got 0$"),
    "sqp_tol_-1": ({"sqp_tol": -1.0}, r"sqp_tol must be >= 0, got -1$"),
    "slack_tension_nan": ({"slack_tension": NAN}, r"slack_tension must be finite, got nan$"),
    "max_measured_rate_0": ({"max_measured_rate": 0.0}, r"max_measured_rate must be > 0, got 0$"),
}


@pytest.mark.parametrize("case", list(C_BAD_PARAMS))
def test_c_api_create_rejects_bad_params_with_a_message(case) -> None:
    fields, message = C_BAD_PARAMS[case]
    with pytest.raises(ValueError, match=MSG + message) as refused:
        _testing.CApiController(fields)
    # A refusal names what is wrong: a NaN in it can only be the one the caller gave.
    given_nan = any(np.isnan(np.asarray(v, dtype=float)).any() for v in fields.values())
    assert given_nan or "nan" not in str(refused.value).lower(), str(refused.value)


# The kind tsr_rt_validate reports: a field's own rule for every case above but these, and
# cases of the other kinds.
_REFUSAL = _core.Refusal
_C_KIND = {
    **{case: (fields, _REFUSAL.FIELD) for case, (fields, _) in C_BAD_PARAMS.items()},
    "lever_arm_zero": (C_BAD_PARAMS["lever_arm_zero"][0], _REFUSAL.CROSS_FIELD),
    "tau_crossed": (C_BAD_PARAMS["tau_crossed"][0], _REFUSAL.CROSS_FIELD),
    "T_zero": ({"T": [0.0, 0.0, 0.0]}, _REFUSAL.CROSS_FIELD),
    "sigma_eq_huge": (C_BAD_PARAMS["sigma_eq_huge"][0], _REFUSAL.EQUILIBRIUM),
    "sigma_eq_overflow": (C_BAD_PARAMS["sigma_eq_overflow"][0], _REFUSAL.EQUILIBRIUM),
    "sigma_eq_off": (C_BAD_PARAMS["sigma_eq_off"][0], _REFUSAL.EQUILIBRIUM),
    "m_too_few": ({"dT": 8.0, "m": 1}, _REFUSAL.NUMERICAL),
    "authority": ({"J": np.eye(3).ravel().tolist(), "tau_max": [20.0] * 3, "tau_min": [-20.0] * 3},
                  _REFUSAL.NUMERICAL),
    "paper": ({}, _REFUSAL.NONE),
}


@pytest.mark.parametrize("case", list(_C_KIND))
def test_c_api_validate_gives_the_kind_and_the_message_of_create(case) -> None:
    """tsr_rt_validate: the kind of refusal (its C code is the C++ Refusal's value) and
    exactly the message tsr_rt_create gives; "" for an accepted set."""
    fields, kind = _C_KIND[case]
    code, reason = _testing.capi_validate(fields)
    assert code == int(kind)
    if kind == _REFUSAL.NONE:
        assert reason == ""
        _testing.CApiController(fields)
        return
    with pytest.raises(ValueError) as refused:
        _testing.CApiController(fields)
    assert str(refused.value) == "invalid parameters: " + reason


def test_c_api_accepts_its_documented_edge_values() -> None:
    """Edges the C API allows on purpose: dl_max = 0 (0 <= dl <= 0), tau_min == tau_max,
    dl_rate_max = +inf (no limit). Each runs with outputs exactly on the bounds."""
    c = _testing.CApiController({"dl_max": 0.0, "tau_min": [1.0, -2.0, 0.5], "tau_max": [1.0, -2.0, 0.5],
                              "dl_rate_max": INF})
    for _ in range(3):
        u, st = c.step(S_GOOD, W_GOOD)
        assert st == STATUS_OK
        np.testing.assert_array_equal(u, [0.0, 1.0, -2.0, 0.5])


@pytest.mark.parametrize("field", ["terminal_weight", "terminal_soft"])
def test_c_api_create_rejects_infinite_terminal_weights(field) -> None:
    with pytest.raises(ValueError, match=MSG + r"terminal"):
        _testing.CApiController({field: INF})


def test_c_api_rejects_infinite_terminal_weight() -> None:
    with pytest.raises(ValueError, match=r"terminal_weight must be finite, got inf$"):
        _testing.CApiController({"terminal_weight": INF})


def test_c_api_create_rejects_zero_tension() -> None:
    with pytest.raises(ValueError, match=MSG):
        _testing.CApiController({"T": [0.0, 0.0, 0.0]})


def test_c_api_create_message_is_the_status_text_and_the_reason() -> None:
    with pytest.raises(ValueError) as e:
        _testing.CApiController({"N": 0})
    head, _, reason = str(e.value).partition(": ")
    assert head == "invalid parameters"  # tsr_rt_status_string(TSR_RT_INVALID_PARAMS)
    assert reason == "N must be >= 1, got 0"  # what tsr_rt_create wrote


@pytest.mark.parametrize("sigma, omega", [([NAN, 0.0, 0.0], W_GOOD), (S_GOOD, [0.0, INF, 0.0]),
                                          ([-INF] * 3, [NAN] * 3)], ids=["sigma_nan", "omega_inf", "all"])
def test_python_status_path_matches_the_c_api(sigma, omega) -> None:
    """Controller(..., on_invalid="status"): a non-finite measurement gives what the C API
    gives, status 4 and the same safe control, and the next good measurement recovers."""
    s = Scenario.paper()
    py, c = Controller(s, on_invalid="status"), _testing.CApiController()
    for _ in range(5):
        u_py, info = py.step(S_GOOD, W_GOOD)
        u_c, st = c.step(S_GOOD, W_GOOD)
        assert info.status == st == STATUS_OK
    u_py, info = py.step(np.array(sigma), np.array(omega))
    u_c, st = c.step(np.array(sigma, dtype=float), np.array(omega, dtype=float))
    assert info.status == st == STATUS_INVALID_MEASUREMENT
    np.testing.assert_array_equal(u_py, u_c)
    u_py, info = py.step(S_GOOD, W_GOOD)
    assert info.status == STATUS_OK
    with pytest.raises(ValueError, match="on_invalid"):
        Controller(s, on_invalid="ignore")
    with pytest.raises(ValueError, match=r"^(sigma|omega) must be finite"):  # the default mode raises
        Controller(s).step(np.array(sigma), np.array(omega))
