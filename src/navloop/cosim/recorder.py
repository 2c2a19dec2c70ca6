"""What a co-simulation recorded: a frame of the recorded outputs over time and their final values."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Result"]


@dataclass
class Result:
    """Recorded outputs: `frame` is a pandas DataFrame indexed by time (s), one column
    per recorded "Component.variable"; `final` holds every recorded value at the stop time."""

    frame: object
    final: dict[str, float]
    steps: int
    wall_time_s: float
    step_s: float
    stop_time_s: float
