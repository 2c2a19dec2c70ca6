"""Calibration laboratory (issue 5): the seed's tilt-table, thermal-chamber and magnetic-turntable
experiments (DIGEST §2-§4), their estimators, and Compensator parameter sets.

Modules: `formats` (CSV loading and validation), `tilt_table`, `thermal`, `magnetic` (estimators on
data frames), `lab` (virtual experiments on the IMUErrors model), `compensator_set` (.ssv output),
`plots` (PNG reports).  The `navloop lab` and `navloop calibrate` commands sit on top.
"""

__all__: list[str] = []  # a namespace: import the modules
