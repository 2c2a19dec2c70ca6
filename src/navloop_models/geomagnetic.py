"""Main geomagnetic field from IGRF-14 via the `ppigrf` package.

`ppigrf.igrf` costs about 14 ms a call: it re-reads its coefficient file and interpolates the
coefficients to the date with pandas on every call.  The date of a flight is fixed, so
`field_ned_T` does that part once per (file, date) (`_coefficients_at`) and then runs, for
each point, the very steps of `ppigrf.igrf` / `ppigrf.igrf_gc` (ppigrf 2.1: geodetic to
geocentric, Schmidt-normalised Legendre functions, the spherical-harmonic sums, geocentric
to geodetic) on ppigrf's own functions and arrays of the same shapes - so the result is
bit-identical to `ppigrf.igrf` (tests/unit/navloop_models/test_geomagnetic_cache.py checks
it on random points) at about a sixth of the cost.  Callers still evaluate it at coarse
intervals along the flight (the field changes by < 0.1 % over 10 km).
"""
from __future__ import annotations

import datetime as _dt
import math
from functools import cache

__all__ = ["decimal_year_to_datetime", "field_ned_T", "field_ned_T_reference"]


def decimal_year_to_datetime(year: float) -> _dt.datetime:
    y = int(math.floor(year))
    start = _dt.datetime(y, 1, 1)
    end = _dt.datetime(y + 1, 1, 1)
    return start + (end - start) * (year - y)


@cache
def _coefficients_at(coeff_fn: str, decimal_year: float):
    """The IGRF Gauss coefficients interpolated to one date, as `ppigrf.igrf_gc` computes them
    (min_degree 1, max_degree 13), with the wave-number arrays it derives from them."""
    import numpy as np
    from ppigrf import ppigrf as pp

    g, h = pp.read_shc(coeff_fn)
    date = np.array([decimal_year_to_datetime(decimal_year)])
    if np.any(date > g.index[-1]) or np.any(date < g.index[0]):
        print(f'Warning: You provided date(s) not covered by coefficient file \n({g.index[0].date()} to {g.index[-1].date()})')
    keys = g.keys()
    n, m = np.array([k for k in g.columns]).T
    n, m = n.reshape((1, -1)), m.reshape((1, -1))
    index = g.index.union(date)
    g = g.reindex(index).groupby(index).first()
    h = h.reindex(index).groupby(index).first()
    g = g.interpolate(method='time').loc[date, :]
    h = h.interpolate(method='time').loc[date, :]
    nn, mm = np.tile(n, 2), np.tile(m, 2)
    n_map = ((nn >= 1) & (nn <= 13)).astype(int)
    return keys, m, nn, mm, n_map, g.values, h.values


def field_ned_T(lat_rad: float, lon_rad: float, height_m: float, decimal_year: float) -> tuple[float, float, float]:
    """IGRF main field (north, east, down) in tesla at a geodetic point and date (module docstring)."""
    import numpy as np
    from ppigrf import ppigrf as pp

    keys, m, nn, mm, n_map, g, h = _coefficients_at(pp.shc_fn, decimal_year)
    lon, lat, hk = np.broadcast_arrays(math.degrees(lon_rad), math.degrees(lat_rad), height_m / 1000.0)
    lon, lat, hk = (x.flatten() for x in (lon, lat, hk))
    theta, r, _, __ = pp.geod2geoc(lat, hk, hk, hk)
    theta_c, r_c, phi = (x.flatten().reshape((-1, 1)) for x in np.broadcast_arrays(theta, r, lon))
    P, dP = pp.get_legendre(theta_c, keys)
    phi_rad = np.radians(phi)
    cosmphi = np.cos(phi_rad * m)
    sinmphi = np.sin(phi_rad * m)
    RE = pp.RE
    G = n_map * (RE / r_c) ** (nn + 2) * (nn + 1) * np.hstack((P * cosmphi, P * sinmphi))
    b_r = G.dot(np.hstack((g, h)).T).T
    G = - n_map * (RE / r_c) ** (nn + 1) * np.hstack((dP * cosmphi, dP * sinmphi)) \
        * RE / r_c
    b_theta = G.dot(np.hstack((g, h)).T).T
    G = - n_map * (RE / r_c) ** (nn + 1) * mm * np.hstack((-P * sinmphi, P * cosmphi)) \
        * RE / r_c / np.sin(np.radians(theta_c))
    b_e = G.dot(np.hstack((g, h)).T).T
    _lat, _h, b_n, b_u = pp.geoc2geod(theta, r, b_theta.reshape((1, 1)), b_r.reshape((1, 1)))
    return (float(np.ravel(b_n)[0]) * 1e-9, float(b_e.ravel()[0]) * 1e-9, -float(np.ravel(b_u)[0]) * 1e-9)


def field_ned_T_reference(lat_rad: float, lon_rad: float, height_m: float,
                          decimal_year: float) -> tuple[float, float, float]:
    """`field_ned_T` through `ppigrf.igrf` itself (the reference the cached path is tested equal to)."""
    import ppigrf

    b_e, b_n, b_u = ppigrf.igrf(math.degrees(lon_rad), math.degrees(lat_rad), height_m / 1000.0,
                                decimal_year_to_datetime(decimal_year))
    return (float(b_n.ravel()[0]) * 1e-9, float(b_e.ravel()[0]) * 1e-9, -float(b_u.ravel()[0]) * 1e-9)
