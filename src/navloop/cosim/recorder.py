"""Recording: what a co-simulation keeps of its outputs, and the result it returns.

`Recorder` preallocates one float array row per recorded communication point and copies the
recorded output slots into it (no per-step allocation); `Result` is what `CoSimulation.run`
returns: a frame of the recorded outputs over time and their final values.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Recorder", "Result"]


@dataclass
class Result:
    """Recorded outputs of a run.

    Attributes
    ----------
    frame : pandas.DataFrame
        Indexed by time (s), one column per recorded "Component.variable".
    final : dict
        Every recorded value at the stop time.
    steps : int
        Communication steps taken.
    wall_time_s : float
        Wall-clock time of `run`, s.
    step_s, stop_time_s : float
        The communication step and the stop time, s.
    """

    frame: object
    final: dict[str, float]
    steps: int
    wall_time_s: float
    step_s: float
    stop_time_s: float


class Recorder:
    """Rows of recorded outputs, filled from the units' output buffers.

    Parameters
    ----------
    names : list of str
        The recorded "Component.variable" names (the columns).
    slots : list of (int, int)
        For each name, (unit index, slot in that unit's `out_buf`) (`navloop.cosim.wiring.wire`).
    n_rows : int
        Most rows the run can record.
    """

    def __init__(self, names: list[str], slots: list[tuple[int, int]], n_rows: int):
        self.names, self.slots = list(names), list(slots)
        self.times = np.empty(n_rows)
        self.data = np.empty((n_rows, len(self.names)))
        self.rows = 0  # rows recorded so far

    def take(self, units: list, t: float) -> None:
        """Record the current outputs at time `t` as the next row."""
        row = self.rows
        self.times[row] = t
        data_row = self.data[row]
        for col, (i, slot) in enumerate(self.slots):
            data_row[col] = units[i].out_buf[slot]
        self.rows = row + 1

    def frame(self):
        """The rows recorded so far.

        Returns
        -------
        pandas.DataFrame
            Indexed by ``time_s``.
        """
        import pandas as pd

        n = self.rows
        return pd.DataFrame(self.data[:n], index=pd.Index(self.times[:n], name="time_s"), columns=self.names)

    def final(self) -> dict[str, float]:
        """The last recorded row by name."""
        row = self.rows - 1
        return {name: float(self.data[row, col]) for col, name in enumerate(self.names)}
