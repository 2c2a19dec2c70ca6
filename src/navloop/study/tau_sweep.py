"""The co-simulation runs of the lead-time sweep (`navloop.analysis.tau_sweep`): one run per
(maneuver, mode, tau), each reduced in its worker process by a function the caller passes."""
from __future__ import annotations

import math
import os

from navloop.study.runs import RunSpec, run

__all__ = ["run_sweep", "sweep_one"]


def sweep_one(reduce, maneuver_number: int, mode: str, tau_s: float, ssp: str, step_s: float) -> dict:
    """Worker: one co-simulation with lead time `tau_s`, its outcome as a row, plus what
    `reduce(frame, maneuver_number, tau_s, duration_s)` makes of the recorded frame (picklable)."""
    spec = RunSpec(maneuver_number, mode=mode, lead_time_s=float(tau_s), step_s=step_s)
    outcome, frame = run(spec, ssp)
    row = {"maneuver": int(maneuver_number), "mode": mode, "lead_time_s": float(tau_s),
           "status": outcome.status, "duration_s": float(outcome.duration_s),
           "seed": outcome.seed, "wall_time_s": outcome.wall_time_s,
           "terminal_error_m": outcome.terminal_error_m if outcome.terminal_error_m is not None else math.nan}
    if outcome.status != "ok" or frame is None:
        row["error"] = (outcome.error or {}).get("message", "no frame")
        return row
    row.update(reduce(frame, maneuver_number, float(tau_s), float(outcome.duration_s)))
    return row


def run_sweep(jobs: list[tuple], reduce, workers: int, progress: bool) -> list[dict]:
    """Run every job (maneuver, mode, tau_s, ssp, step_s) with `sweep_one` on `workers` spawned
    processes (Python FMUs hold the GIL); rows in job order, a failed run kept as a failed row."""
    def failed(job, exc):
        m, mode, tau, _, _ = job
        return {"maneuver": m, "mode": mode, "lead_time_s": tau, "status": "failed", "duration_s": math.nan,
                "terminal_error_m": math.nan, "error": f"{type(exc).__name__}: {exc}"}

    from tqdm import tqdm

    results: dict[int, dict] = {}
    workers = max(1, min(int(workers or os.cpu_count() or 1), len(jobs)))
    bar = tqdm(total=len(jobs), desc="lead-time sweep", unit="run", disable=not progress, dynamic_ncols=True)

    def done(job) -> None:
        bar.set_postfix_str(f"last: maneuver {job[0]}, {job[1]}, tau {job[2]:g} s", refresh=False)
        bar.update(1)

    if workers == 1:
        for i, job in enumerate(jobs):
            try:
                results[i] = sweep_one(reduce, *job)
            except Exception as exc:  # noqa: BLE001 -- one bad run must not lose the sweep
                results[i] = failed(job, exc)
            done(job)
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        ctx = multiprocessing.get_context("spawn")  # a fresh interpreter per worker: FMUs load cleanly
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futures = {pool.submit(sweep_one, reduce, *job): i for i, job in enumerate(jobs)}
            for fut in as_completed(futures):
                i = futures[fut]
                try:
                    results[i] = fut.result()
                except Exception as exc:  # noqa: BLE001
                    results[i] = failed(jobs[i], exc)
                done(jobs[i])
    bar.close()
    return [results[i] for i in range(len(jobs))]
