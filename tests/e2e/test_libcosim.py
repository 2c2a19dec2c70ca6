"""A third-party host: libcosim runs build/NavLoop.ssp as it is (component-level defaults:
maneuver 1, mode both) and lands where NavLoop's own master, in its Jacobi mode (libcosim's
fixed-step algorithm steps every component from the others' previous outputs), lands."""
import math
from concurrent.futures import ProcessPoolExecutor

import pytest

pytestmark = pytest.mark.slow

POSITION = ("latitude_rad", "longitude_rad", "height_m")


def _libcosim_final(ssp: str, stop_time_s: float) -> list[float]:
    """In a fresh process: pythonfmu binaries are not loaded into the test process."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(ssp)   # step size from the SSD's OSP annotation
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}["Aircraft"]
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    assert execution.simulate_until(target_time=int(round(stop_time_s * 1e9)))   # libcosim counts ns
    return list(observer.last_real_values(index, [refs[n] for n in POSITION]))


def libcosim_minus_ours(ssp, ours) -> tuple[float, float]:
    """(horizontal, vertical) metres between libcosim's final Aircraft position on `ssp`, run
    to the same time in a fresh process, and that of our run `ours`."""
    from navloop.cosim.master import hard_exit_at_shutdown
    from navloop.study.runs import isolated_context

    with ProcessPoolExecutor(1, mp_context=isolated_context(), max_tasks_per_child=1,
                             initializer=hard_exit_at_shutdown) as pool:
        theirs = pool.submit(_libcosim_final, str(ssp), ours.duration_s).result()
    lat, lon, h = (ours.final_state[f"Aircraft.{n}"] for n in POSITION)
    north_m = (theirs[0] - lat) * 6.37e6
    east_m = (theirs[1] - lon) * 6.37e6 * math.cos(lat)
    return math.hypot(north_m, east_m), abs(theirs[2] - h)


def test_libcosim_runs_the_ssp_and_agrees_with_the_jacobi_master(built_ssp):
    pytest.importorskip("libcosimpy")
    from navloop.study.runs import RunSpec, run

    ours, _ = run(RunSpec(1, mode="both", algorithm="jacobi"), built_ssp, keep_frame=False)
    assert ours.status == "ok"
    horizontal_m, vertical_m = libcosim_minus_ours(built_ssp, ours)
    # measured 0.37 m after 600 s (libcosim's IMUErrors starts from its un-initialised input,
    # ours from the bay air handed over during initialisation); Jacobi vs Gauss-Seidel is 47 m
    assert horizontal_m < 2.0 and vertical_m < 0.1


def test_exported_run_is_what_libcosim_runs(built_ssp, tmp_path):
    """`navloop export` carries a run's parameters in the component-level sets libcosim reads:
    libcosim then runs maneuver 4, uncompensated, seed 5, not the archive's maneuver-1 defaults."""
    pytest.importorskip("libcosimpy")
    from navloop.cli import main
    from navloop.study.runs import RunSpec, run

    target = tmp_path / "m4.ssp"
    assert main(["export", str(target), "--maneuver", "4", "--mode", "uncompensated", "--seed", "5",
                 "--ssp", str(built_ssp)]) == 0
    spec = RunSpec(4, mode="uncompensated", seed=5, algorithm="jacobi")
    ours, _ = run(spec, built_ssp, keep_frame=False)
    on_export, _ = run(spec, target, keep_frame=False)          # our master reads the export too
    assert on_export.terminal_error_m == ours.terminal_error_m
    horizontal_m, vertical_m = libcosim_minus_ours(target, ours)
    # measured 1.4e-7 m: with gyro compensation off both hosts compute the same numbers
    assert horizontal_m < 0.01 and vertical_m < 0.01
