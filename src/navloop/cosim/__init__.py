"""Generic FMI 2.0 / SSP 1.0 co-simulation, knowing nothing of NavLoop's maneuvers or modes.

`ssp` (safe SSP reader and SSV writer), `fmu` (safe FMU unpacking, the interface check,
loading), `master` (`CoSimulation`, the fixed-step Gauss-Seidel/Jacobi master on fmpy's
FMU2Slave, ordering the phases that live in `loading`, `binding`, `wiring`, `initialisation`,
`loop` and `unit`), `recorder` (what a run recorded), `fmu_set` (one unpacked FMU set shared by
many runs), `process` (process isolation and exit), `isolation` (a process per job), `warm`
(what an isolated run's process starts with), `archive` (deterministic zips, documentation pages).
"""
