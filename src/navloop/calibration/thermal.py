"""Fibre-optic-gyro drift versus temperature from a thermal-chamber run (seed DIGEST §3, eqs. (4)-(9)).

Drift model, seed eq. (4), in tau = 0.1 (T - T0) and dtau = 100 dT/dt (T0 = 20 degC, T in degC,
dT/dt in degC/s):

    Omega = K00 + K10 tau + K20 tau^2 + K30 tau^3 + K01 dtau + K02 dtau^2 + K03 dtau^3
            + K11 tau dtau + K21 tau^2 dtau + K31 tau^3 dtau

and its subsets (5)-(9).  K are in deg/h; K00 is the output at tau = dtau = 0, Earth rate
included (the seed's Table 2 convention; eq. (10) subtracts Omega_ref when compensating).

Processing (DIGEST §3): 60-s averaging; the temperature rate over each window; rejection of
anomalous samples and windows; least squares.

* Window-mean temperature rate: the mean of dT/dt over a window is exactly
  (T(end) - T(start)) / window; each boundary temperature is the mean of the readings within
  +-``edge_s`` (default 5 s) of the boundary.  A trade-off found on the virtual lab: a wide
  edge averages the reading's quantisation steps (0.0625 degC) but smears the kink of the
  sensor temperature where the chamber steps (error ~ rate jump x edge / 4; +-30 s biased
  K01 by +0.007 deg/h), a narrow one keeps the kink but not the steps (+-5 s: K01 biased
  by about -0.006 deg/h, a third of its SE, with the 0.0625-degC reading).
* Anomalies: samples further than 8 robust SDs (1.4826 MAD, or the SD when the output is so
  coarsely quantised that the MAD is zero) from their window's median; windows with fewer
  than half the expected samples; windows whose residual from the full model (4) is beyond
  5 robust SDs.  The same windows are used for every candidate model.
* Confidence intervals: the 60-s residuals are autocorrelated (bias instability: a
  Gauss-Markov bias of correlation time comparable to the window), so ordinary least-squares
  intervals are too narrow.  ``ci="arma"`` (default) fits the regression with ARMA(1,1)
  errors by maximum likelihood (statsmodels SARIMAX) -- the 60-s average of a first-order
  Gauss-Markov process plus white noise is exactly ARMA(1,1) -- and takes the intervals from
  the observed information.  ``ci="hac"`` gives OLS estimates with Newey-West (HAC)
  intervals, ``ci="ols"`` the naive ones (for comparison).
* Model selection over (4)-(9): fit statistics (residual SD, adjusted R^2, the smallest |t|),
  estimate stability (largest shift of a coefficient between the first-half and the full fit,
  in full-fit SEs), AIC and BIC from the ARMA-error likelihood (the OLS likelihood would
  count autocorrelated windows as independent and favour too many terms), and the RMS error
  on held-out contiguous blocks (4-fold, fitted by OLS on the other blocks).  The pick is the
  smallest BIC.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import stats

from navloop.calibration.formats import THERMAL_OPTIONAL_COLUMNS, rows_where
from navloop.calibration.regression import arma_regression, ols
from navloop.errors import InputError
from navloop_models.sensor_parameters import TERM_NAMES  # seed eq. (4): K_ij multiplies tau^i dtau^j

__all__ = ["average_windows", "calibrate_thermal", "calibrate_thermal_units", "design_matrix", "estimate_shift_se",
           "fit_model", "held_out_rms", "model_name", "model_statistics",
           "OPTIONAL_COLUMNS", "parse_model", "REFERENCE_TEMPERATURE_C", "reject_window_outliers", "SEED_MODELS",
           "selection_from_statistics", "selection_table", "term_label", "TERM_POWERS", "ThermalFit", "ThermalResult", "ThermalUnitsResult",
           "WINDOW_S"]

TERM_POWERS = {name: (int(name[1]), int(name[2])) for name in TERM_NAMES}
SEED_MODELS = {
    4: TERM_NAMES,
    5: ("K00", "K10", "K20", "K30", "K11", "K21", "K31"),
    6: ("K00", "K10", "K20", "K30", "K01", "K02", "K03"),
    7: ("K00", "K01", "K02", "K03", "K11", "K21", "K31"),
    8: ("K00", "K10", "K01", "K11"),
    9: ("K00", "K10", "K01"),
}
REFERENCE_TEMPERATURE_C = 20.0
WINDOW_S = 60.0
#: optional columns of the chamber data (docs/calibration.md)
#: the optional columns of a chamber record (formats.THERMAL_OPTIONAL_COLUMNS): averaged per window
OPTIONAL_COLUMNS = THERMAL_OPTIONAL_COLUMNS


def term_label(name: str) -> str:
    """``"tau^2*dtau"`` style label of coefficient ``name``.

    Parameters
    ----------
    name : str
        A coefficient of `TERM_NAMES` (``K21``).

    Returns
    -------
    str
        Its label; ``"1"`` for K00.
    """
    i, j = TERM_POWERS[name]
    parts = ([("tau" if i == 1 else f"tau^{i}")] if i else []) + ([("dtau" if j == 1 else f"dtau^{j}")] if j else [])
    return "*".join(parts) or "1"


def parse_model(spec) -> tuple[str, ...]:
    """Terms of a seed model number (``8``, ``"(8)"``) or a term list ``"1 + tau + dtau + tau*dtau"``.

    Factors: ``1``, ``tau``, ``dtau`` with powers ``^n`` or ``**n`` (tau up to 3, dtau up to 3;
    products only as in eq. (4)).

    Parameters
    ----------
    spec : int or str
        The model.

    Returns
    -------
    tuple of str
        Its coefficients, in `TERM_NAMES` order.

    Raises
    ------
    navloop.errors.InputError
        No such seed model, an empty or unknown term, or a term given twice (``--model``).
    """
    text = str(spec).strip()
    num = text.strip("()")
    if num.isdigit():
        if int(num) not in SEED_MODELS:
            raise InputError("--model", f"no seed model ({num}); choose 4-9 or a term list like "
                                        "'1 + tau + dtau + tau*dtau'")
        return SEED_MODELS[int(num)]
    terms = []
    for raw in text.split("+"):
        term = raw.strip().replace("**", "^").replace(" ", "")
        if not term:
            raise InputError("--model", f"empty term in '{text}'")
        i = j = 0
        for factor in term.split("*"):
            m = re.fullmatch(r"(1|tau|dtau)(?:\^(\d))?", factor)
            if not m:
                raise InputError("--model", f"cannot read term '{raw.strip()}'; factors are 1, tau, dtau, "
                                            "with powers like tau^2")
            power = int(m.group(2) or 1)
            if m.group(1) == "tau":
                i += power
            elif m.group(1) == "dtau":
                j += power
        name = f"K{i}{j}"
        if name not in TERM_POWERS:
            raise InputError("--model", f"term '{raw.strip()}' is not in seed eq. (4) "
                                        f"(terms: {', '.join(term_label(n) for n in TERM_NAMES)})")
        if name in terms:
            raise InputError("--model", f"term '{raw.strip()}' appears twice")
        terms.append(name)
    return tuple(n for n in TERM_NAMES if n in terms)


def model_name(terms) -> str:
    """The seed's number of a model, ``"(8)"``, else its terms joined by " + ".

    Parameters
    ----------
    terms : sequence of str
        Coefficient names (`TERM_NAMES`).

    Returns
    -------
    str
        The name.
    """
    for number, model_terms in SEED_MODELS.items():
        if tuple(terms) == model_terms:
            return f"({number})"
    return " + ".join(term_label(t) for t in terms)


def design_matrix(tau: np.ndarray, dtau: np.ndarray, terms) -> np.ndarray:
    """Regressors of seed eq. (4): tau^i dtau^j for each term (tau, dtau normalised).

    Parameters
    ----------
    tau : numpy.ndarray
        Normalised temperature per window.
    dtau : numpy.ndarray
        Normalised temperature rate per window.
    terms : sequence of str
        Coefficient names (`TERM_NAMES`).

    Returns
    -------
    numpy.ndarray
        (N, len(terms)).
    """
    return np.column_stack([tau ** TERM_POWERS[t][0] * dtau ** TERM_POWERS[t][1] for t in terms])


# -- preprocessing ----------------------------------------------------------------------------

def average_windows(frame: pd.DataFrame, window_s: float = WINDOW_S, edge_s: float | None = None,
                    sample_z: float = 8.0, name: str = "thermal data") -> pd.DataFrame:
    """60-s windows of a validated thermal frame: ``t_s`` (window centre), ``temperature_C``,
    ``rate_C_s`` (window-mean dT/dt), ``rate_deg_h`` (mean output after sample rejection),
    ``n``, ``n_rejected``, ``first_row``, ``last_row``, ``tau``, ``dtau``, ``ok``.

    Parameters
    ----------
    frame : pandas.DataFrame
        Validated thermal data (`navloop.calibration.formats.validate_thermal`).
    window_s : float
        Window length, s.
    edge_s : float, optional
        Data left out at each window edge, s.
    sample_z : float
        Samples further than this many robust SDs from their window's median are rejected.
    name : str
        The data's name, for error messages.

    Returns
    -------
    pandas.DataFrame
        One row per window, the columns above.

    Raises
    ------
    navloop.errors.InputError
        The data span less than one window.
    """
    t = frame["time_s"].to_numpy(dtype=float)
    temp = frame["temperature_C"].to_numpy(dtype=float)
    rate = frame["rate_deg_h"].to_numpy(dtype=float)
    span = t[-1] - t[0]
    n_win = int(math.floor((span + 1e-9) / window_s))
    if n_win < 1:
        raise InputError(rows_where(name, np.arange(len(t))),
                         f"data span {span:g} s is shorter than one {window_s:g}-s averaging window")
    edges = t[0] + window_s * np.arange(n_win + 1)
    win = np.floor((t - t[0]) / window_s).astype(np.int64)
    inside = win < n_win
    win, rate_in = win[inside], rate[inside]
    counts = np.bincount(win, minlength=n_win)

    # sample-level anomalies: distance from the window median in robust SDs
    s = pd.Series(rate_in)
    g = s.groupby(win)
    med = g.transform("median").to_numpy()
    mad = (s - med).abs().groupby(win).transform("median").to_numpy() * 1.4826
    sd = g.transform("std").fillna(0.0).to_numpy()
    scale = np.where(mad > 0, mad, sd)
    bad = (np.abs(rate_in - med) > sample_z * scale) & (scale > 0)
    good = ~bad
    sums = np.bincount(win[good], weights=rate_in[good], minlength=n_win)
    n_good = np.bincount(win[good], minlength=n_win)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate_mean = sums / n_good
        temp_mean = np.bincount(win, weights=temp[inside], minlength=n_win) / counts

    # boundary temperatures: mean of the readings within +-edge_s (at least the nearest sample)
    dt_med = float(np.median(np.diff(t))) if len(t) > 1 else window_s
    h = max(5.0 if edge_s is None else edge_s, 0.51 * dt_med)
    cs = np.concatenate([[0.0], np.cumsum(temp)])
    lo = np.searchsorted(t, edges - h, side="left")
    hi = np.searchsorted(t, edges + h, side="right")
    nearest = np.clip(np.searchsorted(t, edges), 0, len(t) - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        edge_temp = np.where(hi > lo, (cs[hi] - cs[lo]) / np.maximum(hi - lo, 1), temp[nearest])
    rate_c_s = np.diff(edge_temp) / window_s

    expected = window_s / dt_med if dt_med > 0 else 1.0
    first = np.searchsorted(t, edges[:-1])
    last = np.searchsorted(t, edges[1:]) - 1
    out = pd.DataFrame({
        "t_s": 0.5 * (edges[:-1] + edges[1:]), "temperature_C": temp_mean, "rate_C_s": rate_c_s,
        "rate_deg_h": rate_mean, "n": counts, "n_rejected": counts - n_good,
        "first_row": first + 2, "last_row": last + 2,
    })
    # optional columns (DIGEST §3 data may carry the field and the heading): window means
    for col in OPTIONAL_COLUMNS:
        if col in frame.columns:
            v = frame[col].to_numpy(dtype=float)[inside]
            if col == "heading_deg":
                for part, fn in (("heading_sin", np.sin), ("heading_cos", np.cos)):
                    with np.errstate(invalid="ignore", divide="ignore"):
                        out[part] = np.bincount(win, weights=fn(np.radians(v)), minlength=n_win) / counts
            else:
                with np.errstate(invalid="ignore", divide="ignore"):
                    out[col] = np.bincount(win, weights=v, minlength=n_win) / counts
    out["tau"] = 0.1 * (out["temperature_C"] - REFERENCE_TEMPERATURE_C)
    out["dtau"] = 100.0 * out["rate_C_s"]
    out["ok"] = (n_good >= 0.5 * min(expected, counts.max())) & np.isfinite(rate_mean) & (n_good > 0)
    out["rejected_why"] = np.where(out["ok"], "", "too few samples")
    return out


def reject_window_outliers(windows: pd.DataFrame, z: float = 5.0) -> pd.DataFrame:
    """Mark windows whose residual from an OLS fit of the full model (4) exceeds z robust SDs.

    Parameters
    ----------
    windows : pandas.DataFrame
        Window table (`average_windows`, `reject_window_outliers`).
    z : float
        Threshold, robust SDs.

    Returns
    -------
    pandas.DataFrame
        A copy with ``ok`` false for the rejected windows.
    """
    w = windows.copy()
    ok = w["ok"].to_numpy().copy()
    if ok.sum() <= len(TERM_NAMES) + 2:
        return w
    x = design_matrix(w["tau"].to_numpy()[ok], w["dtau"].to_numpy()[ok], TERM_NAMES)
    y = w["rate_deg_h"].to_numpy()[ok]
    beta, *_ = np.linalg.lstsq(x, y, rcond=None)
    r = y - x @ beta
    scale = 1.4826 * np.median(np.abs(r - np.median(r)))
    if scale > 0:
        out = np.abs(r - np.median(r)) > z * scale
        idx = np.flatnonzero(ok)[out]
        w.loc[w.index[idx], "ok"] = False
        w.loc[w.index[idx], "rejected_why"] = "residual outlier"
    return w


# -- fitting ---------------------------------------------------------------------------------

@dataclass
class ThermalFit:
    """A drift model of seed eq. (4) fitted to one unit's windows (`fit_model`).

    Attributes
    ----------
    terms : tuple of str
        The model's coefficients.
    ci_method : str
        "arma", "hac" or "ols".
    confidence : float
        Level of `ci`.
    estimate, se : dict of str to float
        Coefficient and standard error per term, deg/h.
    ci : dict of str to (float, float)
        Interval per term, deg/h.
    residuals, fitted : numpy.ndarray
        Per used window, deg/h.
    n : int
        Windows used.
    llf, aic, bic : float
        Log-likelihood and information criteria.
    error_model : dict
        The ARMA error parameters (ci "arma").
    """
    terms: tuple
    ci_method: str
    confidence: float
    estimate: dict            # deg/h
    se: dict
    ci: dict                  # name -> (lo, hi)
    residuals: np.ndarray     # deg/h, per used window
    fitted: np.ndarray
    n: int
    llf: float
    aic: float
    bic: float
    error_model: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The model's name (`model_name`)."""
        return model_name(self.terms)


def fit_model(windows: pd.DataFrame, terms, ci: str = "arma", confidence: float = 0.95,
              hac_lags: int | None = None) -> ThermalFit:
    """Least squares of a drift model on the usable 60-s windows, with intervals per ``ci``.

    Parameters
    ----------
    windows : pandas.DataFrame
        Window table (`average_windows`, `reject_window_outliers`).
    terms : sequence of str
        The model's coefficients (`parse_model`).
    ci : {"arma", "hac", "ols"}
        Intervals from a regression with ARMA(1,1) errors, Newey-West (HAC), or plain OLS.
    confidence : float
        Interval level.
    hac_lags : int, optional
        Lags of the HAC estimate (default: statsmodels').

    Returns
    -------
    ThermalFit
        Estimates, intervals and fit statistics, deg/h.

    Raises
    ------
    navloop.errors.InputError
        An unknown `ci`.
    """
    w = windows[windows["ok"]]
    terms = tuple(terms)
    x = design_matrix(w["tau"].to_numpy(), w["dtau"].to_numpy(), terms)
    y = w["rate_deg_h"].to_numpy()
    n, k = x.shape
    q = stats.norm.ppf(0.5 + confidence / 2.0)
    err: dict = {}
    if ci == "arma":
        beta, cov, llf, err = arma_regression(y, x)
        n_par = k + 3
    elif ci in ("hac", "ols"):
        import statsmodels.api as sm
        if ci == "hac":
            lags = hac_lags if hac_lags is not None else int(math.floor(4 * (n / 100.0) ** (2.0 / 9.0)))
            res = sm.OLS(y, x).fit(cov_type="HAC", cov_kwds={"maxlags": lags, "use_correction": True})
            err = {"hac_lags": lags}
        else:
            res = sm.OLS(y, x).fit()
            q = stats.t.ppf(0.5 + confidence / 2.0, n - k)
        beta, cov, llf = np.asarray(res.params), np.asarray(res.cov_params()), float(res.llf)
        n_par = k + 1
    else:
        raise InputError("--ci", f"unknown interval method '{ci}' (arma, hac or ols)")
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    fitted = x @ beta
    return ThermalFit(terms, ci, confidence,
                      {t: float(b) for t, b in zip(terms, beta)}, {t: float(s) for t, s in zip(terms, se)},
                      {t: (float(b - q * s), float(b + q * s)) for t, b, s in zip(terms, beta, se)},
                      y - fitted, fitted, n, llf, -2 * llf + 2 * n_par, -2 * llf + math.log(n) * n_par, err)


def held_out_rms(windows: pd.DataFrame, terms, folds: int = 4) -> float:
    """RMS prediction error on contiguous held-out blocks, fitted by OLS on the others (deg/h).

    Parameters
    ----------
    windows : pandas.DataFrame
        Window table (`average_windows`, `reject_window_outliers`).
    terms : sequence of str
        The model's coefficients.
    folds : int
        Contiguous blocks.

    Returns
    -------
    float
        deg/h.
    """
    w = windows[windows["ok"]]
    x = design_matrix(w["tau"].to_numpy(), w["dtau"].to_numpy(), terms)
    y = w["rate_deg_h"].to_numpy()
    blocks = np.array_split(np.arange(len(y)), folds)
    sq = []
    for b in blocks:
        train = np.setdiff1d(np.arange(len(y)), b)
        beta = ols(x[train], y[train])
        sq.append((y[b] - x[b] @ beta) ** 2)
    return float(math.sqrt(np.mean(np.concatenate(sq))))


def estimate_shift_se(windows: pd.DataFrame, fit: ThermalFit) -> float:
    """Stability: largest |coefficient(first half) - coefficient(all)| in units of its SE.

    Parameters
    ----------
    windows : pandas.DataFrame
        Window table (`average_windows`, `reject_window_outliers`).
    fit : ThermalFit
        The fit on all of them.

    Returns
    -------
    float
        The shift, SEs (inf if an SE is 0 or the half cannot be fitted).
    """
    w = windows[windows["ok"]]
    half = w.iloc[: len(w) // 2]
    x = design_matrix(half["tau"].to_numpy(), half["dtau"].to_numpy(), fit.terms)
    if np.linalg.matrix_rank(x) < x.shape[1]:
        return float("inf")
    beta = ols(x, half["rate_deg_h"].to_numpy())
    return float(max(abs(b - fit.estimate[t]) / fit.se[t] if fit.se[t] > 0 else float("inf")
                     for t, b in zip(fit.terms, beta)))


def model_statistics(windows: pd.DataFrame, number: int, ci: str = "arma", fit: ThermalFit | None = None) -> dict:
    """The selection statistics of one seed model on one unit's windows (a row of
    `selection_table` before the units are pooled).

    Parameters
    ----------
    windows : pandas.DataFrame
        One unit's window table.
    number : int
        Seed model (4)-(9).
    ci : str
        Interval method of the fit (`fit_model`).
    fit : ThermalFit, optional
        A fit of this model on these windows with this `ci` already made (`calibrate_thermal`
        fits the requested model before the selection): used instead of fitting again.  Only
        the estimates, standard errors, residuals and likelihood are used, which do not
        depend on the fit's confidence level.

    Returns
    -------
    dict
        terms, n, rss, adj_r2, t (|t| per term), shift_se, aic, bic, held_out_rms_deg_h.
    """
    terms = SEED_MODELS[number]
    if not (fit is not None and tuple(fit.terms) == tuple(terms) and fit.ci_method == ci):
        fit = fit_model(windows, terms, ci=ci)
    y = windows.loc[windows["ok"], "rate_deg_h"].to_numpy()
    r = fit.residuals
    k = len(terms)
    r2 = 1.0 - np.sum(r ** 2) / np.sum((y - y.mean()) ** 2)
    t = {name: abs(fit.estimate[name]) / fit.se[name] if fit.se[name] > 0 else float("inf") for name in terms}
    return {"terms": k, "n": fit.n, "rss": float(np.sum(r ** 2)), "adj_r2": float(1.0 - (1.0 - r2) * (fit.n - 1) / (fit.n - k)),
            "t": t, "shift_se": estimate_shift_se(windows, fit), "aic": fit.aic, "bic": fit.bic,
            "held_out_rms_deg_h": held_out_rms(windows, terms)}


def selection_table(windows, ci: str = "arma", models=tuple(SEED_MODELS), progress=None,
                    known_fits=None) -> pd.DataFrame:
    """One row per seed model (4)-(9): fit statistics, stability, AIC/BIC, held-out error.

    ``windows`` is one unit's window table, or a list of them: several units of one gyro type
    calibrated with a shared model *structure* and their own coefficients -- the way the seed
    chose model (8) for the OIUS 501 from four units (Table 2).  For several units the
    likelihood is the product of the units' likelihoods, so AIC and BIC are sums; residual SD
    and held-out RMS are pooled over all windows; ``min_abs_t`` is, for the weakest term, the
    root-mean-square of its |t| over the units (sqrt of the joint Wald statistic / units);
    ``shift_se`` and ``adj_r2`` are the worst and the mean over the units.  The pick is the
    smallest (summed) BIC.  ``progress(k)``, if given, is called after each unit's fit of a model.

    Parameters
    ----------
    windows : pandas.DataFrame or list of pandas.DataFrame
        One unit's window table, or one per unit.
    ci : str
        Interval method of the fits (`fit_model`).
    models : sequence of int
        Seed model numbers to compare.
    progress : callable, optional
        Called with 1 after each fit.
    known_fits : sequence of ThermalFit or None, optional
        Per unit, a fit already made on its windows (`model_statistics`): the model it is
        of is not fitted again.

    Returns
    -------
    pandas.DataFrame
        Indexed by model name: terms, residual_sd_deg_h, adj_r2, min_abs_t, shift_se, aic, bic,
        held_out_rms_deg_h, selected (one True).
    """
    units = [windows] if isinstance(windows, pd.DataFrame) else list(windows)
    known = list(known_fits) if known_fits is not None else [None] * len(units)
    statistics = {}
    for number in models:
        statistics[number] = []
        for w, fit in zip(units, known):
            statistics[number].append(model_statistics(w, number, ci, fit))
            if progress is not None:
                progress(1)
    return selection_from_statistics(statistics)


def selection_from_statistics(statistics: dict) -> pd.DataFrame:
    """The selection table from per-unit statistics (what `selection_table` pools; see there).

    Parameters
    ----------
    statistics : dict
        Seed model number -> list of `model_statistics`, one per unit (the same units, in the
        same order, for every model).

    Returns
    -------
    pandas.DataFrame
        As `selection_table`.
    """
    rows = []
    for number, per in statistics.items():
        k, n = per[0]["terms"], sum(u["n"] for u in per)
        joint_t = {name: math.sqrt(np.mean([u["t"][name] ** 2 for u in per])) for name in SEED_MODELS[number]}
        rows.append({"model": f"({number})", "terms": k,
                     "residual_sd_deg_h": math.sqrt(sum(u["rss"] for u in per) / (n - k * len(per))),
                     "adj_r2": float(np.mean([u["adj_r2"] for u in per])),
                     "min_abs_t": min(joint_t.values()),
                     "shift_se": max(u["shift_se"] for u in per),
                     "aic": sum(u["aic"] for u in per), "bic": sum(u["bic"] for u in per),
                     "held_out_rms_deg_h": math.sqrt(sum(u["held_out_rms_deg_h"] ** 2 * u["n"] for u in per) / n)})
    table = pd.DataFrame(rows).set_index("model")
    table["selected"] = table["bic"] == table["bic"].min()
    return table


@dataclass
class ThermalResult:
    """One unit's thermal calibration (`calibrate_thermal`).

    Attributes
    ----------
    windows : pandas.DataFrame
        The 60-s window table.
    fit : ThermalFit
        The fit of the requested model.
    selection : pandas.DataFrame or None
        The selection table over (4)-(9) (`selection_table`), if run.
    notes : list of str
        What the processing noticed (rejected windows, weak terms...).
    """
    windows: pd.DataFrame
    fit: ThermalFit
    selection: pd.DataFrame | None
    notes: list

    def parameters(self) -> dict:
        """The fitted coefficients as JSON data.

        Returns
        -------
        dict
            {term: {estimate, ci95, unit}}, deg/h.
        """
        return {t: {"estimate": self.fit.estimate[t], "ci95": list(self.fit.ci[t]), "unit": "deg/h"}
                for t in self.fit.terms}

    def table2(self) -> str:
        """The seed's Table 2 layout (one unit: the coefficients of the chosen model, deg/h).

        Returns
        -------
        str
            A text table.
        """
        head = ["unit"] + list(self.fit.terms)
        est = ["this unit"] + [f"{self.fit.estimate[t]:.4f}" for t in self.fit.terms]
        se = ["SE"] + [f"{self.fit.se[t]:.4f}" for t in self.fit.terms]
        pct = f"{self.fit.confidence * 100:g} % CI"
        ci = [pct] + [f"[{self.fit.ci[t][0]:.4f}, {self.fit.ci[t][1]:.4f}]" for t in self.fit.terms]
        rows = [head, est, se, ci]
        widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
        text = [f"Table 2 layout: coefficients of model {self.fit.name}, deg/h "
                f"(intervals: {self.fit.ci_method}; {self.fit.n} windows of 60 s)"]
        text += ["  ".join(c.ljust(wd) for c, wd in zip(r, widths)).rstrip() for r in rows]
        return "\n".join(text)


def calibrate_thermal(frame: pd.DataFrame, model="8", ci: str = "arma", confidence: float = 0.95,
                      select: bool = True, name: str = "thermal data", window_s: float = WINDOW_S,
                      progress=None) -> ThermalResult:
    """DIGEST §3 processing on a validated thermal frame; ``model`` a seed number or term list.
    ``progress(k)``, if given, is called as work is done: 1 for the fit of ``model``, 1 per
    model of the selection (`thermal_work_units` counts them).

    Parameters
    ----------
    frame : pandas.DataFrame
        Validated thermal data.
    model : int or str
        The model to fit (`parse_model`).
    ci : str
        Interval method (`fit_model`).
    confidence : float
        Interval level.
    select : bool
        Also run the selection over (4)-(9).
    name : str
        The data's name, for error messages.
    window_s : float
        Window length, s.
    progress : callable, optional
        As above.

    Returns
    -------
    ThermalResult
        Windows, fit, selection table and notes.

    Raises
    ------
    navloop.errors.InputError
        Too few usable windows for the model, or temperature and rate that do not vary enough
        to separate its terms.
    """
    terms = parse_model(model)
    windows = reject_window_outliers(average_windows(frame, window_s=window_s, name=name))
    used = int(windows["ok"].sum())
    need = max(len(terms), len(TERM_NAMES) if select else 0) + 5
    if used < need:
        raise InputError(rows_where(name, np.arange(len(frame))),
                         f"only {used} usable {window_s:g}-s windows; model {model_name(terms)}"
                         f"{' and the selection over (4)-(9)' if select else ''} need at least {need}")
    span_tau = windows.loc[windows["ok"], "tau"]
    span_dtau = windows.loc[windows["ok"], "dtau"]
    x = design_matrix(span_tau.to_numpy(), span_dtau.to_numpy(), terms)
    if np.linalg.matrix_rank(x) < len(terms):
        raise InputError(rows_where(name, np.arange(len(frame))),
                         f"temperature and its rate do not vary enough to separate the terms of "
                         f"model {model_name(terms)} (range of T {10 * span_tau.min() + 20:.1f}.."
                         f"{10 * span_tau.max() + 20:.1f} degC, of dT/dt {span_dtau.min() / 100:.2g}.."
                         f"{span_dtau.max() / 100:.2g} degC/s)")
    fit = fit_model(windows, terms, ci=ci, confidence=confidence)
    if progress is not None:
        progress(1)
    table = selection_table(windows, ci=ci, progress=progress, known_fits=[fit]) if select else None
    notes = []
    n_rej = int((~windows["ok"]).sum())
    if n_rej:
        notes.append(f"{n_rej} window(s) rejected as anomalous")
    n_samp = int(windows["n_rejected"].sum())
    if n_samp:
        notes.append(f"{n_samp} anomalous sample(s) rejected")
    return ThermalResult(windows, fit, table, notes)


@dataclass
class ThermalUnitsResult:
    """Several units of one gyro type: each unit's fit of ``model``, one pooled selection table.

    Attributes
    ----------
    units : list of (str, ThermalResult)
        Each unit's name and calibration.
    selection : pandas.DataFrame or None
        The pooled selection table, if run.
    """
    units: list               # of (name, ThermalResult)
    selection: pd.DataFrame | None

    def table2(self) -> str:
        """The seed's Table 2 layout: one row per unit, 'estimate (SE)' in deg/h.

        Returns
        -------
        str
            A text table.
        """
        first = self.units[0][1].fit
        head = ["unit"] + list(first.terms)
        rows = [head] + [[f"{i} {name}"] + [f"{r.fit.estimate[t]:.4f} ({r.fit.se[t]:.4f})" for t in r.fit.terms]
                         for i, (name, r) in enumerate(self.units, 1)]
        widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
        text = [f"Table 2 layout: coefficients of model {first.name} for {len(self.units)} units, deg/h, "
                f"estimate (SE) (intervals: {first.ci_method})"]
        text += ["  ".join(c.ljust(wd) for c, wd in zip(r, widths)).rstrip() for r in rows]
        return "\n".join(text)


def thermal_work_units(units: int, select: bool) -> int:
    """How many `progress` calls `calibrate_thermal(_units)` makes: a fit per unit, plus one per
    seed model and unit for the selection.

    Parameters
    ----------
    units : int
        Units calibrated.
    select : bool
        Whether the selection runs.

    Returns
    -------
    int
        Calls.
    """
    return units * (1 + (len(SEED_MODELS) if select else 0))


def calibrate_thermal_units(frames, model="8", ci: str = "arma", confidence: float = 0.95,
                            select: bool = True, window_s: float = WINDOW_S, progress=None) -> ThermalUnitsResult:
    """DIGEST §3 on several units' runs (``frames``: list of (validated frame, name)).

    Each unit gets its own coefficients; the selection over (4)-(9) is pooled (see
    :func:`selection_table`), the type-level choice the seed made for Table 2.

    Parameters
    ----------
    frames : list of (pandas.DataFrame, str)
        (validated frame, name) per unit.
    model : int or str
        The model fitted per unit.
    ci : str
        Interval method.
    confidence : float
        Interval level.
    select : bool
        Also run the pooled selection.
    window_s : float
        Window length, s.
    progress : callable, optional
        As `calibrate_thermal`.

    Returns
    -------
    ThermalUnitsResult
        Per-unit calibrations and the pooled selection.

    Raises
    ------
    navloop.errors.InputError
        A unit with too few usable windows (for its fit or for the selection).
    """
    units = [(name, calibrate_thermal(frame, model, ci, confidence, select=False, name=name, window_s=window_s,
                                      progress=progress))
             for frame, name in frames]
    if select:
        for name, r in units:
            if int(r.windows["ok"].sum()) < len(TERM_NAMES) + 5:
                raise InputError(name, f"only {int(r.windows['ok'].sum())} usable windows; the selection over "
                                       f"(4)-(9) needs at least {len(TERM_NAMES) + 5}")
    table = (selection_table([r.windows for _, r in units], ci=ci, progress=progress,
                             known_fits=[r.fit for _, r in units]) if select else None)
    return ThermalUnitsResult(units, table)
