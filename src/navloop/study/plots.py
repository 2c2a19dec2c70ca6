"""Plots of runs and campaigns (matplotlib, Agg backend: files only, no screen needed)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["campaign_plot", "plots_available", "pyplot", "run_plot", "save_figure"]


def plots_available() -> bool:
    """Whether matplotlib is installed (the `plots` extra); without it the CLI writes no PNGs."""
    import importlib.util

    return importlib.util.find_spec("matplotlib") is not None


def pyplot():
    """matplotlib.pyplot on the Agg backend (files only)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path) -> Path:
    """Write `fig` as a PNG (110 dpi; parent folders made) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
    return path


def run_plot(frame, maneuver, path: Path, title: str) -> Path:
    """Ground track and height profile, flown (true), estimated (INS) and program."""
    import pymap3d

    plt = pyplot()
    bc = maneuver.boundary_conditions()
    lat0, lon0, h0 = bc.latitude0_rad, bc.longitude0_rad, bc.height0_m
    n, e, _ = pymap3d.geodetic2ned(frame["Aircraft.latitude_rad"].to_numpy(), frame["Aircraft.longitude_rad"].to_numpy(),
                                   frame["Aircraft.height_m"].to_numpy(), lat0, lon0, h0, deg=False)
    pn, pe, pd_ = (frame[f"PursuitGuidance.program_{k}_m"].to_numpy() for k in ("north", "east", "down"))
    _, _, ph = pymap3d.ned2geodetic(pn, pe, pd_, lat0, lon0, h0, deg=False)
    tn, te, _ = pymap3d.geodetic2ned(bc.latitudeT_rad, bc.longitudeT_rad, bc.heightT_m, lat0, lon0, h0, deg=False)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5))
    ax1.plot(pe / 1e3, pn / 1e3, "--", color="grey", label="program r*(t)")
    ax1.plot(e / 1e3, n / 1e3, color="C0", label="flown (true)")
    t = frame.index.to_numpy()
    ax2.plot(t, ph, "--", color="grey", label="program")
    ax2.plot(t, frame["Aircraft.height_m"], color="C0", label="flown (true)")
    if "StrapdownINS.latitude_rad" in frame:
        en, ee, _ = pymap3d.geodetic2ned(frame["StrapdownINS.latitude_rad"].to_numpy(),
                                         frame["StrapdownINS.longitude_rad"].to_numpy(),
                                         frame["StrapdownINS.height_m"].to_numpy(), lat0, lon0, h0, deg=False)
        ax1.plot(ee / 1e3, en / 1e3, ":", color="C1", label="INS estimate")
        ax2.plot(t, frame["StrapdownINS.height_m"], ":", color="C1", label="INS estimate")
    ax1.plot([0], [0], "o", color="k")
    ax1.plot([te / 1e3], [tn / 1e3], "x", color="r", markersize=10, label="target point")
    ax1.set_xlabel("east of start, km")
    ax1.set_ylabel("north of start, km")
    ax1.set_aspect("equal", adjustable="datalim")
    ax1.legend(loc="best", fontsize=8)
    ax1.set_title("ground track")
    ax2.set_xlabel("time, s")
    ax2.set_ylabel("height above ellipsoid, m")
    ax2.set_title("height profile")
    ax2.legend(loc="best", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)


def campaign_plot(table, path: Path, title: str) -> Path:
    """Grouped bars of terminal error per maneuver and mode, ours beside the seed's (log scale)."""
    plt = pyplot()
    modes = [c[:-2] for c in table.columns if c.endswith("_m") and not c.startswith("seed_") and "_sd" not in c]
    x = np.arange(len(table.index))
    width = 0.8 / max(1, len(modes))
    fig, ax = plt.subplots(figsize=(max(8, 1.1 * len(x) + 3), 5))
    for i, mode in enumerate(modes):
        ours = table[f"{mode}_m"].to_numpy(dtype=float)
        sd = table[f"{mode}_sd_m"].to_numpy(dtype=float) if f"{mode}_sd_m" in table else None
        seed_col = [c for c in table.columns if c.startswith("seed_") and c.endswith("_m")]
        seed_key = f"seed_{'ideal' if mode == 'truth' else mode}_m"
        pos = x - 0.4 + width * (i + 0.5)
        ax.bar(pos, ours, width * 0.9, yerr=sd, label=f"{mode} (NavLoop)", color=f"C{i}", capsize=2)
        if seed_key in seed_col:
            ax.plot(pos, table[seed_key].to_numpy(dtype=float), "_", color="k", markersize=12,
                    markeredgewidth=2, label="seed Table 4" if i == 0 else None)
    ax.set_yscale("log")
    ax.set_xticks(x)
    ax.set_xticklabels([str(n) for n in table.index])
    ax.set_xlabel("maneuver (seed Table 3)")
    ax.set_ylabel("terminal error, m")
    ax.set_title(title)
    ax.legend(fontsize=8, ncol=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), frameon=False)
    ax.grid(True, which="both", axis="y", alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)
