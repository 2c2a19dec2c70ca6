"""The one helper the thin pythonfmu adapters share (no pythonfmu import here): an interface table per FMU.

Each adapter lists its variables once, as `Var` rows (name, causality, variability, unit,
description, seed equation).  `register` declares them to pythonfmu; the build step reads
the same rows to add units to modelDescription.xml (pythonfmu cannot), and the tests
check each FMU's README interface table against them.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["DEFAULTS_FILE", "parameter_values", "register", "set_defaults", "start_values", "Var"]


@dataclass(frozen=True)
class Var:
    name: str
    causality: str  # parameter | input | output
    unit: str
    description: str
    seed_eq: str = ""
    type: str = "Real"  # Real | Integer | Boolean | String
    variability: str = ""  # default: fixed for parameters, discrete for non-Real, else continuous
    min: float | None = None  # declared range (written into modelDescription.xml by the build)
    max: float | None = None

    @property
    def resolved_variability(self) -> str:
        if self.variability:
            return self.variability
        if self.causality == "parameter":
            return "fixed"
        if self.type != "Real":
            return "discrete"
        return "continuous"


def register(slave, variables: list[Var], pythonfmu) -> None:
    """Declare every row of `variables` on a pythonfmu Fmi2Slave (attributes must exist).

    `pythonfmu` is the pythonfmu module, passed in by the adapter: `navloop_models` imports
    nothing of an FMI host or exporter."""
    classes = {"Real": pythonfmu.Real, "Integer": pythonfmu.Integer, "Boolean": pythonfmu.Boolean,
               "String": pythonfmu.String}
    for v in variables:
        slave.register_variable(classes[v.type](
            v.name,
            causality=getattr(pythonfmu.Fmi2Causality, v.causality),
            variability=getattr(pythonfmu.Fmi2Variability, v.resolved_variability),
            description=v.description + (f" [seed eq. {v.seed_eq}]" if v.seed_eq else ""),
        ))


def set_defaults(slave, variables: list[Var], defaults: dict[str, object]) -> None:
    """Give every declared variable its start value as an attribute (pythonfmu reads it)."""
    for v in variables:
        value = defaults.get(v.name, 0.0 if v.type == "Real" else (False if v.type == "Boolean" else
                                                                   (0 if v.type == "Integer" else "")))
        setattr(slave, v.name, value)


def parameter_values(slave, variables: list[Var]) -> dict[str, object]:
    return {v.name: getattr(slave, v.name) for v in variables if v.causality == "parameter"}


#: the component-level parameter set of the SSP (`ssp/components/<Name>.ssv`) that
#: `navloop build` bundles into each FMU's resources/ under this name
DEFAULTS_FILE = "navloop_defaults.ssv"


def start_values(core_defaults: dict[str, object], resources: str | None,
                 input_starts: dict[str, str] | None = None) -> dict[str, object]:
    """The FMU's start values: its core's defaults, overlaid with the bundled component-level
    set (`DEFAULTS_FILE` in `resources`), so that the FMU alone, and the SSP in a host that
    ignores parameter bindings, fly the documented default case (maneuver 1, mode both).

    `input_starts` {input: parameter} starts an input at a parameter's value (the Aircraft's
    commands at the trimmed actuator state: alone, with no inputs set, it flies steadily).

    The file is the one `navloop build` copied from the SSP sources into this FMU, not user
    input, so the standard library's parser is enough here (no defusedxml inside an FMU)."""
    import os
    from xml.etree import ElementTree as ET

    out = dict(core_defaults)
    path = os.path.join(resources, DEFAULTS_FILE) if resources else None
    if not path or not os.path.isfile(path):
        return _with_input_starts(out, input_starts)
    ns = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
    convert = {"Real": float, "Integer": int, "Boolean": lambda s: s in ("true", "1"), "String": str}
    for p in ET.parse(path).getroot().iter(ns + "Parameter"):
        for kind, conv in convert.items():
            v = p.find(ns + kind)
            if v is not None:
                out[p.get("name")] = conv(v.get("value"))
                break
    return _with_input_starts(out, input_starts)


def _with_input_starts(values: dict[str, object], input_starts: dict[str, str] | None) -> dict[str, object]:
    for name, parameter in (input_starts or {}).items():
        values[name] = values[parameter]
    return values
