"""Which physical effect is a model missing?  Candidate effects ranked against its residuals.

Given measurements ``y``, the design matrix ``x`` of the model that was fitted, and a set of
candidate effects -- each one or more regressors a physical mechanism would add (a higher
temperature power, a temperature-rate cross term, the magnetic field, the heading, elapsed
time) -- every candidate is added to the model in turn and refitted with the same error model:

* ``lr`` -- likelihood-ratio statistic 2 (llf_with - llf_without), ``p_value`` from chi^2 with
  ``df`` = the candidate's regressor count;
* ``delta_bic`` -- BIC change; negative means the data pay for the extra terms (the pick rule of
  the thermal model selection);
* ``rms_before`` / ``rms_after`` -- residual RMS without and with the candidate, so the user
  sees how much of the misfit the effect explains;
* ``estimate`` / ``ci95`` -- for a one-regressor candidate, its coefficient.

The error model is regression with ARMA(1,1) errors (``arma``; residuals of 60-s means are
autocorrelated, and independent-error tests would flag spurious effects) or ordinary least
squares (``ols``).  A candidate already in the model, or collinear with it, is reported as
such rather than tested.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

from navloop.calibration.regression import arma_regression

__all__ = ["rank_missing_effects"]


def _fit(y: np.ndarray, x: np.ndarray, errors: str):
    """(beta, cov, llf, n_parameters) of y = x beta + e."""
    if errors == "arma":
        beta, cov, llf, _ = arma_regression(y, x)
        return beta, cov, llf, x.shape[1] + 3
    import statsmodels.api as sm

    res = sm.OLS(y, x).fit()
    return np.asarray(res.params), np.asarray(res.cov_params()), float(res.llf), x.shape[1] + 1


def rank_missing_effects(y, x, candidates: dict[str, np.ndarray], errors: str = "arma") -> pd.DataFrame:
    """One row per candidate effect, most supported first (module docstring)."""
    y = np.asarray(y, dtype=float)
    x = np.asarray(x, dtype=float)
    n = len(y)
    beta0, _, llf0, k0 = _fit(y, x, errors)
    rms0 = float(np.sqrt(np.mean((y - x @ beta0) ** 2)))
    rows = []
    for name, extra in candidates.items():
        z = np.asarray(extra, dtype=float).reshape(n, -1)
        aug = np.column_stack([x, z])
        row = {"effect": name, "df": z.shape[1], "rms_before": rms0}
        if np.linalg.matrix_rank(aug) < aug.shape[1]:
            rows.append({**row, "lr": float("nan"), "p_value": float("nan"), "delta_bic": float("nan"),
                         "rms_after": rms0, "estimate": float("nan"), "ci95": None,
                         "note": "already in the model or not separable from it in these data"})
            continue
        beta, cov, llf, k = _fit(y, aug, errors)
        lr = max(0.0, 2.0 * (llf - llf0))
        est, ci = float("nan"), None
        if z.shape[1] == 1:
            est = float(beta[-1])
            se = math.sqrt(max(cov[-1, -1], 0.0))
            ci = [est - 1.959963984540054 * se, est + 1.959963984540054 * se]
        rows.append({**row, "lr": lr, "p_value": float(stats.chi2.sf(lr, z.shape[1])),
                     "delta_bic": -2.0 * (llf - llf0) + math.log(n) * (k - k0),
                     "rms_after": float(np.sqrt(np.mean((y - aug @ beta) ** 2))), "estimate": est, "ci95": ci,
                     "note": ""})
    table = pd.DataFrame(rows)
    if len(table):
        table = table.sort_values(["delta_bic", "effect"], na_position="last").reset_index(drop=True)
        table["supported"] = table["delta_bic"] < 0
    return table
