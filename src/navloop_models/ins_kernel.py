"""The StrapdownINS's compiled kernel: `StrapdownINS.step` and `outputs` in C, through ctypes.

`runtime/navloop_ins_kernel.c` is the update of `navloop_models.strapdown_ins` (Savage's strapdown
algorithm with the baro-inertial vertical channel, seed fig. 6 block 5) and the values the FMU
publishes, written in C99 with the same operations in the same order and the same libm functions
CPython calls (the rules of runtime/navloop_aircraft_kernel.c's head), so that its results equal
the Python ones to the last bit (tests/unit/navloop_models/test_ins_kernel.py, and the 60-run
campaign against the baseline).  `navloop build` compiles it with the system gcc into
`resources/libnavloop_ins_kernel.so` of the StrapdownINS FMU; the adapter loads it from there.

The kernel keeps no state: `StrapdownINS` hands its whole state in with every step and takes the
new one back, so the Python object stays the one source of truth (FMU reset, a restored FMU
state, a step run in Python).  The Python physics stays the reference and the fallback: without
the library, with ``NAVLOOP_INS_KERNEL=python`` (or ``NAVLOOP_KERNELS=python``) in the
environment, or when the library's layout is not this module's, `load` returns None and says why;
a step the kernel declines (where Python would raise: a division by zero, a math domain error) is
run in Python, which raises as before.
"""
from __future__ import annotations

import ctypes
import struct

from navloop_models import compiled, earth

__all__ = ["ENV_VAR", "INSKernel", "KERNEL_FILE", "load", "N_OUTPUTS", "N_STATE", "OUTPUT_NAMES",
           "PARAMETER_LAYOUT", "STATE_LAYOUT"]

#: the library's file name in the FMU's resources/ ("lib" prefix: never taken for a Python module)
KERNEL_FILE = "libnavloop_ins_kernel.so"
#: ``NAVLOOP_INS_KERNEL=python`` forces the pure-Python physics
ENV_VAR = "NAVLOOP_INS_KERNEL"
#: what `params` holds, in order (the C file's enum P_*): the Earth's floats, then the loop gains
PARAMETER_LAYOUT = ("E2", "A_M", "OMEGA_IE_RAD_S", "GAMMA_E_M_S2", "K_SOMIGLIANA", "TWO_OVER_A", "ONE_F_M", "TWO_F",
                    "THREE_OVER_A2", "vertical_gain_k1_1_s", "vertical_gain_k2_1_s2", "vertical_gain_k3_1_s3")
#: what the state array holds, in order (the C file's enum S_*; flags are 0.0 or 1.0)
STATE_LAYOUT = ("latitude_rad", "longitude_rad", "height_m", "v_n_m_s", "v_e_m_s", "v_d_m_s", "q_w", "q_x", "q_y",
                "q_z", "vertical_accel_correction_m_s2", "time_s", "has_previous_increments", "dtheta_x_prev_rad",
                "dtheta_y_prev_rad", "dtheta_z_prev_rad", "dv_x_prev_m_s", "dv_y_prev_m_s", "dv_z_prev_m_s",
                "has_previous_state", "latitude_prev_rad", "height_prev_m", "v_n_prev_m_s", "v_e_prev_m_s",
                "v_d_prev_m_s", "dt_prev_s")
N_STATE = len(STATE_LAYOUT)
#: what the kernel's outputs are, in order (`StrapdownINS.outputs`)
OUTPUT_NAMES = ("speed_m_s", "flight_path_angle_rad", "heading_rad", "yaw_rad", "pitch_rad", "roll_rad")
N_OUTPUTS = len(OUTPUT_NAMES)
_N_INPUTS = 8  # dt, dtheta (3), dv (3), barometric height
# the step's one array: state | outputs | inputs, packed and unpacked with one struct call each
# (a third of the cost of ctypes' slice assignment and read)
_IO = struct.Struct(f"{N_STATE + N_OUTPUTS + _N_INPUTS}d")
_STATE_AND_OUTPUTS = struct.Struct(f"{N_STATE + N_OUTPUTS}d")
_INPUTS = struct.Struct(f"{_N_INPUTS}d")
_INPUTS_OFFSET = (N_STATE + N_OUTPUTS) * struct.calcsize("d")  # bytes before the inputs in the array
_NO_OUTPUTS = (0.0,) * N_OUTPUTS


class INSKernel:
    """The loaded library bound to one INS's parameters (the vertical-loop gains).

    Parameters
    ----------
    library : ctypes.CDLL
        The loaded kernel (`load`).
    params : navloop_models.strapdown_ins.INSParameters
        The INS (only its gains enter the kernel; the initial state is the caller's).

    Attributes
    ----------
    path : str
        The library's file.
    params : INSParameters
        As given.
    """

    def __init__(self, library: ctypes.CDLL, params):
        self.path = library._name
        self.params = params
        values = dict(earth.navigation_terms_constants(), **{name: getattr(params, name) for name in
                                                            PARAMETER_LAYOUT if hasattr(params, name)})
        self._params = (ctypes.c_double * len(PARAMETER_LAYOUT))(*[float(values[n]) for n in PARAMETER_LAYOUT])
        self._io = (ctypes.c_double * (N_STATE + N_OUTPUTS + _N_INPUTS))()
        self._pack = _IO.pack_into
        self._pack_inputs = _INPUTS.pack_into
        self._unpack = _STATE_AND_OUTPUTS.unpack_from
        self._state = (ctypes.c_double * N_STATE)()  # for `outputs` alone
        self._out = (ctypes.c_double * N_OUTPUTS)()
        self._step = library.navloop_ins_step
        self._outputs = library.navloop_ins_outputs

    def step(self, state, dt: float, dtheta_b, dv_b, barometric_height_m: float) -> tuple:
        """`StrapdownINS.step` on `state`, then the outputs of the new state, in one call.

        Parameters
        ----------
        state : sequence of float or None
            The state, laid out as `STATE_LAYOUT`; not changed.  None: the state the last call
            returned (the kernel's array still holds it), which the caller must know unchanged.
        dt : float
            Interval length, s.
        dtheta_b : sequence of 3 float
            Angle increments over the interval, body axes, rad.
        dv_b : sequence of 3 float
            Velocity increments over the interval, body axes, m/s.
        barometric_height_m : float
            Barometric height at the end of the interval, m.

        Returns
        -------
        (tuple of float or None, bool)
            The new state followed by its outputs (`OUTPUT_NAMES`), and whether the outputs are
            there; (None, False) where Python would raise (run the Python step), (state and
            outputs, False) where only the outputs were declined (their slots hold nothing).
        """
        io = self._io
        if state is None:
            self._pack_inputs(io, _INPUTS_OFFSET, dt, *dtheta_b, *dv_b, barometric_height_m)
        else:
            self._pack(io, 0, *state, *_NO_OUTPUTS, dt, *dtheta_b, *dv_b, barometric_height_m)
        code = self._step(self._params, io)
        if code == 1:
            return None, False
        return self._unpack(io), code == 0

    def outputs(self, velocity_ned_m_s, q_nb) -> list[float] | None:
        """`StrapdownINS.outputs` in C: the values `OUTPUT_NAMES` lists, or None (a non-finite
        velocity or quaternion element, or where Python would raise).

        Parameters
        ----------
        velocity_ned_m_s : sequence of 3 float
            NED velocity, m/s.
        q_nb : sequence of 4 float
            Attitude quaternion, body to NED, (w, x, y, z).

        Returns
        -------
        list of float or None
            The outputs, or None: compute them in Python.
        """
        self._state[3:10] = (*velocity_ned_m_s, *q_nb)  # the only elements the outputs read
        if self._outputs(self._state, self._out):
            return None
        return self._out[:]


def _declare(library: ctypes.CDLL) -> None:
    # the hot entry points take only arrays: no argtypes, so that ctypes converts nothing per call
    for name in ("navloop_ins_kernel_layout", "navloop_ins_step", "navloop_ins_outputs"):
        getattr(library, name).restype = ctypes.c_int
    library.navloop_ins_kernel_layout.argtypes = ()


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
        The library (bind it with `INSKernel`), or None for the Python physics; the line.
    """
    expected = ((len(PARAMETER_LAYOUT) * 100 + N_STATE) * 100 + N_OUTPUTS) * 100 + _N_INPUTS
    return compiled.load_library(folder, KERNEL_FILE, "StrapdownINS physics", ENV_VAR, "navloop_ins_kernel_layout",
                                 expected, _declare)
