"""The Aircraft's compiled kernel: `AircraftModel.derivatives` and `step` in C, through ctypes.

`runtime/navloop_aircraft_kernel.c` is the RK4 step of `navloop_models.aircraft` (seed eq. (17)
over the rotating WGS-84 Earth) written in C99 with the same operations in the same order and
the same libm functions CPython calls (its head lists the rules), so that its results are equal
to the Python ones to the last bit (tests/unit/navloop_models/test_aircraft_kernel.py, and the
60-run campaign against the baseline).  `navloop build` compiles it with the system gcc into
`resources/libnavloop_aircraft_kernel.so` of the Aircraft FMU; the adapter loads it from there.

The Python physics stays the reference and the fallback: without the library (no gcc at build
time, another platform), with ``NAVLOOP_AIRCRAFT_KERNEL=python`` (or ``NAVLOOP_KERNELS=python``) in the environment, or when the
library's parameter layout is not this module's, `load` returns None and says why; and a step the
kernel declines (where Python would raise: a division by zero, a math domain error) is run in
Python, which raises as before.
"""
from __future__ import annotations

import ctypes

from navloop_models import atmosphere, compiled, earth

__all__ = ["AircraftKernel", "ENV_VAR", "KERNEL_FILE", "load", "N_OUTPUTS", "OUTPUT_NAMES", "PARAMETER_LAYOUT"]

#: the library's file name in the FMU's resources/ ("lib" prefix: never taken for a Python module)
KERNEL_FILE = "libnavloop_aircraft_kernel.so"
#: ``NAVLOOP_AIRCRAFT_KERNEL=python`` forces the pure-Python physics
ENV_VAR = "NAVLOOP_AIRCRAFT_KERNEL"
#: what `params` holds, in order (the C file's enum P_*, checked through its layout number)
PARAMETER_LAYOUT = ("wetted_area_m2", "lift_slope_per_rad", "zero_lift_aoa_rad", "drag_a0", "drag_a1", "drag_a2",
                    "drag_a3", "drag_a4", "drag_a5", "engine_setting_angle_rad", "mass_kg", "thrust_max_N",
                    "alpha_min_rad", "alpha_max_rad", "bank_max_rad", "thrust_time_constant_s",
                    "alpha_natural_frequency_rad_s", "alpha_damping_ratio", "bank_natural_frequency_rad_s",
                    "bank_damping_ratio", "internal_step_s",
                    "E2", "A_M", "A_ONE_MINUS_E2", "GAMMA_E_M_S2", "K_SOMIGLIANA", "TWO_OVER_A", "ONE_F_M", "TWO_F",
                    "THREE_OVER_A2", "OMEGA_IE_RAD_S", "ISA_H0_M", "ISA_DH_M", "bay_setpoint_degC",
                    "bay_outside_coupling")
#: what `AircraftKernel.outputs` returns, in order (`AircraftModel.outputs`)
OUTPUT_NAMES = ("speed_m_s", "flight_path_angle_rad", "heading_rad", "yaw_rad", "pitch_rad", "roll_rad",
                "outside_air_temperature_degC", "ambient_temperature_degC", "static_pressure_Pa",
                "barometric_height_m", "mag_x_T", "mag_y_T", "mag_z_T")
N_OUTPUTS = len(OUTPUT_NAMES)
_N_STATE = 17
_DOUBLES = ctypes.POINTER(ctypes.c_double)




class AircraftKernel:
    """The loaded library bound to one aircraft's parameters.

    Parameters
    ----------
    library : ctypes.CDLL
        The loaded kernel (`load`).
    params : navloop_models.aircraft.AircraftParameters
        The aircraft (its airframe, actuator responses and RK4 sub-step).

    Attributes
    ----------
    path : str
        The library's file.
    """

    def __init__(self, library: ctypes.CDLL, params):
        self.path = library._name
        af = params.airframe
        h0, dh, columns = atmosphere.isa_grid()  # the very floats the Python physics uses
        values = dict(earth.navigation_terms_constants(), ISA_H0_M=h0, ISA_DH_M=dh, **{name: getattr(af, name) for name in
                                       ("wetted_area_m2", "lift_slope_per_rad", "zero_lift_aoa_rad",
                                        "engine_setting_angle_rad", "mass_kg")})
        values.update(zip(("drag_a0", "drag_a1", "drag_a2", "drag_a3", "drag_a4", "drag_a5"),
                          tuple(af.drag_coefficients)))
        values.update({name: getattr(params, name) for name in PARAMETER_LAYOUT if hasattr(params, name)})
        self._params = (ctypes.c_double * len(PARAMETER_LAYOUT))(*[float(values[n]) for n in PARAMETER_LAYOUT])
        self._n = len(columns[0])
        self._isa = (ctypes.c_double * (3 * self._n))(*columns[0], *columns[1], *columns[2])
        self._field = (ctypes.c_double * 3)()
        self._outputs_buf = (ctypes.c_double * N_OUTPUTS)()
        self._state = (ctypes.c_double * _N_STATE)()
        self._x = (ctypes.c_double * _N_STATE)()
        self._out = (ctypes.c_double * _N_STATE)()
        self._cmd = (ctypes.c_double * 3)()
        self._inputs = (ctypes.c_double * 7)()
        self._step = library.navloop_aircraft_step
        self._derivatives = library.navloop_aircraft_derivatives
        self._outputs = library.navloop_aircraft_outputs

    def step(self, state: list[float], h: float, thrust_cmd: float, alpha_cmd: float, bank_cmd: float,
             field_ned_T) -> tuple:
        """`AircraftModel.step`'s RK4 on `state`, then `outputs` of the new state, in one call.

        Parameters
        ----------
        state : list of float
            The 17 state elements (`AircraftModel.state`); not changed.
        h : float
            Step length, s.
        thrust_cmd, alpha_cmd, bank_cmd : float
            Commands, N and rad.
        field_ned_T : (float, float, float)
            The IGRF field in NED axes for the outputs, T.

        Returns
        -------
        (list of float or None, list of float or None)
            The state after the step (IMU quadratures over it) and its outputs (`OUTPUT_NAMES`);
            (None, None) where Python would raise (run the Python step), (state, None) where only
            the outputs were declined.
        """
        buf = self._state
        buf[:] = state
        self._inputs[:] = (h, thrust_cmd, alpha_cmd, bank_cmd, *field_ned_T)
        code = self._step(self._params, self._isa, self._n, buf, self._inputs, self._outputs_buf)
        if code == 1:
            return None, None
        return buf[:], (self._outputs_buf[:] if code == 0 else None)

    def outputs(self, state: list[float], field_ned_T) -> list[float] | None:
        """`AircraftModel.outputs` in C: the values `OUTPUT_NAMES` lists, or None (a non-finite
        element, or where Python would raise).

        Parameters
        ----------
        state : list of float
            The 17 state elements.
        field_ned_T : (float, float, float)
            The IGRF field in NED axes, T.

        Returns
        -------
        list of float or None
            The outputs, or None: compute them in Python.
        """
        self._state[:] = state
        self._field[:] = field_ned_T
        if self._outputs(self._params, self._isa, self._n, self._state, self._field, self._outputs_buf):
            return None
        return self._outputs_buf[:]

    def derivatives(self, x: list[float], cmd: tuple[float, float, float]) -> list[float] | None:
        """`AircraftModel.derivatives` in C: d/dt of `x`, or None where Python would raise.

        Parameters
        ----------
        x : list of float
            State, laid out as `AircraftModel.state`.
        cmd : (float, float, float)
            Commanded thrust (N), angle of attack and bank (rad).

        Returns
        -------
        list of float or None
            d/dt of each state element, or None.
        """
        self._x[:] = x
        self._cmd[:] = cmd
        if self._derivatives(self._params, self._isa, self._n, self._x, self._cmd, self._out):
            return None
        return self._out[:]


def _declare(library: ctypes.CDLL) -> None:
    # the hot entry points take only arrays and an int: no argtypes, so that ctypes converts
    # nothing per call (a call costs ~1 us instead of ~2-3 us); they all return an int
    n = ctypes.c_int
    d = ctypes.c_double
    for name in ("navloop_aircraft_kernel_layout", "navloop_aircraft_step", "navloop_aircraft_outputs",
                 "navloop_aircraft_derivatives", "navloop_aircraft_kernel_hypot", "navloop_aircraft_kernel_square"):
        getattr(library, name).restype = n
    library.navloop_aircraft_kernel_layout.argtypes = ()
    library.navloop_aircraft_kernel_hypot.argtypes = (d, d, _DOUBLES)
    library.navloop_aircraft_kernel_square.argtypes = (d, _DOUBLES)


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
        The library (bind it with `AircraftKernel`), or None for the Python physics; the line.
    """
    expected = (len(PARAMETER_LAYOUT) * 100 + _N_STATE) * 100 + N_OUTPUTS
    return compiled.load_library(folder, KERNEL_FILE, "Aircraft physics", ENV_VAR, "navloop_aircraft_kernel_layout",
                                 expected, _declare)
