"""The paper's error model (Eqs. 1-8) in CasADi: the one symbolic definition of the dynamics.

It is part of the package so that the IPOPT baseline runs from an installed wheel. ``codegen``
(repository only) loads this file by its path to write ``cpp/generated``, so it imports
nothing but casadi: not tsr_rt, not the compiled core. The parameter layout comes in as the
arguments of :class:`Model`: ``codegen/layout.py`` for the export, the compiled core's
``PARAM_LAYOUT`` (the same table, written into the C by the export) for the baseline.
"""

from __future__ import annotations

from typing import Iterable

import casadi as ca


def mrp_rotate(s: ca.SX, v: ca.SX) -> ca.SX:
    """R(sigma) v of Section 2.1 (R the DCM from LVLH to body), as cross products on v:
    R = I - 4 (1 - s^2) / (1 + s^2)^2 [s x] + 8 / (1 + s^2)^2 [s x]^2. Applied to the one
    vector it is fewer operations than the matrix (and its Jacobian fewer again)."""
    s2 = ca.dot(s, s)
    sv = ca.cross(s, v)
    return v + 4 / (1 + s2) ** 2 * (2 * ca.cross(s, sv) - (1 - s2) * sv)


def mrp_rates(s: ca.SX, w: ca.SX) -> ca.SX:
    """G(sigma) w of Eq. 2, G = ((1 - s^2) I + 2 [s x] + 2 s s') / 4, on the one vector w."""
    return 0.25 * ((1 - ca.dot(s, s)) * w + 2 * (ca.cross(s, w) + s * ca.dot(s, w)))


def inertia(jv: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Symmetric inertia and its inverse by the adjugate (cheaper than a symbolic solve).

    The adjugate and determinant are taken of J / s, s the mean principal moment, and the
    inverse divided by s: the cubic determinant of J itself under- or overflows for inertias
    far from 1 kg m^2 (1e-110 or 1e110), which J / s, of order one, does not."""
    jxx, jyy, jzz, jxy, jxz, jyz = (jv[i] for i in range(6))
    J = ca.vertcat(
        ca.horzcat(jxx, jxy, jxz),
        ca.horzcat(jxy, jyy, jyz),
        ca.horzcat(jxz, jyz, jzz),
    )
    scale = (jxx + jyy + jzz) / 3.0  # > 0 for a positive definite J
    axx, ayy, azz, axy, axz, ayz = (v / scale for v in (jxx, jyy, jzz, jxy, jxz, jyz))
    c00 = ayy * azz - ayz * ayz
    c01 = axz * ayz - axy * azz
    c02 = axy * ayz - axz * ayy
    c11 = axx * azz - axz * axz
    c12 = axy * axz - axx * ayz
    c22 = axx * ayy - axy * axy
    det = axx * c00 + axy * c01 + axz * c02
    adj = ca.vertcat(
        ca.horzcat(c00, c01, c02),
        ca.horzcat(c01, c11, c12),
        ca.horzcat(c02, c12, c22),
    )
    return J, adj / (det * scale)


# Parameter-only terms, computed once per parameter set (tsr_derived) instead of at every
# model call: J and J^-1 (6 unique entries each), BN0, the TM axis a, R(sigma_eq) T, h = dT/m.
NQ = 22
# The entries of q that depend on T and sigma_eq: a model specialised for one mission
# (``Model.exported_functions(fixed_p)``) keeps them run-time, because tension following and
# set tracking change T and sigma_eq in flight.
Q_RUNTIME = range(18, 21)
# The parts of p that the other entries of q depend on: what a specialised model folds.
FOLDED_PARAMS = ("J", "C", "alpha", "beta", "l0", "dT", "m")


def derived(q: dict[str, ca.SX]) -> ca.SX:
    """q(p): the parameter-only quantities the dynamics use, from the named parts of p
    (:meth:`Model.unpack`)."""
    al, be = q["alpha"], q["beta"]
    axis = ca.vertcat(ca.cos(be) * ca.sin(al), ca.cos(be) * ca.cos(al), ca.sin(be))
    bn0 = q["C"] + q["l0"] * axis
    # R(sigma) = R(sigma_e) R(sigma_eq) (docs/paper.md): the equilibrium part is parameter-only.
    t_eq = mrp_rotate(q["sigma_eq"], q["T"])
    _, Jinv = inertia(q["J"])
    jinv = ca.vertcat(Jinv[0, 0], Jinv[1, 1], Jinv[2, 2], Jinv[0, 1], Jinv[0, 2], Jinv[1, 2])
    return ca.vertcat(q["J"], jinv, bn0, axis, t_eq, q["dT"] / q["m"])


def _sym3(v: ca.SX) -> ca.SX:
    return ca.vertcat(ca.horzcat(v[0], v[3], v[4]), ca.horzcat(v[3], v[1], v[5]), ca.horzcat(v[4], v[5], v[2]))


def ode_derived(x: ca.SX, u: ca.SX, q: ca.SX) -> ca.SX:
    """f(x, u) of Eq. 6 on the derived parameters q (omega_d = 0, so omega_e = omega)."""
    J, Jinv = _sym3(q[0:6]), _sym3(q[6:12])
    bn0, axis, t_eq = q[12:15], q[15:18], q[18:21]
    sig, w = x[0:3], x[3:6]
    dl, tau_f = u[0], u[1:4]
    tau_t = ca.cross(bn0 + dl * axis, mrp_rotate(sig, t_eq))
    wdot = Jinv @ (ca.cross(J @ w, w) + tau_t + tau_f)
    return ca.vertcat(mrp_rates(sig, w), wdot)


def rk4_substep_derived(x: ca.SX, u: ca.SX, q: ca.SX) -> ca.SX:
    """One RK4 substep of length h = q[21] = dT/m (Eqs. 7-8)."""
    h = q[21]
    k1 = h * ode_derived(x, u, q)
    k2 = h * ode_derived(x + 0.5 * k1, u, q)
    k3 = h * ode_derived(x + 0.5 * k2, u, q)
    k4 = h * ode_derived(x + k3, u, q)
    return x + (k1 + 2 * k2 + 2 * k3 + k4) / 6


class Model:
    """The model on one parameter layout: ``params`` the (name, size) list of p in order,
    ``nx`` and ``nu`` the state and control sizes."""

    def __init__(self, params: Iterable[tuple[str, int]], nx: int, nu: int) -> None:
        self.NX, self.NU = int(nx), int(nu)
        self.offsets: dict[str, tuple[int, int]] = {}
        k = 0
        for name, size in params:
            self.offsets[name] = (k, int(size))
            k += int(size)
        self.NP = k

    @classmethod
    def from_layout_string(cls, layout: str, nx: int, nu: int) -> "Model":
        """From the ``"J:6,C:3,..."`` form of the layout (the compiled core's PARAM_LAYOUT)."""
        pairs = [item.split(":") for item in layout.split(",")]
        return cls([(name, int(size)) for name, size in pairs], nx, nu)

    def unpack(self, p: ca.SX) -> dict[str, ca.SX]:
        """Split the parameter vector into named symbolic parts."""
        return {name: p[o:o + n] for name, (o, n) in self.offsets.items()}

    def derived(self, p: ca.SX) -> ca.SX:
        """q(p) (:func:`derived`) from the parameter vector."""
        return derived(self.unpack(p))

    def ode(self, x: ca.SX, u: ca.SX, p: ca.SX) -> ca.SX:
        """Continuous error dynamics f(x, u, p) of Eq. 6."""
        return ode_derived(x, u, self.derived(p))

    def rk4_substep(self, x: ca.SX, u: ca.SX, p: ca.SX) -> ca.SX:
        """One RK4 substep of length dT/m (Eqs. 7-8)."""
        return rk4_substep_derived(x, u, self.derived(p))

    def symbols(self) -> tuple[ca.SX, ca.SX, ca.SX]:
        return ca.SX.sym("x", self.NX), ca.SX.sym("u", self.NU), ca.SX.sym("p", self.NP)

    def folded_q(self, q: ca.SX, fixed_p) -> ca.SX:
        """q with every entry but Q_RUNTIME replaced by its number at the parameter vector
        ``fixed_p``: the model of one mission, whose products with zeros and constant
        subexpressions CasADi then drops."""
        p = ca.SX.sym("p", self.NP)
        q_num = ca.Function("q_of_p", [p], [self.derived(p)])(ca.DM(fixed_p))
        return ca.vertcat(*(q[i] if i in Q_RUNTIME else q_num[i] for i in range(NQ)))

    def folded_entries(self) -> list[int]:
        """Indices of p in FOLDED_PARAMS, in order."""
        out: list[int] = []
        for name in FOLDED_PARAMS:
            o, n = self.offsets[name]
            out.extend(range(o, o + n))
        return out

    def exported_functions(self, fixed_p=None) -> list[ca.Function]:
        """The functions written to C; with ``fixed_p`` (a parameter vector), the model functions
        of that one mission (:meth:`folded_q`), with the same arguments (tsr_derived stays
        generic: it gives the run-time entries of q).

        Route for the Jacobians of the discrete step: forward sensitivities. The C++ Model
        propagates S = d(state)/d(x0, u) through the four stages of every RK4 substep using the
        exported ODE Jacobians (df/dx, df/du); that is the exact derivative of the discrete map
        (the chain rule applied to Eqs. 7-8), keeps m a runtime parameter, and is the cheapest
        exact route measured: the symbolic Jacobian of the whole 5-substep RK4 is ~62k
        instructions, that of one substep ~9.5k (x5 = ~48k when chained), while 20 ODE Jacobians
        plus the 6x6-by-6x10 products cost a fraction of that.
        The model functions take the derived vector q = tsr_derived(p), which the C++ Model
        computes once per parameter change, so no call repeats the sin/cos, the inverse inertia
        or R(sigma_eq) T.

        Every output goes through ``ca.cse`` (common subexpressions computed once): the same
        operations on the same operands, so the same bits, in fewer instructions (the ODE
        Jacobian 733 -> 646 CasADi instructions, the substep 904 -> 790, on the rotations' matrix form
        of 2026-12-22; tests/test_model.py
        checks the outputs against the plain expressions bit for bit).
        """
        x, u, p = self.symbols()
        q = ca.SX.sym("q", NQ)
        qm = q if fixed_p is None else self.folded_q(q, fixed_p)
        xdot = ode_derived(x, u, qm)
        return [
            ca.Function("tsr_derived", [p], ca.cse([self.derived(p)]), ["p"], ["q"]),
            ca.Function("tsr_ode", [x, u, q], ca.cse([xdot]), ["x", "u", "q"], ["xdot"]),
            ca.Function(
                "tsr_ode_jac",
                [x, u, q],
                ca.cse([xdot, ca.densify(ca.jacobian(xdot, x)), ca.densify(ca.jacobian(xdot, u))]),
                ["x", "u", "q"],
                ["xdot", "fx", "fu"],
            ),
            ca.Function("tsr_substep", [x, u, q], ca.cse([rk4_substep_derived(x, u, qm)]), ["x", "u", "q"], ["xn"]),
        ]

    def discrete_step(self, m: int) -> ca.Function:
        """Whole sample step F(x, u, p) and its symbolic Jacobians, for tests and references only."""
        x, u, p = self.symbols()
        xs = x
        for _ in range(m):
            xs = self.rk4_substep(xs, u, p)
        return ca.Function(
            "F", [x, u, p], [xs, ca.jacobian(xs, x), ca.jacobian(xs, u)], ["x", "u", "p"], ["xn", "A", "B"]
        )
