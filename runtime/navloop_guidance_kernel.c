/*
 * navloop_guidance_kernel.c -- the PursuitGuidance FMU's command in C99.
 *
 * A compiled copy of what the FMU publishes at a step (`PursuitGuidance.outputs` of
 * src/navloop_models/guidance.py): the leading-point pursuit and the inverse dynamics of
 * `PursuitGuidance.command` (seed ch. 3, fig. 4; the rotating-Earth form of seed eq. (17)),
 * the control law (16) of `aero.control_law_16` (Newton in alpha, the drag polynomial of
 * seed eq. (17) by Horner's rule), the program trajectory r*(t) of `ProgramTrajectory`
 * (seed eq. (14)-(15), the cubic Hermite curve), and the distance to the terminal point
 * (`target_error_m`).  The Python stays the reference and the fallback.  `navloop build`
 * compiles this file like the Aircraft's (navloop/authoring/build_kernel.py) into
 * resources/libnavloop_guidance_kernel.so of the PursuitGuidance FMU, and
 * navloop_models/guidance_kernel.py loads it with ctypes.
 *
 * The rules are those of navloop_aircraft_kernel.c's head: every expression the Python one with
 * the same operations in the same order, no contraction, the library functions CPython calls
 * (navloop_pyfloat.h: math_1 for sin, cos and sqrt, float_pow for x ** 2, math.atan2, Python's
 * min and max, math.dist as CPython 3.11's vector_norm), and where Python would raise the
 * kernel returns K_PYTHON with nothing changed, so that the Python runs (and raises) instead.
 *
 * numpy on the Python path: `earth.geodetic_to_ecef` divides by numpy.hypot of two floats.
 * numpy's float64 hypot is libm's hypot (npy_hypot), and a float divided by a numpy float64 is
 * the IEEE quotient, so this file calls libm's hypot and divides (the divisor is never zero for
 * a finite latitude: cos and sin of it are never both zero).  No other numpy is on the path
 * (the Gauss-Legendre nodes of the program's duration are computed once, in Python).
 *
 * Constants (the program trajectory, the guidance and airframe parameters, pymap3d's WGS-84
 * ellipsoid, normal gravity, the ISA grid) come from Python in `params` (layout below, checked by
 * navloop_guidance_kernel_layout()); the drag coefficients (lowest power first) and the ISA
 * density column as arrays of their own.
 */
#include <float.h>
#include <math.h>

#include "navloop_atmosphere.h"
#include "navloop_pyfloat.h"

#define KERNEL_EXPORT __attribute__((visibility("default")))

/* layout of `params` (navloop_models/guidance_kernel.py, PARAMETER_LAYOUT, the same order) */
enum {
    P_DURATION,
    P_R0X, P_R0Y, P_R0Z, P_RTX, P_RTY, P_RTZ, P_V0X, P_V0Y, P_V0Z, P_VTX, P_VTY, P_VTZ,
    P_C_PE, /* 9: the program frame's DCM from ECEF, row by row */
    P_ORIGIN = P_C_PE + 9, /* 3: ECEF origin of the program frame */
    P_TARGET = P_ORIGIN + 3, /* 3: ECEF position of the terminal point */
    P_LEAD_TIME = P_TARGET + 3, P_MIN_HORIZON, P_ALPHA_MIN, P_ALPHA_MAX, P_BANK_MAX,
    P_MASS, P_ENGINE_ANGLE, P_WETTED_AREA, P_LIFT_SLOPE, P_ZERO_LIFT_AOA,
    P_ELL_A, P_ELL_B, P_ELL_A2, P_ELL_BA2,
    P_E2, P_GAMMA_E, P_K_SOMIGLIANA, P_TWO_OVER_A, P_ONE_F_M, P_TWO_F, P_THREE_OVER_A2, P_OMEGA_IE,
    P_ISA_H0, P_ISA_DH,
    P_COUNT
};

/* `inputs`: t s, lat rad, lon rad, h m, speed m/s, fpa rad, heading rad, the last alpha rad (the
 * Newton start); `out`: thrust N, alpha rad, bank rad, r*(t) (3) m, the distance to the terminal
 * point m, the leading point (3) m */
enum { N_INPUTS = 8, N_OUTPUTS = 10 };

/* kernel return codes: 0 done; otherwise Python would raise (or the input is outside what this
 * file reproduces), and the caller runs the Python instead */
enum { K_OK = 0, K_PYTHON = 1 };

/* earth.geodetic_to_ecef with the sines and cosines of the latitude and longitude given: pymap3d's
 * geodetic2ecef, the prime-vertical radius through numpy's (libm's) hypot */
static void geodetic_to_ecef(const double *p, double cl, double sl, double co, double so, double h, double out[3])
{
    const double n = p[P_ELL_A2] / hypot(p[P_ELL_A] * cl, p[P_ELL_B] * sl);
    out[0] = (n + h) * cl * co;
    out[1] = (n + h) * cl * so;
    out[2] = (n * p[P_ELL_BA2] + h) * sl;
}

/* earth.normal_gravity_m_s2 (its constants as navigation_terms has them: the same floats) */
static double normal_gravity(const double *p, double sl, double h, int *err)
{
    const double s2 = py_square_pow(sl, err);
    const double g0 = py_div(p[P_GAMMA_E] * (1.0 + p[P_K_SOMIGLIANA] * s2),
                             py_math_1(sqrt, 1.0 - p[P_E2] * s2, err), err);
    return g0 * (1.0 - p[P_TWO_OVER_A] * (p[P_ONE_F_M] - p[P_TWO_F] * s2) * h + p[P_THREE_OVER_A2] * py_square_pow(h, err));
}

/* ProgramTrajectory._state(t, order) for order 0 (position) or 1 (and velocity), with _hermite */
static void program_state(const double *p, double t, int order, double pos[3], double vel[3], int *err)
{
    const double T = p[P_DURATION];
    const double *r0 = p + P_R0X, *rT = p + P_RTX, *v0 = p + P_V0X, *vT = p + P_VTX;
    double s, s2, s3, h00, h10, h01, h11, h10_t, h11_t, d00, d10, d01, d11, dt;
    int i;
    if (t <= T) {
        s = py_div(py_max(t, 0.0), T, err);
        s2 = s * s;
        s3 = s * s * s;
        h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        h10 = s3 - 2.0 * s2 + s;
        h01 = -2.0 * s3 + 3.0 * s2;
        h11 = s3 - s2;
        h10_t = h10 * T;
        h11_t = h11 * T;
        for (i = 0; i < 3; i++)
            pos[i] = h00 * r0[i] + h10_t * v0[i] + h01 * rT[i] + h11_t * vT[i];
        if (order == 0)
            return;
        d00 = 6.0 * s2 - 6.0 * s;
        d10 = 3.0 * s2 - 4.0 * s + 1.0;
        d01 = -6.0 * s2 + 6.0 * s;
        d11 = 3.0 * s2 - 2.0 * s;
        for (i = 0; i < 3; i++)
            vel[i] = py_div(d00 * r0[i] + d01 * rT[i], T, err) + d10 * v0[i] + d11 * vT[i];
        return;
    }
    dt = t - T;
    for (i = 0; i < 3; i++) {
        pos[i] = rT[i] + vT[i] * dt;
        if (order != 0)
            vel[i] = vT[i];
    }
}

/* aero.drag_coefficient: Horner's rule over the n coefficients, highest power first */
static double drag_coefficient(const double *coeffs, int n, double c_y)
{
    double c = 0.0;
    int i;
    for (i = n - 1; i >= 0; i--)
        c = c * c_y + coeffs[i];
    return c;
}

/* aero.control_law_16: thrust (N) into *thrust_out, alpha (rad) returned */
static double control_law_16(const double *p, const double *coeffs, int n, double f_along, double f_normal,
                             double speed, double rho, double alpha_guess, double *thrust_out, int *err)
{
    const double m = p[P_MASS], ap = p[P_ENGINE_ANGLE], slope = p[P_LIFT_SLOPE];
    const double lo = p[P_ALPHA_MIN], hi = p[P_ALPHA_MAX];
    const double q_s = 0.5 * rho * speed * speed * p[P_WETTED_AREA];
    double alpha = py_min(py_max(alpha_guess, lo), hi), thrust, c_y, drag, lift, ang, ca, sa, h, dcx;
    double d_drag, d_thrust, dh, step, alpha_new;
    int k, i;
    for (k = 0; k < 30; k++) {
        c_y = slope * (alpha - p[P_ZERO_LIFT_AOA]);
        drag = drag_coefficient(coeffs, n, c_y) * q_s;
        lift = c_y * q_s;
        ang = alpha + ap;
        ca = py_math_1(cos, ang, err);
        sa = py_math_1(sin, ang, err);
        thrust = py_div(m * f_along + drag, ca, err);
        h = lift + thrust * sa - m * f_normal;
        dcx = 0.0;
        for (i = n - 1; i > 0; i--)
            dcx = dcx * c_y + (double)i * coeffs[i];
        d_drag = dcx * slope * q_s;
        d_thrust = py_div(d_drag, ca, err) + py_div(thrust * sa, ca, err);
        dh = slope * q_s + d_thrust * sa + thrust * ca;
        step = py_div(h, dh, err);
        if (*err)
            return 0.0; /* Python raised here: stop (a NaN could otherwise keep the loop going) */
        alpha_new = py_min(py_max(alpha - step, lo), hi);
        if (fabs(alpha_new - alpha) < 1e-12) {
            alpha = alpha_new;
            break;
        }
        alpha = alpha_new;
    }
    c_y = slope * (alpha - p[P_ZERO_LIFT_AOA]);
    *thrust_out = py_div(m * f_along + drag_coefficient(coeffs, n, c_y) * q_s, py_math_1(cos, alpha + ap, err), err);
    return alpha;
}

/* PursuitGuidance.outputs: command (thrust, alpha, bank), r*(t), the target distance, the leading
 * point */
static void outputs(const double *p, const double *coeffs, int n_drag, const double *isa, int n_isa,
                    const double *in, double *out, int *err)
{
    const double t = in[0], lat = in[1], lon = in[2], h = in[3], speed = in[4], fpa = in[5], heading = in[6];
    const double *c_pe = p + P_C_PE, *o = p + P_ORIGIN;
    double sl, cl, so, co, d[9], c_pn[9], x[3], dx[3], r[3], v_ned[3], v[3], c, horizon, r_l[3], v_l[3], h2;
    double a_p[3], a_n[3], w_ie[3], g, cor[3], f[3], ct, st, cp, sp, x_w[3], y_w[3], z_w[3];
    double f_along, f_right, f_up, bank, f_normal, rho, thrust = 0.0, alpha, bank_max = p[P_BANK_MAX];
    int i, j;

    /* c_pn = mat_mul(c_pe, transpose(earth.dcm_ecef_to_ned(lat, lon))) */
    sl = py_math_1(sin, lat, err);
    cl = py_math_1(cos, lat, err);
    so = py_math_1(sin, lon, err);
    co = py_math_1(cos, lon, err);
    d[0] = -sl * co; d[1] = -sl * so; d[2] = cl;
    d[3] = -so;      d[4] = co;       d[5] = 0.0;
    d[6] = -cl * co; d[7] = -cl * so; d[8] = -sl;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            c_pn[3 * i + j] = c_pe[3 * i] * d[3 * j] + c_pe[3 * i + 1] * d[3 * j + 1] + c_pe[3 * i + 2] * d[3 * j + 2];
    /* r = position_in_frame(lat, lon, h) */
    geodetic_to_ecef(p, cl, sl, co, so, h, x);
    for (i = 0; i < 3; i++)
        dx[i] = x[i] - o[i];
    for (i = 0; i < 3; i++)
        r[i] = c_pe[3 * i] * dx[0] + c_pe[3 * i + 1] * dx[1] + c_pe[3 * i + 2] * dx[2];
    /* velocity_ned, then mat_vec(c_pn, v_ned) */
    c = py_math_1(cos, fpa, err);
    v_ned[0] = speed * c * py_math_1(cos, heading, err);
    v_ned[1] = speed * c * py_math_1(sin, heading, err);
    v_ned[2] = -speed * py_math_1(sin, fpa, err);
    for (i = 0; i < 3; i++)
        v[i] = c_pn[3 * i] * v_ned[0] + c_pn[3 * i + 1] * v_ned[1] + c_pn[3 * i + 2] * v_ned[2];

    horizon = py_max(py_min(p[P_LEAD_TIME], p[P_DURATION] - t), p[P_MIN_HORIZON]);
    program_state(p, t + horizon, 1, r_l, v_l, err);
    h2 = py_square_pow(horizon, err);
    for (i = 0; i < 3; i++)
        a_p[i] = py_div(6.0 * (r_l[i] - r[i]), h2, err) - py_div(4.0 * v[i] + 2.0 * v_l[i], horizon, err);

    /* specific force relative to the rotating Earth, in local NED */
    for (j = 0; j < 3; j++)
        a_n[j] = c_pn[j] * a_p[0] + c_pn[3 + j] * a_p[1] + c_pn[6 + j] * a_p[2];
    w_ie[0] = p[P_OMEGA_IE] * cl;
    w_ie[1] = 0.0;
    w_ie[2] = -p[P_OMEGA_IE] * sl;
    g = normal_gravity(p, sl, h, err);
    cor[0] = w_ie[1] * v_ned[2] - w_ie[2] * v_ned[1];
    cor[1] = w_ie[2] * v_ned[0] - w_ie[0] * v_ned[2];
    cor[2] = w_ie[0] * v_ned[1] - w_ie[1] * v_ned[0];
    f[0] = a_n[0] + 2.0 * cor[0];
    f[1] = a_n[1] + 2.0 * cor[1];
    f[2] = a_n[2] - g + 2.0 * cor[2];

    /* the velocity frame at zero bank */
    ct = py_math_1(cos, fpa, err);
    st = py_math_1(sin, fpa, err);
    cp = py_math_1(cos, heading, err);
    sp = py_math_1(sin, heading, err);
    x_w[0] = ct * cp; x_w[1] = ct * sp; x_w[2] = -st;
    y_w[0] = -sp;     y_w[1] = cp;      y_w[2] = 0.0;
    z_w[0] = st * cp; z_w[1] = st * sp; z_w[2] = ct;
    f_along = f[0] * x_w[0] + f[1] * x_w[1] + f[2] * x_w[2];
    f_right = f[0] * y_w[0] + f[1] * y_w[1];
    f_up = -(f[0] * z_w[0] + f[1] * z_w[1] + f[2] * z_w[2]);
    if (!isfinite(f_right) || !isfinite(f_up)) { /* math.atan2 and copysign of those: left to Python */
        *err = 1;
        return;
    }
    bank = f_up > 0.0 ? py_atan2(f_right, f_up) : copysign(bank_max, f_right);
    bank = py_min(py_max(bank, -bank_max), bank_max);
    f_normal = f_up * py_math_1(cos, bank, err) + f_right * py_math_1(sin, bank, err);

    rho = navloop_isa_interp(p[P_ISA_H0], p[P_ISA_DH], isa, n_isa, h, err);
    if (*err)
        return;
    alpha = control_law_16(p, coeffs, n_drag, f_along, f_normal, speed, rho, in[7], &thrust, err);
    out[0] = thrust;
    out[1] = alpha;
    out[2] = bank;
    /* program.position(t), then target_error_m: math.dist(geodetic_to_ecef(lat, lon, h), target) */
    program_state(p, t, 0, out + 3, v_l, err);
    out[6] = py_dist3(x, p + P_TARGET, err);
    for (i = 0; i < 3; i++)
        out[7 + i] = r_l[i];
}

/* -- exported ------------------------------------------------------------------------------- */

/* The layout this file was written for: (number of parameters * 100 + inputs) * 100 + outputs
 * (the loader compares it with its own, and keeps the Python physics if they differ). */
KERNEL_EXPORT int navloop_guidance_kernel_layout(void)
{
    return (P_COUNT * 100 + N_INPUTS) * 100 + N_OUTPUTS;
}

/* What the FMU publishes for `inputs` (N_INPUTS, layout above) into `out` (N_OUTPUTS), with the
 * n_drag drag coefficients `coeffs` and the n_isa >= 2 ISA densities `isa`: 0, or K_PYTHON (a
 * non-finite input, or where Python would raise) with `out` not to be read. */
KERNEL_EXPORT int navloop_guidance_outputs(const double *params, const double *coeffs, int n_drag, const double *isa,
                                           int n_isa, const double *inputs, double *out)
{
    int i, err = 0;
    if (n_isa < 2 || n_drag < 0)
        return K_PYTHON;
    for (i = 0; i < N_INPUTS; i++)
        if (!isfinite(inputs[i]))
            return K_PYTHON;
    outputs(params, coeffs, n_drag, isa, n_isa, inputs, out, &err);
    return err ? K_PYTHON : K_OK;
}

/* math.dist(p, q) of two 3-points as py_dist3 computes it (for the tests): 0, or K_PYTHON if it
 * declines */
KERNEL_EXPORT int navloop_guidance_kernel_dist(const double *p, const double *q, double *out)
{
    int err = 0;
    *out = py_dist3(p, q, &err);
    return err ? K_PYTHON : K_OK;
}
