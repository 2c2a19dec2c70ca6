"""Flights with level turns at 30 deg bank, climbs and speed changes, written by pyins
(PyPI `python-ins`), independently of NavLoop's models; sensor effects added by the tests'
own code.

The trajectory is kinematic (this module's profile, pyins' integration): ground speed V(t),
track rate psi_dot(t) and climb rate vc(t) are smooth piecewise profiles (raised-cosine
transitions of `RAMP_S`, so pyins' cubic splines see no corners); the NED velocity follows from
them, the attitude is that of a coordinated turn with zero angle of attack and sideslip - roll
atan(V psi_dot / g), pitch the flight-path angle, heading the track.  `pyins.sim.generate_imu`
(initial position, NED velocity and attitude series, `sensor_type='increment'`) integrates the
position and generates the ideal increments; `pyins_records.to_record` puts them in the record's
columns.
"""
from __future__ import annotations

import numpy as np
from pyins_records import LLA0, to_record

G_M_S2 = 9.80665
RAMP_S = 8.0

#: (duration s, track rate deg/s, climb rate m/s, ground-speed change m/s over the leg); a 30 deg
#: bank at 120 m/s turns at g tan(30 deg) / V = 2.7 deg/s, a 60 deg bank (2 g) at 8.1 deg/s
LEGS = ((40.0, 0.0, 0.0, 0.0), (60.0, 2.7, 0.0, 0.0), (30.0, 0.0, 0.0, 15.0), (40.0, 0.0, 8.0, 0.0),
        (30.0, -8.1, 0.0, 0.0), (40.0, -2.7, 0.0, -10.0), (30.0, 0.0, -6.0, 0.0), (30.0, 2.7, 0.0, 0.0))


def _smooth_steps(t, edges, values):
    """A piecewise-constant profile whose steps at `edges` are raised-cosine ramps of RAMP_S."""
    out = np.full_like(t, values[0])
    for edge, before, after in zip(edges, values[:-1], values[1:]):
        u = np.clip((t - edge + RAMP_S / 2) / RAMP_S, 0.0, 1.0)
        out += (after - before) * 0.5 * (1.0 - np.cos(np.pi * u))
    return out


def maneuver_flight(duration_s: float = 300.0, step_s: float = 0.1, speed0_m_s: float = 120.0,
                    heading0_deg: float = 30.0, legs=LEGS):
    """pyins' trajectory and ideal increments over `legs` repeated to `duration_s`."""
    from pyins import sim

    t = np.arange(0.0, duration_s + step_s / 2, step_s)
    pattern = list(legs)
    while sum(leg[0] for leg in pattern) < duration_s:
        pattern += list(legs)
    ends = np.cumsum([leg[0] for leg in pattern])
    edges = ends[:-1]
    turn = np.radians(_smooth_steps(t, edges, [leg[1] for leg in pattern]))
    climb = _smooth_steps(t, edges, [leg[2] for leg in pattern])
    # speed: the leg's change spread over it (an acceleration held over the leg)
    accel = _smooth_steps(t, edges, [leg[3] / leg[0] for leg in pattern])
    speed = speed0_m_s + np.concatenate([[0.0], np.cumsum(0.5 * (accel[1:] + accel[:-1]) * step_s)])
    track = np.radians(heading0_deg) + np.concatenate([[0.0], np.cumsum(0.5 * (turn[1:] + turn[:-1]) * step_s)])
    horizontal = np.sqrt(np.maximum(speed ** 2 - climb ** 2, 0.0))
    velocity_n = np.column_stack([horizontal * np.cos(track), horizontal * np.sin(track), -climb])
    roll = np.degrees(np.arctan2(speed * turn, G_M_S2))
    pitch = np.degrees(np.arcsin(climb / speed))
    heading = np.degrees(track)  # continuous: pyins interpolates the angles by splines
    rph = np.column_stack([roll, pitch, heading])
    return sim.generate_imu(t, np.asarray(LLA0, dtype=float), rph, velocity_n, sensor_type="increment")


def maneuver_record(duration_s: float = 300.0, step_s: float = 0.1, **kwargs):
    """The record (a DataFrame in the flight-record columns) of `maneuver_flight`."""
    trajectory, imu = maneuver_flight(duration_s, step_s, **kwargs)
    record = to_record(trajectory, imu)
    record["ref_heading_deg"] = record["ref_heading_deg"] % 360.0  # the format's range; pyins' is continuous
    return record
