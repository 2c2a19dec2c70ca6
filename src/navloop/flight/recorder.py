"""Writing a flight record from a co-simulation of the full loop (`navloop record`).

What a flight-test recorder holds, taken at every communication step of the master:
the IMU's *measured* increments, temperature and field readings (the IMUErrors outputs, before
any compensation), the barometric height the INS is damped with (the Aircraft's), and a
reference from the Aircraft's true state - every row for a reference INS, or GNSS-like
(position and velocity at 1 Hz with optional white noise, attitude absent).

`SIGNALS` maps each record column to the system output it is taken from and back; the replay
(`navloop.flight.replay`) feeds the same outputs from the record, so the two directions are
written once, here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from navloop.errors import InputError
from navloop.flight import record as fr

__all__ = ["SIGNALS", "REFERENCE_SIGNALS", "REFERENCES", "GNSS_INTERVAL_S", "signal_value", "record_flight",
           "record_frame"]

#: record column -> (system output "Component.variable", SI value per unit of the column)
SIGNALS: dict[str, tuple[str, float]] = {
    **{c: (f"IMUErrors.{c.replace('_rad', '_meas_rad')}", 1.0) for c in fr.GYRO},
    **{c: (f"IMUErrors.{c.replace('_m_s', '_meas_m_s')}", 1.0) for c in fr.ACCEL},
    fr.TEMPERATURE: ("IMUErrors.sensor_temperature_meas_degC", 1.0),
    **{c: (f"IMUErrors.mag_{c[1]}_meas_T", 1e-6) for c in fr.FIELD},
    fr.BARO_HEIGHT: ("Aircraft.barometric_height_m", 1.0),
}
#: reference column -> the Aircraft's true-state output it is taken from (degrees for angles)
REFERENCE_SIGNALS: dict[str, str] = {
    "ref_latitude_deg": "Aircraft.latitude_rad", "ref_longitude_deg": "Aircraft.longitude_rad",
    "ref_height_m": "Aircraft.height_m",
    "ref_vn_m_s": "Aircraft.velocity_north_m_s", "ref_ve_m_s": "Aircraft.velocity_east_m_s",
    "ref_vd_m_s": "Aircraft.velocity_down_m_s",
    "ref_roll_deg": "Aircraft.roll_rad", "ref_pitch_deg": "Aircraft.pitch_rad", "ref_heading_deg": "Aircraft.yaw_rad",
}
REFERENCES = ("truth", "gnss")
GNSS_INTERVAL_S = 1.0


def signal_value(column: str, record_values: np.ndarray) -> np.ndarray:
    """A record column in the SI unit of its system output (e.g. uT -> T).

    Division by the inverse factor, not multiplication, so that T -> uT -> T gives back more
    values bit for bit.

    Parameters
    ----------
    column : str
        A record column named in `SIGNALS`.
    record_values : numpy.ndarray
        Its values, in the record's unit.

    Returns
    -------
    numpy.ndarray
        The values in the unit of the system output `SIGNALS[column]` names (`record_values`
        itself when the factor is 1).
    """
    _, factor = SIGNALS[column]
    return record_values if factor == 1.0 else record_values / (1.0 / factor)


def record_frame(cosim, reference: str = "truth", gnss_sigma_m: float = 0.0, gnss_sigma_m_s: float = 0.0,
                 gnss_seed: int = 0):
    """The flight record of a co-simulation frame, one row per communication step.

    Parameters
    ----------
    cosim : pandas.DataFrame
        The co-simulation's recorded outputs, indexed by time (s), holding every output of
        `SIGNALS` and `REFERENCE_SIGNALS`.
    reference : str
        ``"truth"``: the Aircraft's true state on every row (a reference INS).  ``"gnss"``:
        position and velocity only at whole multiples of `GNSS_INTERVAL_S`, with white noise,
        attitude NaN; row 0 keeps the full, noise-free reference (the INS's alignment).
    gnss_sigma_m : float
        Standard deviation of the GNSS position noise per NED axis, m (``"gnss"`` only).
    gnss_sigma_m_s : float
        Standard deviation of the GNSS velocity noise per NED axis, m/s (``"gnss"`` only).
    gnss_seed : int
        Seed of the noise generator, PCG64(gnss_seed).

    Returns
    -------
    pandas.DataFrame
        The record in the format's columns (`navloop.flight.record`), angles in degrees.

    Raises
    ------
    navloop.errors.InputError
        `reference` is not one of `REFERENCES`, or a sigma is negative or not finite.
    """
    import pandas as pd

    from navloop_models import earth

    if reference not in REFERENCES:
        raise InputError("--reference", f"{reference!r}: choose from {', '.join(REFERENCES)}")
    for name, sigma in (("--gnss-sigma-m", gnss_sigma_m), ("--gnss-sigma-m-s", gnss_sigma_m_s)):
        if not (math.isfinite(sigma) and sigma >= 0.0):
            raise InputError(name, f"{sigma!r}: a standard deviation is a finite number >= 0")
    out = pd.DataFrame({fr.TIME: cosim.index.to_numpy(dtype=float)})
    for column, (source, factor) in SIGNALS.items():
        values = cosim[source].to_numpy()
        out[column] = values if factor == 1.0 else values * (1.0 / factor)
    for column, source in REFERENCE_SIGNALS.items():
        values = cosim[source].to_numpy()
        out[column] = np.degrees(values) if column.endswith("_deg") else values
    # IMUErrors publishes zero increments at initialisation: row 0 holds zeros as the format says
    if reference == "gnss":
        t = out[fr.TIME].to_numpy()
        fix = np.abs(t / GNSS_INTERVAL_S - np.round(t / GNSS_INTERVAL_S)) < 1e-6
        fix[0] = True
        rng = np.random.Generator(np.random.PCG64(gnss_seed))
        n = int(fix.sum())
        noise_ned = rng.standard_normal((n, 3)) * gnss_sigma_m
        noise_v = rng.standard_normal((n, 3)) * gnss_sigma_m_s
        noise_ned[0] = noise_v[0] = 0.0  # row 0: the alignment, exact
        lat = np.radians(out.loc[fix, "ref_latitude_deg"].to_numpy())
        h = out.loc[fix, "ref_height_m"].to_numpy()
        radii = np.array([earth.radii_of_curvature(x) for x in lat])
        d_lat = noise_ned[:, 0] / (radii[:, 0] + h)
        d_lon = noise_ned[:, 1] / ((radii[:, 1] + h) * np.cos(lat))
        if gnss_sigma_m > 0.0:
            out.loc[fix, "ref_latitude_deg"] += np.degrees(d_lat)
            out.loc[fix, "ref_longitude_deg"] += np.degrees(d_lon)
            out.loc[fix, "ref_height_m"] -= noise_ned[:, 2]
        if gnss_sigma_m_s > 0.0:
            for j, c in enumerate(fr.REFERENCE_VELOCITY):
                out.loc[fix, c] += noise_v[:, j]
        out.loc[~fix, list(fr.REFERENCE_POSITION + fr.REFERENCE_VELOCITY)] = np.nan
        out.loc[1:, list(fr.REFERENCE_ATTITUDE)] = np.nan
    return out


@dataclass
class Recording:
    """What `record_flight` returns: the record (format columns), the run's outcome, and the
    co-simulation's own frame (with the INS estimate, for comparisons)."""

    frame: object
    outcome: object
    cosim: object


def record_flight(spec, ssp=None, reference: str = "truth", gnss_sigma_m: float = 0.0, gnss_sigma_m_s: float = 0.0,
                  gnss_seed: int = 0, progress=False) -> Recording:
    """Co-simulate `spec`, recording every communication step, and make its flight record.

    Parameters
    ----------
    spec : navloop.study.runs.RunSpec
        The run; its variant must be ``"full"`` (the IMU is in the loop) and the maneuver's
        duration a whole number of its steps.
    ssp : path-like, optional
        The SSP to run (default `navloop.study.runs.DEFAULT_SSP`).
    reference, gnss_sigma_m, gnss_sigma_m_s, gnss_seed
        The reference the record holds, as in `record_frame`.
    progress : bool
        Show a progress bar over the run.

    Returns
    -------
    Recording
        The record (``frame``; ``None`` if the run failed), the run's outcome, and the
        co-simulation's own frame (with the INS estimate).

    Raises
    ------
    navloop.errors.InputError
        The variant is not ``"full"``, `reference` is unknown, the duration is not a whole
        number of steps, or a sigma is invalid (`record_frame`).
    """
    from navloop.study.runs import DEFAULT_SSP, run

    if spec.variant != "full":
        raise InputError("--variant", "a flight record needs the full loop (the IMU is in it)")
    if reference not in REFERENCES:
        raise InputError("--reference", f"{reference!r}: choose from {', '.join(REFERENCES)}")
    ins = tuple(f"StrapdownINS.{v}" for v in ("velocity_north_m_s", "velocity_east_m_s", "velocity_down_m_s",
                                               "roll_rad", "pitch_rad", "yaw_rad"))
    extra = tuple(s for s, _ in SIGNALS.values()) + tuple(REFERENCE_SIGNALS.values()) + ins
    outcome, cosim = run(spec, ssp or DEFAULT_SSP, record_interval_s=spec.step_s, progress=progress,
                         extra_record=extra)
    if outcome.status != "ok":
        return Recording(None, outcome, cosim)  # the caller reports the failure
    steps = outcome.duration_s / spec.step_s
    if abs(steps - round(steps)) > 1e-9 * steps:
        raise InputError("--step", f"{spec.step_s:g} s: the maneuver's {outcome.duration_s:g} s are not a whole "
                                   "number of steps, and a record's step must be uniform")
    frame = record_frame(cosim, reference, gnss_sigma_m, gnss_sigma_m_s, gnss_seed)
    return Recording(frame, outcome, cosim)
