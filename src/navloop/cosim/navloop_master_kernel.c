/*
 * navloop_master_kernel.c -- the co-simulation master's time loop in C99.
 *
 * A compiled copy of `navloop.cosim.loop.run_loop` between two recording points: for each
 * communication step, in Gauss-Seidel or Jacobi order, every unit's connected inputs are
 * gathered from its sources' output buffers (value * factor + offset), set with fmi2SetReal, the
 * external table's row is set, fmi2DoStep is called, and the needed outputs are read back with
 * fmi2GetReal and checked finite.  The calls are the FMUs' own fmi2 functions, the pointers the
 * Python loop calls through ctypes; the arithmetic is the Python loop's, operation for operation
 * (compiled with -ffp-contract=off -fno-fast-math), so that a run is equal to the Python loop's
 * to the last bit (tests/unit/cosim/test_native_loop.py).  The Python loop stays the reference
 * and the fallback (navloop/cosim/native_loop.py says when it runs).
 *
 * Called through ctypes.pydll with the GIL held, as the Python loop calls the FMUs
 * (navloop.cosim.fmu.load_holding_gil): the Python FMUs' runtime takes the GIL re-entrantly.
 *
 * It stops at the first failing call and says where (unit, phase, time); the caller raises the
 * error the Python loop would have raised, with the FMU's own last log line.
 */
#include <math.h>
#include <stddef.h>

#define KERNEL_EXPORT __attribute__((visibility("default")))

typedef int (*set_real_fn)(void *, const unsigned int *, size_t, const double *);
typedef int (*get_real_fn)(void *, const unsigned int *, size_t, double *);
typedef int (*do_step_fn)(void *, double, double, int);

/* one unit, as navloop.cosim.native_loop.CUnit lays it out (the same order) */
typedef struct {
    void *component;
    set_real_fn set_real;
    get_real_fn get_real;
    do_step_fn do_step;
    size_t n_in;
    const unsigned int *in_vrs;
    double *in_buf;
    const double *const *in_src; /* per input: the source unit's output buffer */
    const long *in_slot;
    const double *in_factor;
    const double *in_offset;
    size_t n_out;
    const unsigned int *out_vrs;
    double *out_buf;
    size_t n_ext;                /* 0: no external inputs */
    const unsigned int *ext_vrs;
    double *ext_buf;
    const double *ext_table;     /* rows x n_ext, row-major */
} Unit;

/* where a call failed (phase); 0 is none */
enum { OK = 0, FAIL_SET = 1, FAIL_EXT = 2, FAIL_STEP = 3, FAIL_GET = 4, FAIL_NONFINITE = 5 };

enum { FMI2_WARNING = 1 };


KERNEL_EXPORT int navloop_master_layout(void)
{
    return (int)(sizeof(Unit) / sizeof(void *)) * 100 + 1;
}

/* Unit.set_inputs */
static int set_inputs(Unit *u)
{
    size_t j;
    if (u->n_in == 0)
        return OK;
    for (j = 0; j < u->n_in; j++)
        u->in_buf[j] = u->in_src[j][u->in_slot[j]] * u->in_factor[j] + u->in_offset[j];
    return u->set_real(u->component, u->in_vrs, u->n_in, u->in_buf) > FMI2_WARNING ? FAIL_SET : OK;
}

/* Unit.set_external of table row `row` */
static int set_external(Unit *u, long row)
{
    size_t j;
    const double *r = u->ext_table + (size_t)row * u->n_ext;
    for (j = 0; j < u->n_ext; j++)
        u->ext_buf[j] = r[j];
    return u->set_real(u->component, u->ext_vrs, u->n_ext, u->ext_buf) > FMI2_WARNING ? FAIL_EXT : OK;
}

/* Unit.get_outputs; *bad: the first non-finite output */
static int get_outputs(Unit *u, long *bad)
{
    size_t j;
    if (u->n_out == 0)
        return OK;
    if (u->get_real(u->component, u->out_vrs, u->n_out, u->out_buf) > FMI2_WARNING)
        return FAIL_GET;
    for (j = 0; j < u->n_out; j++) {
        if (!isfinite(u->out_buf[j])) {
            *bad = (long)j;
            return FAIL_NONFINITE;
        }
    }
    return OK;
}

/*
 * Steps k0 .. k1-1 of the grid `steps` (navloop.cosim.loop.time_grid), from the time *t; on
 * return *t is the time after the last step done.  where[0] / where[1]: the unit index and the
 * step's start time, written as the Python loop writes its crash beacon.  Returns OK, or the
 * phase that failed with *failed_unit, *failed_t (the time the Python loop reports: the step's
 * start for set/step, its end for get) and *bad (the non-finite output's slot).
 */
KERNEL_EXPORT int navloop_master_steps(Unit *units, int n_units, const double *steps, long k0, long k1,
                                       long n_full, double start_time_s, double step_s, double stop_time_s,
                                       int gauss_seidel, double *where, double *t, int *failed_unit,
                                       double *failed_t, long *bad)
{
    long k;
    int i, code;
    double tk = *t, h, t_end;
    for (k = k0; k < k1; k++) {
        h = steps[k];
        where[1] = tk;
        t_end = tk + h;
        if (gauss_seidel) {
            for (i = 0; i < n_units; i++) {
                Unit *u = &units[i];
                where[0] = (double)i;
                *failed_unit = i;
                *failed_t = tk;
                if ((code = set_inputs(u)) != OK)
                    return code;
                if (u->n_ext && (code = set_external(u, k + 1)) != OK)
                    return code;
                if (u->do_step(u->component, tk, h, 1) > FMI2_WARNING)
                    return FAIL_STEP;
                *failed_t = t_end;
                if ((code = get_outputs(u, bad)) != OK)
                    return code;
            }
        } else {
            for (i = 0; i < n_units; i++) {
                Unit *u = &units[i];
                where[0] = (double)i;
                *failed_unit = i;
                *failed_t = tk;
                if ((code = set_inputs(u)) != OK)
                    return code;
                if (u->n_ext && (code = set_external(u, k)) != OK)
                    return code;
            }
            for (i = 0; i < n_units; i++) {
                Unit *u = &units[i];
                where[0] = (double)i;
                *failed_unit = i;
                if (u->do_step(u->component, tk, h, 1) > FMI2_WARNING)
                    return FAIL_STEP;
            }
            for (i = 0; i < n_units; i++) {
                where[0] = (double)i;
                *failed_unit = i;
                *failed_t = t_end;
                if ((code = get_outputs(&units[i], bad)) != OK)
                    return code;
            }
        }
        tk = k < n_full ? start_time_s + step_s * (double)(k + 1) : stop_time_s;
        *t = tk;
    }
    return OK;
}
