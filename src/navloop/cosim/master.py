"""A fixed-step co-simulation master on fmpy's `FMU2Slave`.

Load the system structure, apply parameter sets, step, record:

    sim = CoSimulation(package, structure, parameters)
    result = sim.run(stop_time_s=600.0, step_s=0.1, record=["Aircraft.height_m"])

Algorithms: Gauss-Seidel (default) steps the components one after the other in the
order of the SSD's Elements - the loop order - each fed the newest outputs of its
sources; Jacobi steps every component from the outputs of the previous communication
point (what libcosim's fixed-step master does).  The last step is shortened to land on
the stop time exactly.

Inputs and outputs are exchanged one value-reference array per component per step with
preallocated ctypes buffers, which keeps the master's own cost per step well below the
FMUs' (benchmarks/).  Any failing FMI call, and any output that turns NaN or infinite,
stops the run with a `ComponentError` naming the component, the variable or function,
the simulation time and the FMU's own log message.

External inputs (`run(..., inputs=...)`): inputs that no connection drives can be fed from a
table sampled at the communication points, e.g. the outputs of components that were
recorded in one run and are replayed into a subsystem in another (`SystemStructure.subsystem`).
The table behaves like a source component stepped before all others: in Gauss-Seidel the
step from t_k to t_k+1 sees row k+1 (the value at the end of the step, as a component
earlier in the loop order would hand over), in Jacobi row k; initialisation sees row 0.
"""
from __future__ import annotations

import ctypes
import math
import tempfile
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from navloop.cosim.budget import ResourceBudget
from navloop.cosim.fmu import (
    check_binary_present,
    checked_binding,
    first_line,
    fmi_logger_factory,
    interface_problems,
    load_holding_gil,
    unpack_fmu,
)
from navloop.cosim.process import mark_fmu_binaries_loaded
from navloop.cosim.recorder import Result
from navloop.cosim.ssp import Parameter, SspPackage, SystemStructure
from navloop.errors import InputError

__all__ = ["CoSimulation", "ComponentError", "Result"]

_FMI2_WARNING = 1  # fmi2Status: statuses above fmi2Warning (Discard, Error, Fatal, Pending) fail


class ComponentError(RuntimeError):
    """A component failed during a co-simulation."""

    def __init__(self, component: str, what: str, time_s: float, message: str):
        super().__init__(f"{component}: {what} at t = {time_s:.3f} s: {message}")
        self.component, self.what, self.time_s, self.message = component, what, time_s, message

    def __reduce__(self):
        return (ComponentError, (self.component, self.what, self.time_s, self.message), self.__dict__)

    def as_dict(self) -> dict:
        return {"component": self.component, "variable": self.what, "time_s": self.time_s, "message": self.message}


@dataclass
class _Unit:
    name: str
    fmu: object
    variables: dict  # name -> fmpy ScalarVariable
    log: list[str] = field(default_factory=list)
    in_vrs: object = None
    in_buf: object = None
    in_sources: list = field(default_factory=list)  # (unit index, output slot, factor, offset)
    out_names: list[str] = field(default_factory=list)
    out_vrs: object = None
    out_buf: object = None
    component: object = None   # the fmi2Component, and the raw FMI functions of the time loop
    get_real: object = None
    set_real: object = None
    do_step: object = None
    ext_vrs: object = None     # inputs fed from the external table (`run(inputs=...)`)
    ext_buf: object = None
    ext_columns: object = None  # their columns in the table, a (rows, n) float array

    def bind_raw_functions(self) -> None:
        f = self.fmu._functions
        self.component = self.fmu.component
        self.get_real, self.set_real, self.do_step = f["fmi2GetReal"], f["fmi2SetReal"], f["fmi2DoStep"]


class CoSimulation:
    """One instantiated system, ready to `run` (see the module docstring)."""

    def __init__(self, package: SspPackage, structure: SystemStructure,
                 parameters: list[tuple[str, Parameter]] | None = None, algorithm: str = "gauss-seidel",
                 beacon=None, budget: ResourceBudget | None = None):
        """`beacon` (optional, see navloop.cosim.isolation.Beacon): told the component names,
        then, before every call into a component, its index and the simulation time, so that
        a crash of a binary can be placed."""
        if algorithm not in ("gauss-seidel", "jacobi"):
            raise InputError("--algorithm", f"{algorithm!r} is not gauss-seidel or jacobi")
        self.package, self.structure, self.algorithm = package, structure, algorithm
        self.budget = budget if budget is not None else getattr(package, "budget", None) or ResourceBudget()
        self._tmp = tempfile.TemporaryDirectory(prefix="navloop_fmus_")
        self.units: list[_Unit] = []
        self._callbacks = []
        self._where = beacon.where if beacon is not None else [0.0, 0.0]
        if beacon is not None:
            beacon.announce([c.name for c in structure.components])
        try:
            for i, comp in enumerate(structure.components):
                self._where[0], self._where[1] = i, structure.start_time_s
                self.units.append(self._load(comp))
            self._index = {u.name: i for i, u in enumerate(self.units)}
            # component-level bindings first, then the caller's (system-level) sets: later wins
            self.parameters: dict[tuple[str, str], tuple[str, Parameter]] = {}
            for comp in structure.components:
                for origin, p in comp.parameters:
                    self._bind(comp.name, p, f"{structure.file.name}: Component {comp.name!r} ({origin})")
            for origin, p in parameters or []:
                if "." not in p.name:
                    raise InputError(f"{origin}: parameter {p.name!r}",
                                     "system-level names must be 'Component.variable'")
                comp_name, var = p.name.split(".", 1)
                if comp_name not in self._index:
                    continue  # a component this variant does not contain
                self._bind(comp_name, Parameter(var, p.type, p.value, p.unit), origin)
        except BaseException:
            self.close()  # free the instances before their shared libraries' files go
            raise

    # -- loading ---------------------------------------------------------------------
    def _load(self, comp) -> _Unit:
        from fmpy.fmi2 import FMU2Slave

        fmu_path = self.package.resource(comp.source)
        where = f"{self.package.path}: {comp.source}"
        if not fmu_path.is_file():
            raise InputError(where, f"FMU of component {comp.name!r} is missing")
        unzip = Path(self._tmp.name) / comp.name
        md = unpack_fmu(fmu_path, unzip, where, self.budget)
        variables = {v.name: v for v in md.modelVariables}
        problems = interface_problems(comp, variables, comp.source)
        if problems:  # every mismatch at once, named by its connector
            raise InputError(f"{self.structure.file.name}: Component {comp.name!r}", "; ".join(problems))
        log: deque[str] = deque(maxlen=50)  # the FMU's last messages, for error reports
        check_binary_present(unzip, md, where)
        try:
            fmu = load_holding_gil(FMU2Slave, guid=md.guid, unzipDirectory=str(unzip),
                                   modelIdentifier=md.coSimulation.modelIdentifier, instanceName=comp.name)
        except Exception as exc:  # fmpy: Exception("Failed to load shared library"), AttributeError (no symbol)
            raise InputError(where, f"the FMU's binary cannot be used: {first_line(exc)}") from None
        unit = _Unit(comp.name, fmu, variables, log)
        mark_fmu_binaries_loaded()
        try:
            fmu.instantiate(callbacks=self._callbacks_for(log), loggingOn=True)
            unit.bind_raw_functions()
        except Exception as exc:
            raise ComponentError(comp.name, "fmi2Instantiate", 0.0, self._message(unit, exc)) from None
        return unit

    def _callbacks_for(self, log: list[str]):
        from fmpy import calloc, free
        from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions

        cb = fmi2CallbackFunctions()
        cb.logger = fmi_logger_factory(log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._callbacks.append(cb)  # keep the C callbacks alive
        return cb

    def _bind(self, comp: str, p: Parameter, origin: str) -> None:
        unit = self.units[self._index[comp]]
        self.parameters[(comp, p.name)] = (origin, checked_binding(unit.variables, comp, p, origin))

    def parameter_value(self, component: str, name: str):
        """The value a parameter will have: the last binding, else the FMU's start value."""
        bound = self.parameters.get((component, name))
        if bound is not None:
            return bound[1].value
        v = self.units[self._index[component]].variables[name]
        return float(v.start) if v.type == "Real" and v.start is not None else v.start

    @staticmethod
    def _message(unit: _Unit, exc) -> str:
        lines = [line for msg in unit.log for line in msg.strip().splitlines() if line.strip()]
        return lines[-1].strip() if lines else str(exc)

    # -- running ---------------------------------------------------------------------
    def _call(self, unit: _Unit, what: str, t: float, fn, *args):
        try:
            return fn(*args)
        except Exception as exc:
            raise ComponentError(unit.name, what, t, self._message(unit, exc)) from None

    def _wire(self, record: list[str]) -> list[tuple[int, int]]:
        """Buffers for each unit's connected inputs and its needed outputs."""
        outputs: list[list[str]] = [[] for _ in self.units]
        for conn in self.structure.connections:
            src = self._index[conn.start_element]
            if conn.start_connector not in outputs[src]:
                outputs[src].append(conn.start_connector)
        rec_slots = []
        for qualified in record:
            comp, _, var = qualified.partition(".")
            if comp not in self._index or var not in self.units[self._index[comp]].variables:
                raise InputError(f"record {qualified!r}", "no such component variable in this system")
            i = self._index[comp]
            if self.units[i].variables[var].type != "Real":
                raise InputError(f"record {qualified!r}", "only Real variables can be recorded")
            if var not in outputs[i]:
                outputs[i].append(var)
            rec_slots.append((i, outputs[i].index(var)))
        for i, unit in enumerate(self.units):
            unit.out_names = outputs[i]
            n = len(outputs[i])
            unit.out_vrs = (ctypes.c_uint * n)(*[unit.variables[v].valueReference for v in outputs[i]])
            unit.out_buf = (ctypes.c_double * n)()
            ins = [c for c in self.structure.connections if c.end_element == unit.name]
            unit.in_vrs = (ctypes.c_uint * len(ins))(*[unit.variables[c.end_connector].valueReference for c in ins])
            unit.in_buf = (ctypes.c_double * len(ins))()
            unit.in_sources = [(self._index[c.start_element], outputs[self._index[c.start_element]].index(c.start_connector),
                                c.factor, c.offset) for c in ins]
            for c in ins:
                if unit.variables[c.end_connector].type != "Real":
                    raise InputError(f"{self.structure.file.name}: {unit.name}.{c.end_connector}",
                                     "only Real connections are supported")
        return rec_slots

    def _apply_parameters(self) -> None:
        for (comp, name), (origin, p) in self.parameters.items():
            unit = self.units[self._index[comp]]
            self._where[0] = self._index[comp]
            vr = [unit.variables[name].valueReference]
            setter = {"Real": unit.fmu.setReal, "Integer": unit.fmu.setInteger,
                      "Boolean": unit.fmu.setBoolean, "String": unit.fmu.setString}[p.type]
            value = p.value.encode() if p.type == "String" else p.value
            self._call(unit, f"setting parameter {name} ({origin})", 0.0, setter, vr, [value])

    # The three calls of the time loop go straight to the binary's FMI functions (fmpy's
    # wrapper adds a Python call and a logging check to each: about a tenth of a step's cost
    # for these Python FMUs); the status is checked here, as fmpy would.
    def _get(self, unit: _Unit, t: float) -> None:
        n = len(unit.out_vrs)
        if n:
            if unit.get_real(unit.component, unit.out_vrs, n, unit.out_buf) > _FMI2_WARNING:
                raise ComponentError(unit.name, "fmi2GetReal", t, self._message(unit, "fmi2GetReal failed"))
            if not math.isfinite(sum(unit.out_buf)):
                for name, value in zip(unit.out_names, unit.out_buf):
                    if not math.isfinite(value):
                        raise ComponentError(unit.name, name, t, f"output became {value}")

    def _set(self, unit: _Unit, t: float) -> None:
        n = len(unit.in_vrs)
        if n:
            units = self.units
            unit.in_buf[:] = [units[src].out_buf[slot] * factor + offset
                              for src, slot, factor, offset in unit.in_sources]
            if unit.set_real(unit.component, unit.in_vrs, n, unit.in_buf) > _FMI2_WARNING:
                raise ComponentError(unit.name, "fmi2SetReal", t, self._message(unit, "fmi2SetReal failed"))

    def _set_initial_inputs(self, unit: _Unit, ready: set[int], t: float) -> None:
        pick = [j for j, (src, *_rest) in enumerate(unit.in_sources) if src in ready]
        if pick:
            vrs = (ctypes.c_uint * len(pick))(*[unit.in_vrs[j] for j in pick])
            values = (ctypes.c_double * len(pick))(*[self.units[src].out_buf[slot] * factor + offset
                                                     for src, slot, factor, offset in
                                                     (unit.in_sources[j] for j in pick)])
            if unit.set_real(unit.component, vrs, len(pick), values) > _FMI2_WARNING:
                raise ComponentError(unit.name, "fmi2SetReal", t, self._message(unit, "fmi2SetReal failed"))

    def _wire_external(self, inputs, n_rows: int) -> None:
        """Bind each unit's externally fed inputs to columns of `inputs` (see the module docstring)."""
        driven = {(c.end_element, c.end_connector) for c in self.structure.connections}
        per_unit: dict[int, list[tuple[int, object]]] = {}
        for qualified in inputs:
            comp, _, var = str(qualified).partition(".")
            where = f"external input {qualified!r}"
            if comp not in self._index or var not in self.units[self._index[comp]].variables:
                raise InputError(where, "no such component variable in this system")
            v = self.units[self._index[comp]].variables[var]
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
            per_unit.setdefault(self._index[comp], []).append((v.valueReference, values))
        for i, items in per_unit.items():
            unit = self.units[i]
            unit.ext_vrs = (ctypes.c_uint * len(items))(*[vr for vr, _ in items])
            unit.ext_buf = (ctypes.c_double * len(items))()
            unit.ext_columns = np.column_stack([values for _, values in items])

    def _set_external(self, unit: _Unit, row: int, t: float) -> None:
        unit.ext_buf[:] = unit.ext_columns[row].tolist()
        if unit.set_real(unit.component, unit.ext_vrs, len(unit.ext_vrs), unit.ext_buf) > _FMI2_WARNING:
            raise ComponentError(unit.name, "fmi2SetReal", t, self._message(unit, "fmi2SetReal failed"))

    def _do_step(self, unit: _Unit, t: float, h: float) -> None:
        if unit.do_step(unit.component, t, h, 1) > _FMI2_WARNING:
            raise ComponentError(unit.name, "fmi2DoStep", t, self._message(unit, "fmi2DoStep failed"))

    def run(self, stop_time_s: float, step_s: float, record: list[str] | tuple[str, ...] = (),
            record_interval_s: float | None = None, start_time_s: float = 0.0, progress=None,
            inputs=None) -> Result:
        """Initialise, step to `stop_time_s` and return what `record` names.

        `inputs` (optional): {"Component.input": values} for inputs no connection drives, one
        value per communication point start, start + step, ..., stop (module docstring)."""
        import time as _time

        import pandas as pd

        if not (step_s > 0.0 and math.isfinite(step_s)):
            raise InputError("--step", f"communication step {step_s!r} must be a positive number of seconds")
        if not stop_time_s > start_time_s:
            raise InputError("stop time", f"{stop_time_s!r} s must be after the start time {start_time_s!r} s")
        wall0 = _time.perf_counter()
        record = list(record)
        span = stop_time_s - start_time_s
        every_est = max(1.0, (record_interval_s or step_s) / step_s)
        self.budget.check_time_grid(f"--step {step_s!r} s over {span!r} s", span / step_s,
                                    (span / step_s / every_est + 2) * len(record))
        rec_slots = self._wire(record)
        n_full = int(math.floor(span / step_s + 1e-9))
        steps = [step_s] * n_full
        rest = span - n_full * step_s
        if rest > 1e-9 * step_s:
            steps.append(rest)
        every = max(1, int(round((record_interval_s or step_s) / step_s)))
        n_rec = len(steps) // every + 2
        times = np.empty(n_rec)
        data = np.empty((n_rec, len(record)))
        units = self.units
        where = self._where
        for u in units:
            u.ext_vrs = u.ext_buf = u.ext_columns = None
        if inputs is not None:
            self._wire_external(inputs, len(steps) + 1)

        for i, u in enumerate(units):
            where[0], where[1] = i, start_time_s
            self._call(u, "fmi2SetupExperiment", start_time_s, u.fmu.setupExperiment, None, start_time_s, stop_time_s)
        self._apply_parameters()
        # initialisation in dataflow order: each component gets, before it leaves initialisation
        # mode, the initial outputs of the components before it (an FMU may start its state
        # from its inputs, e.g. IMUErrors in thermal equilibrium with the bay air); inputs from
        # components not yet initialised (the loop's closing connections) keep their start values
        ready: set[int] = set()
        for i, u in enumerate(units):
            where[0], where[1] = i, start_time_s
            self._call(u, "fmi2EnterInitializationMode", start_time_s, u.fmu.enterInitializationMode)
            self._set_initial_inputs(u, ready, start_time_s)
            if u.ext_vrs is not None:
                self._set_external(u, 0, start_time_s)
            self._call(u, "fmi2ExitInitializationMode", start_time_s, u.fmu.exitInitializationMode)
            self._get(u, start_time_s)
            ready.add(i)

        def take(row: int, t: float) -> None:
            times[row] = t
            for col, (i, slot) in enumerate(rec_slots):
                data[row, col] = units[i].out_buf[slot]

        take(0, start_time_s)
        gauss_seidel = self.algorithm == "gauss-seidel"
        try:
            self._loop(steps, n_full, every, start_time_s, step_s, stop_time_s, gauss_seidel, take, progress)
        except ComponentError as exc:  # keep what was computed up to the failure
            exc.partial = pd.DataFrame(data[: self._row + 1], index=pd.Index(times[: self._row + 1], name="time_s"),
                                       columns=record)
            raise
        row = self._row
        for u in units:
            try:
                u.fmu.terminate()
            except Exception:
                pass
        frame = pd.DataFrame(data[: row + 1], index=pd.Index(times[: row + 1], name="time_s"), columns=record)
        final = {name: float(data[row, col]) for col, name in enumerate(record)}
        return Result(frame, final, len(steps), _time.perf_counter() - wall0, step_s, stop_time_s)

    def _loop(self, steps, n_full, every, start_time_s, step_s, stop_time_s, gauss_seidel, take, progress):
        """The master's time loop; `self._row` counts the recorded rows."""
        units = self.units
        where = self._where  # where a crash happens (the beacon): unit index, time
        self._row = 0
        t = start_time_s
        for k, h in enumerate(steps):
            where[1] = t
            if gauss_seidel:
                for i, u in enumerate(units):
                    where[0] = i
                    self._set(u, t)
                    if u.ext_vrs is not None:
                        self._set_external(u, k + 1, t)
                    self._do_step(u, t, h)
                    self._get(u, t + h)
            else:
                for i, u in enumerate(units):
                    where[0] = i
                    self._set(u, t)
                    if u.ext_vrs is not None:
                        self._set_external(u, k, t)
                for i, u in enumerate(units):
                    where[0] = i
                    self._do_step(u, t, h)
                for i, u in enumerate(units):
                    where[0] = i
                    self._get(u, t + h)
            t = start_time_s + step_s * (k + 1) if k < n_full else stop_time_s
            if (k + 1) % every == 0 or k == len(steps) - 1:
                self._row += 1
                take(self._row, t)
            if progress is not None:
                progress(t)

    def close(self) -> None:
        for u in self.units:
            # fmi2FreeInstance only: fmpy's freeInstance() also dlcloses the library, and a
            # pythonfmu binary unloaded under a live interpreter can crash it at exit
            try:
                if getattr(u.fmu, "component", None):
                    u.fmu.fmi2FreeInstance(u.fmu.component)
                    u.fmu.component = None
            except Exception:
                pass
        self.units = []
        self._tmp.cleanup()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
