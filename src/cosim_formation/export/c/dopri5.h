/*
 * Adaptive Dormand-Prince 5(4) integrator with error control (Hairer, Norsett, Wanner,
 * "Solving Ordinary Differential Equations I", section II.5 and II.4 for the step-size
 * control). Integrates x' = f(t, x) from t0 to t1 exactly, in as many accepted steps as the
 * tolerances need.
 */
#ifndef COSIM_DOPRI5_H
#define COSIM_DOPRI5_H

#include <stddef.h>

/* Right-hand side: writes dx = f(t, x); returns 0 on success, non-zero on failure. */
typedef int (*dopri5_rhs)(void *context, double t, const double *x, double *dx);

typedef struct {
    double rtol;        /* relative tolerance of the local error */
    double atol;        /* absolute tolerance of the local error */
    long max_steps;     /* attempted steps allowed in one call */
} dopri5_options;

typedef struct {
    long accepted;      /* accepted steps since the counters were reset */
    long rejected;      /* rejected steps since the counters were reset */
    long rhs_calls;     /* right-hand-side evaluations since the counters were reset */
} dopri5_counters;

enum {
    DOPRI5_OK = 0,
    DOPRI5_RHS_FAILED = 1,     /* the right-hand side returned an error */
    DOPRI5_NOT_FINITE = 2,     /* the solution or its derivative became NaN or infinite */
    DOPRI5_STEP_TOO_SMALL = 3, /* the step size fell below the round-off limit */
    DOPRI5_TOO_MANY_STEPS = 4  /* max_steps attempts did not reach t1 */
};

/* Size of the work array, in doubles, for a system of n states. */
#define DOPRI5_WORK_SIZE(n) (9 * (size_t)(n))

/*
 * Integrate from t0 to t1 (t1 >= t0); x (n) holds the initial state and receives the state
 * at t1 (on failure: the last accepted state, and *t_reached tells its time).
 * *h holds the first step size to try (0: choose from t1 - t0) and receives the step size
 * the controller proposes next (not shortened to hit t1), so that consecutive calls go on
 * where the last one stopped. work holds DOPRI5_WORK_SIZE(n) doubles.
 */
int dopri5_integrate(dopri5_rhs f, void *context, int n, double *x, double t0, double t1,
                     double *h, const dopri5_options *options, double *work,
                     dopri5_counters *counters, double *t_reached);

#endif
