"""The controller FMU in a closed loop, driven through FMPy's low-level FMI 2.0 API against
tsr_rt's C++ plant: the master a Simulink or Modelica model would be, in twenty lines.

    python examples/fmu/closed_loop.py [--scenario paper] [--duration 200] [--fmu tsr_rt.fmu]

Builds the FMU of the scenario (unless --fmu gives one), checks it with fmpy.validate_fmu,
runs the loop and prints the settling time and how far the FMU's controls are from
tsr_rt.Controller's in tsr_rt.simulate. Each sample: set the measured sigma and omega at t,
fmi2DoStep(t, dT), read u, hold it over [t, t + dT] in the plant. Needs fmpy (the test extra).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

import tsr_rt
from tsr_rt import cli_args, metrics, rotations
from tsr_rt.fmu import build_fmu
from tsr_rt.sim.simulate import make_plant


def closed_loop(fmu: str | Path, scenario: tsr_rt.Scenario, duration: float,
                parameters: dict[str, float] | None = None, callbacks: Any = None) -> dict[str, np.ndarray]:
    """Run the FMU against the C++ plant of ``scenario`` from rest, LVLH-aligned, for
    ``duration`` [s]. ``parameters``: FMI parameter values by name, set before
    initialisation (the FMU's own start values otherwise). ``callbacks``: FMPy's
    fmi2CallbackFunctions (its printing logger if None). Returns the arrays per sample: t,
    sigma, omega (true), u, status and sigma_eq (the FMU's sigma_eq_in_use)."""
    md = read_model_description(str(fmu))
    var = {v.name: v for v in md.modelVariables}
    vr = {name: v.valueReference for name, v in var.items()}
    folder = extract(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="tsr_rt")
    try:
        slave.instantiate(callbacks=callbacks, loggingOn=True)
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        setters = {"Real": (slave.setReal, float), "Integer": (slave.setInteger, int),
                   "Boolean": (slave.setBoolean, bool)}
        for name, value in (parameters or {}).items():
            setter, cast = setters[var[name].type]
            setter([vr[name]], [cast(value)])
        slave.exitInitializationMode()
        dT = scenario.dT
        plant = make_plant(scenario, 20)
        inputs = [vr[f"{n}[{i}]"] for n in ("sigma", "omega") for i in (1, 2, 3)]
        outputs = [vr[f"u[{i}]"] for i in (1, 2, 3, 4)] + [vr[f"sigma_eq_in_use[{i}]"] for i in (1, 2, 3)]
        K = int(round(duration / dT))
        rec = {k: np.empty((K, n)) for k, n in (("sigma", 3), ("omega", 3), ("u", 4), ("sigma_eq", 3))}
        status = np.empty(K, dtype=int)
        sigma, omega = np.zeros(3), np.zeros(3)
        for k in range(K):
            slave.setReal(inputs, [*sigma, *omega])
            slave.doStep(currentCommunicationPoint=k * dT, communicationStepSize=dT)
            out = slave.getReal(outputs)
            rec["sigma"][k], rec["omega"][k] = sigma, omega
            rec["u"][k], rec["sigma_eq"][k] = out[:4], out[4:]
            status[k] = slave.getInteger([vr["status"]])[0]
            sigma, omega = plant.advance(sigma, omega, rec["u"][k], None)
        slave.terminate()
    finally:
        slave.freeInstance()
        shutil.rmtree(folder, ignore_errors=True)
    return {"t": np.arange(K) * dT, "status": status, **rec}


def settling_time(run: dict[str, np.ndarray]) -> float:
    """tsr_rt.metrics' settling time of a run of :func:`closed_loop` [s]."""
    x_norm = metrics.x_norm(rotations.relative_rows(run["sigma"], run["sigma_eq"]), run["omega"])
    return metrics.settling_time(run["t"], x_norm)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    cli_args.add_scenario(p)
    cli_args.add_duration(p, 200.0)
    p.add_argument("--fmu", default=None, help="an FMU of the scenario (default: build one)")
    args = p.parse_args()
    scenario = cli_args.scenario(args.scenario)
    with tempfile.TemporaryDirectory() as tmp:
        fmu = Path(args.fmu) if args.fmu else build_fmu(Path(tmp) / "tsr_rt.fmu", scenario)
        problems = validate_fmu(str(fmu))
        print(f"fmpy.validate_fmu: {len(problems)} problem(s)", *problems, sep="\n  ")
        if problems:
            return 1
        run = closed_loop(fmu, scenario, args.duration)
    ref = tsr_rt.simulate(scenario, args.duration)
    print(f"statuses: {sorted(set(run['status'].tolist()))}")
    print(f"max |u_fmu - u_controller| = {np.abs(run['u'] - ref.u).max():.3g}")
    print(f"settled (|x| < 1e-2 for good) at {settling_time(run):.1f} s; tsr_rt.simulate: {ref.settling_time():.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
