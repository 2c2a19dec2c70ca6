"""Accelerometer calibration on a low-precision tilt table (seed DIGEST §2, eqs. (2)-(3)).

Measurement model, seed eq. (2):

    N = Entier[(g sin(alpha* + d_alpha) + d_a + xi) / (k_H + d_k)]

with alpha* the set tilt of the sensitive axis to the horizon and d_alpha the table's
angle-setting error (the actual tilt is alpha* + d_alpha).  The tilt table sets the table
angle a; in the ``horizontal`` position the sensitive axis lies in the table plane
(alpha* = a, output ~ g sin a), in the ``vertical`` position it is normal to it
(alpha* = 90 deg - a, output ~ g cos a); ``up``/``down`` put it along +-g (alpha* = +-90 deg).
With this reading the linearisation of eq. (2) is exactly the seed's eq. (3):

    N_h k_H - g sin a = d_a + g cos a d_alpha - g sin a d_k/k_H
    N_v k_H - g cos a = d_a + g sin a d_alpha - g cos a d_k/k_H

Procedure (DIGEST §2): k_H = 2 g / (N_up - N_down); per series, least squares of eq. (3) over
all angles; a stabilisation check; residuals; per parameter the mean, SD and a t interval over
series; the intersection of the per-series intervals.

Two refinements, both because the virtual lab showed they matter at the seed's magnitudes:

* Entier is a floor: with noise of a count or more, E[floor(x + xi)] = x - 1/2, so half a count
  is added to every averaged reading (otherwise d_a is biased by -k_H/2).
* eq. (3) is a first-order expansion (it drops (d_k/k_H) d_alpha g cos a, g d_alpha^2 / 2, ...);
  at the Table 1 scale errors (10-20 %) and a degree of table error these terms are of the
  order of a series' own interval, so the eq. (3) solution only starts a Gauss-Newton fit of
  eq. (2) itself, whose covariance gives the per-series intervals.

The scale-factor error is reported relative to a reference scale: the datasheet (nominal)
scale if given -- what a Compensator needs -- or else the series' own up/down k_H (the seed's
step 2, in which case it measures only the disagreement between the up/down step and the tilts).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import stats

from navloop.calibration.formats import rows_where
from navloop.errors import InputError
from navloop_models.units import STANDARD_GRAVITY_M_S2

__all__ = ["average_readings", "calibrate_tilt_table", "eq3_solution", "fit_series", "k_from_up_down",
           "MIN_TILT_POINTS", "PARAMETERS", "SeriesFit", "set_axis_tilt_rad", "TiltTableResult", "UNITS"]

PARAMETERS = ("zero_offset_m_s2", "table_angle_error_deg", "scale_factor_error_rel")
UNITS = {"zero_offset_m_s2": "m/s2", "table_angle_error_deg": "deg", "scale_factor_error_rel": "1"}
#: fewest distinct tilt points (horizontal + vertical) per series: 3 unknowns and a residual
MIN_TILT_POINTS = 4


def average_readings(frame: pd.DataFrame) -> pd.DataFrame:
    """Mean counts per series, position and set angle (DIGEST §2: each point is averaged).

    Returns columns series, position, angle_deg, counts_mean, counts_sd, n, first_row, last_row.

    Parameters
    ----------
    frame : pandas.DataFrame
        Validated tilt-table data (`navloop.calibration.formats.validate_tilt_table`).

    Returns
    -------
    pandas.DataFrame
        One row per point.
    """
    grouped = frame.groupby(["series", "position", "angle_deg"], sort=False)
    out = grouped.agg(counts_mean=("counts", "mean"), counts_sd=("counts", "std"),
                      n=("counts", "size"), first_row=("row", "min"), last_row=("row", "max"))
    return out.reset_index()


def set_axis_tilt_rad(position: np.ndarray, angle_deg: np.ndarray) -> np.ndarray:
    """alpha*, the set tilt of the sensitive axis to the horizon, from position and table angle.

    Parameters
    ----------
    position : numpy.ndarray
        "horizontal", "vertical", "up" or "down" per point.
    angle_deg : numpy.ndarray
        Set table angle per point, deg.

    Returns
    -------
    numpy.ndarray
        alpha*, rad.
    """
    position = np.asarray(position)
    a = np.radians(np.asarray(angle_deg, dtype=float))
    return np.select([position == "horizontal", position == "vertical", position == "up",
                      position == "down"],
                     [a, np.pi / 2 - a, np.full_like(a, np.pi / 2), np.full_like(a, -np.pi / 2)])


def k_from_up_down(n_up: float, n_down: float, g_m_s2: float) -> float:
    """Seed step 2: k_H = 2 g / (N_up - N_down), m/s^2 per count.

    Parameters
    ----------
    n_up, n_down : float
        Mean counts with the axis up and down.
    g_m_s2 : float
        Gravity, m/s^2.

    Returns
    -------
    float
        k_H, m/s^2 per count.
    """
    return 2.0 * g_m_s2 / (n_up - n_down)


@dataclass
class SeriesFit:
    """One tilt-table series fitted by seed eq. (2) (`fit_series`).

    Attributes
    ----------
    series : str
        The series' name.
    k_updown_m_s2_per_count : float
        k_H from the up/down readings (seed step 2), m/s^2 per count.
    reference_scale_m_s2_per_count : float
        The scale the scale-factor error is relative to (nominal if given, else k_H).
    estimate, se : dict of str to float
        `PARAMETERS` -> estimate and standard error (SI; scale factor relative).
    dof : int
        Degrees of freedom of the fit.
    eq3_estimate : dict of str to float
        The seed's linear eq. (3) solution, same names.
    points : pandas.DataFrame
        The averaged points with alpha, the model and the residuals.
    residual_sd_m_s2 : float
        Residual SD, m/s^2.
    stabilisation : pandas.DataFrame
        The estimates as tilt points accumulate (seed step 5).
    stable : bool
        Whether they settled.
    """
    series: str
    k_updown_m_s2_per_count: float
    reference_scale_m_s2_per_count: float
    estimate: dict                      # PARAMETERS -> value
    se: dict                            # PARAMETERS -> standard error
    dof: int
    eq3_estimate: dict                  # the seed's linear eq. (3) solution, same names
    points: pd.DataFrame                # averaged points with alpha, model and residuals
    residual_sd_m_s2: float
    stabilisation: pd.DataFrame         # estimates as tilt points accumulate
    stable: bool

    def interval(self, name: str, confidence: float = 0.95) -> tuple[float, float]:
        """The t interval of one estimate.

        Parameters
        ----------
        name : str
            One of `PARAMETERS`.
        confidence : float
            Level.

        Returns
        -------
        (float, float)
            Lower and upper bound, the estimate's unit.
        """
        q = stats.t.ppf(0.5 + confidence / 2.0, self.dof)
        return self.estimate[name] - q * self.se[name], self.estimate[name] + q * self.se[name]


def _solve(alpha, m, w, g, k_ref, fit_angle, x0):
    """Gauss-Newton for r = m k_ref (1 + s) - g sin(alpha + da) - d_a; x = (d_a, da, s)."""
    x = np.array(x0, dtype=float)
    if not fit_angle:
        x[1] = 0.0
    cols = [0, 1, 2] if fit_angle else [0, 2]
    for _ in range(50):
        d_a, da, s = x
        r = m * k_ref * (1.0 + s) - g * np.sin(alpha + da) - d_a
        jac = np.column_stack([-np.ones_like(m), -g * np.cos(alpha + da), m * k_ref])[:, cols]
        step, *_ = np.linalg.lstsq(jac * w[:, None], -r * w, rcond=None)
        x[cols] += step
        if np.max(np.abs(step)) < 1e-13:
            break
    d_a, da, s = x
    r = m * k_ref * (1.0 + s) - g * np.sin(alpha + da) - d_a
    jac = np.column_stack([-np.ones_like(m), -g * np.cos(alpha + da), m * k_ref])[:, cols]
    dof = len(m) - len(cols)
    rss = float(np.sum((r * w) ** 2))
    sigma2 = rss / dof if dof > 0 else float("nan")
    cov_small = sigma2 * np.linalg.inv((jac * w[:, None]).T @ (jac * w[:, None]))
    cov = np.zeros((3, 3))
    cov[np.ix_(cols, cols)] = cov_small
    return x, cov, r, dof, math.sqrt(sigma2) if dof > 0 else float("nan")


def eq3_solution(alpha, m, g, k_h):
    """The seed's linear LSQ of eq. (3): y = m k_H - g sin alpha = d_a + g cos alpha d_alpha
    - g sin alpha (d_k/k_H).  Returns (d_a, d_alpha_rad, d_k/k_H).

    Parameters
    ----------
    alpha : numpy.ndarray
        Set tilt per point, rad.
    m : numpy.ndarray
        Mean counts per point.
    g : float
        Gravity, m/s^2.
    k_h : float
        Scale from the up/down readings, m/s^2 per count.

    Returns
    -------
    numpy.ndarray
        (d_a in m/s^2, d_alpha in rad, d_k/k_H).
    """
    y = m * k_h - g * np.sin(alpha)
    design = np.column_stack([np.ones_like(alpha), g * np.cos(alpha), -g * np.sin(alpha)])
    x, *_ = np.linalg.lstsq(design, y, rcond=None)
    return x


def fit_series(points: pd.DataFrame, g_m_s2: float, k_nominal_m_s2_per_count: float | None = None,
               fit_angle_error: bool = True, name: str = "tilt table") -> SeriesFit:
    """Fit one series' averaged points (output of :func:`average_readings`, one series).

    Parameters
    ----------
    points : pandas.DataFrame
        One series' averaged points.
    g_m_s2 : float
        Gravity, m/s^2.
    k_nominal_m_s2_per_count : float, optional
        Nominal scale (the scale-factor error is relative to it; default k_H).
    fit_angle_error : bool
        Fit the table-angle error (else fixed at 0).
    name : str
        The data's name, for error messages.

    Returns
    -------
    SeriesFit
        The series' fit.

    Raises
    ------
    navloop.errors.InputError
        No up or no down readings, up not above down, or too few distinct tilt angles.
    """
    series = str(points["series"].iloc[0])
    pos = points["position"].to_numpy()
    where = f"{name}: rows {int(points['first_row'].min())}-{int(points['last_row'].max())} (series {series})"
    up, down = points[pos == "up"], points[pos == "down"]
    if up.empty or down.empty:
        raise InputError(where, "needs both 'up' and 'down' readings for k_H (seed step 2)")
    n_up = np.average(up["counts_mean"], weights=up["n"]) + 0.5
    n_down = np.average(down["counts_mean"], weights=down["n"]) + 0.5
    if n_up <= n_down:
        raise InputError(where, f"mean 'up' count {n_up:.1f} is not above mean 'down' count {n_down:.1f}")
    k_h = k_from_up_down(n_up, n_down, g_m_s2)
    tilt = points[np.isin(pos, ("horizontal", "vertical"))]
    if len(tilt) < MIN_TILT_POINTS:
        raise InputError(where, f"only {len(tilt)} distinct tilt angle(s) in the horizontal/vertical "
                                f"positions; the 3 unknowns of eq. (3) and a residual need at least "
                                f"{MIN_TILT_POINTS}")
    alpha = set_axis_tilt_rad(pos, points["angle_deg"].to_numpy())
    m = points["counts_mean"].to_numpy() + 0.5
    w = np.sqrt(points["n"].to_numpy() / points["n"].max())
    k_ref = k_h if k_nominal_m_s2_per_count is None else float(k_nominal_m_s2_per_count)

    is_tilt = np.isin(pos, ("horizontal", "vertical"))
    lin = eq3_solution(alpha[is_tilt], m[is_tilt], g_m_s2, k_h)
    s_lin = k_h * (1.0 + lin[2]) / k_ref - 1.0
    x, cov, r, dof, sd = _solve(alpha, m, w, g_m_s2, k_ref, fit_angle_error, (lin[0], lin[1], s_lin))

    est = {"zero_offset_m_s2": x[0], "table_angle_error_deg": math.degrees(x[1]),
           "scale_factor_error_rel": x[2]}
    se = {"zero_offset_m_s2": math.sqrt(cov[0, 0]), "table_angle_error_deg": math.degrees(math.sqrt(cov[1, 1])),
          "scale_factor_error_rel": math.sqrt(cov[2, 2])}
    eq3 = {"zero_offset_m_s2": lin[0], "table_angle_error_deg": math.degrees(lin[1]),
           "scale_factor_error_rel": s_lin}

    out = points.copy()
    out["alpha_deg"] = np.degrees(alpha)
    out["measured_m_s2"] = m * k_ref * (1.0 + x[2])
    out["model_m_s2"] = g_m_s2 * np.sin(alpha + x[1]) + x[0]
    out["residual_m_s2"] = out["measured_m_s2"] - out["model_m_s2"]
    out["residual_counts"] = out["residual_m_s2"] / (k_ref * (1.0 + x[2]))

    # stabilisation (DIGEST §2 processing step 2): refit as tilt points accumulate in the order
    # they were recorded; the estimates must settle within their final standard errors
    order = np.argsort(points["first_row"].to_numpy(), kind="stable")
    ud = np.flatnonzero(~is_tilt)
    tilt_order = [i for i in order if is_tilt[i]]
    rows = []
    for k in range(MIN_TILT_POINTS, len(tilt_order) + 1):
        idx = np.concatenate([ud, tilt_order[:k]]).astype(int)
        xk, *_ = _solve(alpha[idx], m[idx], w[idx], g_m_s2, k_ref, fit_angle_error, x)
        rows.append({"tilt_points": k, "zero_offset_m_s2": xk[0],
                     "table_angle_error_deg": math.degrees(xk[1]), "scale_factor_error_rel": xk[2]})
    stab = pd.DataFrame(rows)
    tail = stab[stab["tilt_points"] >= 0.75 * len(tilt_order)]
    stable = bool(all((np.abs(tail[p] - est[p]) <= 2.0 * se[p] + 1e-15).all()
                      for p in PARAMETERS if fit_angle_error or p != "table_angle_error_deg"))
    return SeriesFit(series, k_h, k_ref, est, se, dof, eq3, out, sd, stab, stable)


@dataclass
class TiltTableResult:
    """A tilt-table calibration (`calibrate_tilt_table`).

    Attributes
    ----------
    g_m_s2 : float
        Gravity used, m/s^2.
    k_nominal_m_s2_per_count : float or None
        Nominal scale given by the user.
    confidence : float
        Interval level.
    fits : list of SeriesFit
        One per series.
    summary : pandas.DataFrame
        Per parameter: mean, sd, ci_lo, ci_hi (over series), int_lo, int_hi (intersection),
        n_series.
    fit_angle_error : bool
        Whether the table-angle error was fitted.
    notes : list of str
        What the processing noticed.
    """
    g_m_s2: float
    k_nominal_m_s2_per_count: float | None
    confidence: float
    fits: list
    summary: pd.DataFrame          # per parameter: mean, sd, ci_lo, ci_hi, int_lo, int_hi, n_series
    fit_angle_error: bool = True
    notes: list = field(default_factory=list)

    def parameters(self) -> dict:
        """``{NAME: {"estimate", "ci95", "unit"}}`` with the interval over series (step 4).

        Returns
        -------
        dict
            As above (SI; the scale factor relative).
        """
        out = {}
        for p in PARAMETERS:
            row = self.summary.loc[p]
            out[p] = {"estimate": float(row["mean"]), "ci95": [float(row["ci_lo"]), float(row["ci_hi"])],
                      "unit": UNITS[p]}
        return out

    def table1(self) -> str:
        """The seed's Table 1 layout: one row per series, then mean, SD, intervals.

        Returns
        -------
        str
            A text table.
        """
        def fmt(p, v):
            return f"{v * 100:.4f}" if p == "scale_factor_error_rel" else f"{v:.5f}"
        head = ["", "zero offset, m/s2", "table angle error, deg", "scale-factor error, %"]
        lines = [head]
        for f in self.fits:
            lines.append([f"series {f.series}"] + [f"{fmt(p, f.estimate[p])} +- {fmt(p, f.se[p])}"
                                                   for p in PARAMETERS])
        s = self.summary
        lines.append(["mean over series"] + [fmt(p, s.loc[p, "mean"]) for p in PARAMETERS])
        lines.append(["SD over series"] + [fmt(p, s.loc[p, "sd"]) for p in PARAMETERS])
        pct = f"{self.confidence * 100:g} %"
        lines.append([f"{pct} CI over series"] + [f"[{fmt(p, s.loc[p, 'ci_lo'])}, {fmt(p, s.loc[p, 'ci_hi'])}]"
                                                  for p in PARAMETERS])
        lines.append(["intersection of series CIs"] + [
            "empty" if s.loc[p, "int_lo"] > s.loc[p, "int_hi"]
            else f"[{fmt(p, s.loc[p, 'int_lo'])}, {fmt(p, s.loc[p, 'int_hi'])}]" for p in PARAMETERS])
        widths = [max(len(r[i]) for r in lines) for i in range(4)]
        text = ["Table 1 layout: accelerometer error parameters by seed eq. (2)"]
        text += ["  ".join(c.ljust(wd) for c, wd in zip(r, widths)).rstrip() for r in lines]
        return "\n".join(text)


def calibrate_tilt_table(frame: pd.DataFrame, g_m_s2: float = STANDARD_GRAVITY_M_S2,
                         k_nominal_m_s2_per_count: float | None = None, confidence: float = 0.95,
                         fit_angle_error: bool = True, name: str = "tilt table") -> TiltTableResult:
    """DIGEST §2 processing steps 1-5 on a validated tilt-table frame (see :mod:`formats`).

    ``fit_angle_error=False`` fixes d_alpha = 0 (to show what ignoring the table error does).

    Parameters
    ----------
    frame : pandas.DataFrame
        Validated tilt-table data.
    g_m_s2 : float
        Gravity at the table, m/s^2.
    k_nominal_m_s2_per_count : float, optional
        Nominal scale, m/s^2 per count.
    confidence : float
        Interval level.
    fit_angle_error : bool
        Fit the table-angle error.
    name : str
        The data's name, for error messages.

    Returns
    -------
    TiltTableResult
        Per-series fits and the summary over series.

    Raises
    ------
    navloop.errors.InputError
        Fewer than two series (no interval over series), or a series that cannot be fitted.
    """
    points = average_readings(frame)
    fits = [fit_series(group, g_m_s2, k_nominal_m_s2_per_count, fit_angle_error, name)
            for _, group in points.groupby("series", sort=False)]
    if len(fits) < 2:
        raise InputError(rows_where(name, np.arange(len(frame))),
                         f"only {len(fits)} series; the interval over series (DIGEST §2 step 4) "
                         "needs at least 2")
    n = len(fits)
    q = stats.t.ppf(0.5 + confidence / 2.0, n - 1)
    rows = {}
    for p in PARAMETERS:
        values = np.array([f.estimate[p] for f in fits])
        mean, sd = float(values.mean()), float(values.std(ddof=1))
        intervals = np.array([f.interval(p, confidence) for f in fits])
        rows[p] = {"mean": mean, "sd": sd, "ci_lo": mean - q * sd / math.sqrt(n),
                   "ci_hi": mean + q * sd / math.sqrt(n), "int_lo": intervals[:, 0].max(),
                   "int_hi": intervals[:, 1].min(), "n_series": n}
    summary = pd.DataFrame(rows).T
    notes = []
    if k_nominal_m_s2_per_count is None:
        notes.append("scale-factor error is relative to each series' up/down k_H (seed step 2); "
                     "give the nominal scale for the error a Compensator needs")
    unstable = [f.series for f in fits if not f.stable]
    if unstable:
        notes.append(f"estimates did not settle within 2 SE over the last quarter of tilt points in "
                     f"series {', '.join(unstable)}")
    empty = [p for p in PARAMETERS if rows[p]["int_lo"] > rows[p]["int_hi"]]
    if empty:
        notes.append(f"per-series intervals do not intersect for {', '.join(empty)} "
                     "(series disagree beyond their own noise)")
    return TiltTableResult(g_m_s2, k_nominal_m_s2_per_count, confidence, fits, summary,
                           fit_angle_error, notes)
