"""Loading an (untrusted) FMU: safe unpacking, the validated model description, the check
of an SSD component's connectors and parameters against the FMU's variables, and fmpy's
FMU object constructed so that calls into a pythonfmu binary hold the GIL.

`interface_problems` is the one interface check: the master runs it before instantiating a
component, `navloop swap` before putting a vendor FMU into an SSP.
"""
from __future__ import annotations

from pathlib import Path

from navloop.cosim.ssp import parse_xml, safe_extract
from navloop.errors import InputError

__all__ = ["fmi_logger_factory", "interface_problems", "load_holding_gil", "unpack_fmu"]


def unpack_fmu(fmu_path: Path, unzip: Path, where: str):
    """Extract an (untrusted) FMU safely into `unzip` and return its validated fmpy model
    description; refuses zip-slip, DTDs/XXE, invalid descriptions and anything that is not
    FMI 2.0 Co-Simulation, with one line naming `where`."""
    from fmpy import read_model_description

    safe_extract(fmu_path, unzip)
    md_file = unzip / "modelDescription.xml"
    if not md_file.is_file():
        raise InputError(where, "is not an FMU: no modelDescription.xml")
    parse_xml(md_file.read_bytes(), f"{where}: modelDescription.xml")  # refuses DTD/XXE first
    try:
        md = read_model_description(str(md_file), validate=True)
    except Exception as exc:  # fmpy raises several types for bad descriptions
        first = str(exc).strip().splitlines()
        raise InputError(f"{where}: modelDescription.xml", first[-1] if first else type(exc).__name__) from None
    if md.fmiVersion != "2.0" or md.coSimulation is None:
        raise InputError(where, "is not an FMI 2.0 Co-Simulation FMU")
    return md


def load_holding_gil(cls, **kwargs):
    """Construct an fmpy FMU object whose FMI functions keep the GIL during the call.

    fmpy loads the binary with ctypes.cdll, whose calls release the GIL.  A pythonfmu binary
    runs Python inside every call; holding the GIL across it (ctypes.pydll) keeps any other
    Python thread of the host (progress bars, Dask's client, a GUI) out of the interpreter
    while the FMU's Python code and its C++ wrapper run - one thread at a time, as pythonfmu
    expects.  Calls into compiled (non-Python) FMUs are not affected beyond that."""
    import ctypes

    import fmpy.fmi1 as fmi1

    saved = fmi1.cdll
    fmi1.cdll = ctypes.pydll
    try:
        return cls(**kwargs)
    finally:
        fmi1.cdll = saved


def fmi_logger_factory(sink: list[str]):
    from fmpy.fmi2 import fmi2CallbackLoggerTYPE

    def logger(component, instance_name, status, category, message):
        try:
            sink.append(message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message))
        except Exception:  # a logger must never raise into C
            pass
    return fmi2CallbackLoggerTYPE(logger)


def interface_problems(component, variables: dict, fmu_name: str, parameters: bool = False) -> list[str]:
    """Every mismatch between an SSD `component` and an FMU's `variables` ({name: fmpy
    ScalarVariable}), one message each, empty if none: a connector the FMU lacks, a connector
    whose causality differs from the FMU's, and (with `parameters`) a parameter that the
    component-level sets bind but the FMU lacks."""
    problems = []
    for k in component.connectors:
        v = variables.get(k.name)
        if v is None:
            problems.append(f"Connector {k.name!r}: the FMU {fmu_name} has no such variable")
        elif k.kind in ("input", "output") and v.causality != k.kind:
            problems.append(f"Connector {k.name!r}: declared {k.kind} but the FMU says {v.causality}")
    if parameters:
        for origin, p in component.parameters:
            if p.name not in variables:
                problems.append(f"parameter {p.name!r} (bound in {origin}): the FMU {fmu_name} has no such variable")
    return problems
