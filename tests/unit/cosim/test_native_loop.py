"""The compiled time loop (navloop.cosim.native_loop) makes the very FMI calls of the Python loop
(navloop.cosim.loop.run_loop), with the very arguments, in the very order, to the last bit.

The units here are fakes whose fmi2SetReal/GetReal/DoStep are ctypes callbacks: each logs
every call with the bits of its arguments and computes its outputs from what it was given
(special values included), and some fail on a chosen call.  Both loops run the same random
systems (random connections, factors and offsets; Gauss-Seidel and Jacobi; external input
tables; a shortened last step); their call logs, recorded rows, crash beacons and raised
errors must be equal.  Needs a C compiler (the loop is compiled into a temporary cache)."""
import ctypes
import math
import random
import struct

import numpy as np
import pytest
from test_unit_fast_paths import _system, _value

from navloop.cosim import native_loop
from navloop.cosim.loop import run_loop, time_grid
from navloop.cosim.unit import ComponentError

SET = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                       ctypes.POINTER(ctypes.c_double))
STEP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)


def _bits(values) -> bytes:
    return b"".join(struct.pack("<d", v) for v in values)


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("NAVLOOP_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "navloop_cache"))
    monkeypatch.delenv(native_loop.ENV_VAR, raising=False)
    monkeypatch.delenv("NAVLOOP_KERNELS", raising=False)
    native_loop.library.cache_clear()
    if native_loop.library()[0] is None:
        pytest.skip(native_loop.library()[1])
    yield
    native_loop.library.cache_clear()


class _Fake:
    """One unit's FMI functions as callbacks; `fail` = (function, call number, status)."""

    def __init__(self, unit, index, log, rng, fail=None):
        self.unit, self.index, self.log, self.fail = unit, index, log, fail
        self.calls = {"set": 0, "get": 0, "step": 0}
        self.inputs = {}
        self.state = [_value(rng) if rng.random() < 0.1 else rng.uniform(-5, 5) for _ in range(len(unit.out_vrs))]
        self.nan_at = rng.randint(0, 40) if rng.random() < 0.05 else None
        self.cb = (SET(self.set_real), SET(self.get_real), STEP(self.do_step))
        unit.component = 1000 + index
        unit.c_component = ctypes.c_void_p(unit.component)
        unit.set_real = unit.set_real_raw = self.cb[0]
        unit.get_real = unit.get_real_raw = self.cb[1]
        unit.do_step_fn = self.cb[2]

    def _status(self, what):
        self.calls[what] += 1
        if self.fail and self.fail[0] == what and self.fail[1] == self.calls[what]:
            return self.fail[2]
        return 0

    def set_real(self, comp, vrs, n, values):
        self.log.append(("set", self.index, comp, tuple(vrs[i] for i in range(n)), _bits(values[i] for i in range(n))))
        for i in range(n):
            self.inputs[vrs[i]] = values[i]
        return self._status("set")

    def get_real(self, comp, vrs, n, values):
        for i in range(n):
            values[i] = self.state[i % len(self.state)] if self.state else 0.0
        self.log.append(("get", self.index, comp, n))
        return self._status("get")

    def do_step(self, comp, t, h, flag):
        self.log.append(("step", self.index, comp, _bits((t, h)), flag))
        s = sum(v for v in self.inputs.values() if math.isfinite(v)) if self.inputs else 0.0
        k = self.calls["step"]
        self.state = [0.5 * x + 1e-3 * s + t * (j + 1) for j, x in enumerate(self.state)]
        if self.nan_at is not None and k == self.nan_at and self.state:
            self.state[0] = math.nan
        return self._status("step")


class _Recorder:
    def __init__(self):
        self.rows = []

    def take(self, units, t):
        self.rows.append((_bits([t]), tuple(_bits(u.out_buf) for u in units)))


def _run(seed, compiled, gauss_seidel, with_external, fail, step_s, stop_s, every):
    rng = random.Random(seed)
    units = _system(rng)
    log = []
    fakes = [_Fake(u, i, log, rng, fail if fail and fail[0] == i else None) for i, u in enumerate(units)]
    steps, n_full = time_grid(0.0, stop_s, step_s)
    if with_external:
        u = units[rng.randrange(len(units))]
        n_ext = rng.randint(1, 3)
        u.ext_vrs = (ctypes.c_uint * n_ext)(*range(200, 200 + n_ext))
        u.ext_buf = (ctypes.c_double * n_ext)()
        u.ext_columns = np.array([[_value(rng) for _ in range(n_ext)] for _ in range(len(steps) + 1)])
    for fake in fakes:
        fake.fail = fake.fail[1:] if fake.fail else None
    recorder, where = _Recorder(), [0, 0.0]
    error = None
    if not compiled:
        saved, native_loop.native_loop = native_loop.native_loop, lambda _units: None
    try:
        run_loop(units, steps, n_full, every, 0.0, step_s, stop_s, gauss_seidel, recorder, None, where)
    except ComponentError as exc:
        error = (str(exc), exc.component, exc.what, _bits([exc.time_s]), exc.message)
    finally:
        if not compiled:
            native_loop.native_loop = saved
    return log, recorder.rows, (where[0], _bits([where[1]])), error, [tuple(f.cb) for f in fakes]


@pytest.mark.parametrize("gauss_seidel", [True, False], ids=["gauss-seidel", "jacobi"])
def test_the_compiled_loop_makes_the_python_loops_calls(gauss_seidel):
    rng = random.Random(1401 if gauss_seidel else 1402)
    n_errors = 0
    for seed in range(60):
        fail = None
        if rng.random() < 0.4:  # a call that fails: which unit, which function, which call, which status
            fail = (rng.randrange(5), rng.choice(["set", "get", "step"]), rng.randint(1, 25), rng.choice([2, 3, 4]))
        args = (gauss_seidel, rng.random() < 0.5, fail, rng.choice([0.1, 0.25, 0.3]),
                rng.choice([1.0, 2.05, 3.3]), rng.randint(1, 7))
        python = _run(seed, False, *args)
        compiled = _run(seed, True, *args)
        assert compiled[:4] == python[:4], f"seed {seed}, {args}"
        n_errors += python[3] is not None
    assert 10 <= n_errors <= 50  # failures (status and NaN outputs) were exercised, and clean runs too


def test_python_runs_when_told(monkeypatch):
    rng = random.Random(3)
    units = _system(rng)
    for i, u in enumerate(units):
        _Fake(u, i, [], rng)
    assert native_loop.native_loop(units) is not None
    monkeypatch.setenv(native_loop.ENV_VAR, "python")
    assert native_loop.native_loop(units) is None
    monkeypatch.delenv(native_loop.ENV_VAR)
    monkeypatch.setenv("NAVLOOP_KERNELS", "python")
    assert native_loop.native_loop(units) is None


def test_a_changed_source_is_compiled_again(tmp_path, monkeypatch):
    from navloop.cosim.native import cached_library

    monkeypatch.setenv("NAVLOOP_CACHE_DIR", str(tmp_path))
    src = tmp_path / "k.c"
    src.write_text("int navloop_test_k(void) { return 1; }\n")
    first = cached_library(src, flags=("-shared", "-fPIC"), libraries=())
    assert cached_library(src, flags=("-shared", "-fPIC"), libraries=()) == first
    src.write_text("int navloop_test_k(void) { return 2; }\n")
    second = cached_library(src, flags=("-shared", "-fPIC"), libraries=())
    assert second != first and ctypes.CDLL(str(second)).navloop_test_k() == 2
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix == ".so") == sorted([first.name, second.name])


def test_without_a_compiler_the_python_loop_runs_and_says_why(tmp_path, monkeypatch):
    import shutil

    monkeypatch.setenv("NAVLOOP_CACHE_DIR", str(tmp_path / "empty"))
    monkeypatch.setattr(shutil, "which", lambda name: None)
    native_loop.library.cache_clear()
    lib, line = native_loop.library()
    assert lib is None and line == "master loop: Python (no C compiler (gcc or cc) on PATH)"
    rng = random.Random(5)
    units = _system(rng)
    for i, u in enumerate(units):
        _Fake(u, i, [], rng)
    assert native_loop.native_loop(units) is None
    assert native_loop.describe() == line


def test_an_unwritable_cache_is_one_line(tmp_path, monkeypatch):
    from navloop.cosim.native import NativeUnavailable, cached_library

    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")  # a cache folder that cannot be made, whoever runs the test
    monkeypatch.setenv("NAVLOOP_CACHE_DIR", str(blocker / "cache"))
    with pytest.raises(NativeUnavailable, match="cannot write the compiled library into"):
        cached_library(native_loop.SOURCE)
