"""tsr_rt through its C API, on the generic or a specialised model, as a bench stepper.

``python -m codegen --fixed`` writes a model for one mission (the paper's is committed in
cpp/generated/fixed_paper). To time it beside the generic model in one process, the library
is built twice by CMake (Release, ``-DTSR_RT_MODEL_DIR``), each with ``bench/cpp/c_api_step.c``
as a shared library, and both are driven through ctypes by the same calls, so the only
difference between them is the model. Builds are kept in ``build/bench/c_api/<name>``.
"""

from __future__ import annotations

import ctypes
import subprocess
from pathlib import Path

import numpy as np

from . import report

BUILD = report.ROOT / "build" / "bench" / "c_api"
MODELS = {"generic": report.ROOT / "cpp" / "generated", "fixed_paper": report.ROOT / "cpp" / "generated" / "fixed_paper"}


def build(name: str, log=print) -> Path:
    """The stepper library on model ``name`` (a key of MODELS), built if needed; its path."""
    d = BUILD / name
    cmd = ["cmake", "-S", str(report.ROOT), "-B", str(d), "-DCMAKE_BUILD_TYPE=Release", "-DTSR_RT_BUILD_BENCH=ON",
           "-DCMAKE_POSITION_INDEPENDENT_CODE=ON", "-DTSR_RT_BUILD_FMU=OFF", f"-DTSR_RT_MODEL_DIR={MODELS[name]}"]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    subprocess.run(["cmake", "--build", str(d), "-j2", "--target", "tsr_rt_c_api_step"], check=True,
                   capture_output=True, text=True)
    lib = d / "libtsr_rt_c_api_step.so"
    log(f"  tsr_rt C API on the {name} model: {lib}")
    return lib


class CApiStepper:
    """One controller of the paper scenario at horizon N through the C API of ``lib``; call it
    as a bench/paired.py Step."""

    def __init__(self, lib: Path, N: int) -> None:
        self._lib = so = ctypes.CDLL(str(lib))
        so.bench_create.restype = ctypes.c_void_p
        so.bench_create.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int]
        dp = ctypes.POINTER(ctypes.c_double)
        so.bench_step.argtypes = [ctypes.c_void_p, dp, dp, dp, dp]
        so.bench_step.restype = ctypes.c_int
        so.bench_destroy.argtypes = [ctypes.c_void_p]
        msg = ctypes.create_string_buffer(512)
        self._c = so.bench_create(N, msg, len(msg))
        if not self._c:
            raise RuntimeError(f"{lib}: tsr_rt_create refused N = {N}: {msg.value.decode()}")
        self._sig, self._w = np.zeros(3), np.zeros(3)
        self._u, self._out = np.zeros(4), np.zeros(3)
        self._p = [a.ctypes.data_as(dp) for a in (self._sig, self._w, self._u, self._out)]

    def __call__(self, sigma: np.ndarray, omega: np.ndarray) -> tuple[np.ndarray, float, int]:
        self._sig[:], self._w[:] = sigma, omega
        st = self._lib.bench_step(self._c, *self._p)
        return self._u.copy(), float(self._out[0] + self._out[1]), int(st != 0 or self._out[2] != 0)

    def __del__(self) -> None:
        if getattr(self, "_c", None):
            self._lib.bench_destroy(self._c)
            self._c = None
