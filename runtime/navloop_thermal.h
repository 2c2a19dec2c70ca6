/*
 * navloop_thermal.h -- the ten regressors of seed eq. (4) in C99, shared by the IMUErrors and
 * Compensator kernels: `navloop_models.sensor_parameters.thermal_terms` with the same
 * operations in the same order (TERM_NAMES order: 1, tau, tau^2, tau^3, dtau, dtau^2, dtau^3,
 * tau dtau, tau^2 dtau, tau^3 dtau), for the bit-identity rules of navloop_aircraft_kernel.c.
 */
#ifndef NAVLOOP_THERMAL_H
#define NAVLOOP_THERMAL_H

/* r[10] from the scaled temperature tau = 0.1 (T - T0) and rate dtau = 100 dT/dt */
static inline void thermal_terms(double tau, double dtau, double r[10])
{
    double t2 = tau * tau, t3 = t2 * tau;
    r[0] = 1.0;
    r[1] = tau;
    r[2] = t2;
    r[3] = t3;
    r[4] = dtau;
    r[5] = dtau * dtau;
    r[6] = dtau * dtau * dtau;
    r[7] = tau * dtau;
    r[8] = t2 * dtau;
    r[9] = t3 * dtau;
}

#endif /* NAVLOOP_THERMAL_H */
