"""A run's flight in local metres: what the trajectory plots and report thumbnails draw.

`track_frame(frame, maneuver)` turns a recorded run (`navloop.study.runs.run`'s frame:
geodetic true state, INS estimate, program trajectory) into north/east/down metres from the
start point (NED axes of the start, pymap3d), with the INS position error - the distance
between the INS estimate and the true position - against time.  The target point of seed
Table 3 is `target_ned_m(maneuver)` in the same axes.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["TRACK_COLUMNS", "read_track", "target_ned_m", "track_frame", "write_track"]

#: columns of a track (time_s is the index)
TRACK_COLUMNS = ("north_m", "east_m", "height_m", "program_north_m", "program_east_m", "program_height_m",
                 "ins_north_error_m", "ins_east_error_m", "ins_height_error_m", "ins_error_m")


def _start(maneuver):
    bc = maneuver.boundary_conditions()
    return bc, bc.latitude0_rad, bc.longitude0_rad, bc.height0_m


def target_ned_m(maneuver) -> tuple[float, float, float]:
    """The target point (seed Table 3) as north, east, down metres from the start.

    Parameters
    ----------
    maneuver : navloop.study.maneuvers.Maneuver
        The maneuver.

    Returns
    -------
    (float, float, float)
        North, east, down, m, in the NED axes of the initial point.
    """
    import pymap3d

    bc, lat0, lon0, h0 = _start(maneuver)
    n, e, d = pymap3d.geodetic2ned(bc.latitudeT_rad, bc.longitudeT_rad, bc.heightT_m, lat0, lon0, h0, deg=False)
    return float(n), float(e), float(d)


def track_frame(frame: pd.DataFrame, maneuver) -> pd.DataFrame:
    """Local-metre track of a recorded run; INS columns are NaN when the run has no INS
    (truth navigation).  The INS errors are estimate minus truth, in the start's NED axes
    (height error positive up).

    Parameters
    ----------
    frame : pandas.DataFrame
        A run's recorded frame (`navloop.study.runs.run`).
    maneuver : navloop.study.maneuvers.Maneuver
        Its maneuver (the origin).

    Returns
    -------
    pandas.DataFrame
        `TRACK_COLUMNS`, m, indexed by time_s.
    """
    import pymap3d

    _, lat0, lon0, h0 = _start(maneuver)
    col = frame.__getitem__
    n, e, _ = pymap3d.geodetic2ned(col("Aircraft.latitude_rad").to_numpy(), col("Aircraft.longitude_rad").to_numpy(),
                                   col("Aircraft.height_m").to_numpy(), lat0, lon0, h0, deg=False)
    pn, pe, pd_ = (col(f"PursuitGuidance.program_{k}_m").to_numpy() for k in ("north", "east", "down"))
    _, _, ph = pymap3d.ned2geodetic(pn, pe, pd_, lat0, lon0, h0, deg=False)
    out = pd.DataFrame({"north_m": n, "east_m": e, "height_m": col("Aircraft.height_m").to_numpy(),
                        "program_north_m": pn, "program_east_m": pe, "program_height_m": ph},
                       index=pd.Index(frame.index.to_numpy(), name="time_s"))
    if "StrapdownINS.latitude_rad" in frame:
        en, ee, _ = pymap3d.geodetic2ned(col("StrapdownINS.latitude_rad").to_numpy(),
                                         col("StrapdownINS.longitude_rad").to_numpy(),
                                         col("StrapdownINS.height_m").to_numpy(), lat0, lon0, h0, deg=False)
        out["ins_north_error_m"] = en - n
        out["ins_east_error_m"] = ee - e
        out["ins_height_error_m"] = col("StrapdownINS.height_m").to_numpy() - out["height_m"].to_numpy()
        out["ins_error_m"] = np.sqrt(out["ins_north_error_m"] ** 2 + out["ins_east_error_m"] ** 2
                                     + out["ins_height_error_m"] ** 2)
    else:
        for c in ("ins_north_error_m", "ins_east_error_m", "ins_height_error_m", "ins_error_m"):
            out[c] = np.nan
    return out


def write_track(track: pd.DataFrame, path) -> None:
    """CSV with 7 significant digits: centimetres of a 100-km track, and the micrometres of an
    ideal-sensor INS error, which a fixed millimetre format drew as a staircase.

    Parameters
    ----------
    track : pandas.DataFrame
        What `track_frame` returned.
    path : path-like
        The CSV file.
    """
    track.to_csv(path, float_format="%.7g")


def read_track(path) -> pd.DataFrame:
    """A track written by `write_track`.

    Parameters
    ----------
    path : path-like
        The CSV file.

    Returns
    -------
    pandas.DataFrame
        The track, indexed by time_s.
    """
    return pd.read_csv(path, index_col="time_s")
