"""Benchmark of `navloop discover` on a 12-hour 100 Hz thermal-chamber record (4.32 million rows).

Target (issue 16): under 20 s and under 2 GB peak memory on the 2-core machine.  The record is
the virtual lab's chamber (`navloop lab thermal`) with a hidden tau*dtau term (K11 = 0.3 deg/h),
fitted with model (9); the command is timed end to end (reading the CSV included) in a child
process, peak memory as its maximum resident set size (/usr/bin/time -v, or getrusage).

Usage: python benchmarks/discover_benchmark.py [--rows-hz 100] [--keep FILE]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate-hz", type=float, default=100.0)
    ap.add_argument("--keep", default=None, help="keep the CSV here")
    args = ap.parse_args()
    from navloop.calibration import lab

    tmp = tempfile.mkdtemp(prefix="discover-bench-")
    csv = args.keep or os.path.join(tmp, "chamber_100hz.csv")
    if not os.path.exists(csv):
        p = lab.default_thermal()
        p.update(rate_hz=args.rate_hz, K11=0.3)
        lab.run_thermal(p, seed=16).to_csv(csv, index=False, float_format="%.9g")
    rows = sum(1 for _ in open(csv)) - 1
    navloop = os.path.join(os.path.dirname(sys.executable), "navloop")
    cmd = [navloop, "discover", csv, "--kind", "thermal", "--model", "1 + tau + dtau", "--json"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        print(proc.stderr)
        return 1
    out = json.loads(proc.stdout)
    result = {"rows": rows, "wall_s": round(wall, 2), "cpu_s": round(usage.ru_utime + usage.ru_stime, 2),
              "peak_rss_MB": round(usage.ru_maxrss / 1024, 1), "verdict": out["verdict"],
              "rms_deg_h": out["rms"], "target": "< 20 s, < 2048 MB"}
    print(json.dumps(result, indent=2))
    return 0 if wall < 20 and usage.ru_maxrss / 1024 < 2048 else 1


if __name__ == "__main__":
    sys.exit(main())
