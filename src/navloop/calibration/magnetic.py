"""Fibre-optic-gyro drift versus the external magnetic field from a turntable test (seed DIGEST §4).

Eq. (11), per horizontal axis, with psi the heading of the tested axis (clockwise from north):

    dOmega_X(psi) = dOmega^_X + S_X sin(psi + dphi_X) = dOmega^_X + A_s sin psi + A_c cos psi
    dOmega_Y(psi) = dOmega^_Y + S_Y cos(psi + dphi_Y) = dOmega^_Y + C_s cos psi - C_c sin psi

where dOmega is the output less the horizontal Earth rate on the axis, Omega_phi cos psi
(Omega_phi = Omega_ie cos(latitude)).  The fit is linear in (dOmega^, A_s, A_c) -- the same
model as (11) written with A_s = S cos dphi, A_c = S sin dphi.  With the heading-setting error
dpsi0 neglected (the seed's step 1), eq. (13) inverts to the DIGEST formulas

    mu_XY = (A_s B_N - A_c B_E) / (B_N^2 + B_E^2),  mu_XX = (A_c + mu_XY B_E) / B_N
    mu_YY = (C_s B_N - C_c B_E) / (B_N^2 + B_E^2),  mu_YX = (C_c + mu_YY B_E) / B_N

(computed as mu_XX = (A_c B_N + A_s B_E) / (B_N^2 + B_E^2), the same number without the
division by B_N).  Step 2, the reversal (module turned over about the tested axis):

    mu_XZ = (dOmega^_X,up - dOmega^_X,down) / (2 B_H),  dOmega_X = (dOmega^_X,up + dOmega^_X,down) / 2

and the same for Y.  Turned over, the module's Y and Z (for the X gyro) reverse, so the
formulas applied to the reversed data give (mu_XX, -mu_XY) and (-mu_YX, mu_YY); the reported
in-plane mu average both orientations (twice the data of the seed's step 1).

Frame.  Eq. (13) implies a module frame with Y to the left of X and Z up when upright; B_H is
therefore the field along that Z: the *upward* vertical component (IGRF's Z is downward, so
B_H = -Z, about -46 uT at 50 deg N).  mu is in deg/h per uT (DIGEST §4).

Intervals: every reported parameter is a linear combination of the four fits' coefficients,
so its variance is exact given theirs.  The fits' covariances come either from a regression
with ARMA(1,1) errors on block means in recorded order, the error model shared by the four runs and
estimated by restricted maximum likelihood (default; the bias instability
correlates consecutive headings, and with ordinary least squares on heading means the
virtual lab's z-scores had SD 1.1-1.8 instead of 1) or from OLS on heading means (n - 3
degrees of freedom, t quantile with Welch-Satterthwaite degrees of freedom).
"""
from __future__ import annotations

import datetime as _dt
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from navloop.calibration.regression import arma_regression
from navloop.errors import InputError
from navloop_models.earth import OMEGA_IE_RAD_S
from navloop_models.units import DEG_H_TO_RAD_S

__all__ = ["ARMA_ORDER", "calibrate_turntable", "design", "field_from_igrf", "fit_harmonic", "HarmonicFit",
           "heading_means", "MagneticResult", "MIN_HEADINGS", "OMEGA_IE_DEG_H", "PARAMETERS", "UNITS"]

OMEGA_IE_DEG_H = OMEGA_IE_RAD_S / DEG_H_TO_RAD_S
MIN_HEADINGS = 4
ARMA_ORDER = (1, 0, 0)
PARAMETERS = ("mu_XX", "mu_XY", "mu_XZ", "mu_YX", "mu_YY", "mu_YZ", "dOmega_X", "dOmega_Y")
UNITS = {**{p: "deg/h/uT" for p in PARAMETERS if p.startswith("mu")}, "dOmega_X": "deg/h", "dOmega_Y": "deg/h"}


def field_from_igrf(latitude_deg: float, longitude_deg: float, date: str | float | None = None,
                    height_m: float = 0.0) -> tuple[float, float, float]:
    """(B_N, B_E, B_H) in uT from IGRF (navloop_models.geomagnetic), B_H positive *up*.

    Parameters
    ----------
    latitude_deg, longitude_deg : float
        Site, deg.
    date : str or float, optional
        YYYY-MM-DD or a decimal year (default: today).
    height_m : float
        Height, m.

    Returns
    -------
    (float, float, float)
        B_N, B_E, B_H, uT.

    Raises
    ------
    navloop.errors.InputError
        A date that is neither (``--date``).
    """
    from navloop_models.geomagnetic import field_ned_T

    if date is None:
        today = _dt.date.today()
        year = today.year + (today.timetuple().tm_yday - 0.5) / 365.25
    elif isinstance(date, (int, float)):
        year = float(date)
    else:
        try:
            d = _dt.date.fromisoformat(str(date))
        except ValueError:
            try:
                year = float(date)
            except ValueError:
                raise InputError("--date", f"'{date}' is neither YYYY-MM-DD nor a decimal year") from None
        else:
            year = d.year + (d.timetuple().tm_yday - 0.5) / 365.25
    b_n, b_e, b_d = field_ned_T(math.radians(latitude_deg), math.radians(longitude_deg), height_m, year)
    return b_n * 1e6, b_e * 1e6, -b_d * 1e6


def heading_means(frame: pd.DataFrame, blocks_per_dwell: int = 1) -> pd.DataFrame:
    """Means per axis, orientation and dwell at one heading, in recorded order; each dwell
    (a run of consecutive rows at one heading) is split into ``blocks_per_dwell`` block means.

    Parameters
    ----------
    frame : pandas.DataFrame
        Validated turntable data (`navloop.calibration.formats.validate_turntable`).
    blocks_per_dwell : int
        Block means per dwell.

    Returns
    -------
    pandas.DataFrame
        axis, orientation, heading_deg, the mean rate (deg/h), n, and the rows it came from.
    """
    f = frame
    key = f["axis"] + "|" + f["orientation"] + "|" + f["heading_deg"].astype(str)
    dwell = (key != key.shift()).cumsum().to_numpy()
    pos = f.groupby(dwell).cumcount().to_numpy()
    size = pd.Series(dwell).map(pd.Series(dwell).value_counts()).to_numpy()
    block = np.minimum((pos * blocks_per_dwell) // np.maximum(size, 1), blocks_per_dwell - 1)
    g = f.assign(_dwell=dwell, _block=block).groupby(["_dwell", "_block"], sort=True)
    out = g.agg(axis_=("axis", "first"), orientation=("orientation", "first"),
                heading_deg=("heading_deg", "first"), rate_deg_h=("rate_deg_h", "mean"),
                n=("rate_deg_h", "size"), first_row=("row", "min"), last_row=("row", "max"))
    return out.rename(columns={"axis_": "axis"}).reset_index(drop=True)


@dataclass
class HarmonicFit:
    """Eq. (11) for one axis and orientation: beta = (dOmega^, A_s, A_c) for X, (dOmega^, C_s, C_c) for Y.

    Attributes
    ----------
    axis : str
        "X" or "Y".
    orientation : str
        "up" or "down".
    beta : numpy.ndarray
        (3,) coefficients, deg/h.
    cov : numpy.ndarray
        (3, 3) their covariance.
    dof : int
        Degrees of freedom.
    points : pandas.DataFrame
        The heading means with the model and residuals.
    error_model : dict, optional
        The shared ARMA(1,1) of the joint REML fit (ar, ma, sigma2).
    """
    axis: str
    orientation: str
    beta: np.ndarray
    cov: np.ndarray
    dof: int
    points: pd.DataFrame
    error_model: dict | None = None    # shared ARMA(1,1) of the joint REML fit (ar, ma, sigma2)

    @property
    def offset_deg_h(self) -> float:
        """dOmega^, the constant term, deg/h."""
        return float(self.beta[0])

    @property
    def amplitude_deg_h(self) -> float:
        """Amplitude of the first harmonic, deg/h (S_X or S_Y of eq. (11))."""
        return float(math.hypot(self.beta[1], self.beta[2]))

    @property
    def phase_rad(self) -> float:
        """Phase of the first harmonic, rad."""
        return float(math.atan2(self.beta[2], self.beta[1]))


def design(axis: str, heading_deg: np.ndarray) -> np.ndarray:
    """Regressors of seed eq. (11) against turntable heading psi.

    Parameters
    ----------
    axis : {"X", "Y"}
        The gyro axis: X (1, cos psi, -sin psi), Y (1, sin psi, cos psi).
    heading_deg : numpy.ndarray
        Headings, deg.

    Returns
    -------
    numpy.ndarray
        (N, 3).
    """
    psi = np.radians(heading_deg)
    if axis == "X":
        return np.column_stack([np.ones_like(psi), np.sin(psi), np.cos(psi)])
    return np.column_stack([np.ones_like(psi), np.cos(psi), -np.sin(psi)])


def fit_harmonic(points: pd.DataFrame, latitude_deg: float, name: str = "turntable data",
                 ci: str = "arma") -> HarmonicFit:
    """Seed eq. (11) for one axis and orientation from its heading means.

    Parameters
    ----------
    points : pandas.DataFrame
        Heading means of one axis and orientation (`heading_means`).
    latitude_deg : float
        Latitude, deg.
    name : str
        The data's name, for error messages.
    ci : {"arma", "ols"}
        Interval method.

    Returns
    -------
    HarmonicFit
        The fit.

    Raises
    ------
    navloop.errors.InputError
        Too few distinct headings, or headings that do not separate the sine and cosine terms.
    """
    axis, orientation = points["axis"].iloc[0], points["orientation"].iloc[0]
    where = (f"{name}: rows {int(points['first_row'].min())}-{int(points['last_row'].max())} "
             f"(axis {axis}, {orientation})")
    psi = points["heading_deg"].to_numpy()
    distinct = np.unique(np.round(np.mod(psi, 360.0), 6))
    if distinct.size < MIN_HEADINGS:
        raise InputError(where, f"only {distinct.size} distinct heading(s); the 3 unknowns of eq. (11) "
                                f"and a residual need at least {MIN_HEADINGS}")
    omega_phi = OMEGA_IE_DEG_H * math.cos(math.radians(latitude_deg))
    y = points["rate_deg_h"].to_numpy() - omega_phi * np.cos(np.radians(psi))
    x = design(axis, psi)
    if np.linalg.matrix_rank(x) < 3:
        raise InputError(where, "headings do not separate the sine and cosine terms of eq. (11)")
    if ci == "arma":
        beta, cov, _, _ = arma_regression(y, x, order=ARMA_ORDER)
        dof = 10 ** 6            # maximum likelihood: normal quantiles
    else:
        beta, *_ = np.linalg.lstsq(x, y, rcond=None)
        dof = len(y) - 3
        r0 = y - x @ beta
        cov = float(r0 @ r0) / dof * np.linalg.inv(x.T @ x)
    r = y - x @ beta
    out = points.copy()
    out["dOmega_deg_h"] = y
    out["model_deg_h"] = x @ beta
    out["residual_deg_h"] = r
    return HarmonicFit(axis, orientation, beta, cov, dof, out)


def _bounded(z: float) -> float:
    """Map the real line into (-1, 1) for a stationary AR / invertible MA coefficient."""
    return float(np.clip(math.tanh(z), -1.0 + 1e-12, 1.0 - 1e-12))


def _arma11_acov(phi: float, theta: float, sigma2: float, n: int) -> np.ndarray:
    """Autocovariances 0..n-1 of a stationary ARMA(1,1) x_t = phi x_{t-1} + e_t + theta e_{t-1}."""
    g = np.empty(n)
    g[0] = sigma2 * (1.0 + 2.0 * phi * theta + theta * theta) / (1.0 - phi * phi)
    if n > 1:
        g[1] = sigma2 * (1.0 + phi * theta) * (phi + theta) / (1.0 - phi * phi)
        g[2:] = g[1] * phi ** np.arange(1, n - 1)
    return g


def _joint_arma(fits: dict) -> None:
    """Refit all runs at once with one shared ARMA(1,1) error model by *restricted* maximum
    likelihood (REML), then generalised least squares.

    Each run keeps its own (dOmega^, A_s, A_c); the runs are independent (separate records),
    the noise model -- the same gyro, the same bias instability -- is shared.  REML rather than
    plain maximum likelihood: the regressors of eq. (11) are the slowest signals in the record
    (the offset, and sin/cos psi, one cycle per 2-h run), so the fitted mean absorbs exactly the
    low-frequency power that the bias instability puts there; plain ML does not account for this
    and underestimates the long-run variance that sets the offsets' (mu_XZ, mu_YZ, dOmega)
    uncertainty -- the virtual lab's z-scores had SD 1.4-1.6 and coverage ~83 %.  The restricted
    likelihood is that of the residual contrasts, free of the regression coefficients."""
    from scipy.linalg import get_lapack_funcs, toeplitz
    from scipy.optimize import minimize

    keys = list(fits)
    ys = [fits[k].points["dOmega_deg_h"].to_numpy() for k in keys]
    xs = [design(fits[k].axis, fits[k].points["heading_deg"].to_numpy()) for k in keys]
    n_tot = sum(len(y) for y in ys)
    p_tot = 3 * len(keys)
    # runs of one length share the correlation matrix, runs of one heading sequence the design:
    # each is factored / solved once per likelihood evaluation (the runs of a schedule are alike)
    same_x = [next(j for j in range(i + 1) if xs[j].shape == xs[i].shape and np.array_equal(xs[j], xs[i]))
              for i in range(len(xs))]
    potrf, potrs = get_lapack_funcs(("potrf", "potrs"), (np.zeros((1, 1)),))

    def factor(n, phi, theta):
        # scipy.linalg.cho_factor(..., lower=True) / cho_solve without their per-call input
        # checks and batching wrappers: the same LAPACK potrf / potrs calls, the same bits
        g = _arma11_acov(phi, theta, 1.0, n)
        if not np.isfinite(g).all():
            raise ValueError("array must not contain infs or NaNs")
        c, info = potrf(toeplitz(g), lower=True, overwrite_a=False, clean=False)
        if info > 0:
            raise np.linalg.LinAlgError(f"{info}-th leading minor of the array is not positive definite")
        return c

    def solve(c, b):
        return potrs(c, b, lower=True, overwrite_b=False)[0]

    # profile sigma2 out of the restricted likelihood
    def parts(phi, theta):
        out, factors, solved = [], {}, {}
        for i, (y, x) in enumerate(zip(ys, xs)):
            n = len(y)
            if n not in factors:
                c = factor(n, phi, theta)
                factors[n] = (c, 2.0 * np.sum(np.log(np.diag(c))))
            c, logdet = factors[n]
            if same_x[i] not in solved:
                vix = solve(c, x)
                solved[same_x[i]] = (vix, x.T @ vix)
            vix, a = solved[same_x[i]]
            beta = np.linalg.solve(a, vix.T @ y)
            r = y - x @ beta
            out.append((beta, a, float(r @ solve(c, r)), logdet))
        return out

    def objective(z):
        phi, theta = _bounded(z[0]), _bounded(z[1])
        try:
            ps = parts(phi, theta)
        except np.linalg.LinAlgError:     # numerically singular at the unit-root boundary
            return float("inf")
        quad = sum(q for *_, q, _ in ps)
        logdet = sum(ld for *_, ld in ps)
        logdet_a = sum(np.linalg.slogdet(a)[1] for _, a, _, _ in ps)
        s2 = quad / (n_tot - p_tot)
        return 0.5 * ((n_tot - p_tot) * math.log(s2) + logdet + logdet_a)

    best = None
    for start in ((1.0, -0.3), (2.0, 0.0), (0.3, 0.3)):
        res = minimize(objective, np.array(start), method="Nelder-Mead",
                       options={"xatol": 1e-5, "fatol": 1e-8, "maxiter": 2000})
        if best is None or res.fun < best.fun:
            best = res
    phi, theta = _bounded(best.x[0]), _bounded(best.x[1])
    ps = parts(phi, theta)
    s2 = sum(q for *_, q, _ in ps) / (n_tot - p_tot)
    for key, (beta, a, _, _) in zip(keys, ps):
        f = fits[key]
        f.beta = beta
        f.cov = s2 * np.linalg.inv(a)
        f.dof = n_tot - p_tot
        xi = design(f.axis, f.points["heading_deg"].to_numpy())
        f.points["model_deg_h"] = xi @ f.beta
        f.points["residual_deg_h"] = f.points["dOmega_deg_h"] - f.points["model_deg_h"]
        f.error_model = {"ar": phi, "ma": theta, "sigma2": s2}


@dataclass
class MagneticResult:
    """A magnetic-turntable calibration (`calibrate_turntable`).

    Attributes
    ----------
    b_uT : (float, float, float)
        Field B_N, B_E, B_H (positive up), uT.
    latitude_deg : float
        Latitude, deg.
    confidence : float
        Interval level.
    fits : dict
        (axis, orientation) -> HarmonicFit.
    estimate, se, dof, ci : dict
        Per parameter of `PARAMETERS`: estimate, standard error, degrees of freedom, interval.
    """
    b_uT: tuple
    latitude_deg: float
    confidence: float
    fits: dict                     # (axis, orientation) -> HarmonicFit
    estimate: dict
    se: dict
    dof: dict
    ci: dict

    def parameters(self) -> dict:
        """The estimates as JSON data.

        Returns
        -------
        dict
            {name: {estimate, ci95, unit}}.
        """
        return {p: {"estimate": self.estimate[p], "ci95": list(self.ci[p]), "unit": UNITS[p]}
                for p in PARAMETERS if p in self.estimate}

    def table(self) -> str:
        """The estimates as a text table.

        Returns
        -------
        str
            One row per parameter.
        """
        lines = ["Eq. (11) fits (dOmega^ and S in deg/h, dphi in rad):",
                 "axis  orientation  dOmega^    S        dphi     headings"]
        for (a, o), f in self.fits.items():
            lines.append(f"{a:<5} {o:<12} {f.offset_deg_h:+.5f}  {f.amplitude_deg_h:.5f}  "
                         f"{f.phase_rad:+.4f}  {len(f.points)}")
        pct = f"{self.confidence * 100:g} % CI"
        lines.append(f"Magnetic sensitivity (B_N {self.b_uT[0]:.2f}, B_E {self.b_uT[1]:.2f}, "
                     f"B_H {self.b_uT[2]:.2f} uT, B_H positive up):")
        lines.append(f"{'parameter':<10} {'estimate':>11} {'SE':>10}  {pct}")
        for p in PARAMETERS:
            if p in self.estimate:
                lines.append(f"{p:<10} {self.estimate[p]:+11.6f} {self.se[p]:10.6f}  "
                             f"[{self.ci[p][0]:+.6f}, {self.ci[p][1]:+.6f}] {UNITS[p]}")
        return "\n".join(lines)


def calibrate_turntable(frame: pd.DataFrame, b_north_uT: float, b_east_uT: float, b_up_uT: float,
                        latitude_deg: float = 50.0, confidence: float = 0.95,
                        name: str = "turntable data", ci: str = "arma",
                        blocks_per_dwell: int = 10) -> MagneticResult:
    """DIGEST §4 steps 1-2 on a validated turntable frame; field in uT, B_H positive up.

    ``ci="arma"`` (default): block means (``blocks_per_dwell`` per heading dwell, rows taken in
    recorded order) with ARMA(1,1) errors, shared by the runs, by restricted maximum likelihood
    (REML) and generalised least squares, because the gyro's bias
    instability correlates consecutive headings; ``ci="ols"``: one mean per heading and
    ordinary least squares (the textbook version; too narrow when the bias wanders).

    Parameters
    ----------
    frame : pandas.DataFrame
        Validated turntable data.
    b_north_uT, b_east_uT, b_up_uT : float
        The site field, uT (B_H positive up).
    latitude_deg : float
        Latitude, deg.
    confidence : float
        Interval level.
    name : str
        The data's name, for error messages.
    ci : {"arma", "ols"}
        Interval method (above).
    blocks_per_dwell : int
        Block means per heading dwell (ci "arma").

    Returns
    -------
    MagneticResult
        Fits and estimates of mu and the Earth-rate errors.

    Raises
    ------
    navloop.errors.InputError
        An unknown `ci`, a zero horizontal or vertical field, or an axis without both
        orientations.
    """
    if ci not in ("arma", "ols"):
        raise InputError("--ci", f"unknown interval method '{ci}' (arma or ols)")
    bh2 = b_north_uT ** 2 + b_east_uT ** 2
    if bh2 <= 0:
        raise InputError("--bn/--be", "the horizontal field is zero; mu cannot be separated")
    if b_up_uT == 0:
        raise InputError("--bh", "the vertical field is zero; the reversal cannot give mu_XZ, mu_YZ")
    means = heading_means(frame, blocks_per_dwell if ci == "arma" else 1)
    if ci == "ols":  # one mean per heading, even if a heading was visited twice
        means = means.groupby(["axis", "orientation", "heading_deg"], sort=False).agg(
            rate_deg_h=("rate_deg_h", "mean"), n=("n", "sum"), first_row=("first_row", "min"),
            last_row=("last_row", "max")).reset_index()
    fits = {}
    for (axis, orientation), group in means.groupby(["axis", "orientation"], sort=True):
        fits[(axis, orientation)] = fit_harmonic(group, latitude_deg, name, "ols")
    axes = sorted({a for a, _ in fits})
    for a in axes:
        for o in ("up", "down"):
            if (a, o) not in fits:
                rows = frame.index[frame["axis"] == a]
                raise InputError(f"{name}: rows {int(frame['row'][rows].min())}-{int(frame['row'][rows].max())}",
                                 f"axis {a} has no '{o}' orientation; the reversal (DIGEST §4 step 2) "
                                 "needs both up and down")
    if ci == "arma":
        _joint_arma(fits)
    bn, be, bu = b_north_uT, b_east_uT, b_up_uT
    c_direct = np.array([0.0, bn, -be]) / bh2      # mu_XY from (A_s, A_c); mu_YY from (C_s, C_c)
    c_cross = np.array([0.0, be, bn]) / bh2        # mu_XX from (A_s, A_c); mu_YX from (C_s, C_c)
    off = np.array([1.0, 0.0, 0.0])
    combos = {}
    if "X" in axes:
        combos["mu_XX"] = {("X", "up"): c_cross / 2, ("X", "down"): c_cross / 2}
        combos["mu_XY"] = {("X", "up"): c_direct / 2, ("X", "down"): -c_direct / 2}
        combos["mu_XZ"] = {("X", "up"): off / (2 * bu), ("X", "down"): -off / (2 * bu)}
        combos["dOmega_X"] = {("X", "up"): off / 2, ("X", "down"): off / 2}
    if "Y" in axes:
        combos["mu_YY"] = {("Y", "up"): c_direct / 2, ("Y", "down"): c_direct / 2}
        combos["mu_YX"] = {("Y", "up"): c_cross / 2, ("Y", "down"): -c_cross / 2}
        combos["mu_YZ"] = {("Y", "up"): off / (2 * bu), ("Y", "down"): -off / (2 * bu)}
        combos["dOmega_Y"] = {("Y", "up"): off / 2, ("Y", "down"): off / 2}
    est, se, dof, ci = {}, {}, {}, {}
    for p in PARAMETERS:
        if p not in combos:
            continue
        parts = combos[p]
        value = sum(float(c @ fits[k].beta) for k, c in parts.items())
        var_parts = [(float(c @ fits[k].cov @ c), fits[k].dof) for k, c in parts.items()]
        var = sum(v for v, _ in var_parts)
        nu = var ** 2 / sum(v ** 2 / d for v, d in var_parts) if var > 0 else float("inf")
        q = stats.t.ppf(0.5 + confidence / 2.0, nu)
        est[p], se[p], dof[p] = value, math.sqrt(var), nu
        ci[p] = (value - q * math.sqrt(var), value + q * math.sqrt(var))
    return MagneticResult((bn, be, bu), latitude_deg, confidence, fits, est, se, dof, ci)
