"""Regression with autocorrelated errors, shared by the calibration estimators and the
discovery engine (thermal models (4)-(9), turntable fit (11), missing-effect ranking).
"""
from __future__ import annotations

import warnings

import numpy as np

__all__ = ["arma_regression", "ols"]

_SARIMAX = None


def _sarimax_class():
    """statsmodels' SARIMAX with the observed information matrix of one observed series (the
    Harvey (1989) formula of ``MLEModel.observed_information_matrix``) summed with one n x n
    outer product per time step instead of n^2 scalar ``np.dot``/``np.trace`` calls: the same
    products added to the same running sum in the same order, so the same bits (the Python loop
    was half of a thermal fit's CPU).  Written here because statsmodels has no vectorised form;
    several observed series fall back to statsmodels' own loop.

    Returns
    -------
    type
        The subclass (built once, statsmodels imported lazily).
    """
    global _SARIMAX
    if _SARIMAX is not None:
        return _SARIMAX
    from statsmodels.tsa.statespace.kalman_filter import INVERT_UNIVARIATE, SOLVE_LU
    from statsmodels.tsa.statespace.sarimax import SARIMAX

    class OneSeriesSARIMAX(SARIMAX):
        def observed_information_matrix(self, params, transformed=True, includes_fixed=False,
                                        approx_complex_step=None, approx_centered=False, **kwargs):
            if self.k_endog != 1:
                return super().observed_information_matrix(
                    params, transformed=transformed, includes_fixed=includes_fixed,
                    approx_complex_step=approx_complex_step, approx_centered=approx_centered, **kwargs)
            # the set-up of statsmodels 0.15 MLEModel.observed_information_matrix, unchanged
            params = np.array(params, ndmin=1)
            n = len(params)
            if approx_complex_step is None:
                approx_complex_step = transformed
            if not transformed and approx_complex_step:
                raise ValueError("Cannot use complex-step approximations to calculate the "
                                 "observed_information_matrix with untransformed parameters.")
            params = self.handle_params(params, transformed=transformed, includes_fixed=includes_fixed)
            self.update(params, transformed=True, includes_fixed=True, complex_step=approx_complex_step)
            if approx_complex_step:
                kwargs["inversion_method"] = INVERT_UNIVARIATE | SOLVE_LU
            res = self.ssm.filter(complex_step=approx_complex_step, **kwargs)
            dtype = self.ssm.dtype
            d_error, d_cov = self._forecasts_error_partial_derivatives(
                params, transformed=transformed, includes_fixed=includes_fixed,
                approx_complex_step=approx_complex_step, approx_centered=approx_centered, res=res, **kwargs)
            d = int(np.maximum(self.ssm.loglikelihood_burn, res.nobs_diffuse))
            # per t: 0.5 tr(F^-1 dF_i F^-1 dF_j) + dv_i F^-1 dv_j, each a product of scalars here
            inv = np.linalg.inv(np.moveaxis(res.forecasts_error_cov[:, :, d:], 2, 0))[:, 0, 0]
            tmp = np.zeros((self.nobs - d, n), dtype=dtype)
            tmp[:] = inv[:, None] * d_cov[0, 0, d:, :]
            dv = d_error[0, d:, :]
            info = np.zeros((n, n), dtype=dtype)
            for t in range(self.nobs - d):
                info += 0.5 * np.multiply.outer(tmp[t], tmp[t])
                info += np.multiply.outer(dv[t], inv[t] * dv[t])
            return info / (self.nobs - self.ssm.loglikelihood_burn)

    _SARIMAX = OneSeriesSARIMAX
    return _SARIMAX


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
    SARIMAX = _sarimax_class()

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
