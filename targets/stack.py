"""A static bound on the stack of a call path, from the linked image's disassembly.

Each function's frame is the sum of every stack decrement in its body (push, vpush, stp/str
with pre-decrement, sub sp by an immediate; on x86-64 pushes, sub rsp and the return address
of each call), an upper bound whatever path the function takes, since a decrement that runs
twice without its restore cannot balance. The call graph comes from the direct calls and the
tail calls (a branch to another function's entry, counted as a call: again an upper bound).
The bound of a root is its frame plus the largest bound of its callees. What the method
cannot bound is reported, never guessed: recursion (a cycle), a dynamic frame (sp moved by a
register: alloca or a variable-length array), an indirect call (a function pointer), and a
call out of the image (a shared library's function on the Linux targets)."""

from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

_FUNC = re.compile(r"^([0-9a-f]+) <(.+)>:$")
_INSN = re.compile(r"^\s+([0-9a-f]+):\s+(\S+)\s*(.*)$")
_TARGET = re.compile(r"^(?:0x)?([0-9a-f]+) <([^>+]+)(\+0x[0-9a-f]+)?>")


def _reg_count(text: str) -> int:
    """Registers in an ARM register list "{r4, r5, lr}" or "{d8-d15}"."""
    inner = text[text.find("{") + 1:text.find("}")]
    n = 0
    for part in inner.split(","):
        part = part.strip()
        m = re.match(r"^([a-z]+)(\d+)-[a-z]+(\d+)$", part)
        n += int(m.group(3)) - int(m.group(2)) + 1 if m else (1 if part else 0)
    return n


def _imm(text: str) -> int | None:
    m = re.search(r"#(-?(?:0x[0-9a-f]+|\d+))(?:,\s*lsl\s*#(\d+))?", text)
    if not m:
        return None
    v = int(m.group(1), 0)
    return v << int(m.group(2)) if m.group(2) else v


@dataclass
class Function:
    name: str
    frame: int = 0
    calls: set = field(default_factory=set)
    dynamic: bool = False
    indirect: bool = False


def _decrement(arch: str, op: str, args: str, consts: dict) -> tuple[int, bool]:
    """Bytes the instruction takes from the stack, and whether it moves sp by a register
    whose value is unknown. consts (in/out): registers last set to an immediate in this
    function (a large frame is "mov x12, #4672; sub sp, sp, x12")."""
    a = args.replace(" ", "")
    m = re.match(r"^(mov|movw|mov\.w)$", op) and re.match(r"^([a-z]+\d+),#(0x[0-9a-f]+|\d+)$", a)
    if m:
        consts[m.group(1)] = int(m.group(2), 0)
        return 0, False
    m = re.match(r"^sp,sp,([a-z]+\d+)$", a)
    if op.startswith("sub") and m:
        return (consts[m.group(1)], False) if m.group(1) in consts else (0, True)
    if arch == "arm":
        if op.startswith("push") or (op.startswith("stmdb") and a.startswith("sp!")):
            return 4 * _reg_count(args), False
        if op.startswith("vpush"):
            return (8 if "d" in args[args.find("{") + 1:args.find("{") + 3] else 4) * _reg_count(args), False
        if re.match(r"^(str|strd|vstr|vstmdb)", op) and "[sp,#-" in a and a.endswith("]!"):
            v = _imm(args)
            return (abs(v) if v is not None else 0), False
        if re.match(r"^sub(s|w|\.w)?", op) and (a.startswith("sp,sp,") or a.startswith("sp,#")):
            v = _imm(args)
            return (v, False) if v is not None else (0, True)
        if op.startswith("add") and a.startswith("sp,") and "#-" in a:
            return abs(_imm(args) or 0), False
        return 0, False
    if arch == "aarch64":
        if re.match(r"^(stp|str|stur)", op) and "[sp,#-" in a and a.endswith("]!"):
            return abs(_imm(args) or 0), False
        if op == "sub" and a.startswith("sp,sp,"):
            v = _imm(args)
            return (v, False) if v is not None else (0, True)
        return 0, False
    # x86-64 (AT&T)
    if op.startswith("push"):
        return 8, False
    if op.startswith("sub") and a.endswith(",%rsp"):
        v = re.match(r"^\$(0x[0-9a-f]+|\d+),", a)
        if not v:
            return 0, True
        n = int(v.group(1), 0)
        return (n if n < 1 << 63 else 0), False  # a negative immediate gives the stack back
    return 0, False


def _call_kind(arch: str, op: str, args: str) -> str | None:
    """'call', 'tail' (a branch that may leave the function), 'indirect' or None."""
    if arch == "arm":
        if op in ("bl", "blx"):
            return "indirect" if re.match(r"^r\d+|^ip|^lr", args) else "call"
        if re.match(r"^b(\.w|\.n)?$", op):
            return "tail"
        if op.startswith("bx") and not args.startswith("lr"):
            return "indirect"
        return None
    if arch == "aarch64":
        if op == "bl":
            return "call"
        if op in ("blr", "br"):
            return "indirect"
        if op == "b":
            return "tail"
        return None
    if op.startswith("call"):
        return "indirect" if "*" in args else "call"
    if op.startswith("jmp"):
        return "indirect" if "*" in args else "tail"
    return None


# The C API's entries of a flight task: what the stack bound and the heap check start from.
ROOTS = ("tsr_rt_create_in", "tsr_rt_feedback", "tsr_rt_prepare")


def parse_disassembly(text: str, arch: str) -> dict[str, Function]:
    """Every function of objdump -d output (arch: 'arm', 'aarch64' or 'x86_64')."""
    funcs: dict[str, Function] = {}
    starts: dict[int, str] = {}
    cur = None
    branches = []  # (function, target address, target name, kind)
    for line in text.splitlines():
        m = _FUNC.match(line)
        if m:
            consts: dict = {}
            cur = Function(m.group(2))
            funcs[cur.name] = cur
            starts[int(m.group(1), 16)] = cur.name
            continue
        m = _INSN.match(line)
        if not m or cur is None:
            continue
        op, args = m.group(2), m.group(3).split(";")[0].split("//")[0].strip()
        take, dyn = _decrement(arch, op, args, consts)
        cur.frame += take
        cur.dynamic |= dyn
        kind = _call_kind(arch, op, args)
        if kind == "indirect":
            cur.indirect = True
        elif kind is not None:
            t = _TARGET.match(args)
            if t:
                branches.append((cur, int(t.group(1), 16), t.group(2), kind, t.group(3)))
    for f, addr, name, kind, offset in branches:
        if kind == "tail" and (offset or name == f.name):
            continue  # a branch inside a function
        callee = starts.get(addr, name)
        if callee != f.name or kind == "call":
            f.calls.add(callee)
    if arch == "x86_64":  # each call pushes its return address
        for f in funcs.values():
            if f.calls:
                f.frame += 8
    return funcs


@dataclass
class Bound:
    """bytes: the bound of the root's path (None where it has none: recursion); recursion,
    dynamic, indirect, external: the functions on its paths that the bound does not cover."""

    root: str
    bytes: int | None
    recursion: list = field(default_factory=list)
    dynamic: list = field(default_factory=list)
    indirect: list = field(default_factory=list)
    external: list = field(default_factory=list)


def bound(funcs: dict[str, Function], root: str) -> Bound:
    """The stack bound of root's call tree in funcs (parse_disassembly)."""
    out = Bound(root, None)
    memo: dict[str, int] = {}
    on_path: list[str] = []

    def visit(name: str) -> int:
        if name in memo:
            return memo[name]
        f = funcs.get(name)
        if f is None or name.endswith("@plt"):  # a shared library's function
            if name not in out.external:
                out.external.append(name)
            return 0
        if name in on_path:
            out.recursion.append(" -> ".join(on_path[on_path.index(name):] + [name]))
            return 0
        on_path.append(name)
        if f.dynamic and name not in out.dynamic:
            out.dynamic.append(name)
        if f.indirect and name not in out.indirect:
            out.indirect.append(name)
        deepest = max((visit(c) for c in sorted(f.calls)), default=0)
        on_path.pop()
        memo[name] = f.frame + deepest
        return memo[name]

    total = visit(root)
    out.bytes = None if out.recursion else total
    return out


def disassemble(objdump: str, exe: Path) -> str:
    res = subprocess.run([objdump, "-d", "--no-show-raw-insn", str(exe)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, check=True)
    return res.stdout


def arch_of(triple: str) -> str:
    return "aarch64" if triple.startswith("aarch64") else "arm" if triple.startswith("arm") else "x86_64"
