"""Any SSP through NavLoop's master: no maneuvers, no modes, no system-level sets.

`simulate` reads one system variant of an SSP (archive or directory) with the hardened
reader, applies its component-level parameter bindings (nothing else: what the SSD binds is
what runs) and steps it with `navloop.cosim.master.CoSimulation` at a fixed step.  The stop
time and the step default to the SSD's DefaultExperiment and its OSP FixedStepAlgorithm
annotation.  It records every Real output of every component, at every step.
"""
from __future__ import annotations

from pathlib import Path

from navloop.cosim.master import CoSimulation, Result
from navloop.cosim.ssp import SspPackage, read_ssd
from navloop.errors import InputError

__all__ = ["real_outputs", "simulate"]


def real_outputs(sim: CoSimulation) -> list[str]:
    """"Component.variable" of every Real output, in component then model-description order.

    Parameters
    ----------
    sim : CoSimulation
        A loaded co-simulation.

    Returns
    -------
    list of str
        ``"Component.variable"`` names.
    """
    return [f"{u.name}.{v.name}" for u in sim.units for v in u.variables.values()
            if v.causality == "output" and v.type == "Real"]


def simulate(ssp: Path | str, stop_time_s: float | None = None, step_s: float | None = None,
             algorithm: str = "gauss-seidel", variant: str | None = None, progress=None) -> tuple[Result, dict]:
    """Run `ssp` and return (the master's Result, a summary of what ran).

    Parameters
    ----------
    ssp : Path or str
        An ``.ssp`` archive or an SSP directory.
    stop_time_s : float, optional
        Stop time, s (default: the SSD's DefaultExperiment stopTime).
    step_s : float, optional
        Communication step, s (default: the SSD's OSP FixedStepAlgorithm baseStepSize).
    algorithm : str, optional
        ``gauss-seidel`` (default) or ``jacobi``.
    variant : str, optional
        System variant (default: the full system).
    progress : callable, optional
        Passed to `CoSimulation.run`.

    Returns
    -------
    (Result, dict)
        The master's result (every Real output at every step) and a summary: ssp, system, ssd,
        components, connection and bound-parameter counts, algorithm, start/stop/step in s, steps.

    Raises
    ------
    InputError
        The SSD gives no stop time or step and none was passed, or the reader or master refuses
        the package.
    """
    with SspPackage(ssp) as package:
        structure = read_ssd(package, variant)
        where = f"{package.path}: {structure.file.name}"
        stop = structure.stop_time_s if stop_time_s is None else stop_time_s
        step = structure.step_size_s if step_s is None else step_s
        if stop is None:
            raise InputError(where, "has no DefaultExperiment stopTime: give --stop")
        if step is None:
            raise InputError(where, "has no OSP FixedStepAlgorithm baseStepSize: give --step")
        with CoSimulation(package, structure, None, algorithm=algorithm) as sim:
            record = real_outputs(sim)
            result = sim.run(stop, step, record, start_time_s=structure.start_time_s, progress=progress)
        summary = {"ssp": str(package.path), "system": structure.name, "ssd": structure.file.name,
                   "components": [c.name for c in structure.components],
                   "connections": len(structure.connections),
                   "bound_parameters": sum(len(c.parameters) for c in structure.components),
                   "algorithm": algorithm, "start_time_s": structure.start_time_s, "stop_time_s": stop,
                   "step_s": step, "steps": result.steps}
    return result, summary
