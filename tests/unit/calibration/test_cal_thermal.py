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
    model_statistics,
    parse_model,
    reject_window_outliers,
    selection_from_statistics,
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
    """Picks of unit 1 alone and of the four Table 2 units pooled, at the seed's noise.

    Each unit's fit of each model is made once: unit 1 alone is the pooled selection's first
    unit, so its statistics are shared (`selection_table` is `model_statistics` per unit, then
    `selection_from_statistics`; the same numbers as two `selection_table` calls)."""
    alone, pooled = [], []
    for r in range(replications):
        windows = [_windows(_params(u, **SEED_UNIT_NOISE), seed=1000 + 10 * r + i)
                   for i, u in enumerate(_table2_units())]
        statistics = {m: [model_statistics(w, m, "arma") for w in windows] for m in models}
        for picks, per in ((alone, {m: s[:1] for m, s in statistics.items()}), (pooled, statistics)):
            table = selection_from_statistics(per)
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


#: seeds of the unit tier's coverage check (the slow tier's are 2000-2099)
FAST_COVERAGE_SEEDS = range(8)


@pytest.fixture(scope="module")
def default_noise_fits():
    """Model (8) (ARMA intervals) fitted once per seed of `FAST_COVERAGE_SEEDS` on unit 1 of
    Table 2 at the IMUErrors default noise, through `calibrate_thermal` (the same windows and
    the same fit as `fit_model(_windows(...))`); shared by the coverage check and the
    detection-limit check, which would otherwise fit seed 3 twice."""
    p = _params(TABLE2_UNIT1)
    return {seed: calibrate_thermal(formats.validate_thermal(lab.run_thermal(p, seed=seed)), "8", select=False).fit
            for seed in FAST_COVERAGE_SEEDS}


def test_default_noise_hides_table2_k11(default_noise_fits):
    """Honest limit: with the IMUErrors default noise K11 = 0.02 deg/h is inside the noise."""
    lo, hi = default_noise_fits[3].ci["K11"]
    assert lo < 0 < hi and lo < 0.02 < hi


def _covered(fit, p):
    return [fit.ci[k][0] <= p[k] <= fit.ci[k][1] for k in SEED_MODELS[8]]


def _coverage(seeds, ci="arma"):
    p = _params(TABLE2_UNIT1)
    return np.mean([_covered(fit_model(_windows(p, seed), SEED_MODELS[8], ci=ci), p) for seed in seeds], axis=0)


def test_coverage_fast(default_noise_fits):
    p = _params(TABLE2_UNIT1)
    assert np.mean([_covered(default_noise_fits[s], p) for s in FAST_COVERAGE_SEEDS], axis=0).mean() >= 0.75


def test_selection_from_shared_statistics_is_the_selection_table():
    """Sharing fits changes no number: the table pooled from per-unit statistics, with a fit
    passed in (`calibrate_thermal` reuses its fit of the requested model), equals
    `selection_table`'s own (OLS intervals: cheap; the ARMA path shares the same code)."""
    import pandas as pd

    units = [_windows(_params(TABLE2_UNIT1, **QUIET), seed=s) for s in (5, 6)]
    models = (8, 9)
    direct = selection_table(units, ci="ols", models=models)
    known = [fit_model(w, SEED_MODELS[8], ci="ols", confidence=0.9) for w in units]
    shared = selection_from_statistics({m: [model_statistics(w, m, "ols", f) for w, f in zip(units, known)]
                                        for m in models})
    pd.testing.assert_frame_equal(direct, shared, check_exact=True)
    pd.testing.assert_frame_equal(direct, selection_table(units, ci="ols", models=models, known_fits=known),
                                  check_exact=True)
    # a fit of another model or another interval method is not taken for the model's own
    wrong = [fit_model(w, SEED_MODELS[9], ci="ols") for w in units]
    stats = model_statistics(units[0], 8, "ols", wrong[0])
    assert stats == model_statistics(units[0], 8, "ols")
