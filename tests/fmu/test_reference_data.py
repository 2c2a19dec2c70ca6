"""Each built FMU alone, through `fmpy.simulate_fmu`, reproduces its reference outputs
`fmus/<Name>/reference/<Name>_ref.csv` from the inputs `<Name>_in.csv` (tests/fmu/reference.py
says how they were made and regenerates them), at reference.RTOL / ATOL."""
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
import reference

from navloop.cosim.process import hard_exit_at_shutdown, isolated_context


def _alone(fmu: str, name: str) -> dict:
    result = reference.simulate_alone(reference.Path(fmu), name)
    return {n: np.asarray(result[n]) for n in result.dtype.names}


@pytest.mark.parametrize("name", reference.NAMES)
def test_fmu_alone_reproduces_its_reference_outputs(built_fmus, name):
    ref = reference.read_csv(reference.reference_dir(name) / f"{name}_ref.csv")
    with ProcessPoolExecutor(1, mp_context=isolated_context(["fmpy"]), max_tasks_per_child=1,
                             initializer=hard_exit_at_shutdown) as pool:
        got = pool.submit(_alone, str(built_fmus[name]), name).result()
    assert set(got) == set(ref.dtype.names)
    assert len(got["time"]) == len(ref) == int(round(reference.DURATION_S / reference.STEP_S)) + 1
    for column in ref.dtype.names:
        np.testing.assert_allclose(got[column], ref[column], rtol=reference.RTOL, atol=reference.ATOL,
                                   err_msg=f"{name}.{column}")


def test_reference_inputs_are_the_fmus_inputs():
    from repo_paths import adapter

    for name in reference.NAMES:
        inputs = reference.read_csv(reference.reference_dir(name) / f"{name}_in.csv").dtype.names
        declared = [v.name for v in adapter(name).VARIABLES if v.causality == "input"]
        assert inputs[0] == "time" and set(inputs[1:]) <= set(declared), name
