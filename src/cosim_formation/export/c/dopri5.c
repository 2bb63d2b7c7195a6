/* Dormand-Prince 5(4) with FSAL and a standard step-size controller; see dopri5.h. */
#include "dopri5.h"

#include <float.h>
#include <math.h>

/* Butcher tableau of Dormand and Prince (1980). */
static const double C2 = 1.0 / 5.0, C3 = 3.0 / 10.0, C4 = 4.0 / 5.0, C5 = 8.0 / 9.0;
static const double A21 = 1.0 / 5.0;
static const double A31 = 3.0 / 40.0, A32 = 9.0 / 40.0;
static const double A41 = 44.0 / 45.0, A42 = -56.0 / 15.0, A43 = 32.0 / 9.0;
static const double A51 = 19372.0 / 6561.0, A52 = -25360.0 / 2187.0, A53 = 64448.0 / 6561.0,
                    A54 = -212.0 / 729.0;
static const double A61 = 9017.0 / 3168.0, A62 = -355.0 / 33.0, A63 = 46732.0 / 5247.0,
                    A64 = 49.0 / 176.0, A65 = -5103.0 / 18656.0;
static const double A71 = 35.0 / 384.0, A73 = 500.0 / 1113.0, A74 = 125.0 / 192.0,
                    A75 = -2187.0 / 6784.0, A76 = 11.0 / 84.0;
/* Error coefficients: 5th-order weights minus 4th-order weights. */
static const double E1 = 71.0 / 57600.0, E3 = -71.0 / 16695.0, E4 = 71.0 / 1920.0,
                    E5 = -17253.0 / 339200.0, E6 = 22.0 / 525.0, E7 = -1.0 / 40.0;

static int all_finite(int n, const double *v) {
    int i;
    for (i = 0; i < n; i++) {
        if (!isfinite(v[i])) return 0;
    }
    return 1;
}

static int call_rhs(dopri5_rhs f, void *context, double t, const double *x, double *dx,
                    int n, dopri5_counters *counters) {
    counters->rhs_calls++;
    if (f(context, t, x, dx) != 0) return DOPRI5_RHS_FAILED;
    return all_finite(n, dx) ? DOPRI5_OK : DOPRI5_NOT_FINITE;
}

/* One trial step of size h from (t, x) with k1 = f(t, x); fills xnew, k7 = f(t+h, xnew) and
 * returns the scaled error norm (infinite when a stage is not finite). */
static double trial_step(dopri5_rhs f, void *context, int n, double t, const double *x,
                         double h, const double *k1, double *k2, double *k3, double *k4,
                         double *k5, double *k6, double *k7, double *xs, double *xnew,
                         const dopri5_options *o, dopri5_counters *counters, int *status) {
    int i;
    double err = 0.0;
    for (i = 0; i < n; i++) xs[i] = x[i] + h * A21 * k1[i];
    if ((*status = call_rhs(f, context, t + C2 * h, xs, k2, n, counters))) return INFINITY;
    for (i = 0; i < n; i++) xs[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
    if ((*status = call_rhs(f, context, t + C3 * h, xs, k3, n, counters))) return INFINITY;
    for (i = 0; i < n; i++) xs[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
    if ((*status = call_rhs(f, context, t + C4 * h, xs, k4, n, counters))) return INFINITY;
    for (i = 0; i < n; i++)
        xs[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
    if ((*status = call_rhs(f, context, t + C5 * h, xs, k5, n, counters))) return INFINITY;
    for (i = 0; i < n; i++)
        xs[i] = x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] +
                            A65 * k5[i]);
    if ((*status = call_rhs(f, context, t + h, xs, k6, n, counters))) return INFINITY;
    for (i = 0; i < n; i++)
        xnew[i] = x[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] +
                              A76 * k6[i]);
    if ((*status = call_rhs(f, context, t + h, xnew, k7, n, counters))) return INFINITY;
    for (i = 0; i < n; i++) {
        double e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] +
                        E7 * k7[i]);
        double scale = o->atol + o->rtol * fmax(fabs(x[i]), fabs(xnew[i]));
        err += (e / scale) * (e / scale);
    }
    return n > 0 ? sqrt(err / n) : 0.0;
}

int dopri5_integrate(dopri5_rhs f, void *context, int n, double *x, double t0, double t1,
                     double *h, const dopri5_options *o, double *work,
                     dopri5_counters *counters, double *t_reached) {
    double *k1 = work, *k2 = work + n, *k3 = work + 2 * n, *k4 = work + 3 * n;
    double *k5 = work + 4 * n, *k6 = work + 5 * n, *k7 = work + 6 * n;
    double *xs = work + 7 * n, *xnew = work + 8 * n;
    double t = t0, step = *h, *swap;
    long attempts = 0;
    int status, i, last_rejected = 0;

    *t_reached = t0;
    if (!(t1 > t0)) return DOPRI5_OK;
    if (!(step > 0.0) || !isfinite(step)) step = t1 - t0;
    if ((status = call_rhs(f, context, t, x, k1, n, counters))) return status;

    while (t < t1) {
        double remaining = t1 - t, trial = step < remaining ? step : remaining, err, factor;
        int hits_end = step >= remaining;
        /* A last piece below round-off of t1 is absorbed into the step before it. */
        if (remaining <= 4.0 * DBL_EPSILON * fmax(fabs(t1), 1.0)) break;
        if (++attempts > o->max_steps) return DOPRI5_TOO_MANY_STEPS;
        if (trial <= 4.0 * DBL_EPSILON * fmax(fabs(t), 1.0)) return DOPRI5_STEP_TOO_SMALL;
        status = DOPRI5_OK;
        err = trial_step(f, context, n, t, x, trial, k1, k2, k3, k4, k5, k6, k7, xs, xnew,
                         o, counters, &status);
        if (status == DOPRI5_RHS_FAILED) return status;
        if (err <= 1.0) {
            /* Accept; FSAL: k7 = f(t + trial, xnew) is the next step's k1. */
            t = hits_end ? t1 : t + trial;
            for (i = 0; i < n; i++) x[i] = xnew[i];
            swap = k1; k1 = k7; k7 = swap;
            counters->accepted++;
            *t_reached = t;
            factor = err > 0.0 ? 0.9 * pow(err, -0.2) : 5.0;
            if (factor > 5.0) factor = 5.0;
            if (last_rejected && factor > 1.0) factor = 1.0;
            if (factor < 0.2) factor = 0.2;
            /* Keep the controller's own step when the last piece was cut to reach t1. */
            if (!(hits_end && trial < step)) step = trial * factor;
            last_rejected = 0;
        } else {
            counters->rejected++;
            factor = isfinite(err) ? 0.9 * pow(err, -0.2) : 0.2;
            if (factor < 0.2) factor = 0.2;
            step = trial * factor;
            last_rejected = 1;
        }
    }
    *t_reached = t1;
    *h = step;
    return DOPRI5_OK;
}
