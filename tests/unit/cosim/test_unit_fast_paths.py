"""The master's per-step Python (navloop.cosim.unit) reads the exchange buffers through
memoryviews (`doubles`) and source-bound gathers (`in_gather`, bound by `wiring.wire`); each is
compared `==` bit for bit (signs of zeros, infinities, NaNs) with the expression it replaced,
over `out_buf` itself and `units[src].out_buf`, on random values and connections."""
import ctypes
import math
import random
import struct
from types import SimpleNamespace

import pytest

from navloop.cosim.ssp import Connection
from navloop.cosim.unit import ComponentError, Unit, doubles, untyped
from navloop.cosim.wiring import wire

SPECIALS = (0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, -5e-324, 1.7976931348623157e308,
            -1.7976931348623157e308, 2.2250738585072014e-308)


def _bits(values) -> bytes:
    return b"".join(struct.pack("<d", v) for v in values)


def _value(rng):
    r = rng.random()
    if r < 0.2:
        return rng.choice(SPECIALS)
    if r < 0.4:
        return rng.uniform(-1.0, 1.0) * 10.0 ** rng.randint(-300, 300)
    return rng.uniform(-1e4, 1e4)


def _system(rng, n_units=5):
    """Units with random outputs and connections (random factors and offsets, often 1 and 0)."""
    names = [f"U{i}" for i in range(n_units)]
    outs = {name: [f"y{j}" for j in range(rng.randint(1, 12))] for name in names}
    connections = []
    for dst in names:
        for k in range(rng.randint(0, 14)):
            src = rng.choice(names)
            factor, offset = (1.0, 0.0) if rng.random() < 0.5 else (_value(rng), _value(rng))
            connections.append(Connection(src, rng.choice(outs[src]), dst, f"u{k}", factor, offset))
    units = []
    for name in names:
        variables = {v: SimpleNamespace(valueReference=j, type="Real") for j, v in enumerate(outs[name])}
        variables.update({f"u{k}": SimpleNamespace(valueReference=100 + k, type="Real") for k in range(14)})
        units.append(Unit(name, None, variables))
    structure = SimpleNamespace(connections=connections, file=SimpleNamespace(name="t.ssd"))
    wire(units, {u.name: i for i, u in enumerate(units)}, structure, [])
    return units


def _reference_inputs(unit, units):
    # the expression `Unit.set_inputs` had before `in_gather`
    return [units[src].out_buf[slot] * factor + offset for src, slot, factor, offset in unit.in_sources]


def test_doubles_is_the_buffer_itself():
    buf = (ctypes.c_double * 4)(1.0, -0.0, math.inf, 3.5)
    view = doubles(buf)
    assert _bits(view) == _bits(buf)
    buf[2] = -7.25
    view[0] = math.nan
    assert _bits(view) == _bits(buf)
    assert len(doubles((ctypes.c_double * 0)())) == 0


def test_set_inputs_equal_the_source_indexed_expression():
    rng = random.Random(14)
    for _ in range(300):
        units = _system(rng)
        sent = {}
        for unit in units:
            unit.set_real_raw = lambda comp, vrs, n, values, _u=unit: sent.__setitem__(_u.name, _bits(values)) or 0
        for _ in range(5):
            for unit in units:
                for j in range(len(unit.out_buf)):
                    unit.out_buf[j] = _value(rng)
            for unit in units:
                unit.set_inputs(units, 0.0)
                if len(unit.in_vrs):
                    assert sent.pop(unit.name) == _bits(_reference_inputs(unit, units))
                else:
                    assert unit.name not in sent


def _reference_output_check(unit, t):
    # the check `Unit.get_outputs` had before `out_view`
    if not math.isfinite(sum(unit.out_buf)):
        for name, value in zip(unit.out_names, unit.out_buf):
            if not math.isfinite(value):
                raise ComponentError(unit.name, name, t, f"output became {value}")


def test_get_outputs_checks_as_before():
    rng = random.Random(15)
    outcomes = {"ok": 0, "raised": 0}
    for _ in range(3000):
        units = _system(rng, n_units=1)
        unit = units[0]
        unit.get_real_raw = lambda comp, vrs, n, values: 0
        finite_only = rng.random() < 0.5
        for j in range(len(unit.out_buf)):
            v = _value(rng)
            while finite_only and not math.isfinite(v):
                v = _value(rng)
            unit.out_buf[j] = v
        try:
            _reference_output_check(unit, 1.5)
            expected = None
        except ComponentError as exc:
            expected = str(exc)
        if expected is None:
            unit.get_outputs(1.5)
            outcomes["ok"] += 1
        else:
            with pytest.raises(ComponentError) as got:
                unit.get_outputs(1.5)
            assert str(got.value) == expected
            outcomes["raised"] += 1
    assert min(outcomes.values()) > 200  # both branches exercised


def test_finite_outputs_whose_sum_overflows_do_not_fail():
    units = _system(random.Random(0), n_units=1)
    unit = units[0]
    unit.get_real_raw = lambda comp, vrs, n, values: 0
    for j in range(len(unit.out_buf)):
        unit.out_buf[j] = 1.7976931348623157e308
    unit.out_buf[0] = 1.7976931348623157e308
    if len(unit.out_buf) > 1:
        assert not math.isfinite(sum(unit.out_buf))
    unit.get_outputs(0.0)


FMI2_REAL_ARGS = (ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t, ctypes.POINTER(ctypes.c_double))


@pytest.mark.parametrize("factory", [ctypes.CFUNCTYPE, ctypes.PYFUNCTYPE])
def test_untyped_calls_the_same_function_with_the_same_c_arguments(factory):
    """fmi2GetReal's C signature as fmpy types it, called typed (fmpy's way) and untyped with
    the arguments the time loop passes: the C side receives the same pointer, value references,
    count (a size_t, upper bits included) and buffer, and the status comes back the same."""
    seen = []

    def c_side(component, vrs, n, values):
        seen.append((component, [vrs[j] for j in range(min(n, 4))], n, ctypes.addressof(values.contents)))
        for j in range(min(n, 4)):
            values[j] = vrs[j] * 0.5 - 0.0
        return 3 if n > 4 else 0

    callback = factory(ctypes.c_int, *FMI2_REAL_ARGS)(c_side)
    typed = factory(ctypes.c_int, *FMI2_REAL_ARGS)(ctypes.cast(callback, ctypes.c_void_p).value)
    raw = untyped(typed)
    assert raw._flags_ == typed._flags_ and raw.restype is typed.restype
    assert ctypes.cast(raw, ctypes.c_void_p).value == ctypes.cast(typed, ctypes.c_void_p).value
    vrs = (ctypes.c_uint * 4)(7, 0, 4294967295, 12)
    for n in (0, 3, 4, 2 ** 33 + 2):
        out_typed, out_raw = (ctypes.c_double * 4)(), (ctypes.c_double * 4)()
        status_typed = typed(0xDEADBEEF, vrs, n if n <= 4 else 2 ** 33 + 2, out_typed)
        status_raw = raw(ctypes.c_void_p(0xDEADBEEF), vrs, ctypes.c_size_t(n), out_raw)
        assert status_raw == status_typed and type(status_raw) is int
        (c1, v1, n1, a1), (c2, v2, n2, a2) = seen[-2], seen[-1]
        assert (c1, v1, n1) == (c2, v2, n2) == (0xDEADBEEF, list(vrs)[:min(n, 4)], n)
        assert a1 == ctypes.addressof(out_typed) and a2 == ctypes.addressof(out_raw)
        assert _bits(out_raw) == _bits(out_typed)


def test_wire_sets_the_c_counts():
    units = _system(random.Random(4))
    for unit in units:
        assert unit.c_n_out.value == len(unit.out_vrs) and isinstance(unit.c_n_out, ctypes.c_size_t)
        assert unit.c_n_in.value == len(unit.in_vrs) and isinstance(unit.c_n_in, ctypes.c_size_t)
