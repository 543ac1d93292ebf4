"""Build the controller and the processor-in-the-loop programs for a target, run them, and
read what they print (targets/pil/pil.c)."""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .toolchain import REPO, Target


def _cmake() -> str:
    sibling = Path(sys.executable).with_name("cmake")
    return str(sibling) if sibling.is_file() else (shutil.which("cmake") or "cmake")


def _run(cmd: list, timeout: float, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          timeout=timeout, check=False, **kw)


class BuildError(RuntimeError):
    """A configure, build or install step failed; the message holds the tail of its log."""


def _checked(cmd: list, timeout: float, what: str) -> str:
    res = _run(cmd, timeout)
    if res.returncode != 0:
        raise BuildError(f"{what} failed:\n" + "\n".join(res.stdout.splitlines()[-60:]))
    return res.stdout


def _c_literal(kind: str, v) -> str:
    if kind == "real":
        v = float(v)
        if np.isposinf(v):
            return "INFINITY"
        return float.hex(v)  # exact: the target reads the same double the host holds
    return str(int(v))


def scenario_header(scenario, samples: int) -> str:
    """C source of pil_scenario(p): every schema field of scenario (a tsr_rt.Scenario, its
    equilibrium computed where it has none), exactly, and PIL_SAMPLES = samples."""
    from tsr_rt.core_params import to_params
    from tsr_rt.schema import PARAMS

    params = to_params(scenario)
    lines = ["/* Written by targets/build.py from a tsr_rt.Scenario. */", "#include <math.h>",
             f"#define PIL_SAMPLES {int(samples)}", "static void pil_scenario(tsr_rt_params* p) {"]
    for spec in PARAMS:
        value = np.asarray(getattr(params, spec.name), dtype=float)
        if value.ndim == 0:
            lines.append(f"  p->{spec.name} = {_c_literal(spec.kind, value)};")
        else:
            for i, v in enumerate(value.reshape(-1)):  # row-major, as tsr_rt_params
                lines.append(f"  p->{spec.name}[{i}] = {_c_literal(spec.kind, v)};")
    lines += ["}", ""]
    return "\n".join(lines)


def _toolchain(target: Target) -> list[str]:
    return [] if target.host else [f"-DCMAKE_TOOLCHAIN_FILE={target.toolchain_file}"]


def install_library(target: Target, work: Path, *defs: str, jobs: int = 2) -> Path:
    """Configure, build and install tsr_rt for target with its toolchain file, as docs/flight-targets.md
    says (defs: more -D options); returns the install prefix."""
    build, prefix = work / "lib", work / "prefix"
    purelib = sysconfig.get_paths()["purelib"]  # the cmeel-eigen wheel's Eigen
    _checked([_cmake(), "-S", REPO, "-B", build, *_toolchain(target),
              "-DCMAKE_BUILD_TYPE=Release", "-DTSR_RT_WERROR=ON", f"-DCMAKE_PREFIX_PATH={purelib}", *defs], 300,
             f"configure of tsr_rt for {target.name}")
    _checked([_cmake(), "--build", build, "--parallel", str(jobs)], 1800, f"build of tsr_rt for {target.name}")
    _checked([_cmake(), "--install", build, "--prefix", prefix], 300, f"install of tsr_rt for {target.name}")
    return prefix


def build_programs(target: Target, prefix: Path, work: Path, scenarios: dict, jobs: int = 2) -> dict[str, Path]:
    """The PIL program of each scenario (name -> (tsr_rt.Scenario, samples)), linked against
    the installed prefix; returns name -> executable."""
    headers = work / "scenarios"
    if headers.exists():
        shutil.rmtree(headers)
    headers.mkdir(parents=True)
    for name, (scenario, samples) in scenarios.items():
        (headers / f"pil_{name}.h").write_text(scenario_header(scenario, samples))
    build = work / "pil"
    if build.exists():
        shutil.rmtree(build)
    _checked([_cmake(), "-S", REPO / "targets", "-B", build, *_toolchain(target),
              "-DCMAKE_BUILD_TYPE=Release", f"-DCMAKE_PREFIX_PATH={prefix}", f"-DPIL_SCENARIOS={headers}"], 300,
             f"configure of the PIL programs for {target.name}")
    _checked([_cmake(), "--build", build, "--parallel", str(jobs)], 900, f"build of the PIL programs for {target.name}")
    return {name: build / f"pil_{name}" for name in scenarios}


@dataclass
class PilRun:
    """What a PIL program printed: per sample the status, the QP iterations, the control u
    [dl m, tau N m] and the error state x the controller used; the instance's memsize and the
    stack high-water mark [bytes] (0 where not measured)."""

    status: np.ndarray
    qp_iterations: np.ndarray
    u: np.ndarray
    x: np.ndarray
    memsize: int
    stack: int


def _double(h: str) -> float:
    return float(np.frombuffer(int(h, 16).to_bytes(8, "little"), dtype="<f8")[0])


def parse(text: str) -> PilRun:
    """The output of targets/pil/pil.c; raises ValueError if it is incomplete or refused."""
    status, iters, u, x, counts = [], [], [], [], {}
    lines = text.splitlines()
    if "done" not in lines:
        raise ValueError("PIL program did not finish:\n" + "\n".join(lines[-20:]))
    for line in lines:
        f = line.split()
        if not f:
            continue
        if f[0] == "s" and len(f) == 14:
            status.append(int(f[2], 16))
            iters.append(int(f[3], 16))
            vals = [_double(h) for h in f[4:]]
            u.append(vals[:4])
            x.append(vals[4:])
        elif f[0] in ("memsize", "stack") and len(f) == 2:
            counts[f[0]] = int(f[1], 16)
    return PilRun(np.array(status), np.array(iters), np.array(u), np.array(x), counts["memsize"], counts["stack"])


def run(target: Target, exe: Path, plugin: str | None = None, log: Path | None = None,
        timeout: float = 1800) -> str:
    """What exe prints on the emulated target (semihosting writes to stderr, so both are
    taken); with plugin, the plugin's output goes to log."""
    res = subprocess.run(target.command(exe, plugin, log), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         timeout=timeout, check=False, stdin=subprocess.DEVNULL)
    if res.returncode != 0:
        raise RuntimeError(f"{exe.name} on {target.name} exited {res.returncode}:\n{res.stdout[-2000:]}\n{res.stderr[-2000:]}")
    return res.stdout + res.stderr


def settling_and_final_dl(pil: PilRun, dT: float) -> tuple[float, float]:
    """The closed loop's settling time [s] and final dl [m], by tsr_rt.metrics, with sample k
    at t = k dT as tsr_rt.simulate records it."""
    from tsr_rt import metrics

    t = np.arange(len(pil.status)) * dT
    return metrics.settling_time(t, metrics.x_norm(pil.x[:, :3], pil.x[:, 3:])), metrics.final_dl(pil.u)
