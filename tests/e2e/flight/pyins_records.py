"""Flight records written by pyins (PyPI `python-ins`), independently of NavLoop's models.

pyins generates a trajectory (`sim.generate_sine_velocity_motion`: NED velocity varying as a
sine, roll zero, pitch and heading along the velocity) and the ideal IMU increments over it
(`sim.generate_imu(..., sensor_type='increment')` inside it: increments over (t[k-1], t[k]],
the first row duplicated, which the record format wants as zeros).  This module only puts
them into the flight-record columns; sensor errors are added by the tests, with their own code.
"""
from __future__ import annotations

import pandas as pd

from navloop.flight import record as fr

LLA0 = (50.0, 36.0, 8000.0)  # deg, deg, m


def pyins_motion(duration_s: float = 600.0, step_s: float = 0.1, velocity_mean_m_s=(150.0, 50.0, 0.0),
                 amplitude_m_s=(30.0, 30.0, 5.0), period_s: float = 120.0):
    """pyins' trajectory and increments: (trajectory frame, imu frame), both indexed by time."""
    from pyins import sim

    return sim.generate_sine_velocity_motion(step_s, duration_s, LLA0, list(velocity_mean_m_s),
                                             velocity_change_amplitude=list(amplitude_m_s),
                                             velocity_change_period=period_s, sensor_type="increment")


def to_record(trajectory, imu, temperature_C: float = 22.0) -> pd.DataFrame:
    """The flight record of pyins frames: increments with row 0 zeroed, the trajectory as the
    reference at every row, the baro height = the trajectory's height, a constant temperature."""
    from pyins import util

    t = trajectory.index.to_numpy(dtype=float)
    out = pd.DataFrame({fr.TIME: t})
    inc = imu[util.GYRO_COLS + util.ACCEL_COLS].to_numpy(dtype=float).copy()
    inc[0] = 0.0
    for j, c in enumerate(fr.INCREMENTS):
        out[c] = inc[:, j]
    out[fr.TEMPERATURE] = temperature_C
    out[fr.BARO_HEIGHT] = trajectory["alt"].to_numpy()
    for c, p in zip(fr.REFERENCE, ["lat", "lon", "alt", "VN", "VE", "VD", "roll", "pitch", "heading"]):
        out[c] = trajectory[p].to_numpy()
    return out
