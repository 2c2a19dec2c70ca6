"""Process isolation for co-simulations that load pythonfmu binaries.

pythonfmu binaries run Python inside the host interpreter; a process that loaded one must
leave without the interpreter's finalisation (`exit_process`), and runs are best kept one per
fresh process forked from a clean, preloaded server (`isolated_context`).
"""
from __future__ import annotations

__all__ = ["exit_process", "hard_exit_at_shutdown", "isolated_context", "mark_fmu_binaries_loaded", "start_server"]


#: set once a pythonfmu binary has been loaded into this process (see `exit_process`)
_fmu_binaries_loaded = False


def mark_fmu_binaries_loaded() -> None:
    """Record that this process has loaded an FMU binary (`exit_process` then skips finalisation)."""
    global _fmu_binaries_loaded
    _fmu_binaries_loaded = True


def exit_process(code: int = 0) -> None:
    """Leave the process with `code`.  Once FMU binaries are loaded, skip the interpreter's
    finalisation (os._exit after flushing): pythonfmu binaries whose Python objects are torn
    down during finalisation can corrupt the heap at exit ("corrupted double-linked list",
    SIGABRT), turning a finished, successful run into a crash.  Everything worth keeping has
    been written and flushed by then.

    Parameters
    ----------
    code : int, optional
        Exit status (default 0).
    """
    import os
    import sys

    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:
            pass
    if _fmu_binaries_loaded:
        os._exit(code)
    sys.exit(code)


def hard_exit_at_shutdown() -> None:
    """For worker processes: register `exit_process(0)` to run after the other exit handlers."""
    import atexit

    atexit.register(exit_process, 0)


def isolated_context(preload: list[str] | tuple[str, ...] = ()):
    """A multiprocessing context whose children start from a clean, single-threaded server
    process with the modules `preload` imported ("forkserver"): fast to start, safe to fork.

    Parameters
    ----------
    preload : sequence of str
        Modules the server imports once (a failing import is skipped by multiprocessing).
        The server is one per process and preloads every module any call has asked for: when
        a call adds modules to a running server, the server is stopped so that the next child
        starts from one that has them all (children already running are not affected).

    Returns
    -------
    multiprocessing.context.ForkServerContext
    """
    import multiprocessing
    from multiprocessing import forkserver

    _short_socket_dir()
    ctx = multiprocessing.get_context("forkserver")
    missing = [m for m in preload if m not in _preloaded]
    if missing:
        _preloaded.extend(missing)
        server = forkserver._forkserver
        if getattr(server, "_forkserver_pid", None) is not None and hasattr(server, "_stop"):
            server._stop()  # started with fewer modules: restart on next use with the union
    ctx.set_forkserver_preload(list(_preloaded))
    return ctx


def start_server(ctx) -> None:
    """Start `ctx`'s forkserver now (if it is not running), so that its preloading (about 2 s of
    imports, in its own process) overlaps the caller's own work before the first child.

    Parameters
    ----------
    ctx : multiprocessing.context.ForkServerContext
        What `isolated_context` returned.
    """
    from multiprocessing import forkserver

    if ctx.get_start_method() == "forkserver":
        forkserver.ensure_running()


#: every module any `isolated_context` call asked the forkserver to preload, in order
_preloaded: list[str] = []


#: longest AF_UNIX socket path Linux accepts (sun_path is 108 bytes with its NUL)
_AF_UNIX_PATH_MAX = 107


def _short_socket_dir() -> None:
    """Keep the forkserver's socket path within AF_UNIX's limit.

    multiprocessing puts its socket at `$TMPDIR/pymp-XXXXXXXX/listener-XXXXXXXX`; a long TMPDIR
    (a deep test or CI folder) makes that path too long and the server cannot start.  Then
    multiprocessing's folder goes to /tmp instead: it is fixed for the process at its first use,
    so choosing it here, before the server starts, is enough."""
    import os
    import tempfile
    from multiprocessing import util

    if len(os.path.join(tempfile.gettempdir(), "pymp-xxxxxxxx", "listener-xxxxxxxx")) <= _AF_UNIX_PATH_MAX:
        return
    short = "/tmp"
    if not (os.path.isdir(short) and os.access(short, os.W_OK | os.X_OK)):
        return  # nowhere shorter to go: the server's own error will say why
    saved = tempfile.tempdir
    tempfile.tempdir = short
    try:
        util.get_temp_dir()  # creates and caches multiprocessing's folder under /tmp
    finally:
        tempfile.tempdir = saved
