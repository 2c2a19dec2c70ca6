"""`navloop identify-aero`: recover S_op, alpha_P, alpha0 from steady-flight points (seed ch. 4)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from navloop.errors import InputError

__all__ = ["register"]


def register(sub) -> None:
    p = sub.add_parser(
        "identify-aero", help="identify S_op, alpha_P and alpha0 from trim (steady-flight) points",
        description="Least squares on the two force balances of seed eq. (17) over steady level-flight points. "
                    "DATA is a CSV with columns speed_m_s,height_m,mass_kg,thrust_N,alpha_rad "
                    "(optional latitude_rad). Without DATA, trim points are computed by the Aircraft model "
                    "over a grid of speeds and heights (optionally with measurement noise) - a self-check.",
        epilog="Example: navloop identify-aero --write-points trim.csv && navloop identify-aero trim.csv --json")
    p.add_argument("data", nargs="?", type=Path, help="CSV of trim points (default: computed by the Aircraft model)")
    p.add_argument("--noise-alpha-deg", type=float, default=0.0, help="add Gaussian noise to alpha (deg SD)")
    p.add_argument("--noise-thrust-rel", type=float, default=0.0, help="add relative Gaussian noise to thrust")
    p.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    p.add_argument("--write-points", type=Path, default=None, metavar="FILE", help="also write the points used as CSV")
    p.add_argument("--json", action="store_true", help="print the estimates as JSON")
    p.set_defaults(func=_run)


def _run(args) -> int:
    import pandas as pd

    from navloop.analysis.identification import identify_constructive_parameters, trim_points
    from navloop_models.aero import AircraftData

    if args.data is not None:
        try:
            points = pd.read_csv(args.data)
        except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
            raise InputError(str(args.data), f"cannot be read as CSV ({exc})") from None
        where = str(args.data)
    else:
        points = trim_points(AircraftData(), np.arange(150.0, 250.1, 20.0), [3000.0, 7000.0, 11000.0])
        where = "Aircraft-model trim points"
    if args.noise_alpha_deg < 0 or args.noise_thrust_rel < 0:
        raise InputError("--noise-*", "noise levels must be non-negative")
    if args.noise_alpha_deg or args.noise_thrust_rel:
        rng = np.random.default_rng(args.seed)
        points["alpha_rad"] = points["alpha_rad"] + np.radians(args.noise_alpha_deg) * rng.standard_normal(len(points))
        points["thrust_N"] = points["thrust_N"] * (1 + args.noise_thrust_rel * rng.standard_normal(len(points)))
    if args.write_points:
        points.to_csv(args.write_points, index=False)
    result = identify_constructive_parameters(points, where=where)
    payload = result.as_json()
    truth = AircraftData()
    payload["seed_values"] = {"wetted_area_m2": truth.wetted_area_m2,
                              "engine_setting_angle_deg": float(np.degrees(truth.engine_setting_angle_rad)),
                              "zero_lift_aoa_deg": float(np.degrees(truth.zero_lift_aoa_rad))}
    if args.json:
        print(json.dumps(payload))
    else:
        print(f"{result.points} trim points ({where}); residual RMS {result.residual_rms:.2e} of the weight")
        for name, p in payload["parameters"].items():
            print(f"  {name:26s} {p['estimate']:10.4f} ± {p['se']:.2g} {p['unit']}   (seed {payload['seed_values'][name]:g})")
    return 0
