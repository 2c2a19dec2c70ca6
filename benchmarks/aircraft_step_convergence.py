"""Would a longer Aircraft RK4 sub-step do?  The 60-run campaign at internal steps H, H/2, H/4.

Issue 14 allows changing the numerics on purpose only where the result is converged: every
terminal error must change by less than 1 % or 0.1 m when the step is halved.  This runs the
12 x 5 campaign with `Aircraft.internal_step_s` = 0.1, 0.05 (today's default) and 0.025 s and
prints, per run, the change from each step to its half, the worst case, and the CPU per run.
Nothing in the project's defaults is changed by it.

Usage: python benchmarks/aircraft_step_convergence.py [--out DIR] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
MODES = ["ideal", "uncompensated", "gyro", "accel", "both"]
STEPS_S = (0.1, 0.05, 0.025)


def main() -> None:
    from navloop.study.campaign import run_campaign
    from navloop.study.runs import RunSpec

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=None, help="campaign folder (kept: a rerun resumes)")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--steps", default=",".join(map(str, STEPS_S)), metavar="H1,H2,...",
                    help="internal steps, s, coarsest first, each the next one's double (default 0.1,0.05,0.025)")
    args = ap.parse_args()
    steps_s = tuple(float(x) for x in args.steps.split(","))
    out = args.out or Path(tempfile.mkdtemp(prefix="navloop_rk4_"))
    errors: dict[float, dict] = {}
    cpu: dict[float, float] = {}
    for h in steps_s:
        specs = [RunSpec(n, mode=m, overrides=(("Aircraft.internal_step_s", h),))
                 for n in range(1, 13) for m in MODES]
        t0 = time.perf_counter()
        outcomes = run_campaign(specs, REPO_ROOT / "build" / "NavLoop.ssp", out / f"h{h}", progress=True)
        print(f"internal step {h} s: {time.perf_counter() - t0:.0f} s wall "
              f"(load average {os.getloadavg()[0]:.1f})")
        errors[h] = {(o["maneuver"], o["mode"]): o["terminal_error_m"] for o in outcomes}
        runs = [o["cpu_time_s"] for o in outcomes if o.get("cpu_time_s")]
        cpu[h] = sum(runs) / len(runs) if runs else float("nan")
    rows, worst = [], {}
    for coarse, fine in zip(steps_s, steps_s[1:]):
        ok, worst_rel, worst_abs = True, 0.0, 0.0
        for key, e_coarse in errors[coarse].items():
            e_fine = errors[fine][key]
            d = abs(e_coarse - e_fine)
            rel = d / abs(e_fine) if e_fine else float("inf")
            converged = rel < 0.01 or d < 0.1
            ok &= converged
            worst_rel, worst_abs = max(worst_rel, rel), max(worst_abs, d)
            rows.append({"maneuver": key[0], "mode": key[1], "coarse_s": coarse, "fine_s": fine,
                         "terminal_error_coarse_m": e_coarse, "terminal_error_fine_m": e_fine,
                         "change_m": d, "relative_change": rel, "converged": converged})
        worst[f"{coarse}->{fine}"] = {"all_converged": ok, "max_change_m": worst_abs, "max_relative_change": worst_rel}
        print(f"{coarse} s -> {fine} s: every run converged (< 1 % or < 0.1 m): {ok}; "
              f"largest change {worst_abs:.4f} m, largest relative change {100 * worst_rel:.3f} %")
    for h in steps_s:
        print(f"CPU per run at {h} s: {cpu[h]:.2f} s")
    if args.json:
        args.json.write_text(json.dumps({"summary": worst, "cpu_s_per_run": {str(h): c for h, c in cpu.items()},
                                         "runs": rows}, indent=1))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
