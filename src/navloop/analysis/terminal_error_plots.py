"""Plots of the pursuit loop's terminal error (docs/terminal-error.md), and of co-simulated terminal
errors beside the linear prediction (`navloop.analysis.terminal_error.compare_simulated_with_linear`).

Every function writes one PNG with matplotlib's Agg backend and returns its path.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

__all__ = ["plot_error_vs_lead_time", "plot_simulated_vs_linear", "plot_time_responses"]

matplotlib.use("Agg")
import control  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from navloop.analysis import pursuit_linear as pl  # noqa: E402
from navloop.study.plots import save_figure as _save  # noqa: E402


def plot_error_vs_lead_time(out_path, duration_s: float, delta_a: float, f_stars,
                            tau_range: tuple[float, float] = (2.0, 60.0),
                            min_horizon_s: float = 2.0) -> Path:
    """|e(T)| versus tau, one panel per f* in `f_stars` (m/s^2): worst case over the sign of f,
    f with the sign given (same sign as da), and the clamped-horizon loop of navloop's guidance.
    The tau axis spans [tau_range[0]/4, 4 T] so the shape shows; `tau_range` is shaded.

    Parameters
    ----------
    out_path : path-like
        The PNG to write.
    duration_s : float
        Time T of the terminal error, s.
    delta_a : float
        INS generalised acceleration error da, m/s^2.
    f_stars : sequence of float
        Disturbance accelerations f*, m/s^2, one panel each.
    tau_range : (float, float)
        Admissible lead times, s.
    min_horizon_s : float
        The guidance's smallest horizon, s.

    Returns
    -------
    pathlib.Path
        The PNG written.
    """
    taus = np.geomspace(tau_range[0] / 4.0, 4.0 * duration_s, 300)
    fig, axes = plt.subplots(1, len(f_stars), figsize=(5.0 * len(f_stars), 4.0), squeeze=False)
    for ax, f_star in zip(axes[0], f_stars):
        worst = pl.worst_case_terminal_error_m(taus, duration_s, delta_a, f_star)
        signed = np.abs(pl.terminal_error_m(taus, duration_s, delta_a, f_star))
        clamped_taus = taus[::10]
        clamped = [abs(pl.terminal_error_clamped_m(tau, duration_s, delta_a, f_star, min_horizon_s))
                   for tau in clamped_taus]
        ax.plot(taus, worst, label="worst case over sign of f (fixed tau)")
        ax.plot(taus, signed, "--", label="f same sign as da (fixed tau)")
        ax.plot(clamped_taus, clamped, ":o", ms=3, label="horizon clamped at T (navloop guidance)")
        ax.axvspan(*tau_range, color="0.9", zorder=0, label="admissible tau range")
        rec = pl.recommend_lead_time(delta_a, f_star, duration_s, tau_range)
        ax.axvline(rec["worst_case_optimum"]["lead_time_s"], color="k", lw=0.8, ls="-.",
                   label="worst-case optimum in range")
        ratio = "no disturbance" if f_star == 0 else f"f* = {abs(f_star) / abs(delta_a):g} da"
        ax.set(xscale="log", xlabel="lead time tau, s", ylabel="|terminal error e(T)|, m",
               title=f"{ratio} (da = {delta_a:g} m/s^2, T = {duration_s:g} s)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, out_path)


def plot_time_responses(out_path, taus, delta_a: float, f: float = 0.0, n_points: int = 1001) -> Path:
    """The loop's part of e(t), e + da t^2/2 (the INS drift removed), over [0, 10 tau] from
    python-control (lines) and the closed form (circles), and their difference relative to max|e|.

    Parameters
    ----------
    out_path : path-like
        The PNG to write.
    taus : sequence of float
        Lead times, s, one curve each.
    delta_a : float
        INS generalised acceleration error da, m/s^2.
    f : float
        Disturbance acceleration, m/s^2.
    n_points : int
        Samples of each response.

    Returns
    -------
    pathlib.Path
        The PNG written.
    """
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True)
    for tau in taus:
        t = np.linspace(0.0, 10.0 * tau, n_points)
        u = np.vstack([np.full(n_points, delta_a), np.full(n_points, f)])
        simulated = control.forced_response(pl.pursuit_loop(tau), t, u).outputs[0]
        exact = pl.closed_form_error(t, tau, delta_a, f)
        drift = 0.5 * delta_a * t**2
        line, = top.plot(t[1:], simulated[1:] + drift[1:], label=f"python-control, tau = {tau:g} s")
        top.plot(t[10::40], exact[10::40] + drift[10::40], "o", color=line.get_color(), ms=4, mfc="none",
                 label=f"closed form, tau = {tau:g} s")
        top.axhline((delta_a + f) * tau**2 / 6.0, color=line.get_color(), lw=0.6, ls="--")
        scale = np.max(np.abs(exact))
        bottom.semilogy(t[1:], np.abs(simulated[1:] - exact[1:]) / scale + 1e-18, color=line.get_color())
    top.set(xscale="log", ylabel="e + da t^2/2, m",
            title=f"loop response (da = {delta_a:g} m/s^2, f = {f / delta_a:g} da); "
                  "dashed: (da + f) tau^2/6")
    top.legend(fontsize=7)
    top.grid(True, which="both", alpha=0.3)
    bottom.set(xlabel="t, s", ylabel="|python-control - closed form| / max|e|")
    bottom.axhline(1e-9, color="r", lw=0.8, ls="--", label="tolerance 1e-9")
    bottom.legend(fontsize=7)
    bottom.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return _save(fig, out_path)


def plot_simulated_vs_linear(comparison: pd.DataFrame, out_path, title: str | None = None) -> Path:
    """Plot the frame of `compare_simulated_with_linear`: simulated points, linear lines, per group.

    Parameters
    ----------
    comparison : pandas.DataFrame
        What `compare_simulated_with_linear` returned.
    out_path : path-like
        The PNG to write.
    title : str, optional
        The figure's title.

    Returns
    -------
    pathlib.Path
        The PNG written.
    """
    keys = [k for k in ("maneuver", "mode") if k in comparison.columns]
    groups = comparison.groupby(keys) if keys else [((), comparison)]
    from navloop.study.plots import mode_colour

    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    markers = ("o", "s", "^", "v", "D")                # the mode sets the colour (navloop.study.plots), the maneuver the marker
    maneuvers = sorted(comparison["maneuver"].unique()) if "maneuver" in comparison else [None]
    for key, frame in groups:
        frame = frame.sort_values("lead_time_s")
        values = dict(zip(keys, key if isinstance(key, tuple) else (key,)))
        label = ", ".join(f"{k} {v}" for k, v in values.items()) or "co-simulation"
        style = {"color": mode_colour(values["mode"])} if "mode" in values else {}
        marker = markers[maneuvers.index(values["maneuver"]) % len(markers)] if "maneuver" in values else "o"
        points, = ax.plot(frame["lead_time_s"], frame["terminal_error_m"], marker, ls="none", **style,
                          label=f"{label}: simulated")
        ax.plot(frame["lead_time_s"], frame["linear_terminal_error_m"], "-", color=points.get_color(),
                label=f"{label}: linear, fixed tau")
        ax.plot(frame["lead_time_s"], frame["linear_clamped_terminal_error_m"], ":", color=points.get_color(),
                label=f"{label}: linear, clamped horizon")
    ax.set(xlabel="lead time tau, s", ylabel="terminal error, m",
           title=title or "terminal error versus lead time: co-simulation and linear model")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, out_path)

