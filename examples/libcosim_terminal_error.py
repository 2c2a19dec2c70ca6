"""Run a NavLoop SSP in libcosim (a third-party FMI/SSP host) and print its terminal error.

    python examples/libcosim_terminal_error.py                       # build/NavLoop.ssp: maneuver 1, both
    navloop export m4.ssp --maneuver 4 --mode uncompensated --seed 5
    python examples/libcosim_terminal_error.py m4.ssp --maneuver 4 --duration 259

libcosim's own log is set to errors only; the terminal error is computed, as NavLoop does,
from the Aircraft's final true position and the target point of seed Table 3.  libcosim's
fixed-step algorithm is Jacobi-like: compare with `navloop run --maneuver N --algorithm jacobi`.
"""
from __future__ import annotations

import argparse
import math


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("ssp", nargs="?", default="build/NavLoop.ssp")
    p.add_argument("--maneuver", type=int, default=1, help="the maneuver the SSP's parameters are for (default 1)")
    p.add_argument("--duration", type=float, default=None, help="stop time, s (default: the maneuver's T)")
    args = p.parse_args()

    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    from navloop.study.maneuvers import maneuver, parameter_set
    from navloop_models.earth import distance_m

    man = maneuver(args.maneuver)
    duration_s = args.duration or parameter_set(man)["PursuitGuidance.duration_s"]
    log_output_level(CosimLogLevel.ERROR)           # libcosim logs every variable connection at INFO
    execution = CosimExecution.from_ssp_file(args.ssp)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}["Aircraft"]
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    if not execution.simulate_until(target_time=int(round(duration_s * 1e9))):   # libcosim counts ns
        raise SystemExit("libcosim: simulation failed")
    lat, lon, h = observer.last_real_values(index, [refs[n] for n in ("latitude_rad", "longitude_rad", "height_m")])
    bc = man.boundary_conditions()
    error_m = distance_m(lat, lon, h, bc.latitudeT_rad, bc.longitudeT_rad, bc.heightT_m)
    print(f"libcosim, maneuver {man.number} ({man.name}), {duration_s:g} s: terminal error {error_m:.3f} m "
          f"(final position {math.degrees(lat):.6f} deg N, {math.degrees(lon):.6f} deg E, {h:.1f} m)")


if __name__ == "__main__":
    main()
