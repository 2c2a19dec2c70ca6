/*
 * navloop_aircraft_kernel.c -- the Aircraft FMU's equations of motion and RK4 step in C99.
 *
 * A compiled copy of `AircraftModel.derivatives` and `AircraftModel.step`
 * (src/navloop_models/aircraft.py, seed eq. (17) over the rotating WGS-84 Earth), which stay the
 * reference and the fallback.  `navloop build` compiles this file with the system gcc
 * (navloop/authoring/build_kernel.py: -O2 -std=c99 -ffp-contract=off -fno-fast-math
 * -fno-builtin) into resources/libnavloop_aircraft_kernel.so of the Aircraft FMU, and
 * navloop_models/aircraft_kernel.py loads it with ctypes.
 *
 * The aim is results equal to the Python ones to the last bit, so this file follows rules:
 *
 *   - every expression is the Python one with the same operations in the same order (Python and
 *     C share precedence and left-to-right grouping of + - * /); no algebra is rearranged;
 *   - no contraction into fused multiply-adds (-ffp-contract=off), no value-changing
 *     optimisations (-fno-fast-math), and no builtin folding of library calls (-fno-builtin: gcc
 *     would otherwise turn pow(x, 2.0) into x * x and a sin and cos of one angle into sincos);
 *   - the library functions are those CPython's float and math calls: libm's sin, cos, tan and
 *     sqrt (math_1), libm's pow for `x ** 2` on floats (float_pow: pow of |x| for a negative x,
 *     errno read as float_pow reads it); math.hypot is not libm's hypot but CPython 3.11's
 *     vector_norm, re-implemented below for two arguments (`py_hypot`);
 *   - where Python would raise (ZeroDivisionError on a division by zero, ValueError from a math
 *     domain error or int() of a NaN, OverflowError from pow or int() of an infinity) the kernel
 *     returns a non-zero code with the state untouched, and the caller runs the Python step,
 *     which raises as it always did.  So the kernel never returns what Python would not.
 *
 * Constants (WGS-84, normal gravity, the ISA grid) come from Python in `params` (layout below,
 * checked by navloop_aircraft_kernel_layout()), the ISA table as one double array `isa` of 3 n:
 * density (kg/m^3), temperature (K), pressure (Pa) at the n heights of the grid.
 *
 * Besides the step, navloop_aircraft_outputs computes what the FMU publishes from a state
 * (AircraftModel.outputs: speed, path angle, heading, Euler attitude, ISA air data, pressure
 * altitude, the IGRF field resolved in body axes), declining any state with a non-finite
 * element (the Python outputs then run).
 */
#include <errno.h>
#include <float.h>
#include <math.h>

#include "navloop_atmosphere.h"
#include "navloop_pyfloat.h"

#define KERNEL_EXPORT __attribute__((visibility("default")))

/* layout of `params` (navloop_models/aircraft_kernel.py, PARAMETER_LAYOUT, the same order) */
enum {
    P_WETTED_AREA, P_LIFT_SLOPE, P_ZERO_LIFT_AOA, P_A0, P_A1, P_A2, P_A3, P_A4, P_A5,
    P_ENGINE_ANGLE, P_MASS, P_THRUST_MAX, P_ALPHA_MIN, P_ALPHA_MAX, P_BANK_MAX, P_THRUST_TAU,
    P_ALPHA_W, P_ALPHA_ZETA, P_BANK_W, P_BANK_ZETA, P_INTERNAL_STEP,
    P_E2, P_A_M, P_A_ONE_MINUS_E2, P_GAMMA_E, P_K_SOMIGLIANA, P_TWO_OVER_A, P_ONE_F_M, P_TWO_F,
    P_THREE_OVER_A2, P_OMEGA_IE, P_ISA_H0, P_ISA_DH, P_BAY_SETPOINT, P_BAY_COUPLING,
    P_COUNT
};

enum { N_STATE = 17, N_OUTPUTS = 13 };

/* kernel return codes: 0 done; otherwise Python would raise (or the input is outside what this
 * file reproduces), and the caller runs the Python step instead */
enum { K_OK = 0, K_PYTHON = 1, K_OUTPUTS_DECLINED = 2 };

/* -- what CPython does for a float operation or a math function: navloop_pyfloat.h -------- */

/* atmosphere._interp in the uniform ISA table of `params` (navloop_atmosphere.h) */
static double isa_interp(const double *p, const double *column, int n, double height_m, int *err)
{
    return navloop_isa_interp(p[P_ISA_H0], p[P_ISA_DH], column, n, height_m, err);
}

/* Python's min(max(v, lo), hi): max keeps v unless lo > v, min keeps it unless hi < it */
static double clamp(double v, double lo, double hi)
{
    if (lo > v)
        v = lo;
    if (hi < v)
        v = hi;
    return v;
}

/* AircraftModel.derivatives (with earth.navigation_terms inlined as there) */
static void derivatives(const double *p, const double *isa, int n, const double *x, const double *cmd,
                        double *out, int *err)
{
    const double lat = x[0], h = x[2], vn = x[3], ve = x[4], vd = x[5], thrust = x[6], alpha = x[7], bank = x[8];
    const double alpha_dot = x[9], bank_dot = x[10];
    double speed, vh, rho, q_s, c_y, c_x, ang, f_along, f_normal;
    double s_t, c_t, s_p, c_p, s_g, c_g, s_a, c_a;
    double col00, col01, col02, col10, col11, col12, col20, col21, col22, f_n0, f_n1, f_n2;
    double s, c, s2, d, sd, r_e, r_n, re_h, rn_h, g0, g;
    double wie0, wie1, wie2, wen0, wen1, wen2, lat_dot, lon_dot, h_dot;
    double cx, cy, cz, an, ae, ad, thrust_c, alpha_c, bank_c, thrust_dot, w_a, w_b, alpha_ddot, bank_ddot;
    double heading_dot, fpa_dot, wx, wy, wz, ix, iy, iz;

    speed = py_math_1(sqrt, vn * vn + ve * ve + vd * vd, err);
    vh = py_hypot(vn, ve, err);

    rho = isa_interp(p, isa, n, h, err);
    q_s = 0.5 * rho * speed * speed * p[P_WETTED_AREA];
    c_y = p[P_LIFT_SLOPE] * (alpha - p[P_ZERO_LIFT_AOA]);
    c_x = ((((((0.0 * c_y + p[P_A5]) * c_y + p[P_A4]) * c_y + p[P_A3]) * c_y + p[P_A2]) * c_y + p[P_A1]) * c_y
           + p[P_A0]);
    ang = alpha + p[P_ENGINE_ANGLE];
    f_along = py_div(thrust * py_math_1(cos, ang, err) - c_x * q_s, p[P_MASS], err);
    f_normal = py_div(thrust * py_math_1(sin, ang, err) + c_y * q_s, p[P_MASS], err);
    s_t = py_div(-vd, speed, err);
    c_t = py_div(vh, speed, err);
    s_p = py_div(ve, vh, err);
    c_p = py_div(vn, vh, err);
    s_g = py_math_1(sin, bank, err);
    c_g = py_math_1(cos, bank, err);
    s_a = py_math_1(sin, alpha, err);
    c_a = py_math_1(cos, alpha, err);
    col00 = c_p * c_t;
    col01 = s_p * c_t;
    col02 = -s_t;
    col10 = -s_p * c_g + c_p * s_t * s_g;
    col11 = c_p * c_g + s_p * s_t * s_g;
    col12 = c_t * s_g;
    col20 = s_p * s_g + c_p * s_t * c_g;
    col21 = -c_p * s_g + s_p * s_t * c_g;
    col22 = c_t * c_g;
    f_n0 = f_along * col00 - f_normal * col20;
    f_n1 = f_along * col01 - f_normal * col21;
    f_n2 = f_along * col02 - f_normal * col22;

    /* earth.navigation_terms */
    s = py_math_1(sin, lat, err);
    c = py_math_1(cos, lat, err);
    s2 = py_square_pow(s, err);
    d = 1.0 - p[P_E2] * s2;
    sd = py_math_1(sqrt, d, err);
    r_e = py_div(p[P_A_M], sd, err);
    r_n = py_div(p[P_A_ONE_MINUS_E2], d * sd, err);
    re_h = r_e + h;
    rn_h = r_n + h;
    g0 = py_div(p[P_GAMMA_E] * (1.0 + p[P_K_SOMIGLIANA] * s2), py_math_1(sqrt, 1.0 - p[P_E2] * s2, err), err);
    g = g0 * (1.0 - p[P_TWO_OVER_A] * (p[P_ONE_F_M] - p[P_TWO_F] * s2) * h + p[P_THREE_OVER_A2] * py_square_pow(h, err));
    wie0 = p[P_OMEGA_IE] * c;
    wie1 = 0.0;
    wie2 = -p[P_OMEGA_IE] * s;
    wen0 = py_div(ve, re_h, err);
    wen1 = py_div(-vn, rn_h, err);
    wen2 = py_div(-ve * py_math_1(tan, lat, err), re_h, err);
    lat_dot = py_div(vn, rn_h, err);
    lon_dot = py_div(ve, re_h * c, err);
    h_dot = -vd;

    cx = 2.0 * wie0 + wen0;
    cy = 2.0 * wie1 + wen1;
    cz = 2.0 * wie2 + wen2;
    an = f_n0 - (cy * vd - cz * ve);
    ae = f_n1 - (cz * vn - cx * vd);
    ad = f_n2 + g - (cx * ve - cy * vn);

    thrust_c = clamp(cmd[0], 0.0, p[P_THRUST_MAX]);
    alpha_c = clamp(cmd[1], p[P_ALPHA_MIN], p[P_ALPHA_MAX]);
    bank_c = clamp(cmd[2], -p[P_BANK_MAX], p[P_BANK_MAX]);
    thrust_dot = py_div(thrust_c - thrust, p[P_THRUST_TAU], err);
    w_a = p[P_ALPHA_W];
    w_b = p[P_BANK_W];
    alpha_ddot = w_a * w_a * (alpha_c - alpha) - 2.0 * p[P_ALPHA_ZETA] * w_a * alpha_dot;
    bank_ddot = w_b * w_b * (bank_c - bank) - 2.0 * p[P_BANK_ZETA] * w_b * bank_dot;

    heading_dot = py_div(vn * ae - ve * an, vh * vh, err);
    fpa_dot = py_div(-ad * vh + py_div(vd * (vn * an + ve * ae), vh, err), speed * speed, err);

    wx = -s_t * heading_dot + bank_dot;
    wy = c_g * fpa_dot + s_g * c_t * heading_dot;
    wz = -s_g * fpa_dot + c_g * c_t * heading_dot;
    ix = wie0 + wen0;
    iy = wie1 + wen1;
    iz = wie2 + wen2;
    wx += col00 * ix + col01 * iy + col02 * iz;
    wy += col10 * ix + col11 * iy + col12 * iz;
    wz += col20 * ix + col21 * iy + col22 * iz;

    out[0] = lat_dot;
    out[1] = lon_dot;
    out[2] = h_dot;
    out[3] = an;
    out[4] = ae;
    out[5] = ad;
    out[6] = thrust_dot;
    out[7] = alpha_dot;
    out[8] = bank_dot;
    out[9] = alpha_ddot;
    out[10] = bank_ddot;
    out[11] = c_a * wx - s_a * wz;
    out[12] = wy + alpha_dot;
    out[13] = s_a * wx + c_a * wz;
    out[14] = c_a * f_along + s_a * f_normal;
    out[15] = 0.0;
    out[16] = s_a * f_along - c_a * f_normal;
}

/* rotations.mat_mul: a b of row-major 3x3 matrices, every term as written there */
static void mat_mul(const double a[9], const double b[9], double out[9])
{
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++)
            out[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
}

/* rotations.rot_x, rot_y, rot_z */
static void rot(int axis, double angle, double m[9], int *err)
{
    const double c = py_math_1(cos, angle, err), s = py_math_1(sin, angle, err);
    int i;
    for (i = 0; i < 9; i++)
        m[i] = (i % 4 == 0) ? 1.0 : 0.0;
    if (axis == 0) {
        m[4] = c; m[5] = -s; m[7] = s; m[8] = c;
    } else if (axis == 1) {
        m[0] = c; m[2] = s; m[6] = -s; m[8] = c;
    } else {
        m[0] = c; m[1] = -s; m[3] = s; m[4] = c;
    }
}

/* atmosphere.pressure_altitude_m: bisection in the falling pressure column, then log-linear */
static double pressure_altitude(const double *p, const double *pressure_column, int n, double pressure, int *err)
{
    int lo = 0, hi = n - 1, mid;
    double w;
    if (pressure >= pressure_column[0])
        return p[P_ISA_H0];
    if (pressure <= pressure_column[n - 1])
        return p[P_ISA_H0] + p[P_ISA_DH] * (double)(n - 1);
    while (hi - lo > 1) {
        mid = (lo + hi) / 2;
        if (pressure_column[mid] > pressure)
            lo = mid;
        else
            hi = mid;
    }
    w = py_div(py_math_1(log, pressure_column[lo] / pressure, err),
               py_math_1(log, pressure_column[lo] / pressure_column[hi], err), err);
    return p[P_ISA_H0] + p[P_ISA_DH] * ((double)lo + w);
}

/* AircraftModel.outputs for a state of finite elements and the NED field (T) */
static void outputs(const double *p, const double *isa, int n, const double *x, const double *field_ned, double *out,
                    int *err)
{
    double horizontal, speed, fpa, heading, rz[9], ry[9], rx[9], ra[9], zy[9], nw[9], nb[9], t_k, outside;
    double static_pa;
    horizontal = py_hypot(x[3], x[4], err);
    speed = py_math_1(sqrt, horizontal * horizontal + x[5] * x[5], err);
    fpa = py_atan2(-x[5], horizontal);
    heading = py_atan2(x[4], x[3]);
    /* body_dcm: mat_mul(mat_mul(mat_mul(rot_z(psi), rot_y(theta)), rot_x(bank)), rot_y(alpha)) */
    rot(2, heading, rz, err);
    rot(1, fpa, ry, err);
    rot(0, x[8], rx, err);
    rot(1, x[7], ra, err);
    mat_mul(rz, ry, zy);
    mat_mul(zy, rx, nw);
    mat_mul(nw, ra, nb);
    out[0] = speed;
    out[1] = fpa;
    out[2] = heading;
    /* rotations.euler_zyx_from_dcm */
    out[3] = py_atan2(nb[3], nb[0]);
    out[4] = -py_math_1(asin, py_max(-1.0, py_min(1.0, nb[6])), err);
    out[5] = py_atan2(nb[7], nb[8]);
    t_k = isa_interp(p, isa + n, n, x[2], err);
    outside = t_k - 273.15;
    out[6] = outside;
    out[7] = p[P_BAY_SETPOINT] + p[P_BAY_COUPLING] * (outside - p[P_BAY_SETPOINT]);
    static_pa = isa_interp(p, isa + 2 * n, n, x[2], err);
    out[8] = static_pa;
    out[9] = pressure_altitude(p, isa + 2 * n, n, static_pa, err);
    /* rotations.mat_t_vec(C_nb, field) */
    out[10] = nb[0] * field_ned[0] + nb[3] * field_ned[1] + nb[6] * field_ned[2];
    out[11] = nb[1] * field_ned[0] + nb[4] * field_ned[1] + nb[7] * field_ned[2];
    out[12] = nb[2] * field_ned[0] + nb[5] * field_ned[1] + nb[8] * field_ned[2];
}

/* -- exported ------------------------------------------------------------------------------- */

/* The layout this file was written for: (number of parameters * 100 + state elements) * 100 +
 * outputs (the loader compares it with its own, and keeps the Python physics if they differ). */
KERNEL_EXPORT int navloop_aircraft_kernel_layout(void)
{
    return (P_COUNT * 100 + N_STATE) * 100 + N_OUTPUTS;
}

/* The FMU's published values of `state` (17) with the NED field `field_ned` (3) into `out`
 * (N_OUTPUTS, AircraftModel.outputs' order): 0, or K_PYTHON (a non-finite input, or where Python
 * would raise). */
KERNEL_EXPORT int navloop_aircraft_outputs(const double *params, const double *isa, int n, const double *state,
                                           const double *field_ned, double *out)
{
    int i, err = 0;
    if (n < 2)
        return K_PYTHON;
    for (i = 0; i < N_STATE; i++)
        if (!isfinite(state[i]))
            return K_PYTHON;
    for (i = 0; i < 3; i++)
        if (!isfinite(field_ned[i]))
            return K_PYTHON;
    outputs(params, isa, n, state, field_ned, out, &err);
    return err ? K_PYTHON : K_OK;
}

/* math.hypot(x, y) as py_hypot computes it (for the tests): 0, or K_PYTHON if it declines */
KERNEL_EXPORT int navloop_aircraft_kernel_hypot(double x, double y, double *out)
{
    int err = 0;
    *out = py_hypot(x, y, &err);
    return err ? K_PYTHON : K_OK;
}

/* x ** 2 as py_square_pow computes it (for the tests): 0, or K_PYTHON where Python raises */
KERNEL_EXPORT int navloop_aircraft_kernel_square(double x, double *out)
{
    int err = 0;
    *out = py_square_pow(x, &err);
    return err ? K_PYTHON : K_OK;
}

/* d/dt of the state `x` (17) under the commands `cmd` (3) into `out` (17): 0, or K_PYTHON where
 * `derivatives` raises. */
KERNEL_EXPORT int navloop_aircraft_derivatives(const double *params, const double *isa, int n,
                                               const double *x, const double *cmd, double *out)
{
    int err = 0;
    if (n < 2)
        return K_PYTHON;
    derivatives(params, isa, n, x, cmd, out, &err);
    return err ? K_PYTHON : K_OK;
}

/* AircraftModel.step, then AircraftModel.outputs: advance `state` (17, in place) by h seconds with
 * the commands held, RK4 with sub-steps of at most params[P_INTERNAL_STEP], the IMU quadratures
 * state[11..16] restarting from 0; then the outputs of the new state into `out` (N_OUTPUTS).
 * `inputs` = (h s, thrust N, alpha rad, bank rad, the NED field T (3) for the outputs): doubles in
 * an array, so that ctypes converts no argument.  Returns 0 (both done), K_PYTHON with `state`
 * untouched (the Python step runs instead), or K_OUTPUTS_DECLINED (the step done, the outputs
 * left to Python). */
KERNEL_EXPORT int navloop_aircraft_step(const double *params, const double *isa, int n, double *state,
                                        const double *inputs, double *out)
{
    double x[N_STATE], y[N_STATE], k1[N_STATE], k2[N_STATE], k3[N_STATE], k4[N_STATE];
    const double h = inputs[0], *cmd = inputs + 1, *field_ned = inputs + 4;
    double q, dt, half_dt, sixth_dt;
    long steps, k;
    int i, err = 0;

    if (n < 2)
        return K_PYTHON;
    /* n = max(1, int(math.ceil(h / p.internal_step_s - 1e-9))) */
    q = ceil(py_div(h, params[P_INTERNAL_STEP], &err) - 1e-9);
    if (err || !(fabs(q) < 1e9)) /* int() of a NaN or infinity raises; a billion sub-steps: not ours */
        return K_PYTHON;
    steps = q < 1.0 ? 1 : (long)q;
    dt = h / (double)steps;
    half_dt = 0.5 * dt;
    sixth_dt = dt / 6.0;
    for (i = 0; i < N_STATE; i++)
        x[i] = i < 11 ? state[i] : 0.0;
    for (k = 0; k < steps; k++) {
        derivatives(params, isa, n, x, cmd, k1, &err);
        for (i = 0; i < N_STATE; i++)
            y[i] = x[i] + half_dt * k1[i];
        derivatives(params, isa, n, y, cmd, k2, &err);
        for (i = 0; i < N_STATE; i++)
            y[i] = x[i] + half_dt * k2[i];
        derivatives(params, isa, n, y, cmd, k3, &err);
        for (i = 0; i < N_STATE; i++)
            y[i] = x[i] + dt * k3[i];
        derivatives(params, isa, n, y, cmd, k4, &err);
        if (err)
            return K_PYTHON;
        for (i = 0; i < N_STATE; i++)
            x[i] = x[i] + sixth_dt * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    for (i = 0; i < N_STATE; i++)
        state[i] = x[i];
    return navloop_aircraft_outputs(params, isa, n, state, field_ned, out) == K_OK ? K_OK : K_OUTPUTS_DECLINED;
}
