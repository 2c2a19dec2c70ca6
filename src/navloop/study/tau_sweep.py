"""The co-simulation runs of the lead-time sweep (`navloop.analysis.tau_sweep`): one run per
(maneuver, mode, tau), each reduced in its own process by a function the caller passes.

The runs go through the campaign's machinery (`navloop.cosim.isolation.run_jobs` on
`navloop.study.runs.isolated_context`): a fresh process per run forked from the preloaded
server, at most `workers` at a time, each with the run's wall-clock limit; a crash, a hang or
an exception is that run's row only.  The recorded frame never leaves the run's process: only
what `reduce` keeps of it travels back.
"""
from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence

from navloop.study.runs import (
    RunSpec,
    default_timeout_s,
    isolated_context,
    outcome_of_job,
    run_here,
)

__all__ = ["SweepJob", "run_sweep", "sweep_one"]

#: one sweep run: (maneuver number, mode, lead time tau in s, SSP path, communication step in s)
SweepJob = tuple[int, str, float, str, float]


def _spec(maneuver_number: int, mode: str, tau_s: float, step_s: float) -> RunSpec:
    return RunSpec(int(maneuver_number), mode=mode, lead_time_s=float(tau_s), step_s=float(step_s))


def _row(maneuver_number: int, mode: str, tau_s: float, outcome) -> dict:
    """The outcome of one sweep run as the first columns of its row."""
    return {"maneuver": int(maneuver_number), "mode": mode, "lead_time_s": float(tau_s),
            "status": outcome.status, "duration_s": float(outcome.duration_s),
            "seed": outcome.seed, "wall_time_s": outcome.wall_time_s,
            "terminal_error_m": outcome.terminal_error_m if outcome.terminal_error_m is not None else math.nan}


def sweep_one(reduce: Callable, maneuver_number: int, mode: str, tau_s: float, ssp: str, step_s: float,
              beacon=None) -> dict:
    """One co-simulation with lead time `tau_s`, in the calling process (a job's own process).

    Parameters
    ----------
    reduce : callable
        ``reduce(frame, maneuver_number, tau_s, duration_s) -> dict``, a module-level
        (picklable) function; what it returns is added to the row.  Not called for a run
        that did not finish.
    maneuver_number : int
        Maneuver of seed Table 3 (1-12).
    mode : str
        Compensation mode (`navloop.study.runs.MODES`).
    tau_s : float
        Lead time of the guidance, s.
    ssp : str
        Path of the SSP (``build/NavLoop.ssp``).
    step_s : float
        Communication step, s.
    beacon : navloop.cosim.isolation.Beacon, optional
        Where the run is, for the parent to read after a crash (`run_jobs` passes it).

    Returns
    -------
    dict
        maneuver, mode, lead_time_s, status, duration_s, seed, wall_time_s, terminal_error_m
        (the run's `RunOutcome`), an ``error`` message when the run failed, else what
        `reduce` returned.

    Raises
    ------
    navloop.errors.InputError
        A bad spec or a missing SSP (`navloop.study.runs.run_here`).
    """
    outcome, frame = run_here(_spec(maneuver_number, mode, tau_s, step_s), ssp, beacon=beacon)
    row = _row(maneuver_number, mode, tau_s, outcome)
    if outcome.status != "ok" or frame is None:
        row["error"] = (outcome.error or {}).get("message", "no frame")
        return row
    row.update(reduce(frame, maneuver_number, float(tau_s), float(outcome.duration_s)))
    return row


def run_sweep(jobs: Sequence[SweepJob], reduce: Callable, workers: int, progress: bool,
              run_timeout_s: float | None = None) -> list[dict]:
    """Run every job with `sweep_one`, each in a process of its own, at most `workers` at a time.

    Parameters
    ----------
    jobs : sequence of (int, str, float, str, float)
        (maneuver, mode, tau_s, ssp, step_s) per run (`SweepJob`).
    reduce : callable
        Passed to `sweep_one`: reduces a finished run's frame in its process.
    workers : int
        Runs at a time (0 or None: one per CPU; Python FMUs hold the GIL, so processes, not threads).
    progress : bool
        A tqdm bar on stderr.
    run_timeout_s : float, optional
        Wall-clock limit of each run, s (default: `navloop.study.runs.default_timeout_s`).

    Returns
    -------
    list of dict
        One row per job, in job order.  A run that failed, raised, crashed or timed out keeps
        its row with that status, NaN terminal error and an ``error`` message.
    """
    from tqdm import tqdm

    from navloop.cosim.isolation import Job, run_jobs

    jobs = list(jobs)
    specs = [_spec(m, mode, tau, step) for m, mode, tau, _, step in jobs]
    results: dict[int, dict] = {}
    bar = tqdm(total=len(jobs), desc="lead-time sweep", unit="run", disable=not progress, dynamic_ncols=True)

    def done(result) -> None:
        i = int(result.key)
        m, mode, tau, _, _ = jobs[i]
        if result.status == "ok":
            results[i] = result.value
        elif result.status == "raised":  # one bad run must not lose the sweep
            exc = result.value
            results[i] = {"maneuver": int(m), "mode": mode, "lead_time_s": float(tau), "status": "failed",
                          "duration_s": math.nan, "terminal_error_m": math.nan,
                          "error": f"{type(exc).__name__}: {exc}"}
        else:  # crashed or timed out: status, component and time from the job's beacon
            outcome = outcome_of_job(specs[i], result)
            results[i] = _row(m, mode, tau, outcome) | {"error": result.message}
        bar.set_postfix_str(f"last: maneuver {m}, {mode}, tau {tau:g} s", refresh=False)
        bar.update(1)

    try:
        run_jobs([Job(str(i), sweep_one, (reduce, *job), run_timeout_s or default_timeout_s(specs[i]))
                  for i, job in enumerate(jobs)], max(1, int(workers or os.cpu_count() or 1)), isolated_context(), done)
    finally:
        bar.close()
    return [results[i] for i in range(len(jobs))]
