"""What a linked flight image holds: the heap, exception and RTTI symbols it must not
reference, and the bytes of each kind that the controller library puts in it."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

from .stack import Function
from .toolchain import Target

# The heap (C and C++, newlib's reentrant forms and its sbrk), exceptions and RTTI.
FORBIDDEN = re.compile(r"^(malloc|free|calloc|realloc|aligned_alloc|posix_memalign|memalign|_malloc_r|_free_r|"
                       r"_calloc_r|_realloc_r|_sbrk|_sbrk_r|sbrk|_Znw.*|_Zna.*|_Zdl.*|_Zda.*|__cxa_.*|_ZTI.*|_ZTS.*|"
                       r"__gxx_personality.*|_Unwind_.*|__aeabi_unwind_cpp_pr.*)(@.*)?$")
# What glibc's own program startup references on the Linux targets, not the library: crt1's
# _start calls abort if __libc_start_main returns, and crtbegin's weak __cxa_finalize runs
# the shared objects' destructors. Neither is reached from the controller (reachable()).
RUNTIME_STARTUP = {"__cxa_finalize", "abort"}


def symbols(target: Target, exe: Path) -> list[tuple[str, str]]:
    """(type, name) of every symbol nm lists for exe, versions stripped."""
    res = subprocess.run([target.tool("nm"), str(exe)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         check=True)
    out = []
    for line in res.stdout.splitlines():
        f = line.split()
        if len(f) >= 2:
            out.append((f[-2], f[-1].split("@")[0]))
    return out


def forbidden_symbols(target: Target, exe: Path) -> list[str]:
    """The forbidden symbols exe defines or references, the C runtime startup's excepted."""
    return sorted({n for _, n in symbols(target, exe) if FORBIDDEN.match(n) and n not in RUNTIME_STARTUP})


# ARM EABI's software double arithmetic and comparisons (run-time ABI for the ARM
# architecture): what a double operation becomes on a core without a double FPU. The
# conversions __aeabi_f2d and __aeabi_d2f are not in it: a float build keeps them at its
# double API.
SOFT_DOUBLE = re.compile(r"^__aeabi_(dadd|dsub|drsub|dmul|ddiv|dneg|dcmp\w+|cdcmp\w+|cdrcmp\w+|i2d|ui2d|l2d|ul2d|"
                         r"d2iz|d2uiz|d2lz|d2ulz)$")


def soft_double_calls(target: Target, library: Path) -> dict[str, list[str]]:
    """Member object of library -> the soft-double functions it references (nm -u), sorted."""
    res = subprocess.run([target.tool("nm"), "-u", "-A", str(library)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, check=True)
    out: dict[str, set[str]] = {}
    for line in res.stdout.splitlines():
        where, _, name = line.rpartition(" ")
        if SOFT_DOUBLE.match(name):
            member = where.split(":")[-2] if where.count(":") >= 2 else where
            out.setdefault(member, set()).add(name)
    return {k: sorted(v) for k, v in sorted(out.items())}


def reachable_forbidden(funcs: dict[str, Function], roots: list[str]) -> list[str]:
    """Functions matching FORBIDDEN (or abort) on a call path from roots, in the image's call graph."""
    seen, todo, bad = set(), list(roots), []
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        base = name.split("@")[0]
        if FORBIDDEN.match(base) or base == "abort":
            bad.append(name)
        f = funcs.get(name)
        if f is not None:
            todo.extend(f.calls)
    return sorted(bad)


_MAP_INPUT = re.compile(r"^\s*(0x[0-9a-f]+)\s+(0x[0-9a-f]+)\s+(\S.*)$")


def library_sizes(map_file: Path, library: str = "libtsr_rt.a") -> dict[str, int]:
    """Bytes of .text, .rodata, .data and .bss that the members of library contribute to the
    image, from the GNU ld map (-Wl,-Map)."""
    sizes = {"text": 0, "rodata": 0, "data": 0, "bss": 0}
    lines = map_file.read_text(errors="replace").splitlines()
    try:
        start = next(i for i, l in enumerate(lines) if l.startswith("Linker script and memory map"))
    except StopIteration:
        return sizes
    section = None
    for line in lines[start:]:
        m = re.match(r"^ (\.[^\s]+|COMMON)(\s+.*)?$", line)
        if m:
            section = m.group(1)
            rest = (m.group(2) or "").strip()
            if not rest:
                continue
            line = " " + rest
        m = _MAP_INPUT.match(line)
        if not m or section is None or library + "(" not in m.group(3):
            continue
        size = int(m.group(2), 16)
        kind = ("text" if section.startswith(".text") else "rodata" if section.startswith(".rodata")
                else "data" if section.startswith(".data") else "bss" if section.startswith((".bss", "COMMON"))
                else None)
        if kind:
            sizes[kind] += size
    return sizes
