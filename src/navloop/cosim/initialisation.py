"""Initialisation: setup, parameters, then each component through initialisation mode in dataflow order.

One job, in FMI's order: fmi2SetupExperiment for every component, the bound parameters
(`navloop.cosim.binding.apply_parameters`), then component by component in the SSD's order:
enter initialisation mode, the initial outputs of the components before it as inputs (an FMU
may start its state from its inputs, e.g. IMUErrors in thermal equilibrium with the bay air),
an external input table's row 0, exit initialisation mode, read its outputs.  Inputs from
components not yet initialised (the loop's closing connections) keep their start values.
"""
from __future__ import annotations

__all__ = ["initialise"]


def initialise(units: list, start_time_s: float, stop_time_s: float, apply_parameters, where) -> None:
    """Bring every unit from instantiated to stepping (module docstring).

    Parameters
    ----------
    units : list of navloop.cosim.unit.Unit
        Wired (`navloop.cosim.wiring.wire`), in the SSD's order.
    start_time_s, stop_time_s : float
        The experiment, s.
    apply_parameters : callable
        Sets the bound parameters (called between setup and initialisation mode).
    where : list
        The crash beacon: ``where[0]`` unit index, ``where[1]`` time.

    Raises
    ------
    navloop.cosim.unit.ComponentError
        Any failing call or non-finite initial output.
    """
    for i, u in enumerate(units):
        where[0], where[1] = i, start_time_s
        u.call("fmi2SetupExperiment", start_time_s, u.fmu.setupExperiment, None, start_time_s, stop_time_s)
    apply_parameters()
    ready: set[int] = set()
    for i, u in enumerate(units):
        where[0], where[1] = i, start_time_s
        u.call("fmi2EnterInitializationMode", start_time_s, u.fmu.enterInitializationMode)
        u.set_initial_inputs(units, ready, start_time_s)
        if u.ext_vrs is not None:
            u.set_external(0, start_time_s)
        u.call("fmi2ExitInitializationMode", start_time_s, u.fmu.exitInitializationMode)
        u.get_outputs(start_time_s)
        ready.add(i)
