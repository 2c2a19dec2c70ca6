"""The built IMUErrors FMU carries its compiled kernel (resources/libnavloop_imu_errors_kernel.so,
issue 14) and, stepped through fmpy, gives every Real output bit for bit what the same FMU gives
with the kernel switched off (NAVLOOP_IMU_ERRORS_KERNEL=python: the pure-Python physics), across
an fmi2Reset too; one log line says which physics runs.  Skipped, saying why, if the build had no
C compiler."""
import math
import zipfile
from concurrent.futures import ProcessPoolExecutor

import pytest

from navloop.cosim.process import hard_exit_at_shutdown, isolated_context

KERNEL_ENTRY = "resources/libnavloop_imu_errors_kernel.so"


def _inputs(k: int) -> dict[str, float]:
    """Ideal increments, bay temperature and field swinging through a flight's ranges."""
    out = {f"dtheta_{a}_rad": 0.01 * math.sin(k / (17.0 + 5 * i)) for i, a in enumerate("xyz")}
    out.update({f"dv_{a}_m_s": 0.8 * math.cos(k / (29.0 + 3 * i)) - (0.98 if a == "z" else 0.0)
                for i, a in enumerate("xyz")})
    out["ambient_temperature_degC"] = 15.0 + 20.0 * math.sin(k / 300.0)
    out.update({f"mag_{a}_T": 4e-5 * math.sin(k / (50.0 + 7 * i) + i) for i, a in enumerate("xyz")})
    return out


def _fly(fmu: str, force_python: bool, steps: int) -> dict:
    """In the child: the IMUErrors through fmpy; every Real, every step; then fmi2Reset and again."""
    import ctypes
    import os
    import tempfile
    from pathlib import Path

    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    from navloop.cosim.loading import fmi_callbacks
    from navloop.cosim.ssp import safe_extract
    from navloop_models.imu_errors_kernel import ENV_VAR

    if force_python:
        os.environ[ENV_VAR] = "python"
    log: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        safe_extract(Path(fmu), Path(tmp))
        md = read_model_description(str(Path(tmp) / "modelDescription.xml"))
        ins = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
        reals = [v for v in md.modelVariables if v.type == "Real"]
        s = FMU2Slave(guid=md.guid, unzipDirectory=tmp, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="imu")
        s.instantiate(callbacks=fmi_callbacks(log), loggingOn=True)
        in_vr = (ctypes.c_uint * len(ins))(*[v.valueReference for v in ins])
        all_vr = (ctypes.c_uint * len(reals))(*[v.valueReference for v in reals])
        values = (ctypes.c_double * len(reals))()
        tracks = []
        for _ in range(2):  # a run, fmi2Reset, the same run again
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.fmi2SetReal(s.component, in_vr, len(ins), (ctypes.c_double * len(ins))(*_inputs(0).values()))
            s.exitInitializationMode()
            track = []
            for k in range(steps):
                u = _inputs(k)
                s.fmi2SetReal(s.component, in_vr, len(ins), (ctypes.c_double * len(ins))(*[u[v.name] for v in ins]))
                s.fmi2DoStep(s.component, 0.1 * k, 0.1, 1)
                s.fmi2GetReal(s.component, all_vr, len(reals), values)
                track.append(list(values))
            tracks.append(track)
            s.terminate()
            s.reset()
        s.fmi2FreeInstance(s.component)
    return {"tracks": tracks, "log": [m for m in log if "IMUErrors physics" in m], "inputs": [v.name for v in ins]}


def _in_child(fmu, force_python, steps):
    with ProcessPoolExecutor(1, mp_context=isolated_context(["fmpy"]), max_tasks_per_child=1,
                             initializer=hard_exit_at_shutdown) as pool:
        return pool.submit(_fly, fmu, force_python, steps).result()


def test_the_imu_errors_fmu_runs_its_kernel_bit_identical_to_its_python_physics(built_fmus):
    fmu = str(built_fmus["IMUErrors"])
    if KERNEL_ENTRY not in zipfile.ZipFile(fmu).namelist():
        pytest.skip("the IMUErrors FMU was built without its compiled kernel (no C compiler at build time)")
    compiled = _in_child(fmu, False, 1500)
    python = _in_child(fmu, True, 1500)
    assert sorted(compiled["inputs"]) == sorted(_inputs(0))
    assert len(compiled["log"]) == 2 and all("compiled kernel" in m for m in compiled["log"])
    assert len(python["log"]) == 2 and all("pure Python" in m for m in python["log"])
    assert compiled["tracks"] == python["tracks"]  # every Real variable, every step, bit for bit
    first, after_reset = compiled["tracks"]
    assert first == after_reset  # fmi2Reset: a new model, its state and generator from the start
    assert first[-1] != first[0]
