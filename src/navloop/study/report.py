"""Campaign reports: the analogue of seed Table 4 as pandas frames, Markdown and CSV.

`table4(outcomes)` arranges run outcomes (the JSON objects of `navloop campaign --json`)
by maneuver and mode - mean and standard deviation over noise seeds where a cell was
repeated - beside the seed's own Table 4 values.
"""
from __future__ import annotations

import math

import pandas as pd

from navloop.study.maneuvers import all_maneuvers, seed_tables

__all__ = ["outcomes_frame", "SEED_COLUMNS", "table4", "to_markdown"]

#: seed Table 4 column keys of tables.json, by NavLoop mode
SEED_COLUMNS = {"ideal": "ideal", "uncompensated": "uncompensated", "gyro": "gyro", "accel": "accel", "both": "both"}


def outcomes_frame(outcomes: list[dict]) -> pd.DataFrame:
    rows = [{"maneuver": o["maneuver"], "mode": o.get("mode") or "truth", "variant": o.get("variant"),
             "seed": o.get("seed"), "terminal_error_m": o.get("terminal_error_m"), "status": o.get("status", "ok"),
             "duration_s": o.get("duration_s"), "wall_time_s": o.get("wall_time_s")} for o in outcomes]
    return pd.DataFrame(rows)


def table4(outcomes: list[dict]) -> pd.DataFrame:
    """One row per maneuver: for each mode present, our mean (and SD over seeds, if more
    than one) terminal error and the seed's value."""
    df = outcomes_frame(outcomes)
    seed4 = seed_tables()["table4_terminal_error_m"]
    names = {m.number: m.name for m in all_maneuvers()}
    modes = [m for m in ["truth", *SEED_COLUMNS] if m in set(df["mode"])]
    out = pd.DataFrame(index=pd.Index(sorted(set(df["maneuver"])), name="maneuver"))
    out["name"] = [names[n] for n in out.index]
    for mode in modes:
        sub = df[(df["mode"] == mode)]
        ok = sub[sub["status"] == "ok"].groupby("maneuver")["terminal_error_m"]
        out[f"{mode}_m"] = ok.mean()
        if (sub.groupby("maneuver").size() > 1).any():
            out[f"{mode}_sd_m"] = ok.std(ddof=1)
        failed = sub[sub["status"] != "ok"].groupby("maneuver").size()
        if len(failed):
            out[f"{mode}_failed"] = failed.reindex(out.index).fillna(0).astype(int)
        seed_key = SEED_COLUMNS.get(mode, "ideal")
        out[f"seed_{seed_key}_m"] = [float(seed4[str(n)][seed_key]) for n in out.index]
    if "uncompensated_m" in out and "both_m" in out:
        out["ratio_uncomp_both"] = out["uncompensated_m"] / out["both_m"]
        out["seed_ratio_uncomp_both"] = out["seed_uncompensated_m"] / out["seed_both_m"]
    return out


def _fmt(x) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    if isinstance(x, (int,)) and not isinstance(x, bool):
        return str(x)
    if isinstance(x, float):
        return f"{x:.3g}" if abs(x) < 1000 else f"{x:.0f}"
    return str(x)


def to_markdown(table: pd.DataFrame) -> str:
    cols = ["maneuver", *table.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for idx, row in table.iterrows():
        lines.append("| " + " | ".join([str(idx)] + [_fmt(row[c]) for c in table.columns]) + " |")
    return "\n".join(lines) + "\n"
