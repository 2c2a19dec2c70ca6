"""The PursuitGuidance's compiled kernel: `PursuitGuidance.outputs` in C, through ctypes.

`runtime/navloop_guidance_kernel.c` is what the PursuitGuidance FMU publishes at a step
(`navloop_models.guidance`: the leading-point pursuit, the inverse dynamics over the rotating
Earth, the control law of seed eq. (16), the program trajectory of seed eq. (14)-(15), the
distance to the terminal point) written in C99 with the same operations in the same order and
the same library functions CPython and numpy call (its head lists the rules), so that its
results are equal to the Python ones to the last bit (tests/unit/navloop_models/
test_guidance_kernel.py, and the 60-run campaign against the baseline).  `navloop build`
compiles it with the system gcc into `resources/libnavloop_guidance_kernel.so` of the
PursuitGuidance FMU; the adapter loads it from there.  The program trajectory's duration (the
curve-length fixed point, numpy's Gauss-Legendre nodes) is computed once, in Python, and handed
to the kernel with the rest of the trajectory.

The Python physics stays the reference and the fallback: without the library, with
``NAVLOOP_GUIDANCE_KERNEL=python`` (or ``NAVLOOP_KERNELS=python``) in the environment, or when
the library's parameter layout is not this module's, `load` returns None and says why; and a
step the kernel declines (a non-finite input, or where Python would raise) runs in Python.
"""
from __future__ import annotations

import ctypes

from navloop_models import atmosphere, compiled, earth

__all__ = ["ENV_VAR", "GuidanceKernel", "INPUT_NAMES", "KERNEL_FILE", "load", "N_OUTPUTS", "OUTPUT_NAMES",
           "PARAMETER_LAYOUT"]

#: the library's file name in the FMU's resources/ ("lib" prefix: never taken for a Python module)
KERNEL_FILE = "libnavloop_guidance_kernel.so"
#: ``NAVLOOP_GUIDANCE_KERNEL=python`` forces the pure-Python physics
ENV_VAR = "NAVLOOP_GUIDANCE_KERNEL"
#: what `params` holds, in order (the C file's enum P_*, checked through its layout number)
PARAMETER_LAYOUT = ("duration_s", "r0_x", "r0_y", "r0_z", "rT_x", "rT_y", "rT_z", "v0_x", "v0_y", "v0_z",
                    "vT_x", "vT_y", "vT_z", *(f"c_pe_{i}{j}" for i in range(3) for j in range(3)),
                    "origin_x", "origin_y", "origin_z", "target_x", "target_y", "target_z",
                    "lead_time_s", "min_horizon_s", "alpha_min_rad", "alpha_max_rad", "bank_max_rad",
                    "mass_kg", "engine_setting_angle_rad", "wetted_area_m2", "lift_slope_per_rad",
                    "zero_lift_aoa_rad", "A", "B", "A2", "BA2",
                    "E2", "GAMMA_E_M_S2", "K_SOMIGLIANA", "TWO_OVER_A", "ONE_F_M", "TWO_F", "THREE_OVER_A2",
                    "OMEGA_IE_RAD_S", "ISA_H0_M", "ISA_DH_M")
#: what the kernel's inputs are, in order
INPUT_NAMES = ("t_s", "latitude_rad", "longitude_rad", "height_m", "speed_m_s", "flight_path_angle_rad",
               "heading_rad", "alpha_guess_rad")
#: what `GuidanceKernel.outputs` returns, in order (`PursuitGuidance.outputs`, then the leading point)
OUTPUT_NAMES = ("thrust_cmd_N", "alpha_cmd_rad", "bank_cmd_rad", "program_north_m", "program_east_m",
                "program_down_m", "target_distance_m", "leading_north_m", "leading_east_m", "leading_down_m")
N_OUTPUTS = len(OUTPUT_NAMES)
_DOUBLES = ctypes.POINTER(ctypes.c_double)


class GuidanceKernel:
    """The loaded library bound to one guidance law's parameters and program trajectory.

    Parameters
    ----------
    library : ctypes.CDLL
        The loaded kernel (`load`).
    params : navloop_models.guidance.GuidanceParameters
        The guidance and airframe parameters.
    program : navloop_models.guidance.ProgramTrajectory
        The program trajectory of `params.bc`.

    Attributes
    ----------
    path : str
        The library's file.
    params : navloop_models.guidance.GuidanceParameters
        The parameters bound (rebind with a new kernel when they change).
    """

    def __init__(self, library: ctypes.CDLL, params, program):
        self.path = library._name
        self.params = params
        af, bc = params.airframe, params.bc
        h0, dh, columns = atmosphere.isa_grid()  # the very floats the Python physics uses
        values = dict(earth.navigation_terms_constants(), **earth.geodetic_to_ecef_constants(), ISA_H0_M=h0,
                      ISA_DH_M=dh, duration_s=program.duration_s, lift_slope_per_rad=af.lift_slope_per_rad)
        for name, vec in (("r0", program.r0), ("rT", program.rT), ("v0", program.v0), ("vT", program.vT),
                          ("origin", program.origin_ecef),
                          ("target", earth.geodetic_to_ecef(bc.latitudeT_rad, bc.longitudeT_rad, bc.heightT_m))):
            values.update(zip((f"{name}_x", f"{name}_y", f"{name}_z"), vec))
        values.update({f"c_pe_{i}{j}": program.c_pe[i][j] for i in range(3) for j in range(3)})
        values.update({name: getattr(params, name) for name in
                       ("lead_time_s", "min_horizon_s", "alpha_min_rad", "alpha_max_rad", "bank_max_rad")})
        values.update({name: getattr(af, name) for name in
                       ("mass_kg", "engine_setting_angle_rad", "wetted_area_m2", "zero_lift_aoa_rad")})
        self._params = (ctypes.c_double * len(PARAMETER_LAYOUT))(*[float(values[n]) for n in PARAMETER_LAYOUT])
        drag = tuple(af.drag_coefficients)
        self._n_drag = len(drag)
        self._drag = (ctypes.c_double * max(1, self._n_drag))(*drag)
        self._n_isa = len(columns[0])
        self._isa = (ctypes.c_double * self._n_isa)(*columns[0])
        self._inputs = (ctypes.c_double * len(INPUT_NAMES))()
        self._out = (ctypes.c_double * N_OUTPUTS)()
        self._outputs = library.navloop_guidance_outputs

    def outputs(self, t: float, lat: float, lon: float, h: float, speed: float, fpa: float, heading: float,
                alpha_guess: float) -> list[float] | None:
        """`PursuitGuidance.outputs` in C, and the leading point: the values `OUTPUT_NAMES` lists,
        or None (a non-finite input, or where Python would raise).

        Parameters
        ----------
        t : float
            Time since the start, s.
        lat, lon : float
            Estimated geodetic latitude and longitude, rad.
        h : float
            Estimated height, m.
        speed : float
            Estimated speed V, m/s.
        fpa, heading : float
            Estimated flight-path angle and heading, rad.
        alpha_guess : float
            Start of the control law's Newton iteration (the last alpha command), rad.

        Returns
        -------
        list of float or None
            The outputs, or None: compute them in Python.
        """
        self._inputs[:] = (t, lat, lon, h, speed, fpa, heading, alpha_guess)
        if self._outputs(self._params, self._drag, self._n_drag, self._isa, self._n_isa, self._inputs, self._out):
            return None
        return self._out[:]


def _declare(library: ctypes.CDLL) -> None:
    # the hot entry point takes only arrays and ints: no argtypes, so that ctypes converts
    # nothing per call (~1 us a call); both return an int
    for name in ("navloop_guidance_outputs", "navloop_guidance_kernel_dist"):
        getattr(library, name).restype = ctypes.c_int
    library.navloop_guidance_kernel_dist.argtypes = (_DOUBLES, _DOUBLES, _DOUBLES)


def load(folder) -> tuple[ctypes.CDLL | None, str]:
    """The kernel library in `folder` (an FMU's resources/), or None; and one line saying which
    physics runs and why (`navloop_models.compiled.load_library`).

    Parameters
    ----------
    folder : str or pathlib.Path or None
        Where `KERNEL_FILE` is (None: nowhere).

    Returns
    -------
    (ctypes.CDLL or None, str)
        The library (bind it with `GuidanceKernel`), or None for the Python physics; the line.
    """
    expected = (len(PARAMETER_LAYOUT) * 100 + len(INPUT_NAMES)) * 100 + N_OUTPUTS
    return compiled.load_library(folder, KERNEL_FILE, "PursuitGuidance physics", ENV_VAR,
                                 "navloop_guidance_kernel_layout", expected, _declare)
