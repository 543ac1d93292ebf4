"""The parameter schema (python/tsr_rt/schema.py) and its faces: the committed generated
headers and docs are what codegen writes from it, byte for byte, and the compiled core, the
C API and Scenario all carry exactly its fields, defaults and limits."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from codegen import params as gen
from tsr_rt import _core, _testing, rotations, schema
from tsr_rt.core_params import to_params
from tsr_rt.scenario import Scenario

REPO = Path(__file__).resolve().parent.parent
FACES = {"tsr_rt_params.h": REPO / "cpp" / "generated", "tsr_rt_params.hpp": REPO / "cpp" / "generated",
         "parameters.md": REPO / "docs"}
REGEN = "the schema's faces are stale: run `python -m codegen` from the repo root and commit the result"


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("faces")
    paths = gen.generate(out, out)
    assert sorted(p.name for p in paths) == sorted(FACES)
    return out


@pytest.mark.parametrize("name", sorted(FACES))
def test_committed_face_matches_regenerated(regenerated, name) -> None:
    assert (FACES[name] / name).read_bytes() == (regenerated / name).read_bytes(), f"{name}: {REGEN}"


def test_core_has_the_schema_fields_layout_and_limits() -> None:
    assert _core.PARAM_FIELDS == tuple(p.name for p in schema.PARAMS)
    assert _core.PARAMS_LAYOUT == schema.layout_version()
    assert _core.MAX_HORIZON == schema.MAX_HORIZON
    assert _core.MAX_SUBSTEPS == schema.MAX_SUBSTEPS
    assert _core.SIGMA_EQ_RESIDUAL_TOL == schema.SIGMA_EQ_RESIDUAL_TOL


def test_layout_fingerprint_changes_with_the_field_list() -> None:
    """What tsr_rt_create checks: another field list gives another fingerprint."""
    base = schema.layout_version()
    extra = dataclasses.replace(schema.PARAMS[-1], name="new_option")
    original = schema.PARAMS
    try:
        schema.PARAMS = (*original, extra)
        assert schema.layout_version() != base
        schema.PARAMS = (original[1], original[0], *original[2:])
        assert schema.layout_version() != base
    finally:
        schema.PARAMS = original
    assert schema.layout_version() == base


@pytest.mark.parametrize("p", schema.PARAMS, ids=lambda p: p.name)
def test_defaults_agree_in_every_face(p) -> None:
    """Scenario.paper(), the C++ Params{} and the C tsr_rt_params_init hold the schema default."""
    want = np.array(p.default, dtype=float).reshape(p.shape) if p.shape else p.default
    cpp = getattr(_core.Params(), p.name)
    py = getattr(Scenario.paper(), p.name)
    np.testing.assert_array_equal(np.asarray(cpp, dtype=float), np.asarray(want, dtype=float))
    np.testing.assert_array_equal(np.asarray(py, dtype=float), np.asarray(want, dtype=float))


def test_c_api_defaults_drive_like_the_cpp_defaults() -> None:
    """tsr_rt_params_init (C) and Params{} (C++) give the same controls, bit for bit."""
    c_api, cpp = _testing.CApiController(), _core.Controller(_core.Params())
    sigma, omega = np.array([0.1, -0.05, 0.2]), np.array([0.02, -0.01, 0.03])
    for _ in range(20):
        u_c, st = c_api.step(sigma, omega)
        u_cpp, info = cpp.step(sigma, omega)
        assert st == 0 and info.status == 0
        np.testing.assert_array_equal(u_c, u_cpp)


def test_paper_sigma_eq_is_the_reported_euler_angles() -> None:
    """The schema writes the paper's equilibrium as an MRP; it is the paper's Euler 1-2-3
    angles (docs/paper.md) converted by the rotations module, and its residual is 3.25e-3 N m."""
    sigma = rotations.from_euler123(np.radians(schema.PAPER_SIGMA_EQ_EULER_DEG))
    np.testing.assert_allclose(Scenario.paper().sigma_eq, sigma, rtol=0, atol=1e-15)
    residual, limit = _core.sigma_eq_residual(to_params(Scenario.paper()))
    assert abs(residual - 3.25e-3) < 5e-6 and residual < limit


def test_recommended_is_the_schema_column() -> None:
    rec, paper = Scenario.recommended(), Scenario.paper()
    changed = {k for k, v in rec.to_dict().items() if v != paper.to_dict()[k]}
    assert changed == {p.name for p in schema.PARAMS if p.recommended is not None}
    assert rec.sigma_eq is None  # "computed"


def test_every_schema_field_is_a_scenario_field_and_a_toml_key(tmp_path) -> None:
    names = [p.name for p in schema.PARAMS]
    assert [f.name for f in dataclasses.fields(Scenario)][:len(names)] == names
    s = dataclasses.replace(Scenario.recommended(), qp_max_iter=77, follow_tension=False, sqp_tol=1e-9)
    s.to_toml(tmp_path / "s.toml")
    back = Scenario.from_toml(tmp_path / "s.toml")
    assert back == s and back.qp_max_iter == 77 and back.follow_tension is False


def test_scenario_accepts_the_c_api_edges() -> None:
    """The edges the C API admits are Scenario's too (one validator): a fixed dl (dl_max = 0)
    and a thrust box of one point (tau_min == tau_max)."""
    s = dataclasses.replace(Scenario.paper(), dl_max=0.0, tau_min=[1.0, -2.0, 0.5], tau_max=[1.0, -2.0, 0.5])
    assert s.dl_max == 0.0
