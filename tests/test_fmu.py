"""The controller as an FMI 2.0 co-simulation FMU (tsr_rt.fmu, cpp/fmu/), checked by FMPy, a
checker no one here wrote: its validator, its loader and its low-level FMI calls.

Reference values come from tsr_rt.simulate (the pybind11 Controller in the batch C++ loop), a
path that shares no code with the FMI layer; parameter mapping is checked through the C++
validator's messages, which name the field it refuses."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import zipfile
from ctypes import byref
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy", reason="FMPy, the FMU checker (the test extra)")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,  # noqa: E402
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.validation import validate_fmu  # noqa: E402

import tsr_rt  # noqa: E402
from tsr_rt import _core  # noqa: E402
from codegen import fmu_ports  # noqa: E402
from examples.fmu.closed_loop import closed_loop, settling_time  # noqa: E402
from tsr_rt import schema  # noqa: E402
from tsr_rt.core_params import to_params  # noqa: E402
from tsr_rt.fmu import build_fmu  # noqa: E402
from tsr_rt.fmu.package import BINARY  # noqa: E402
from tsr_rt.fmu.variables import variables  # noqa: E402
from tsr_rt.sim.simulate import make_plant  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
ERROR = 3  # fmi2Error


@pytest.fixture(scope="module")
def paper_fmu(tmp_path_factory) -> Path:
    return build_fmu(tmp_path_factory.mktemp("fmu") / "paper.fmu", tsr_rt.Scenario.paper())


@pytest.fixture(scope="module")
def unzipped(paper_fmu):
    folder = extract(str(paper_fmu))
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


class Logged:
    """FMPy callbacks whose logger keeps every message: (status, text)."""

    def __init__(self) -> None:
        from fmpy import calloc, free
        from fmpy.logging import addLoggerProxy

        self.messages: list[tuple[int, str]] = []
        self.cb = fmi2CallbackFunctions()
        self.cb.logger = fmi2CallbackLoggerTYPE(
            lambda env, name, status, category, text: self.messages.append((status, text.decode())))
        self.cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.cb))  # formats the variadic message before Python sees it

    def errors(self) -> list[str]:
        return [t for s, t in self.messages if s == ERROR]


class Instance:
    """One FMU instance through FMPy's low-level API, addressed by variable name. ``folder``:
    the FMU unzipped (extract(fmu)); its owner removes it."""

    def __init__(self, fmu: Path, folder: str, name: str = "tsr_rt", logging_on: bool = True,
                 guid: str | None = None) -> None:
        self.md = read_model_description(str(fmu))
        self.var = {v.name: v for v in self.md.modelVariables}
        self.log = Logged()
        self.slave = FMU2Slave(guid=guid or self.md.guid, unzipDirectory=folder, modelIdentifier="tsr_rt",
                               instanceName=name)
        self.slave.instantiate(callbacks=self.log.cb, loggingOn=logging_on)

    def vr(self, *names: str) -> list[int]:
        return [self.var[n].valueReference for n in names]

    def set(self, name: str, value: float) -> None:
        setter, cast = {"Real": (self.slave.setReal, float), "Integer": (self.slave.setInteger, int),
                        "Boolean": (self.slave.setBoolean, bool)}[self.var[name].type]
        setter(self.vr(name), [value if isinstance(value, float) and math.isnan(value) else cast(value)])

    def init(self, **params: float) -> None:
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        for name, value in params.items():
            self.set(name, value)
        self.slave.exitInitializationMode()

    def sample(self, t: float, dT: float, sigma, omega) -> np.ndarray:
        self.slave.setReal(self.vr("sigma[1]", "sigma[2]", "sigma[3]", "omega[1]", "omega[2]", "omega[3]"),
                           [*sigma, *omega])
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=dT)
        return np.array(self.slave.getReal(self.vr("u[1]", "u[2]", "u[3]", "u[4]")))

    def status(self) -> int:
        return self.slave.getInteger(self.vr("status"))[0]

    def close(self) -> None:
        self.slave.freeInstance()


def refused(call, log: Logged, *needles: str) -> str:
    """call() must fail with fmi2Error, and the logger must have a message with every needle."""
    before = len(log.errors())
    with pytest.raises(FMICallException) as e:
        call()
    assert e.value.status == ERROR
    new = log.errors()[before:]
    assert new, "fmi2Error without a logged message"
    assert all(n in new[-1] for n in needles), new[-1]
    return new[-1]


# --- the files and the binary ---------------------------------------------------------------

def test_ports_header_is_what_codegen_writes(tmp_path) -> None:
    (path,) = fmu_ports.generate(tmp_path)
    committed = REPO / "cpp" / "generated" / path.name
    assert committed.read_bytes() == path.read_bytes(), "run `python -m codegen` and commit the result"


def test_fmpy_validates_the_fmu_without_a_problem(paper_fmu) -> None:
    assert validate_fmu(str(paper_fmu)) == []
    names = set(zipfile.ZipFile(paper_fmu).namelist())
    assert {"modelDescription.xml", "binaries/linux64/tsr_rt.so", "resources/start_values.txt"} <= names


def test_every_schema_element_is_a_parameter_with_the_scenario_start_unit_and_bounds(paper_fmu) -> None:
    md = read_model_description(str(paper_fmu))
    params = [v for v in md.modelVariables if v.causality == "parameter"]
    assert len(params) == sum(p.size for p in schema.PARAMS)
    by = {v.name: v for v in params}
    # Spot values from the paper (docs/paper.md), read back by FMPy's own parser.
    assert by["J[2,2]"].start == "2000.0" and by["J[2,2]"].unit == "kg m^2" and by["J[1,2]"].start == "0.0"
    assert by["N"].type == "Integer" and by["N"].start == "2" and by["N"].min == "1"
    assert by["N"].max == str(schema.MAX_HORIZON)
    assert by["terminal_riccati"].type == "Boolean" and by["terminal_riccati"].start == "false"
    assert math.isinf(float(by["dl_rate_max"].start)) and by["dT"].start == "0.1"
    assert by["alpha"].unit == "rad" and by["T[2]"].start == "75.0"
    assert all(v.variability == "fixed" and v.initial == "exact" for v in params)
    ports = {v.name: v for v in md.modelVariables if v.causality in ("input", "output")}
    assert {"sigma[1]", "omega[3]", "tension[2]", "valid", "u[4]", "status", "sigma_eq_in_use[3]"} <= set(ports)
    assert ports["u[1]"].unit == "m" and ports["u[2]"].unit == "N m" and ports["omega[1]"].unit == "rad/s"
    # No output depends on an input of the same instant (the control is held over the step).
    assert all(u.dependencies == [] for u in md.outputs)


def test_the_binary_needs_only_libc_and_libm_and_exports_only_fmi2() -> None:
    dyn = subprocess.run(["readelf", "-d", str(BINARY)], capture_output=True, text=True, check=True).stdout
    needed = {line.split("[")[1].split("]")[0] for line in dyn.splitlines() if "(NEEDED)" in line}
    assert needed and all(n.startswith(("libc.so", "libm.so", "ld-linux")) for n in needed), needed
    syms = subprocess.run(["nm", "-D", "--defined-only", str(BINARY)], capture_output=True, text=True,
                          check=True).stdout.split()[2::3]
    assert syms and all(s.startswith("fmi2") for s in syms), [s for s in syms if not s.startswith("fmi2")]
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetReal", "fmi2SetBoolean", "fmi2Reset"} <= set(syms)


# --- closed loops across the FMI boundary ----------------------------------------------------

def test_closed_loop_across_fmi_gives_the_controllers_controls_and_settles_at_125_7_s(paper_fmu) -> None:
    s = tsr_rt.Scenario.paper()
    run = closed_loop(paper_fmu, s, 200.0, callbacks=Logged().cb)
    ref = tsr_rt.simulate(s, 200.0)
    assert np.abs(run["u"] - ref.u).max() <= 1e-12
    assert (run["status"] == 0).all()
    assert np.abs(run["sigma_eq"] - ref.sigma_eq_t).max() <= 1e-12
    assert settling_time(run) == ref.settling_time() == pytest.approx(125.7, abs=1e-9)


def _recommended_values() -> dict[str, float]:
    return {v.name: v.start for v in variables(tsr_rt.Scenario.recommended()) if v.causality == "parameter"}


def test_every_parameter_set_through_fmi_reaches_the_controller(paper_fmu) -> None:
    """The paper FMU with every parameter element set to the recommended preset's value drives
    like tsr_rt.Controller on the recommended preset (N = 10, the stagewise QP, Riccati)."""
    s = tsr_rt.Scenario.recommended()
    run = closed_loop(paper_fmu, s, 20.0, parameters=_recommended_values(), callbacks=Logged().cb)
    ref = tsr_rt.simulate(s, 20.0)
    assert np.abs(run["u"] - ref.u).max() <= 1e-12


def test_a_recommended_build_starts_from_the_recommended_values(tmp_path) -> None:
    s = tsr_rt.Scenario.recommended()
    fmu = build_fmu(tmp_path / "rec.fmu", s)
    assert validate_fmu(str(fmu)) == []
    run = closed_loop(fmu, s, 20.0, callbacks=Logged().cb)
    assert np.abs(run["u"] - tsr_rt.simulate(s, 20.0).u).max() <= 1e-12


_SETTABLE_ELEMENTS = [(p, i) for p in schema.PARAMS for i in range(p.size)]


@pytest.mark.parametrize("vr", [k for k, (p, _) in enumerate(_SETTABLE_ELEMENTS) if p.kind != "bool"])
def test_each_parameter_element_is_the_one_the_validator_names(paper_fmu, unzipped, vr) -> None:
    """Value reference vr made invalid (NaN, or a negative integer): the C++ validator, which
    knows nothing of the FMU's numbering, names the element the FMU's variable name says."""
    inst = Instance(paper_fmu, unzipped)
    try:
        v = next(v for v in inst.md.modelVariables if v.valueReference == vr)
        field, _, index = v.name.partition("[")
        p = schema.BY_NAME[field]
        idx = [int(k) - 1 for k in index.rstrip("]").split(",")] if index else []
        flat = idx[0] * p.shape[1] + idx[1] if len(idx) == 2 else (idx[0] if idx else None)
        assert (p, flat or 0) == _SETTABLE_ELEMENTS[vr]
        inst.slave.setupExperiment(startTime=0.0)
        inst.slave.enterInitializationMode()
        inst.set(v.name, math.nan if p.kind == "real" else -(2 ** 31))
        element = field if flat is None else f"{field}[{flat}]"
        refused(inst.slave.exitInitializationMode, inst.log, f"refused: {element} must")
    finally:
        inst.close()


def test_two_instances_at_once_are_independent(paper_fmu, unzipped) -> None:
    paper, rec = tsr_rt.Scenario.paper(), tsr_rt.Scenario.recommended()
    a, b = Instance(paper_fmu, unzipped, "a"), Instance(paper_fmu, unzipped, "b")
    try:
        a.init()
        b.init(**_recommended_values())
        K = 100
        ref_a, ref_b = tsr_rt.simulate(paper, K * paper.dT), tsr_rt.simulate(rec, K * rec.dT)
        for k in range(K):  # interleaved, each on the reference's own states
            ua = a.sample(k * 0.1, 0.1, ref_a.sigma[k], ref_a.omega[k])
            ub = b.sample(k * 0.1, 0.1, ref_b.sigma[k], ref_b.omega[k])
            assert np.abs(ua - ref_a.u[k]).max() <= 1e-12 and np.abs(ub - ref_b.u[k]).max() <= 1e-12, k
    finally:
        a.close()
        b.close()


def test_a_sample_without_navigation_is_flown_on_the_prediction_as_in_the_controller(paper_fmu, unzipped) -> None:
    """valid = false over samples 10-13: the FMU's controls and statuses are those of
    tsr_rt.Controller.step_predicted on the same samples (status 6), and measured samples
    come back with status 0."""
    s = tsr_rt.Scenario.paper()
    inst = Instance(paper_fmu, unzipped)
    ctrl = tsr_rt.Controller(s)
    plant = make_plant(s, 20)
    try:
        inst.init()
        sigma, omega = np.zeros(3), np.array([0.02, -0.01, 0.03])
        for k in range(30):
            outage = 10 <= k < 14
            inst.slave.setBoolean(inst.vr("valid"), [not outage])
            u = inst.sample(k * s.dT, s.dT, sigma, omega)
            u_ref, info = ctrl.step_predicted() if outage else ctrl.step(sigma, omega)
            assert inst.status() == info.status == (6 if outage else 0), k
            assert np.array_equal(u, u_ref), k
            sigma, omega = plant.advance(sigma, omega, u, None)
    finally:
        inst.close()


def test_a_new_tension_moves_the_equilibrium_as_in_the_controller(paper_fmu, unzipped) -> None:
    """The tension input at each sample, turned at t = 2 s: the FMU's controls and
    sigma_eq_in_use are tsr_rt.Controller's given the same tension each step."""
    s = tsr_rt.Scenario.paper()
    inst = Instance(paper_fmu, unzipped)
    ctrl = tsr_rt.Controller(s)
    plant = make_plant(s, 20)
    try:
        inst.init()
        sigma, omega = np.zeros(3), np.zeros(3)
        for k in range(60):
            T = np.array([0.0, 75.0, 0.0]) if k < 20 else np.array([8.0, 74.0, -6.0])
            inst.slave.setReal(inst.vr("tension[1]", "tension[2]", "tension[3]"), list(T))
            u = inst.sample(k * s.dT, s.dT, sigma, omega)
            u_ref, _ = ctrl.step(sigma, omega, tension=T)
            eq = inst.slave.getReal(inst.vr("sigma_eq_in_use[1]", "sigma_eq_in_use[2]", "sigma_eq_in_use[3]"))
            assert np.abs(u - u_ref).max() <= 1e-12 and np.abs(np.array(eq) - ctrl.sigma_eq).max() <= 1e-12, k
            sigma, omega = plant.advance(sigma, omega, u, None)
        assert np.abs(ctrl.sigma_eq - s.equilibrium_mrp()).max() > 1e-2  # the equilibrium did move
    finally:
        inst.close()


# --- bad use: fmi2Error with a logged message, never a crash ---------------------------------

@pytest.fixture()
def inst(paper_fmu, unzipped):
    i = Instance(paper_fmu, unzipped)
    yield i
    i.close()


def test_a_parameter_out_of_range_is_refused_at_initialisation(inst) -> None:
    inst.slave.setupExperiment(startTime=0.0)
    inst.slave.enterInitializationMode()
    inst.set("l0", -1.0)
    refused(inst.slave.exitInitializationMode, inst.log, "l0")


def test_a_set_the_validator_refuses_is_refused_with_its_message(inst) -> None:
    inst.slave.setupExperiment(startTime=0.0)
    inst.slave.enterInitializationMode()
    inst.set("dT", 5.0)  # a sample time that cannot resolve the swing (numerical envelope)
    kind, expected = _core.validate(to_params(tsr_rt.Scenario.paper(), dT=5.0), check_equilibrium=True)
    assert kind == _core.Refusal.NUMERICAL and expected
    refused(inst.slave.exitInitializationMode, inst.log, expected)


def test_do_step_before_initialisation_is_refused(inst) -> None:
    refused(lambda: inst.slave.doStep(0.0, 0.1), inst.log, "before initialisation")


def test_another_step_size_is_refused_not_resampled(inst) -> None:
    inst.init()
    refused(lambda: inst.slave.doStep(0.0, 0.2), inst.log, "dT = 0.1")


def test_a_non_finite_input_is_refused_and_says_how_to_mark_a_missing_sample(inst) -> None:
    inst.init()
    refused(lambda: inst.slave.setReal(inst.vr("sigma[2]"), [math.nan]), inst.log, "sigma[2]", "valid = false")


def test_a_parameter_after_initialisation_and_an_output_cannot_be_set(paper_fmu, unzipped) -> None:
    for name, needle in (("N", "fixed"), ("u[1]", "output")):
        inst = Instance(paper_fmu, unzipped)
        try:
            inst.init()
            refused(lambda: inst.set(name, 3), inst.log, name, needle)
        finally:
            inst.close()


def test_after_an_error_only_reset_brings_it_back_and_then_it_runs_as_new(inst) -> None:
    inst.init()
    refused(lambda: inst.slave.doStep(0.0, 0.3), inst.log, "communication step")
    refused(lambda: inst.slave.doStep(0.0, 0.1), inst.log, "error state", "fmi2Reset")
    inst.slave.reset()
    inst.init()
    ref = tsr_rt.simulate(tsr_rt.Scenario.paper(), 1.0)
    for k in range(10):
        assert np.abs(inst.sample(k * 0.1, 0.1, ref.sigma[k], ref.omega[k]) - ref.u[k]).max() <= 1e-12


def test_an_unknown_value_reference_and_a_wrong_type_are_refused(paper_fmu, unzipped) -> None:
    for call, needle in ((lambda i: i.slave.getReal([12345]), "12345"),
                         (lambda i: i.slave.getReal(i.vr("N")), "Integer")):
        inst = Instance(paper_fmu, unzipped)
        try:
            refused(lambda: call(inst), inst.log, needle)
        finally:
            inst.close()


def test_another_guid_or_missing_start_values_fail_instantiation_with_a_message(paper_fmu, unzipped) -> None:
    log = Logged()
    slave = FMU2Slave(guid="{not-this-one}", unzipDirectory=unzipped, modelIdentifier="tsr_rt", instanceName="x")
    with pytest.raises(Exception, match="instantiate"):
        slave.instantiate(callbacks=log.cb, loggingOn=False)
    assert any("GUID {not-this-one}" in m for m in log.errors()), log.messages
    folder = extract(str(paper_fmu))
    try:
        (Path(folder) / "resources" / "start_values.txt").unlink()
        slave = FMU2Slave(guid=read_model_description(str(paper_fmu)).guid, unzipDirectory=folder,
                          modelIdentifier="tsr_rt", instanceName="x")
        with pytest.raises(Exception, match="instantiate"):
            slave.instantiate(callbacks=log.cb, loggingOn=False)
        assert any("start_values.txt" in m for m in log.errors()), log.messages
    finally:
        shutil.rmtree(folder, ignore_errors=True)


# --- the command and the example -------------------------------------------------------------

def test_the_build_command_writes_a_valid_fmu_and_refuses_a_missing_scenario(tmp_path) -> None:
    out = tmp_path / "r.fmu"
    res = subprocess.run([sys.executable, "-m", "tsr_rt.fmu", "build", "--scenario", "recommended", "--out",
                          str(out)], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert validate_fmu(str(out)) == []
    md = read_model_description(str(out))
    assert next(v for v in md.modelVariables if v.name == "N").start == "10"
    res = subprocess.run([sys.executable, "-m", "tsr_rt.fmu", "build", "--scenario", str(tmp_path / "none.toml")],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode != 0 and "none.toml" in res.stderr


def test_the_example_runs_and_prints_the_settling_time(tmp_path) -> None:
    res = subprocess.run([sys.executable, str(REPO / "examples" / "fmu" / "closed_loop.py"), "--duration", "130"],
                         capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert res.returncode == 0, res.stderr
    assert "fmpy.validate_fmu: 0 problem(s)" in res.stdout
    assert "settled (|x| < 1e-2 for good) at 125.7 s" in res.stdout and "= 0\n" in res.stdout
