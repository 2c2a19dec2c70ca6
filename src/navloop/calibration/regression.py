"""Regression with autocorrelated errors, shared by the calibration estimators and the
discovery engine (thermal models (4)-(9), turntable fit (11), missing-effect ranking).
"""
from __future__ import annotations

import warnings

import numpy as np

__all__ = ["arma_regression", "ols"]


def ols(x, y) -> np.ndarray:
    """Least-squares coefficients beta of y = x beta (numpy lstsq).

    Parameters
    ----------
    x : array_like
        (N, k) design matrix.
    y : array_like
        (N,) observations.

    Returns
    -------
    numpy.ndarray
        (k,) coefficients.
    """
    beta, *_ = np.linalg.lstsq(x, y, rcond=None)
    return beta


def arma_regression(y, x, order=(1, 0, 1)):
    """Regression y = x beta + e with ARMA(p,0,q) errors e by maximum likelihood (statsmodels
    SARIMAX, L-BFGS); returns (beta, cov of beta, log-likelihood, ARMA parameters {ar, ma, sigma2}).

    Used for the thermal models (4)-(9), the magnetic-reversal fit (11) and the ranking of
    missing effects: their residuals are autocorrelated, so OLS intervals would be too narrow.

    Parameters
    ----------
    y : array_like
        (N,) observations.
    x : array_like
        (N, k) design matrix (the regressors).
    order : (int, int, int)
        ARMA order (p, 0, q) of the errors.

    Returns
    -------
    tuple
        (beta (k,), covariance of beta (k, k), log-likelihood, {ar..., ma..., sigma2}).
    """
    from statsmodels.tsa.statespace.sarimax import SARIMAX

    # scale columns so the optimiser sees comparable magnitudes; undo afterwards
    scale = np.maximum(np.abs(x).max(axis=0), 1e-12)
    xs = x / scale
    beta0 = ols(xs, y)
    r0 = y - xs @ beta0
    rho = float(np.clip(np.corrcoef(r0[:-1], r0[1:])[0, 1], -0.95, 0.95)) if len(r0) > 3 else 0.0
    start = np.concatenate([beta0, [rho], [0.0] * order[2], [float(np.var(r0) * max(1 - rho * rho, 0.05))]])
    model = SARIMAX(y, exog=xs, order=order, trend="n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = model.fit(start_params=start, disp=False, method="lbfgs", maxiter=500)
        try:
            cov = np.asarray(res.cov_params_oim if hasattr(res, "cov_params_oim") else res.cov_params())
        except Exception:  # pragma: no cover - fall back to the default estimate
            cov = np.asarray(res.cov_params())
    k = x.shape[1]
    params = np.asarray(res.params)
    beta = params[:k] / scale
    cov_b = cov[:k, :k] / np.outer(scale, scale)
    names = ["ar"] + ["ma"] * order[2] + ["sigma2"]
    return beta, cov_b, float(res.llf), {n: float(v) for n, v in zip(names, params[k:])}
