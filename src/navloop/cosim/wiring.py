"""Wiring: the value-reference arrays and preallocated buffers each component exchanges per step.

One job: from the SSD's connections (and what the caller records) to, per `Unit`, the ctypes
arrays of its connected inputs and of the outputs somebody needs, and, per input, where its
value comes from (source unit, output slot, linear transformation).  The time loop then moves
values between buffers and never looks a name up.
"""
from __future__ import annotations

import ctypes

import numpy as np

from navloop.cosim.ssp import SystemStructure
from navloop.cosim.unit import doubles
from navloop.errors import InputError

__all__ = ["wire", "wire_external"]


def wire(units: list, index: dict[str, int], structure: SystemStructure, record: list[str]) -> list[tuple[int, int]]:
    """Fill each unit's input and output buffers from the connections and `record`.

    Parameters
    ----------
    units : list of navloop.cosim.unit.Unit
    index : dict
        Component name -> position in `units`.
    structure : SystemStructure
        Its connections (Real only).
    record : list of str
        "Component.variable" names of Real variables to record.

    Returns
    -------
    list of (int, int)
        For each recorded name, (unit index, slot in that unit's `out_buf`).

    Raises
    ------
    navloop.errors.InputError
        A recorded name that is not a Real variable of the system, or a non-Real connection.
    """
    outputs: list[list[str]] = [[] for _ in units]
    for conn in structure.connections:
        src = index[conn.start_element]
        if conn.start_connector not in outputs[src]:
            outputs[src].append(conn.start_connector)
    rec_slots = []
    for qualified in record:
        comp, _, var = qualified.partition(".")
        if comp not in index or var not in units[index[comp]].variables:
            raise InputError(f"record {qualified!r}", "no such component variable in this system")
        i = index[comp]
        if units[i].variables[var].type != "Real":
            raise InputError(f"record {qualified!r}", "only Real variables can be recorded")
        if var not in outputs[i]:
            outputs[i].append(var)
        rec_slots.append((i, outputs[i].index(var)))
    for i, unit in enumerate(units):
        unit.out_names = outputs[i]
        n = len(outputs[i])
        unit.out_vrs = (ctypes.c_uint * n)(*[unit.variables[v].valueReference for v in outputs[i]])
        unit.out_buf = (ctypes.c_double * n)()
        ins = [c for c in structure.connections if c.end_element == unit.name]
        unit.in_vrs = (ctypes.c_uint * len(ins))(*[unit.variables[c.end_connector].valueReference for c in ins])
        unit.in_buf = (ctypes.c_double * len(ins))()
        unit.in_sources = [(index[c.start_element], outputs[index[c.start_element]].index(c.start_connector),
                            c.factor, c.offset) for c in ins]
        for c in ins:
            if unit.variables[c.end_connector].type != "Real":
                raise InputError(f"{structure.file.name}: {unit.name}.{c.end_connector}",
                                 "only Real connections are supported")
    for unit in units:  # every out_buf exists now: bind the views the time loop reads
        unit.out_view = doubles(unit.out_buf)
        unit.c_n_out, unit.c_n_in = ctypes.c_size_t(len(unit.out_vrs)), ctypes.c_size_t(len(unit.in_vrs))
    for unit in units:
        unit.in_gather = [(units[src].out_view, slot, factor, offset) for src, slot, factor, offset in unit.in_sources]
    return rec_slots


def wire_external(units: list, index: dict[str, int], structure: SystemStructure, inputs, n_rows: int) -> None:
    """Bind inputs that no connection drives to columns of a table (`CoSimulation.run(inputs=...)`).

    Parameters
    ----------
    inputs : mapping
        {"Component.input": values}, one value per communication point.
    n_rows : int
        Communication points of the run (steps + 1).

    Raises
    ------
    navloop.errors.InputError
        An unknown, non-input, non-Real or already driven variable, a column of the wrong
        length, or a non-finite value.
    """
    driven = {(c.end_element, c.end_connector) for c in structure.connections}
    per_unit: dict[int, list[tuple[int, object]]] = {}
    for qualified in inputs:
        comp, _, var = str(qualified).partition(".")
        where = f"external input {qualified!r}"
        if comp not in index or var not in units[index[comp]].variables:
            raise InputError(where, "no such component variable in this system")
        v = units[index[comp]].variables[var]
        if v.causality != "input" or v.type != "Real":
            raise InputError(where, f"is a {v.type} {v.causality}, not a Real input")
        if (comp, var) in driven:
            raise InputError(where, "is already driven by a connection")
        values = np.asarray(inputs[qualified], dtype=float)
        if values.shape != (n_rows,):
            raise InputError(where, f"has {values.size} values; the run has {n_rows} communication points")
        if not np.isfinite(values).all():
            raise InputError(where, f"value at communication point {int(np.argmin(np.isfinite(values)))} "
                                    "is not finite")
        per_unit.setdefault(index[comp], []).append((v.valueReference, values))
    for i, items in per_unit.items():
        unit = units[i]
        unit.ext_vrs = (ctypes.c_uint * len(items))(*[vr for vr, _ in items])
        unit.ext_buf = (ctypes.c_double * len(items))()
        unit.ext_columns = np.column_stack([values for _, values in items])
