"""``python -m bench targets``: the flight targets counted (docs/flight-targets.md).

For the x86-64 host and each target of cmake/toolchains/: the controller built as docs/flight-targets.md
says, the processor-in-the-loop programs of targets/scenarios.py run under qemu with the
marks plugin (targets/qemu_insn), and per N the instructions per feedback, prepare and step
(median, p99, max over the samples), the static stack bound of tsr_rt_create_in,
tsr_rt_feedback and tsr_rt_prepare (targets/stack.py), the bare-metal stack high-water mark,
the controller's .text/.rodata/.data/.bss in the image and tsr_rt_memsize. On the host,
callgrind's instruction count of the same program (when valgrind is installed) checks the
counting method. Instruction counts are machine-independent: they say nothing of cycles,
caches, wait states or FPU latency."""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any, Callable

import numpy as np

from targets import build, counts, image, stack
from targets.scenarios import pil_scenarios
from targets.toolchain import HOST, TARGETS, Target

from . import report

ROOTS = stack.ROOTS
COUNTED = {"paper": 2, "paper_N10": 10, "paper_N50": 50}


def _callgrind_per_call(exe: Path, samples: int, work: Path) -> dict[str, float] | None:
    """Mean instructions per tsr_rt_feedback and tsr_rt_prepare call by callgrind (inclusive)."""
    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        return None
    out = work / "callgrind.out"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe)],
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(out)],
                          stdout=subprocess.PIPE, text=True, check=True).stdout
    per = {}
    for fn in ("tsr_rt_feedback", "tsr_rt_prepare"):
        m = re.search(r"^\s*([\d,]+)\s.*\b" + fn + r"\b", text, re.M)
        if m:
            per[fn] = int(m.group(1).replace(",", "")) / samples
    return per


def run_target(target: Target, work: Path, plugin: Path, log: Callable[[str], None],
               real: str = "double") -> dict[str, Any]:
    """target's counts with the controller in ``real`` (TSR_RT_REAL: double or float)."""
    log(f"targets: {target.name} ({real}): build")
    prefix = build.install_library(target, work, "-DTSR_RT_BUILD_SIM=OFF", f"-DTSR_RT_REAL={real}")
    scen = pil_scenarios()
    exes = build.build_programs(target, prefix, work, {k: scen[k] for k in COUNTED})
    res: dict[str, Any] = {"target": target.name, "cpu": target.cpu, "real": real, "per_N": [],
                           "soft_double": image.soft_double_calls(target, prefix / "lib" / "libtsr_rt.a")}
    for name, N in COUNTED.items():
        log(f"targets: {target.name}: N = {N} ({scen[name][1]} samples)")
        c = counts.count(target, exes[name], plugin, work / f"{name}.log")
        funcs = stack.parse_disassembly(stack.disassemble(target.tool("objdump"), exes[name]),
                                        stack.arch_of(target.triple))
        bounds = {r: stack.bound(funcs, r) for r in ROOTS}
        row = {"N": N, "samples": int(len(c.step)), "nonzero_status": int((c.pil.status != 0).sum()),
               "feedback": counts.summary(c.feedback), "prepare": counts.summary(c.prepare),
               "step": counts.summary(c.step), "memsize": c.pil.memsize, "stack_painted": c.pil.stack,
               "qp_iterations": counts.summary(c.pil.qp_iterations),
               # feedback instructions = a + b x QP iterations, least squares: b is one
               # iteration's cost, a the rest of a feedback.
               "feedback_fit": [float(v) for v in np.polyfit(c.pil.qp_iterations, c.feedback, 1)[::-1]],
               "stack_bound": {r: b.bytes for r, b in bounds.items()},
               "stack_not_covered": sorted({x for b in bounds.values() for x in b.indirect + b.dynamic + b.recursion}),
               "stack_external": sorted({x for b in bounds.values() for x in b.external}),
               "sizes": image.library_sizes(exes[name].parent / f"pil_{name}.map"),
               "forbidden_symbols": image.forbidden_symbols(target, exes[name])}
        if target.host and N == 2:
            cg = _callgrind_per_call(exes[name], len(c.step), work)
            if cg:
                row["callgrind_mean"] = cg
                row["qemu_mean"] = {"tsr_rt_feedback": float(np.mean(c.feedback)),
                                    "tsr_rt_prepare": float(np.mean(c.prepare))}
        res["per_N"].append(row)
    return res


def run_targets(names: list[str] | None, log: Callable[[str], None], reals: tuple[str, ...] = ("double",)
                ) -> dict[str, Any]:
    """Every target of names (all when None), the host first, in each precision of reals."""
    chosen = [HOST] + [TARGETS[n] for n in (names or sorted(TARGETS))]
    with tempfile.TemporaryDirectory(prefix="tsr_rt_targets_") as tmp:
        work = Path(tmp)
        plugin = counts.build_plugin(work / "plugin")
        return {"targets": [run_target(t, work / f"{t.name}_{r}", plugin, log, r) for t in chosen for r in reals]}


def _k(v: int) -> str:
    return f"{v / 1000:.1f}k"


def targets_markdown(res: dict[str, Any]) -> str:
    rows = []
    for t in res["targets"]:
        for r in t["per_N"]:
            sb = r["stack_bound"]
            s = r["sizes"]
            rows.append([t["target"], t.get("real", "double"), r["N"], r["samples"], " / ".join(_k(v) for v in r["feedback"]),
                         " / ".join(_k(v) for v in r["prepare"]), " / ".join(_k(v) for v in r["step"]),
                         f"{r['step'][2] / r['step'][0]:.2f}",
                         f"{sb['tsr_rt_create_in']} / {sb['tsr_rt_feedback']} / {sb['tsr_rt_prepare']}",
                         r["stack_painted"] or "-", f"{s['text']} / {s['rodata']} / {s['data']} / {s['bss']}",
                         r["memsize"], r["nonzero_status"]])
    parts = [report.md_table(["target", "real", "N", "samples", "feedback insns med / p99 / max",
                              "prepare med / p99 / max", "step med / p99 / max", "max / med",
                              "stack bound B: create_in / feedback / prepare", "stack painted B",
                              "tsr_rt .text / .rodata / .data / .bss B", "memsize B", "nonzero status"], rows)]
    notes = []
    for t in res["targets"]:
        r = t["per_N"][0]
        if r.get("callgrind_mean"):
            cg, q = r["callgrind_mean"], r["qemu_mean"]
            notes.append(f"- {t['target']}, N = 2: mean instructions per call, callgrind vs the qemu plugin: "
                         f"feedback {cg['tsr_rt_feedback']:.0f} vs {q['tsr_rt_feedback']:.0f}, "
                         f"prepare {cg['tsr_rt_prepare']:.0f} vs {q['tsr_rt_prepare']:.0f}")
        for r in t["per_N"]:
            a, b = r["feedback_fit"]
            notes.append(f"- {t['target']}, N = {r['N']}: QP iterations per feedback (median / p99 / max) "
                         f"{' / '.join(str(v) for v in r['qp_iterations'])}; feedback = {a / 1000:.1f}k + "
                         f"{b / 1000:.1f}k per QP iteration (least squares)")
        if "soft_double" in t:
            sd = t["soft_double"]
            refs = "; ".join(f"{member}: {', '.join(names)}" for member, names in sd.items()) or "none"
            notes.append(f"- {t['target']} ({t['real']}): soft-double calls libtsr_rt.a references: {refs}")
        bad = sorted({x for r in t["per_N"] for x in r["forbidden_symbols"]})
        notes.append(f"- {t['target']}: heap/exception/RTTI symbols in the image: {', '.join(bad) or 'none'}; "
                     f"stack paths not covered by the bound: "
                     f"{', '.join(sorted({x for r in t['per_N'] for x in r['stack_not_covered']})) or 'none'}")
    return parts[0] + "\n\n" + "\n".join(notes)
