/*
 * navloop_ins_kernel.c -- the StrapdownINS FMU's update and published outputs in C99.
 *
 * A compiled copy of `StrapdownINS.step` (src/navloop_models/strapdown_ins.py: Savage's strapdown
 * algorithm in NED over WGS-84 with the third-order baro-inertial vertical channel, seed fig. 6
 * block 5) and of the values the FMU publishes (`StrapdownINS.outputs`: speed, flight-path angle,
 * heading, Euler attitude).  The Python stays the reference and the fallback.  `navloop build`
 * compiles this file with the flags and rules of navloop_aircraft_kernel.c's head (the same
 * operations in the same order as the Python, no contraction, no builtins, CPython's float and
 * math semantics from navloop_pyfloat.h; where Python would raise, the kernel declines and the
 * Python step runs and raises) into resources/libnavloop_ins_kernel.so of the StrapdownINS FMU;
 * navloop_models/ins_kernel.py loads it with ctypes.
 *
 * The kernel holds no state between calls: the Python object stays the one source of truth (FMU
 * reset, get/set FMU state, a step the kernel declines) and hands its state in with every step.
 * Layouts (navloop_models/ins_kernel.py, the same order; checked by navloop_ins_kernel_layout):
 *
 *   params  E2, A_M, OMEGA_IE, GAMMA_E, K_SOMIGLIANA, TWO_OVER_A, ONE_F_M, TWO_F, THREE_OVER_A2
 *           (earth.navigation_terms_constants), then the gains k1, k2, k3
 *   state   lat, lon, h, v_n, v_e, v_d, q_nb (w, x, y, z), b, time, then the previous interval:
 *           has_increments (0 or 1), dtheta (3), dv (3), has_state (0 or 1), lat, h, v_n, v_e,
 *           v_d at t_{m-2}, dt_prev
 *   out     speed, flight-path angle, heading, yaw, pitch, roll
 *   inputs  dt, dtheta (3), dv (3), barometric height
 */
#include <math.h>

#include "navloop_pyfloat.h"

#define KERNEL_EXPORT __attribute__((visibility("default")))

enum { P_E2, P_A_M, P_OMEGA_IE, P_GAMMA_E, P_K_SOMIGLIANA, P_TWO_OVER_A, P_ONE_F_M, P_TWO_F, P_THREE_OVER_A2,
       P_K1, P_K2, P_K3, P_COUNT };

enum { S_LAT, S_LON, S_H, S_VN, S_VE, S_VD, S_QW, S_QX, S_QY, S_QZ, S_B, S_TIME,
       S_HAS_INC, S_PTX, S_PTY, S_PTZ, S_PUX, S_PUY, S_PUZ,
       S_HAS_PREV, S_PLAT, S_PH, S_PVN, S_PVE, S_PVD, S_DT_PREV, N_STATE };

enum { N_INPUTS = 8, N_OUTPUTS = 6 };

/* 0 done; K_PYTHON: Python would raise (state untouched, run the Python step); K_OUTPUTS_DECLINED:
 * the step done, the outputs left to Python */
enum { K_OK = 0, K_PYTHON = 1, K_OUTPUTS_DECLINED = 2 };

/* rotations.quat_from_rotvec */
static void quat_from_rotvec(double px, double py, double pz, double q[4], int *err)
{
    const double a2 = px * px + py * py + pz * pz;
    double c, s, a;
    if (a2 < 1e-12) {
        c = 1.0 - a2 / 8.0 + a2 * a2 / 384.0;
        s = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0;
    } else {
        a = py_math_1(sqrt, a2, err);
        c = py_math_1(cos, 0.5 * a, err);
        s = py_div(py_math_1(sin, 0.5 * a, err), a, err);
    }
    q[0] = c;
    q[1] = s * px;
    q[2] = s * py;
    q[3] = s * pz;
}

/* rotations.dcm_from_quat, row-major */
static void dcm_from_quat(const double q[4], double c[9])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    c[0] = 1.0 - 2.0 * (y * y + z * z);
    c[1] = 2.0 * (x * y - w * z);
    c[2] = 2.0 * (x * z + w * y);
    c[3] = 2.0 * (x * y + w * z);
    c[4] = 1.0 - 2.0 * (x * x + z * z);
    c[5] = 2.0 * (y * z - w * x);
    c[6] = 2.0 * (x * z - w * y);
    c[7] = 2.0 * (y * z + w * x);
    c[8] = 1.0 - 2.0 * (x * x + y * y);
}

/* earth.normal_gravity_m_s2 (its constants as navigation_terms_constants names them) */
static double normal_gravity(const double *p, double lat, double h, int *err)
{
    const double s2 = py_square_pow(py_math_1(sin, lat, err), err);
    const double g0 = py_div(p[P_GAMMA_E] * (1.0 + p[P_K_SOMIGLIANA] * s2), py_math_1(sqrt, 1.0 - p[P_E2] * s2, err),
                             err);
    return g0 * (1.0 - p[P_TWO_OVER_A] * (p[P_ONE_F_M] - p[P_TWO_F] * s2) * h + p[P_THREE_OVER_A2] * py_square_pow(h, err));
}

/* StrapdownINS.step on `x` (N_STATE) with `in` (N_INPUTS) into `y` (N_STATE); *err set where
 * Python raises */
static void step(const double *p, const double *x, const double *in, double *y, int *err)
{
    const double dt = in[0], tx = in[1], ty = in[2], tz = in[3], ux = in[4], uy = in[5], uz = in[6];
    const double baro = in[7];
    const double lat0 = x[S_LAT], h0 = x[S_H], vn0 = x[S_VN], ve0 = x[S_VE], vd0 = x[S_VD];
    const double e2 = p[P_E2], a_m = p[P_A_M], w_ie = p[P_OMEGA_IE];
    double lat_m, h_m, vn_m, ve_m, vd_m, r, dt_prev = x[S_DT_PREV];
    double sl, cl, d, r_e, r_n, wie_n, wie_d, wen_n, wen_e, wen_d, zx, zy, zz;
    double phx, phy, phz, bx, by, bz, k, px, py, pz, wx, wy, wz;
    double c[9], fn, fe, fd, fn1, fe1, fd1, g, cx, cy, cz, vn1, ve1, vd1;
    double q[4], a[4], qw, qx, qy, qz, n;
    double h1, hh, vn_a, ve_a, lat_h, s, lat1, e;
    int i;

    /* mid-interval navigation values, extrapolated from t_{m-2} and t_{m-1} */
    if (x[S_HAS_PREV] == 0.0) {
        lat_m = lat0;
        h_m = h0;
        vn_m = vn0;
        ve_m = ve0;
        vd_m = vd0;
    } else {
        r = py_div(0.5 * dt, dt_prev, err);
        lat_m = lat0 + r * (lat0 - x[S_PLAT]);
        h_m = h0 + r * (h0 - x[S_PH]);
        vn_m = vn0 + r * (vn0 - x[S_PVN]);
        ve_m = ve0 + r * (ve0 - x[S_PVE]);
        vd_m = vd0 + r * (vd0 - x[S_PVD]);
    }

    sl = py_math_1(sin, lat_m, err);
    cl = py_math_1(cos, lat_m, err);
    d = 1.0 - e2 * sl * sl;
    r_e = py_div(a_m, py_math_1(sqrt, d, err), err);
    r_n = py_div(r_e * (1.0 - e2), d, err);
    wie_n = w_ie * cl;
    wie_d = -w_ie * sl;
    wen_n = py_div(ve_m, r_e + h_m, err);
    wen_e = py_div(-vn_m, r_n + h_m, err);
    wen_d = py_div(-wen_n * sl, cl, err);
    zx = (wie_n + wen_n) * dt;
    zy = wen_e * dt;
    zz = (wie_d + wen_d) * dt;

    /* coning, rotation compensation and sculling (previous-interval form) */
    if (x[S_HAS_INC] == 0.0) {
        phx = tx;
        phy = ty;
        phz = tz;
        bx = ux;
        by = uy;
        bz = uz;
    } else {
        px = x[S_PTX];
        py = x[S_PTY];
        pz = x[S_PTZ];
        wx = x[S_PUX];
        wy = x[S_PUY];
        wz = x[S_PUZ];
        k = py_div(dt * dt, 6.0 * dt_prev * (dt + dt_prev), err);
        phx = tx + k * (py * tz - pz * ty);
        phy = ty + k * (pz * tx - px * tz);
        phz = tz + k * (px * ty - py * tx);
        bx = ux + k * ((py * uz - pz * uy) + (wy * tz - wz * ty));
        by = uy + k * ((pz * ux - px * uz) + (wz * tx - wx * tz));
        bz = uz + k * ((px * uy - py * ux) + (wx * ty - wy * tx));
    }
    bx += 0.5 * (ty * uz - tz * uy);
    by += 0.5 * (tz * ux - tx * uz);
    bz += 0.5 * (tx * uy - ty * ux);

    /* specific-force increment in NED: [I - zeta x / 2] C_nb(m-1) dv_b */
    for (i = 0; i < 4; i++)
        q[i] = x[S_QW + i];
    dcm_from_quat(q, c);
    fn = c[0] * bx + c[1] * by + c[2] * bz;
    fe = c[3] * bx + c[4] * by + c[5] * bz;
    fd = c[6] * bx + c[7] * by + c[8] * bz;
    fn1 = fn - 0.5 * (zy * fd - zz * fe);
    fe1 = fe - 0.5 * (zz * fn - zx * fd);
    fd1 = fd - 0.5 * (zx * fe - zy * fn);

    /* gravity and Coriolis at mid-interval */
    g = normal_gravity(p, lat_m, h_m, err);
    cx = 2.0 * wie_n + wen_n;
    cy = wen_e;
    cz = 2.0 * wie_d + wen_d;
    vn1 = vn0 + fn1 - (cy * vd_m - cz * ve_m) * dt;
    ve1 = ve0 + fe1 - (cz * vn_m - cx * vd_m) * dt;
    vd1 = vd0 + fd1 + (g - (cx * ve_m - cy * vn_m)) * dt;

    /* attitude: q_nb(m) = q{-zeta} q_nb(m-1) q{phi} */
    quat_from_rotvec(phx, phy, phz, a, err);
    qw = q[0] * a[0] - q[1] * a[1] - q[2] * a[2] - q[3] * a[3];
    qx = q[0] * a[1] + q[1] * a[0] + q[2] * a[3] - q[3] * a[2];
    qy = q[0] * a[2] - q[1] * a[3] + q[2] * a[0] + q[3] * a[1];
    qz = q[0] * a[3] + q[1] * a[2] - q[2] * a[1] + q[3] * a[0];
    quat_from_rotvec(-zx, -zy, -zz, a, err);
    q[0] = a[0] * qw - a[1] * qx - a[2] * qy - a[3] * qz;
    q[1] = a[0] * qx + a[1] * qw + a[2] * qz - a[3] * qy;
    q[2] = a[0] * qy - a[1] * qz + a[2] * qw + a[3] * qx;
    q[3] = a[0] * qz + a[1] * qy - a[2] * qx + a[3] * qw;
    n = py_div(1.0, py_math_1(sqrt, q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], err), err);

    /* position: trapezoidal velocity, radii at the mid-interval point */
    h1 = h0 - 0.5 * (vd0 + vd1) * dt;
    hh = 0.5 * (h0 + h1);
    vn_a = 0.5 * (vn0 + vn1);
    ve_a = 0.5 * (ve0 + ve1);
    lat_h = lat0 + py_div(0.5 * dt * vn_a, r_n + hh, err);
    s = py_math_1(sin, lat_h, err);
    d = 1.0 - e2 * s * s;
    r_e = py_div(a_m, py_math_1(sqrt, d, err), err);
    r_n = py_div(r_e * (1.0 - e2), d, err);
    lat1 = lat0 + py_div(dt * vn_a, r_n + hh, err);
    lat_h = 0.5 * (lat0 + lat1);
    y[S_LON] = x[S_LON] + py_div(dt * ve_a, (r_e + hh) * py_math_1(cos, lat_h, err), err);
    y[S_LAT] = lat1;

    /* third-order baro-inertial loop on the height at t_m */
    e = h1 - baro;
    y[S_H] = h1 - p[P_K1] * e * dt;
    y[S_VN] = vn1;
    y[S_VE] = ve1;
    y[S_VD] = vd1 + (p[P_K2] * e + x[S_B]) * dt;
    y[S_B] = x[S_B] + p[P_K3] * e * dt;
    for (i = 0; i < 4; i++)
        y[S_QW + i] = q[i] * n;
    y[S_TIME] = x[S_TIME] + dt;

    /* this interval becomes the previous one */
    y[S_HAS_INC] = 1.0;
    for (i = 0; i < 6; i++)
        y[S_PTX + i] = in[1 + i];
    y[S_HAS_PREV] = 1.0;
    y[S_PLAT] = lat0;
    y[S_PH] = h0;
    y[S_PVN] = vn0;
    y[S_PVE] = ve0;
    y[S_PVD] = vd0;
    y[S_DT_PREV] = dt;
}

/* math.atan2 where py_atan2 reproduces it (finite arguments); *err set otherwise (an overflowed
 * DCM element or hypot: left to Python) */
static double atan2_of_finite(double y, double x, int *err)
{
    if (!isfinite(y) || !isfinite(x)) {
        *err = 1;
        return 0.0;
    }
    return py_atan2(y, x);
}

/* StrapdownINS.outputs for a state of finite elements: earth.speed_path_angle_heading of the
 * velocity, then rotations.euler_zyx_from_dcm(dcm_from_quat(q_nb)) */
static void outputs(const double *x, double *out, int *err)
{
    double horizontal, c[9];
    horizontal = py_hypot(x[S_VN], x[S_VE], err);
    out[0] = py_math_1(sqrt, horizontal * horizontal + x[S_VD] * x[S_VD], err);
    out[1] = atan2_of_finite(-x[S_VD], horizontal, err);
    out[2] = atan2_of_finite(x[S_VE], x[S_VN], err);
    dcm_from_quat(x + S_QW, c);
    out[3] = atan2_of_finite(c[3], c[0], err);
    out[4] = -py_math_1(asin, py_max(-1.0, py_min(1.0, c[6])), err);
    out[5] = atan2_of_finite(c[7], c[8], err);
}

/* -- exported ------------------------------------------------------------------------------- */

/* The layout this file was written for: ((parameters * 100 + state elements) * 100 + outputs) * 100
 * + inputs (the loader compares it with its own, and keeps the Python physics if they differ). */
KERNEL_EXPORT int navloop_ins_kernel_layout(void)
{
    return ((P_COUNT * 100 + N_STATE) * 100 + N_OUTPUTS) * 100 + N_INPUTS;
}

/* The published values of `state` into `out` (N_OUTPUTS): 0, or K_PYTHON (a non-finite element
 * of the velocity or the quaternion, or where Python would raise). */
KERNEL_EXPORT int navloop_ins_outputs(const double *state, double *out)
{
    int i, err = 0;
    double tmp[N_OUTPUTS];
    for (i = S_VN; i <= S_QZ; i++)
        if (!isfinite(state[i]))
            return K_PYTHON;
    outputs(state, tmp, &err);
    if (err)
        return K_PYTHON;
    for (i = 0; i < N_OUTPUTS; i++)
        out[i] = tmp[i];
    return K_OK;
}

/* StrapdownINS.step, then its outputs, on one array `io` = state (N_STATE) | outputs (N_OUTPUTS) |
 * inputs (N_INPUTS), so that Python packs and unpacks it in one call each: advance the state in
 * place by the inputs, then the outputs of the new state.  Returns 0 (both done), K_PYTHON with
 * the state untouched (the Python step runs instead), or K_OUTPUTS_DECLINED (the step done, the
 * outputs left to Python). */
KERNEL_EXPORT int navloop_ins_step(const double *params, double *io)
{
    double y[N_STATE];
    double *state = io, *out = io + N_STATE;
    const double *inputs = io + N_STATE + N_OUTPUTS;
    int i, err = 0;
    step(params, state, inputs, y, &err);
    if (err)
        return K_PYTHON;
    for (i = 0; i < N_STATE; i++)
        state[i] = y[i];
    return navloop_ins_outputs(state, out) == K_OK ? K_OK : K_OUTPUTS_DECLINED;
}
