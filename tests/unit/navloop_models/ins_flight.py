"""Shared by the StrapdownINS tests: fly one maneuver of seed Table 3 with the Aircraft truth
model under PursuitGuidance, record the truth and the ideal IMU increments, and feed them to
the StrapdownINS core.  (A helper module, not a test file; its name is unique in the repo.)"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from navloop_models import aircraft, earth, guidance
from navloop_models import strapdown_ins as ins


def maneuvers() -> list[dict]:
    from navloop.study.maneuvers import seed_tables

    return seed_tables()["table3_maneuvers"]


def boundary_conditions(n: int) -> guidance.BoundaryConditions:
    m = next(row for row in maneuvers() if row["n"] == n)
    d = math.radians
    return guidance.BoundaryConditions(d(m["lat0"]), d(m["lon0"]), m["h0"], m["V0"], d(m["theta0"]), d(m["psi0"]),
                                       d(m["latT"]), d(m["lonT"]), m["hT"], m["VT"], d(m["thetaT"]), d(m["psiT"]))


@dataclass
class Flight:
    """Truth at t_0..t_n (lists of n + 1) and increments over each step (lists of n)."""

    step_s: float
    time_s: list[float]
    lla: list[tuple[float, float, float]]  # rad, rad, m
    velocity_ned: list[tuple[float, float, float]]
    ypr: list[tuple[float, float, float]]  # yaw, pitch, roll, rad
    increments: list[tuple[float, ...]]  # dtheta_x..z, dv_x..z over (t_{k-1}, t_k]
    barometric_height_m: list[float]  # at t_1..t_n


@functools.cache
def fly(n: int, step_s: float = 0.1) -> Flight:
    """Maneuver n of Table 3, closed loop on the true state, for the guidance's duration."""
    bc = boundary_conditions(n)
    guide = guidance.PursuitGuidance(guidance.GuidanceParameters(bc=bc))
    ac = aircraft.AircraftModel(aircraft.AircraftParameters(
        latitude0_rad=bc.latitude0_rad, longitude0_rad=bc.longitude0_rad, height0_m=bc.height0_m,
        speed0_m_s=bc.speed0_m_s, flight_path_angle0_rad=bc.flight_path_angle0_rad,
        heading0_rad=bc.heading0_rad).trimmed())
    f = Flight(step_s, [0.0], [(ac.latitude_rad, ac.longitude_rad, ac.height_m)], [ac.velocity_ned_m_s],
               [ac.attitude_euler_rad()], [], [])
    steps = int(round(guide.duration_s / step_s))
    for k in range(steps + 1):
        cmd = guide.command(k * step_s, ac.latitude_rad, ac.longitude_rad, ac.height_m, ac.speed_m_s,
                            ac.flight_path_angle_rad, ac.heading_rad)
        if k == steps:
            break
        ac.step(step_s, *cmd)
        f.time_s.append((k + 1) * step_s)
        f.lla.append((ac.latitude_rad, ac.longitude_rad, ac.height_m))
        f.velocity_ned.append(ac.velocity_ned_m_s)
        f.ypr.append(ac.attitude_euler_rad())
        f.increments.append(ac.increments)
        f.barometric_height_m.append(ac.barometric_height_m())
    return f


def aligned_parameters(flight: Flight, **overrides) -> ins.INSParameters:
    """INS parameters initialised on the flight's true initial state."""
    lat, lon, h = flight.lla[0]
    vn, ve, vd = flight.velocity_ned[0]
    yaw, pitch, roll = flight.ypr[0]
    values = dict(latitude0_rad=lat, longitude0_rad=lon, height0_m=h, speed0_m_s=math.sqrt(vn * vn + ve * ve + vd * vd),
                  flight_path_angle0_rad=math.atan2(-vd, math.hypot(vn, ve)), heading0_rad=math.atan2(ve, vn),
                  yaw0_rad=yaw, pitch0_rad=pitch, roll0_rad=roll)
    values.update(overrides)
    return ins.INSParameters(**values)


@dataclass
class InsRun:
    lla: list[tuple[float, float, float]]  # t_0..t_n
    velocity_ned: list[tuple[float, float, float]]
    ypr: list[tuple[float, float, float]]
    position_error_m: list[float]  # straight-line distance to the truth, t_0..t_n


def run_ins(flight: Flight, **overrides) -> InsRun:
    nav = ins.StrapdownINS(aligned_parameters(flight, **overrides))
    out = InsRun([flight.lla[0]], [nav.velocity_ned_m_s], [nav.attitude_euler_rad()], [0.0])
    for k, inc in enumerate(flight.increments):
        nav.step(flight.step_s, inc[:3], inc[3:], flight.barometric_height_m[k])
        out.lla.append((nav.latitude_rad, nav.longitude_rad, nav.height_m))
        out.velocity_ned.append(nav.velocity_ned_m_s)
        out.ypr.append(nav.attitude_euler_rad())
        out.position_error_m.append(local_distance_m(out.lla[-1], flight.lla[k + 1]))
    return out


@functools.cache
def ideal_run(n: int, step_s: float = 0.1) -> InsRun:
    """`run_ins(fly(n, step_s))` with no overrides, computed once per test process: several
    tests read the same ideal-increment run of a maneuver (callers must not change it)."""
    return run_ins(fly(n, step_s))


def local_distance_m(a, b) -> float:
    """Distance between two nearby geodetic points through the local radii of curvature (m);
    exact to far below a millimetre for separations of metres, and free of pymap3d's cost."""
    r_n, r_e = earth.radii_of_curvature(b[0])
    dn = (a[0] - b[0]) * (r_n + b[2])
    de = (a[1] - b[1]) * (r_e + b[2]) * math.cos(b[0])
    return math.sqrt(dn * dn + de * de + (a[2] - b[2]) ** 2)
