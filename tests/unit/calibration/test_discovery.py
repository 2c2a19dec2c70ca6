"""Missing-effect discovery: candidate effects ranked against a fitted model's residuals."""
import numpy as np
import pytest

from navloop.calibration import formats, lab
from navloop.calibration.discovery import rank_missing_effects
from navloop.calibration.thermal import calibrate_thermal, missing_effects


def test_ranks_the_hidden_regressor_first_ols():
    rng = np.random.Generator(np.random.PCG64(1))
    n = 400
    t = np.linspace(0.0, 1.0, n)
    x = np.column_stack([np.ones(n), t])
    hidden, unrelated = np.sin(7 * t), rng.standard_normal(n)
    y = x @ [1.0, 2.0] + 0.5 * hidden + 0.1 * rng.standard_normal(n)
    table = rank_missing_effects(y, x, {"hidden": hidden, "unrelated": unrelated, "collinear": 3 * t},
                                 errors="ols")
    assert list(table["effect"])[:2] == ["hidden", "unrelated"]
    first = table.iloc[0]
    assert first["supported"] and first["ci95"][0] < 0.5 < first["ci95"][1]
    assert first["rms_after"] < 0.5 * first["rms_before"]
    assert not table.set_index("effect").loc["unrelated", "supported"]
    collinear = table.set_index("effect").loc["collinear"]
    assert np.isnan(collinear["lr"]) and "already in the model" in collinear["note"]


def _thermal(seed, **true):
    p = lab.default_thermal()
    p.update({"rate_hz": 1.0, **true})
    return formats.validate_thermal(lab.run_thermal(p, seed=seed), "chamber.csv")


# ARMA fits of models (4)-(9): statistics tier (make test-slow), not the fast unit tier
@pytest.mark.slow
def test_hidden_tau_squared_is_found_and_adding_it_lowers_the_error():
    """Data with a K20 the model (8) lacks: the check names tau^2 (K20); with it added the
    residual falls and K20 is recovered."""
    frame = _thermal(7, K20=0.3)
    effects = missing_effects(calibrate_thermal(frame, "8", select=False))
    best = effects.iloc[0]
    assert best["effect"] == "tau^2 (K20)" and best["supported"], effects
    assert int(effects["supported"].sum()) == 1, effects
    refit = calibrate_thermal(frame, "1 + tau + dtau + tau*dtau + tau**2", select=False)
    lo, hi = refit.fit.ci["K20"]
    assert lo < 0.3 < hi
    assert np.sqrt(np.mean(refit.fit.residuals ** 2)) == pytest.approx(best["rms_after"], rel=0.02)
    assert best["rms_after"] < best["rms_before"]


# ARMA fits of models (4)-(9): statistics tier (make test-slow), not the fast unit tier
@pytest.mark.slow
def test_nothing_is_flagged_on_data_the_model_describes():
    effects = missing_effects(calibrate_thermal(_thermal(8), "8", select=False))
    assert not effects["supported"].any(), effects
