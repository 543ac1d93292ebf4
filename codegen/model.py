"""The paper's error model (Eqs. 1-8) in CasADi: the one symbolic definition of the dynamics."""

from __future__ import annotations

import casadi as ca

from .layout import NP, NU, NX, offsets


def _skew(v: ca.SX) -> ca.SX:
    return ca.vertcat(
        ca.horzcat(0, -v[2], v[1]),
        ca.horzcat(v[2], 0, -v[0]),
        ca.horzcat(-v[1], v[0], 0),
    )


def mrp_dcm(s: ca.SX) -> ca.SX:
    """R(sigma) of Section 2.1: the DCM from LVLH to body."""
    s2 = ca.dot(s, s)
    S = _skew(s)
    d = (1 + s2) ** 2
    return ca.SX.eye(3) - 4 * (1 - s2) / d * S + 8 / d * (S @ S)


def mrp_kinematics(s: ca.SX) -> ca.SX:
    """G(sigma) of Eq. 2."""
    return 0.25 * ((1 - ca.dot(s, s)) * ca.SX.eye(3) + 2 * _skew(s) + 2 * (s @ s.T))


def unpack(p: ca.SX) -> dict[str, ca.SX]:
    """Split the parameter vector into named symbolic parts (see layout.PARAMS)."""
    return {name: p[o:o + n] for name, (o, n) in offsets().items()}


def inertia(jv: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Symmetric inertia and its inverse by the adjugate (cheaper than a symbolic solve)."""
    jxx, jyy, jzz, jxy, jxz, jyz = (jv[i] for i in range(6))
    J = ca.vertcat(
        ca.horzcat(jxx, jxy, jxz),
        ca.horzcat(jxy, jyy, jyz),
        ca.horzcat(jxz, jyz, jzz),
    )
    c00 = jyy * jzz - jyz * jyz
    c01 = jxz * jyz - jxy * jzz
    c02 = jxy * jyz - jxz * jyy
    c11 = jxx * jzz - jxz * jxz
    c12 = jxy * jxz - jxx * jyz
    c22 = jxx * jyy - jxy * jxy
    det = jxx * c00 + jxy * c01 + jxz * c02
    adj = ca.vertcat(
        ca.horzcat(c00, c01, c02),
        ca.horzcat(c01, c11, c12),
        ca.horzcat(c02, c12, c22),
    )
    return J, adj / det


def ode(x: ca.SX, u: ca.SX, p: ca.SX) -> ca.SX:
    """Continuous error dynamics f(x, u, p) of Eq. 6 (omega_d = 0, so omega_e = omega)."""
    q = unpack(p)
    sig, w = x[0:3], x[3:6]
    dl, tau_f = u[0], u[1:4]
    al, be = q["alpha"], q["beta"]
    axis = ca.vertcat(ca.cos(be) * ca.sin(al), ca.cos(be) * ca.cos(al), ca.sin(be))
    bn0 = q["C"] + q["l0"] * axis
    # R(sigma) = R(sigma_e) R(sigma_eq) (NOTES.md), so the body-frame tension needs both.
    t_body = mrp_dcm(sig) @ (mrp_dcm(q["sigma_eq"]) @ q["T"])
    tau_t = ca.cross(bn0 + dl * axis, t_body)
    J, Jinv = inertia(q["J"])
    wdot = Jinv @ (-ca.cross(w, J @ w) + tau_t + tau_f)
    return ca.vertcat(mrp_kinematics(sig) @ w, wdot)


def rk4_substep(x: ca.SX, u: ca.SX, p: ca.SX) -> ca.SX:
    """One RK4 substep of length dT/m (Eqs. 7-8)."""
    q = unpack(p)
    h = q["dT"] / q["m"]
    k1 = h * ode(x, u, p)
    k2 = h * ode(x + 0.5 * k1, u, p)
    k3 = h * ode(x + 0.5 * k2, u, p)
    k4 = h * ode(x + k3, u, p)
    return x + (k1 + 2 * k2 + 2 * k3 + k4) / 6


def symbols() -> tuple[ca.SX, ca.SX, ca.SX]:
    return ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("p", NP)


def exported_functions() -> list[ca.Function]:
    """The functions written to C.

    Route for the Jacobians of the discrete step: forward sensitivities. The C++ Model
    propagates S = d(state)/d(x0, u) through the four stages of every RK4 substep using the
    exported ODE Jacobians (df/dx, df/du); that is the exact derivative of the discrete map
    (the chain rule applied to Eqs. 7-8), keeps m a runtime parameter, and is the cheapest
    exact route measured: the symbolic Jacobian of the whole 5-substep RK4 is ~62k
    instructions, that of one substep ~9.5k (x5 = ~48k when chained), while 20 ODE Jacobians
    plus the 6x6-by-6x10 products cost a fraction of that (bench/README.md has the figures).
    """
    x, u, p = symbols()
    xdot = ode(x, u, p)
    return [
        ca.Function("tsr_ode", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"]),
        ca.Function(
            "tsr_ode_jac",
            [x, u, p],
            [xdot, ca.densify(ca.jacobian(xdot, x)), ca.densify(ca.jacobian(xdot, u))],
            ["x", "u", "p"],
            ["xdot", "fx", "fu"],
        ),
        ca.Function("tsr_substep", [x, u, p], [rk4_substep(x, u, p)], ["x", "u", "p"], ["xn"]),
    ]


def discrete_step(m: int) -> ca.Function:
    """Whole sample step F(x, u, p) and its symbolic Jacobians, for tests and references only."""
    x, u, p = symbols()
    xs = x
    for _ in range(m):
        xs = rk4_substep(xs, u, p)
    return ca.Function(
        "F", [x, u, p], [xs, ca.jacobian(xs, x), ca.jacobian(xs, u)], ["x", "u", "p"], ["xn", "A", "B"]
    )
