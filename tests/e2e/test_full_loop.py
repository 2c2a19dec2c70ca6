"""End to end through the built FMUs: the full loop with sensors, compensator and INS."""
import json
import math

import pytest

from navloop.study.campaign import run_campaign
from navloop.study.identity import run_identity
from navloop.study.runs import RunSpec, run

# seed Table 4 maneuvers: 10 is the longest (753 s), 4 the sharpest turn
LONGEST = 10


def _ins_error_m(frame):
    import pymap3d

    n, e, d = pymap3d.geodetic2ned(frame["StrapdownINS.latitude_rad"], frame["StrapdownINS.longitude_rad"],
                                   frame["StrapdownINS.height_m"], frame["Aircraft.latitude_rad"],
                                   frame["Aircraft.longitude_rad"], frame["Aircraft.height_m"], deg=False)
    return (n ** 2 + e ** 2 + d ** 2) ** 0.5


# bounds are 2-3x what was measured through the built FMUs on 2026-12-15: maneuver 10, largest INS
# position error 0.042 m, |ideal - truth-navigation| terminal error 0.037 m; maneuver 4, largest INS
# error 0.058 m, ideal terminal error 0.267 m


@pytest.mark.slow
def test_ideal_sensors_reproduce_truth_navigation(built_ssp):
    ideal, frame = run(RunSpec(LONGEST, mode="ideal"), built_ssp)
    truth, _ = run(RunSpec(LONGEST, mode=None, variant="truth-navigation"), built_ssp, keep_frame=False)
    assert ideal.status == truth.status == "ok"
    assert _ins_error_m(frame).max() < 0.1
    assert abs(ideal.terminal_error_m - truth.terminal_error_m) < 0.1


def test_ideal_sensors_short_maneuver(built_ssp):
    ideal, frame = run(RunSpec(4, mode="ideal"), built_ssp)
    assert ideal.status == "ok" and _ins_error_m(frame).max() < 0.15 and ideal.terminal_error_m < 0.7


def test_sensor_errors_degrade_and_compensation_restores(built_ssp):
    res = {m: run(RunSpec(4, mode=m), built_ssp, keep_frame=False)[0].terminal_error_m
           for m in ("ideal", "uncompensated", "both")}
    assert res["ideal"] < 1.0 < res["both"] < res["uncompensated"]


def test_same_seed_bit_identical_different_seed_differs(built_ssp, tmp_path):
    specs = [RunSpec(4, mode="uncompensated", seed=s) for s in (7, 7, 8)]
    a, _ = run(specs[0], built_ssp, keep_frame=False)
    b, _ = run(specs[1], built_ssp, keep_frame=False)
    c, _ = run(specs[2], built_ssp, keep_frame=False)
    assert json.dumps(a.final_state, sort_keys=True) == json.dumps(b.final_state, sort_keys=True)
    assert a.terminal_error_m == b.terminal_error_m
    assert a.final_state != c.final_state


@pytest.mark.slow
def test_campaign_is_bit_identical_between_runs(built_ssp, tmp_path):
    specs = [RunSpec(n, mode=m, seed=3) for n in (4, 11) for m in ("uncompensated", "both")]
    first = run_campaign(specs, built_ssp, tmp_path / "a", workers=2, progress=False)
    second = run_campaign(specs, built_ssp, tmp_path / "b", workers=1, progress=False)
    strip = lambda o: {k: v for k, v in o.items() if k not in ("wall_time_s", "cpu_time_s")}
    assert [strip(o) for o in first] == [strip(o) for o in second]


def test_failing_run_is_reported_and_the_others_are_kept(built_ssp, tmp_path):
    bad = RunSpec(4, mode="ideal", overrides=(("Aircraft.drag_a2", 1e300),))
    good = RunSpec(4, mode="ideal")
    outcomes = run_campaign([good, bad], built_ssp, tmp_path, workers=2, progress=False)
    by = {o["status"]: o for o in outcomes}
    assert set(by) == {"ok", "failed"}
    err = by["failed"]["error"]
    assert err["component"] == "Aircraft" and err["variable"] and err["time_s"] is not None
    assert math.isfinite(by["ok"]["terminal_error_m"])
    # the finished run is on disk; a rerun skips it and retries only the failed one
    good_key, bad_key = run_identity(good, built_ssp), run_identity(bad, built_ssp)
    assert (tmp_path / "runs" / f"{good_key}.json").is_file()
    assert (tmp_path / "runs" / f"{bad_key}.failed.json").is_file()
    stamp = (tmp_path / "runs" / f"{good_key}.json").stat().st_mtime_ns
    again = run_campaign([good, bad], built_ssp, tmp_path, workers=1, progress=False)
    assert (tmp_path / "runs" / f"{good_key}.json").stat().st_mtime_ns == stamp
    assert again.reused == 1
    assert [o["status"] for o in again] == ["ok", "failed"]


@pytest.mark.slow
def test_jacobi_initialises_in_dataflow_order(built_ssp):
    """Each component leaves initialisation with its upstream outputs set: IMUErrors publishes
    its bay-air equilibrium at t = 0, so the Compensator sees no temperature jump, and the
    Jacobi loop ends near the Gauss-Seidel one (before: 13 km off, a 14-degC jump read as dT/dt)."""
    outcomes = {alg: run(RunSpec(1, mode="both", algorithm=alg), built_ssp, keep_frame=False)[0]
                for alg in ("gauss-seidel", "jacobi")}
    gs, jac = outcomes["gauss-seidel"].terminal_error_m, outcomes["jacobi"].terminal_error_m
    assert abs(jac - gs) < 0.1 * gs, (gs, jac)
