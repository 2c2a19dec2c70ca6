"""Helpers shared by the interop tests."""
from __future__ import annotations

from pathlib import Path


def real_outputs(folder: Path) -> list[int]:
    """Value references of the FMU's Real outputs, in description order."""
    from fmpy import read_model_description

    md = read_model_description(str(folder / "modelDescription.xml"))
    return [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]


def fmpy_slave(folder: Path, name: str, instance_name: str | None = None):
    """fmpy's FMU2Slave on an unpacked FMU (not yet instantiated)."""
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(folder / "modelDescription.xml"))
    return FMU2Slave(guid=md.guid, unzipDirectory=str(folder), modelIdentifier=md.coSimulation.modelIdentifier,
                     instanceName=instance_name or name)


def logger_into(sink: list):
    """An fmi2CallbackFunctions whose logger appends (status, category, message) to `sink`."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    def logger(env, instance, status, category, message):
        sink.append((status, (category or b"").decode(), message.decode()))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return cb
