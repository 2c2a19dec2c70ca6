"""Jobs in processes of their own: a crash, a hang or Ctrl-C confined to where it belongs.

Each job (a co-simulation run) gets its own process, started from a preloaded server (the
caller passes the multiprocessing context, e.g. a warm "forkserver"), its own scratch
folder, and a wall-clock limit; at most `workers` run at a time.  No pool is shared: when an
FMU binary segfaults, only that job's process dies and the job is reported `crashed` with
the signal; a job that outlives its limit is killed and reported `timeout`; the others go on.

Where a job was when it died is known from a `Beacon`: the child announces the component
names once and then writes, before every call into a component, that component's index and
the simulation time into two doubles of shared memory, which the parent reads after the
crash (no message needs to survive the crash).

Ctrl-C (SIGINT) reaches the parent only - children ignore it - and the parent kills every
running child, removes their scratch folders and re-raises KeyboardInterrupt: jobs already
reported stay reported.  Every scratch folder is removed on every exit path (children use it
as their TMPDIR, so a crashed child's unpacked archives go with it).
"""
from __future__ import annotations

import math
import os
import shutil
import signal
import tempfile
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = ["Beacon", "ChildFailed", "Job", "JobResult", "run_jobs", "run_one"]

#: how often the parent wakes up to check deadlines, s
_POLL_S = 0.2


class ChildFailed(RuntimeError):
    """A job's process crashed or timed out (`run_one`); the message says which and where.
    Not a bug of the host: the CLI prints it as one line with exit status 1."""

    def __init__(self, result: JobResult):
        where = " ".join(x for x in (result.component, None if result.time_s is None else
                                     f"at t = {result.time_s:.3f} s") if x)
        super().__init__(f"{result.status}: {where + ': ' if where else ''}{result.message}")
        self.result = result


class Beacon:
    """The child's side: `announce(names)` once, then `where[0] = unit index; where[1] = t`."""

    def __init__(self, where, conn):
        self.where = where
        self._conn = conn

    def announce(self, names: list[str]) -> None:
        try:
            self._conn.send(("components", list(names)))
        except Exception:  # reporting must never break the job
            pass


@dataclass
class Job:
    key: str
    target: Callable  # a module-level function, called as target(*args, beacon=Beacon)
    args: tuple
    timeout_s: float


@dataclass
class JobResult:
    """status: "ok" (value = what target returned), "raised" (value = the exception),
    "crashed" (the process died: `signal` or `exit_code`) or "timeout"."""

    key: str
    status: str
    value: object = None
    signal: int | None = None
    exit_code: int | None = None
    component: str | None = None
    time_s: float | None = None
    wall_time_s: float = 0.0
    message: str = ""


@dataclass
class _Running:
    job: Job
    process: object
    conn: object
    where: object
    scratch: str
    started: float
    names: list[str] = field(default_factory=list)
    reply: tuple | None = None


def _child(conn, where, scratch: str, target, args) -> None:
    """Runs in the job's process."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides what Ctrl-C stops
    os.environ["TMPDIR"] = scratch
    tempfile.tempdir = scratch
    try:
        value = target(*args, beacon=Beacon(where, conn))
        reply = ("ok", value)
    except BaseException as exc:  # noqa: BLE001 - everything goes back to the parent
        reply = ("raised", exc)
    try:
        conn.send(reply)
    except Exception as exc:  # an unpicklable result or exception
        conn.send(("raised", RuntimeError(f"{type(reply[1]).__name__}: {reply[1]} (not picklable: {exc})")))
    conn.close()
    from navloop.cosim.process import exit_process

    exit_process(0)  # skip finalisation once FMU binaries are loaded (see exit_process)


def _start(ctx, job: Job) -> _Running:
    parent_conn, child_conn = ctx.Pipe(duplex=False)
    where = ctx.RawArray("d", 2)
    where[0], where[1] = -1.0, math.nan
    scratch = tempfile.mkdtemp(prefix="navloop_run_")
    try:
        process = ctx.Process(target=_child, args=(child_conn, where, scratch, job.target, job.args), daemon=False)
        process.start()
    except BaseException:
        shutil.rmtree(scratch, ignore_errors=True)
        raise
    finally:
        child_conn.close()
    return _Running(job, process, parent_conn, where, scratch, time.monotonic())


def _drain(r: _Running) -> None:
    """Read every message the child has sent so far."""
    try:
        while r.conn.poll():
            kind, value = r.conn.recv()
            if kind == "components":
                r.names = value
            else:
                r.reply = (kind, value)
    except (EOFError, OSError):
        pass


def _position(r: _Running) -> tuple[str | None, float | None]:
    index, t = r.where[0], r.where[1]
    component = r.names[int(index)] if 0 <= index < len(r.names) else None
    return component, (None if math.isnan(t) else float(t))


def _finish(r: _Running, timed_out: bool) -> JobResult:
    wall = time.monotonic() - r.started
    if timed_out:
        r.process.kill()
    r.process.join()
    _drain(r)
    r.conn.close()
    shutil.rmtree(r.scratch, ignore_errors=True)
    component, t = _position(r)
    if r.reply is not None and not timed_out:
        return JobResult(r.job.key, r.reply[0], r.reply[1], wall_time_s=wall, component=component, time_s=t)
    if timed_out:
        return JobResult(r.job.key, "timeout", component=component, time_s=t, wall_time_s=wall,
                         message=f"no result within the wall-clock limit of {r.job.timeout_s:g} s: killed")
    code = r.process.exitcode
    if code is not None and code < 0:
        sig = -code
        try:
            name = signal.Signals(sig).name
        except ValueError:
            name = f"signal {sig}"
        return JobResult(r.job.key, "crashed", signal=sig, component=component, time_s=t, wall_time_s=wall,
                         message=f"the run's process died of {name} (signal {sig})")
    return JobResult(r.job.key, "crashed", exit_code=code, component=component, time_s=t, wall_time_s=wall,
                     message=f"the run's process exited with status {code} without a result")


def run_jobs(jobs: list[Job], workers: int, ctx, on_done: Callable[[JobResult], None]) -> None:
    """Run `jobs` (in order), at most `workers` at a time, each in its own process of `ctx`;
    call `on_done(JobResult)` in this process as each ends.  KeyboardInterrupt kills the
    running jobs and propagates.

    Parameters
    ----------
    jobs : list of Job
        Each job's target is called as ``target(*args, beacon=Beacon)`` in its process.
    workers : int
        Most processes at a time (at least 1).
    ctx : multiprocessing context
        Where the processes come from (e.g. `navloop.cosim.process.isolated_context`).
    on_done : callable
        Called with each `JobResult` as its job ends (ok, raised, crashed or timeout).
    """
    from multiprocessing.connection import wait

    pending = deque(jobs)
    running: list[_Running] = []
    try:
        while pending or running:
            while pending and len(running) < max(1, workers):
                running.append(_start(ctx, pending.popleft()))
            now = time.monotonic()
            nearest = min(r.started + r.job.timeout_s - now for r in running)
            wait([r.conn for r in running] + [r.process.sentinel for r in running],
                 timeout=max(0.0, min(_POLL_S, nearest)))
            for r in list(running):
                _drain(r)
                over = time.monotonic() > r.started + r.job.timeout_s
                if r.process.exitcode is not None or over:
                    running.remove(r)
                    on_done(_finish(r, timed_out=over and r.process.exitcode is None))
    except BaseException:
        for r in running:
            try:
                r.process.kill()
            except Exception:
                pass
        for r in running:
            try:
                r.process.join(1.0)
                r.conn.close()
            except Exception:
                pass
            shutil.rmtree(r.scratch, ignore_errors=True)
        raise


def run_one(target: Callable, args: tuple, timeout_s: float, ctx):
    """`target(*args, beacon=...)` in a process of its own (see `run_jobs`).

    Parameters
    ----------
    target : callable
        A module-level function (picklable).
    args : tuple
        Its positional arguments.
    timeout_s : float
        Wall-clock limit, s.
    ctx : multiprocessing context

    Returns
    -------
    object
        What `target` returned.

    Raises
    ------
    Exception
        The exception `target` raised, re-raised here.
    ChildFailed
        The process crashed or timed out.
    """
    results: list[JobResult] = []
    run_jobs([Job("one", target, args, timeout_s)], 1, ctx, results.append)
    r = results[0]
    if r.status == "ok":
        return r.value
    if r.status == "raised":
        raise r.value
    raise ChildFailed(r)
