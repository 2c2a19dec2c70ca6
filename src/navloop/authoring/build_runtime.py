"""NavLoop's FMI runtime: the binary inside every Python FMU, in place of pythonfmu's.

pythonfmu 0.7.0's binary (libpythonfmu-export, C++) finalises the interpreter it started from
an ELF destructor, after the C++ exit handlers freed memory that finalisation uses; C hosts
crash at exit (exit status 134/139, issue 13).  `runtime/navloop_fmi_runtime.c` implements
every FMI 2.0 Co-Simulation function for the same pythonfmu slaves (resources/slavemodule.txt,
the Fmi2Slave subclass, its methods and log queue) and never finalises an interpreter; it also
names a missing Python package in one log line from fmi2Instantiate.  See the head of the C
file for the rules it follows.

`navloop build` compiles it once with the system C compiler (gcc, or cc), against the
Python headers of the interpreter running the build (sysconfig) and the FMI 2.0 headers that
ship with fmpy, and stores it as `binaries/linux64/<modelIdentifier>.so` in each FMU.  Like
pythonfmu's, the library does not link libpython: it uses the host's interpreter, or starts
one in a C host that provides libpython (LD_PRELOAD).  Without a compiler or the Python
headers the build keeps pythonfmu's binary and says so in one line.  Nothing is downloaded.
"""
from __future__ import annotations

import functools
import sysconfig
import tempfile
from pathlib import Path

from navloop.authoring.sources import source_root
from navloop.cosim.native import compile_shared_library, require_c_compiler

__all__ = ["CFLAGS", "LINUX_BINARY_DIR", "RUNTIME_SOURCE", "RuntimeUnavailable", "compile_runtime",
           "install_runtime", "runtime_binary", "runtime_skipped"]

RUNTIME_SOURCE = source_root() / "runtime" / "navloop_fmi_runtime.c"
#: -fvisibility=hidden: only the FMI functions (FMI2_Export) leave the library;
#: no -lpython: the host's interpreter is used (see the module docstring)
CFLAGS = ("-shared", "-fPIC", "-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", "-fvisibility=hidden", "-pthread")
LINUX_BINARY_DIR = "binaries/linux64/"


class RuntimeUnavailable(Exception):
    """The runtime cannot be compiled here (the message says why, in one line)."""


def compile_runtime(target: Path, source: Path = RUNTIME_SOURCE) -> Path:
    """Compile `source` into the shared library `target`; RuntimeUnavailable if it cannot.

    Parameters
    ----------
    target : pathlib.Path
        The shared library to write.
    source : pathlib.Path
        The C source (`RUNTIME_SOURCE`).

    Returns
    -------
    pathlib.Path
        `target` (the same source gives the same bytes).

    Raises
    ------
    RuntimeUnavailable
        No C compiler, no Python or FMI headers, no source, or a compile error (its first line).
    """
    import fmpy

    compiler = require_c_compiler(RuntimeUnavailable)
    include = Path(sysconfig.get_paths()["include"])
    if not (include / "Python.h").is_file():
        raise RuntimeUnavailable(f"no Python headers ({include}/Python.h is missing; install python3.11-dev)")
    fmi_headers = Path(fmpy.__file__).parent / "c-code"
    if not (fmi_headers / "fmi2Functions.h").is_file():
        raise RuntimeUnavailable(f"no FMI 2.0 headers in {fmi_headers}")
    if not source.is_file():
        raise RuntimeUnavailable(f"{source} is missing")
    return compile_shared_library(compiler, source, [*CFLAGS, f"-I{include}", f"-I{fmi_headers}"], [], target,
                                  "runtime", RuntimeUnavailable)


@functools.lru_cache(maxsize=1)
def runtime_binary() -> bytes:
    """The compiled runtime's bytes, compiled once per process (RuntimeUnavailable if it cannot).

    Returns
    -------
    bytes
        The shared library.
    """
    with tempfile.TemporaryDirectory(prefix="navloop_runtime_out_") as tmp:
        return compile_runtime(Path(tmp) / "runtime.so").read_bytes()


def install_runtime(entries: dict[str, bytes]) -> str | None:
    """Replace the Linux binary of an FMU's zip `entries` (name -> bytes) with NavLoop's runtime.

    Returns None when done, or the one-line reason why pythonfmu's binary was kept.  Binaries
    for other platforms (pythonfmu's win64 DLL) are left as they are.

    Parameters
    ----------
    entries : dict of str to bytes
        The FMU's zip entries, changed in place.

    Returns
    -------
    str or None
        None, or the reason.
    """
    names = [n for n in entries if n.startswith(LINUX_BINARY_DIR) and n.endswith(".so")]
    if not names:
        return "the FMU has no Linux binary to replace"
    try:
        binary = runtime_binary()
    except RuntimeUnavailable as exc:
        return str(exc)
    for name in names:
        entries[name] = binary
    return None


def runtime_skipped() -> str | None:
    """None if the runtime compiles here, else why the FMUs keep pythonfmu's binary.

    Returns
    -------
    str or None
        None, or the reason (one line).
    """
    try:
        runtime_binary()
    except RuntimeUnavailable as exc:
        return str(exc)
    return None
