/* The co-simulation master's inner loop in C: set inputs, fmi2DoStep, get outputs, for a block of steps.
 *
 * One call from Python (cosim/engine/cloop.py, through ctypes) runs up to n steps of the fixed-step
 * master of cosim/engine/master.py over FMUs given by their own fmi2 function pointers (from the
 * binaries fmpy loaded: ours or a vendor's), and writes one row per step (the time t0 + (k+1) h and
 * every output, as doubles) into the caller's buffer.  It performs the same FMI calls in the same order
 * with the same values as the Python loop, which stays the reference (tests/engine/test_cloop.py):
 *
 *   jacobi        for every unit: set its inputs from the outputs of the step before;
 *                 for every unit: fmi2DoStep(t0 + k h, h); for every unit: get its outputs
 *   gauss-seidel  for every unit in order: set inputs from the latest outputs, fmi2DoStep, get outputs
 *
 * Inputs per FMI type, one call each (Real, Integer, Boolean), in connection order; a connection with a
 * factor or offset passes v * factor + offset (computed only then, as Python does: -0.0 stays -0.0).
 * Integer and Boolean inputs take (int) of the value and their call is skipped while the values equal
 * those set before (the FMU keeps an input until it is set again).  Outputs per type, one call each,
 * scattered to their columns; Booleans as 0.0 / 1.0.  Built with -ffp-contract=off: no fused
 * multiply-add, so t0 + k h and v f + o round exactly as in Python.
 *
 * A failing call ends the block: the return value is the number of complete steps, err[] names the
 * unit, the call (CM_STEP, CM_GET + type, CM_SET + type) and its status; Python raises the same
 * error as its own loop.  Nothing here allocates, prints or knows of Python.
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#define EXPORT __attribute__((visibility("default")))

typedef int (*get_real_t)(void *, const unsigned *, size_t, double *);
typedef int (*get_int_t)(void *, const unsigned *, size_t, int *);
typedef int (*set_real_t)(void *, const unsigned *, size_t, const double *);
typedef int (*set_int_t)(void *, const unsigned *, size_t, const int *);
typedef int (*do_step_t)(void *, double, double, int);

enum { T_REAL = 0, T_INT = 1, T_BOOL = 2, NTYPES = 3 };
enum { CM_STEP = 0, CM_GET = 1, CM_SET = 4 };   /* CM_GET + type, CM_SET + type */

/* One unit (mirrored by cosim.engine.cloop._Unit). */
typedef struct {
    void *comp;                  /* the fmi2Component */
    void *get[NTYPES];           /* fmi2GetReal, fmi2GetInteger, fmi2GetBoolean */
    void *set[NTYPES];           /* fmi2SetReal, fmi2SetInteger, fmi2SetBoolean */
    void *do_step;               /* fmi2DoStep */
    int n_out[NTYPES];
    unsigned *out_vr[NTYPES];    /* value references of the outputs of a type */
    int *out_col[NTYPES];        /* their columns in vals */
    int n_in[NTYPES];
    unsigned *in_vr[NTYPES];     /* value references of the connected inputs of a type */
    int *in_src[NTYPES];         /* column in vals of the output feeding each */
    double *in_factor[NTYPES];
    double *in_offset[NTYPES];
    int *in_scaled[NTYPES];      /* factor != 1 or offset != 0 */
    int *in_cache[NTYPES];       /* Integer, Boolean: the values set last */
    double *rbuf;                /* scratch: as many doubles as the unit's largest group */
    int *ibuf;                   /* scratch: as many ints */
    int discrete_set;            /* the discrete inputs were set once */
} cm_unit;

static inline double feed(const cm_unit *u, int t, int i, const double *vals)
{
    double v = vals[u->in_src[t][i]];
    return u->in_scaled[t][i] ? v * u->in_factor[t][i] + u->in_offset[t][i] : v;
}

static int set_inputs(cm_unit *u, const double *vals, int *what)
{
    int n = u->n_in[T_REAL], s;
    if (n) {
        for (int i = 0; i < n; i++) u->rbuf[i] = feed(u, T_REAL, i, vals);
        s = ((set_real_t)u->set[T_REAL])(u->comp, u->in_vr[T_REAL], (size_t)n, u->rbuf);
        if (s > 1) { *what = CM_SET + T_REAL; return s; }
    }
    for (int t = T_INT; t <= T_BOOL; t++) {
        n = u->n_in[t];
        if (!n) continue;
        int same = 1;
        for (int i = 0; i < n; i++) {
            int v = (int)feed(u, t, i, vals);
            if (v != u->in_cache[t][i]) same = 0;
            u->ibuf[i] = v;
        }
        if (same && u->discrete_set) continue;
        memcpy(u->in_cache[t], u->ibuf, (size_t)n * sizeof(int));
        s = ((set_int_t)u->set[t])(u->comp, u->in_vr[t], (size_t)n, u->in_cache[t]);
        if (s > 1) { *what = CM_SET + t; return s; }
    }
    u->discrete_set = 1;
    return 0;
}

static int get_outputs(cm_unit *u, double *vals, int *what)
{
    int n = u->n_out[T_REAL], s;
    if (n) {
        s = ((get_real_t)u->get[T_REAL])(u->comp, u->out_vr[T_REAL], (size_t)n, u->rbuf);
        if (s > 1) { *what = CM_GET + T_REAL; return s; }
        for (int i = 0; i < n; i++) vals[u->out_col[T_REAL][i]] = u->rbuf[i];
    }
    for (int t = T_INT; t <= T_BOOL; t++) {
        n = u->n_out[t];
        if (!n) continue;
        s = ((get_int_t)u->get[t])(u->comp, u->out_vr[t], (size_t)n, u->ibuf);
        if (s > 1) { *what = CM_GET + t; return s; }
        for (int i = 0; i < n; i++)
            vals[u->out_col[t][i]] = t == T_BOOL ? (u->ibuf[i] != 0 ? 1.0 : 0.0) : (double)u->ibuf[i];
    }
    return 0;
}

/* Steps k0 .. k0 + n - 1 of t_k = t0 + k h.  vals (ncols doubles) holds the outputs of step k0 on entry
 * and of the last complete step on return; row j of rows (1 + ncols doubles, may be NULL) is the time
 * t0 + (k0 + j + 1) h and vals after step k0 + j.  After every step the stop request is polled: the
 * flag *stop_flag (when not NULL) and stop_cb() (when not NULL, the caller's should_stop); a request
 * ends the block after that step with err[0] = -2.  Returns the number of complete steps; on a failure
 * err = {unit, call, status, step k}. */
typedef int (*stop_cb_t)(void);

static inline double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* With prof (3 doubles a unit: set inputs, doStep, get outputs; seconds, accumulated), every call is timed. */
#define TIMED(slot, call) \
    do { if (prof) { double t_ = now(); call; prof[3 * d + (slot)] += now() - t_; } else { call; } } while (0)

EXPORT int64_t cm_run(cm_unit *units, int n_units, const int *order, int gauss_seidel, double t0, double h,
                      int64_t k0, int64_t n, double *vals, int ncols, double *rows, int64_t *err,
                      const volatile int *stop_flag, stop_cb_t stop_cb, double *prof)
{
    err[0] = -1;
    int what = 0, s = 0;
    for (int64_t j = 0; j < n; j++) {
        int64_t k = k0 + j;
        double t = t0 + (double)k * h;
        int d = 0;
        if (gauss_seidel) {
            for (int i = 0; i < n_units; i++) {
                cm_unit *u = &units[d = order[i]];
                TIMED(0, s = set_inputs(u, vals, &what));
                if (s) goto fail;
                TIMED(1, s = ((do_step_t)u->do_step)(u->comp, t, h, 1));
                if (s) { what = CM_STEP; goto fail; }
                TIMED(2, s = get_outputs(u, vals, &what));
                if (s) goto fail;
            }
        } else {
            for (int i = 0; i < n_units; i++) {
                d = order[i];
                TIMED(0, s = set_inputs(&units[d], vals, &what));
                if (s) goto fail;
            }
            for (int i = 0; i < n_units; i++) {
                cm_unit *u = &units[d = order[i]];
                TIMED(1, s = ((do_step_t)u->do_step)(u->comp, t, h, 1));
                if (s) { what = CM_STEP; goto fail; }
            }
            for (d = 0; d < n_units; d++) {
                TIMED(2, s = get_outputs(&units[d], vals, &what));
                if (s) goto fail;
            }
        }
        if (rows) {
            double *row = rows + j * (int64_t)(ncols + 1);
            row[0] = t0 + (double)(k + 1) * h;
            memcpy(row + 1, vals, (size_t)ncols * sizeof(double));
        }
        if ((stop_flag && *stop_flag) || (stop_cb && stop_cb())) {
            err[0] = -2;
            return j + 1;
        }
        continue;
    fail:
        err[0] = d; err[1] = what; err[2] = s; err[3] = k;
        return j;
    }
    return n;
}

/* The size of cm_unit, for the Python side to check its mirror. */
EXPORT size_t cm_unit_size(void) { return sizeof(cm_unit); }
