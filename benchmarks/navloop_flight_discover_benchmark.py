"""Rates of `navloop discover --kind flight` on flights NavLoop records itself (maneuver 4, mode
both, the SSP's own calibration), each record with its own flight model (no sharing), through
the CLI: `navloop record --seed K [--set IMUErrors...]` then `navloop discover --json`.

Cases, seeds 101 ... 100 + N:
  * none: the calibration residual only (true IMUErrors values minus the SSP's estimates,
    within their declared 1-sigma) - expected `adequate` under the default null (noise and the
    calibration's uncertainty); also run with `--calibration-sigma none` (the noise alone),
    where the residual is beyond the envelope;
  * gyro_K00_z +2 deg/h set on the IMUErrors FMU - expected `unexplained` with gyro_K00_z among
    the estimates off beyond the calibration's uncertainty.
Prints each verdict, the rates, and wall and CPU time per discover (CPU of every process under
the command, psutil, as benchmarks/flight_discover_benchmark.py).

Usage: python benchmarks/navloop_flight_discover_benchmark.py [--seeds N] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))
from flight_discover_benchmark import timed  # noqa: E402

SSP = ROOT.parent / "build" / "NavLoop.ssp"


def record(path, seed, *sets):
    cmd = [sys.executable, "-m", "navloop.cli", "record", "--maneuver", "4", "--mode", "both", "--seed", str(seed),
           "--out", str(path), "--ssp", str(SSP)]
    for s in sets:
        cmd += ["--set", s]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if proc.returncode:
        raise SystemExit(proc.stderr)
    return path


def main() -> int:
    from navloop_models.imu_errors import flat_defaults

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--json", type=Path, default=ROOT / "navloop_flight_discover_results.json")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="navloop-flight-bench-"))
    k00z = flat_defaults()["gyro_z_K00_rad_s"] + math.radians(2.0) / 3600.0
    cases = {"none": ((), ()), "none, noise-only null": ((), ("--calibration-sigma", "none")),
             "gyro_K00_z +2 deg/h": ((f"IMUErrors.gyro_z_K00_rad_s={k00z!r}",), ())}
    results = {}
    for name, (sets, extra) in cases.items():
        rows = []
        for seed in range(101, 101 + args.seeds):
            path = record(tmp / f"{name.split()[0]}-{len(sets)}-{seed}.csv", seed, *sets)
            out, wall, cpu = timed([sys.executable, "-m", "navloop.cli", "discover", str(path), "--kind", "flight",
                                    "--ssp", str(SSP), "--json", *extra])
            off = [i["effect"] for i in out["fit"].get("calibration_residual", []) if i.get("beyond")]
            rows.append({"seed": seed, "verdict": out["verdict"], "off": off, "wall_s": round(wall, 1),
                         "cpu_s": round(cpu, 1), "rms_before": out["rms_before"]})
            print(f"{name:24s} seed {seed}: {out['verdict']:12s} off {off} ({wall:.0f} s wall, {cpu:.0f} s CPU)",
                  flush=True)
        results[name] = rows
    rate = {"adequate (none)": sum(r["verdict"] == "adequate" for r in results["none"]) / args.seeds,
            "not adequate (noise-only null)": sum(r["verdict"] != "adequate"
                                                  for r in results["none, noise-only null"]) / args.seeds,
            "gyro_K00_z named": sum(r["verdict"] == "unexplained" and "gyro_K00_z" in r["off"]
                                    for r in results["gyro_K00_z +2 deg/h"]) / args.seeds}
    print("RATES", rate)
    args.json.write_text(json.dumps({"rates": rate, "runs": results}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
