"""The FMUs' start values fly maneuver 1 trimmed on their own: a host that applies NO
parameter set (fmpy's simulate_ssp, FMU Container, ecos without --parameterSet) lands where
`navloop run --maneuver 1 --mode both` lands; and the dependencies the model descriptions
declare are what the FMUs do (issue 13, item 3)."""
import math

import pytest
from third_party_hosts import in_fresh_process

pytestmark = pytest.mark.slow


def _bare_master_final(ssp: str) -> dict:
    """Our master with every binding dropped: only the FMUs' starts and the connections,
    stop time and step from the SSD (as a host that ignores parameter sets runs it)."""
    from navloop.cosim.master import CoSimulation
    from navloop.cosim.ssp import SspPackage, read_ssd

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
    from navloop.study.maneuvers import maneuver
    from navloop.study.runs import RunSpec, run
    from navloop_models import earth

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
        initial, zero = {}, {o.name for o, a in zip(outputs, base) if a == 0.0}
        for v in inputs:
            fmu, after = initialised(v)
            for o, a, b in zip(outputs, base, after):
                if a != b:
                    initial.setdefault(o.name, set()).add(v.name)
                if b != 0.0:
                    zero.discard(o.name)
            fmu.terminate()
        base_fmu.terminate()
        found[name] = {"initial": initial, "feedthrough": feedthrough, "zero": zero}
    return found


def test_declared_dependencies_are_what_the_fmus_do(built_fmus, tmp_path):
    from navloop.authoring.build import FMU_NAMES, fmu_sources, load_adapter
    from navloop.cosim.ssp import safe_extract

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
        constants = set(getattr(load_adapter(sources[name].adapter), "INITIAL_CONSTANTS", ()))
        assert constants <= found[name]["zero"], name   # declared constant: zero whatever the inputs
    assert found["IMUErrors"]["initial"]["sensor_temperature_meas_degC"] == {"ambient_temperature_degC"}


def _aircraft_alone(fmu: str) -> dict:
    """fmpy's simulate_fmu on the Aircraft FMU alone: no input set, no parameter set, the
    DefaultExperiment's stop time and step."""
    from fmpy import simulate_fmu

    result = simulate_fmu(fmu, output=["latitude_rad", "longitude_rad", "height_m", "speed_m_s"])
    return {name: float(result[name][-1]) for name in result.dtype.names} | {"n": len(result)}


def test_the_aircraft_alone_flies_the_trimmed_initial_path(built_fmus):
    """Commands start at the trimmed actuator state: alone, the Aircraft cruises from the start
    of maneuver 1 toward its target (no guidance: only the Earth's rotation bends the path)."""
    from navloop.study.maneuvers import maneuver
    from navloop_models import earth

    final = in_fresh_process(_aircraft_alone, str(built_fmus["Aircraft"]))
    bc = maneuver(1).boundary_conditions()
    assert final["time"] == pytest.approx(600.0)
    miss_m = earth.distance_m(final["latitude_rad"], final["longitude_rad"], final["height_m"],
                              bc.latitudeT_rad, bc.longitudeT_rad, bc.heightT_m)
    print(f"Aircraft alone: {miss_m:.1f} m from the target after 600 s, height {final['height_m']:.2f} m, "
          f"speed {final['speed_m_s']:.3f} m/s")
    # measured 10.7 m, 0.035 m/s: steady flight (zero commands would stall it out of the sky)
    assert abs(final["height_m"] - bc.height0_m) < 30.0 and abs(final["speed_m_s"] - bc.speed0_m_s) < 0.1
    # unguided, it misses the target by the Coriolis deflection of a straight northward path,
    # Omega sin(phi) V T^2 = 4860 m (measured 4889 m, 0.6 % more)
    coriolis_m = earth.OMEGA_IE_RAD_S * math.sin(bc.latitude0_rad) * bc.speed0_m_s * 600.0 ** 2
    assert abs(miss_m - coriolis_m) < 0.02 * coriolis_m


def _tunable_probe(folders: dict) -> dict:
    """Set a tunable parameter between steps and see whether the FMU acts on it."""
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    def load(name, instance):
        md = read_model_description(folders[name])
        vr = {v.name: v.valueReference for v in md.modelVariables}
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=folders[name], modelIdentifier=name, instanceName=instance)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        return fmu, vr

    out = {}
    comp, vr = load("Compensator", "c")
    meas = [vr[f"dtheta_{a}_meas_rad"] for a in "xyz"]
    dtheta = [vr[f"dtheta_{a}_rad"] for a in "xyz"]
    comp.setReal(meas + [vr["sensor_temperature_meas_degC"]], [1e-3, 2e-3, 3e-3, 30.0])
    comp.doStep(0.0, 0.1)
    out["compensated"] = comp.getReal(dtheta)
    comp.setBoolean([vr["gyro_compensation"]], [False])
    comp.doStep(0.1, 0.1)
    out["switched_off"] = comp.getReal(dtheta)
    comp.terminate()

    results = []
    for instance, change in (("g1", False), ("g2", True)):
        guid, vr = load("PursuitGuidance", instance)
        state = [vr[n] for n in ("latitude_rad", "longitude_rad", "height_m", "speed_m_s", "flight_path_angle_rad",
                                 "heading_rad")]
        start = guid.getReal([vr[n.replace("_rad", "0_rad").replace("_m_s", "0_m_s").replace("height_m", "height0_m")]
                              for n in ("latitude_rad", "longitude_rad", "height_m", "speed_m_s",
                                        "flight_path_angle_rad", "heading_rad")])
        commands = []
        for k in range(20):
            if change and k == 10:
                guid.setReal([vr["lead_time_s"]], [40.0])
            guid.setReal(state, start)
            guid.doStep(0.1 * k, 0.1)
            commands.append(guid.getReal([vr["thrust_cmd_N"], vr["alpha_cmd_rad"]]))
        guid.terminate()
        results.append(commands)
    out["guidance"] = results
    return out


def test_tunable_parameters_act_between_steps(built_fmus, tmp_path):
    from fmpy import read_model_description

    from navloop.cosim.ssp import safe_extract

    folders = {}
    for name in ("Compensator", "PursuitGuidance"):
        safe_extract(built_fmus[name], tmp_path / name)
        folders[name] = str(tmp_path / name)
    tunable = {name: {v.name for v in read_model_description(folder).modelVariables if v.variability == "tunable"}
               for name, folder in folders.items()}
    assert tunable == {"Compensator": {"gyro_compensation", "accel_compensation"},
                       "PursuitGuidance": {"lead_time_s"}}
    out = in_fresh_process(_tunable_probe, folders)
    assert out["compensated"] != [1e-3, 2e-3, 3e-3]
    assert out["switched_off"] == [1e-3, 2e-3, 3e-3]       # passed through once switched off
    fixed, retuned = out["guidance"]
    assert fixed[:10] == retuned[:10] and all(a != b for a, b in zip(fixed[10:], retuned[10:]))
