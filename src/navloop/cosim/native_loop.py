"""The master's time loop compiled: `navloop_master_kernel.c` through ctypes.

`navloop.cosim.loop.run_loop` spends about a quarter of a macro step in Python around its
fifteen FMI calls (gathering inputs, a ctypes call each, the finiteness check).  The C file
beside this module makes the same calls to the same fmi2 function pointers with the same
arithmetic, operation for operation, for all the steps between two recording points; Python
then records, reports progress and goes on.  Results are equal to the Python loop's to the
last bit (tests/unit/cosim/test_native_loop.py).

The Python loop stays the reference and the fallback: `native_loop` returns None - and the
Python loop runs - without a C compiler (the library is compiled on first use into the cache
of `navloop.cosim.native`), on another platform, or with ``NAVLOOP_MASTER_KERNEL=python`` (or
``NAVLOOP_KERNELS=python``) in the environment.
"""
from __future__ import annotations

import ctypes
import functools
import os
from pathlib import Path

from navloop.cosim.unit import ComponentError

__all__ = ["ENV_VAR", "NativeLoop", "SOURCE", "describe", "library", "native_loop"]

#: ``NAVLOOP_MASTER_KERNEL=python`` runs the Python loop (so does ``NAVLOOP_KERNELS=python``)
ENV_VAR = "NAVLOOP_MASTER_KERNEL"
SOURCE = Path(__file__).with_name("navloop_master_kernel.c")

_P = ctypes.c_void_p
# phases of navloop_master_steps' return code
_FAIL_SET, _FAIL_EXT, _FAIL_STEP, _FAIL_GET, _FAIL_NONFINITE = 1, 2, 3, 4, 5


class _CUnit(ctypes.Structure):
    # the C file's Unit, field for field
    _fields_ = [("component", _P), ("set_real", _P), ("get_real", _P), ("do_step", _P),
                ("n_in", ctypes.c_size_t), ("in_vrs", _P), ("in_buf", _P), ("in_src", _P), ("in_slot", _P),
                ("in_factor", _P), ("in_offset", _P),
                ("n_out", ctypes.c_size_t), ("out_vrs", _P), ("out_buf", _P),
                ("n_ext", ctypes.c_size_t), ("ext_vrs", _P), ("ext_buf", _P), ("ext_table", _P)]


_LAYOUT = ctypes.sizeof(_CUnit) // ctypes.sizeof(_P) * 100 + 1


def _forced_python() -> bool:
    return any(os.environ.get(name, "").strip().lower() == "python" for name in ("NAVLOOP_KERNELS", ENV_VAR))


@functools.lru_cache(maxsize=1)
def library() -> tuple[ctypes.PyDLL | None, str]:
    """The compiled loop, loaded once per process (holding the GIL in its calls, as the FMUs'
    functions are called), or None; and one line saying which loop runs and why.

    Returns
    -------
    (ctypes.PyDLL or None, str)
        The library, or None for the Python loop; the line.
    """
    from navloop.cosim.native import NativeUnavailable, cached_library

    try:
        path = cached_library(SOURCE)
        lib = ctypes.PyDLL(str(path))
        lib.navloop_master_layout.restype = ctypes.c_int
        lib.navloop_master_layout.argtypes = ()
        layout = lib.navloop_master_layout()
    except (NativeUnavailable, OSError, AttributeError) as exc:
        return None, f"master loop: Python ({exc})"
    if layout != _LAYOUT:
        return None, f"master loop: Python ({path.name} has layout {layout}, this code {_LAYOUT})"
    fn = lib.navloop_master_steps
    fn.restype = ctypes.c_int
    fn.argtypes = (ctypes.POINTER(_CUnit), ctypes.c_int, _P, ctypes.c_long, ctypes.c_long, ctypes.c_long,
                   ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_int, _P,
                   ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_double),
                   ctypes.POINTER(ctypes.c_long))
    return lib, f"master loop: compiled ({path.name}, C, bit-identical to the Python loop)"


def _address(fn) -> int:
    return ctypes.cast(fn, _P).value


class NativeLoop:
    """The units of one run laid out for the compiled loop (their buffers are shared, not copied).

    Parameters
    ----------
    lib : ctypes.PyDLL
        `library()`'s library.
    units : list of navloop.cosim.unit.Unit
        Wired (`navloop.cosim.wiring.wire`, and `wire_external` when inputs are fed).
    """

    def __init__(self, lib, units: list):
        import numpy as np

        self._steps_fn = lib.navloop_master_steps
        self.units = units
        self._keep = []  # every array the C structs point into
        self._c = (_CUnit * len(units))()
        for cu, u in zip(self._c, units):
            cu.component = u.c_component.value
            cu.set_real, cu.get_real, cu.do_step = (_address(f) for f in (u.set_real, u.get_real, u.do_step_fn))
            n_in = len(u.in_vrs)
            src = (_P * max(1, n_in))(*[ctypes.addressof(units[s].out_buf) for s, *_ in u.in_sources])
            slot = (ctypes.c_long * max(1, n_in))(*[slot for _, slot, *_ in u.in_sources])
            factor = (ctypes.c_double * max(1, n_in))(*[float(f) for *_, f, _o in u.in_sources])
            offset = (ctypes.c_double * max(1, n_in))(*[float(o) for *_, o in u.in_sources])
            self._keep += [src, slot, factor, offset]
            cu.n_in, cu.in_vrs, cu.in_buf = n_in, ctypes.addressof(u.in_vrs), ctypes.addressof(u.in_buf)
            cu.in_src, cu.in_slot = ctypes.addressof(src), ctypes.addressof(slot)
            cu.in_factor, cu.in_offset = ctypes.addressof(factor), ctypes.addressof(offset)
            cu.n_out, cu.out_vrs, cu.out_buf = len(u.out_vrs), ctypes.addressof(u.out_vrs), ctypes.addressof(u.out_buf)
            if u.ext_vrs is not None:
                table = np.ascontiguousarray(u.ext_columns, dtype=np.float64)
                self._keep.append(table)
                cu.n_ext, cu.ext_vrs, cu.ext_buf = len(u.ext_vrs), ctypes.addressof(u.ext_vrs), ctypes.addressof(u.ext_buf)
                cu.ext_table = table.ctypes.data

    def run(self, steps: list[float], n_full: int, every: int, start_time_s: float, step_s: float,
            stop_time_s: float, gauss_seidel: bool, recorder, progress, where) -> None:
        """`navloop.cosim.loop.run_loop` (same arguments, same results), `every` steps per C call.

        Parameters
        ----------
        steps, n_full, every, start_time_s, step_s, stop_time_s, gauss_seidel, recorder, progress, where
            As for `navloop.cosim.loop.run_loop`; `progress` is called after each recording
            point's steps.

        Raises
        ------
        navloop.cosim.unit.ComponentError
            The failure the Python loop would raise; the recorder holds the rows up to it.
        """
        n = len(steps)
        c_steps = (ctypes.c_double * max(1, n))(*steps)
        # the crash beacon's shared array itself, or a scratch pair copied back into a list
        shared = isinstance(where, ctypes.Array)
        beacon = where if shared else (ctypes.c_double * 2)(*where)
        t = ctypes.c_double(start_time_s)
        failed_unit, failed_t, bad = ctypes.c_int(0), ctypes.c_double(0.0), ctypes.c_long(0)
        k = 0
        try:
            while k < n:
                k1 = min(n, (k // every + 1) * every)
                code = self._steps_fn(self._c, len(self.units), ctypes.addressof(c_steps), k, k1, n_full,
                                      start_time_s, step_s, stop_time_s, int(gauss_seidel),
                                      ctypes.addressof(beacon), ctypes.byref(t), ctypes.byref(failed_unit),
                                      ctypes.byref(failed_t), ctypes.byref(bad))
                if code:
                    raise self._error(code, self.units[failed_unit.value], failed_t.value, bad.value)
                recorder.take(self.units, t.value)
                if progress is not None:
                    progress(t.value)
                k = k1
        finally:
            if not shared:
                where[0], where[1] = int(beacon[0]), beacon[1]

    @staticmethod
    def _error(code: int, u, t: float, bad: int) -> ComponentError:
        # the very error Unit.set_inputs / set_external / do_step / get_outputs raise
        if code == _FAIL_NONFINITE:
            return ComponentError(u.name, u.out_names[bad], t, f"output became {u.out_buf[bad]}")
        what = {_FAIL_SET: "fmi2SetReal", _FAIL_EXT: "fmi2SetReal", _FAIL_STEP: "fmi2DoStep",
                _FAIL_GET: "fmi2GetReal"}[code]
        return ComponentError(u.name, what, t, u.message(f"{what} failed"))


def describe() -> str:
    """One line: which time loop a run in this process gets, and why.

    Returns
    -------
    str
        E.g. "master loop: compiled (...)" or "master loop: Python (NAVLOOP_MASTER_KERNEL=python)".
    """
    if _forced_python():
        return f"master loop: Python ({ENV_VAR}=python or NAVLOOP_KERNELS=python)"
    return library()[1]


def native_loop(units: list) -> NativeLoop | None:
    """The compiled loop bound to `units`, or None: run the Python loop (module docstring).

    Parameters
    ----------
    units : list of navloop.cosim.unit.Unit
        Wired units with their raw FMI functions bound.

    Returns
    -------
    NativeLoop or None
    """
    if _forced_python():
        return None
    lib, _line = library()
    if lib is None or any(u.component is None or u.do_step_fn is None for u in units):
        return None
    return NativeLoop(lib, units)
