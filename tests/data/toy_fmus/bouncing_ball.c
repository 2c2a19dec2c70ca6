/*
 * Bouncing ball (textbook): h'' = -g; at h = 0 the velocity reverses, v -> -e v.
 * Inside fmi2DoStep the free flight is integrated exactly (a parabola) and every impact in
 * the step is found in closed form (the smaller positive root of h + v s - g s^2 / 2 = 0),
 * so the output is exact up to rounding; a ball whose rebound speed falls below
 * V_REST_M_S stays on the ground (the Zeno point).
 * Real variables: 0 h_m (output), 1 v_m_s (output), 2 h0_m, 3 v0_m_s, 4 g_m_s2,
 * 5 e (parameters).
 */
#include <math.h>
#define NR 6
#ifndef MODEL_GUID
#define MODEL_GUID "{navloop-toy-bouncing-ball}"
#endif
static const double START[NR] = {1.0, 0.0, 1.0, 0.0, 9.81, 0.7};
#define V_REST_M_S 1e-9

static void model_init(double *r) { r[0] = r[2]; r[1] = r[3]; }

static int model_step(double *r, double t, double h) {
    double hh = r[0], v = r[1], g = r[4], e = r[5], left = h;
    (void)t;
    while (left > 0.0) {
        /* time to impact: h + v s - g s^2/2 = 0, s > 0 (numerically stable form) */
        double disc = v * v + 2.0 * g * (hh > 0.0 ? hh : 0.0), s;
        if (hh <= 0.0 && fabs(v) <= V_REST_M_S) { hh = 0.0; v = 0.0; break; }
        /* rising: (v + sqrt(disc)) / g; falling: the same root without cancellation */
        s = v > 0.0 ? (v + sqrt(disc)) / g : 2.0 * hh / (sqrt(disc) - v);
        if (s >= left) {
            hh += v * left - 0.5 * g * left * left;
            v -= g * left;
            break;
        }
        v = -e * (v - g * s);
        hh = 0.0;
        left -= s;
        if (fabs(v) <= V_REST_M_S) { v = 0.0; break; }
    }
    r[0] = hh;
    r[1] = v;
    return 0;
}

#include "toy_fmi2.h"
