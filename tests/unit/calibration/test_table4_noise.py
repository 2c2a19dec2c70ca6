"""The vector noise model of discover --kind table4 (navloop.calibration.table4_noise) on synthetic
error vectors: pooling, the predicted spread of ln|e|, bounded and unbounded fits, the chi2 bound."""
import numpy as np
import pytest
from scipy.stats import chi2 as chi2_dist

from navloop.calibration.table4_noise import Misfit, VectorNoise, log_moments, null_chi2_quantile, standard_draws

NOISE = np.diag([40.0, 20.0, 5.0])   # metres: a flat, anisotropic noise ellipsoid


def _cells(n_maneuvers=4, modes=("a", "b")):
    return [(n, m) for n in range(1, n_maneuvers + 1) for m in modes]


def test_draws_are_antithetic_and_fixed():
    z = standard_draws()
    assert z.shape == (512, 3) and np.allclose(z.mean(axis=0), 0.0)
    assert np.array_equal(z, standard_draws())


def test_pooling_keeps_the_cells_size_and_the_maneuvers_shape():
    rng = np.random.default_rng(3)
    cells = _cells()
    size = {c: 1.0 + (c[1] == "b") * 8.0 for c in cells}     # mode b: 3x the noise SD
    vectors = {c: [np.array([100.0, -50.0, 10.0]) + np.sqrt(size[c]) * (NOISE @ rng.standard_normal(3))
                   for _ in range(200)] for c in cells}
    noise = VectorNoise(vectors)
    for c in cells:
        assert np.trace(noise.cov_m2[c]) / 3 == pytest.approx(noise.size_m2[c])
        # the mean per-axis variance of NOISE is (1600 + 400 + 25) / 3 = 675 m^2
        assert noise.size_m2[c] == pytest.approx(675.0 * size[c], rel=0.25)
        # the shape: north noisiest, down quietest
        d = np.diag(noise.cov_m2[c])
        assert d[0] > d[1] > d[2]
        # Satterthwaite df between K - 1 (one axis) and 3 (K - 1) (isotropic)
        assert 199 <= noise.df[c] <= 597
    with pytest.raises(ValueError):
        VectorNoise({(1, "a"): [np.zeros(3)]})


def test_spread_of_ln_e_follows_the_direction_of_the_error():
    """|e| >> noise: SD of ln|e| = SD of the noise along e / |e| - along north 8x that along down."""
    cov = NOISE @ NOISE
    factors = np.stack([NOISE, NOISE])
    mu = np.array([[2000.0, 0.0, 0.0], [0.0, 0.0, 2000.0]])
    m, s = log_moments(mu, factors, standard_draws())
    assert m == pytest.approx(np.log(2000.0), abs=1e-3)
    assert s[0] == pytest.approx(np.sqrt(cov[0, 0]) / 2000.0, rel=0.1)
    assert s[1] == pytest.approx(np.sqrt(cov[2, 2]) / 2000.0, rel=0.1)
    # at |e| ~ 0 the length is chi-like: the spread of ln|e| is of order one, not 1/|e|
    m0, s0 = log_moments(np.zeros((1, 3)), NOISE[None], standard_draws())
    assert 0.3 < s0[0] < 1.5


def _synthetic(rng, true_delta, k_seeds=5):
    cells = _cells(6, ("a", "b", "c"))
    mu = {c: rng.normal(0.0, 500.0, 3) for c in cells}
    jac = {c: rng.normal(0.0, 100.0, 3) for c in cells}     # metres per unit change
    noise = VectorNoise({c: [mu[c] + NOISE @ rng.standard_normal(3) for _ in range(k_seeds)] for c in cells})
    ref = np.array([np.linalg.norm(mu[c] + true_delta * jac[c] + NOISE @ rng.standard_normal(3)) for c in cells])
    mis = Misfit(np.log(ref), np.stack([noise.mean_m[c] for c in cells]), noise.factors(cells))
    return mis, np.stack([jac[c][None, :] for c in cells]), noise, cells


def test_fit_recovers_a_change_within_its_interval_and_flags_a_bound():
    mis, jac, _, _ = _synthetic(np.random.default_rng(5), true_delta=2.0)
    f = mis.fit(jac)
    assert abs(f.delta[0] - 2.0) <= 1.96 * np.sqrt(f.cov[0, 0])
    assert not f.at_bound[0] and f.chi2 < mis.fit(np.zeros((jac.shape[0], 0, 3))).chi2
    b = mis.fit(jac, bounds=(np.array([-1.0]), np.array([1.0])))
    assert b.delta[0] == pytest.approx(1.0) and b.at_bound[0]
    assert b.deviance >= f.deviance


def test_chi2_bound_is_calibrated_on_synthetic_tables():
    """The model right (no change): chi2 above its 95 % bound in about 5 % of tables."""
    rng = np.random.default_rng(11)
    over = 0
    for _ in range(60):
        mis, jac, noise, cells = _synthetic(rng, true_delta=0.0)
        r = mis.residuals(np.zeros((len(cells), 0, 3)), np.zeros(0))[0]
        over += float(r @ r) > null_chi2_quantile(sorted(noise.df[c] for c in cells), n=4000)
    assert over <= 9     # 5 % of 60 = 3; binomial 99.9 % point 9


def test_null_bound_tends_to_chi2_with_many_degrees_of_freedom():
    assert null_chi2_quantile([1e6] * 20) == pytest.approx(chi2_dist.ppf(0.95, 20), rel=0.03)
    assert null_chi2_quantile([4] * 20) > 1.5 * chi2_dist.ppf(0.95, 20)
