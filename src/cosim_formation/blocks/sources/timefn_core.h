/*
 * The terms of cosim_formation.blocks.sources.timefunctions in C, with the same arithmetic
 * in the same order, so that a value is the same double as the Python term's (compiled in
 * ISO C mode, -std=c99, where the compiler does not contract a * b + c into one rounding).
 *
 * A term is its kind and its parameters p, laid out as the FMU's variables are:
 *   TF_STEP       value, start, duration        (duration +inf: a step, not a pulse)
 *   TF_RAMP       slope, start, stop            (stop +inf: never held)
 *   TF_SINE       amplitude, omega, phase, bias, start
 *   TF_WAYPOINTS  times[knots], points[knots]
 * A switch at time s has happened at t when t >= s - eps (eps: the master's TIME_EPS);
 * a start of +inf never happens. Python's None (no duration, no stop) is +inf here: the
 * Python terms give the same numbers for both.
 */
#ifndef COSIM_TIMEFN_CORE_H
#define COSIM_TIMEFN_CORE_H

#define TF_STEP 1
#define TF_RAMP 2
#define TF_SINE 3
#define TF_WAYPOINTS 4

/* Value at t (Term.value_at). */
double tf_value(int kind, const double *p, int knots, double t, double eps);
/* Rate just after t (Term.rate_at), unit of the signal per s. */
double tf_rate(int kind, const double *p, int knots, double t, double eps);
/* numpy.interp(x, xp, fp) for n >= 1 strictly increasing xp: the same double. */
double tf_interp(double x, const double *xp, const double *fp, int n);
/* NULL when the parameters are allowed; else why not, with *bad the offset in p of the
 * parameter at fault. */
const char *tf_check(int kind, const double *p, int knots, int *bad);

#endif
