"""The scenario: every parameter of the plant and of the OCP, validated on construction."""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import rotations as mrp
from .geometry import lever_arm

Arr = NDArray[np.float64]

# (name, shape) of the array fields; shape () is a float. Order is the TOML order.
_ARRAYS: dict[str, tuple[int, ...]] = {
    "J": (3, 3), "C": (3,), "T": (3,), "tau_min": (3,), "tau_max": (3,), "Q": (6, 6), "R_tau": (3, 3),
    "S_tau": (3, 3),
}
_FLOATS = ("alpha", "beta", "l0", "dl_max", "dT", "R_l", "S_l", "terminal_weight", "terminal_soft",
           "dl_rate_max")
_BOOLS = ("terminal_riccati", "stage_from_one")
_INTS = ("m", "N")
MAX_HORIZON = 50  # compiled limit of the C++ controller (kMaxHorizon)
# An explicit sigma_eq must be an equilibrium of Eq. 3 for the scenario's geometry: its residual
# tension torque |BN0 x R(sigma_eq) T| at dl = 0 at most this fraction of |BN0| |T| (about
# 0.06 deg off the tether line). The paper's reported value is at 1.6e-5 (3.25e-3 N m).
SIGMA_EQ_RESIDUAL_TOL = 1e-3
MAX_SUBSTEPS = 1000  # C++ kMaxSubsteps


def _is_pd(M: Arr) -> bool:
    try:
        np.linalg.cholesky(M)
        return True
    except np.linalg.LinAlgError:
        return False


@dataclass(frozen=True, eq=False)
class Scenario:
    """Plant, bounds, discretisation and cost of the detumbling problem. SI units, radians.

    Arrays are stored as read-only float64 copies. Use ``dataclasses.replace`` to vary a field;
    the result is validated again. ``sigma_eq=None`` means "use :func:`tsr_rt.equilibrium`".

    ``sigma_eq`` is never stale: an explicit value must be an equilibrium of this geometry
    (residual torque within SIGMA_EQ_RESIDUAL_TOL of |BN0||T|, else ValueError naming it), and
    a value carried over unchanged from a scenario with another geometry or tension direction
    (``dataclasses.replace(s, C=...)``, a TOML file that does not set ``sigma_eq``) is dropped
    for the computed one.
    """

    J: Arr                      # inertia, symmetric positive definite (3, 3) [kg m^2]
    C: Arr                      # capture point, body frame (3,) [m]
    alpha: float                # TM axis angle [rad]
    beta: float                 # TM axis angle [rad]
    l0: float                   # initial TM length |CN0| [m]
    T: Arr                      # tension vector, LVLH (3,) [N]
    dl_max: float               # 0 <= dl <= dl_max [m]
    tau_min: Arr                # thruster torque lower bounds (3,) [N m]
    tau_max: Arr                # thruster torque upper bounds (3,) [N m]
    dT: float                   # MPC sample time [s]
    m: int                      # RK4 substeps per sample
    N: int                      # horizon (samples)
    Q: Arr                      # state weight (6, 6) on [sigma_e, omega_e]
    R_l: float                  # weight on Delta-l increments
    R_tau: Arr                  # weight on thrust increments (3, 3)
    sigma_eq: Arr | None = None  # equilibrium MRP (3,), or None for the computed one
    # Formulation options beyond the paper (all off in Scenario.paper()):
    S_l: float = 0.0              # weight on dl itself: its deviation from the equilibrium value 0
    S_tau: Arr = field(default_factory=lambda: np.zeros((3, 3)))  # weight on tau_F itself (3, 3)
    terminal_weight: float = 0.0  # adds terminal_weight * Q on x(N)
    terminal_soft: float = 0.0    # soft terminal condition x(N) = 0: adds terminal_soft * I
    terminal_riccati: bool = False  # adds the discrete Riccati solution at the equilibrium on x(N)
    stage_from_one: bool = False  # stage cost on x(1..N) instead of Eq. 9's x(0..N-1)
    dl_rate_max: float = float("inf")  # TM speed limit |dl(n) - dl(n-1)| <= dl_rate_max * dT [m/s]
    # Simulator only: T(t) as segments (dicts) starting from T; see tsr_rt.tension. () = constant T.
    tension_profile: tuple = ()
    # Internal: the geometry and value sigma_eq was checked for (not data: not in TOML, dicts
    # or equality). Carried by dataclasses.replace, so a stale sigma_eq can be recognised.
    _sigma_eq_for: tuple | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        for name, shape in _ARRAYS.items():
            v = _as_array(name, getattr(self, name))
            if v.shape != shape:
                raise ValueError(f"Scenario.{name} must have shape {shape}, got {v.shape}")
            v.setflags(write=False)
            object.__setattr__(self, name, v)
        if self.sigma_eq is not None:
            v = _as_array("sigma_eq", self.sigma_eq)
            if v.shape != (3,):
                raise ValueError(f"Scenario.sigma_eq must have shape (3,) or be None, got {v.shape}")
            v.setflags(write=False)
            object.__setattr__(self, "sigma_eq", v)
        for name in _FLOATS:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ValueError(f"Scenario.{name} must be a number, got {v!r}")
            object.__setattr__(self, name, float(v))
        for name in _BOOLS:
            v = getattr(self, name)
            if not isinstance(v, (bool, np.bool_)):
                raise ValueError(f"Scenario.{name} must be true or false, got {v!r}")
            object.__setattr__(self, name, bool(v))
        for name in _INTS:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) and not (
                isinstance(v, float) and v.is_integer()
            ):
                raise ValueError(f"Scenario.{name} must be an integer, got {v!r}")
            object.__setattr__(self, name, int(v))
        self._validate()
        self._settle_sigma_eq()
        from .sim.tension import normalize  # validates; the canonical form is what is stored

        object.__setattr__(self, "tension_profile", normalize(self.tension_profile, self.T))

    def _validate(self) -> None:
        for name in (*_ARRAYS, *_FLOATS):
            if name == "dl_rate_max":
                continue  # +inf means no limit; checked below
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"Scenario.{name} must be finite")
        if self.sigma_eq is not None and not np.all(np.isfinite(self.sigma_eq)):
            raise ValueError("Scenario.sigma_eq must be finite")
        J = self.J
        if not _symmetric(J):
            raise ValueError("Scenario.J must be symmetric")
        if not _is_pd(J):
            raise ValueError(f"Scenario.J must be positive definite (eigenvalues {np.linalg.eigvalsh(J)})")
        if not self.l0 > 0.0:
            raise ValueError(f"Scenario.l0 must be > 0, got {self.l0}")
        if np.linalg.norm(self.T) == 0.0:
            raise ValueError("Scenario.T must be nonzero")
        if np.linalg.norm(lever_arm(self.C, self.alpha, self.beta, self.l0)) < 1e-9:
            raise ValueError("Scenario: the lever arm BN0 = C + l0 a is zero")
        if not self.dl_max > 0.0:
            raise ValueError(f"Scenario.dl_max must be > 0, got {self.dl_max}")
        if not np.all(self.tau_min < self.tau_max):
            raise ValueError(f"Scenario: tau_min {self.tau_min} must be below tau_max {self.tau_max}")
        if not self.dT > 0.0:
            raise ValueError(f"Scenario.dT must be > 0, got {self.dT}")
        if not 1 <= self.m <= MAX_SUBSTEPS:
            raise ValueError(f"Scenario.m must be in 1..{MAX_SUBSTEPS}, got {self.m}")
        if not 1 <= self.N <= MAX_HORIZON:
            raise ValueError(f"Scenario.N must be in 1..{MAX_HORIZON}, got {self.N}")
        Q = self.Q
        if not _symmetric(Q) or np.linalg.eigvalsh(0.5 * (Q + Q.T)).min() < -1e-12 * max(1.0, np.abs(Q).max()):
            raise ValueError("Scenario.Q must be symmetric positive semidefinite")
        if not self.R_l > 0.0:
            raise ValueError(f"Scenario.R_l must be > 0, got {self.R_l}")
        if not _symmetric(self.R_tau) or not _is_pd(self.R_tau):
            raise ValueError("Scenario.R_tau must be symmetric positive definite")
        if self.terminal_weight < 0.0 or self.terminal_soft < 0.0:
            raise ValueError("Scenario.terminal_weight and terminal_soft must be >= 0")
        if not self.S_l >= 0.0:
            raise ValueError(f"Scenario.S_l must be >= 0, got {self.S_l}")
        if not _symmetric(self.S_tau) or np.linalg.eigvalsh(self.S_tau).min() < -1e-12 * max(1.0, np.abs(self.S_tau).max()):
            raise ValueError("Scenario.S_tau must be symmetric positive semidefinite")
        if not (self.dl_rate_max > 0.0):  # also rejects nan
            raise ValueError(f"Scenario.dl_rate_max must be > 0 (inf = no limit), got {self.dl_rate_max}")

    def _geometry_bytes(self) -> bytes:
        """What the equilibrium depends on: C, alpha, beta, l0 and the direction of T."""
        T = np.asarray(self.T, dtype=float)
        return np.concatenate([self.C, [self.alpha, self.beta, self.l0], T / np.linalg.norm(T)]).tobytes()

    def _settle_sigma_eq(self) -> None:
        if self.sigma_eq is None:
            object.__setattr__(self, "_sigma_eq_for", None)
            return
        geometry, value = self._geometry_bytes(), np.asarray(self.sigma_eq).tobytes()
        given = self._sigma_eq_for
        if given is not None and given[1] == value and given[0] != geometry:
            # Carried over from another geometry: it is not this scenario's equilibrium.
            object.__setattr__(self, "sigma_eq", None)
            object.__setattr__(self, "_sigma_eq_for", None)
            return
        if given is None or given[1] != value:  # given for this geometry: it must be an equilibrium
            from .equilibria import residual_torque

            residual = float(np.linalg.norm(residual_torque(self, self.sigma_eq)))
            arm = lever_arm(self.C, self.alpha, self.beta, self.l0)
            limit = SIGMA_EQ_RESIDUAL_TOL * float(np.linalg.norm(arm) * np.linalg.norm(self.T))
            if not residual <= limit:
                raise ValueError(
                    f"Scenario.sigma_eq {self.sigma_eq.tolist()} is not an equilibrium of this geometry: "
                    f"residual tension torque |BN0 x R(sigma_eq) T| = {residual:.4g} N m, above "
                    f"{limit:.3g} N m ({SIGMA_EQ_RESIDUAL_TOL:g} |BN0||T|); "
                    "use sigma_eq = \"computed\" for the computed equilibrium")
        object.__setattr__(self, "_sigma_eq_for", (geometry, value))

    # --- presets --------------------------------------------------------------------
    @classmethod
    def paper(cls) -> "Scenario":
        """Section 4 of the paper, with the values reconstructed in NOTES.md."""
        return cls(
            J=np.diag([1500.0, 2000.0, 3000.0]),
            C=np.array([2.0, 0.0, 0.577]),
            alpha=np.radians(2.0),
            beta=np.radians(2.0),
            l0=1.7,
            T=np.array([0.0, 75.0, 0.0]),
            dl_max=1.0,
            tau_min=np.full(3, -15.0),
            tau_max=np.full(3, 15.0),
            dT=0.1,
            m=5,
            N=2,
            Q=np.diag([1.2e4, 1.5e4, 1e4, 2500.0, 2500.0, 2500.0]),
            R_l=5.0,
            R_tau=np.diag([1e-3, 1e-3, 1e-3]),
            # The paper's reported equilibrium, so its figures can be compared (NOTES.md).
            sigma_eq=mrp.from_euler123(np.radians([-13.48, -5.78, 49.11])),
        )

    @classmethod
    def recommended(cls) -> "Scenario":
        """The paper's plant, bounds, dT, m and weights Q, R_l, R_tau with the formulation
        chosen by measurement (bench/tune_recommended.py; method in its docstring): a weight
        on dl itself (S_l = 1000) and on the thrust itself (S_tau = 0.1 I), the DARE terminal
        weight at the equilibrium, N = 10, a TM speed limit of 0.1 m/s (the 1 m stroke in
        10 s) and the computed equilibrium (zero residual torque)."""
        return dataclasses.replace(
            cls.paper(), S_l=1000.0, S_tau=0.1 * np.eye(3), terminal_riccati=True, N=10,
            dl_rate_max=0.1, sigma_eq=None)

    # --- derived --------------------------------------------------------------------
    def equilibrium_mrp(self) -> Arr:
        """sigma_eq, or the smallest-rotation equilibrium when sigma_eq is None."""
        if self.sigma_eq is not None:
            return np.array(self.sigma_eq)
        from .equilibria import equilibrium

        return equilibrium(self)

    @property
    def u_min(self) -> Arr:
        """Lower control bounds [0, tau_min]."""
        return np.concatenate([[0.0], self.tau_min])

    @property
    def u_max(self) -> Arr:
        """Upper control bounds [dl_max, tau_max]."""
        return np.concatenate([[self.dl_max], self.tau_max])

    @property
    def S(self) -> Arr:
        """Weight blockdiag(S_l, S_tau) on u itself (deviation from the equilibrium control)."""
        S = np.zeros((4, 4))
        S[0, 0] = self.S_l
        S[1:, 1:] = self.S_tau
        return S

    @property
    def R(self) -> Arr:
        """Increment weight blockdiag(R_l, R_tau) on u = [dl, tau]."""
        R = np.zeros((4, 4))
        R[0, 0] = self.R_l
        R[1:, 1:] = self.R_tau
        return R

    def param_vector(self, T: Arr | None = None, sigma_eq: Arr | None = None) -> Arr:
        """The generated model's parameter vector p (layout from the compiled core);
        T and sigma_eq override the scenario's."""
        from ._core import PARAM_LAYOUT

        J = self.J
        values: dict[str, Any] = {
            "J": [J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2]],
            "C": self.C, "alpha": self.alpha, "beta": self.beta, "l0": self.l0,
            "T": self.T if T is None else T,
            "sigma_eq": self.equilibrium_mrp() if sigma_eq is None else sigma_eq,
            "dT": self.dT, "m": float(self.m),
        }
        parts = []
        for item in PARAM_LAYOUT.split(","):
            name, size = item.split(":")
            v = np.atleast_1d(np.asarray(values[name], dtype=float))
            if v.size != int(size):
                raise AssertionError(f"layout mismatch for {name}")
            parts.append(v)
        return np.concatenate(parts)

    # --- TOML -----------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain-Python values (lists and numbers), as written to TOML; a computed
        equilibrium (sigma_eq None) is written as the string "computed"."""
        out: dict[str, Any] = {}
        for f in _data_fields():
            v = getattr(self, f.name)
            if v is None:
                v = "computed"
            if f.name == "tension_profile":
                v = [dict(seg) for seg in v]
            out[f.name] = v.tolist() if isinstance(v, np.ndarray) else v
        return out

    def to_toml(self, path: str | Path) -> None:
        """Write every field to a TOML file (angles in radians)."""
        lines = ["# tsr_rt scenario: SI units, angles in radians"]
        tables = []
        for k, v in self.to_dict().items():
            if k == "tension_profile" and v:  # arrays of tables go after every plain key
                for seg in v:
                    tables += ["", f"[[{k}]]"] + [f"{a} = {_toml_value(b)}" for a, b in seg.items()]
                continue
            lines.append(f"{k} = {_toml_value(v)}")
        lines += tables
        Path(path).write_text("\n".join(lines) + "\n")

    @classmethod
    def from_toml(cls, path: str | Path) -> "Scenario":
        """Read a scenario. Missing fields are taken from ``Scenario.paper()``; a key
        ``sigma_eq = "computed"`` selects the computed equilibrium. Unknown keys are errors."""
        data = tomllib.loads(Path(path).read_text())
        return cls.from_dict(data)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Scenario":
        """Build from a mapping of field values over the paper defaults (see from_toml)."""
        names = {f.name for f in _data_fields()}
        unknown = set(data) - names
        if unknown:
            raise ValueError(f"Scenario: unknown field(s) {sorted(unknown)}")
        data = dict(data)
        if isinstance(data.get("sigma_eq"), str):
            if data["sigma_eq"] != "computed":
                raise ValueError(f"Scenario.sigma_eq must be an MRP (3 numbers) or \"computed\", "
                                 f"got {data['sigma_eq']!r}")
            data["sigma_eq"] = None
        if "sigma_eq" in data:
            data["_sigma_eq_for"] = None  # given here, for this geometry: checked as given
        return dataclasses.replace(cls.paper(), **data)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        for f in _data_fields():
            a, b = getattr(self, f.name), getattr(other, f.name)
            if (a is None) != (b is None) or (a is not None and not np.array_equal(a, b)):
                return False
        return True

    __hash__ = None  # type: ignore[assignment]


def _data_fields() -> tuple:
    """The scenario's data fields (the internal _sigma_eq_for is not one)."""
    return tuple(f for f in dataclasses.fields(Scenario) if not f.name.startswith("_"))


def _as_array(name: str, value: Any) -> Arr:
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as e:
        raise ValueError(f"Scenario.{name} must be an array of real numbers: {e}") from None
    if raw.dtype.kind not in "fiu":
        raise ValueError(f"Scenario.{name} must be an array of real numbers, got dtype {raw.dtype}")
    return raw.astype(float)


def _symmetric(M: Arr) -> bool:
    """Symmetric to the tolerance the C++ controller applies (1e-12 of the largest entry)."""
    return bool(np.abs(M - M.T).max() <= 1e-12 * max(1.0, float(np.abs(M).max())))


def _toml_value(v: Any) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'

    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    f = float(v)
    if np.isinf(f):
        return "inf" if f > 0 else "-inf"
    return repr(f)  # repr round-trips a float exactly
