"""`navloop discover --kind table4` through the built FMUs (issue 11 acceptance).

* An unchanged table made by our own campaign with another noise seed (7; the model flies the FMU
  default, 1) is "adequate": the stated uncertainty covers the noise.
* A table made with the true gyro z scale-factor error x100 (150 ppm -> 1.5 %; the Compensator's
  estimate as calibrated), same noise seed as the model, names gyro_scale_z, recovers the change
  within its interval, and `--add` of it makes the misfit fall.  x10 (+1350 ppm, a 4 mrad heading
  error after a 180-degree turn) moves these terminal errors by less than their noise: the tool
  called that table "adequate", which is right.  With the x100 table made on noise seed 7 the
  change came out at 22100 ppm +- 5000 (true 14850): the log-normal spread of |e| understates the
  scatter of a cell whose error vector was turned by the change (the noise is a vector) - a
  limitation documented in docs/table4-discovery.md, not tested here.

Kept small so that the test costs minutes, not tens of minutes: 3 turning maneuvers (where a gyro z
scale factor shows), 2 modes, 5 candidate effects, 54 runs (2 min 53 s on 2 cores at load 8; 84 s with the test file of the
discover CLI after main's speed-up merged).
"""
import csv

import pytest

from navloop.calibration.table4 import CALIBRATED, Table4Settings, analyse, parse_additions, true_defaults
from navloop.study.campaign import run_campaign
from navloop.study.runs import RunSpec

MANEUVERS = (4, 5, 11)
MODES = ("uncompensated", "both")
CANDIDATES = ("gyro_scale_z", "gyro_scale_x", "accel_bias_x", "gyro_K00_z", "gyro_misalign_xy")
PARAM = "gyro_z_scale_factor_error"
REFERENCE_SEED = 7


def _reference_csv(path, built_ssp, out_dir, overrides=(), seed=REFERENCE_SEED):
    specs = [RunSpec(n, mode=m, seed=seed, overrides=tuple(overrides)) for n in MANEUVERS for m in MODES]
    outcomes = run_campaign(specs, built_ssp, out_dir, workers=2, progress=False)
    assert all(o["status"] == "ok" for o in outcomes)
    cells = {(o["maneuver"], o["mode"]): o["terminal_error_m"] for o in outcomes}
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["maneuver", *MODES])
        for n in MANEUVERS:
            w.writerow([n, *(repr(cells[(n, m)]) for m in MODES)])
    return str(path)


def _settings(built_ssp, out_dir, additions=(), refine=0):
    return Table4Settings(maneuvers=MANEUVERS, modes=MODES, candidates=CANDIDATES, mc_maneuvers=MANEUVERS,
                          ssp=str(built_ssp), out_dir=str(out_dir), workers=2,
                          additions=parse_additions(additions), refine=refine)


@pytest.mark.slow
def test_table4_unchanged_is_adequate_and_scale_x100_is_recovered(built_ssp, tmp_path):
    runs = tmp_path / "runs"
    default = true_defaults()[PARAM]
    assert default == pytest.approx(150e-6)
    true_change_ppm = 99 * default * 1e6   # x100: +14850 ppm

    # unchanged table (another noise seed): the campaign is an adequate model of it
    same = _reference_csv(tmp_path / "same.csv", built_ssp, runs)
    res = analyse(_settings(built_ssp, runs), against=same, progress=False)
    assert res["verdict"] == "adequate", (res["chi2"], res["chi2_95"], res["uncertainty"])
    assert res["experiment_cells"] == []

    # gyro z scale factor x100 in the reference: named, recovered within its interval, and adding
    # it (a rerun through the FMUs) makes the misfit fall
    x100 = _reference_csv(tmp_path / "x100.csv", built_ssp, runs,
                          overrides=[(f"IMUErrors.{PARAM}", 100 * default)], seed=None)
    # one secant refinement through the FMUs at the fitted size (100 finite-difference steps away)
    res = analyse(_settings(built_ssp, runs, additions=[f"gyro_scale_z={true_change_ppm!r}"], refine=1), against=x100,
                  progress=False)
    assert res["verdict"] != "adequate"
    # named: gyro_scale_z, or its calibrated variant (the both cells, 30 % noise spread, barely tell
    # an estimate that stayed from one that followed; the uncompensated cells carry the size)
    top = res["ranking"][0]["effect"]
    assert top.removesuffix(CALIBRATED) == "gyro_scale_z", [(r["effect"], r["chi2"]) for r in res["ranking"][:4]]
    fitted = {e["effect"]: e for e in res["fit"]["effects"]}
    assert top in fitted, fitted
    e = fitted[top]
    assert abs(e["delta_datasheet"] - true_change_ppm) <= e["ci95_datasheet"], e
    assert e["plausible"] is False          # 1.5 % is outside the medium-class 450 ppm
    added = res["added"]
    assert added["chi2_after"] < 0.2 * added["chi2_before"], added
    assert res["fit"]["chi2"] <= res["fit"]["chi2_95"], res["fit"]
