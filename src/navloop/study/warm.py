"""Imported once by the runs' forkserver (`navloop.study.runs.isolated_context`), after
`navloop.cosim.warm`: what every run of a campaign would otherwise compute itself and that is
the same for all of them.

The program duration of every maneuver of seed Table 3 (`navloop.study.runs.program_duration_s`
checks it before a run; the guidance program's curve length by Gauss-Legendre quadrature,
about 20 ms a maneuver) is computed here, through the same cached function, so that a child
finds the very value it would compute.  Nothing here loads an FMU.
"""
from navloop.study.maneuvers import all_maneuvers
from navloop.study.runs import _maneuver_duration_s

__all__: list[str] = []  # imported for its effect: nothing to use

for _maneuver in all_maneuvers():
    _maneuver_duration_s(_maneuver.number)
