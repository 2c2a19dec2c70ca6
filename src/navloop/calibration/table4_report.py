"""The report of `navloop discover --kind table4`: per-cell table and a log-scale plot (reference
beside ours, with our noise-seed spread, the misfit coloured), the ranking and the fit, on the
project's one HTML skeleton (navloop.study.html_report).  Computing lives in
navloop.calibration.table4; this module only draws and writes."""
from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

__all__ = ["cells_frame", "misfit_plot", "write_report"]


def cells_frame(res: dict) -> pd.DataFrame:
    """One row per cell: reference, ours, sigma, misfits.

    Parameters
    ----------
    res : dict
        The result of `navloop.calibration.table4.analyse`.

    Returns
    -------
    pandas.DataFrame
        Its "cells".
    """
    return pd.DataFrame(res["cells"])


def misfit_plot(res: dict, path: Path) -> Path:
    """Terminal error per cell on a log axis, one panel per mode: ours (with the x exp(+-sigma)
    band) beside the reference, the reference marker coloured by the misfit in sigma.

    Parameters
    ----------
    res : dict
        The result of `navloop.calibration.table4.analyse`.
    path : pathlib.Path
        The PNG to write.

    Returns
    -------
    pathlib.Path
        The PNG written.
    """
    from matplotlib import colors

    from navloop.study.plots import MODE_LABELS, add_caption, mode_colour, pyplot, save_figure

    plt = pyplot()
    df = cells_frame(res)
    modes = list(res["modes"])
    fig, axes = plt.subplots(1, len(modes), figsize=(3.0 * len(modes) + 1.0, 3.8), sharey=True, squeeze=False)
    norm = colors.TwoSlopeNorm(vcenter=0.0, vmin=-10.0, vmax=10.0)
    cmap = plt.get_cmap("coolwarm")
    sc = None
    for ax, mode in zip(axes[0], modes):
        sub = df[df["mode"] == mode]
        x = range(len(sub))
        sigma = sub["sigma_log"].fillna(0.0) if "sigma_log" in sub else pd.Series(0.0, index=sub.index)
        lo = sub["model_m"] / sigma.map(math.exp)
        hi = sub["model_m"] * sigma.map(math.exp)
        ax.vlines(list(x), lo, hi, color=mode_colour(mode), lw=5, alpha=0.35)
        ax.scatter(list(x), sub["model_m"], marker="o", color=mode_colour(mode), label="ours", zorder=3)
        misfit = sub["misfit"].fillna(0.0) if "misfit" in sub else pd.Series(0.0, index=sub.index)
        sc = ax.scatter(list(x), sub["reference_m"], marker="D", c=misfit.clip(-10, 10), cmap=cmap, norm=norm,
                        edgecolors="k", label="reference", zorder=4)
        ax.set_yscale("log")
        ax.set_xticks(list(x))
        ax.set_xticklabels([str(n) for n in sub["maneuver"]], fontsize=7)
        ax.set_xlabel("maneuver")
        ax.set_title(MODE_LABELS.get(mode, mode) + (" (not fitted)" if mode == "ideal" else ""), fontsize=9)
        ax.grid(True, which="both", axis="y", alpha=0.3)
    axes[0][0].set_ylabel("terminal error, m")
    axes[0][0].legend(fontsize=7, loc="lower left")
    # room for the caption under the maneuver labels and for the colour bar right of the panels
    fig.subplots_adjust(left=0.07, right=0.9, bottom=0.24, top=0.9)
    if sc is not None:
        fig.colorbar(sc, cax=fig.add_axes([0.915, 0.24, 0.012, 0.66]), label="misfit ln(ref/ours) / sigma")
    add_caption(fig, f"campaign vs {res['reference']}; bars: ours x exp(+-sigma); chi2 {res['chi2']:.0f} over "
                     f"{res['cells_fitted']} cells; verdict: {res['verdict']}")
    return save_figure(fig, path)


def write_report(res: dict, out_dir) -> Path:
    """Write `out_dir`/index.html, table4_fit.png, cells.csv and result.json.

    Parameters
    ----------
    res : dict
        The result of `navloop.calibration.table4.analyse`.
    out_dir : str or pathlib.Path

    Returns
    -------
    pathlib.Path
        The page written.
    """
    from navloop.study import html_report as h
    from navloop.study.plots import plots_available

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cells_frame(res).to_csv(out / "cells.csv", index=False)
    (out / "result.json").write_text(json.dumps(res, indent=1, default=lambda v: None))
    parts = []
    if plots_available():
        png = misfit_plot(res, out / "table4_fit.png")
        parts.append(h.image(png, "terminal error per cell, reference beside ours",
                             caption="Log scale; diamonds: the reference, coloured by misfit; dots: ours, bars: our "
                                     "spread over noise seeds."))
    header = ["#", "mode", "reference, m", "ours, m", "misfit", "after fit", "plausible sensors", "points at"]
    rows = []
    for c in res["cells"]:
        if c["fitted"]:
            rows.append([str(c["maneuver"]), c["mode"], f"{c['reference_m']:.4g}", f"{c['model_m']:.4g}",
                         f"{c['misfit']:+.1f}", f"{c['misfit_after_fit']:+.1f}", f"{c['misfit_plausible']:+.1f}",
                         "experiment" if c["experiment"] else ""])
        else:
            rows.append([str(c["maneuver"]), c["mode"], f"{c['reference_m']:.4g}", f"{c['model_m']:.4g}",
                         "-", "-", "-", c["note"]])
    parts.append(h.table(header, rows, caption="Per cell (misfit = ln(reference/ours)/sigma)"))
    rk = [[r["effect"], f"{100 * r['explained']:.1f} %", f"{r['delta_datasheet']:+.4g} {r['unit']}",
           (f"{r['range_datasheet'][0]:+.3g}..{r['range_datasheet'][1]:+.3g}" if r["range_datasheet"] else "-"),
           r["meaning"]] for r in res["ranking"]]
    parts.append(h.table(["effect", "misfit explained", "change needed", "medium-class range", "meaning"], rk,
                         caption="Each effect alone"))
    fit = [[e["effect"], f"{e['delta_datasheet']:+.4g} +- {e['ci95_datasheet']:.3g} {e['unit']}",
            f"{e['total_datasheet']:+.4g}", "yes" if e["plausible"] else ("no" if e["plausible"] is False else "-")]
           for e in res["fit"]["effects"]]
    parts.append(h.table(["effect", "change (95 %)", "total", "within range"], fit,
                         caption=f"Best small set: chi2 {res['chi2']:.1f} -> {res['fit']['chi2']:.1f}"))
    parts.append(h.paragraph(f"Verdict: {res['verdict']}. Cells no plausible sensor explains: "
                             + (", ".join(f"{n} {m}" for n, m in res["experiment_cells"]) or "none") + "."))
    parts.append(h.paragraph(f"Cost: {res['cost']['runs']} runs ({res['cost']['reused']} reused), "
                             f"{res['cost']['wall_s']:.0f} s wall, {res['cost']['cpu_s']:.0f} s CPU."))
    page = h.page("Campaign vs Table 4: which sensor effect is missing", [h.section("Result", *parts)],
                  subtitle=f"reference: {res['reference']}")
    return h.write_page(out / "index.html", page)
