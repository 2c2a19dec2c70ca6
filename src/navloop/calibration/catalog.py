"""The catalog of candidate physical effects: each effect defined once.

Plain Python data, no host dependencies (no numpy, pandas, statsmodels), so that the FMU
build can import it too.  Each :class:`Effect` has

* ``name`` -- how a user writes it in ``--model`` / ``--add`` and how ``discover`` reports it;
* ``kind`` -- the laboratory experiment whose data carry its regressor (thermal, accel, magnetic);
* ``expression`` -- the regressor over the measured variables, in the term language of
  :mod:`navloop.calibration.terms` (``+`` joins the columns of a multi-column effect);
* ``meaning`` -- the physical mechanism, one line;
* ``parameter`` / ``unit`` -- what its coefficient is called and its unit (lab units);
* ``seed`` -- where the seed has it;
* ``compensator`` -- the Compensator parameter(s) its coefficient becomes (``{a}`` the IMU
  axis, ``{c}`` the field component), ``None`` if the Compensator has none, ``"lab"`` if the
  effect belongs to the laboratory set-up (the table's own angle error), not to the sensor.

The variables of each kind (:data:`VARIABLES`) are computed from the laboratory files by
:mod:`navloop.calibration.discover`.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["CATALOG", "DEFAULT_MODELS", "TARGETS", "VARIABLES", "Effect", "effects", "lookup"]


@dataclass(frozen=True)
class Effect:
    name: str
    kind: str
    expression: str
    meaning: str
    parameter: str
    unit: str
    seed: str = ""
    compensator: str | None = None


#: measured variables per kind: name -> (meaning, unit)
VARIABLES = {
    "thermal": {
        "tau": ("0.1 (T - 20 degC), T the 60-s mean sensor temperature", "1"),
        "dtau": ("100 dT/dt, the 60-s mean temperature rate in degC/s", "1"),
        "t": ("elapsed time at the window centre", "h"),
        "Bx": ("magnetic field along the sensor x axis (column Bx_uT)", "uT"),
        "By": ("magnetic field along the sensor y axis (column By_uT)", "uT"),
        "Bz": ("magnetic field along the sensor z axis (column Bz_uT)", "uT"),
        "sin_heading": ("sine of the table heading (column heading_deg)", "1"),
        "cos_heading": ("cosine of the table heading", "1"),
    },
    "accel": {
        "gs": ("g sin(alpha*): gravity along the set sensitive axis (eq. (3))", "m/s2"),
        "gc": ("g cos(alpha*): gravity normal to it in the tilt plane (eq. (3))", "m/s2"),
        "series": ("the series (one indicator column per series)", "1"),
    },
    "magnetic": {
        "Bx": ("site field along the module X axis at this heading and orientation", "uT"),
        "By": ("site field along the module Y axis (left of X)", "uT"),
        "Bz": ("site field along the module Z axis (up when upright)", "uT"),
        "sin_heading": ("sine of the module X heading", "1"),
        "cos_heading": ("cosine of the module X heading", "1"),
        "t": ("elapsed time in the run (rows / --rate-hz)", "h"),
    },
}

#: default target column per kind (what the model explains)
TARGETS = {"thermal": "rate_deg_h", "accel": "specific_force_error_m_s2", "magnetic": "rate_deg_h"}

#: the model each kind's ``calibrate`` fits (seed eq. (8), eq. (3), eq. (11)-(13))
DEFAULT_MODELS = {"thermal": "1 + tau + dtau + tau*dtau", "accel": "bias + scale_factor + table_angle",
                  "magnetic": "1 + Bx + By + Bz"}

_EQ4 = "seed eq. (4)"
_K = "gyro_{a}_K{ij}_rad_s"

CATALOG = (
    # -- thermal chamber: the ten terms of eq. (4), time, field, heading ------------------------
    Effect("1", "thermal", "1", "drift at 20 degC and zero temperature rate (Earth rate included)",
           "K00", "deg/h", _EQ4, "gyro_{a}_K00_rad_s"),
    Effect("tau", "thermal", "tau", "drift proportional to the temperature offset from 20 degC",
           "K10", "deg/h", _EQ4, "gyro_{a}_K10_rad_s"),
    Effect("tau^2", "thermal", "tau^2", "second-order temperature sensitivity", "K20", "deg/h", _EQ4,
           "gyro_{a}_K20_rad_s"),
    Effect("tau^3", "thermal", "tau^3", "third-order temperature sensitivity", "K30", "deg/h", _EQ4,
           "gyro_{a}_K30_rad_s"),
    Effect("dtau", "thermal", "dtau", "drift proportional to the temperature rate (thermal gradients "
           "in the coil, Shupe effect)", "K01", "deg/h", _EQ4, "gyro_{a}_K01_rad_s"),
    Effect("dtau^2", "thermal", "dtau^2", "second-order temperature-rate sensitivity", "K02", "deg/h", _EQ4,
           "gyro_{a}_K02_rad_s"),
    Effect("dtau^3", "thermal", "dtau^3", "third-order temperature-rate sensitivity", "K03", "deg/h", _EQ4,
           "gyro_{a}_K03_rad_s"),
    Effect("tau*dtau", "thermal", "tau*dtau", "coupling of temperature and its rate, the term the seed's "
           "model (8) adds to (9)", "K11", "deg/h", _EQ4, "gyro_{a}_K11_rad_s"),
    Effect("tau^2*dtau", "thermal", "tau^2*dtau", "rate sensitivity growing with the square of the "
           "temperature offset", "K21", "deg/h", _EQ4, "gyro_{a}_K21_rad_s"),
    Effect("tau^3*dtau", "thermal", "tau^3*dtau", "rate sensitivity growing with the cube of the "
           "temperature offset", "K31", "deg/h", _EQ4, "gyro_{a}_K31_rad_s"),
    Effect("t", "thermal", "t", "in-run drift no temperature term follows (ageing, a slow bias trend)",
           "drift_rate", "deg/h per h"),
    Effect("field", "thermal", "Bx + By + Bz", "magnetic sensitivity of the gyro (Faraday effect in the "
           "fibre coil), one row of mu", "mu_{a}x, mu_{a}y, mu_{a}z", "deg/h per uT", "seed §4, eq. (13)",
           "gyro_mu_{a}{c}_rad_s_T"),
    Effect("heading", "thermal", "sin_heading + cos_heading", "a horizontal Earth-rate or field component "
           "that turns with the table", "A_s, A_c", "deg/h", "seed eq. (11)"),
    # -- tilt table: eq. (3) regressors and what a real accelerometer adds ----------------------
    Effect("bias", "accel", "1", "zero offset d_a of the accelerometer", "d_a", "m/s2", "seed eq. (3)",
           "accel_{a}_zero_offset_m_s2"),
    Effect("scale_factor", "accel", "gs", "scale-factor error: output proportional to the gravity "
           "component (coefficient -d_k/k_H)", "-d_k/k_H", "1", "seed eq. (3)", "accel_{a}_scale_factor_error"),
    Effect("table_angle", "accel", "gc", "the tilt table's own angle-setting error d_alpha",
           "d_alpha", "rad", "seed eq. (3)", "lab"),
    Effect("cross_axis", "accel", "gc", "cross-axis sensitivity: response to gravity normal to the "
           "sensitive axis in the tilt plane", "cross-axis coefficient", "1"),
    Effect("nonlinearity", "accel", "gs^2", "second-order scale factor (output in the square of the "
           "projected gravity)", "K2", "1/(m/s2)"),
    Effect("cubic", "accel", "gs^3", "third-order scale factor", "K3", "1/(m/s2)^2"),
    Effect("series_bias", "accel", "series", "a zero offset that changes between series (re-levelling the "
           "table, switch-on to switch-on bias)", "d_a per series", "m/s2", "seed §2 step 4", "lab"),
    # -- magnetic turntable: eq. (11)-(13) with the field resolved on the module axes ------------
    Effect("1", "magnetic", "1", "the gyro bias dOmega at the turntable's temperature", "dOmega", "deg/h",
           "seed eq. (12)", "lab"),
    Effect("Bx", "magnetic", "Bx", "magnetic sensitivity to the field along X", "mu_{A}X", "deg/h per uT",
           "seed eq. (13)", "gyro_mu_{a}x_rad_s_T"),
    Effect("By", "magnetic", "By", "magnetic sensitivity to the field along Y", "mu_{A}Y", "deg/h per uT",
           "seed eq. (13)", "gyro_mu_{a}y_rad_s_T"),
    Effect("Bz", "magnetic", "Bz", "magnetic sensitivity to the field along Z (seen by the reversal)",
           "mu_{A}Z", "deg/h per uT", "seed eq. (12)", "gyro_mu_{a}z_rad_s_T"),
    Effect("heading", "magnetic", "sin_heading + cos_heading", "heading-setting error or a horizontal "
           "rate turning with the table", "A_s, A_c", "deg/h", "seed eq. (11)", "lab"),
    Effect("field_quadratic", "magnetic", "Bx^2 + Bx*By + By^2", "second-order magnetic sensitivity",
           "mu2", "deg/h per uT^2"),
    Effect("t", "magnetic", "t", "in-run drift (a slow bias trend during the run)", "drift_rate", "deg/h per h"),
)


def effects(kind: str) -> tuple:
    """The catalog entries of one kind, in catalog order."""
    return tuple(e for e in CATALOG if e.kind == kind)


def lookup(kind: str, name: str):
    """The entry called ``name`` for ``kind``, or None."""
    for e in CATALOG:
        if e.kind == kind and e.name == name:
            return e
    return None
