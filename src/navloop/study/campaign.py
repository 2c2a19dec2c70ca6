"""Campaigns: many runs in parallel processes (or on a Dask cluster), kept run by run.

Every finished run is written to `<out>/runs/<key>.json` the moment it arrives, so a
campaign that is interrupted, or in which one run fails, loses nothing: rerunning the
same campaign skips the runs already finished and retries the failed ones.  Beside each
finished record, `<key>.track.csv` keeps the run's flight in local metres with its INS error
(`navloop.study.tracks`, recorded every 1 s; what the campaign report's thumbnails draw).

Executors: `processes` (default: `workers` processes at a time, a fresh one per run forked
from a preloaded server; Python FMUs hold the GIL, so threads would not help) or `dask` (a
`dask.distributed` cluster: pass its scheduler address, or nothing for a local cluster of
`workers` single-threaded processes).  The local cluster's workers are started non-daemonic
(`distributed.worker.daemon: False`), so there too every run forks its own fresh process;
workers of a remote cluster should be started the same way (`DASK_DISTRIBUTED__WORKER__DAEMON=False`
in their environment), or else their runs share the worker process.  Runs are
independent, so both give bit-identical results.
"""
from __future__ import annotations

import json
import os
from functools import cache
from pathlib import Path

from navloop.study.runs import RunOutcome, RunSpec, run

__all__ = ["load_finished", "run_campaign"]


def _track(spec: RunSpec, outcome: RunOutcome, frame):
    """The run's flight in local metres for the report's thumbnails (navloop.study.tracks), or None."""
    if frame is None or outcome.status != "ok":
        return None
    from navloop.study.maneuvers import maneuver
    from navloop.study.tracks import track_frame

    return track_frame(frame, maneuver(spec.maneuver))


def _run_one(spec: RunSpec, ssp: str):
    """One run in this (worker) process; workers are fresh per run (see `run_campaign`).
    Returns (JSON record, track frame or None)."""
    outcome, frame = run(spec, ssp, keep_frame=True, isolate=False)
    outcome.isolated = True  # the pool's worker is this run's own process
    return outcome.as_json(), _track(spec, outcome, frame)


def _run_one_isolated(spec: RunSpec, ssp: str):
    """One run on a Dask worker: in a fresh child where the worker may fork, else in place."""
    outcome, frame = run(spec, ssp, keep_frame=True, isolate=True)
    return outcome.as_json(), _track(spec, outcome, frame)


def track_path(run_dir: Path, spec: RunSpec) -> Path:
    """Where a finished run's track (time, local metres, INS error; navloop.study.tracks) is kept."""
    return Path(run_dir) / f"{spec.key}.track.csv"


def record_path(run_dir: Path, spec: RunSpec) -> Path:
    """The JSON record of a run: `<key>.json` when it finished, `<key>.failed.json` when it failed."""
    ok = Path(run_dir) / f"{spec.key}.json"
    return ok if ok.is_file() else Path(run_dir) / f"{spec.key}.failed.json"


@cache
def _program_duration_s(number: int) -> float:
    from navloop.study.maneuvers import maneuver, parameter_set

    return parameter_set(maneuver(number))["PursuitGuidance.duration_s"]


def _expected_steps(spec: RunSpec) -> float:
    """Communication steps a run will take (its program duration / step), for scheduling."""
    duration_s = dict(spec.overrides).get("PursuitGuidance.duration_s")
    return (duration_s if duration_s is not None else _program_duration_s(spec.maneuver)) / spec.step_s


def _write_atomic(path: Path, payload: dict) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(payload, indent=1, sort_keys=True))
    tmp.replace(path)


def load_finished(run_dir: Path, specs: list[RunSpec]) -> dict[str, dict]:
    done = {}
    for spec in specs:
        path = run_dir / f"{spec.key}.json"
        if path.is_file():
            try:
                done[spec.key] = json.loads(path.read_text())
            except (OSError, json.JSONDecodeError):
                pass  # a damaged record is simply run again
    return done


def run_campaign(specs: list[RunSpec], ssp: Path | str, out_dir: Path, workers: int | None = None,
                 executor: str = "processes", scheduler: str | None = None, progress: bool = True) -> list[dict]:
    """Run every spec not already finished in `out_dir`; return all outcomes in spec order."""
    from tqdm import tqdm

    run_dir = Path(out_dir) / "runs"
    run_dir.mkdir(parents=True, exist_ok=True)
    results = load_finished(run_dir, specs)
    # longest first (LPT scheduling): a long run started last would leave the other workers idle
    todo = sorted((s for s in specs if s.key not in results), key=_expected_steps, reverse=True)
    workers = max(1, workers or os.cpu_count() or 1)
    bar = tqdm(total=len(specs), initial=len(specs) - len(todo), desc="campaign", unit="run", disable=not progress,
               dynamic_ncols=True)

    def keep(spec: RunSpec, payload: dict, track=None) -> None:
        results[spec.key] = payload
        if payload.get("status") == "ok":
            if track is not None:
                from navloop.study.tracks import write_track

                write_track(track, track_path(run_dir, spec))
            _write_atomic(run_dir / f"{spec.key}.json", payload)
            (run_dir / f"{spec.key}.failed.json").unlink(missing_ok=True)
        else:
            _write_atomic(run_dir / f"{spec.key}.failed.json", payload)
        bar.update(1)

    def failure(spec: RunSpec, exc: BaseException) -> dict:
        return RunOutcome(spec.maneuver, spec.mode, spec.variant, None, float("nan"), spec.step_s,
                          status="failed", error={"component": None, "variable": None, "time_s": None,
                                                  "message": f"{type(exc).__name__}: {exc}"}).as_json()

    try:
        if not todo:
            pass
        elif executor == "dask":
            import dask
            from dask.distributed import Client, LocalCluster, as_completed

            cluster = None
            if scheduler:
                client = Client(scheduler)
            else:
                # non-daemonic workers may fork, so each run gets its own fresh process there too
                with dask.config.set({"distributed.worker.daemon": False}):
                    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                           dashboard_address=None)
                client = Client(cluster)
            try:
                futures = {client.submit(_run_one_isolated, s, str(ssp), pure=False): s for s in todo}
                for fut in as_completed(futures):
                    spec = futures[fut]
                    try:
                        keep(spec, *fut.result())
                    except Exception as exc:  # a worker crash must not lose the other runs
                        keep(spec, failure(spec, exc))
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
        else:
            from concurrent.futures import ProcessPoolExecutor
            from concurrent.futures import as_completed as done_first

            from navloop.cosim.process import hard_exit_at_shutdown
            from navloop.study.runs import isolated_context

            # a fresh worker per run, forked from a clean preloaded server: FMU binaries are
            # never loaded twice in one process (navloop.study.runs.run), and a crash of one
            # run cannot break the pool for the others
            with ProcessPoolExecutor(max_workers=workers, mp_context=isolated_context(), max_tasks_per_child=1,
                                     initializer=hard_exit_at_shutdown) as pool:
                futures = {pool.submit(_run_one, s, str(ssp)): s for s in todo}
                for fut in done_first(futures):
                    spec = futures[fut]
                    try:
                        keep(spec, *fut.result())
                    except Exception as exc:
                        keep(spec, failure(spec, exc))
    finally:
        bar.close()
    return [results[s.key] for s in specs if s.key in results]
