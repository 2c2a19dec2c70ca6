"""Terminal-error computations that join the linear pursuit loop (`pursuit_linear`) with
co-simulated runs: the hook that puts co-simulated terminal errors beside the linear prediction
(issue 4, item 4; docs/terminal-error.md).  Returns frames; `terminal_error_plots` draws them.
"""
from __future__ import annotations

import pandas as pd

from navloop.analysis import pursuit_linear as pl

__all__ = ["compare_simulated_with_linear"]


def compare_simulated_with_linear(simulated: pd.DataFrame, *, delta_a_m_s2: float | None = None,
                                  duration_s: float | None = None, f_star_m_s2: float = 0.0,
                                  min_horizon_s: float = 2.0) -> pd.DataFrame:
    """Co-simulated terminal errors with the linear model's predictions beside them.

    `simulated` has one row per run with columns `lead_time_s` (tau, s) and `terminal_error_m`
    (radial terminal error of the co-simulation, m), optionally `maneuver` and `mode` (for
    grouping in the plot) and per-row `duration_s` / `delta_a_m_s2` / `f_star_m_s2`, which
    override the keyword arguments.  Returns a copy with `linear_terminal_error_m` (worst case
    over the sign of f, fixed tau) and `linear_clamped_terminal_error_m` (horizon clamped at T,
    as the guidance does, f with its sign) added.

    Parameters
    ----------
    simulated : pandas.DataFrame
        The co-simulated runs, as above.
    delta_a_m_s2 : float, optional
        INS generalised acceleration error da, m/s^2, where no column gives it.
    duration_s : float, optional
        Time T of the terminal error, s, where no column gives it.
    f_star_m_s2 : float
        Disturbance acceleration, m/s^2, where no column gives it.
    min_horizon_s : float
        The guidance's smallest horizon, s.

    Returns
    -------
    pandas.DataFrame
        `simulated` with the two prediction columns, m.

    Raises
    ------
    ValueError
        A missing column, or da / T neither a column nor an argument.
    """
    missing = {"lead_time_s", "terminal_error_m"} - set(simulated.columns)
    if missing:
        raise ValueError(f"simulated frame lacks column(s) {sorted(missing)}")
    out = simulated.copy()

    def per_row(row, name, default):
        value = row[name] if name in row and pd.notna(row[name]) else default
        if value is None:
            raise ValueError(f"{name} not given as a column or an argument")
        return float(value)

    linear, clamped = [], []
    for _, row in out.iterrows():
        tau = float(row["lead_time_s"])
        T = per_row(row, "duration_s", duration_s)
        da = per_row(row, "delta_a_m_s2", delta_a_m_s2)
        fs = per_row(row, "f_star_m_s2", f_star_m_s2)
        linear.append(float(pl.worst_case_terminal_error_m(tau, T, da, fs)))
        clamped.append(abs(pl.terminal_error_clamped_m(tau, T, da, fs, min_horizon_s)))
    out["linear_terminal_error_m"] = linear
    out["linear_clamped_terminal_error_m"] = clamped
    return out
