/*
 * navloop_atmosphere.h -- navloop_models.atmosphere's table interpolation in C99, for the FMUs'
 * compiled kernels (runtime/navloop_*_kernel.c), with the same operations in the same order so
 * that a kernel reads the ISA table to the last bit as the Python physics does.
 */
#ifndef NAVLOOP_ATMOSPHERE_H
#define NAVLOOP_ATMOSPHERE_H

#include <math.h>

/* atmosphere._interp: linear interpolation in the column of n >= 2 values tabulated from h0_m
 * every dh_m metres; int() of the position truncates, and int() of a NaN or an infinity raises
 * in Python (err set to 1) */
static inline double navloop_isa_interp(double h0_m, double dh_m, const double *column, int n, double height_m,
                                        int *err)
{
    double x = (height_m - h0_m) / dh_m;
    long i;
    double w;
    if (x <= 0.0)
        return column[0];
    if (!isfinite(x)) {
        *err = 1;
        return 0.0;
    }
    if (x >= (double)(n - 1))
        return column[n - 1];
    i = (long)x;
    w = x - (double)i;
    return column[i] + w * (column[i + 1] - column[i]);
}

#endif /* NAVLOOP_ATMOSPHERE_H */
