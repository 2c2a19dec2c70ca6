"""The Compensator FMU's compiled kernel: one `CompensatorModel.step` in C, through ctypes.

`runtime/navloop_compensator_kernel.c` is the step of `navloop_models.compensator` (the filtered
derivative of the temperature reading with its plausibility gate, then the inverse of seed
eq. (1) with the estimated drift of eq. (4) and the magnetic drift) written in C99 with the same
operations in the same order and CPython's float semantics, so that its results equal the Python
ones to the last bit (tests/unit/navloop_models/test_compensator_kernel.py, and the 60-run
campaign against the baseline).  `navloop build` compiles it with the system gcc into
`resources/libnavloop_compensator_kernel.so` of the Compensator FMU; the adapter loads it.  The
rate filter's state lives in `CompensatorKernel.state`, which the model's estimator's attributes
are views of.

The Python physics stays the reference and the fallback: without the library, with
``NAVLOOP_COMPENSATOR_KERNEL=python`` (or ``NAVLOOP_KERNELS=python``), or when the library's
layout is not this module's, `load` returns None and says why; and a step the kernel declines
(where Python would raise) is run in Python on the same state, which raises as before.
"""
from __future__ import annotations

import ctypes

from navloop_models import compiled

__all__ = ["CompensatorKernel", "ENV_VAR", "IO_LAYOUT", "KERNEL_FILE", "load", "PARAMETER_LAYOUT", "STATE_LAYOUT"]

#: the library's file name in the FMU's resources/ ("lib" prefix: never taken for a Python module)
KERNEL_FILE = "libnavloop_compensator_kernel.so"
#: ``NAVLOOP_COMPENSATOR_KERNEL=python`` forces the pure-Python physics
ENV_VAR = "NAVLOOP_COMPENSATOR_KERNEL"
#: what `params` holds, in order (the C file's enum P_*, checked through its layout number)
PARAMETER_LAYOUT = (("reference_temperature_degC",)
                    + tuple(f"K[{i}][{j}]" for i in range(3) for j in range(10))
                    + tuple(f"mu[{i}][{j}]" for i in range(3) for j in range(3))
                    + tuple(f"gyro_a[{i}][{j}]" for i in range(3) for j in range(3))
                    + tuple(f"accel_a[{i}][{j}]" for i in range(3) for j in range(3))
                    + tuple(f"gyro_scale[{i}]" for i in range(3)) + tuple(f"accel_scale[{i}]" for i in range(3))
                    + tuple(f"accel_zero_offset_m_s2[{i}]" for i in range(3)))
#: what `CompensatorKernel.state` holds (the C file's enum S_*; a *_set flag is 1.0 where the
#: value is not None)
STATE_LAYOUT = ("filtered_set", "filtered_degC", "last_set", "last_degC", "rate_degC_s", "restarts",
                "time_constant_s", "jump_limit_degC")
#: the step's input/output buffer (the C file's enum I_*, O_*)
IO_LAYOUT = ("dtheta_x_meas", "dtheta_y_meas", "dtheta_z_meas", "dv_x_meas", "dv_y_meas", "dv_z_meas",
             "temperature_reading_degC", "field_x", "field_y", "field_z", "dt_s", "gyro_compensation",
             "accel_compensation", "dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z", "rate_degC_s")
_N_INPUTS = 13
_OUTPUTS = slice(_N_INPUTS, len(IO_LAYOUT))


class CompensatorKernel:
    """The loaded library bound to one model's estimates, with its state and step buffers.

    Parameters
    ----------
    library : ctypes.CDLL
        The loaded kernel (`load`).
    params : navloop_models.compensator.CompensatorParameters
        The calibration estimates.
    derived : dict
        What the model computes from them once: ``gyro_a``, ``accel_a`` (3 row tuples each),
        ``gyro_scale``, ``accel_scale`` (3 each).

    Attributes
    ----------
    path : str
        The library's file.
    params : navloop_models.compensator.CompensatorParameters
        The estimates the kernel holds (`rebind` to others).
    state : ctypes array of float
        The rate filter's state (`STATE_LAYOUT`).

    Raises
    ------
    ValueError
        `params` and `derived` do not give one value per `PARAMETER_LAYOUT` name.
    """

    def __init__(self, library: ctypes.CDLL, params, derived: dict):
        self.path = library._name
        self._derived = derived
        self._params = (ctypes.c_double * len(PARAMETER_LAYOUT))()
        self.rebind(params)
        self.state = (ctypes.c_double * len(STATE_LAYOUT))()
        self._io = (ctypes.c_double * len(IO_LAYOUT))()
        self._step = library.navloop_compensator_step

    def rebind(self, params) -> None:
        """Hold the estimates of `params` (the model's `params` was replaced); the derived
        matrices and scales stay those of the model, as the Python model keeps them.

        Parameters
        ----------
        params : navloop_models.compensator.CompensatorParameters
            The estimates.

        Raises
        ------
        ValueError
            They do not fill `PARAMETER_LAYOUT` (not 3 x 10 coefficients, 3 x 3 sensitivities).
        """
        d = self._derived
        values = [params.reference_temperature_degC]
        values += [k for row in params.gyro_thermal_coefficients_rad_s for k in row]
        values += [m for row in params.gyro_magnetic_sensitivity_rad_s_per_T for m in row]
        values += [m for row in d["gyro_a"] for m in row] + [m for row in d["accel_a"] for m in row]
        values += [*d["gyro_scale"], *d["accel_scale"], *params.accel_zero_offset_m_s2]
        if len(values) != len(PARAMETER_LAYOUT):
            raise ValueError(f"{len(values)} parameters for a layout of {len(PARAMETER_LAYOUT)}")
        self._params[:] = [float(v) for v in values]
        self.params = params

    def step(self, dtheta_meas, dv_meas, temperature_reading_degC, field_reading_T, dt_s, gyro_compensation,
             accel_compensation) -> list[float] | None:
        """Run one step; the rate filter advances in place.

        Parameters
        ----------
        dtheta_meas, dv_meas : sequence of 3 float
            Measured increments, rad and m/s.
        temperature_reading_degC : float
            Temperature reading, degC.
        field_reading_T : sequence of 3 float
            Magnetometer reading, T.
        dt_s : float
            Step length, s.
        gyro_compensation, accel_compensation : bool
            The switches.

        Returns
        -------
        list of float or None
            Compensated dtheta (rad), dv (m/s) and the rate estimate (degC/s); None where Python
            would raise (state untouched: run the Python step).
        """
        self._io[0:_N_INPUTS] = (dtheta_meas[0], dtheta_meas[1], dtheta_meas[2], dv_meas[0], dv_meas[1], dv_meas[2],
                                 temperature_reading_degC, field_reading_T[0], field_reading_T[1], field_reading_T[2],
                                 dt_s, 1.0 if gyro_compensation else 0.0, 1.0 if accel_compensation else 0.0)
        if self._step(self._params, self.state, self._io):
            return None
        return self._io[_OUTPUTS]


def _declare(library: ctypes.CDLL) -> None:
    # the hot entry point takes only arrays: no argtypes, so that ctypes converts nothing per call
    for name in ("navloop_compensator_kernel_layout", "navloop_compensator_step"):
        getattr(library, name).restype = ctypes.c_int
    library.navloop_compensator_kernel_layout.argtypes = ()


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
        The library (bind it with `CompensatorKernel`), or None for the Python physics; the line.
    """
    expected = (len(PARAMETER_LAYOUT) * 100 + len(STATE_LAYOUT)) * 100 + len(IO_LAYOUT)
    return compiled.load_library(folder, KERNEL_FILE, "Compensator physics", ENV_VAR,
                                 "navloop_compensator_kernel_layout", expected, _declare)
