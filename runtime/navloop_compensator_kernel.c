/*
 * navloop_compensator_kernel.c -- one step of the Compensator FMU in C99.
 *
 * A compiled copy of `CompensatorModel.step` (src/navloop_models/compensator.py): the filtered
 * derivative of the temperature reading with its plausibility gate (`TemperatureRateEstimator
 * .update`), then the inverse of seed eq. (1) with the estimated drift of eq. (4) and the magnetic
 * drift of DIGEST section 4 (`CompensatorModel.compensate`), which stay the reference and the
 * fallback.  `navloop build` compiles it with the Aircraft kernel's flags
 * (navloop/authoring/build_kernel.py) into resources/libnavloop_compensator_kernel.so of the
 * Compensator FMU; navloop_models/compensator_kernel.py loads it with ctypes.
 *
 * The rules of runtime/navloop_aircraft_kernel.c's head hold here: the Python expressions with the
 * same operations in the same order, no contraction, CPython's float semantics (navloop_pyfloat.h:
 * a division by zero raises; libm's expm1 through math_1, whose overflow raises).
 *
 * The rate filter's state lives in `state` (layout S_*), a buffer the Python model owns and its
 * estimator's attributes are views of.  A step either runs to the end and commits the state, or
 * returns K_PYTHON with the state untouched (where Python would raise); the caller then runs the
 * Python step on the same state, which raises as it always did.
 */
#include <math.h>

#include "navloop_pyfloat.h"
#include "navloop_thermal.h"

#define KERNEL_EXPORT __attribute__((visibility("default")))

/* layout of `params` (navloop_models/compensator_kernel.py, PARAMETER_LAYOUT, the same order) */
enum {
    P_T0,
    P_K,                    /* 3 x 10 estimated eq. (4) coefficients, row by row (TERM_NAMES order) */
    P_MU = P_K + 30,        /* 3 x 3 estimated magnetic sensitivities, row by row */
    P_GYRO_A = P_MU + 9,    /* gyro A = (I + E)^-1, row by row */
    P_ACCEL_A = P_GYRO_A + 9,
    P_GYRO_SCALE = P_ACCEL_A + 9, /* 1 / (1 + dM) per axis */
    P_ACCEL_SCALE = P_GYRO_SCALE + 3,
    P_ACCEL_OFFSET = P_ACCEL_SCALE + 3,
    P_COUNT = P_ACCEL_OFFSET + 3
};

/* layout of `state`: the rate estimator (a flag 1.0 where _filtered / _last are not None) */
enum { S_FILTERED_SET, S_FILTERED, S_LAST_SET, S_LAST, S_RATE, S_RESTARTS, S_TIME_CONSTANT, S_JUMP_LIMIT,
       N_STATE };

/* layout of `io`: inputs, then outputs */
enum { I_DTHETA, I_DV = 3, I_TEMPERATURE = 6, I_FIELD = 7, I_DT = 10, I_GYRO_ON = 11, I_ACCEL_ON = 12,
       O_DTHETA = 13, O_DV = 16, O_RATE = 19, N_IO = 20 };

enum { K_OK = 0, K_PYTHON = 1 };

KERNEL_EXPORT int navloop_compensator_kernel_layout(void)
{
    return (P_COUNT * 100 + N_STATE) * 100 + N_IO;
}

/* CompensatorModel.step for a model without additive effects: the rate filter advanced in place
 * in `state`, the compensated increments and the rate estimate into `io`. */
KERNEL_EXPORT int navloop_compensator_step(const double *p, double *state, double *io)
{
    const double t = io[I_TEMPERATURE], dt = io[I_DT];
    double filtered = state[S_FILTERED], rate = state[S_RATE], x, tau, dtau, r[10], d[3], v[3];
    const double *k, *mu, *m;
    int i, restart, err = 0;

    /* TemperatureRateEstimator.update (a filter without a last reading: Python's TypeError) */
    if (state[S_FILTERED_SET] != 0.0 && state[S_LAST_SET] == 0.0)
        return K_PYTHON;
    restart = state[S_FILTERED_SET] == 0.0 || fabs(t - state[S_LAST]) > state[S_JUMP_LIMIT];
    if (restart) {
        filtered = t;
        rate = 0.0;
    } else {
        x = py_div(dt, state[S_TIME_CONSTANT], &err);
        filtered += -py_math_1(expm1, -x, &err) * (t - filtered);
        rate = py_div((t - filtered) * py_math_1(expm1, x, &err), dt, &err);
    }

    /* compensate */
    if (io[I_GYRO_ON] != 0.0) {
        /* gyro_drift_rad_s: thermal_terms, then one sum left to right */
        tau = 0.1 * (t - p[P_T0]);
        dtau = 100.0 * rate;
        thermal_terms(tau, dtau, r);
        for (i = 0; i < 3; i++) {
            k = p + P_K + 10 * i;
            mu = p + P_MU + 3 * i;
            d[i] = (k[0] * r[0] + k[1] * r[1] + k[2] * r[2] + k[3] * r[3] + k[4] * r[4] + k[5] * r[5] + k[6] * r[6]
                    + k[7] * r[7] + k[8] * r[8] + k[9] * r[9] + mu[0] * io[I_FIELD] + mu[1] * io[I_FIELD + 1]
                    + mu[2] * io[I_FIELD + 2]);
        }
        for (i = 0; i < 3; i++)
            v[i] = io[I_DTHETA + i] * p[P_GYRO_SCALE + i] - d[i] * dt;
        for (i = 0; i < 3; i++) {
            m = p + P_GYRO_A + 3 * i;
            io[O_DTHETA + i] = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
        }
    } else {
        for (i = 0; i < 3; i++)
            io[O_DTHETA + i] = io[I_DTHETA + i];
    }
    if (io[I_ACCEL_ON] != 0.0) {
        for (i = 0; i < 3; i++)
            v[i] = io[I_DV + i] * p[P_ACCEL_SCALE + i] - p[P_ACCEL_OFFSET + i] * dt;
        for (i = 0; i < 3; i++) {
            m = p + P_ACCEL_A + 3 * i;
            io[O_DV + i] = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
        }
    } else {
        for (i = 0; i < 3; i++)
            io[O_DV + i] = io[I_DV + i];
    }
    if (err)
        return K_PYTHON;

    /* commit */
    if (restart && state[S_FILTERED_SET] != 0.0)
        state[S_RESTARTS] += 1.0;
    state[S_FILTERED_SET] = state[S_LAST_SET] = 1.0;
    state[S_FILTERED] = filtered;
    state[S_LAST] = t;
    state[S_RATE] = rate;
    io[O_RATE] = rate;
    return K_OK;
}
