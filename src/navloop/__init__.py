"""NavLoop: FMI co-simulation of a SINS-fed flight-control loop with compensated sensor errors.

Packages, lowest layer first (docs/architecture.md): `navloop_models` (the physics, bundled
into every FMU; a separate top-level package), `navloop.cosim` (generic FMI/SSP co-simulation),
`navloop.study` (maneuvers, modes, runs, campaigns), `navloop.calibration` and
`navloop.analysis`, `navloop.cli`; `navloop.authoring` builds the FMUs and the SSP.
"""

__version__ = "0.1.0"
