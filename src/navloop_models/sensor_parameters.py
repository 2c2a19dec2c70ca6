"""The error-model parameters shared by the IMUErrors FMU (true values) and the Compensator
FMU (their calibration estimates): one naming scheme, one flattening, one documentation.

The Compensator's estimate parameters carry exactly the names of the IMUErrors parameters
they estimate, so that a calibration set, `estimates_from_truth` and the SSP parameter sets
line up name for name.  Seed eq. (1): X_meas = (1 + dM)(A^-1 X* + dX + xi), eq. (4) thermal
drift terms, DIGEST §4 magnetic sensitivity mu.
"""
from __future__ import annotations

from navloop_models.effects import ADDITIVE_PARAMETER_NAMES, AXES, MISALIGNMENT_PAIRS, sensor_effect

__all__ = ["AXES", "error_model_doc", "error_model_fields", "error_model_flat", "misalignment_matrix",
           "MISALIGNMENT_PAIRS", "TERM_NAMES", "thermal_terms"]

#: coefficient order of seed eq. (4): K_ij multiplies tau^i dtau^j
TERM_NAMES = ("K00", "K10", "K20", "K30", "K01", "K02", "K03", "K11", "K21", "K31")


def thermal_terms(tau, dtau) -> tuple:
    """The ten regressors of seed eq. (4) in TERM_NAMES order (floats, or numpy arrays
    element-wise: plain arithmetic).

    Parameters
    ----------
    tau : float or numpy.ndarray
        Scaled temperature tau = 0.1 (T - T0), T in degC, T0 = 20 degC.
    dtau : float or numpy.ndarray
        Scaled temperature rate dtau = 100 dT/dt, dT/dt in degC/s.

    Returns
    -------
    tuple
        The ten regressors.
    """
    t2 = tau * tau
    t3 = t2 * tau
    return (1.0, tau, t2, t3, dtau, dtau * dtau, dtau * dtau * dtau, tau * dtau, t2 * dtau, t3 * dtau)


def misalignment_matrix(angles_rad) -> tuple:
    """A^-1 = I + E of seed eq. (1) from the six angles in MISALIGNMENT_PAIRS order.

    Parameters
    ----------
    angles_rad : sequence of 6 float
        Misalignment angles xy, xz, yx, yz, zx, zy, rad.

    Returns
    -------
    tuple of 3 tuples of float
        I + E, row by row.
    """
    xy, xz, yx, yz, zx, zy = angles_rad
    return ((1.0, xy, xz), (yx, 1.0, yz), (zx, zy, 1.0))


def error_model_flat(p) -> dict[str, float]:
    """The deterministic error-model fields of `p` (IMUErrors or Compensator parameters) by
    FMU variable name, in declaration order.

    Parameters
    ----------
    p : ImuErrorParameters or CompensatorParameters
        The parameters.

    Returns
    -------
    dict of str to float
        {FMU variable name: value}.
    """
    out: dict[str, float] = {}
    for i, a in enumerate(AXES):
        out[f"accel_{a}_zero_offset_m_s2"] = p.accel_zero_offset_m_s2[i]
    for i, a in enumerate(AXES):
        out[f"accel_{a}_scale_factor_error"] = p.accel_scale_factor_error[i]
    for i, ij in enumerate(MISALIGNMENT_PAIRS):
        out[f"accel_misalignment_{ij}_rad"] = p.accel_misalignment_rad[i]
    for i, a in enumerate(AXES):
        for k, term in enumerate(TERM_NAMES):
            out[f"gyro_{a}_{term}_rad_s"] = p.gyro_thermal_coefficients_rad_s[i][k]
    for i, a in enumerate(AXES):
        for j, b in enumerate(AXES):
            out[f"gyro_mu_{a}{b}_rad_s_T"] = p.gyro_magnetic_sensitivity_rad_s_per_T[i][j]
    for i, a in enumerate(AXES):
        out[f"gyro_{a}_scale_factor_error"] = p.gyro_scale_factor_error[i]
    for i, ij in enumerate(MISALIGNMENT_PAIRS):
        out[f"gyro_misalignment_{ij}_rad"] = p.gyro_misalignment_rad[i]
    for name, value in zip(ADDITIVE_PARAMETER_NAMES, p.additive_coefficients):
        out[name] = value
    return out


def error_model_fields(values: dict) -> dict[str, tuple]:
    """The inverse of `error_model_flat`: the tuple-valued fields from FMU variable names.

    Parameters
    ----------
    values : dict
        {FMU variable name: value}; additive coefficients missing from it are 0.

    Returns
    -------
    dict of str to tuple
        {dataclass field name: tuple value}.
    """
    v = values
    return dict(
        accel_zero_offset_m_s2=tuple(float(v[f"accel_{a}_zero_offset_m_s2"]) for a in AXES),
        accel_scale_factor_error=tuple(float(v[f"accel_{a}_scale_factor_error"]) for a in AXES),
        accel_misalignment_rad=tuple(float(v[f"accel_misalignment_{ij}_rad"]) for ij in MISALIGNMENT_PAIRS),
        gyro_thermal_coefficients_rad_s=tuple(
            tuple(float(v[f"gyro_{a}_{t}_rad_s"]) for t in TERM_NAMES) for a in AXES),
        gyro_magnetic_sensitivity_rad_s_per_T=tuple(
            tuple(float(v[f"gyro_mu_{a}{b}_rad_s_T"]) for b in AXES) for a in AXES),
        gyro_scale_factor_error=tuple(float(v[f"gyro_{a}_scale_factor_error"]) for a in AXES),
        gyro_misalignment_rad=tuple(float(v[f"gyro_misalignment_{ij}_rad"]) for ij in MISALIGNMENT_PAIRS),
        additive_coefficients=tuple(float(v.get(n, 0.0)) for n in ADDITIVE_PARAMETER_NAMES),
    )


def error_model_doc(name: str, estimated: bool = False) -> tuple[str, str, str] | None:
    """(unit, meaning, seed eq.) of an error-model parameter from its name, or None.

    Parameters
    ----------
    name : str
        FMU variable name of an error-model parameter.
    estimated : bool, optional
        Describe it as an estimate (the Compensator's copy).

    Returns
    -------
    (str, str, str) or None
        (unit, meaning, seed equation numbers), or None for a name that is not an error-model parameter.
    """
    parts = name.split("_")
    what = "estimated " if estimated else ""
    if name in ADDITIVE_PARAMETER_NAMES:
        e = sensor_effect(name)
        return e.family.unit, f"{what}{e.meaning}", e.family.seed
    if name.endswith("_zero_offset_m_s2"):
        return "m/s2", f"{what}accelerometer {parts[1]} zero offset d_a", "1, 2"
    if name.endswith("_scale_factor_error"):
        return "1", f"{what}{parts[0]} {parts[1]} scale-factor error dM", "1"
    if "_misalignment_" in name:
        i, j = parts[2]
        return "rad", f"{what}{parts[0]} misalignment: sensitive axis {i} towards base axis {j} (A^-1 = I + E)", "1"
    if name.startswith("gyro_mu_"):
        i, j = parts[2]
        return "rad/(s.T)", f"{what}gyro magnetic sensitivity mu_{i.upper()}{j.upper()} (drift per tesla of B_{j})", \
            "11-13"
    if parts[0] == "gyro" and parts[2].startswith("K"):
        t = parts[2]
        extra = " (K00 less Omega_ref: the in-flight zero offset)" if t == "K00" else ""
        return "rad/s", f"{what}gyro {parts[1]} drift coefficient {t} of tau^{t[1]} dtau^{t[2]}{extra}", "4, 10"
    return None
