"""The FMUs' start values fly maneuver 1 trimmed on their own: a host that applies NO
parameter set (fmpy's simulate_ssp, FMU Container, ecos without --parameterSet) lands where
`navloop run --maneuver 1 --mode both` lands; and the dependencies the model descriptions
declare are what the FMUs do (issue 13, item 3)."""
import pytest

from third_party_hosts import in_fresh_process

pytestmark = pytest.mark.slow


def _bare_master_final(ssp: str) -> dict:
    """Our master with every binding dropped: only the FMUs' starts and the connections,
    stop time and step from the SSD (as a host that ignores parameter sets runs it)."""
    from orchestration.master import CoSimulation
    from orchestration.ssp import SspPackage, read_ssd

    with SspPackage(ssp) as package:
        structure = read_ssd(package)
        for comp in structure.components:
            comp.parameters = []
        with CoSimulation(package, structure, None) as sim:
            assert not sim.parameters
            result = sim.run(structure.stop_time_s, structure.step_size_s,
                             ["Aircraft.latitude_rad", "Aircraft.longitude_rad", "Aircraft.height_m"])
    return result.final


def test_a_host_that_ignores_every_binding_flies_the_default_case(built_ssp):
    from navloop.maneuvers import maneuver
    from navloop_shared import earth
    from orchestration.runs import RunSpec, run

    ours, _ = run(RunSpec(1, mode="both"), built_ssp, keep_frame=False)
    bare = in_fresh_process(_bare_master_final, str(built_ssp))
    bc = maneuver(1).boundary_conditions()
    bare_error_m = earth.distance_m(bare["Aircraft.latitude_rad"], bare["Aircraft.longitude_rad"],
                                    bare["Aircraft.height_m"], bc.latitudeT_rad, bc.longitudeT_rad, bc.heightT_m)
    print(f"terminal error: with bindings {ours.terminal_error_m!r} m, FMU starts only {bare_error_m!r} m")
    # measured: bit-identical (the starts are the bound values to the last bit)
    assert bare_error_m == ours.terminal_error_m
    for k in ("latitude_rad", "longitude_rad", "height_m"):
        assert bare[f"Aircraft.{k}"] == ours.final_state[f"Aircraft.{k}"]


def _probe_dependencies(fmu_dir_by_name: dict) -> dict:
    """Per FMU, in a fresh process: which outputs change (a) after exitInitializationMode
    when one input was perturbed during initialisation, (b) when an input is set after
    initialisation, before any doStep (direct feedthrough)."""
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    found = {}
    for name, folder in fmu_dir_by_name.items():
        md = read_model_description(folder)
        inputs = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
        outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        out_vrs = [v.valueReference for v in outputs]

        def initialised(perturb=None):
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=name,
                            instanceName=f"{name}{len(found)}")
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            values = [float(v.start or 0.0) + (10.0 if v is perturb else 0.0) for v in inputs]
            fmu.setReal([v.valueReference for v in inputs], values)
            fmu.exitInitializationMode()
            return fmu, fmu.getReal(out_vrs)

        base_fmu, base = initialised()
        feedthrough = set()
        for v in inputs:
            base_fmu.setReal([v.valueReference], [float(v.start or 0.0) + 10.0])
            feedthrough |= {o.name for o, a, b in zip(outputs, base, base_fmu.getReal(out_vrs)) if a != b}
        initial = {}
        for v in inputs:
            fmu, after = initialised(v)
            for o, a, b in zip(outputs, base, after):
                if a != b:
                    initial.setdefault(o.name, set()).add(v.name)
            fmu.terminate()
        base_fmu.terminate()
        found[name] = {"initial": initial, "feedthrough": feedthrough}
    return found


def test_declared_dependencies_are_what_the_fmus_do(built_fmus, tmp_path):
    from navloop.build import FMU_NAMES, fmu_sources, load_adapter
    from orchestration.ssp import safe_extract

    folders = {}
    for name in FMU_NAMES:
        folders[name] = str(tmp_path / name)
        safe_extract(built_fmus[name], tmp_path / name)
    found = in_fresh_process(_probe_dependencies, folders)
    sources = {s.name: s for s in fmu_sources()}
    for name in FMU_NAMES:
        declared = {k: set(v) for k, v in getattr(load_adapter(sources[name].adapter), "INITIAL_DEPENDENCIES",
                                                  {}).items()}
        assert found[name]["feedthrough"] == set(), name
        assert found[name]["initial"] == declared, name
    assert found["IMUErrors"]["initial"]["sensor_temperature_meas_degC"] == {"ambient_temperature_degC"}
