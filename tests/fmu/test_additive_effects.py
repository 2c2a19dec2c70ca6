"""An effect added as one entry of `navloop_models.effects` reaches the built FMUs: the gyro
g-sensitivity is a parameter of IMUErrors (a virtual IMU carries it) and of the Compensator
(which removes it), through `fmpy.simulate_fmu` on the reference inputs of tests/fmu/reference.py."""
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import reference

from navloop.cosim.process import hard_exit_at_shutdown, isolated_context
from navloop_models import effects

GSENS_Z = effects.sensor_effect("gyro_gsens_z").parameter
#: 200 deg/h/g: far above the noise of one 20-s run, small enough to stay linear
K_RAD_S_PER_M_S2 = 200.0 / effects.family("gyro_gsens").datasheet_per_si
OUT = ("dtheta_x_meas_rad", "dtheta_y_meas_rad", "dtheta_z_meas_rad", "dv_x_meas_m_s", "dv_y_meas_m_s",
       "dv_z_meas_m_s", "sensor_temperature_meas_degC", "mag_x_meas_T", "mag_y_meas_T", "mag_z_meas_T")
COMPENSATED = ("dtheta_x_rad", "dtheta_y_rad", "dtheta_z_rad")


def _chain(imu_fmu: str, comp_fmu: str, truth: dict, estimate: dict) -> dict:
    """IMUErrors on the reference inputs, its outputs fed to the Compensator; both alone in fmpy."""
    import fmpy

    inputs = reference.read_csv(reference.reference_dir("IMUErrors") / "IMUErrors_in.csv")
    kw = dict(start_time=0.0, stop_time=reference.DURATION_S, step_size=reference.STEP_S,
              output_interval=reference.STEP_S, validate=False)
    meas = fmpy.simulate_fmu(imu_fmu, start_values={**reference.start_values("IMUErrors"), **truth},
                             input=inputs, output=list(OUT), **kw)
    # the Compensator at step k sees the IMU outputs of step k (Gauss-Seidel order of the loop)
    comp_in = np.zeros(len(meas) - 1, dtype=[("time", float)] + [(n, float) for n in OUT])
    comp_in["time"] = meas["time"][:-1]
    for n in OUT:
        comp_in[n] = meas[n][1:]
    comp = fmpy.simulate_fmu(comp_fmu, start_values={**reference.start_values("Compensator"), **estimate},
                             input=comp_in, output=list(COMPENSATED), **{**kw, "stop_time": comp_in["time"][-1]})
    return {"meas": {n: np.asarray(meas[n]) for n in OUT}, "comp": {n: np.asarray(comp[n]) for n in COMPENSATED},
            "dv_z_in": np.asarray(inputs["dv_z_m_s"])}


def _run(built_fmus, truth, estimate):
    with ProcessPoolExecutor(1, mp_context=isolated_context(["fmpy"]), max_tasks_per_child=1,
                             initializer=hard_exit_at_shutdown) as pool:
        return pool.submit(_chain, str(built_fmus["IMUErrors"]), str(built_fmus["Compensator"]),
                           truth, estimate).result()


def test_gyro_g_sensitivity_is_carried_by_imu_errors_and_removed_by_the_compensator(built_fmus):
    plain = _run(built_fmus, {}, {})
    carried = _run(built_fmus, {GSENS_Z: K_RAD_S_PER_M_S2}, {})
    removed = _run(built_fmus, {GSENS_Z: K_RAD_S_PER_M_S2}, {GSENS_Z: K_RAD_S_PER_M_S2})

    # the IMU: the z gyro's accumulated angle moves by k * (accumulated velocity increment along z)
    added = carried["meas"]["dtheta_z_meas_rad"].sum() - plain["meas"]["dtheta_z_meas_rad"].sum()
    expected = K_RAD_S_PER_M_S2 * plain["dv_z_in"][1:].sum()
    assert abs(expected) > 1e-4                       # ~ -9.8 m/s2 over 20 s: 1e-3 rad
    np.testing.assert_allclose(added, expected, rtol=5e-3)   # scale factor 3e-4, misalignment 1e-3
    for n in ("dtheta_x_meas_rad", "dtheta_y_meas_rad", "dv_z_meas_m_s"):
        np.testing.assert_array_equal(carried["meas"][n], plain["meas"][n])

    # the Compensator with the same estimate takes it out again (to the quantisation of the IMU)
    left = removed["comp"]["dtheta_z_rad"].sum() - plain["comp"]["dtheta_z_rad"].sum()
    assert abs(left) < 1e-3 * abs(added), (left, added)
    uncompensated = carried["comp"]["dtheta_z_rad"].sum() - plain["comp"]["dtheta_z_rad"].sum()
    np.testing.assert_allclose(uncompensated, added, rtol=1e-2)


def test_the_effect_is_declared_in_both_model_descriptions(built_fmus):
    import fmpy

    for name in ("IMUErrors", "Compensator"):
        md = fmpy.read_model_description(str(built_fmus[name]))
        declared = {v.name: v for v in md.modelVariables}
        for p in effects.ADDITIVE_PARAMETER_NAMES:
            assert declared[p].causality == "parameter" and declared[p].start == "0.0", (name, p)
