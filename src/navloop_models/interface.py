"""The one helper the thin pythonfmu adapters share (no pythonfmu import here): an interface table per FMU.

Each adapter lists its variables once, as `Var` rows (name, causality, variability, unit,
description, seed equation).  `register` declares them to pythonfmu; the build step reads
the same rows to add units to modelDescription.xml (pythonfmu cannot), and the tests
check each FMU's README interface table against them.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["parameter_values", "register", "set_defaults", "Var"]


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
