"""Unit factors and physical constants used across NavLoop, written once.

Everything inside NavLoop is SI; these convert the units the seed and the sensor data
sheets print (deg/h, deg/h per microtesla, g, arc minutes) at the edges.
"""
from __future__ import annotations

import math

__all__ = ["ARCMIN_RAD", "DEG_H_PER_UT_TO_RAD_S_PER_T", "DEG_H_TO_RAD_S", "STANDARD_GRAVITY_M_S2"]

#: 1 deg/h in rad/s
DEG_H_TO_RAD_S = math.pi / 180.0 / 3600.0
#: 1 deg/h per microtesla in rad/s per tesla (mu as the seed prints it, DIGEST section 4)
DEG_H_PER_UT_TO_RAD_S_PER_T = DEG_H_TO_RAD_S / 1e-6
#: standard gravity g_n (CGPM 1901), m/s^2: the "g" of data sheets (mg, g-sensitivity)
STANDARD_GRAVITY_M_S2 = 9.80665
#: one arc minute in rad
ARCMIN_RAD = math.radians(1.0 / 60.0)
