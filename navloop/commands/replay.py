"""`navloop replay`: a flight record's increments through the Compensator and StrapdownINS FMUs."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from navloop.commands.run import parse_overrides

_CHANNELS = (("error_north_m", "m"), ("error_east_m", "m"), ("error_down_m", "m"), ("error_vn_m_s", "m/s"),
             ("error_ve_m_s", "m/s"), ("error_vd_m_s", "m/s"), ("error_roll_deg", "deg"),
             ("error_pitch_deg", "deg"), ("error_heading_deg", "deg"))


def register(sub) -> None:
    from orchestration.runs import DEFAULT_SSP

    p = sub.add_parser(
        "replay", help="run a flight record through the Compensator and StrapdownINS FMUs; errors vs the reference",
        description="Feed a flight record (docs/flight-record.md) - measured increments, temperature and field "
                    "readings, barometric height - through the Compensator and StrapdownINS FMUs of the SSP, "
                    "the INS starting from row 0's reference, and compare its estimate with the reference: "
                    "replay.csv (estimate, reference, errors), replay.png (errors vs time), --json (final and "
                    "RMS error per channel).",
        epilog="Examples:\n"
               "  navloop record --maneuver 4 --out m4.csv && navloop replay m4.csv --out results/replay-m4\n"
               "  navloop replay flight.csv --calibration none --json\n"
               "  navloop replay flight.csv --calibration my-estimates.ssv --set Compensator.gyro_x_K00_rad_s=1e-7",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("record", type=Path, metavar="FLIGHT.csv", help="the flight record to replay")
    p.add_argument("--calibration", default=None, metavar="FILE.ssv|none",
                   help="Compensator parameter set (default: the SSP's resources/calibration/estimates.ssv); "
                        "'none': the Compensator applies nothing")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="NAME=VALUE",
                   help="override a Compensator or StrapdownINS parameter (repeatable)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="folder for replay.csv and replay.png (default results/replay_<record name>)")
    p.add_argument("--ssp", type=Path, default=DEFAULT_SSP, metavar="FILE", help="SSP whose FMUs replay (default build/NavLoop.ssp)")
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from navloop import REPO_ROOT
    from navloop.flight.plots import replay_plot
    from navloop.flight.record import read_record
    from navloop.flight.replay import replay

    record = read_record(args.record)
    overrides = parse_overrides(args.overrides)
    result = replay(record, args.calibration, overrides, args.ssp, progress=(not args.json and sys.stderr.isatty()))
    out = args.out or REPO_ROOT / "results" / f"replay_{args.record.stem}"
    out.mkdir(parents=True, exist_ok=True)
    csv = out / "replay.csv"
    result.frame.to_csv(csv, index=False, na_rep="NaN")
    cal = args.calibration or "default estimates"
    s = result.summary
    png = replay_plot(result.frame, out / "replay.png",
                      f"{args.record.name} replayed (calibration: {cal}): final horizontal error "
                      f"{s['final_horizontal_error_m']:.3g} m" if s["final_horizontal_error_m"] is not None
                      else f"{args.record.name} replayed (calibration: {cal})")
    payload = {"record": str(args.record), "rows": len(result.frame), "step_s": result.step_s,
               "calibration": str(args.calibration) if args.calibration else None,
               "overrides": dict(overrides), "errors": {k: v for k, v in s.items() if k.startswith("error_")},
               "final_horizontal_error_m": s["final_horizontal_error_m"], "csv": str(csv), "png": str(png)}
    if args.json:
        print(json.dumps(payload))
        return 0
    print(f"replayed {args.record} ({len(result.frame)} rows at {result.step_s:g} s, calibration: {cal}), "
          f"{result.wall_time_s:.1f} s wall")
    print(f"{'channel':<20}{'final':>14}{'rms':>14}{'max |.|':>14}")
    for name, unit in _CHANNELS:
        c = s[name]
        if c["samples"] == 0:
            print(f"{name:<20}{'no reference':>14}")
            continue
        print(f"{name:<20}{c['final']:>14.6g}{c['rms']:>14.6g}{c['max_abs']:>14.6g}  {unit}")
    print(f"wrote {csv} and {png}")
    return 0
