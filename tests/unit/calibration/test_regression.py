"""Regression with ARMA errors (navloop.calibration.regression): the observed information
matrix of the one-series SARIMAX is statsmodels' own, to the last bit."""
import numpy as np
import pytest

from navloop.calibration import regression


def _problem(seed, n=300):
    rng = np.random.default_rng(seed)
    x = np.column_stack([np.ones(n), np.linspace(-1.0, 1.0, n), np.sin(np.linspace(0.0, 6.0, n))])
    e = np.zeros(n)
    w = rng.standard_normal(n + 1)
    for t in range(1, n):
        e[t] = 0.7 * e[t - 1] + w[t + 1] + 0.3 * w[t]
    return x @ np.array([1.0, 0.5, -0.2]) + 0.1 * e, x


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("options", [{}, {"approx_complex_step": False},
                                     {"approx_complex_step": False, "approx_centered": True}])
def test_observed_information_matrix_is_statsmodels(seed, options):
    from statsmodels.tsa.statespace.sarimax import SARIMAX

    y, x = _problem(seed)
    ours, theirs = regression._sarimax_class()(y, exog=x, order=(1, 0, 1)), SARIMAX(y, exog=x, order=(1, 0, 1))
    params = np.array([1.0, 0.5, -0.2, 0.6, 0.25, 0.012])
    a = ours.observed_information_matrix(params, **options)
    b = theirs.observed_information_matrix(params, **options)
    assert a.dtype == b.dtype and a.shape == b.shape
    assert np.array_equal(a, b)


def test_arma_regression_equals_the_statsmodels_path(monkeypatch):
    """Estimates, covariance, likelihood and error model: the same bits as with statsmodels' SARIMAX."""
    from statsmodels.tsa.statespace.sarimax import SARIMAX

    y, x = _problem(2)
    ours = regression.arma_regression(y, x)
    monkeypatch.setattr(regression, "_SARIMAX", SARIMAX)
    theirs = regression.arma_regression(y, x)
    assert np.array_equal(ours[0], theirs[0]) and np.array_equal(ours[1], theirs[1])
    assert ours[2:] == theirs[2:]
