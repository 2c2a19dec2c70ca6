"""Issue 14's speed figures (`make bench` runs them through run_benchmarks.py; or alone:
`python benchmarks/speed.py [--quick] [--json FILE]`).

- FMI overhead per FMU: the same adapter and physics stepped through fmpy and NavLoop's FMI
  runtime (set inputs, fmi2DoStep, get outputs: one value-reference array each) against the
  adapter class called directly in Python (attributes set, `do_step`, attributes read); the
  Aircraft also with its compiled kernel switched off (NAVLOOP_AIRCRAFT_KERNEL=python), and the
  StrapdownINS with its own switched off (NAVLOOP_INS_KERNEL=python).
- One macro step of the full loop (maneuver 10, mode both), in this process: wall and CPU per
  communication step of the master's time loop.
- The 60-run campaign from an empty output folder: wall and CPU (the runs' own processes,
  start-up included, plus the campaign's parent), CPU per run.
- Monte Carlo throughput (runs per second) against the number of workers: 1 and 2 local
  processes, a Dask LocalCluster of 1 and 2 workers; then a rerun of the same campaign (every
  run found finished on disk and reused).

On a machine shared with other work, CPU seconds are the robust figure; wall times are
indicative (the load average is printed beside them).
"""
from __future__ import annotations

import argparse
import ctypes
import importlib
import json
import os
import sys
import tempfile
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
BUILD = REPO_ROOT / "build"
SSP = BUILD / "NavLoop.ssp"
MODES = ["ideal", "uncompensated", "gyro", "accel", "both"]


def _load() -> str:
    return "load average {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


def _unpacked(name: str, tmp: Path):
    from fmpy import read_model_description

    from navloop.cosim.ssp import safe_extract

    safe_extract(BUILD / "fmus" / f"{name}.fmu", tmp)
    return read_model_description(str(tmp / "modelDescription.xml"))


def fmi_overhead(name: str, steps: int = 1500, h: float = 0.1) -> dict:
    """Per-step cost of one FMU through fmpy vs its adapter called directly, µs (best of 3)."""
    from fmpy.fmi2 import FMU2Slave
    from pythonfmu import Fmi2Slave

    with tempfile.TemporaryDirectory() as tmp_fmi, tempfile.TemporaryDirectory() as tmp_py:
        md = _unpacked(name, Path(tmp_fmi))
        _unpacked(name, Path(tmp_py))
        ins = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
        outs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        starts = [float(v.start or 0.0) for v in ins]

        def through_fmi() -> float:
            s = FMU2Slave(guid=md.guid, unzipDirectory=tmp_fmi, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=name)
            s.instantiate()
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.exitInitializationMode()
            in_vr = (ctypes.c_uint * len(ins))(*[v.valueReference for v in ins])
            in_val = (ctypes.c_double * len(ins))(*starts)
            out_vr = (ctypes.c_uint * len(outs))(*[v.valueReference for v in outs])
            out_val = (ctypes.c_double * len(outs))()
            set_real, do_step, get_real = s.fmi2SetReal, s.fmi2DoStep, s.fmi2GetReal
            c = s.component
            t0 = time.process_time()
            for k in range(steps):
                if ins:
                    set_real(c, in_vr, len(ins), in_val)
                do_step(c, k * h, h, 1)
                get_real(c, out_vr, len(outs), out_val)
            dt = time.process_time() - t0
            s.fmi2FreeInstance(c)
            return dt / steps * 1e6

        resources = str(Path(tmp_py) / "resources")
        module_name = (Path(resources) / "slavemodule.txt").read_text().strip()
        sys.path.insert(0, resources)
        try:
            module = importlib.import_module(module_name)
        finally:
            sys.path.remove(resources)
        cls = next(v for v in vars(module).values()
                   if isinstance(v, type) and issubclass(v, Fmi2Slave) and v is not Fmi2Slave)

        def direct() -> float:
            slave = cls(instance_name=name, resources=resources)
            slave.setup_experiment(0.0, None, None)
            slave.enter_initialization_mode()
            slave.exit_initialization_mode()
            in_names = [v.name for v in ins]
            out_names = [v.name for v in outs]
            t0 = time.process_time()
            for k in range(steps):
                for n, value in zip(in_names, starts):
                    setattr(slave, n, value)
                slave.do_step(k * h, h)
                [float(getattr(slave, n)) for n in out_names]
            return (time.process_time() - t0) / steps * 1e6

        fmi_us = min(through_fmi() for _ in range(3))
        py_us = min(direct() for _ in range(3))
    return {"through_fmpy_us": round(fmi_us, 1), "direct_us": round(py_us, 1), "ratio": round(fmi_us / py_us, 2),
            "inputs": len(ins), "outputs": len(outs)}


def macro_step(maneuver: int = 10, mode: str = "both", env: dict | None = None) -> dict:
    """Wall and CPU per communication step of the full loop's time loop, in a fresh process of
    the runs' forkserver with `env` set there (e.g. ``{"NAVLOOP_KERNELS": "python"}``)."""
    from navloop.cosim.isolation import run_one
    from navloop.study.runs import isolated_context

    return run_one(_macro_step_here, (maneuver, mode, dict(env or {})), 600.0, isolated_context())


def _macro_step_here(maneuver: int, mode: str, env: dict, beacon=None) -> dict:
    os.environ.update(env)
    from navloop.cosim.master import CoSimulation
    from navloop.cosim.ssp import SspPackage, read_ssd
    from navloop.study.runs import RECORD_AIRCRAFT, RunSpec, parameter_sets, parameter_value

    spec = RunSpec(maneuver, mode=mode)
    with SspPackage(SSP) as package:
        structure = read_ssd(package, None)
        sets = parameter_sets(package, spec)
        duration_s = float(parameter_value(sets, "PursuitGuidance.duration_s"))
        with CoSimulation(package, structure, sets) as sim:
            cpu0, wall0 = time.process_time(), time.perf_counter()
            result = sim.run(duration_s, spec.step_s, [f"Aircraft.{v}" for v in RECORD_AIRCRAFT],
                             record_interval_s=1.0)
            cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    from navloop.cosim.native_loop import describe

    return {"maneuver": maneuver, "mode": mode, "steps": result.steps, "env": env, "master_loop": describe(),
            "cpu_us_per_step": round(cpu / result.steps * 1e6, 1),
            "wall_us_per_step": round(wall / result.steps * 1e6, 1), "load": _load()}


def forkserver_cpu_s() -> float:
    """CPU seconds of this process's multiprocessing forkserver and of every child it has reaped
    (the runs' processes), from /proc; 0 when there is none.  Works for any version of the code
    (the old records carry no cpu_time_s)."""
    from multiprocessing import forkserver

    pid = getattr(forkserver._forkserver, "_forkserver_pid", None)
    if not pid:
        return 0.0
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    utime, stime, cutime, cstime = (int(x) for x in fields[11:15])
    return (utime + stime + cutime + cstime) / os.sysconf("SC_CLK_TCK")


def campaign(specs, out: Path, workers: int, executor: str = "processes") -> dict:
    """Run `specs` into `out`; wall, CPU of every run's process plus this one's, runs per second."""
    from navloop.study.campaign import run_campaign

    cpu0, wall0, server0 = time.process_time(), time.perf_counter(), forkserver_cpu_s()
    outcomes = run_campaign(specs, SSP, out, workers=workers, executor=executor, progress=False)
    wall = time.perf_counter() - wall0
    parent_cpu = time.process_time() - cpu0
    server_cpu = forkserver_cpu_s() - server0  # processes executor: the runs, counted by the kernel
    fresh = [o for o in outcomes if o.get("cpu_time_s") is not None] if outcomes.reused == 0 else []
    run_cpu = sum(o["cpu_time_s"] for o in fresh) if fresh else 0.0
    return {"runs": len(specs), "reused": outcomes.reused, "workers": workers, "executor": executor,
            "wall_s": round(wall, 2), "runs_per_s": round(len(specs) / wall, 3),
            "cpu_s": round(run_cpu + parent_cpu, 2),
            "cpu_s_kernel": round(server_cpu + parent_cpu, 2) if server_cpu else None,
            "cpu_s_per_run": round(run_cpu / len(fresh), 3) if fresh else None,
            "failed": sum(o["status"] != "ok" for o in outcomes), "load": _load()}


def monte_carlo(runs: int = 6, maneuver: int = 4) -> list[dict]:
    """Throughput of `runs` noise seeds of one maneuver against workers and executors, then a rerun."""
    from navloop.study.runs import RunSpec

    specs = [RunSpec(maneuver, mode="both", seed=s) for s in range(1, runs + 1)]
    rows = []
    for executor, workers in (("processes", 1), ("processes", 2), ("dask", 1), ("dask", 2)):
        with tempfile.TemporaryDirectory() as tmp:
            rows.append(campaign(specs, Path(tmp), workers, executor))
            if executor == "processes" and workers == 2:
                rerun = campaign(specs, Path(tmp), workers, executor)  # every record on disk: resumed
                rows.append(dict(rerun, executor="processes (rerun, all reused)"))
    return rows


def main(argv=None) -> dict:
    from navloop.authoring.build import FMU_NAMES
    from navloop.study.runs import RunSpec

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="skip the 60-run campaign")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    res: dict = {"load_at_start": _load(), "cpus": os.cpu_count()}
    print("FMI overhead per FMU (same adapter and physics; CPU µs per step, best of 3):")
    res["fmi_overhead"] = {}
    for name in FMU_NAMES:
        r = res["fmi_overhead"][name] = fmi_overhead(name)
        print(f"  {name:16s} through fmpy {r['through_fmpy_us']:7.1f}  direct {r['direct_us']:7.1f}  "
              f"ratio {r['ratio']:.2f}")
    # each FMU with a compiled kernel, switched off: the pure-Python physics it falls back to
    from navloop.authoring.build_kernel import KERNELS
    from navloop_models.compiled import ALL_KERNELS_ENV_VAR

    os.environ[ALL_KERNELS_ENV_VAR] = "python"
    try:
        for name in (n for n in FMU_NAMES if n in KERNELS):
            r = res["fmi_overhead"][f"{name} (pure Python)"] = fmi_overhead(name)
            print(f"  {name + ', Python':16s} through fmpy {r['through_fmpy_us']:7.1f}  "
                  f"direct {r['direct_us']:7.1f}  ratio {r['ratio']:.2f}")
    finally:
        del os.environ[ALL_KERNELS_ENV_VAR]
    res["macro_step"] = macro_step()
    res["macro_step_python_loop"] = macro_step(env={"NAVLOOP_MASTER_KERNEL": "python"})
    res["macro_step_all_python"] = macro_step(env={ALL_KERNELS_ENV_VAR: "python"})
    for key, what in (("macro_step", "compiled kernels and loop"), ("macro_step_python_loop", "the Python loop"),
                      ("macro_step_all_python", "everything in Python")):
        r = res[key]
        print(f"macro step of the full loop (m{r['maneuver']} {r['mode']}, {what}): {r['cpu_us_per_step']:.0f} µs "
              f"CPU, {r['wall_us_per_step']:.0f} µs wall ({r['load']})")
    if not args.quick:
        specs = [RunSpec(n, mode=m) for n in range(1, 13) for m in MODES]
        with tempfile.TemporaryDirectory() as tmp:
            r = res["campaign_60"] = campaign(specs, Path(tmp), os.cpu_count() or 1)
        print(f"60-run campaign from an empty folder, {r['workers']} workers: {r['wall_s']:.1f} s wall, "
              f"{r['cpu_s']:.1f} s CPU ({r['cpu_s_per_run']:.2f} s per run; {r['load']})")
    res["monte_carlo"] = monte_carlo()
    print("Monte Carlo (maneuver 4, mode both, 6 noise seeds):")
    for r in res["monte_carlo"]:
        cpu = f"{r['cpu_s_per_run']:.2f} s CPU per run" if r["cpu_s_per_run"] is not None else "nothing run"
        print(f"  {r['executor']:32s} {r['workers']} worker(s): {r['runs_per_s']:.2f} runs/s, "
              f"{r['wall_s']:.1f} s wall, {cpu} ({r['load']})")
    if args.json:
        args.json.write_text(json.dumps(res, indent=1))
        print(f"wrote {args.json}")
    return res


if __name__ == "__main__":
    main()
