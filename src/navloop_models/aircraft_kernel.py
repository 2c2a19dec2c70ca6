"""The Aircraft's compiled kernel: `AircraftModel.derivatives` and `step` in C, through ctypes.

`runtime/navloop_aircraft_kernel.c` is the RK4 step of `navloop_models.aircraft` (seed eq. (17)
over the rotating WGS-84 Earth) written in C99 with the same operations in the same order and
the same libm functions CPython calls (its head lists the rules), so that its results are equal
to the Python ones to the last bit (tests/unit/navloop_models/test_aircraft_kernel.py, and the
60-run campaign against the baseline).  `navloop build` compiles it with the system gcc into
`resources/libnavloop_aircraft_kernel.so` of the Aircraft FMU; the adapter loads it from there.

The Python physics stays the reference and the fallback: without the library (no gcc at build
time, another platform), with ``NAVLOOP_AIRCRAFT_KERNEL=python`` in the environment, or when the
library's parameter layout is not this module's, `load` returns None and says why; and a step the
kernel declines (where Python would raise: a division by zero, a math domain error) is run in
Python, which raises as before.
"""
from __future__ import annotations

import ctypes
import os
from pathlib import Path

from navloop_models import atmosphere, earth

__all__ = ["AircraftKernel", "ENV_VAR", "KERNEL_FILE", "load", "PARAMETER_LAYOUT"]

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
                    "THREE_OVER_A2", "OMEGA_IE_RAD_S", "ISA_H0_M", "ISA_DH_M")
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
        h0, dh, density = atmosphere.density_grid()  # the very floats the Python physics uses
        values = dict(earth.navigation_terms_constants(), ISA_H0_M=h0, ISA_DH_M=dh, **{name: getattr(af, name) for name in
                                       ("wetted_area_m2", "lift_slope_per_rad", "zero_lift_aoa_rad",
                                        "engine_setting_angle_rad", "mass_kg")})
        values.update(zip(("drag_a0", "drag_a1", "drag_a2", "drag_a3", "drag_a4", "drag_a5"),
                          tuple(af.drag_coefficients)))
        values.update({name: getattr(params, name) for name in PARAMETER_LAYOUT if hasattr(params, name)})
        self._params = (ctypes.c_double * len(PARAMETER_LAYOUT))(*[float(values[n]) for n in PARAMETER_LAYOUT])
        self._density = (ctypes.c_double * len(density))(*density)
        self._n = len(density)
        self._state = (ctypes.c_double * _N_STATE)()
        self._x = (ctypes.c_double * _N_STATE)()
        self._out = (ctypes.c_double * _N_STATE)()
        self._cmd = (ctypes.c_double * 3)()
        self._step = library.navloop_aircraft_step
        self._derivatives = library.navloop_aircraft_derivatives

    def step(self, state: list[float], h: float, thrust_cmd: float, alpha_cmd: float, bank_cmd: float):
        """`AircraftModel.step`'s RK4 on `state`: the new state, or None where Python would raise.

        Parameters
        ----------
        state : list of float
            The 17 state elements (`AircraftModel.state`); not changed.
        h : float
            Step length, s.
        thrust_cmd, alpha_cmd, bank_cmd : float
            Commands, N and rad.

        Returns
        -------
        list of float or None
            The state after the step (IMU quadratures over it), or None: run the Python step.
        """
        buf = self._state
        buf[:] = state
        if self._step(self._params, self._density, self._n, buf, h, thrust_cmd, alpha_cmd, bank_cmd):
            return None
        return buf[:]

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
        if self._derivatives(self._params, self._density, self._n, self._x, self._cmd, self._out):
            return None
        return self._out[:]


def _declare(library: ctypes.CDLL) -> None:
    n = ctypes.c_int
    d = ctypes.c_double
    library.navloop_aircraft_kernel_layout.restype = n
    library.navloop_aircraft_kernel_layout.argtypes = ()
    library.navloop_aircraft_step.restype = n
    library.navloop_aircraft_step.argtypes = (_DOUBLES, _DOUBLES, n, _DOUBLES, d, d, d, d)
    library.navloop_aircraft_derivatives.restype = n
    library.navloop_aircraft_derivatives.argtypes = (_DOUBLES, _DOUBLES, n, _DOUBLES, _DOUBLES, _DOUBLES)
    library.navloop_aircraft_kernel_hypot.restype = n
    library.navloop_aircraft_kernel_hypot.argtypes = (d, d, _DOUBLES)
    library.navloop_aircraft_kernel_square.restype = n
    library.navloop_aircraft_kernel_square.argtypes = (d, _DOUBLES)


def load(folder) -> tuple[ctypes.CDLL | None, str]:
    """The kernel library in `folder` (an FMU's resources/), or None; and one line saying which
    physics runs and why.

    Parameters
    ----------
    folder : str or pathlib.Path or None
        Where `KERNEL_FILE` is (None: nowhere).

    Returns
    -------
    (ctypes.CDLL or None, str)
        The library (bind it with `AircraftKernel`), or None for the Python physics; the line.
    """
    if os.environ.get(ENV_VAR, "").strip().lower() == "python":
        return None, f"Aircraft physics: pure Python ({ENV_VAR}=python)"
    path = Path(folder) / KERNEL_FILE if folder is not None else None
    if path is None or not path.is_file():
        return None, f"Aircraft physics: pure Python (no compiled kernel {KERNEL_FILE} in the FMU's resources)"
    try:
        library = ctypes.CDLL(str(path))
        _declare(library)
        layout = library.navloop_aircraft_kernel_layout()
    except (OSError, AttributeError) as exc:
        return None, f"Aircraft physics: pure Python ({KERNEL_FILE} does not load here: {exc})"
    expected = len(PARAMETER_LAYOUT) * 100 + _N_STATE
    if layout != expected:
        return None, f"Aircraft physics: pure Python ({KERNEL_FILE} has layout {layout}, this code {expected})"
    return library, f"Aircraft physics: compiled kernel ({KERNEL_FILE}, C, bit-identical to the Python reference)"
