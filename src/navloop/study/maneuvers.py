"""The 12 maneuvers of seed Table 3 as parameter sets for the co-simulation.

A maneuver is its boundary conditions (seed eq. (14)-(15)); from them follow the
program duration T (the mean-speed rule of the PursuitGuidance program trajectory, see
src/navloop_models/guidance.py), the trimmed initial actuator state of the
Aircraft, and the initial state the StrapdownINS is aligned to.  `parameter_set(m)` gives
all of them as qualified FMU parameter names ("Component.variable"), in SI.

`python -m navloop.authoring.parameter_sets` rewrites `ssp/parameters/maneuver_NN.ssv`.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from navloop.errors import InputError

__all__ = ["Maneuver", "SEED_TABLES", "all_maneuvers", "maneuver", "parameter_set", "parse_selection", "seed_tables"]

SEED_TABLES = Path(__file__).with_name("data") / "seed_tables.json"


@dataclass(frozen=True)
class Maneuver:
    """One maneuver of seed Table 3: its initial and terminal conditions, in the seed's units.

    Attributes
    ----------
    number : int
        1-12.
    name : str
        The seed's name ("snake", "180 deg turn"...).
    lat0_deg, lon0_deg, h0_m, V0_m_s, theta0_deg, psi0_deg : float
        Initial latitude, longitude (deg), height (m), speed (m/s), flight-path angle and
        heading (deg).
    latT_deg, lonT_deg, hT_m, VT_m_s, thetaT_deg, psiT_deg : float
        The same at the terminal point.
    """

    number: int
    name: str
    lat0_deg: float
    lon0_deg: float
    h0_m: float
    V0_m_s: float
    theta0_deg: float
    psi0_deg: float
    latT_deg: float
    lonT_deg: float
    hT_m: float
    VT_m_s: float
    thetaT_deg: float
    psiT_deg: float

    def boundary_conditions(self):
        """The maneuver in SI, as the guidance takes it.

        Returns
        -------
        navloop_models.guidance.BoundaryConditions
            Initial and terminal conditions, radians and metres.
        """
        from navloop_models.guidance import BoundaryConditions

        r = math.radians
        return BoundaryConditions(r(self.lat0_deg), r(self.lon0_deg), self.h0_m, self.V0_m_s, r(self.theta0_deg),
                                  r(self.psi0_deg), r(self.latT_deg), r(self.lonT_deg), self.hT_m, self.VT_m_s,
                                  r(self.thetaT_deg), r(self.psiT_deg))


@lru_cache(maxsize=1)
def seed_tables() -> dict:
    """The seed's tables as transcribed in `SEED_TABLES` (Tables 1-4), read once.

    Returns
    -------
    dict
        The JSON document.
    """
    return json.loads(SEED_TABLES.read_text(encoding="utf-8"))


@lru_cache(maxsize=1)
def all_maneuvers() -> tuple[Maneuver, ...]:
    """Every maneuver of seed Table 3, in order.

    Returns
    -------
    tuple of Maneuver
        Maneuvers 1-12.
    """
    out = []
    for row in seed_tables()["table3_maneuvers"]:
        out.append(Maneuver(row["n"], row["name"], row["lat0"], row["lon0"], row["h0"], row["V0"], row["theta0"],
                            row["psi0"], row["latT"], row["lonT"], row["hT"], row["VT"], row["thetaT"], row["psiT"]))
    return tuple(out)


def maneuver(number: int, where: str = "--maneuver") -> Maneuver:
    """Maneuver `number` of seed Table 3.

    Parameters
    ----------
    number : int
        1-12.
    where : str
        The option or file that named it, for the error message.

    Returns
    -------
    Maneuver
        The maneuver.

    Raises
    ------
    navloop.errors.InputError
        No such maneuver (named as `where`).
    """
    for m in all_maneuvers():
        if m.number == number:
            return m
    raise InputError(where, f"unknown maneuver {number}: seed Table 3 has maneuvers 1-{len(all_maneuvers())}")


def parse_selection(text: str) -> list[int]:
    """'1-12', '1,4,7-9' -> maneuver numbers (validated).

    Parameters
    ----------
    text : str
        Comma-separated numbers and ranges.

    Returns
    -------
    list of int
        The maneuvers, in the order given, each once.

    Raises
    ------
    navloop.errors.InputError
        Not such a list, nothing selected, or an unknown maneuver (named as ``--maneuvers``).
    """
    numbers: list[int] = []
    try:
        for part in text.split(","):
            part = part.strip()
            if "-" in part:
                a, b = part.split("-", 1)
                maneuver(int(a), "--maneuvers")  # both ends valid before the range is expanded (1-30000000)
                maneuver(int(b), "--maneuvers")
                numbers.extend(range(int(a), int(b) + 1))
            elif part:
                numbers.append(int(part))
    except ValueError:
        raise InputError("--maneuvers", f"{text!r} is not a list like 1-12 or 1,4,7-9") from None
    if not numbers:
        raise InputError("--maneuvers", "no maneuver selected")
    for n in numbers:
        maneuver(n, "--maneuvers")
    return list(dict.fromkeys(numbers))


def parameter_set(m: Maneuver) -> dict[str, float]:
    """Qualified FMU parameters ("Component.variable", SI) that set up maneuver `m`.

    Parameters
    ----------
    m : Maneuver
        The maneuver.

    Returns
    -------
    dict of str to float
        The guidance's boundary conditions and duration, the Aircraft's trimmed initial state,
        and the INS aligned to it (what ``ssp/parameters/maneuver_NN.ssv`` holds).
    """
    from navloop_models import aircraft, guidance

    bc = m.boundary_conditions()
    duration_s = guidance.ProgramTrajectory(bc).duration_s
    params: dict[str, float] = {f"PursuitGuidance.{k}": v for k, v in vars(bc).items()}
    params["PursuitGuidance.duration_s"] = duration_s
    initial = {"latitude0_rad": bc.latitude0_rad, "longitude0_rad": bc.longitude0_rad, "height0_m": bc.height0_m,
               "speed0_m_s": bc.speed0_m_s, "flight_path_angle0_rad": bc.flight_path_angle0_rad,
               "heading0_rad": bc.heading0_rad}
    trimmed = aircraft.AircraftParameters(**initial).trimmed()
    params.update({f"Aircraft.{k}": v for k, v in initial.items()})
    params.update({"Aircraft.thrust0_N": trimmed.thrust0_N, "Aircraft.alpha0_rad": trimmed.alpha0_rad,
                   "Aircraft.bank0_rad": trimmed.bank0_rad})
    # the INS is aligned to the true initial state (transfer alignment, no alignment error)
    params.update({f"StrapdownINS.{k}": v for k, v in initial.items()})
    yaw, pitch, roll = aircraft.AircraftModel(trimmed).attitude_euler_rad()
    params.update({"StrapdownINS.yaw0_rad": yaw, "StrapdownINS.pitch0_rad": pitch, "StrapdownINS.roll0_rad": roll})
    return {k: float(v) for k, v in params.items()}
