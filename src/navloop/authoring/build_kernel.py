"""The FMUs' compiled kernels: `runtime/navloop_<name>_kernel.c` built with the system gcc.

Each kernel is the per-step physics of one FMU in C99 (`KERNELS`: the Aircraft's RK4 step of
seed eq. (17), the guidance's control law (16) and program, the INS mechanisation, the IMU
error model of seed eq. (4), the compensation), equal to the Python physics in
`navloop_models` bit for bit (each C file's head, and navloop_aircraft_kernel.c's for the
rules they share through runtime/navloop_pyfloat.h; `navloop_models.<name>_kernel` loads it).
`navloop build` compiles each once per process, with flags that keep IEEE double arithmetic as
Python does it: no fused multiply-adds (-ffp-contract=off), no value-changing optimisations
(-fno-fast-math), libm calls kept as calls (-fno-builtin); and stores it as
`resources/libnavloop_<name>_kernel.so` in its FMU.  Without a compiler an FMU has no kernel
and runs the Python physics (the build says so in one line).  Nothing is downloaded.
"""
from __future__ import annotations

import functools
import sys
import tempfile
from pathlib import Path

from navloop.authoring.sources import source_root
from navloop.cosim.native import IEEE_CFLAGS, compile_shared_library, require_c_compiler

__all__ = ["compile_kernel", "install_kernel", "KERNEL_CFLAGS", "KERNEL_SOURCE", "kernel_binary", "KernelUnavailable",
           "KERNELS"]

KERNEL_SOURCE = source_root() / "runtime" / "navloop_aircraft_kernel.c"
#: the FP rules of the C file's head (navloop.cosim.native.IEEE_CFLAGS)
KERNEL_CFLAGS = IEEE_CFLAGS
#: FMU name -> (C source, file under resources/)
KERNELS = {"Aircraft": (KERNEL_SOURCE, "libnavloop_aircraft_kernel.so"),
           "PursuitGuidance": (source_root() / "runtime" / "navloop_guidance_kernel.c", "libnavloop_guidance_kernel.so"),
           "StrapdownINS": (source_root() / "runtime" / "navloop_ins_kernel.c", "libnavloop_ins_kernel.so"),
           "IMUErrors": (source_root() / "runtime" / "navloop_imu_errors_kernel.c", "libnavloop_imu_errors_kernel.so"),
           "Compensator": (source_root() / "runtime" / "navloop_compensator_kernel.c",
                           "libnavloop_compensator_kernel.so")}


class KernelUnavailable(Exception):
    """The kernel cannot be compiled here (the message says why, in one line)."""


def compile_kernel(target: Path, source: Path = KERNEL_SOURCE) -> Path:
    """Compile `source` into the shared library `target`; KernelUnavailable if it cannot.

    Parameters
    ----------
    target : pathlib.Path
        The shared library to write.
    source : pathlib.Path
        The C source (`KERNEL_SOURCE`).

    Returns
    -------
    pathlib.Path
        `target` (the same source gives the same bytes).

    Raises
    ------
    KernelUnavailable
        Not Linux, no C compiler, no source, or a compile error (its first line).
    """
    if not sys.platform.startswith("linux"):
        raise KernelUnavailable(f"the kernel is built for Linux only (this is {sys.platform})")
    compiler = require_c_compiler(KernelUnavailable)
    if not source.is_file():
        raise KernelUnavailable(f"{source} is missing")
    return compile_shared_library(compiler, source, KERNEL_CFLAGS, ["-lm"], target, "kernel", KernelUnavailable)


@functools.lru_cache(maxsize=4)
def kernel_binary(source: Path = KERNEL_SOURCE) -> bytes:
    """The compiled kernel's bytes, compiled once per process (KernelUnavailable if it cannot).

    Parameters
    ----------
    source : pathlib.Path
        The C source.

    Returns
    -------
    bytes
        The shared library.
    """
    with tempfile.TemporaryDirectory(prefix="navloop_kernel_out_") as tmp:
        return compile_kernel(Path(tmp) / "kernel.so", source).read_bytes()


def install_kernel(name: str, entries: dict[str, bytes]) -> str | None:
    """Add FMU `name`'s compiled kernel to its zip `entries` (name -> bytes), if it has one.

    Parameters
    ----------
    name : str
        The FMU (`KERNELS` lists those with a kernel).
    entries : dict of str to bytes
        The FMU's zip entries, changed in place.

    Returns
    -------
    str or None
        None when added or when the FMU has no kernel; else the one-line reason it was not
        (the FMU then runs its Python physics).
    """
    if name not in KERNELS:
        return None
    source, file_name = KERNELS[name]
    try:
        entries[f"resources/{file_name}"] = kernel_binary(source)
    except KernelUnavailable as exc:
        return str(exc)
    return None
