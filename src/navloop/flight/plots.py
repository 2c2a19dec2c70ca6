"""Plot of a replay: INS-minus-reference errors against time (replay.png)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from navloop.study.plots import save_figure

__all__ = ["replay_plot", "signature_plot"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def replay_plot(frame, path: Path, envelope=None, k_sigma: float = 3.0, title: str = "") -> Path:
    """Three panels over time: position errors N/E/D (m), velocity errors (m/s), attitude
    errors (deg); rows without a reference are gaps (GNSS fixes show as points).

    Parameters
    ----------
    frame : pandas.DataFrame
        INS-minus-reference errors (``time_s``, ``error_north_m``, ... ``error_heading_deg``),
        as `navloop.flight.replay.replay_frame` makes them.
    path : pathlib.Path
        The image file to write.
    envelope : pandas.DataFrame, optional
        The noise envelope (``sigma_<error column>`` per row, `signatures.noise_envelope`);
        its +-k sigma band of each channel is shaded in the channel's colour.
    k_sigma : float
        The band's half-width in standard deviations.
    title : str
        The figure's title.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    plt = _plt()

    t = frame["time_s"].to_numpy()
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    panels = [("position error, m", ("error_north_m", "error_east_m", "error_down_m"), ("north", "east", "down")),
              ("velocity error, m/s", ("error_vn_m_s", "error_ve_m_s", "error_vd_m_s"), ("north", "east", "down")),
              ("attitude error, deg", ("error_roll_deg", "error_pitch_deg", "error_heading_deg"),
               ("roll", "pitch", "heading"))]
    for ax, (label, columns, names) in zip(axes, panels):
        for i, (column, name) in enumerate(zip(columns, names)):
            v = frame[column].to_numpy()
            ok = np.isfinite(v)
            if not ok.any():
                continue
            sparse = ok.mean() < 0.5  # GNSS fixes: markers, not a line through the gaps
            ax.plot(t[ok], v[ok], "." if sparse else "-", color=f"C{i}", markersize=3, label=name)
            if envelope is not None:
                band = k_sigma * envelope[f"sigma_{column}"].to_numpy()
                ax.fill_between(t, -band, band, color=f"C{i}", alpha=0.12, linewidth=0,
                                label=f"{name}: noise +-{k_sigma:g} sigma" if i == 0 else None)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=8)
        else:
            ax.text(0.5, 0.5, "no reference", transform=ax.transAxes, ha="center", va="center", color="grey")
    axes[-1].set_xlabel("time, s")
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)


def signature_plot(signatures: dict, path: Path, title: str) -> Path:
    """One row per signature: position (N/E/D) and velocity error per unit of the parameter.

    Parameters
    ----------
    signatures : dict of str to navloop.flight.signatures.Signature
        The signatures to draw, by name (each row's title).
    path : pathlib.Path
        The image file to write.
    title : str
        The figure's title.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    plt = _plt()
    n = len(signatures)
    fig, axes = plt.subplots(n, 2, figsize=(11, 2.6 * n + 0.8), sharex=True, squeeze=False)
    for row, (name, sig) in enumerate(signatures.items()):
        f = sig.per_unit
        t = f["time_s"].to_numpy()
        for col, (columns, unit) in enumerate(((("error_north_m", "error_east_m", "error_down_m"), "m"),
                                               (("error_vn_m_s", "error_ve_m_s", "error_vd_m_s"), "m/s"))):
            ax = axes[row][col]
            for i, c in enumerate(columns):
                ax.plot(t, f[c].to_numpy(), color=f"C{i}", label=c.split("_")[1])
            ax.set_ylabel(f"{unit} per unit")
            ax.set_title(f"{name}", fontsize=9)
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time, s")
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)
