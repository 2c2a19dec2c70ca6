"""Sensor noise added to ideal increments by the tests' own code (not the IMUErrors model):
white noise (angle / velocity random walk) and a first-order Gauss-Markov bias per axis,
stationary from the start, held over each step - the textbook discretisation."""
from __future__ import annotations

import numpy as np

from navloop.flight import record as fr


def add_noise(frame, step_s: float, seed: int, gyro_arw_rad_sqrt_s: float, gyro_bias_rad_s: float,
              gyro_tau_s: float, accel_vrw_m_s_sqrt_s: float, accel_bias_m_s2: float, accel_tau_s: float):
    rng = np.random.default_rng(seed)
    out = frame.copy()
    n = len(out) - 1  # row 0 stays zero
    for cols, white, sigma, tau in ((fr.GYRO, gyro_arw_rad_sqrt_s, gyro_bias_rad_s, gyro_tau_s),
                                    (fr.ACCEL, accel_vrw_m_s_sqrt_s, accel_bias_m_s2, accel_tau_s)):
        phi = np.exp(-step_s / tau)
        for c in cols:
            bias = np.empty(n)
            b = sigma * rng.standard_normal()
            for k in range(n):
                bias[k] = b
                b = phi * b + sigma * np.sqrt(1.0 - phi * phi) * rng.standard_normal()
            out.loc[1:, c] = out.loc[1:, c].to_numpy() + bias * step_s + white * np.sqrt(step_s) * rng.standard_normal(n)
    return out
