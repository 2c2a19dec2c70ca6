"""Main geomagnetic field from IGRF-14 via the `ppigrf` package.

`ppigrf.igrf` costs about 14 ms a call: it re-reads its coefficient file and interpolates the
coefficients to the date with pandas on every call.  The date of a flight is fixed, so
`field_ned_T` does that part once per (file, date) (`_coefficients_at`) and then runs, for
each point, the very steps of `ppigrf.igrf` / `ppigrf.igrf_gc` (ppigrf 2.1: geodetic to
geocentric, Schmidt-normalised Legendre functions, the spherical-harmonic sums, geocentric
to geodetic) on ppigrf's own functions and arrays of the same shapes, except the Legendre
recursion, run on Python floats (`_legendre`: the same operations, 18x faster) - so the
result is bit-identical to `ppigrf.igrf` (tests/unit/navloop_models/test_fast_paths.py checks
it on random points) at about a fiftieth of the cost (0.4-0.5 ms a point instead of ~14; with
ppigrf's own recursion it was 3.4 ms).  Callers still evaluate it at coarse
intervals along the flight (the field changes by < 0.1 % over 10 km).
"""
from __future__ import annotations

import datetime as _dt
import math
from functools import cache

__all__ = ["decimal_year_to_datetime", "field_ned_T", "field_ned_T_reference"]


def decimal_year_to_datetime(year: float) -> _dt.datetime:
    """The date and time of a decimal year (2017.5 is mid-2017), as ppigrf takes it.

    Parameters
    ----------
    year : float
        Decimal year.

    Returns
    -------
    datetime.datetime
        The naive datetime that fraction of the way through the year.
    """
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


@cache
def _schmidt(nmax: int, mmax: int) -> dict:
    """`ppigrf.get_legendre`'s Schmidt normalisation S[n, m] (it depends on nothing else)."""
    S = {(0, 0): 1.}
    for n in range(1, nmax + 1):
        for m in range(0, min([n + 1, mmax + 1])):
            if m == 0:
                S[n, 0] = S[n - 1, 0] * (2. * n - 1) / n
            else:
                S[n, m] = S[n, m - 1] * math.sqrt((n - m + 1) * (int(m == 1) + 1.) / (n + m))
    return S


def _legendre(theta, keys):
    """`ppigrf.get_legendre` (ppigrf 2.1) at one colatitude: the same recursion, operations and
    order on Python floats instead of one-element arrays (both IEEE double; np.sqrt and
    math.sqrt are both correctly rounded), the sine and cosine still numpy's; about 30x faster,
    equal to the last bit (tests/unit/navloop_models/test_fast_paths.py)."""
    import numpy as np

    nmax, mmax, key_list = _key_layout(keys)
    theta_rad = np.radians(theta.flatten()[:, np.newaxis])
    sinth, costh = float(np.sin(theta_rad)[0, 0]), float(np.cos(theta_rad)[0, 0])
    P, dP = {(0, 0): 1.0}, {(0, 0): 0.0}
    zero = 0.0
    for n in range(1, nmax + 1):
        for m in range(0, min([n + 1, mmax + 1])):
            if n == m:
                P[n, n] = sinth * P.get((n - 1, m - 1), zero)
                dP[n, n] = sinth * dP.get((n - 1, m - 1), zero) + costh * P[n - 1, n - 1]
            elif n == 1:
                P[n, m] = costh * P.get((n - 1, m), zero)
                dP[n, m] = costh * dP.get((n - 1, m), zero) - sinth * P.get((n - 1, m), zero)
            else:
                Knm = ((n - 1) ** 2 - m ** 2) / ((2 * n - 1) * (2 * n - 3))
                P[n, m] = costh * P.get((n - 1, m), zero) - Knm * P.get((n - 2, m), zero)
                dP[n, m] = (costh * dP.get((n - 1, m), zero) - sinth * P.get((n - 1, m), zero)
                            - Knm * dP.get((n - 2, m), zero))
    S = _schmidt(nmax, mmax)
    for key in list(P):
        if key != (0, 0):
            P[key] *= S[key]
            dP[key] *= S[key]
    return (np.array([[P.get(k, zero) for k in key_list]], dtype=np.float64),
            np.array([[dP.get(k, zero) for k in key_list]], dtype=np.float64))


_layouts: dict[int, tuple] = {}


def _key_layout(keys) -> tuple[int, int, list]:
    """(largest degree, largest order, the (n, m) keys as a list) of a coefficient table's
    keys, kept per keys object (`_coefficients_at` returns the same one for a date)."""
    hit = _layouts.get(id(keys))
    if hit is None or hit[0] is not keys:
        key_list = [tuple(int(x) for x in k) for k in keys]
        hit = (keys, max(k[0] for k in key_list), max(k[1] for k in key_list), key_list)
        _layouts[id(keys)] = hit
    return hit[1:]


def field_ned_T(lat_rad: float, lon_rad: float, height_m: float, decimal_year: float) -> tuple[float, float, float]:
    """IGRF main field (north, east, down) in tesla at a geodetic point and date (module docstring).

    Parameters
    ----------
    lat_rad, lon_rad : float
        Geodetic latitude and longitude, rad.
    height_m : float
        Height above the ellipsoid, m.
    decimal_year : float
        Date as a decimal year.

    Returns
    -------
    tuple of float
        (B_north, B_east, B_down), T.
    """
    import numpy as np
    from ppigrf import ppigrf as pp

    keys, m, nn, mm, n_map, g, h = _coefficients_at(pp.shc_fn, decimal_year)
    lon, lat, hk = np.broadcast_arrays(math.degrees(lon_rad), math.degrees(lat_rad), height_m / 1000.0)
    lon, lat, hk = (x.flatten() for x in (lon, lat, hk))
    theta, r, _, __ = pp.geod2geoc(lat, hk, hk, hk)
    theta_c, r_c, phi = (x.flatten().reshape((-1, 1)) for x in np.broadcast_arrays(theta, r, lon))
    P, dP = _legendre(theta_c, keys)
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
    """`field_ned_T` through `ppigrf.igrf` itself (the reference the cached path is tested equal to).

    Parameters
    ----------
    lat_rad, lon_rad : float
        Geodetic latitude and longitude, rad.
    height_m : float
        Height above the ellipsoid, m.
    decimal_year : float
        Date as a decimal year.

    Returns
    -------
    tuple of float
        (B_north, B_east, B_down), T.
    """
    import ppigrf

    b_e, b_n, b_u = ppigrf.igrf(math.degrees(lon_rad), math.degrees(lat_rad), height_m / 1000.0,
                                decimal_year_to_datetime(decimal_year))
    return (float(b_n.ravel()[0]) * 1e-9, float(b_e.ravel()[0]) * 1e-9, -float(b_u.ravel()[0]) * 1e-9)
