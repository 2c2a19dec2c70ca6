"""Main geomagnetic field from IGRF-14 via the `ppigrf` package.

`ppigrf.igrf` costs about 8 ms a call (it re-reads its coefficient file), so callers
evaluate it at coarse intervals along the flight (the field changes by < 0.1 % over
10 km) rather than every step.
"""
from __future__ import annotations

import datetime as _dt
import math

__all__ = ["decimal_year_to_datetime", "field_ned_T"]


def decimal_year_to_datetime(year: float) -> _dt.datetime:
    y = int(math.floor(year))
    start = _dt.datetime(y, 1, 1)
    end = _dt.datetime(y + 1, 1, 1)
    return start + (end - start) * (year - y)


def field_ned_T(lat_rad: float, lon_rad: float, height_m: float, decimal_year: float) -> tuple[float, float, float]:
    """IGRF main field (north, east, down) in tesla at a geodetic point and date."""
    import ppigrf

    b_e, b_n, b_u = ppigrf.igrf(math.degrees(lon_rad), math.degrees(lat_rad), height_m / 1000.0,
                                decimal_year_to_datetime(decimal_year))
    return (float(b_n.ravel()[0]) * 1e-9, float(b_e.ravel()[0]) * 1e-9, -float(b_u.ravel()[0]) * 1e-9)
