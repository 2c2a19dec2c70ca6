"""Thermal-chamber calibration (seed eq. (4)-(9)): model parsing, round trips, model selection."""
import json

import numpy as np
import pytest

from navloop.calibration import formats, lab
from navloop.calibration.thermal import (
    SEED_MODELS,
    TERM_NAMES,
    average_windows,
    calibrate_thermal,
    fit_model,
    parse_model,
    reject_window_outliers,
    selection_table,
)

TABLE2_UNIT1 = {"K00": 11.739, "K10": -0.063, "K01": 0.949, "K11": 0.02}
#: a gyro ten times quieter than the IMUErrors default (ARW 0.012 deg/sqrt(h), BI 0.05 deg/h), so
#: that every true term is identifiable: tests of the selection *rule*.  With the default noise
#: the Table 2 unit-1 K11 = 0.02 deg/h is below the detection limit.
QUIET = {"angle_random_walk_deg_sqrt_h": 0.0012, "bias_instability_deg_h": 0.005}
#: the seed's own OIUS 501 as the seed reports it: after compensation with model (8) the in-run
#: drift varied by about 0.05 deg/h (DIGEST §3).  The IMUErrors default leaves 0.104 deg/h of
#: 60-s residual (held-out RMS, docs/calibration.md), so both noise terms are scaled by 0.05/0.104.
SEED_UNIT_NOISE = {"angle_random_walk_deg_sqrt_h": 0.012 * 0.05 / 0.104,
                   "bias_instability_deg_h": 0.05 * 0.05 / 0.104}


def _params(coefficients=None, **kw):
    p = lab.default_thermal()
    if coefficients is not None:
        p.update(dict.fromkeys(TERM_NAMES, 0.0))
        p.update(coefficients)
    p.update({"rate_hz": 2.0}, **kw)
    return p


def _windows(p, seed):
    frame = formats.validate_thermal(lab.run_thermal(p, seed=seed), "chamber.csv")
    return reject_window_outliers(average_windows(frame))


def test_parse_model():
    assert parse_model("8") == SEED_MODELS[8] == parse_model("(8)")
    assert parse_model("1 + tau + dtau + tau*dtau") == SEED_MODELS[8]
    assert parse_model("1 + tau**2*dtau + dtau^3") == ("K00", "K03", "K21")


def test_lab_drift_is_the_imu_model():
    """The vectorised lab evaluates imu_errors.thermal_drift_rad_s on arrays: same numbers."""
    from navloop_models import imu_errors as imu
    coeffs = np.linspace(-1e-5, 1e-5, 10)
    temp = np.array([12.0, 18.5, 27.0])
    rate = np.array([0.01, -0.003, 0.0])
    vec = imu.thermal_drift_rad_s(coeffs, temp, rate)
    assert np.allclose(vec, [imu.thermal_drift_rad_s(coeffs, t, r) for t, r in zip(temp, rate)], rtol=1e-14)
    assert imu.TERM_NAMES == TERM_NAMES


def test_noise_free_round_trip_full_model():
    coeffs = {"K00": 11.5, "K10": 0.2, "K20": -0.1, "K30": 0.05, "K01": 0.9, "K02": -0.2, "K03": 0.05,
              "K11": 0.1, "K21": -0.05, "K31": 0.02}
    p = _params(coeffs, angle_random_walk_deg_sqrt_h=0.0, bias_instability_deg_h=0.0, quantum_rad=0.0,
                temperature_resolution_C=0.0, spikes=0)
    fit = fit_model(_windows(p, 1), SEED_MODELS[4], ci="ols")
    for k, v in coeffs.items():
        assert fit.estimate[k] == pytest.approx(v, abs=0.02), k


def test_spikes_are_rejected():
    p = _params(spike_deg_h=20000.0, spikes=20)
    r = calibrate_thermal(formats.validate_thermal(lab.run_thermal(p, seed=2)), "8", select=False)
    assert r.windows["n_rejected"].sum() >= 20
    assert r.fit.ci["K01"][0] < p["K01"] < r.fit.ci["K01"][1]


def _selected(p, seed):
    table = selection_table(_windows(p, seed))
    return table.index[table["selected"]][0], table


# ARMA fits of models (4)-(9): statistics tier (make test-slow), not the fast unit tier
@pytest.mark.slow
def test_selection_picks_8_on_table2_unit1_when_identifiable():
    picked, table = _selected(_params(TABLE2_UNIT1, **QUIET), seed=11)
    assert picked == "(8)", table


def _table2_units():
    from navloop.study.maneuvers import SEED_TABLES

    with open(SEED_TABLES) as f:
        rows = json.load(f)["table2_fog_oius501_model8_deg_h"]
    return [{k: row[k] for k in ("K00", "K10", "K01", "K11")} for row in rows]


def _picks_over_replications(replications, models):
    """Picks of unit 1 alone and of the four Table 2 units pooled, at the seed's noise."""
    alone, pooled = [], []
    for r in range(replications):
        windows = [_windows(_params(u, **SEED_UNIT_NOISE), seed=1000 + 10 * r + i)
                   for i, u in enumerate(_table2_units())]
        for picks, data in ((alone, windows[0]), (pooled, windows)):
            table = selection_table(data, models=models)
            picks.append(table.index[table["selected"]][0])
    return alone, pooled


@pytest.mark.slow
def test_pooled_selection_prefers_8_on_the_four_table2_units_at_the_seed_noise():
    """The seed chose (8) for the OIUS 501 type from four units.  At the residual the seed
    reports, the four units pooled prefer (8) to (9) in most replications; unit 1 alone
    almost never does (its K11 = 0.02 deg/h has |t| of about 1 at this noise).  Only the two
    contenders are fitted here (cost); the full (4)-(9) table is measured in docs/calibration.md."""
    alone, pooled = _picks_over_replications(8, models=(8, 9))
    assert pooled.count("(8)") >= 6, pooled
    assert alone.count("(8)") <= 2, alone


# ARMA fits of models (4)-(9): statistics tier (make test-slow), not the fast unit tier
@pytest.mark.slow
@pytest.mark.parametrize("number, coefficients", [
    (9, {"K00": 11.5, "K10": 0.1, "K01": 0.9}),
    (6, {"K00": 11.5, "K10": 0.1, "K20": -0.08, "K30": 0.05, "K01": 0.9, "K02": -0.1, "K03": 0.04}),
    (4, {"K00": 11.5, "K10": 0.1, "K20": -0.08, "K30": 0.05, "K01": 0.9, "K02": -0.1, "K03": 0.04,
         "K11": 0.08, "K21": -0.06, "K31": 0.05}),
    (5, {"K00": 11.5, "K10": 0.1, "K20": -0.08, "K30": 0.05, "K11": 0.3, "K21": -0.1, "K31": 0.08}),
])
def test_selection_picks_true_structure(number, coefficients):
    picked, table = _selected(_params(coefficients, **QUIET), seed=20 + number)
    assert picked == f"({number})", table


def test_default_noise_hides_table2_k11():
    """Honest limit: with the IMUErrors default noise K11 = 0.02 deg/h is inside the noise."""
    r = calibrate_thermal(formats.validate_thermal(lab.run_thermal(_params(TABLE2_UNIT1), seed=3)), "8",
                          select=False)
    lo, hi = r.fit.ci["K11"]
    assert lo < 0 < hi and lo < 0.02 < hi


def _coverage(seeds, ci="arma"):
    p = _params(TABLE2_UNIT1)
    hits = []
    for seed in seeds:
        fit = fit_model(_windows(p, seed), SEED_MODELS[8], ci=ci)
        hits.append([fit.ci[k][0] <= p[k] <= fit.ci[k][1] for k in SEED_MODELS[8]])
    return np.mean(hits, axis=0)


def test_coverage_fast():
    assert _coverage(range(8)).mean() >= 0.75


@pytest.mark.slow
def test_coverage_100_seeds():
    cov = _coverage(range(2000, 2100))
    print("thermal coverage per coefficient", dict(zip(SEED_MODELS[8], cov)))
    assert 0.90 <= cov.mean() <= 0.99
