"""The scenario: every parameter of the plant and of the OCP, as data.

The fields, their defaults (the paper's values), shapes, units and TOML keys are the rows of
:mod:`tsr_rt.schema`; docs/parameters.md lists them. This module turns Python and TOML values
into arrays and numbers of the right shape; the rules on the values are checked by the C++
validator (``tsr_rt::validate``), the same one the C API and the C++ controller use.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import tomli_w
from numpy.typing import NDArray

from .core_params import validate
from .equilibria import equilibrium
from .rotations import from_euler123
from .schema import BY_NAME, PARAMS, TETHER_ONLY, Param
from .tension_profile import normalize

if TYPE_CHECKING:
    from . import _core

Arr = NDArray[np.float64]


class ParameterRefusal(ValueError):
    """A parameter set the C++ validator (``tsr_rt::validate``) refuses. The message names the
    field, the value and what to change; ``kind`` is the rule broken, a ``tsr_rt._core.Refusal``
    (FIELD, CROSS_FIELD, EQUILIBRIUM or NUMERICAL), for callers that act on the kind of refusal
    rather than on its text."""

    def __init__(self, message: str, kind: "_core.Refusal") -> None:
        super().__init__(message)
        self.kind = kind

    def __reduce__(self) -> tuple:
        # Exceptions pickle as cls(*args): kind is not among the args (it would show in str()).
        return type(self), (str(self), self.kind)


class _ScenarioMethods:
    """The behaviour of :class:`Scenario` (its fields come from the schema, below)."""

    def __post_init__(self) -> None:
        for p in PARAMS:
            value = getattr(self, p.name)
            if p.name == "sigma_eq" and isinstance(value, str):
                if value != "computed":
                    raise ValueError(f"Scenario.sigma_eq must be an MRP (3 numbers), None or "
                                     f"\"computed\" (the computed equilibrium), got {value!r}")
                value = None
                object.__setattr__(self, p.name, None)
            if p.name == "sigma_eq" and value is None:
                continue
            object.__setattr__(self, p.name, _coerce(p, value))
        for name in _INITIAL_STATE:
            object.__setattr__(self, name, _initial_vector(name, getattr(self, name)))
        self._settle_sigma_eq()
        self._validate()
        # normalize validates the profile; its canonical form is what is stored.
        object.__setattr__(self, "tension_profile",
                           normalize(self.tension_profile, self.T, self.slack_tension))

    def _validate(self) -> None:
        """The C++ validator on these values; ParameterRefusal (a ValueError) naming the field
        and the value, with the kind of rule broken."""
        kind, message = validate(self)
        if message:
            first = message.split(" ")[0].split("[")[0]
            raise ParameterRefusal(f"Scenario.{message}" if first in BY_NAME else f"Scenario: {message}", kind)

    def _geometry_bytes(self) -> bytes:
        """What the equilibrium depends on: C, alpha, beta, l0 and the direction of T."""
        T = np.asarray(self.T, dtype=float)
        norm = np.linalg.norm(T)
        with np.errstate(invalid="ignore"):  # a zero or non-finite T is refused by the validator
            direction = T / norm if norm > 0.0 else T
        return np.concatenate([self.C, [self.alpha, self.beta, self.l0], direction]).tobytes()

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
        # Otherwise it was given for this geometry: _validate checks it is an equilibrium.
        object.__setattr__(self, "_sigma_eq_for", (geometry, value))

    # --- presets --------------------------------------------------------------------
    @classmethod
    def paper(cls) -> "Scenario":
        """Section 4 of the paper, with the values reconstructed in docs/paper.md: every field at
        its schema default, including the paper's reported sigma_eq (residual 3.25e-3 N m)."""
        return cls(sigma_eq=_default(BY_SIGMA_EQ))

    @classmethod
    def recommended(cls) -> "Scenario":
        """The paper's plant, bounds, dT, m and weights Q, R_l, R_tau with the formulation
        chosen by measurement (bench/tune_recommended.py; method in its docstring): the
        schema's "recommended" column (docs/parameters.md), the computed equilibrium among it."""
        changes = {p.name: (None if p.recommended == "computed" else _value(p, p.recommended))
                   for p in PARAMS if p.recommended is not None}
        return dataclasses.replace(cls.paper(), **changes)

    @classmethod
    def tether_only(cls) -> "Scenario":
        """Detumbling with the tether alone: the recommended preset with the thrust bounds 0
        (tau_F = 0 at every sample), damping with dl only (``schema.TETHER_ONLY``: horizon 60,
        equilibrium-set tracking, no Riccati terminal weight). Tension gives no torque about the
        tension line: the angular momentum along it is conserved, and no controller of this
        preset can remove it (docs/studies.md, "Tether-only detumbling")."""
        changes = {k: _value(BY_NAME[k], v) for k, v in TETHER_ONLY.items()}
        return dataclasses.replace(cls.recommended(), **changes)

    # --- derived --------------------------------------------------------------------
    def equilibrium_mrp(self) -> Arr:
        """sigma_eq, or the smallest-rotation equilibrium when sigma_eq is None."""
        if self.sigma_eq is not None:
            return np.array(self.sigma_eq)
        return equilibrium(self)

    @property
    def u_min(self) -> Arr:
        """Lower control bounds [dl_min, tau_min]."""
        return np.concatenate([[self.dl_min], self.tau_min])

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
        """Write every field to a TOML file (SI units, angles in radians), with tomli-w."""
        Path(path).write_text(self.toml_text())

    def toml_text(self) -> str:
        """The TOML of :meth:`to_toml` as a string."""
        return "# tsr_rt scenario: SI units, angles in radians\n" + tomli_w.dumps(self.to_dict())

    @classmethod
    def from_toml(cls, path: str | Path) -> "Scenario":
        """Read a scenario. Missing fields are taken from ``Scenario.paper()``; a key
        ``sigma_eq = "computed"`` selects the computed equilibrium. Unknown keys are errors.
        The initial state of a simulation is ``sigma0`` (MRP) and ``omega0`` [rad/s], or
        ``euler0_deg`` (Euler 1-2-3 [deg]) and ``rate0_deg_s`` [deg/s]. Every error (TOML
        syntax, or a value) starts with the file name."""
        try:
            text = Path(path).read_text()
        except OSError as e:
            raise ValueError(f"{path}: cannot read the scenario file: {e.strerror or e}") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"{path}: not valid TOML: {e}") from None
        try:
            return cls.from_dict(data)
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from None

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Scenario":
        """Build from a mapping of field values over the paper defaults (see from_toml)."""
        names = {f.name for f in _data_fields()} | {a for a, _ in _INITIAL_ALIASES.values()}
        unknown = set(data) - names
        if unknown:
            raise ValueError(f"Scenario: unknown field(s) {sorted(unknown)}")
        data = dict(data)
        for name, (alias, convert) in _INITIAL_ALIASES.items():
            if alias in data:
                if name in data:
                    raise ValueError(f"Scenario: give {name} or {alias}, not both")
                data[name] = convert(_initial_vector(alias, data.pop(alias)))
        if isinstance(data.get("sigma_eq"), str):
            if data["sigma_eq"] != "computed":
                raise ValueError(f"Scenario.sigma_eq must be an MRP (3 numbers) or \"computed\", "
                                 f"got {data['sigma_eq']!r}")
            data["sigma_eq"] = None
        if "sigma_eq" in data:
            data["_sigma_eq_for"] = None  # given here, for this geometry: checked as given
        return dataclasses.replace(cls.paper(), **data)  # type: ignore[arg-type]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, _ScenarioMethods):
            return NotImplemented
        for f in _data_fields():
            a, b = getattr(self, f.name), getattr(other, f.name)
            if (a is None) != (b is None) or (a is not None and not np.array_equal(a, b)):
                return False
        return True



def _python_type(p: Param) -> Any:
    if p.name == "sigma_eq":
        return "Arr | None"
    return {"real": "Arr" if p.shape else "float", "int": "int", "bool": "bool"}[p.kind]


def _value(p: Param, v: Any) -> Any:
    """A value written in the schema (a number, or a flat row-major list) as a field value."""
    if p.kind == "bool":
        return bool(v)
    if p.kind == "int":
        return int(v)
    if not p.shape:
        return float(v)
    return np.array(v, dtype=float).reshape(p.shape)


def _default(p: Param) -> Any:
    """The schema's default as a field value (a fresh array for array fields)."""
    return _value(p, p.default)


def _field(p: Param) -> Any:
    if p.name == "sigma_eq":
        return field(default=None)  # None: the computed equilibrium
    if p.shape:
        return field(default_factory=lambda p=p: _default(p))
    return field(default=_default(p))


def _coerce(p: Param, v: Any) -> Any:
    """A field's value in its Python type and shape (the rules are the validator's)."""
    if p.kind == "bool":
        if not isinstance(v, (bool, np.bool_)):
            raise ValueError(f"Scenario.{p.name} must be true or false, got {v!r}")
        return bool(v)
    if p.kind == "int":
        if isinstance(v, (bool, np.bool_)) or not (isinstance(v, (int, np.integer)) or (
                isinstance(v, float) and v.is_integer())):
            raise ValueError(f"Scenario.{p.name} must be an integer, got {v!r}")
        return int(v)
    if not p.shape:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.floating, np.integer)):
            raise ValueError(f"Scenario.{p.name} must be a number, got {v!r}")
        return float(v)
    a = _as_array(p.name, v)
    if a.shape != p.shape:
        extra = " or be None" if p.name == "sigma_eq" else ""
        raise ValueError(f"Scenario.{p.name} must have shape {p.shape}{extra}, got {a.shape}")
    a.setflags(write=False)
    return a


BY_SIGMA_EQ = BY_NAME["sigma_eq"]

_DOC = """Plant, bounds, discretisation, cost and solver settings of the detumbling problem.
SI units, radians. Every field has the paper's value by default (docs/parameters.md has the
table); ``sigma_eq=None`` (the default) means the computed equilibrium,
:func:`tsr_rt.equilibrium`, and ``Scenario.paper()`` has the paper's reported one.

Arrays are stored as read-only float64 copies. Use ``dataclasses.replace`` to vary a field;
the result is validated again, by the C++ validator.

``sigma_eq`` is never stale: an explicit value must be an equilibrium of this geometry
(residual torque within schema.SIGMA_EQ_RESIDUAL_TOL of |BN0||T|, else ValueError naming it), and a
value carried over unchanged from a scenario with another geometry or tension direction
(``dataclasses.replace(s, C=...)``, a TOML file that does not set ``sigma_eq``) is dropped
for the computed one.

Fields:
""" + "\n".join(f"    {p.name}: {p.doc} [{p.unit or ('dimensionless' if p.kind == 'real' else p.kind)}]"
                for p in PARAMS) + """
    tension_profile: simulator only, T(t) as segments starting from T (tsr_rt.tension_profile)
    sigma0: simulator only, initial attitude, MRP LVLH -> body (default 0: LVLH-aligned);
        in TOML also as euler0_deg, Euler 1-2-3 angles [deg]
    omega0: simulator only, initial body rate [rad/s] (default 0: at rest); in TOML also as
        rate0_deg_s [deg/s]
"""

Scenario = dataclasses.make_dataclass(
    "Scenario",
    [(p.name, _python_type(p), _field(p)) for p in PARAMS] + [
        # Simulator only: T(t) as segments (dicts) starting from T; see tsr_rt.tension_profile.
        ("tension_profile", tuple, field(default=())),
        # Simulator only: the initial state of tsr_rt.simulate (not controller parameters).
        ("sigma0", "Arr", field(default_factory=lambda: np.zeros(3))),
        ("omega0", "Arr", field(default_factory=lambda: np.zeros(3))),
        # Internal: the geometry and value sigma_eq was checked for (not data: not in TOML,
        # dicts or equality). Carried by dataclasses.replace, so a stale sigma_eq is recognised.
        ("_sigma_eq_for", "tuple | None", field(default=None, repr=False)),
    ],
    bases=(_ScenarioMethods,), frozen=True, eq=False, namespace={"__module__": __name__})
Scenario.__doc__ = _DOC


def _document_array_defaults() -> None:
    """Array fields (default_factory) leave no class attribute behind, so documentation tools
    (pdoc) cannot tell where they are declared. The default, read-only, as the class attribute
    documents it; every instance's own value shadows it."""
    for f in dataclasses.fields(Scenario):
        if f.default_factory is not dataclasses.MISSING and f.name not in Scenario.__dict__:
            value = f.default_factory()
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            setattr(Scenario, f.name, value)


_document_array_defaults()
Scenario.__hash__ = None  # type: ignore[assignment]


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



#: The simulator's initial state (Scenario fields that are not controller parameters).
_INITIAL_STATE = ("sigma0", "omega0")


def _initial_vector(name: str, value: Any) -> Arr:
    a = _as_array(name, value)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"Scenario.{name} must be 3 finite numbers, got {np.asarray(value).tolist()!r}")
    a.setflags(write=False)
    return a


def _euler_deg_to_mrp(a: Arr) -> Arr:
    return from_euler123(np.radians(a))


#: TOML keys in the units of the printed output: field -> (key, conversion to the field's units).
_INITIAL_ALIASES = {"sigma0": ("euler0_deg", _euler_deg_to_mrp), "omega0": ("rate0_deg_s", np.radians)}
