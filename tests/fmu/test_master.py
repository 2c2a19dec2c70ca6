"""The co-simulation master (`navloop.cosim.master.CoSimulation`) on a tiny FMU of its own
(tests/fmu/probe/navloop_probe_fmu.py), not through NavLoop's five: two Probe instances A and B
in a loop, A.y -> B.u and B.y -> A.u, A first in the SSD's Elements.  Each Probe's `y` is the
time at the end of its last step, `u_seen` the input it read at that step.

Each simulation runs in a child process of its own, as NavLoop's runs do (pythonfmu binaries
must not be loaded into a long-lived process; navloop.cosim.process)."""
import shutil
from concurrent.futures import ProcessPoolExecutor

import pytest

from navloop.cosim.process import hard_exit_at_shutdown, isolated_context

from repo_paths import REPO_ROOT

PROBE = REPO_ROOT / "tests" / "fmu" / "probe"
RECORD = ["A.y", "A.u_seen", "A.u_at_init", "A.last_step_s", "B.y", "B.u_seen", "B.u_at_init"]

SSD = """<?xml version='1.0' encoding='utf-8'?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="probes">
  <ssd:System name="probes">
    <ssd:Elements>
{components}
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="A" startConnector="y" endElement="B" endConnector="u" />
      <ssd:Connection startElement="B" startConnector="y" endElement="A" endConnector="u" />
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"""
COMPONENT = """      <ssd:Component name="{name}" source="resources/Probe.fmu" type="application/x-fmu-sharedlibrary">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real /></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real /></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>"""


@pytest.fixture(scope="module")
def probe_ssp(tmp_path_factory):
    """A directory SSP with the Probe FMU (built here by navloop's pythonfmu build) and two instances."""
    from navloop.authoring.build import FmuSource, build_fmu

    root = tmp_path_factory.mktemp("probe_ssp")
    src = root / "src" / "Probe"
    shutil.copytree(PROBE, src, ignore=shutil.ignore_patterns("__pycache__"))
    build_fmu(FmuSource("Probe", src), root / "resources")
    (root / "SystemStructure.ssd").write_text(SSD.format(components="\n".join(COMPONENT.format(name=n)
                                                                               for n in ("A", "B"))))
    return root


def _simulate(ssp: str, algorithm: str, stop_time_s: float, step_s: float, parameters: dict,
              loop: str = "default") -> dict:
    """In the child: run the probes, return the recorded frame as plain lists (or the failure);
    `loop` "python" runs the Python time loop (navloop.cosim.native_loop)."""
    import os

    if loop == "python":
        os.environ["NAVLOOP_MASTER_KERNEL"] = "python"
    from navloop.cosim.master import ComponentError, CoSimulation
    from navloop.cosim.native_loop import library
    from navloop.cosim.ssp import Parameter, SspPackage, read_ssd

    with SspPackage(ssp) as package:
        structure = read_ssd(package)
        sets = [("test", Parameter(name, "Real", value)) for name, value in parameters.items()]
        with CoSimulation(package, structure, sets, algorithm=algorithm) as sim:
            try:
                result = sim.run(stop_time_s, step_s, RECORD)
            except ComponentError as exc:
                return {"error": exc.as_dict(), "partial_rows": len(exc.partial), "loop": library()[1]}
    frame = result.frame
    return {"time_s": list(frame.index), "steps": result.steps, "loop": library()[1],
            **{name: list(frame[name]) for name in RECORD}}


def simulate(ssp, algorithm="gauss-seidel", stop_time_s=1.0, step_s=0.1, loop="default", **parameters) -> dict:
    with ProcessPoolExecutor(1, mp_context=isolated_context(["navloop.cosim.master"]), max_tasks_per_child=1,
                             initializer=hard_exit_at_shutdown) as pool:
        return pool.submit(_simulate, str(ssp), algorithm, stop_time_s, step_s, parameters, loop).result()


@pytest.mark.parametrize("algorithm, stop_time_s, parameters",
                         [("gauss-seidel", 1.05, {"A.y0": 5.0, "B.y0": 7.0}), ("jacobi", 1.05, {"A.y0": 5.0}),
                          ("gauss-seidel", 1.0, {"B.nan_after_s": 0.45}), ("jacobi", 1.0, {"A.nan_after_s": 0.25})])
def test_the_compiled_time_loop_equals_the_python_loop(probe_ssp, algorithm, stop_time_s, parameters):
    """Through the built Probe FMUs: the same frame to the last bit, or the same failure."""
    compiled = simulate(probe_ssp, algorithm, stop_time_s, 0.1, **parameters)
    python = simulate(probe_ssp, algorithm, stop_time_s, 0.1, loop="python", **parameters)
    assert compiled.pop("loop").startswith("master loop: compiled")
    assert python.pop("loop").startswith("master loop: compiled")  # available, but not taken
    assert compiled == python


def test_gauss_seidel_feeds_each_component_the_newest_outputs(probe_ssp):
    r = simulate(probe_ssp, "gauss-seidel", 1.0, 0.1, **{"A.y0": 5.0, "B.y0": 7.0})
    t = r["time_s"]
    # B steps after A over [t_k, t_k+1], so it reads A's output at t_k+1 ...
    assert r["B.u_seen"][1:] == pytest.approx(t[1:], abs=1e-12)
    # ... while A, first in the loop, reads B's output from the previous point (B.y0 at the first step)
    assert r["A.u_seen"][1] == 7.0
    assert r["A.u_seen"][2:] == pytest.approx(t[1:-1], abs=1e-12)


def test_jacobi_feeds_every_component_the_previous_outputs(probe_ssp):
    r = simulate(probe_ssp, "jacobi", 1.0, 0.1, **{"A.y0": 5.0, "B.y0": 7.0})
    t = r["time_s"]
    assert r["B.u_seen"][1] == 5.0 and r["A.u_seen"][1] == 7.0
    assert r["B.u_seen"][2:] == pytest.approx(t[1:-1], abs=1e-12)
    assert r["A.u_seen"][2:] == pytest.approx(t[1:-1], abs=1e-12)


def test_initialisation_runs_in_dataflow_order(probe_ssp):
    """A leaves initialisation before B and B gets A's initial output; the loop-closing input
    of A (from B, not yet initialised) keeps its start value."""
    r = simulate(probe_ssp, "gauss-seidel", 0.3, 0.1, **{"A.y0": 5.0, "B.y0": 7.0})
    assert r["B.u_at_init"][0] == 5.0
    assert r["A.u_at_init"][0] == 0.0
    assert r["A.y"][0] == 5.0 and r["B.y"][0] == 7.0


def test_the_last_step_is_shortened_to_land_on_the_stop_time(probe_ssp):
    r = simulate(probe_ssp, "gauss-seidel", 1.05, 0.1)
    assert r["steps"] == 11
    assert r["time_s"][-1] == 1.05
    assert r["A.last_step_s"][-2] == pytest.approx(0.1, abs=1e-12)
    assert r["A.last_step_s"][-1] == pytest.approx(0.05, abs=1e-12)
    assert r["A.y"][-1] == pytest.approx(1.05, abs=1e-12)
    # without a remainder, no extra step
    assert simulate(probe_ssp, "gauss-seidel", 1.0, 0.1)["steps"] == 10


def test_a_nan_output_stops_the_run_naming_component_variable_and_time(probe_ssp):
    r = simulate(probe_ssp, "gauss-seidel", 1.0, 0.1, **{"B.nan_after_s": 0.45})
    err = r["error"]
    assert err["component"] == "B" and err["variable"] == "y"
    assert err["time_s"] == pytest.approx(0.5, abs=1e-12)
    assert "nan" in err["message"].lower()
    assert r["partial_rows"] == 5  # t = 0, 0.1, ..., 0.4 were recorded before the failure
