"""The four flight targets: their toolchain files, the Debian packages that bring their
compilers and emulator, and the command that runs a program on each."""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Target:
    """name: the toolchain file's stem (cmake/toolchains/<name>.cmake); triple: the binutils
    prefix; linux: runs under qemu-user (else bare metal, qemu-system-arm -M machine);
    sysroot: qemu-user's -L; machine: the qemu board."""

    name: str
    triple: str
    linux: bool
    sysroot: str = ""
    machine: str = ""
    cpu: str = ""

    @property
    def toolchain_file(self) -> Path | None:
        return None if self.host else REPO / "cmake" / "toolchains" / f"{self.name}.cmake"

    def tool(self, name: str) -> str:
        """A binutils program of this target (objdump, nm, size)."""
        return f"{self.triple}-{name}" if self.triple else name

    @property
    def host(self) -> bool:
        """The x86-64 build machine itself: the reference the targets are compared with."""
        return self.toolchain is None

    toolchain: str | None = ""

    def command(self, exe: Path, plugin: str | None = None, log: Path | None = None) -> list[str]:
        """The command that runs exe on the emulated target. plugin: a TCG plugin's -plugin
        argument, its output to log (the host itself runs under qemu-x86_64 for that)."""
        counted = ["-plugin", plugin, "-d", "plugin", "-D", str(log)] if plugin else []
        if self.linux:
            if self.host:
                return (["qemu-x86_64", *counted] if plugin else []) + [str(exe)]
            qemu = "qemu-aarch64" if self.triple.startswith("aarch64") else "qemu-arm"
            return [qemu, "-L", self.sysroot, *counted, str(exe)]
        return ["qemu-system-arm", "-M", self.machine, "-nographic", "-monitor", "none", "-serial", "none",
                "-semihosting-config", "enable=on,target=native", "-kernel", str(exe), *counted]


# The build machine (hosted build, no toolchain file): the reference of every comparison.
HOST = Target("x86_64-host", "", True, cpu="x86-64", toolchain=None)

TARGETS: dict[str, Target] = {t.name: t for t in (
    Target("aarch64-linux-gnu", "aarch64-linux-gnu", True, sysroot="/usr/aarch64-linux-gnu", cpu="Cortex-A53"),
    Target("arm-linux-gnueabihf", "arm-linux-gnueabihf", True, sysroot="/usr/arm-linux-gnueabihf", cpu="Cortex-A9"),
    Target("cortex-m7", "arm-none-eabi", False, machine="mps2-an500", cpu="Cortex-M7 (FPv5-D16)"),
    Target("cortex-m4f", "arm-none-eabi", False, machine="mps2-an386", cpu="Cortex-M4F (FPv4-SP)"),
)}

# What the campaign tier's command installs (docs/flight-targets.md): the cross compilers,
# newlib and its libstdc++, and qemu for both user and system emulation.
APT_PACKAGES = ("g++-aarch64-linux-gnu", "g++-arm-linux-gnueabihf", "gcc-arm-none-eabi", "libnewlib-arm-none-eabi",
                "libstdc++-arm-none-eabi-newlib", "qemu-user", "qemu-system-arm")


def missing_tools(target: Target) -> list[str]:
    """The programs target needs that are not on PATH."""
    needed = [target.tool("gcc"), target.tool("g++"), target.tool("objdump"), target.tool("nm")]
    needed.append(target.command(Path("x"), plugin="p", log=Path("l"))[0])
    return [t for t in needed if shutil.which(t) is None]
