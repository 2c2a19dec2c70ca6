"""Imported once by the forkserver that starts every run's process (`navloop.cosim.process.isolated_context`).

A fresh process per run keeps runs apart (see `runs.run`), but a cold one pays about two
seconds before its first step: ambiance imports scipy.optimize (1.4 s), xmlschema and the SSP
1.0 XSDs take about 1 s to import and build.  Doing that here, in the server, means every
forked child starts with them in memory.  Nothing here loads an FMU.

The IGRF coefficients interpolated to the Aircraft's default date
(`navloop_models.geomagnetic`, cached per coefficient file and date: 30 ms of pandas a run)
are computed here too, once: the same function on the same inputs, so a child that flies on
that date gets the very arrays it would have computed; another date is computed in the child.
So is the master's compiled time loop loaded (compiled into the cache first if need be).
"""
import ambiance  # noqa: F401  (imports scipy.optimize)
import ppigrf  # noqa: F401
import pymap3d  # noqa: F401
import pythonfmu  # noqa: F401  (every FMU's slave module imports it)
import xmlschema  # noqa: F401
from fmpy import read_model_description  # noqa: F401

from navloop.cosim.native_loop import library
from navloop.cosim.ssp import SCHEMAS, load_schema

__all__: list[str] = []  # imported for its effect: nothing to use

for _name in SCHEMAS:
    load_schema(_name)


def _warm_igrf() -> None:
    from ppigrf import ppigrf as pp

    from navloop_models import geomagnetic
    from navloop_models.aircraft import AircraftParameters

    geomagnetic._coefficients_at(pp.shc_fn, AircraftParameters().magnetic_date_year)


_warm_igrf()

# the master's compiled time loop (navloop.cosim.native_loop), loaded once here for every child
library()
