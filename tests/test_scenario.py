"""tsr_rt.Scenario: paper values (docs/paper.md table), TOML round trips, validation.

Reference values are the numbers of docs/paper.md typed in here. Fixed seeds throughout.
"""

from __future__ import annotations

import dataclasses
import pickle
import tomllib

import numpy as np
import pytest

from tsr_rt import _core, rotations as rot
from tsr_rt.core_params import to_params
from tsr_rt.equilibria import equilibrium
from tsr_rt.scenario import ParameterRefusal, Scenario

import tsr_rt

from bodies import moments_of
from rotations import mrp_dcm
from tether_reference import lever_arm, tension_for

ARRAY_FIELDS = ("J", "C", "T", "tau_min", "tau_max", "Q", "R_tau")
FLOAT_FIELDS = ("alpha", "beta", "l0", "dl_max", "dT", "R_l", "terminal_weight", "terminal_soft")


def replace(s, **kw):
    return dataclasses.replace(s, **kw)


def assert_identical(a: Scenario, b: Scenario) -> None:
    """Field by field, bit for bit (and same None-ness)."""
    for f in dataclasses.fields(Scenario):
        if f.name.startswith("_"):
            continue  # internal bookkeeping, not data
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert (x is None) == (y is None), f.name
        if x is None:
            continue
        xa, ya = np.asarray(x), np.asarray(y)
        assert xa.shape == ya.shape, f.name
        assert xa.dtype == ya.dtype, f.name
        assert xa.tobytes() == ya.tobytes(), f"{f.name}: {x!r} != {y!r}"
        assert type(x) is type(y), f.name
    assert a == b


# --------------------------------------------------------------------------------------
# paper values (docs/paper.md)
# --------------------------------------------------------------------------------------
def test_paper_values(paper):
    s = paper
    np.testing.assert_array_equal(s.J, np.diag([1500.0, 2000.0, 3000.0]))
    np.testing.assert_array_equal(s.C, [2.0, 0.0, 0.577])
    assert s.l0 == 1.7
    np.testing.assert_array_equal(s.T, [0.0, 75.0, 0.0])
    assert s.alpha == pytest.approx(2.0 * np.pi / 180.0, rel=1e-15)
    assert s.beta == pytest.approx(2.0 * np.pi / 180.0, rel=1e-15)
    assert s.dl_max == 1.0
    np.testing.assert_array_equal(s.tau_min, [-15.0] * 3)
    np.testing.assert_array_equal(s.tau_max, [15.0] * 3)
    assert (s.dT, s.m, s.N) == (0.1, 5, 2)
    assert isinstance(s.m, int) and isinstance(s.N, int)
    np.testing.assert_array_equal(s.Q, np.diag([1.2e4, 1.5e4, 1e4, 2500.0, 2500.0, 2500.0]))
    assert s.R_l == 5.0
    np.testing.assert_array_equal(s.R_tau, np.diag([1e-3] * 3))
    assert s.terminal_weight == 0.0 and s.terminal_soft == 0.0
    # derived
    np.testing.assert_array_equal(s.u_min, [0.0, -15.0, -15.0, -15.0])
    np.testing.assert_array_equal(s.u_max, [1.0, 15.0, 15.0, 15.0])
    np.testing.assert_array_equal(s.R, np.diag([5.0, 1e-3, 1e-3, 1e-3]))
    assert s.dT / s.m == pytest.approx(0.02, rel=1e-15)


def test_paper_sigma_eq_is_reported_equilibrium(paper):
    """The paper's Euler 1-2-3 [-13.48, -5.78, 49.11] deg; docs/paper.md gives the MRP to 6 decimals."""
    np.testing.assert_allclose(paper.sigma_eq, [-0.067076, 0.001668, 0.219802], rtol=0, atol=1e-6)
    phi, th, psi = np.radians([-13.48, -5.78, 49.11])
    c, s_ = np.cos, np.sin
    R1 = np.array([[1, 0, 0], [0, c(phi), s_(phi)], [0, -s_(phi), c(phi)]])
    R2 = np.array([[c(th), 0, -s_(th)], [0, 1, 0], [s_(th), 0, c(th)]])
    R3 = np.array([[c(psi), s_(psi), 0], [-s_(psi), c(psi), 0], [0, 0, 1]])
    np.testing.assert_allclose(rot.dcm(paper.sigma_eq), R3 @ R2 @ R1, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(paper.equilibrium_mrp(), paper.sigma_eq)


def test_computed_equilibrium_when_sigma_eq_none(paper):
    s = replace(paper, sigma_eq=None)
    assert s.sigma_eq is None
    np.testing.assert_allclose(s.equilibrium_mrp(), [-0.067847, 0.0, 0.219568], rtol=0, atol=1e-6)
    np.testing.assert_array_equal(s.equilibrium_mrp(), equilibrium(s))


# --------------------------------------------------------------------------------------
# TOML
# --------------------------------------------------------------------------------------
def _random_toml_scenario(rng) -> Scenario:
    """A scenario whose every field is an awkward float (a random body, a -0.0 and a 1e-300 in C,
    random weights): what the TOML writer must carry exactly, not a valid-envelope draw."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    a = rng.uniform(250, 2000, 3)  # second moments: a body's principal moments
    J = q @ np.diag(moments_of(a)) @ q.T
    J = 0.5 * (J + J.T)
    Qm = rng.normal(size=(6, 6))
    lo = -rng.uniform(1, 20, 3)
    C, alpha, beta, l0 = np.array([rng.normal(), -0.0, 1e-300 + rng.normal()]), rng.normal(), rng.normal(), rng.uniform(0.1, 3)
    T_mag = float(np.linalg.norm(rng.normal(size=3) * 1e3))
    sigma_eq = rng.normal(size=3) * 0.3
    dT = rng.uniform(0.01, 1)  # with m >= 10 dT: substeps of 0.1 s at most, for rates to 10 rad/s
    return dataclasses.replace(
        Scenario.paper(),
        J=J, C=C, alpha=alpha, beta=beta, l0=l0, T=tension_for(C, alpha, beta, l0, sigma_eq, T_mag), dl_max=rng.uniform(0.1, 2), tau_min=lo,
        tau_max=lo + rng.uniform(1e-9, 30, 3), dT=dT, m=int(rng.integers(1, 20)) + int(np.ceil(10 * dT)),
        N=int(rng.integers(1, 51)), Q=Qm @ Qm.T, R_l=rng.uniform(1e-6, 1e6), R_tau=np.diag(rng.uniform(1e-5, 1, 3)),
        sigma_eq=sigma_eq, terminal_weight=rng.uniform(0, 10), terminal_soft=1e-17,
    )


def test_toml_round_trip_paper(tmp_path, paper):
    p = tmp_path / "paper.toml"
    paper.to_toml(p)
    assert_identical(Scenario.from_toml(p), paper)
    data = tomllib.loads(p.read_text())
    assert set(data) == {f.name for f in dataclasses.fields(Scenario) if not f.name.startswith("_")}


def test_toml_round_trip_random_exact(tmp_path):
    rng = np.random.default_rng(99)
    for k in range(30):
        s = _random_toml_scenario(rng)
        p = tmp_path / f"s{k}.toml"
        s.to_toml(p)
        back = Scenario.from_toml(p)
        assert_identical(back, s)
        # and once more: a fixed point
        back.to_toml(tmp_path / "again.toml")
        assert (tmp_path / "again.toml").read_text() == p.read_text()


def test_toml_round_trip_computed_sigma_eq(tmp_path, paper):
    s = replace(paper, sigma_eq=None)
    p = tmp_path / "computed.toml"
    s.to_toml(p)
    back = Scenario.from_toml(p)
    assert back.sigma_eq is None
    assert_identical(back, s)


def test_from_toml_partial(tmp_path, paper):
    p = tmp_path / "partial.toml"
    p.write_text("# only a few fields\nl0 = 2\nN = 7\nT = [10.0, -5, 0.5]\n")
    s = Scenario.from_toml(p)
    assert s.l0 == 2.0 and isinstance(s.l0, float)
    assert s.N == 7
    np.testing.assert_array_equal(s.T, [10.0, -5.0, 0.5])
    # The file changes the geometry and gives no sigma_eq: the paper's is not carried over.
    assert s.sigma_eq is None
    assert_identical(replace(s, l0=paper.l0, N=paper.N, T=paper.T, sigma_eq=paper.sigma_eq), paper)


CUSTOM_GEOMETRY = "C = [1.5, 0.2, 0.8]\nT = [10.0, 75.0, 0.0]\n"


def _residual(s: Scenario, seq) -> float:
    return float(np.linalg.norm(np.cross(lever_arm(s.C, s.alpha, s.beta, s.l0), mrp_dcm(seq) @ s.T)))


def test_sigma_eq_is_computed_when_the_geometry_changes(tmp_path, paper):
    """A file (or replace) that changes the geometry without a sigma_eq of its own gets the
    computed equilibrium, which settles; the paper's would leave ~65 N m of tension torque."""
    p = tmp_path / "custom.toml"
    p.write_text(CUSTOM_GEOMETRY)
    s = Scenario.from_toml(p)
    assert s.sigma_eq is None
    assert _residual(s, s.equilibrium_mrp()) < 1e-9
    assert _residual(s, paper.sigma_eq) > 10.0
    r = tsr_rt.simulate(s, 150.0)
    assert np.isfinite(r.settling_time()), "the custom geometry does not settle"
    # dataclasses.replace: the same rule
    assert replace(paper, C=[1.5, 0.2, 0.8], T=[10.0, 75.0, 0.0]).sigma_eq is None
    assert replace(paper, T=[0.0, 80.0, 0.0]).sigma_eq is not None  # same direction: still valid
    assert replace(paper, N=5).sigma_eq is not None


def test_explicit_sigma_eq_that_is_not_an_equilibrium_is_refused_naming_the_residual(tmp_path, paper):
    p = tmp_path / "stale.toml"
    p.write_text(CUSTOM_GEOMETRY + f"sigma_eq = {paper.sigma_eq.tolist()}\n")
    with pytest.raises(ValueError, match=r"residual tension torque .* = 6\d\.\d+ N m"):
        Scenario.from_toml(p)
    with pytest.raises(ValueError, match="not an equilibrium") as refused:
        replace(paper, C=[1.5, 0.2, 0.8], sigma_eq=[0.1, 0.2, 0.3])
    # The way out comes from the C++ rule itself (every face gives it); Python passes the
    # validator's message through, under its own prefix.
    kind, reason = _core.validate(to_params(paper, C=np.array([1.5, 0.2, 0.8]), sigma_eq=np.array([0.1, 0.2, 0.3])))
    assert reason.endswith('; use the computed equilibrium (sigma_eq = "computed", or tsr_rt_equilibrium in C)')
    assert str(refused.value) == "Scenario." + reason
    assert kind == refused.value.kind == _core.Refusal.EQUILIBRIUM
    with pytest.raises(ValueError, match=r"must be an MRP \(3 numbers\) or \"computed\", got 'computd'"):
        Scenario.from_dict({"sigma_eq": "computd"})
    # The paper's reported value is kept: its residual (3.25e-3 N m) is within the tolerance.
    assert abs(_residual(paper, paper.sigma_eq) - 3.25e-3) < 5e-5


def test_a_refusal_is_a_value_error_with_the_kind_and_pickles(paper):
    """Scenario refusals carry the validator's kind (a process pool sends them back pickled)."""
    with pytest.raises(ParameterRefusal, match=r"^Scenario\.N must be >= 1, got 0$") as refused:
        replace(paper, N=0)
    assert isinstance(refused.value, ValueError) and refused.value.kind == _core.Refusal.FIELD
    again = pickle.loads(pickle.dumps(refused.value))
    assert (type(again), str(again), again.kind) == (ParameterRefusal, str(refused.value), _core.Refusal.FIELD)


def test_cli_refuses_a_stale_sigma_eq_in_one_line(tmp_path, paper, capsys):
    from tsr_rt.cli import main

    p = tmp_path / "stale.toml"
    p.write_text(CUSTOM_GEOMETRY + f"sigma_eq = {paper.sigma_eq.tolist()}\n")
    rc = main(["scenario", "--scenario", str(p)])
    err = capsys.readouterr().err.strip()
    assert rc != 0 and len(err.splitlines()) == 1 and "residual tension torque" in err, err


def test_from_toml_sigma_eq_computed(tmp_path, paper):
    p = tmp_path / "c.toml"
    p.write_text('sigma_eq = "computed"\nC = [1.5, 0.2, 0.3]\n')
    s = Scenario.from_toml(p)
    assert s.sigma_eq is None
    np.testing.assert_array_equal(s.C, [1.5, 0.2, 0.3])
    np.testing.assert_array_equal(s.equilibrium_mrp(), equilibrium(s))
    # the computed equilibrium satisfies Eq. 3 for this geometry (torque recomputed here)
    a = np.array([np.cos(s.beta) * np.sin(s.alpha), np.cos(s.beta) * np.cos(s.alpha), np.sin(s.beta)])
    assert np.linalg.norm(np.cross(s.C + s.l0 * a, rot.dcm(s.equilibrium_mrp()) @ s.T)) < 1e-10
    # an explicit vector that is an equilibrium of the file's geometry is kept
    seq = [0.1, 0.2, -0.3]
    T = tension_for(paper.C, paper.alpha, paper.beta, paper.l0, seq, 75.0)
    p.write_text(f"sigma_eq = {seq}\nT = {T.tolist()}\n")
    np.testing.assert_array_equal(Scenario.from_toml(p).sigma_eq, seq)


def test_from_toml_unknown_key(tmp_path):
    p = tmp_path / "u.toml"
    p.write_text("l0 = 1.0\nbogus_field = 3\n")
    with pytest.raises(ValueError, match="bogus_field"):
        Scenario.from_toml(p)
    with pytest.raises(ValueError, match="nope"):
        Scenario.from_dict({"nope": 1})


def test_from_toml_invalid_value(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("l0 = -1.0\n")
    with pytest.raises(ValueError, match=r"Scenario\.l0"):
        Scenario.from_toml(p)


# --------------------------------------------------------------------------------------
# validation: every class, each message names the field
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, field", [
    (dict(tau_min=[-15.0, 20.0, -15.0]), "tau_min"),             # crossed on one axis
    (dict(tau_max=[15.0, 15.0, -16.0]), "tau_max"),
    (dict(tau_min=[15.5, -15.0, -15.0]), "tau_min"),              # crossed
    (dict(J=np.diag([1500.0, -1.0, 3000.0])), "J"),               # not PD
    (dict(J=np.array([[1.0, 2.0, 0], [2.0, 1.0, 0], [0, 0, 1.0]])), "J"),  # symmetric, indefinite
    (dict(J=np.zeros((3, 3))), "J"),
    (dict(J=np.array([[1500.0, 1.0, 0], [0.0, 2000.0, 0], [0, 0, 3000.0]])), "J"),  # not symmetric
    (dict(l0=0.0), "l0"),
    (dict(l0=-1.7), "l0"),
    (dict(T=np.zeros(3)), "T"),
    (dict(N=0), "N"),
    (dict(N=101), "N"),
    (dict(N=-3), "N"),
    (dict(m=0), "m"),
    (dict(m=-2), "m"),
    (dict(m=2.5), "m"),
    (dict(N=1.5), "N"),
    (dict(m=True), "m"),
    (dict(dl_max=-0.5), "dl_max"),
    (dict(dT=0.0), "dT"),
    (dict(dT=-0.1), "dT"),
    (dict(R_l=0.0), "R_l"),
    (dict(R_tau=np.diag([1e-3, 0.0, 1e-3])), "R_tau"),
    (dict(R_tau=np.array([[1.0, 0.5, 0], [0.0, 1.0, 0], [0, 0, 1.0]])), "R_tau"),
    (dict(Q=-np.eye(6)), "Q"),
    (dict(terminal_weight=-1.0), "terminal_weight"),
    (dict(terminal_soft=-1e-9), "terminal_soft"),
    (dict(alpha="0.1"), "alpha"),
    (dict(beta=None), "beta"),
    (dict(l0=True), "l0"),
])
def test_validation_errors(paper, kw, field):
    with pytest.raises(ValueError, match=rf"\b{field}\b"):
        replace(paper, **kw)


@pytest.mark.parametrize("field, value", [
    ("J", np.ones(3)), ("J", np.eye(4)), ("C", [1.0, 2.0]), ("C", np.zeros((3, 1))), ("T", [1.0, 2.0, 3.0, 4.0]),
    ("tau_min", [-1.0]), ("tau_max", 15.0), ("Q", np.eye(5)), ("Q", np.ones((6, 5))), ("R_tau", np.eye(2)),
    ("sigma_eq", [0.1, 0.2]), ("sigma_eq", np.zeros((3, 3))),
])
def test_bad_shapes(paper, field, value):
    with pytest.raises(ValueError, match=rf"\b{field}\b.*shape"):
        replace(paper, **{field: value})


@pytest.mark.parametrize("field, value", [
    ("J", [[1.0, 2.0, 3.0], [1.0, 2.0]]), ("C", [1.0, "a", 2.0]), ("sigma_eq", "bogus"),
])
def test_bad_array_values_name_the_field(paper, field, value):
    with pytest.raises(ValueError, match=rf"\b{field}\b"):
        replace(paper, **{field: value})


@pytest.mark.parametrize("field", [*ARRAY_FIELDS, *FLOAT_FIELDS, "sigma_eq"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite(paper, field, bad):
    v = getattr(paper, field)
    if isinstance(v, np.ndarray):
        v = np.array(v)
        v.flat[v.size // 2] = bad
    else:
        v = bad
    with pytest.raises(ValueError, match=rf"\b{field}\b"):
        replace(paper, **{field: v})


def test_zero_lever_arm(paper):
    s = paper
    a = np.array([np.cos(s.beta) * np.sin(s.alpha), np.cos(s.beta) * np.cos(s.alpha), np.sin(s.beta)])
    with pytest.raises(ValueError, match=r"lever arm.*C"):
        replace(s, C=-s.l0 * a)
    # also when it is l0 that makes it vanish (C along -a, |C| = l0)
    with pytest.raises(ValueError, match=r"lever arm"):
        replace(s, C=-2.5 * a, l0=2.5)


def test_limits_accepted(paper):
    """The boundaries of the valid ranges are accepted."""
    assert replace(paper, N=1).N == 1
    assert replace(paper, N=50).N == 50
    assert replace(paper, m=1).m == 1
    s = replace(paper, m=3.0, N=np.int64(4))
    assert (s.m, s.N) == (3, 4) and type(s.m) is int and type(s.N) is int
    assert replace(paper, Q=np.zeros((6, 6))).Q.sum() == 0.0  # PSD is enough for Q
    J = np.array([[1500.0, 10.0, -20.0], [10.0, 2000.0, 5.0], [-20.0, 5.0, 3000.0]])
    np.testing.assert_array_equal(replace(paper, J=J).J, J)  # products of inertia allowed


# --------------------------------------------------------------------------------------
# immutability
# --------------------------------------------------------------------------------------
def test_replace_revalidates(paper):
    s = replace(paper, l0=2.0)
    assert s.l0 == 2.0 and paper.l0 == 1.7
    with pytest.raises(ValueError, match="l0"):
        replace(s, l0=-2.0)
    with pytest.raises(ValueError, match="tau_min"):
        replace(s, tau_max=np.full(3, -20.0))


def test_frozen_and_read_only(paper):
    with pytest.raises(dataclasses.FrozenInstanceError):
        paper.l0 = 3.0  # type: ignore[misc]
    for name in (*ARRAY_FIELDS, "sigma_eq"):
        arr = getattr(paper, name)
        assert arr.dtype == np.float64
        assert not arr.flags.writeable, name
        with pytest.raises(ValueError):
            arr[(0,) * arr.ndim] = 1.0


def test_inputs_are_copied(paper):
    J = np.diag([1000.0, 2000.0, 3000.0])
    C = np.array([1.0, 2.0, 3.0])
    seq = np.array([0.1, 0.0, 0.0])
    s = replace(paper, J=J, C=C, sigma_eq=None)
    s = replace(s, T=tension_for(s.C, s.alpha, s.beta, s.l0, seq, 75.0), sigma_eq=seq)
    J[0, 0] = 100.0
    C[0] = -5.0
    seq[0] = 0.9
    assert s.J[0, 0] == 1000.0 and s.C[0] == 1.0 and s.sigma_eq[0] == 0.1
    # derived arrays are fresh, so mutating them does not touch the scenario
    e = s.equilibrium_mrp()
    e[0] = 7.0
    assert s.sigma_eq[0] == 0.1
    um = s.u_min
    um[0] = 9.0
    assert s.u_min[0] == 0.0


def test_equality(paper):
    assert paper == Scenario.paper()
    assert paper != replace(paper, l0=1.71)
    assert paper != replace(paper, sigma_eq=None)
    with pytest.raises(TypeError):
        hash(paper)
