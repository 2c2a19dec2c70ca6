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

import functools
import json
import math
import os
from pathlib import Path

from navloop.errors import InputError
from navloop.outputs import dumps, printable
from navloop.study.runs import RunOutcome, RunSpec, default_timeout_s, expected_steps, program_duration_s, run

__all__ = ["CampaignLock", "CampaignOutcomes", "load_finished", "record_path", "run_campaign", "shared_fmus",
           "validated_inputs",
           "track_path"]


def _track(spec: RunSpec, outcome: RunOutcome, frame):
    """The run's flight in local metres for the report's thumbnails (navloop.study.tracks), or None."""
    if frame is None or outcome.status != "ok":
        return None
    from navloop.study.maneuvers import maneuver
    from navloop.study.tracks import track_frame

    return track_frame(frame, maneuver(spec.maneuver))


def _run_job(spec: RunSpec, ssp: str, unpacked=None, validated=(), beacon=None, track_file: str | None = None):
    """One run in its own process (navloop.cosim.isolation): (JSON record, track frame or None).
    `unpacked`: the campaign's shared unpacked FMU set (`shared_fmus`); `validated`: the SSP
    documents the campaign's parent validated (`validated_inputs`), not validated again here;
    `track_file`: write the track there (CSV, `navloop.study.tracks.write_track`) and return
    its path instead of the frame (the parent moves it into place)."""
    from navloop.cosim.ssp import trust_validated
    from navloop.study.runs import run_in_child

    trust_validated(validated)
    outcome, frame = run_in_child(spec, ssp, 1.0, False, True, beacon=beacon, unpacked=unpacked)
    outcome.isolated = True
    track = _track(spec, outcome, frame)
    if track is not None and track_file is not None:
        from navloop.study.tracks import write_track

        write_track(track, track_file)
        track = Path(track_file)
    return outcome.as_json(), track


def worker_ssp(ssp: str, ssp_sha256: str | None = None, ssp_bytes: bytes | None = None) -> str:
    """The SSP a (remote) Dask worker runs: `ssp` where this machine has that very file (same
    SHA-256), else the campaign's bytes shipped with the task, written once per content into
    this machine's temporary folder; without bytes, `ssp` as given (the run reports it missing)."""
    import tempfile

    from navloop.cosim.fmu_set import file_sha256

    path = Path(ssp)
    if ssp_sha256 is None or (path.is_file() and file_sha256(path) == ssp_sha256):
        return ssp
    if ssp_bytes is None:
        return ssp
    local = Path(tempfile.gettempdir()) / f"navloop_ssp_{ssp_sha256[:16]}.ssp"
    if not (local.is_file() and file_sha256(local) == ssp_sha256):
        with tempfile.NamedTemporaryFile("wb", dir=local.parent, prefix=local.name + ".", delete=False) as f:
            f.write(ssp_bytes)
        os.replace(f.name, local)
    return str(local)


def _run_one_isolated(spec: RunSpec, ssp: str, ssp_sha256: str | None = None, ssp_bytes: bytes | None = None):
    """One run on a Dask worker: in a fresh child where the worker may fork (from this worker's
    own unpacked FMU set and validation record, `_worker_inputs`, as a local campaign's runs),
    else in place; the SSP shipped with the task where the worker does not have the
    campaign's (`worker_ssp`)."""
    import multiprocessing

    local = worker_ssp(ssp, ssp_sha256, ssp_bytes)
    if multiprocessing.current_process().daemon:  # a daemonic worker cannot fork: in place
        outcome, frame = run(spec, local, keep_frame=True, isolate=True)
        return outcome.as_json(), _track(spec, outcome, frame)
    from navloop.cosim.isolation import Job, run_jobs
    from navloop.study.runs import isolated_context, outcome_of_job, validate_spec

    validate_spec(spec)
    unpacked, validated = _worker_inputs(spec, local)
    results = []
    run_jobs([Job("run", _run_job, (spec, local, unpacked, validated), default_timeout_s(spec))], 1,
             isolated_context(), results.append)
    result = results[0]
    if result.status == "raised":
        raise result.value
    if result.status == "ok":
        return result.value
    return outcome_of_job(spec, result).as_json(), None


#: per Dask worker process: SSP SHA-256 -> the UnpackedFmus of its FMUs (removed at exit)
_WORKER_SETS: dict = {}


def _worker_inputs(spec: RunSpec, ssp: str):
    """The unpacked FMU set (one per SSP content, kept for the worker's life) and the
    validation record for `spec` in this worker process: after the first runs, a run forks
    with nothing left to unpack or validate, as in a local campaign.  (None, record) when the
    SSP cannot be read here (the run reports why)."""
    from navloop.cosim.fmu_set import file_sha256

    try:
        sha = file_sha256(Path(ssp))
    except OSError:
        return None, validated_inputs([spec], ssp)
    fmus = _WORKER_SETS.get(sha)
    if fmus is None:
        fmus = shared_fmus([spec], ssp)
        if fmus is not None:
            import atexit

            _WORKER_SETS[sha] = fmus
            atexit.register(fmus.cleanup)
    elif spec.variant not in fmus.variants:
        grown = shared_fmus([spec], ssp, into=fmus)  # another system variant: its FMUs too
        fmus = grown if grown is not None else fmus
    return fmus, validated_inputs([spec], ssp)


def track_path(run_dir: Path, key: str) -> Path:
    """Where a finished run's track (time, local metres, INS error; navloop.study.tracks) is kept;
    `key` is the run's identity (navloop.study.identity, the "key" of its record).

    Parameters
    ----------
    run_dir : path-like
        The campaign's ``runs`` folder.
    key : str
        The run's identity.

    Returns
    -------
    pathlib.Path
        ``<run_dir>/<key>.track.csv``.
    """
    return Path(run_dir) / f"{key}.track.csv"


def _partial_track(run_dir: Path, key: str) -> Path:
    # where a run's process writes its track before the parent moves it to `track_path`
    return Path(run_dir) / f"{key}.track.csv.part"


def record_path(run_dir: Path, key: str) -> Path:
    """The JSON record of a run: `<key>.json` when it finished, `<key>.failed.json` when it failed.

    Parameters
    ----------
    run_dir : path-like
        The campaign's ``runs`` folder.
    key : str
        The run's identity.

    Returns
    -------
    pathlib.Path
        The finished record if there is one, else the failed record's path.
    """
    ok = Path(run_dir) / f"{key}.json"
    return ok if ok.is_file() else Path(run_dir) / f"{key}.failed.json"


def _write_atomic(path: Path, payload: dict) -> None:
    """Write JSON (never bare NaN: navloop.outputs.dumps) through a temporary file of a unique
    name in the same folder, then rename: readers see the old record or the new, and two
    writers never share a temporary file."""
    import tempfile

    text = dumps(payload, indent=1, sort_keys=True)
    with tempfile.NamedTemporaryFile("w", dir=path.parent, prefix=path.name + ".", suffix=".tmp",
                                     delete=False) as f:
        tmp = Path(f.name)
        try:
            f.write(text)
        except BaseException:
            f.close()
            tmp.unlink(missing_ok=True)
            raise
    try:
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


class CampaignLock:
    """An exclusive lock on a campaign's output folder (`<out>/runs/.lock`, fcntl.flock): a
    second campaign into the same folder waits for the first (`wait=True`) or is refused with
    one line.  The lock goes with the process, however it ends (the kernel drops it).

    Parameters
    ----------
    run_dir : path-like
        The campaign's ``runs`` folder (it must exist).
    wait : bool
        Wait for another campaign's lock instead of refusing.

    Raises
    ------
    navloop.errors.InputError
        On entering, when another campaign holds the lock and `wait` is false.
    """

    def __init__(self, run_dir: Path, wait: bool = False):
        self.path, self.wait, self._file = Path(run_dir) / ".lock", wait, None

    def __enter__(self):
        import fcntl

        self._file = open(self.path, "a+")
        try:
            fcntl.flock(self._file, fcntl.LOCK_EX | (0 if self.wait else fcntl.LOCK_NB))
        except BlockingIOError:
            self._file.close()
            raise InputError(str(self.path.parent.parent), "another campaign is writing into this folder "
                                                          "(wait for it, or choose another --out)") from None
        return self

    def __exit__(self, *exc):
        self._file.close()  # closing releases the lock


def _is_finished_record(payload, key: str) -> bool:
    """A record of a finished run, of the shape `run_campaign` writes, for this identity."""
    if not isinstance(payload, dict) or payload.get("key") != key or payload.get("status") != "ok":
        return False
    value = payload.get("terminal_error_m")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return False
    return isinstance(payload.get("maneuver"), int) and isinstance(payload.get("spec"), dict)


def load_finished(run_dir: Path, keys: dict[str, RunSpec]) -> dict[str, dict]:
    """The finished runs among `keys` ({identity: spec}) recorded in `run_dir`.  A damaged
    record, or one of another shape (valid JSON, wrong content), is not finished: run again.

    Parameters
    ----------
    run_dir : pathlib.Path
        The campaign's ``runs`` folder.
    keys : dict
        {identity: navloop.study.runs.RunSpec}.

    Returns
    -------
    dict
        {identity: record} of the finished runs.
    """
    done = {}
    for key in keys:
        path = run_dir / f"{key}.json"
        if path.is_file():
            try:
                payload = json.loads(path.read_text())
            except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError):
                continue
            if _is_finished_record(payload, key):
                done[key] = payload
    return done


def shared_fmus(specs: list[RunSpec], ssp: Path | str, into=None):
    """The SSP archive and the FMUs of every system variant `specs` use, unpacked once for all
    the campaign's runs (`navloop.cosim.fmu_set.UnpackedFmus`; the caller removes it with
    `cleanup()`), or None when the SSP cannot be read here (each run then reports its own problem).

    Parameters
    ----------
    specs : list of navloop.study.runs.RunSpec
        The runs (their variants decide which FMUs).
    ssp : path-like
        The SSP.
    into : navloop.cosim.fmu_set.UnpackedFmus, optional
        A set to add to (its archives are not unpacked again), else a new one.

    Returns
    -------
    navloop.cosim.fmu_set.UnpackedFmus or None
        The unpacked set, or None.
    """
    from navloop.cosim.budget import ResourceBudget
    from navloop.cosim.fmu_set import UnpackedFmus
    from navloop.cosim.ssp import SspPackage, read_ssd

    fmus = UnpackedFmus() if into is None else into
    try:
        if Path(ssp).is_file():
            fmus.add_archive(Path(ssp), ResourceBudget())  # the runs read the SSP's own files from here too
        with SspPackage(Path(ssp), ResourceBudget(), unpacked=fmus) as package:
            variants = sorted({s.variant for s in specs})
            fmus.add_package(package, [read_ssd(package, None if v == "full" else v) for v in variants])
            fmus.variants.update(variants)
    except (InputError, OSError):
        if into is None:
            fmus.cleanup()
        return None
    except BaseException:
        if into is None:
            fmus.cleanup()
        raise
    return fmus


def validated_inputs(specs: list[RunSpec], ssp: Path | str) -> frozenset:
    """Validate, once in this process, the SSP documents the runs of `specs` will read (every
    system variant they use, their parameter sets, a `--calibration` file) and return the
    record of what was found valid (`navloop.cosim.ssp.validated_documents`) for the runs'
    processes (`navloop.cosim.ssp.trust_validated`: they then parse those exact bytes safely
    but skip the XSD).  A spec whose inputs are refused is left to its run, which reports it.

    Parameters
    ----------
    specs : list of navloop.study.runs.RunSpec
        The runs.
    ssp : path-like
        The SSP.

    Returns
    -------
    frozenset of (str, str)
        (XSD file name, SHA-256 of the document) pairs; empty when the SSP cannot be read here.
    """
    from navloop.cosim.budget import ResourceBudget
    from navloop.cosim.ssp import SspPackage, read_ssd, validated_documents
    from navloop.study.runs import check_override_components, parameter_sets

    try:
        with SspPackage(Path(ssp), ResourceBudget()) as package:
            for variant in sorted({s.variant for s in specs}):
                try:
                    read_ssd(package, None if variant == "full" else variant)
                except InputError:
                    pass
            for spec in specs:
                try:
                    check_override_components(package, spec)
                    parameter_sets(package, spec)
                except InputError:
                    pass
    except (InputError, OSError):
        pass
    return validated_documents()


class CampaignOutcomes(list):
    """The outcomes in spec order (a list), with `reused`: how many were finished before.

    Attributes
    ----------
    reused : int
        Runs found finished in the output folder (not run again).
    """

    reused: int = 0


def run_campaign(specs: list[RunSpec], ssp: Path | str, out_dir: Path, workers: int | None = None,
                 executor: str = "processes", scheduler: str | None = None, progress: bool = True,
                 run_timeout_s: float | None = None, wait_for_lock: bool = False, unpacked=None) -> list[dict]:
    """Run every spec not already finished in `out_dir`; return all outcomes in spec order
    (a `CampaignOutcomes` list: `.reused` counts the runs found finished).  A `scheduler`
    address selects the Dask executor whatever `executor` says.  Each run has a
    wall-clock limit of `run_timeout_s` (default: `navloop.study.runs.default_timeout_s`).
    One campaign at a time writes into `out_dir` (`CampaignLock`): another waits
    (`wait_for_lock`) or is refused.

    Parameters
    ----------
    specs : list of navloop.study.runs.RunSpec
        The runs.
    ssp : path-like
        The SSP.
    out_dir : path-like
        The campaign folder; records go to ``<out_dir>/runs``.
    workers : int, optional
        Runs at a time (default: one per CPU).
    executor : {"processes", "dask"}
        Where the runs go (module docstring).
    scheduler : str, optional
        Address of a Dask scheduler; given, the runs go to its cluster whatever `executor`
        says (default: a local cluster when ``executor="dask"``).
    progress : bool
        A tqdm bar on stderr.
    run_timeout_s : float, optional
        Wall-clock limit of each run, s.
    wait_for_lock : bool
        Wait for another campaign writing into `out_dir` instead of refusing.
    unpacked : navloop.cosim.fmu_set.UnpackedFmus, optional
        The caller's `shared_fmus` of these specs (the caller removes it); default: one made
        and removed here.

    Returns
    -------
    CampaignOutcomes
        One JSON record per spec, in spec order (``status`` "ok", "failed", "crashed" or
        "timeout"; ``key``, ``spec``, ``identity`` added).

    Raises
    ------
    navloop.errors.InputError
        Another campaign holds `out_dir` (`CampaignLock`), or the SSP or a calibration file
        cannot be read.
    """
    if scheduler and executor == "processes":  # a scheduler address means its Dask cluster
        executor = "dask"
    run_dir = Path(out_dir) / "runs"
    run_dir.mkdir(parents=True, exist_ok=True)
    with CampaignLock(run_dir, wait=wait_for_lock):
        return _run_locked(specs, ssp, run_dir, workers, executor, scheduler, progress, run_timeout_s, unpacked)


def _run_locked(specs, ssp, run_dir: Path, workers, executor, scheduler, progress, run_timeout_s, given=None):
    from tqdm import tqdm

    from navloop.study.identity import identity_fields, identity_key

    fields = [identity_fields(s, ssp) for s in specs]
    keys = [identity_key(f) for f in fields]
    by_key = dict(zip(keys, specs))
    fields_of = dict(zip(keys, fields))
    results = load_finished(run_dir, by_key)
    reused = len(results)
    # longest first (LPT scheduling): a long run started last would leave the other workers idle
    todo = sorted((k for k in by_key if k not in results), key=lambda k: expected_steps(by_key[k]), reverse=True)
    workers = max(1, workers or os.cpu_count() or 1)
    bar = tqdm(total=len(by_key), initial=len(by_key) - len(todo), desc="campaign", unit="run",
               disable=not progress, dynamic_ncols=True)

    def keep(key: str, payload: dict, track=None) -> None:
        spec = by_key[key]
        payload = dict(payload, key=key, spec=spec.as_json(), identity=fields_of[key])
        results[key] = payload
        if payload.get("status") == "ok":
            if isinstance(track, Path):  # written by the run's process (`_run_job`)
                os.replace(track, track_path(run_dir, key))
            elif track is not None:
                from navloop.study.tracks import write_track

                write_track(track, track_path(run_dir, key))
            _write_atomic(run_dir / f"{key}.json", payload)
            (run_dir / f"{key}.failed.json").unlink(missing_ok=True)
        else:
            _partial_track(run_dir, key).unlink(missing_ok=True)
            _write_atomic(run_dir / f"{key}.failed.json", payload)
        bar.update(1)

    def failure(spec: RunSpec, exc: BaseException) -> dict:
        message = str(exc) if isinstance(exc, InputError) else f"{type(exc).__name__}: {exc}"
        return RunOutcome(spec.maneuver, spec.mode, spec.variant, None, program_duration_s(spec), spec.step_s,
                          status="failed", error={"component": None, "variable": None, "time_s": None,
                                                  "message": printable(message)}).as_json()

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
                # a remote cluster's workers need not share this file system: the SSP travels
                # once to every worker (scatter), and each uses its own copy unless it has the file
                ssp_sha256 = ssp_bytes = None
                if scheduler and Path(ssp).is_file():
                    from navloop.cosim.fmu_set import file_sha256

                    ssp_sha256 = file_sha256(Path(ssp))
                    ssp_bytes = client.scatter(Path(ssp).read_bytes(), broadcast=True)
                futures = {client.submit(_run_one_isolated, by_key[k], str(ssp), ssp_sha256, ssp_bytes,
                                         pure=False): k for k in todo}
                for fut in as_completed(futures):
                    key = futures[fut]
                    try:
                        keep(key, *fut.result())
                    except Exception as exc:  # a worker crash must not lose the other runs
                        keep(key, failure(by_key[key], exc))
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
        else:
            from navloop.cosim.isolation import Job, run_jobs
            from navloop.study.runs import CAMPAIGN_PRELOAD, isolated_context, outcome_of_job

            # a process per run, forked from a clean preloaded server: FMU binaries are never
            # loaded twice in one process (navloop.study.runs.run), and a crash or a hang of
            # one run is that run's outcome only (navloop.cosim.isolation)
            def done(result) -> None:
                spec = by_key[result.key]
                if result.status == "ok":
                    keep(result.key, *result.value)
                elif result.status == "raised":
                    keep(result.key, failure(spec, result.value))
                else:
                    keep(result.key, outcome_of_job(spec, result).as_json())

            # one unpacked FMU set for every run of this campaign (navloop.cosim.fmu_set)
            unpacked = given if given is not None else shared_fmus([by_key[k] for k in todo], ssp)
            try:
                # and the SSD and parameter sets validated once, here, for all of them
                validated = validated_inputs([by_key[k] for k in todo], ssp)
                # each run writes its track itself, beside its final name (`keep` moves it)
                jobs = [Job(k, functools.partial(_run_job, track_file=str(_partial_track(run_dir, k))),
                            (by_key[k], str(ssp), unpacked, validated),
                            run_timeout_s or default_timeout_s(by_key[k])) for k in todo]
                run_jobs(jobs, workers, isolated_context(CAMPAIGN_PRELOAD), done)
            finally:
                if unpacked is not None and unpacked is not given:
                    unpacked.cleanup()
    finally:
        bar.close()
    out = CampaignOutcomes(results[k] for k in keys if k in results)
    out.reused = reused
    return out
