"""Identification of constructive parameters from steady flight (seed ch. 4).

The seed recovers the washed surface S_op, the engine setting angle alpha_P and the
zero-lift angle of attack alpha0 of its transport "from steady cruise".  In steady level
flight the two force balances of seed eq. (17) hold at every trim point i:

    P_i cos(alpha_i + alpha_P) - X(alpha_i; S_op, alpha0) = 0
    P_i sin(alpha_i + alpha_P) + Y(alpha_i; S_op, alpha0) - m_i g_i = 0

with X, Y of (17) at the point's speed and ISA density.  `identify_constructive_parameters`
solves them for (S_op, alpha_P, alpha0) by nonlinear least squares over all points
(scipy.optimize.least_squares), each residual scaled by m_i g_i, and reports standard
errors from the Jacobian at the solution.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from navloop.errors import InputError
from navloop_models import aero, atmosphere, earth

__all__ = ["AeroIdentification", "identify_constructive_parameters", "TRIM_COLUMNS", "trim_points",
           "validate_trim_frame"]

TRIM_COLUMNS = ("speed_m_s", "height_m", "mass_kg", "thrust_N", "alpha_rad")


@dataclass
class AeroIdentification:
    """The constructive parameters identified from trim points (`identify_constructive_parameters`).

    Attributes
    ----------
    wetted_area_m2 : float
        Washed surface S_op, m^2.
    engine_setting_angle_rad : float
        Engine setting angle alpha_P, rad.
    zero_lift_aoa_rad : float
        Zero-lift angle of attack alpha0, rad.
    standard_errors : dict of str to float
        Standard error of each, same keys and units.
    residual_rms : float
        RMS of the force-balance residuals relative to m g.
    points : int
        Trim points used.
    """

    wetted_area_m2: float
    engine_setting_angle_rad: float
    zero_lift_aoa_rad: float
    standard_errors: dict[str, float]
    residual_rms: float
    points: int

    def as_json(self) -> dict:
        """The result as JSON data (angles in degrees, each with its standard error and unit).

        Returns
        -------
        dict
            {parameters: {name: {estimate, se, unit}}, residual_rms_rel, points}.
        """
        return {
            "parameters": {
                "wetted_area_m2": {"estimate": self.wetted_area_m2, "se": self.standard_errors["wetted_area_m2"],
                                   "unit": "m2"},
                "engine_setting_angle_deg": {"estimate": math.degrees(self.engine_setting_angle_rad),
                                             "se": math.degrees(self.standard_errors["engine_setting_angle_rad"]),
                                             "unit": "deg"},
                "zero_lift_aoa_deg": {"estimate": math.degrees(self.zero_lift_aoa_rad),
                                      "se": math.degrees(self.standard_errors["zero_lift_aoa_rad"]), "unit": "deg"},
            },
            "residual_rms_rel": self.residual_rms,
            "points": self.points,
        }


def trim_points(airframe: aero.AircraftData, speeds_m_s, heights_m, latitude_rad: float = math.radians(50.0)) -> pd.DataFrame:
    """Steady level-flight points of the Aircraft model (control law (16) with n_x = 0, n_y = 1).

    Parameters
    ----------
    airframe : navloop_models.aero.AircraftData
        The airframe.
    speeds_m_s : iterable of float
        True airspeeds, m/s.
    heights_m : iterable of float
        Heights, m (ISA density, normal gravity there).
    latitude_rad : float
        Latitude of the points, rad (normal gravity).

    Returns
    -------
    pandas.DataFrame
        One row per (height, speed): speed_m_s, height_m, mass_kg, thrust_N, alpha_rad,
        latitude_rad.
    """
    rows = []
    for h in heights_m:
        for v in speeds_m_s:
            g = earth.normal_gravity_m_s2(latitude_rad, h)
            thrust, alpha = aero.level_trim(airframe, v, atmosphere.density_kg_m3(h), g)
            rows.append({"speed_m_s": v, "height_m": h, "mass_kg": airframe.mass_kg, "thrust_N": thrust,
                         "alpha_rad": alpha, "latitude_rad": latitude_rad})
    return pd.DataFrame(rows)


def validate_trim_frame(df: pd.DataFrame, where: str) -> pd.DataFrame:
    """Check a frame of trim points: the columns `TRIM_COLUMNS`, finite numbers in range, and at
    least two distinct points.

    Parameters
    ----------
    df : pandas.DataFrame
        The points (converted to numbers in place).
    where : str
        The file they came from, for the error message (rows are counted as in the CSV).

    Returns
    -------
    pandas.DataFrame
        `df`, numeric.

    Raises
    ------
    navloop.errors.InputError
        A missing column, a value that is not a finite number or is out of range, or fewer
        than two distinct points.
    """
    missing = [c for c in TRIM_COLUMNS if c not in df.columns]
    if missing:
        raise InputError(where, f"missing column(s) {', '.join(missing)} (need {', '.join(TRIM_COLUMNS)})")
    for col in TRIM_COLUMNS:
        values = pd.to_numeric(df[col], errors="coerce")
        bad = values.isna() | ~np.isfinite(values.fillna(0.0))
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0]) + 2  # +1 header, +1 one-based
            raise InputError(f"{where}: row {row}", f"column {col}: {df[col].iloc[row - 2]!r} is not a finite number")
        df[col] = values
    for col in ("speed_m_s", "mass_kg"):
        if (df[col] <= 0).any():
            row = int(np.flatnonzero((df[col] <= 0).to_numpy())[0]) + 2
            raise InputError(f"{where}: row {row}", f"column {col} must be positive")
    bounds = {"height_m": (-5000.0, 80000.0, "the atmosphere model's range"), "speed_m_s": (0.0, 3000.0, "m/s"),
              "alpha_rad": (-1.5, 1.5, "rad"), "thrust_N": (0.0, 1e8, "N"), "mass_kg": (0.0, 1e7, "kg"),
              "latitude_rad": (-math.pi / 2, math.pi / 2, "rad")}
    for col, (lo, hi, what) in bounds.items():
        if col in df.columns:
            values = pd.to_numeric(df[col], errors="coerce")
            bad = ~((values >= lo) & (values <= hi))
            if bad.any():
                row = int(np.flatnonzero(bad.to_numpy())[0]) + 2
                raise InputError(f"{where}: row {row}", f"column {col} is {df[col].iloc[row - 2]!r}, outside "
                                                        f"{lo:g}..{hi:g} ({what})")
    distinct = len(df[list(TRIM_COLUMNS)].drop_duplicates())
    if distinct < 2:
        raise InputError(where, f"{distinct} distinct trim point(s) in {len(df)} rows: need at least 2 "
                                "for 3 unknowns (2 equations each)")
    return df


def identify_constructive_parameters(points: pd.DataFrame, airframe: aero.AircraftData = aero.AircraftData(),  # noqa: B008 (frozen)
                                     where: str = "trim points") -> AeroIdentification:
    """Least squares for S_op, alpha_P, alpha0 (module docstring); other airframe data known.

    Parameters
    ----------
    points : pandas.DataFrame
        Trim points with `TRIM_COLUMNS` (and optionally latitude_rad), SI.
    airframe : navloop_models.aero.AircraftData
        The airframe data taken as known (the three unknowns are replaced).
    where : str
        Where the points came from, for error messages.

    Returns
    -------
    AeroIdentification
        The estimates with their standard errors.

    Raises
    ------
    navloop.errors.InputError
        Bad points (`validate_trim_frame`), or points that determine fewer than the three
        parameters.
    """
    from scipy.optimize import least_squares

    df = validate_trim_frame(points.copy(), where)
    lat = df["latitude_rad"].to_numpy() if "latitude_rad" in df else np.full(len(df), math.radians(50.0))
    v, h, m = df["speed_m_s"].to_numpy(), df["height_m"].to_numpy(), df["mass_kg"].to_numpy()
    thrust, alpha = df["thrust_N"].to_numpy(), df["alpha_rad"].to_numpy()
    rho = np.array([atmosphere.density_kg_m3(x) for x in h])
    g = np.array([earth.normal_gravity_m_s2(a, b) for a, b in zip(lat, h)])
    weight = m * g

    def residuals(theta):
        s_op, a_p, a_0 = theta
        data = replace(airframe, wetted_area_m2=s_op, engine_setting_angle_rad=a_p, zero_lift_aoa_rad=a_0)
        out = []
        for i in range(len(v)):
            drag, lift = aero.aero_forces_N(data, alpha[i], v[i], rho[i])
            out.append((thrust[i] * math.cos(alpha[i] + a_p) - drag) / weight[i])
            out.append((thrust[i] * math.sin(alpha[i] + a_p) + lift - weight[i]) / weight[i])
        return np.array(out)

    x0 = np.array([airframe.wing_area_m2, 0.0, 0.0])  # S_op ~ wing area, angles zero: no peeking
    sol = least_squares(residuals, x0, x_scale=np.array([100.0, 0.01, 0.01]), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    rank = int(np.linalg.matrix_rank(sol.jac))
    if rank < 3:  # the points do not determine the parameters: an interval of "± 0" would be a lie
        raise InputError(where, f"the trim points determine only {rank} of the 3 parameters (S_op, alpha_P, "
                                "alpha0): give points at different speeds or heights")
    dof = max(1, sol.fun.size - 3)
    s2 = float(sol.fun @ sol.fun) / dof
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * s2
        se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    except np.linalg.LinAlgError:
        se = np.full(3, np.nan)
    return AeroIdentification(float(sol.x[0]), float(sol.x[1]), float(sol.x[2]),
                              {"wetted_area_m2": float(se[0]), "engine_setting_angle_rad": float(se[1]),
                               "zero_lift_aoa_rad": float(se[2])},
                              float(np.sqrt(np.mean(sol.fun ** 2))), len(v))
