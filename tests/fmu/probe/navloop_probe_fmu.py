"""A tiny pythonfmu FMU for testing the co-simulation master on its own (tests/fmu/test_master.py).

It reports what the master did to it: the input it read at each doStep (`u_seen`), the input it
had when leaving initialisation (`u_at_init`), the length of the last step (`last_step_s`), and
outputs `y` = the time at the end of its last step (`y0` before the first).  With `nan_after_s`
>= 0, `y` turns NaN at the end of the first step that ends after that time.
"""
import math
from types import SimpleNamespace

import pythonfmu
from pythonfmu import Fmi2Slave

from navloop_models.interface import Var, register, set_defaults

VARIABLES = [
    Var("y0", "parameter", "1", "output y before the first step"),
    Var("nan_after_s", "parameter", "s", "y becomes NaN at the end of the first step ending after this time (< 0: never)"),
    Var("u", "input", "1", "input"),
    Var("y", "output", "1", "time at the end of the last step (y0 before the first)"),
    Var("u_seen", "output", "1", "u as read by the last doStep"),
    Var("u_at_init", "output", "1", "u when initialisation mode was left"),
    Var("last_step_s", "output", "s", "length of the last communication step"),
]
DEFAULTS = {"y0": 0.0, "nan_after_s": -1.0}
#: what `navloop build` reads from an adapter besides VARIABLES: its core's defaults
core = SimpleNamespace(flat_defaults=lambda: dict(DEFAULTS))


class Probe(Fmi2Slave):
    author = "NavLoop tests"
    description = "Reports the master's calls: input at each step and at initialisation, step length"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        set_defaults(self, VARIABLES, core.flat_defaults())
        register(self, VARIABLES, pythonfmu)

    def exit_initialization_mode(self):
        self.y = self.y0
        self.u_at_init = self.u

    def do_step(self, current_time, step_size):
        self.u_seen = self.u
        self.last_step_s = step_size
        self.y = current_time + step_size
        if 0.0 <= self.nan_after_s < current_time + step_size:
            self.y = math.nan
        return True
