"""The model specialised for one mission (``python -m codegen --fixed``; codegen/fixed.py).

Default tier: the committed paper-mission model (cpp/generated/fixed_paper) is what codegen
writes, byte for byte; its functions give the generic model's values at that mission (the
generic CasADi functions are the reference) and are shorter.
Campaign tier: a library built on it (-DTSR_RT_MODEL_DIR) accepts the paper's parameters,
refuses others with TSR_RT_REFUSAL_MODEL, and controls as the generic one does (the Python
controller, on the generic model, on the same measurements: tests/c/fixed_model.c).
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("casadi")


from cmake_tools import REPO, cmake, configure_and_build, run, tail  # noqa: E402
from codegen.fixed import HEADER, fixed_header, generate_fixed  # noqa: E402
from codegen.model import MODEL, NQ  # noqa: E402

FIXED = REPO / "cpp" / "generated" / "fixed_paper"
MISSION = FIXED / "mission.toml"
SOURCE = "cpp/generated/fixed_paper/mission.toml"
REGEN = f"{FIXED} is stale: run `python -m codegen --fixed {SOURCE} cpp/generated/fixed_paper` and commit it"


def _mission_p() -> np.ndarray:
    from tsr_rt.core_params import param_vector
    from tsr_rt.scenario import Scenario
    return param_vector(Scenario.from_toml(MISSION))


def test_committed_fixed_model_matches_regenerated(tmp_path: Path) -> None:
    paths = generate_fixed(MISSION, tmp_path, source=SOURCE)
    committed = sorted(p.name for p in FIXED.iterdir() if p.name != "mission.toml")
    assert sorted(p.name for p in paths) == committed, REGEN
    for p in paths:
        assert p.read_bytes() == (FIXED / p.name).read_bytes(), f"{p.name}: {REGEN}"


def test_generic_model_says_it_folds_nothing() -> None:
    assert (REPO / "cpp" / "generated" / HEADER).read_text() == fixed_header(None, ""), \
        "cpp/generated/tsr_model_fixed.h is stale: run `python -m codegen`"


def test_paper_mission_is_the_paper_scenario() -> None:
    """The committed mission folds Scenario.paper()'s values, so the paper runs on that build."""
    import tsr_rt
    from tsr_rt.core_params import param_vector
    idx = MODEL.folded_entries()
    assert np.array_equal(_mission_p()[idx], param_vector(tsr_rt.Scenario.paper())[idx])


def test_folded_params_are_what_the_folded_entries_of_q_depend_on() -> None:
    """FOLDED_PARAMS is written by hand: a parameter that enters q outside Q_RUNTIME but is not in
    it would be folded into a specialised model without the validator ever checking it."""
    import casadi as ca

    from codegen.model import casadi_model
    p = ca.SX.sym("p", MODEL.NP)
    jac = ca.jacobian(MODEL.derived(p), p).sparsity()
    rows, cols = jac.get_triplet()
    depends = {c for r, c in zip(rows, cols) if r not in casadi_model.Q_RUNTIME}
    assert depends == set(MODEL.folded_entries())


def test_folded_functions_equal_the_generic_ones_at_the_mission() -> None:
    p = _mission_p()
    generic = {f.name(): f for f in MODEL.exported_functions()}
    folded = {f.name(): f for f in MODEL.exported_functions(p)}
    assert generic.keys() == folded.keys()
    q = np.array(generic["tsr_derived"](p)).ravel()
    assert q.size == NQ
    rng = np.random.default_rng(7)
    for _ in range(20):
        x = np.concatenate([rng.uniform(-0.6, 0.6, 3), rng.uniform(-0.2, 0.2, 3)])
        u = np.concatenate([rng.uniform(0.0, 1.0, 1), rng.uniform(-15, 15, 3)])
        for name in ("tsr_ode", "tsr_ode_jac", "tsr_substep"):
            a, b = generic[name](x, u, q), folded[name](x, u, q)
            for ga, gb in zip(a if isinstance(a, (list, tuple)) else [a], b if isinstance(b, (list, tuple)) else [b]):
                ga, gb = np.array(ga), np.array(gb)
                assert np.allclose(gb, ga, rtol=1e-13, atol=1e-13 * max(1.0, np.abs(ga).max())), name
    # Folding must pay: the paper's diagonal J and zero C[1] drop products.
    for name in ("tsr_ode_jac", "tsr_substep"):
        assert folded[name].n_instructions() < 0.9 * generic[name].n_instructions(), name


def test_folded_model_reads_tension_at_run_time() -> None:
    """T and sigma_eq (q[18:21]) stay inputs: another tension changes the folded model's output
    as it changes the generic one's."""
    p = _mission_p().copy()
    generic = {f.name(): f for f in MODEL.exported_functions()}
    folded = {f.name(): f for f in MODEL.exported_functions(p)}
    p2 = p.copy()
    p2[MODEL.offsets["T"][0]:MODEL.offsets["T"][0] + 3] = [5.0, 40.0, 0.0]
    q2 = np.array(generic["tsr_derived"](p2)).ravel()
    x, u = np.array([0.1, -0.2, 0.05, 0.01, 0.02, -0.01]), np.array([0.3, 1.0, -2.0, 0.5])
    a, b = np.array(generic["tsr_ode"](x, u, q2)), np.array(folded["tsr_ode"](x, u, q2))
    assert np.allclose(a, b, rtol=1e-13, atol=1e-15)
    assert not np.allclose(a, np.array(folded["tsr_ode"](x, u, np.array(generic["tsr_derived"](p)).ravel())))


@pytest.mark.campaign
def test_library_on_the_fixed_model(tmp_path: Path) -> None:
    import tsr_rt

    build, prefix = tmp_path / "lib", tmp_path / "prefix"
    configure_and_build(REPO, build, "-DCMAKE_BUILD_TYPE=Release", f"-DTSR_RT_MODEL_DIR={FIXED}",
                        "-DTSR_RT_WERROR=ON", "-DTSR_RT_BUILD_SIM=OFF", "-DTSR_RT_BUILD_FMU=OFF", target="tsr_rt")
    res = run([cmake(), "--install", build, "--prefix", prefix], timeout=300)
    assert res.returncode == 0, tail(res.stdout)
    # The installed model headers are the specialised model's (its work sizes size the C++ Model).
    for name in ("tsr_model.h", "tsr_model_layout.h"):
        assert (prefix / "include" / "tsr_rt" / name).read_bytes() == (FIXED / name).read_bytes(), name
    consumer = tmp_path / "c"
    configure_and_build(REPO / "tests" / "c", consumer, "-DCMAKE_BUILD_TYPE=Release", prefixes=(prefix,),
                        only_prefixes=True, target="fixed_model")
    N, steps = 10, 60
    res = run([consumer / "fixed_model", str(N), str(steps)], timeout=120)
    print(res.stdout)
    assert res.returncode == 0 and "fixed_model: all checks passed" in res.stdout, res.stdout
    assert len(re.findall(r"^refused ", res.stdout, flags=re.M)) == 5
    u_fixed = {int(k): np.array([float(v) for v in vals.split()])
               for k, vals in re.findall(r"^u (\d+): (.*)$", res.stdout, flags=re.M)}
    assert sorted(u_fixed) == list(range(steps))
    ctrl = tsr_rt.Controller(dataclasses.replace(tsr_rt.Scenario.paper(), N=N))
    for k in range(steps):
        t = 0.1 * k
        sigma = np.array([0.1 * math.sin(0.3 * t), -0.05 + 0.02 * t / (1.0 + t), 0.2 * math.cos(0.2 * t)])
        omega = np.array([0.03 * math.cos(0.3 * t), -0.02, 0.01 * math.sin(0.5 * t)])
        u, info = ctrl.feedback(sigma, omega)
        ctrl.prepare()
        np.testing.assert_allclose(u_fixed[k], u, rtol=1e-8, atol=1e-9, err_msg=f"sample {k}")
