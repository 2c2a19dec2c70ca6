"""Independent checks with pyins (PyPI `python-ins`): its IMU generator against the Aircraft's
increments, and its strapdown Integrator against ours, both in batch over whole frames.

pyins conventions (read from its source): latitude/longitude in degrees, angles as roll,
pitch, heading in degrees with C_nb = Rz(heading) Ry(pitch) Rx(roll) (the same 3-2-1
sequence as ours); `generate_imu(..., sensor_type='increment')` returns increments over
(t_{k-1}, t_k] with the first row duplicated; `compute_increments_from_imu` applies the
same previous-interval coning/sculling as our INS (zero at the first step thanks to the
duplicate); its normal gravity keeps only the first-order height term
g0 (1 - 2h/a), 2.4e-5 m/s^2 above ours (second-order, TR8350.2 eq. 4-3) at 8 km and 50 deg N, and its
vertical channel is undamped.

Maneuver 4 (180-degree turn, 259 s) is flown at 0.1 s steps.  Tolerances and why:
* generate_imu vs the Aircraft, per step: gyro 2e-6 rad, accel 1e-3 m/s (measured 7e-7,
  4e-4 at most; rms 2.5e-8 rad, 1.5e-5 m/s).  pyins rebuilds rates from a cubic rotation
  spline and a Hermite spline through 10 Hz samples; the slope of the Aircraft's pitch rate
  jumps at every step (commands held through the second-order angle-of-attack response: the
  rate is continuous, its derivative is not), which no cubic spline (continuous second
  derivative) through the samples reproduces, so the largest per-step differences sit on the pitch axis and cancel over
  neighbouring steps.  Accumulated over the flight, after removing the known gravity-model
  difference: gyro 1e-5 rad, accel 1e-2 m/s (measured 4.7e-6, 3.1e-3).
* our INS on pyins' increments vs the Aircraft truth: 0.1 m (measured 0.016 m): on
  increments with smooth rates our algorithm reproduces the truth to centimetres.
* pyins' Integrator vs ours on the Aircraft's increments: horizontal 0.5 m (measured
  0.22 m), velocity 0.01 m/s; vertical 1.5 m (measured 0.74 m), which is the gravity-model
  difference in pyins' undamped vertical channel, 0.5 * 2.4e-5 * 259^2 = 0.8 m.
"""
import math

import numpy as np
import pandas as pd
import pytest

from navloop_models import earth
from navloop_models.rotations import dcm_from_euler_zyx, mat_t_vec

import ins_flight

pyins = pytest.importorskip("pyins")
from pyins import sim, strapdown, transform, util  # noqa: E402

MANEUVER = 4


@pytest.fixture(scope="module")
def flight():
    return ins_flight.fly(MANEUVER)


def _trajectory_frame(flight_or_run, time_s) -> pd.DataFrame:
    lla = np.array(flight_or_run.lla)
    rph = np.degrees(np.array(flight_or_run.ypr))[:, ::-1]
    return pd.DataFrame(np.column_stack([np.degrees(lla[:, 0]), np.degrees(lla[:, 1]), lla[:, 2],
                                         np.array(flight_or_run.velocity_ned), rph]),
                        index=pd.Index(time_s, name="time"), columns=util.TRAJECTORY_COLS)


@pytest.fixture(scope="module")
def pyins_imu(flight):
    truth = _trajectory_frame(flight, flight.time_s)
    _, imu = sim.generate_imu(np.array(flight.time_s), truth[util.LLA_COLS].values, truth[util.RPH_COLS].values,
                              truth[util.VEL_COLS].values, sensor_type="increment")
    return imu


def test_pyins_generated_increments_match_the_aircraft(flight, pyins_imu):
    ours = np.array(flight.increments)
    theirs = pyins_imu.values[1:].copy()
    # remove pyins' gravity-model difference from its accelerometer increments
    for k in range(len(theirs)):
        lat, _, h = flight.lla[k]
        lat1, _, h1 = flight.lla[k + 1]
        dg = 0.5 * (earth.normal_gravity_m_s2(lat, h) + earth.normal_gravity_m_s2(lat1, h1)) \
            - float(pyins.earth.gravity(math.degrees(0.5 * (lat + lat1)), 0.5 * (h + h1)))
        c_nb = dcm_from_euler_zyx(*flight.ypr[k])
        theirs[k, 3:] += mat_t_vec(c_nb, (0.0, 0.0, -dg * flight.step_s))
    diff = theirs - ours
    assert np.abs(diff[:, :3]).max() < 2e-6
    assert np.abs(diff[:, 3:]).max() < 1e-3
    assert np.abs(np.cumsum(diff[:, :3], axis=0)).max() < 1e-5
    assert np.abs(np.cumsum(diff[:, 3:], axis=0)).max() < 1e-2


def test_our_ins_on_pyins_increments_reproduces_the_truth(flight, pyins_imu):
    smooth = ins_flight.Flight(flight.step_s, flight.time_s, flight.lla, flight.velocity_ned, flight.ypr,
                               [tuple(row) for row in pyins_imu.values[1:]], flight.barometric_height_m)
    assert max(ins_flight.run_ins(smooth).position_error_m) < 0.1


def test_pyins_integrator_agrees_with_ours(flight):
    time_s = np.array(flight.time_s)
    inc = np.array(flight.increments)
    imu = pd.DataFrame(np.vstack([inc[:1], inc]), index=pd.Index(time_s, name="time"),
                       columns=util.GYRO_COLS + util.ACCEL_COLS)
    truth = _trajectory_frame(flight, time_s)
    integrator = strapdown.Integrator(truth.iloc[0].copy())
    theirs = integrator.integrate(strapdown.compute_increments_from_imu(imu, "increment"))
    ours = _trajectory_frame(ins_flight.ideal_run(MANEUVER), time_s)  # `flight` is fly(MANEUVER)
    diff = transform.compute_state_difference(theirs, ours).abs().max()
    assert max(diff["north"], diff["east"]) < 0.5
    assert diff["down"] < 1.5
    assert max(diff["VN"], diff["VE"]) < 0.01
    assert max(diff["roll"], diff["pitch"], diff["heading"]) < 1e-3  # degrees
