/*
 * navloop_imu_errors_kernel.c -- one step of the IMUErrors FMU's sensor error model in C99.
 *
 * A compiled copy of `ImuErrorModel.step` and its readings (src/navloop_models/imu_errors.py:
 * seed eq. (1) with the drift of eq. (4) and the magnetic drift of DIGEST section 4, white noise,
 * first-order Gauss-Markov biases, the integrating quantizer of eq. (2), the first-order sensor
 * temperature and its rounded reading), which stays the reference and the fallback.  `navloop
 * build` compiles it with the Aircraft kernel's flags (navloop/authoring/build_kernel.py) into
 * resources/libnavloop_imu_errors_kernel.so of the IMUErrors FMU; navloop_models/imu_errors_kernel.py
 * loads it with ctypes.
 *
 * The rules of runtime/navloop_aircraft_kernel.c's head hold here: the Python expressions with the
 * same operations in the same order, no contraction, CPython's own float semantics
 * (navloop_pyfloat.h: math.floor and round, whose int results raise for an infinity or a NaN;
 * libm's exp and sqrt through math_1).  The random numbers are not drawn here: the caller draws
 * the standard normals with numpy's Generator, 15 a step in NOISE_ORDER, and passes the step's
 * 15 in `noise`.
 *
 * The model's evolving state -- sensor temperature and its equilibrium, the six Gauss-Markov
 * biases, the six quantizer residuals -- lives in `state` (layout S_*), a buffer the Python
 * model owns and reads its attributes from, so there is one copy of it.  A step either runs to
 * the end and commits the state, or returns K_PYTHON with the state untouched (where Python
 * would raise: math.floor of an infinity or a NaN, a math domain or range error); the caller
 * then runs the Python step on the same state and draws, which raises as it always did.
 */
#include <math.h>

#include "navloop_pyfloat.h"
#include "navloop_thermal.h"

#define KERNEL_EXPORT __attribute__((visibility("default")))

/* layout of `params` (navloop_models/imu_errors_kernel.py, PARAMETER_LAYOUT, the same order) */
enum {
    P_SELF_HEATING, P_THERMAL_TAU, P_T0,
    P_K,                    /* 3 x 10 eq. (4) coefficients, row by row (TERM_NAMES order) */
    P_MU = P_K + 30,        /* 3 x 3 magnetic sensitivities, row by row */
    P_GYRO_M = P_MU + 9,    /* gyro A^-1 = I + E, row by row */
    P_ACCEL_M = P_GYRO_M + 9,
    P_GYRO_SCALE = P_ACCEL_M + 9, /* 1 + dM per axis */
    P_ACCEL_SCALE = P_GYRO_SCALE + 3,
    P_ACCEL_OFFSET = P_ACCEL_SCALE + 3,
    P_ARW = P_ACCEL_OFFSET + 3, P_VRW, P_GYRO_QUANTUM, P_ACCEL_QUANTUM, P_GYRO_GM_TAU, P_ACCEL_GM_TAU,
    P_GYRO_GM_SIGMA, P_ACCEL_GM_SIGMA, P_MAG_NOISE, P_TEMPERATURE_RESOLUTION,
    P_COUNT
};

/* layout of `state` */
enum { S_T, S_T_EQ, S_GYRO_GM, S_ACCEL_GM = S_GYRO_GM + 3, S_GYRO_RES = S_ACCEL_GM + 3,
       S_ACCEL_RES = S_GYRO_RES + 3, N_STATE = S_ACCEL_RES + 3 };

/* layout of `io`: the step's inputs, then its outputs */
enum { I_DTHETA, I_DV = 3, I_AMBIENT = 6, I_FIELD = 7, I_DT = 10,
       O_DTHETA = 11, O_DV = O_DTHETA + 3, O_TEMPERATURE = O_DV + 3, O_MAG = O_TEMPERATURE + 1,
       O_FIELD = O_MAG + 3, N_IO = O_FIELD + 3 };
enum { N_NOISE = 15 };

/* return codes: 0 done; K_PYTHON nothing done (Python would raise, run the Python step);
 * K_READING_DECLINED the step is done but round() of the temperature reading would raise */
enum { K_OK = 0, K_PYTHON = 1, K_READING_DECLINED = 2 };

/* quantize_with_residual: the quantized value into *out, the new residual returned */
static double quantize(double value, double residual, double quantum, double *out, int *err)
{
    double total, q;
    if (quantum <= 0.0) {
        *out = value;
        return 0.0;
    }
    total = value + residual;
    q = py_floor(total / quantum, err) * quantum;
    *out = q;
    return total - q;
}

/* ImuErrorModel.temperature_reading_degC of temperature t */
static double temperature_reading(const double *p, double t, int *err)
{
    double q = p[P_TEMPERATURE_RESOLUTION];
    return q > 0.0 ? py_round(t / q, err) * q : t;
}

KERNEL_EXPORT int navloop_imu_errors_kernel_layout(void)
{
    return ((P_COUNT * 100 + N_STATE) * 100 + N_IO) * 100 + N_NOISE;
}

/* quantize_with_residual(value, residual, quantum) into out[0], out[1] (for the tests): 0, or
 * K_PYTHON where Python raises */
KERNEL_EXPORT int navloop_imu_errors_kernel_quantize(double value, double residual, double quantum, double *out)
{
    int err = 0;
    out[1] = quantize(value, residual, quantum, &out[0], &err);
    return err ? K_PYTHON : K_OK;
}

/* round(x) as a double (for the tests): 0, or K_PYTHON where Python raises */
KERNEL_EXPORT int navloop_imu_errors_kernel_round(double x, double *out)
{
    int err = 0;
    *out = py_round(x, &err);
    return err ? K_PYTHON : K_OK;
}

/* ImuErrorModel.step for an enabled model without additive effects (the caller has already
 * set the start temperature of start_in_thermal_equilibrium), with the step's 15 standard
 * normals `z` (NOISE_ORDER): the state advanced in place, the measured increments, the
 * temperature reading, the magnetometer reading and the field into `io` (layout I_*, O_*). */
KERNEL_EXPORT int navloop_imu_errors_step(const double *p, double *state, double *io, const double *z)
{
    const double dt = io[I_DT];
    double t, t_eq, decay, rate, tau, dtau, r[10], drift[3], f[3], gyro_axes[3], accel_axes[3];
    double sqrt_dt, arw, vrw, raw, dtheta[3], dv[3], gyro_res[3], accel_res[3], phi_g, phi_a, q_g, q_a;
    const double *k, *mu, *m;
    int i, j, err = 0;

    /* SensorThermalModel.step */
    t_eq = io[I_AMBIENT] + p[P_SELF_HEATING];
    decay = py_math_1(exp, -dt / p[P_THERMAL_TAU], &err);
    t = t_eq + (state[S_T] - t_eq) * decay;
    for (j = 0; j < 3; j++)
        f[j] = io[I_FIELD + j];
    sqrt_dt = py_math_1(sqrt, dt, &err);

    /* gyro_deterministic_drift_rad_s: thermal_terms, then the sum from 0.0, left to right */
    rate = (t_eq - t) / p[P_THERMAL_TAU];
    tau = 0.1 * (t - p[P_T0]);
    dtau = 100.0 * rate;
    thermal_terms(tau, dtau, r);
    for (i = 0; i < 3; i++) {
        k = p + P_K + 10 * i;
        mu = p + P_MU + 3 * i;
        drift[i] = (0.0 + k[0] * r[0] + k[1] * r[1] + k[2] * r[2] + k[3] * r[3] + k[4] * r[4] + k[5] * r[5]
                    + k[6] * r[6] + k[7] * r[7] + k[8] * r[8] + k[9] * r[9] + (mu[0] * f[0] + mu[1] * f[1] + mu[2] * f[2]));
    }

    /* rotations.mat_vec of the misalignment matrices */
    for (i = 0; i < 3; i++) {
        m = p + P_GYRO_M + 3 * i;
        gyro_axes[i] = m[0] * io[I_DTHETA] + m[1] * io[I_DTHETA + 1] + m[2] * io[I_DTHETA + 2];
        m = p + P_ACCEL_M + 3 * i;
        accel_axes[i] = m[0] * io[I_DV] + m[1] * io[I_DV + 1] + m[2] * io[I_DV + 2];
    }

    arw = p[P_ARW] * sqrt_dt;
    vrw = p[P_VRW] * sqrt_dt;
    for (i = 0; i < 3; i++) {
        raw = p[P_GYRO_SCALE + i] * (gyro_axes[i] + (drift[i] + state[S_GYRO_GM + i]) * dt + arw * z[i]);
        gyro_res[i] = quantize(raw, state[S_GYRO_RES + i], p[P_GYRO_QUANTUM], &dtheta[i], &err);
        raw = p[P_ACCEL_SCALE + i] * (accel_axes[i] + (p[P_ACCEL_OFFSET + i] + state[S_ACCEL_GM + i]) * dt
                                      + vrw * z[3 + i]);
        accel_res[i] = quantize(raw, state[S_ACCEL_RES + i], p[P_ACCEL_QUANTUM], &dv[i], &err);
    }

    /* first-order Gauss-Markov biases, exact discretisation */
    phi_g = py_math_1(exp, -dt / p[P_GYRO_GM_TAU], &err);
    phi_a = py_math_1(exp, -dt / p[P_ACCEL_GM_TAU], &err);
    q_g = p[P_GYRO_GM_SIGMA] * py_math_1(sqrt, 1.0 - phi_g * phi_g, &err);
    q_a = p[P_ACCEL_GM_SIGMA] * py_math_1(sqrt, 1.0 - phi_a * phi_a, &err);
    if (err)
        return K_PYTHON;

    /* commit */
    state[S_T] = t;
    state[S_T_EQ] = t_eq;
    for (i = 0; i < 3; i++) {
        state[S_GYRO_GM + i] = phi_g * state[S_GYRO_GM + i] + q_g * z[6 + i];
        state[S_ACCEL_GM + i] = phi_a * state[S_ACCEL_GM + i] + q_a * z[9 + i];
        state[S_GYRO_RES + i] = gyro_res[i];
        state[S_ACCEL_RES + i] = accel_res[i];
        io[O_DTHETA + i] = dtheta[i];
        io[O_DV + i] = dv[i];
        io[O_MAG + i] = f[i] + p[P_MAG_NOISE] * z[12 + i];
        io[O_FIELD + i] = f[i];
    }
    io[O_TEMPERATURE] = temperature_reading(p, t, &err);
    return err ? K_READING_DECLINED : K_OK;
}
