"""What the FMU-tier kernel tests share: one FMU unpacked and instantiated through fmpy with
NavLoop's logger (optionally with its kernel switched off), in a fresh process of its own."""
import os
import tempfile
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path

from navloop.cosim.process import hard_exit_at_shutdown, isolated_context


@contextmanager
def instantiated(fmu: str, instance_name: str, force_python: str | None = None):
    """(slave, model description, log) of `fmu` unpacked into a temporary folder and
    instantiated (logging on); `force_python`: an environment variable set to "python" first.
    The instance is freed on exit."""
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    from navloop.cosim.loading import fmi_callbacks
    from navloop.cosim.ssp import safe_extract

    if force_python:
        os.environ[force_python] = "python"
    log: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        safe_extract(Path(fmu), Path(tmp))
        md = read_model_description(str(Path(tmp) / "modelDescription.xml"))
        s = FMU2Slave(guid=md.guid, unzipDirectory=tmp, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=instance_name)
        s.instantiate(callbacks=fmi_callbacks(log), loggingOn=True)
        try:
            yield s, md, log
        finally:
            s.fmi2FreeInstance(s.component)


def in_child(target, *args):
    """``target(*args)`` in a fresh process (FMU binaries are loaded in children only)."""
    with ProcessPoolExecutor(1, mp_context=isolated_context(["fmpy"]), max_tasks_per_child=1,
                             initializer=hard_exit_at_shutdown) as pool:
        return pool.submit(target, *args).result()
