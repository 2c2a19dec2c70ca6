"""The time loop: the communication grid and fixed-step Gauss-Seidel or Jacobi stepping.

Gauss-Seidel (default) steps the components one after the other in the order of the SSD's
Elements - the loop order - each fed the newest outputs of its sources; Jacobi steps every
component from the outputs of the previous communication point (what libcosim's fixed-step
master does).  The last step is shortened to land on the stop time exactly.  External input
tables behave like a source stepped before all others: in Gauss-Seidel the step from t_k to
t_k+1 sees row k+1, in Jacobi row k.
"""
from __future__ import annotations

import math

__all__ = ["run_loop", "time_grid"]


def time_grid(start_time_s: float, stop_time_s: float, step_s: float) -> tuple[list[float], int]:
    """The communication steps from start to stop.

    Returns
    -------
    steps : list of float
        Every step length, s: `step_s`, and a shorter last one where the span is not a
        whole number of steps.
    n_full : int
        How many full steps.

    Parameters
    ----------
    start_time_s, stop_time_s : float
        Span of the run, s.
    step_s : float
        Communication step, s.
    """
    span = stop_time_s - start_time_s
    n_full = int(math.floor(span / step_s + 1e-9))
    steps = [step_s] * n_full
    rest = span - n_full * step_s
    if rest > 1e-9 * step_s:
        steps.append(rest)
    return steps, n_full


def run_loop(units: list, steps: list[float], n_full: int, every: int, start_time_s: float, step_s: float,
             stop_time_s: float, gauss_seidel: bool, recorder, progress, where) -> None:
    """Step every unit through `steps`, recording every `every` steps and at the end.

    Parameters
    ----------
    units : list of navloop.cosim.unit.Unit
        Initialised (`navloop.cosim.initialisation.initialise`).
    steps, n_full
        From `time_grid`.
    every : int
        Record every this many steps (and the last).
    gauss_seidel : bool
        Gauss-Seidel, else Jacobi (module docstring).
    recorder : navloop.cosim.recorder.Recorder
    progress : callable or None
        Called with the simulation time after each step (the compiled loop: after each recording
        point's steps).
    where : list
        The crash beacon: ``where[0]`` unit index, ``where[1]`` time.

    Raises
    ------
    navloop.cosim.unit.ComponentError
        Any failing call; the recorder holds the rows up to the failure.
    """
    from navloop.cosim.native_loop import native_loop

    compiled = native_loop(units)  # the same loop in C (navloop.cosim.native_loop), else this one
    if compiled is not None:
        compiled.run(steps, n_full, every, start_time_s, step_s, stop_time_s, gauss_seidel, recorder, progress, where)
        return
    take = recorder.take
    last = len(steps) - 1
    # plain tuples of the bound methods: the loop is the master's own cost per step
    plan = [(i, u.set_inputs, u.do_step, u.get_outputs, u.set_external if u.ext_vrs is not None else None)
            for i, u in enumerate(units)]
    t = start_time_s
    for k, h in enumerate(steps):
        where[1] = t
        if gauss_seidel:
            t_end = t + h
            for i, set_inputs, do_step, get_outputs, set_external in plan:
                where[0] = i
                set_inputs(units, t)
                if set_external is not None:
                    set_external(k + 1, t)
                do_step(t, h)
                get_outputs(t_end)
        else:
            for i, set_inputs, _step, _get, set_external in plan:
                where[0] = i
                set_inputs(units, t)
                if set_external is not None:
                    set_external(k, t)
            for i, _set, do_step, _get, _ext in plan:
                where[0] = i
                do_step(t, h)
            t_end = t + h
            for i, _set, _step, get_outputs, _ext in plan:
                where[0] = i
                get_outputs(t_end)
        t = start_time_s + step_s * (k + 1) if k < n_full else stop_time_s
        if (k + 1) % every == 0 or k == last:
            take(units, t)
        if progress is not None:
            progress(t)
