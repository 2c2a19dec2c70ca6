"""NavLoop's FMI runtime reads and writes Real variables itself (the `fast_real` path of
runtime/navloop_fmi_runtime.c, issue 14): every FMU stepped through fmpy gives, bit for bit,
what its adapter class gives stepped directly in Python with the same inputs, and a value
reference the fast path does not know still fails through pythonfmu's own get_real."""
import math
from concurrent.futures import ProcessPoolExecutor

import pytest

from navloop.authoring.build import FMU_NAMES
from navloop.cosim.process import hard_exit_at_shutdown, isolated_context


def _inputs(starts: list[float], k: int) -> list[float]:
    """A varying input sequence near the start values (so that the FMU stays physical)."""
    return [v + 1e-3 * abs(v) * math.sin(0.7 * k + j) + 1e-6 * math.cos(0.3 * k + j)
            for j, v in enumerate(starts)]


def _compare(fmu: str, steps: int) -> dict:
    """In the child: the same inputs through fmpy and into the adapter directly; all Real values."""
    import ctypes
    import importlib
    import sys
    import tempfile
    from pathlib import Path

    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave
    from pythonfmu import Fmi2Slave

    from navloop.cosim.ssp import safe_extract

    out = {"fmi": [], "direct": [], "unknown_vr_fails": None}
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        safe_extract(Path(fmu), Path(a))
        safe_extract(Path(fmu), Path(b))
        md = read_model_description(str(Path(a) / "modelDescription.xml"))
        ins = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
        reals = [v for v in md.modelVariables if v.type == "Real"]
        starts = [float(v.start or 0.0) for v in ins]
        s = FMU2Slave(guid=md.guid, unzipDirectory=a, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="fast")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        resources = str(Path(b) / "resources")
        sys.path.insert(0, resources)
        module = importlib.import_module((Path(resources) / "slavemodule.txt").read_text().strip())
        sys.path.remove(resources)
        cls = next(v for v in vars(module).values()
                   if isinstance(v, type) and issubclass(v, Fmi2Slave) and v is not Fmi2Slave)
        direct = cls(instance_name="direct", resources=resources)
        direct.setup_experiment(0.0, None, None)
        direct.enter_initialization_mode()
        direct.exit_initialization_mode()
        in_vr = (ctypes.c_uint * len(ins))(*[v.valueReference for v in ins])
        all_vr = (ctypes.c_uint * len(reals))(*[v.valueReference for v in reals])
        values = (ctypes.c_double * len(reals))()
        for k in range(steps):
            u = _inputs(starts, k)
            if ins:
                assert s.fmi2SetReal(s.component, in_vr, len(ins), (ctypes.c_double * len(ins))(*u)) == 0
            for v, x in zip(ins, u):
                setattr(direct, v.name, x)
            s.fmi2DoStep(s.component, 0.1 * k, 0.1, 1)
            direct.do_step(0.1 * k, 0.1)
            assert s.fmi2GetReal(s.component, all_vr, len(reals), values) == 0
            out["fmi"].append(list(values))
            out["direct"].append([float(getattr(direct, v.name)) for v in reals])
        bad = (ctypes.c_uint * 1)(len(md.modelVariables) + 1000)
        try:  # fmpy raises on an error status
            out["unknown_vr_fails"] = s.fmi2GetReal(s.component, bad, 1, (ctypes.c_double * 1)()) > 1
        except Exception as exc:
            out["unknown_vr_fails"] = "fmi2GetReal" in str(exc) or type(exc).__name__ == "FMICallException"
        s.fmi2FreeInstance(s.component)
    return out


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fast_real_access_equals_the_adapter_stepped_directly(built_fmus, name):
    with ProcessPoolExecutor(1, mp_context=isolated_context(["fmpy"]), max_tasks_per_child=1,
                             initializer=hard_exit_at_shutdown) as pool:
        r = pool.submit(_compare, str(built_fmus[name]), 30).result()
    assert len(r["fmi"]) == 30
    assert r["fmi"] == r["direct"]  # every Real variable, every step, bit for bit
    assert r["unknown_vr_fails"]
