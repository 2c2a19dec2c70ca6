"""The IMUErrors FMU's compiled kernel: one `ImuErrorModel.step` in C, through ctypes.

`runtime/navloop_imu_errors_kernel.c` is the step of `navloop_models.imu_errors` (seed eq. (1)
with the drift of eq. (4) and the magnetic drift, noise, Gauss-Markov biases, the integrating
quantizer of eq. (2), the sensor temperature and its reading) written in C99 with the same
operations in the same order and CPython's own float semantics (`math.floor`, `round`), so that
its results equal the Python ones to the last bit (tests/unit/navloop_models/test_imu_errors_kernel.py,
and the 60-run campaign against the baseline).  `navloop build` compiles it with the system gcc
into `resources/libnavloop_imu_errors_kernel.so` of the IMUErrors FMU; the adapter loads it.

The random numbers stay numpy's: the model draws the standard normals with its Generator,
`NOISE_BLOCK_STEPS` steps of 15 (NOISE_ORDER) at a time into `ImuErrorsKernel.noise_block`, and
each step takes the next row.  numpy fills an array one `random_standard_normal` after the other
from the bit generator (`random_standard_normal_fill`), so a block of n steps holds exactly the
draws of n calls of ``standard_normal(15)``: the same draws in the same order
(tests/unit/navloop_models/test_imu_errors_kernel.py shows it).  The model's evolving state lives
in `ImuErrorsKernel.state`, which the model's attributes are views of.

The Python physics stays the reference and the fallback: without the library, with
``NAVLOOP_IMU_ERRORS_KERNEL=python`` (or ``NAVLOOP_KERNELS=python``), or when the library's layout
is not this module's, `load` returns None and says why; and a step the kernel declines (where
Python would raise) is run in Python on the same state and draws, which raises as before.
"""
from __future__ import annotations

import ctypes

import numpy as np

from navloop_models import compiled

__all__ = ["ENV_VAR", "ImuErrorsKernel", "IO_LAYOUT", "KERNEL_FILE", "load", "NOISE_BLOCK_STEPS", "PARAMETER_LAYOUT",
           "STATE_LAYOUT"]

#: the library's file name in the FMU's resources/ ("lib" prefix: never taken for a Python module)
KERNEL_FILE = "libnavloop_imu_errors_kernel.so"
#: ``NAVLOOP_IMU_ERRORS_KERNEL=python`` forces the pure-Python physics
ENV_VAR = "NAVLOOP_IMU_ERRORS_KERNEL"
#: what `params` holds, in order (the C file's enum P_*, checked through its layout number)
PARAMETER_LAYOUT = (("sensor_self_heating_K", "sensor_thermal_time_constant_s", "reference_temperature_degC")
                    + tuple(f"K[{i}][{j}]" for i in range(3) for j in range(10))
                    + tuple(f"mu[{i}][{j}]" for i in range(3) for j in range(3))
                    + tuple(f"gyro_misalignment_matrix[{i}][{j}]" for i in range(3) for j in range(3))
                    + tuple(f"accel_misalignment_matrix[{i}][{j}]" for i in range(3) for j in range(3))
                    + tuple(f"gyro_scale[{i}]" for i in range(3)) + tuple(f"accel_scale[{i}]" for i in range(3))
                    + tuple(f"accel_zero_offset_m_s2[{i}]" for i in range(3))
                    + ("gyro_angle_random_walk_rad_sqrt_s", "accel_velocity_random_walk_m_s_sqrt_s",
                       "gyro_quantum_rad", "accel_quantum_m_s", "gyro_bias_correlation_time_s",
                       "accel_bias_correlation_time_s", "gyro_bias_instability_rad_s", "accel_bias_instability_m_s2",
                       "magnetometer_noise_T", "temperature_resolution_degC"))
#: what `ImuErrorsKernel.state` holds (the C file's enum S_*)
STATE_LAYOUT = ("temperature_degC", "equilibrium_degC", "gyro_gm_x", "gyro_gm_y", "gyro_gm_z", "accel_gm_x",
                "accel_gm_y", "accel_gm_z", "gyro_residual_x", "gyro_residual_y", "gyro_residual_z",
                "accel_residual_x", "accel_residual_y", "accel_residual_z")
#: the step's input/output buffer (the C file's enum I_*, O_*)
IO_LAYOUT = (("dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z", "ambient_degC", "field_x", "field_y",
              "field_z", "dt_s")
             + ("dtheta_x_meas", "dtheta_y_meas", "dtheta_z_meas", "dv_x_meas", "dv_y_meas", "dv_z_meas",
                "temperature_reading_degC", "mag_x_meas", "mag_y_meas", "mag_z_meas", "field_x", "field_y", "field_z"))
#: steps of standard normals drawn at a time
NOISE_BLOCK_STEPS = 64
_N_INPUTS = 11
_N_NOISE = 15
_OUTPUTS = slice(_N_INPUTS, len(IO_LAYOUT))


class ImuErrorsKernel:
    """The loaded library bound to one model's parameters, with its state and step buffers.

    Parameters
    ----------
    library : ctypes.CDLL
        The loaded kernel (`load`).
    params : navloop_models.imu_errors.ImuErrorParameters
        The true error parameters.
    derived : dict
        What the model computes from them once: ``gyro_misalignment_matrix``,
        ``accel_misalignment_matrix`` (3 row tuples each), ``gyro_scale``, ``accel_scale`` (3 each).

    Attributes
    ----------
    path : str
        The library's file.
    state : ctypes array of float
        The model's evolving state (`STATE_LAYOUT`).
    noise_block : numpy.ndarray
        `NOISE_BLOCK_STEPS` rows of 15 standard normals, one row a step (fill it with
        ``standard_normal(out=...)``).

    Raises
    ------
    ValueError
        `params` and `derived` do not give one value per `PARAMETER_LAYOUT` name.
    """

    def __init__(self, library: ctypes.CDLL, params, derived: dict):
        self.path = library._name
        values = [params.sensor_self_heating_K, params.sensor_thermal_time_constant_s,
                  params.reference_temperature_degC]
        values += [k for row in params.gyro_thermal_coefficients_rad_s for k in row]
        values += [m for row in params.gyro_magnetic_sensitivity_rad_s_per_T for m in row]
        values += [m for row in derived["gyro_misalignment_matrix"] for m in row]
        values += [m for row in derived["accel_misalignment_matrix"] for m in row]
        values += [*derived["gyro_scale"], *derived["accel_scale"], *params.accel_zero_offset_m_s2]
        values += [getattr(params, name) for name in PARAMETER_LAYOUT[-10:]]
        if len(values) != len(PARAMETER_LAYOUT):
            raise ValueError(f"{len(values)} parameters for a layout of {len(PARAMETER_LAYOUT)}")
        self._params = (ctypes.c_double * len(PARAMETER_LAYOUT))(*[float(v) for v in values])
        self.state = (ctypes.c_double * len(STATE_LAYOUT))()
        self._io = (ctypes.c_double * len(IO_LAYOUT))()
        self.noise_block = np.empty((NOISE_BLOCK_STEPS, _N_NOISE))
        base, row_bytes = self.noise_block.ctypes.data, self.noise_block.strides[0]
        self._rows = [ctypes.c_void_p(base + i * row_bytes) for i in range(NOISE_BLOCK_STEPS)]
        self._step = library.navloop_imu_errors_step

    def view(self, first: int, n: int):
        """`n` consecutive elements of `state` from `first`, as a ctypes array sharing its memory.

        Parameters
        ----------
        first : int
            Index in `STATE_LAYOUT`.
        n : int
            How many.

        Returns
        -------
        ctypes array of float
            The view (item assignment writes the state).
        """
        return (ctypes.c_double * n).from_buffer(self.state, first * ctypes.sizeof(ctypes.c_double))

    def set_inputs(self, dtheta_b, dv_b, ambient_temperature_degC, field_body_T, dt_s) -> None:
        """Put one step's inputs into the step buffer.

        Parameters
        ----------
        dtheta_b, dv_b : sequence of 3 float
            Ideal increments, rad and m/s.
        ambient_temperature_degC : float
            Ambient temperature, degC.
        field_body_T : sequence of 3 float
            Field along the body axes, T.
        dt_s : float
            Step length, s.
        """
        self._io[0:_N_INPUTS] = (dtheta_b[0], dtheta_b[1], dtheta_b[2], dv_b[0], dv_b[1], dv_b[2],
                                 ambient_temperature_degC, field_body_T[0], field_body_T[1], field_body_T[2], dt_s)

    def step(self, row: int) -> tuple[int, list[float]]:
        """Run the step on the buffer's inputs with the standard normals of `noise_block` row
        `row`; the state advances in place.

        Parameters
        ----------
        row : int
            The step's row of `noise_block`.

        Returns
        -------
        (int, list of float)
            0 and the 13 outputs (measured dtheta, dv, temperature reading, magnetometer reading,
            field); 2 and the outputs with the temperature reading invalid (round() would raise);
            1 and [] where Python would raise (state untouched: run the Python step).
        """
        code = self._step(self._params, self.state, self._io, self._rows[row])
        return code, (self._io[_OUTPUTS] if code != 1 else [])


def _declare(library: ctypes.CDLL) -> None:
    # the hot entry point takes only arrays: no argtypes, so that ctypes converts nothing per call
    n = ctypes.c_int
    d = ctypes.c_double
    doubles = ctypes.POINTER(ctypes.c_double)
    for name in ("navloop_imu_errors_kernel_layout", "navloop_imu_errors_step", "navloop_imu_errors_kernel_quantize",
                 "navloop_imu_errors_kernel_round"):
        getattr(library, name).restype = n
    library.navloop_imu_errors_kernel_layout.argtypes = ()
    library.navloop_imu_errors_kernel_quantize.argtypes = (d, d, d, doubles)
    library.navloop_imu_errors_kernel_round.argtypes = (d, doubles)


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
        The library (bind it with `ImuErrorsKernel`), or None for the Python physics; the line.
    """
    expected = ((len(PARAMETER_LAYOUT) * 100 + len(STATE_LAYOUT)) * 100 + len(IO_LAYOUT)) * 100 + _N_NOISE
    return compiled.load_library(folder, KERNEL_FILE, "IMUErrors physics", ENV_VAR, "navloop_imu_errors_kernel_layout",
                                 expected, _declare)
