"""Plot of a replay: INS-minus-reference errors against time (replay.png)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from navloop.plots import save_figure

__all__ = ["replay_plot"]


def replay_plot(frame, path: Path, title: str) -> Path:
    """Three panels over time: position errors N/E/D (m), velocity errors (m/s), attitude
    errors (deg); rows without a reference are gaps (GNSS fixes show as points)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
