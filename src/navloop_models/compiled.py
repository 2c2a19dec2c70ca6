"""Loading an FMU's compiled kernel (a C library in its resources/) with ctypes.

Each kernel (runtime/navloop_*_kernel.c) is a C copy of Python physics in this package, equal to
it to the last bit; the Python stays the reference and the fallback.  `load_library` returns the
library, or None with one line saying why the Python physics runs instead: the environment asks
for it (``NAVLOOP_KERNELS=python`` for every FMU, or the kernel's own variable such as
``NAVLOOP_AIRCRAFT_KERNEL=python``), the FMU has no library (no gcc at build time, another
platform), the library does not load, or its layout number is not the caller's.
"""
from __future__ import annotations

import ctypes
import os
from collections.abc import Callable
from pathlib import Path

__all__ = ["ALL_KERNELS_ENV_VAR", "load_library"]

#: ``NAVLOOP_KERNELS=python`` runs the pure-Python physics in every FMU
ALL_KERNELS_ENV_VAR = "NAVLOOP_KERNELS"


def _wants_python(env_var: str) -> str | None:
    for name in (ALL_KERNELS_ENV_VAR, env_var):
        if os.environ.get(name, "").strip().lower() == "python":
            return name
    return None


def load_library(folder, file_name: str, label: str, env_var: str, layout_symbol: str, expected_layout: int,
                 declare: Callable[[ctypes.CDLL], None]) -> tuple[ctypes.CDLL | None, str]:
    """The kernel `file_name` in `folder` (an FMU's resources/), or None; and one line saying
    which physics runs and why.

    Parameters
    ----------
    folder : str or pathlib.Path or None
        Where the library is (None: nowhere).
    file_name : str
        The library's file name.
    label : str
        What the line calls the physics, e.g. "Aircraft physics".
    env_var : str
        The kernel's own environment variable (``=python`` forces the Python physics).
    layout_symbol : str
        The library's function returning its layout number (no arguments, int).
    expected_layout : int
        The layout number the caller was written for.
    declare : callable
        Sets the library's restype/argtypes (called before the layout check).

    Returns
    -------
    (ctypes.CDLL or None, str)
        The library, or None for the Python physics; the line.
    """
    forced = _wants_python(env_var)
    if forced:
        return None, f"{label}: pure Python ({forced}=python)"
    path = Path(folder) / file_name if folder is not None else None
    if path is None or not path.is_file():
        return None, f"{label}: pure Python (no compiled kernel {file_name} in the FMU's resources)"
    try:
        library = ctypes.CDLL(str(path))
        declare(library)
        layout_fn = getattr(library, layout_symbol)
        layout_fn.restype = ctypes.c_int
        layout_fn.argtypes = ()
        layout = layout_fn()
    except (OSError, AttributeError) as exc:
        return None, f"{label}: pure Python ({file_name} does not load here: {exc})"
    if layout != expected_layout:
        return None, f"{label}: pure Python ({file_name} has layout {layout}, this code {expected_layout})"
    return library, f"{label}: compiled kernel ({file_name}, C, bit-identical to the Python reference)"
