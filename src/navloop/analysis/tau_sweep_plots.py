"""Figures and files of the lead-time sweep (`navloop.analysis.tau_sweep`): terminal error versus
tau beside the linear predictions, the INS error histories against their constant-da fits, and
`write_sweep`, which writes the table and both figures of a computed sweep."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from navloop.analysis.tau_sweep import LeadTimeSweep, fit_delta_a
from navloop.study.plots import save_figure as _save

__all__ = ["plot_ins_error_fits", "plot_sweep", "write_sweep"]


def plot_sweep(frame: pd.DataFrame, out_path) -> Path:
    """Per (maneuver, mode): top, |e(T)| simulated (dots) beside the linear predictions (lines);
    bottom, the estimated miss |e^(T)| = |e(T) + dr(T)| (the part tau controls), simulated beside
    the fixed-tau (|da| G(tau)) and clamped linear values.

    Parameters
    ----------
    frame : pandas.DataFrame
        A sweep's frame (`navloop.analysis.tau_sweep.LeadTimeSweep.frame`).
    out_path : path-like
        The PNG to write.

    Returns
    -------
    pathlib.Path
        The PNG written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    ok = frame[frame["status"] == "ok"]
    maneuvers = sorted(ok["maneuver"].unique()) or [None]
    modes = list(dict.fromkeys(ok["mode"])) or [None]
    fig, axes = plt.subplots(2 * len(maneuvers), len(modes), figsize=(4.6 * len(modes), 3.4 * 2 * len(maneuvers)),
                             squeeze=False)
    for (m, mode), g in ok.groupby(["maneuver", "mode"]):
        i, j = maneuvers.index(m), modes.index(mode)
        g = g.sort_values("lead_time_s")
        tau = g["lead_time_s"]
        top, bottom = axes[2 * i][j], axes[2 * i + 1][j]
        top.plot(tau, g["terminal_error_m"], "ko", label="co-simulation |e(T)|")
        top.plot(tau, g["linear_terminal_error_m"], "-", color="C0", label="linear, fitted da, fixed tau")
        top.plot(tau, g["linear_clamped_terminal_error_m"], "--", color="C0", label="linear, fitted da, clamped")
        top.plot(tau, g["history_fixed_terminal_error_m"], "-", color="C1", label="linear, recorded dr, fixed tau")
        top.plot(tau, g["history_clamped_terminal_error_m"], "--", color="C1", label="linear, recorded dr, clamped")
        top.plot(tau, g["linear_with_f_terminal_error_m"], "-.", color="C2",
                 label="linear, fitted da + implied f*, fixed tau (worst case)")
        top.plot(tau, g["ins_terminal_error_m"], ":", color="0.4", label="INS error |dr(T)|")
        da = g["delta_a_m_s2"].iloc[0]
        f_star = g["implied_disturbance_rms_m_s2"].median()
        top.set(xscale="log", title=f"maneuver {m}, {mode}, T = {g['duration_s'].iloc[0]:g} s\n"
                                    f"|da| = {da:.3g} m/s^2, implied f* = {f_star:.3g} m/s^2",
                ylabel="terminal error |e(T)|, m")
        top.set_ylim(bottom=0.0, top=1.1 * float(np.nanmax(g[["terminal_error_m", "linear_terminal_error_m",
                                                                 "linear_with_f_terminal_error_m",
                                                                 "ins_terminal_error_m"]].to_numpy())))
        bottom.plot(tau, g["estimated_terminal_error_m"], "ko", label="co-simulation |e^(T)|")
        bottom.plot(tau, g["linear_estimated_terminal_error_m"], "-", color="C0", label="linear, fixed tau: |da| G(tau)")
        bottom.plot(tau, g["linear_clamped_estimated_terminal_error_m"], "--", color="C0", label="linear, clamped")
        bottom.set(xscale="log", yscale="log", xlabel="lead time tau, s",
                   ylabel="estimated miss |e(T) + dr(T)|, m")
        for ax in (top, bottom):
            ax.grid(True, which="both", alpha=0.3)
            ax.set_xticks(list(tau))
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_formatter(NullFormatter())
    axes[0][0].legend(fontsize=6)
    axes[1][0].legend(fontsize=6)
    fig.suptitle("terminal error versus lead time: full co-simulation and the linear pursuit loop", fontsize=10)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.985))
    return _save(fig, out_path)


def plot_ins_error_fits(histories: dict, out_path) -> Path:
    """|dr(t)| of one run per (maneuver, mode) against the constant-da fit |da| t^2/2.

    Parameters
    ----------
    histories : dict
        {(maneuver, mode): {"t": (N,) s, "dr": (N, 3) m}} (`LeadTimeSweep.histories`).
    out_path : path-like
        The PNG to write.

    Returns
    -------
    pathlib.Path
        The PNG written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from navloop.study.plots import mode_colour

    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    maneuvers = sorted({m for m, _ in histories})
    markers = ("", "o", "s", "^", "v", "D")           # the mode sets the colour, the maneuver the marker
    for (m, mode), r in sorted(histories.items()):
        t, dr = r["t"], r["dr"]
        fit = fit_delta_a(t, dr)
        line, = ax.plot(t, np.linalg.norm(dr, axis=1), color=mode_colour(mode),
                        marker=markers[maneuvers.index(m) % len(markers)], markevery=max(1, len(t) // 12), ms=4,
                        label=f"maneuver {m}, {mode}: |dr(t)|")
        ax.plot(t, np.linalg.norm(np.outer(0.5 * t**2, fit["delta_a"]), axis=1), "--", color=line.get_color(),
                label=f"fit |da| t^2/2, |da| = {fit['delta_a_norm']:.3g} m/s^2")
    ax.set(xlabel="t, s", ylabel="INS position error, m", yscale="log",
           title="INS position error of the co-simulation and its constant-acceleration fit")
    ax.set_ylim(bottom=1e-2)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6)
    fig.tight_layout()
    return _save(fig, out_path)


def write_sweep(sweep: LeadTimeSweep, out_dir) -> list[Path]:
    """Write a computed sweep: ``tau_sweep.csv`` (the frame), ``tau_sweep.png`` (`plot_sweep`)
    and ``tau_sweep_ins_error.png`` (`plot_ins_error_fits`) into `out_dir` (created).

    Parameters
    ----------
    sweep : LeadTimeSweep
        What `navloop.analysis.tau_sweep.sweep_lead_time` returned.
    out_dir : path-like
        The output folder.

    Returns
    -------
    list of pathlib.Path
        The table, then the two figures.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = out / "tau_sweep.csv"
    sweep.frame.to_csv(table, index=False)
    return [table, plot_sweep(sweep.frame, out / "tau_sweep.png"),
            plot_ins_error_fits(sweep.histories, out / "tau_sweep_ins_error.png")]
