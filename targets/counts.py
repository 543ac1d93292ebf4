"""Instructions per feedback, prepare and step on an emulated target: the PIL program run
under qemu with the marks plugin (qemu_insn/insn_marks.c), which prints the executed
instruction count at each tsr_rt_pil_mark() call."""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .build import PilRun, parse, run
from .toolchain import REPO, Target

PLUGIN_SOURCE = REPO / "targets" / "qemu_insn" / "insn_marks.c"


def build_plugin(out_dir: Path) -> Path:
    """The marks plugin, built for this host's qemu with the host's C compiler."""
    out_dir.mkdir(parents=True, exist_ok=True)
    lib = out_dir / "libinsn_marks.so"
    res = subprocess.run(["cc", "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(lib),
                          str(PLUGIN_SOURCE)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, check=False)
    if res.returncode != 0:
        raise RuntimeError(f"building the qemu plugin failed:\n{res.stdout}")
    return lib


@dataclass
class Counts:
    """Instructions per sample [count] of tsr_rt_feedback, tsr_rt_prepare and both (the
    step), with what a mark itself adds taken out; the PIL run itself."""

    feedback: np.ndarray
    prepare: np.ndarray
    step: np.ndarray
    pil: PilRun


def marks_to_counts(marks: list[int], samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """pil.c's marks: two in a row, then three per sample (before feedback, between, after
    prepare). Returns (feedback, prepare, step) per sample."""
    m = np.asarray(marks, dtype=np.int64)
    if len(m) != 2 + 3 * samples:
        raise ValueError(f"{len(m)} marks for {samples} samples (expected {2 + 3 * samples})")
    overhead = m[1] - m[0]
    s = m[2:].reshape(samples, 3)
    feedback = s[:, 1] - s[:, 0] - overhead
    prepare = s[:, 2] - s[:, 1] - overhead
    return feedback, prepare, feedback + prepare


def count(target: Target, exe: Path, plugin: Path, log: Path) -> Counts:
    """exe (a PIL program) run on target under the marks plugin."""
    if log.exists():
        log.unlink()
    pil = parse(run(target, exe, plugin=str(plugin), log=log))
    marks = [int(line.split()[1]) for line in log.read_text().splitlines() if line.startswith("mark ")]
    feedback, prepare, step = marks_to_counts(marks, len(pil.status))
    return Counts(feedback, prepare, step, pil)


def summary(v: np.ndarray) -> tuple[int, int, int]:
    """(median, p99, max) of a count series."""
    return int(np.median(v)), int(np.percentile(v, 99, method="higher")), int(v.max())
