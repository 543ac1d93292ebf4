"""The simulated debris: full attitude dynamics (Eq. 2) with its own fine RK4 integration.

Deliberately separate from the controller's model: it integrates sigma (LVLH -> body) and
omega, not the error state, with a finer step, and switches to the MRP shadow set itself.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geometry import lever_arm, tm_axis
from ..scenario import Scenario

Arr = NDArray[np.float64]


def rates(J: ArrayLike, Jinv: ArrayLike, arm: ArrayLike, tau_f: ArrayLike) -> Callable[..., tuple[float, ...]]:
    """The right-hand side of the debris dynamics (Eq. 2 with the tension torque of Eq. 1),
    once: ``f(s1, s2, s3, w1, w2, w3, t1, t2, t3) -> d/dt (sigma, omega)`` for the MRP sigma,
    the body rate omega and the tension t (LVLH), with the inertia ``J`` (and its inverse),
    the lever arm ``arm`` = BN0 + dl a (body) and the thrust ``tau_f`` held. Plain floats:
    numpy's per-call overhead dominates at this size, and the plant calls it 4 times a substep.
    """
    l1, l2, l3 = (float(v) for v in arm)
    f1, f2, f3 = (float(v) for v in tau_f)
    (j11, j12, j13), (j21, j22, j23), (j31, j32, j33) = np.asarray(J, dtype=float).tolist()
    (i11, i12, i13), (i21, i22, i23), (i31, i32, i33) = np.asarray(Jinv, dtype=float).tolist()

    def f(s1, s2, s3, w1, w2, w3, t1, t2, t3):
        ss = s1 * s1 + s2 * s2 + s3 * s3
        d = (1.0 + ss) ** 2
        a, b = 4.0 * (1.0 - ss) / d, 8.0 / d
        c1, c2, c3 = s2 * t3 - s3 * t2, s3 * t1 - s1 * t3, s1 * t2 - s2 * t1
        e1, e2, e3 = s2 * c3 - s3 * c2, s3 * c1 - s1 * c3, s1 * c2 - s2 * c1
        r1, r2, r3 = t1 - a * c1 + b * e1, t2 - a * c2 + b * e2, t3 - a * c3 + b * e3
        h1 = j11 * w1 + j12 * w2 + j13 * w3
        h2 = j21 * w1 + j22 * w2 + j23 * w3
        h3 = j31 * w1 + j32 * w2 + j33 * w3
        m1 = l2 * r3 - l3 * r2 + f1 - (w2 * h3 - w3 * h2)
        m2 = l3 * r1 - l1 * r3 + f2 - (w3 * h1 - w1 * h3)
        m3 = l1 * r2 - l2 * r1 + f3 - (w1 * h2 - w2 * h1)
        sw = s1 * w1 + s2 * w2 + s3 * w3
        q = 1.0 - ss
        return (0.25 * (q * w1 + 2.0 * (s2 * w3 - s3 * w2) + 2.0 * s1 * sw),
                0.25 * (q * w2 + 2.0 * (s3 * w1 - s1 * w3) + 2.0 * s2 * sw),
                0.25 * (q * w3 + 2.0 * (s1 * w2 - s2 * w1) + 2.0 * s3 * sw),
                i11 * m1 + i12 * m2 + i13 * m3,
                i21 * m1 + i22 * m2 + i23 * m3,
                i31 * m1 + i32 * m2 + i33 * m3)

    return f


class Plant:
    """Rigid debris towed by the tether; u = [dl, tau_F] held over each step (ZOH)."""

    def __init__(self, scenario: Scenario, substeps_per_sample: int = 20) -> None:
        s = scenario
        self.J = np.array(s.J).tolist()
        self.Jinv = np.linalg.inv(s.J).tolist()
        self.arm0 = lever_arm(s.C, s.alpha, s.beta, s.l0)
        self.axis = tm_axis(s.alpha, s.beta)
        self.T = np.array(s.T, dtype=float)
        self.dT = s.dT
        self.n = int(substeps_per_sample)
        self.switches = 0  # shadow-set switches performed

    def advance(self, sigma: ArrayLike, omega: ArrayLike, u: ArrayLike, T: ArrayLike | None = None,
                duration: float | None = None) -> tuple[Arr, Arr]:
        """Integrate over one sample (or ``duration``) with u held; returns (sigma, omega).

        ``T`` (LVLH, N) is the tension: a (3,) vector held over the whole interval, or an
        (n, 3) array with one vector per plant substep, held over that substep (n =
        ``substeps_per_sample``; how :func:`tsr_rt.simulate` applies a tension profile, sampled
        at each substep's start). Default: the scenario's T.
        """
        if T is None:
            Ts = [tuple(float(v) for v in self.T)] * self.n
        else:
            Ta = np.asarray(T, dtype=float)
            if Ta.shape == (3,):
                Ts = [tuple(float(v) for v in Ta)] * self.n
            elif Ta.shape == (self.n, 3):
                Ts = [tuple(float(v) for v in row) for row in Ta]
            else:
                raise ValueError(f"T must have shape (3,) or ({self.n}, 3), got {Ta.shape}")
        u = np.asarray(u, dtype=float)
        h = (self.dT if duration is None else duration) / self.n
        f = rates(self.J, self.Jinv, self.arm0 + float(u[0]) * self.axis, u[1:])

        y1, y2, y3 = (float(v) for v in sigma)
        y4, y5, y6 = (float(v) for v in omega)
        hh, h6 = 0.5 * h, h / 6.0
        for (t1, t2, t3) in Ts:
            a1, a2, a3, a4, a5, a6 = f(y1, y2, y3, y4, y5, y6, t1, t2, t3)
            b1, b2, b3, b4, b5, b6 = f(y1 + hh * a1, y2 + hh * a2, y3 + hh * a3, y4 + hh * a4,
                                       y5 + hh * a5, y6 + hh * a6, t1, t2, t3)
            c1, c2, c3, c4, c5, c6 = f(y1 + hh * b1, y2 + hh * b2, y3 + hh * b3, y4 + hh * b4,
                                       y5 + hh * b5, y6 + hh * b6, t1, t2, t3)
            d1, d2, d3, d4, d5, d6 = f(y1 + h * c1, y2 + h * c2, y3 + h * c3, y4 + h * c4,
                                       y5 + h * c5, y6 + h * c6, t1, t2, t3)
            y1 += h6 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
            y2 += h6 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
            y3 += h6 * (a3 + 2.0 * b3 + 2.0 * c3 + d3)
            y4 += h6 * (a4 + 2.0 * b4 + 2.0 * c4 + d4)
            y5 += h6 * (a5 + 2.0 * b5 + 2.0 * c5 + d5)
            y6 += h6 * (a6 + 2.0 * b6 + 2.0 * c6 + d6)
            ss = y1 * y1 + y2 * y2 + y3 * y3
            if ss > 1.0:  # shadow set: same attitude, |sigma| back below 1
                y1, y2, y3 = -y1 / ss, -y2 / ss, -y3 / ss
                self.switches += 1
        return np.array([y1, y2, y3]), np.array([y4, y5, y6])
