"""NavLoop benchmarks (`make bench`): cost per communication step of each FMU, wall time of
one maneuver and of campaigns.  Speed targets are checked here, never in timed tests.

Usage: python benchmarks/run_benchmarks.py [--quick] [--json FILE]
"""
from __future__ import annotations

import argparse
import ctypes
import json
import os
import platform
import tempfile
import time
from pathlib import Path

from navloop.authoring.build import FMU_NAMES

REPO_ROOT = Path(__file__).resolve().parents[1]
BUILD = REPO_ROOT / "build"


def fmu_step_cost_us(name: str, steps: int = 2000, h: float = 0.1, fmu: Path | None = None) -> float:
    """set all inputs + doStep + get all outputs, one value-reference array each, per step."""
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    from navloop.cosim.ssp import safe_extract

    fmu = fmu or BUILD / "fmus" / f"{name}.fmu"
    with tempfile.TemporaryDirectory() as tmp:
        safe_extract(fmu, Path(tmp))
        md = read_model_description(str(Path(tmp) / "modelDescription.xml"))
        s = FMU2Slave(guid=md.guid, unzipDirectory=tmp, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        ins = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
        outs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        in_vr = (ctypes.c_uint * len(ins))(*[v.valueReference for v in ins])
        in_val = (ctypes.c_double * len(ins))(*[float(v.start or 0.0) for v in ins])
        out_vr = (ctypes.c_uint * len(outs))(*[v.valueReference for v in outs])
        out_val = (ctypes.c_double * len(outs))()
        # hold the Aircraft near trim so the run stays physical
        t0 = time.perf_counter()
        for k in range(steps):
            if ins:
                s.fmi2SetReal(s.component, in_vr, len(ins), in_val)
            s.fmi2DoStep(s.component, k * h, h, 1)
            s.fmi2GetReal(s.component, out_vr, len(outs), out_val)
        dt = time.perf_counter() - t0
        s.fmi2FreeInstance(s.component)
    return dt / steps * 1e6


def _sensor_inputs(k: int):
    """A varying, plausible sensor-chain input sequence at 10 Hz (turning, accelerating, cooling)."""
    import math

    t = 0.1 * k
    dtheta = (1e-4 * math.sin(0.1 * t), 2e-4 * math.cos(0.05 * t), 5e-3 * math.sin(0.02 * t))
    dv = (0.2 * math.sin(0.03 * t), 0.05 * math.cos(0.07 * t), -0.98 + 0.1 * math.sin(0.1 * t))
    return dtheta, dv, 15.0 - 0.05 * t, (2e-5 * math.cos(0.01 * t), 2e-5 * math.sin(0.01 * t), 4.5e-5)


def core_step_cost_us(steps: int = 2000, repeats: int = 3) -> dict[str, float]:
    """Plain-Python cost of one step of the IMUErrors, Compensator and StrapdownINS cores (best
    of `repeats`), without FMI.  Reference: the StrapdownINS core was 8 us per step on the
    development machine, the budget it was designed to stay well under is 60 us."""
    from navloop_models import compensator as comp
    from navloop_models import imu_errors as imu
    from navloop_models import strapdown_ins as ins

    inputs = [_sensor_inputs(k) for k in range(steps)]

    def best(make, step) -> float:
        out = float("inf")
        for _ in range(repeats):
            model = make()
            t0 = time.perf_counter()
            for x in inputs:
                step(model, x)
            out = min(out, (time.perf_counter() - t0) / steps * 1e6)
        return out

    def make_comp():
        c = comp.CompensatorModel(comp.parameters_from_flat(
            comp.estimates_from_truth(imu.flat_defaults(), comp.DEFAULT_CALIBRATION_UNCERTAINTY, seed=1)))
        c.rate_estimator.reset(20.0)
        return c

    def ins_step(nav, x):
        nav.step(0.1, x[0], x[1], 1000.0)
        nav.attitude_euler_rad()

    return {
        "IMUErrors core": best(lambda: imu.ImuErrorModel(imu.ImuErrorParameters()),
                               lambda m, x: m.step(*x, 0.1)),
        "Compensator core": best(make_comp, lambda c, x: c.step(*x, 0.1)),
        "StrapdownINS core": best(lambda: ins.StrapdownINS(ins.INSParameters()), ins_step),
    }


def one_run_s(maneuver: int, variant: str, mode: str | None) -> dict:
    from navloop.study.runs import RunSpec, run

    outcome, _ = run(RunSpec(maneuver, mode=mode, variant=variant), BUILD / "NavLoop.ssp", keep_frame=False)
    return {"wall_s": outcome.wall_time_s, "sim_s": outcome.duration_s, "steps": int(round(outcome.duration_s / 0.1)),
            "terminal_error_m": outcome.terminal_error_m}


def campaign_s(variant: str, modes: list[str | None], workers: int) -> dict:
    from navloop.study.campaign import run_campaign
    from navloop.study.runs import RunSpec

    specs = [RunSpec(n, mode=m, variant=variant) for n in range(1, 13) for m in modes]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        outcomes = run_campaign(specs, BUILD / "NavLoop.ssp", Path(tmp), workers=workers, progress=False)
        wall = time.perf_counter() - t0
    return {"runs": len(specs), "workers": workers, "wall_s": wall,
            "failed": sum(o["status"] != "ok" for o in outcomes)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="skip the 60-run campaign")
    ap.add_argument("--json", type=Path, default=REPO_ROOT / "benchmarks" / "results.json")
    args = ap.parse_args()
    workers = os.cpu_count() or 1
    res = {"machine": {"cpus": workers, "python": platform.python_version(), "platform": platform.platform()}}
    res["core_step_us"] = {n: round(v, 1) for n, v in core_step_cost_us().items()}
    print("cost per step of the plain-Python cores (no FMI), µs:")
    for n, v in res["core_step_us"].items():
        print(f"  {n:18s} {v:8.1f}")
    res["fmu_step_us"] = {n: round(fmu_step_cost_us(n), 1) for n in FMU_NAMES}
    c_fmu = BUILD / "vendor" / "CCompensator.fmu"
    if c_fmu.exists():  # the C stand-in vendor FMU, same interface as the Compensator
        res["fmu_step_us"]["CCompensator (C)"] = round(fmu_step_cost_us("CCompensator", fmu=c_fmu), 1)
    print("cost per communication step (set inputs + doStep + get outputs), µs:")
    for n, v in res["fmu_step_us"].items():
        print(f"  {n:16s} {v:8.1f}")
    res["run_truth_m10"] = one_run_s(10, "truth-navigation", None)
    res["run_full_m10_both"] = one_run_s(10, "full", "both")
    for key in ("run_truth_m10", "run_full_m10_both"):
        r = res[key]
        print(f"{key}: {r['wall_s']:.2f} s wall for {r['sim_s']:g} s simulated "
              f"({r['wall_s'] / r['steps'] * 1e6:.0f} µs per macro step)")
    res["campaign_truth_12"] = campaign_s("truth-navigation", [None], workers)
    print(f"truth-navigation campaign, 12 runs on {workers} workers: {res['campaign_truth_12']['wall_s']:.1f} s")
    if not args.quick:
        res["campaign_full_60"] = campaign_s("full", ["ideal", "uncompensated", "gyro", "accel", "both"], workers)
        print(f"full campaign, 60 runs on {workers} workers: {res['campaign_full_60']['wall_s']:.1f} s")
    args.json.write_text(json.dumps(res, indent=1))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
