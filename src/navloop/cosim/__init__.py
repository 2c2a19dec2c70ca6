"""Generic FMI 2.0 / SSP 1.0 co-simulation, knowing nothing of NavLoop's maneuvers or modes.

`ssp` (safe SSP reader and SSV writer), `fmu` (safe FMU unpacking, the interface check,
loading), `master` (fixed-step Gauss-Seidel/Jacobi master on fmpy's FMU2Slave), `recorder`
(what a run recorded), `process` (process isolation and exit), `warm` (what an isolated run's
process starts with), `archive` (deterministic zips, documentation pages).
"""
