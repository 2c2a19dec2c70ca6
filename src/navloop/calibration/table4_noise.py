"""The vector noise model of `navloop discover --kind table4` (docs/table4-discovery.md).

A reference cell is one terminal error ``E_ref = |e|``, the length of the terminal position-error
vector ``e`` (metres, north-east-down at the target; seed eq. (15) unmet).  Our model of the
cell is the mean ``e_bar`` of that vector over the noise seeds of the Monte Carlo, plus the
sensor changes ``J delta``.  The sensor noise (random walks and bias instability of IMUErrors)
adds a random *vector* ``w`` to each realisation, so::

    E_ref ~ |e_bar + J delta + w|,      w ~ N(0, (1 + 1/K) C_cell)

``C_cell`` the covariance of one run's noise vector, ``K`` the seeds averaged into ``e_bar`` (the
reference is one realisation, our mean holds 1/K of the noise).  When a change turns the error
vector towards a direction in which the noise is large, or shrinks it to the size of the noise,
the spread of ``E_ref`` grows - which a fixed spread of ln|e| per mode cannot express.

``C_cell`` from ``K`` seeds per cell has only ``K - 1`` degrees of freedom, too few for a 3 x 3
covariance, so it is pooled: ``C_cell = t_cell * R_maneuver``, where

* ``R_maneuver`` (trace 3), the *shape*, is pooled over the sensor modes of the maneuver: the
  noise is the same sensor noise in every mode, and the direction it pushes the terminal
  position is set by the trajectory, i.e. the maneuver (its heading history);
* ``t_cell``, the *size* (mean variance per axis, m^2), is the cell's own: it differs by mode as
  the mode's error changes the flown trajectory, and it is what the likelihood is most
  sensitive to.

The distribution of the length of a non-central Gaussian vector with a general covariance has no
closed form.  It is summarised by the mean ``m`` and standard deviation ``s`` of ``ln|mu + w|``
over a fixed set of standard-normal draws (common random numbers: the same draws for every cell
and every trial ``delta``, so the misfit is a smooth, deterministic function of ``delta`` that an
optimiser can follow; antithetic pairs keep the mean of the draws at zero).  The misfit of a
cell is ``r = (ln E_ref - m) / s``; the fits minimise the deviance ``sum(r^2 + 2 ln s)`` (minus twice
the log-likelihood of the normal approximation to ln E_ref; without the ``2 ln s`` term a fit
would be rewarded for inflating the spread).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["NOISE_DRAWS", "NOISE_DRAW_SEED", "Fit", "Misfit", "VectorNoise", "log_moments", "noise_draws",
           "null_chi2_quantile", "standard_draws"]

#: draws of the noise vector per cell (antithetic pairs); the sampling error of s is ~1/sqrt(2 x 512) = 3 %
NOISE_DRAWS = 512
#: the fixed seed of the draws (common random numbers)
NOISE_DRAW_SEED = 20261218
#: 2 ln(1e12): keeps the spread term of the augmented least-squares residual real
_LN_SPREAD_FLOOR = 2.0 * math.log(1e12)


def standard_draws(n: int = NOISE_DRAWS, seed: int = NOISE_DRAW_SEED) -> np.ndarray:
    """Standard-normal 3-vectors in antithetic pairs.

    Parameters
    ----------
    n : int
        Number of draws (even).
    seed : int
        Seed of the generator (fixed: common random numbers).

    Returns
    -------
    numpy.ndarray
        Shape (n, 3).
    """
    half = np.random.default_rng(seed).standard_normal((n // 2, 3))
    return np.concatenate([half, -half])


class VectorNoise:
    """Per-cell noise of the terminal position-error vector, pooled as in the module docstring.

    Parameters
    ----------
    vectors : dict
        ``{(maneuver, mode): [e_seed1, e_seed2, ...]}``, each e a NED 3-vector, metres; at least
        two seeds per cell.

    Attributes
    ----------
    mean_m : dict
        ``{cell: e_bar}``, the mean vector over the seeds.
    cov_m2 : dict
        ``{cell: C_cell}``, the covariance of one run's noise vector, m^2.
    seeds : dict
        ``{cell: K}``.
    size_m2 : dict
        ``{cell: t_cell}``, the mean noise variance per axis, m^2.
    df : dict
        ``{cell: nu}``, the effective degrees of freedom of ``t_cell`` (Satterthwaite:
        (K - 1) (tr R)^2 / tr(R^2), between K - 1 for noise along one axis and 3 (K - 1) for
        isotropic noise).

    Raises
    ------
    ValueError
        A cell with fewer than two seeds.
    """

    def __init__(self, vectors: dict):
        self.mean_m, self.cov_m2, self.seeds = {}, {}, {}
        dev = {}
        for cell, vs in vectors.items():
            a = np.asarray(vs, float)
            if a.shape[0] < 2:
                raise ValueError(f"cell {cell}: need at least two noise seeds")
            self.mean_m[cell] = a.mean(axis=0)
            self.seeds[cell] = a.shape[0]
            dev[cell] = a - self.mean_m[cell]
        size = {c: float(np.sum(d ** 2)) / (3 * (d.shape[0] - 1)) for c, d in dev.items()}
        shape: dict = {}
        for c, d in dev.items():
            s = d.T @ d / (d.shape[0] - 1) / max(size[c], 1e-300)
            shape.setdefault(c[0], []).append(s)
        shape = {n: np.mean(v, axis=0) for n, v in shape.items()}
        self.df = {}
        for c in dev:
            self.cov_m2[c] = size[c] * shape[c[0]]
            # Satterthwaite: the size is a sum of three unequal variances, (K - 1) (tr R)^2 / tr(R^2) df
            r = shape[c[0]]
            self.df[c] = (self.seeds[c] - 1) * float(np.trace(r)) ** 2 / max(float(np.trace(r @ r)), 1e-300)
        self.size_m2 = size

    def prediction_cov(self, cell) -> np.ndarray:
        """Covariance of ``w`` for `cell`: (1 + 1/K) C_cell, m^2 (reference one realisation, our mean of K).

        Parameters
        ----------
        cell : tuple
            (maneuver, mode).

        Returns
        -------
        numpy.ndarray
            3 x 3.
        """
        return (1.0 + 1.0 / self.seeds[cell]) * self.cov_m2[cell]

    def factors(self, cells) -> np.ndarray:
        """Cholesky-like factors L (cells, 3, 3) with L L^T = prediction_cov (symmetric square root:
        it exists for a singular covariance too).

        Parameters
        ----------
        cells : sequence of tuple

        Returns
        -------
        numpy.ndarray
        """
        out = []
        for c in cells:
            w, v = np.linalg.eigh(self.prediction_cov(c))
            out.append(v @ np.diag(np.sqrt(np.clip(w, 0.0, None))) @ v.T)
        return np.stack(out) if out else np.zeros((0, 3, 3))


def log_moments(mu: np.ndarray, factors: np.ndarray, draws: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and SD of ln|mu + L z| over the draws z, per cell.

    Parameters
    ----------
    mu : numpy.ndarray
        (cells, 3) predicted mean error vectors, metres.
    factors : numpy.ndarray
        (cells, 3, 3) noise factors L (`VectorNoise.factors`).
    draws : numpy.ndarray
        (n, 3) standard-normal draws (`standard_draws`).

    Returns
    -------
    tuple of numpy.ndarray
        m (cells,), s (cells,).
    """
    return _moments(mu, noise_draws(factors, draws))


def noise_draws(factors: np.ndarray, draws: np.ndarray) -> np.ndarray:
    """The noise vectors L z per cell and draw, (cells, n, 3), metres.

    Parameters
    ----------
    factors : numpy.ndarray
        (cells, 3, 3).
    draws : numpy.ndarray
        (n, 3).

    Returns
    -------
    numpy.ndarray
    """
    return np.matmul(draws[None, :, :], np.transpose(factors, (0, 2, 1)))


def _moments(mu, w):
    x = mu[:, None, :] + w
    ln = 0.5 * np.log(np.maximum(np.einsum("cnd,cnd->cn", x, x), 1e-18))
    return ln.mean(axis=1), np.maximum(ln.std(axis=1, ddof=1), 1e-6)


def null_chi2_quantile(df_sizes, q: float = 0.95, n: int = 20000, seed: int = NOISE_DRAW_SEED) -> float:
    """The q-quantile of sum r^2 when the model is right and each cell's noise size is estimated
    from its own seeds: r_i^2 ~ F(1, nu_i) independently (Monte Carlo with a fixed seed).

    Parameters
    ----------
    df_sizes : sequence of float
        nu_i per cell (`VectorNoise.df`).
    q : float
    n : int
    seed : int

    Returns
    -------
    float
    """
    rng = np.random.default_rng(seed)
    nu = np.asarray(df_sizes, float)
    z = rng.standard_normal((n, nu.size))
    chi = rng.chisquare(nu[None, :], (n, nu.size)) / nu[None, :]
    return float(np.quantile(np.sum(z ** 2 / chi, axis=1), q)) if nu.size else math.nan


@dataclass
class Fit:
    """One fit of the sensor changes.

    Attributes
    ----------
    delta : numpy.ndarray
        Changes, datasheet units.
    deviance, chi2 : float
        sum(r^2 + 2 ln s) and sum(r^2) at `delta`.
    cov : numpy.ndarray or None
        Covariance of `delta` (Gauss-Newton on the misfits), datasheet units squared.
    at_bound : numpy.ndarray
        Per change: True where it sits at a bound of the fit.
    """

    delta: np.ndarray
    deviance: float
    chi2: float
    cov: np.ndarray | None
    at_bound: np.ndarray


class Misfit:
    """The misfit of the reference cells under the vector noise model (module docstring).

    Parameters
    ----------
    ln_ref : numpy.ndarray
        (cells,) ln of the reference terminal errors, ln metres.
    mu0 : numpy.ndarray
        (cells, 3) our mean error vectors, metres.
    factors : numpy.ndarray
        (cells, 3, 3) noise factors (`VectorNoise.factors`).
    draws : numpy.ndarray or None
        Standard-normal draws (`standard_draws`; None: the default draws).
    """

    def __init__(self, ln_ref, mu0, factors, draws=None):
        self.ln_ref = np.asarray(ln_ref, float)
        self.mu0 = np.asarray(mu0, float)
        self.factors = np.asarray(factors, float)
        self.draws = standard_draws() if draws is None else draws
        self.w = noise_draws(self.factors, self.draws)   # fixed: the noise does not depend on delta

    def subset(self, idx) -> Misfit:
        """The misfit of the cells `idx` only.

        Parameters
        ----------
        idx : sequence of int

        Returns
        -------
        Misfit
        """
        idx = list(idx)
        out = Misfit.__new__(Misfit)
        out.ln_ref, out.mu0, out.factors, out.draws, out.w = (self.ln_ref[idx], self.mu0[idx], self.factors[idx],
                                                              self.draws, self.w[idx])
        return out

    def mean_vectors(self, jac, delta) -> np.ndarray:
        """mu0 + J delta, (cells, 3), metres.

        Parameters
        ----------
        jac : numpy.ndarray
            (cells, k, 3), metres per datasheet unit.
        delta : numpy.ndarray
            (k,), datasheet units.

        Returns
        -------
        numpy.ndarray
        """
        if jac.shape[1] == 0:
            return self.mu0
        return self.mu0 + np.einsum("ckd,k->cd", jac, np.asarray(delta, float))

    def residuals(self, jac, delta) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per cell: r = (ln E_ref - m) / s, m and s (the predicted mean and SD of ln E).

        Parameters
        ----------
        jac, delta : numpy.ndarray
            As in `mean_vectors`.

        Returns
        -------
        tuple of numpy.ndarray
            r, m, s, each (cells,).
        """
        m, s = _moments(self.mean_vectors(jac, delta), self.w)
        return (self.ln_ref - m) / s, m, s

    def deviance(self, jac, delta) -> float:
        """sum(r^2 + 2 ln s): minus twice the log-likelihood, up to a constant.

        Parameters
        ----------
        jac, delta : numpy.ndarray

        Returns
        -------
        float
        """
        r, _, s = self.residuals(jac, delta)
        return float(r @ r + 2.0 * np.sum(np.log(s)))

    def fit(self, jac, bounds=None, start=None, scale=None) -> Fit:
        """Minimise the deviance over delta, optionally within bounds.

        |mu0 + J delta| is not linear in delta, so neither the clipped 1-D optimum nor a bounded
        linear least squares (scipy.optimize.lsq_linear) applies: a bounded trust-region search
        (scipy.optimize.least_squares, method trf, on the misfits augmented by a spread term whose
        squares sum to the deviance) from zero, from `start` and, for one change, from the best
        point of a grid over its range (both signs; 0.01 to 10^4 scale units unbounded) - |e| has
        a minimum where the change cancels the existing error, and a local search from zero can
        stop short of it.

        Parameters
        ----------
        jac : numpy.ndarray
            (cells, k, 3), metres per datasheet unit.
        bounds : tuple of numpy.ndarray or None
            (lo, hi) per change, datasheet units (+-inf allowed); None: unbounded.
        start : numpy.ndarray or None
            An extra starting point.
        scale : numpy.ndarray or None
            Typical size of each change (datasheet units) for the search; None: 1.

        Returns
        -------
        Fit
        """
        from scipy.optimize import least_squares

        k = jac.shape[1]
        if k == 0:
            r, _, s = self.residuals(jac, np.zeros(0))
            return Fit(np.zeros(0), float(r @ r + 2 * np.sum(np.log(s))), float(r @ r), None, np.zeros(0, bool))
        u = np.ones(k) if scale is None else np.asarray(scale, float)
        lo, hi = (np.full(k, -np.inf), np.full(k, np.inf)) if bounds is None else \
            (np.asarray(bounds[0], float) / u, np.asarray(bounds[1], float) / u)
        _, _, s_ref = self.residuals(jac, np.zeros(k))

        def augmented(x):
            # [r, g] with g^2 = 2 ln(s / s_ref) + 2 ln(1e12): |[r, g]|^2 = deviance + const, so a
            # least-squares solver minimises the deviance (s stays above 1e-12 s_ref in practice)
            r, _, s = self.residuals(jac, x * u)
            return np.concatenate([r, np.sqrt(np.maximum(2.0 * np.log(s / s_ref) + _LN_SPREAD_FLOOR, 0.0))])

        def objective(x):
            f = augmented(x)
            return float(f @ f)

        inside = np.isfinite(lo) & np.isfinite(hi)
        eps = 1e-9 * np.where(inside, hi - lo, 1.0)
        starts = [np.zeros(k)]
        if start is not None:
            starts.append(np.asarray(start, float) / u)
        if k == 1:
            if inside[0]:
                grid = np.linspace(lo[0], hi[0], 41)
            else:
                grid = np.clip(np.concatenate([-np.logspace(-2, 4, 31), np.logspace(-2, 4, 31)]), lo[0], hi[0])
            values = [objective(np.array([g])) for g in grid]
            starts.append(np.array([grid[int(np.argmin(values))]]))
        best = None
        for x0 in starts:
            x0 = np.clip(x0, lo + eps, hi - eps)      # strictly inside the box (least_squares needs it)
            res = least_squares(augmented, x0, bounds=(lo, hi), method="trf", x_scale=1.0)
            if best is None or res.cost < best.cost:
                best = res
        x = best.x
        r, _, _ = self.residuals(jac, x * u)
        # Gauss-Newton covariance from the misfits' Jacobian (central differences, scale units)
        jr = np.empty((r.size, k))
        for q in range(k):
            h = 1e-4 * max(1.0, abs(x[q]))
            xp, xm = x.copy(), x.copy()
            xp[q] += h
            xm[q] -= h
            jr[:, q] = (self.residuals(jac, xp * u)[0] - self.residuals(jac, xm * u)[0]) / (2 * h)
        try:
            cov_x = np.linalg.inv(jr.T @ jr)
            cov = cov_x * np.outer(u, u)
        except np.linalg.LinAlgError:
            cov = None
        width = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
        at = (best.active_mask != 0) | (np.isfinite(lo) & (x - lo <= 1e-4 * width)) \
            | (np.isfinite(hi) & (hi - x <= 1e-4 * width))
        return Fit(x * u, self.deviance(jac, x * u), float(r @ r), cov, at)
