/*
 * The source blocks (command generator, command stream, constant, formation geometry,
 * input and output disturbances) as discrete blocks (block_core.h), for the FMI 2.0 and
 * 3.0 interfaces of block_fmi2.c and block_fmi3.c.
 *
 * The generated block_config.h fixes the layout (see cosim_formation.blocks.sources.spec):
 * Real parameters [0, BLOCK_VR_INPUT) with the step grid h first, inputs
 * [BLOCK_VR_INPUT, BLOCK_VR_OUTPUT), outputs [BLOCK_VR_OUTPUT, BLOCK_N_REAL); SRC_KIND
 * says which block:
 *
 *   SRC_FUNCTIONS  outputs from sums of time-function terms (timefn_core.h): output o
 *                  with SRC_COPY[o] >= 0 first copies that input; function f then writes
 *                  (SRC_ADD 0) or adds (SRC_ADD 1, only when it has terms) its value to
 *                  output SRC_TARGET[f], and its rate to SRC_RATE_TARGET[f] (>= 0);
 *                  last, output o with SRC_ALIAS[o] >= 0 repeats that output;
 *   SRC_CONSTANT   output i is parameter SRC_VR_VALUE + i;
 *   SRC_FORMATION  SRC_N_ROWS rows: times at SRC_VR_TIME, row r's SRC_N_COLUMNS values
 *                  at SRC_VR_TABLE + r * SRC_N_COLUMNS; the outputs are those of the last
 *                  row whose time has come (row 0 before the first).
 *
 * Time: the outputs are those at the block's time, t0 after block_start; after
 * block_advance(t, dt) the time is t0 + k h with k = round((t + dt - t0) / h), the
 * master's t_k (h = 0: t + dt). A feedthrough block (the disturbances) is evaluated again
 * when an input changes. Parameters may be +inf where SRC_INF_ALLOWED (times: never);
 * every other value must be finite.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "block_core.h"
#include "timefn_core.h"

#define VR_H 0
#define VR_INPUT BLOCK_VR_INPUT
#define VR_OUTPUT BLOCK_VR_OUTPUT
#define N_INPUT (BLOCK_VR_OUTPUT - BLOCK_VR_INPUT)
#define N_OUTPUT (BLOCK_N_REAL - BLOCK_VR_OUTPUT)

struct BlockCore {
    double real[BLOCK_N_REAL];
    int integer[1];
    double t0, time; /* start time and the block's time, s */
    char message[320];
};

BLOCK_CORE_IN_ARRAYS

/* ---------------------------------------------------------------- parameters */

static const char *bad(BlockCore *core, int vr, const char *why) {
    snprintf(core->message, sizeof core->message, "parameter %s = %.17g %s",
             BLOCK_REAL_NAMES[vr], core->real[vr], why);
    return core->message;
}

static const char *check_values(BlockCore *core) {
    int vr;
    double h = core->real[VR_H];
    if (!(h >= 0.0) || !isfinite(h))
        return bad(core, VR_H, "must be finite and >= 0 (0: the importer's time)");
    for (vr = 0; vr < VR_INPUT; vr++) {
        double x = core->real[vr];
        if (SRC_INF_ALLOWED[vr] && (isnan(x) || x == -HUGE_VAL))
            return bad(core, vr, "must be a time (finite, or +inf: never)");
        if (!SRC_INF_ALLOWED[vr] && !isfinite(x)) return bad(core, vr, "must be finite");
    }
    return NULL;
}

static const char *check_terms(BlockCore *core) {
#if SRC_KIND == SRC_FUNCTIONS
    int k, at;
    const char *why;
    for (k = 0; k < SRC_N_TERMS; k++) {
        if ((why = tf_check(SRC_TERM_KIND[k], core->real + SRC_TERM_VR[k], SRC_TERM_KNOTS[k],
                            &at)))
            return bad(core, SRC_TERM_VR[k] + at, why);
    }
#elif SRC_KIND == SRC_FORMATION
    const double *time = core->real + SRC_VR_TIME;
    int r;
    for (r = 1; r < SRC_N_ROWS; r++) {
        if (!(time[r] > time[r - 1]) && !(isinf(time[r]) && isinf(time[r - 1])))
            return bad(core, SRC_VR_TIME + r, "must be after the row before it (the rows "
                       "after an unused one are unused too)");
    }
#else
    (void)core;
#endif
    return NULL;
}

/* ---------------------------------------------------------------- evaluation */

#if SRC_KIND == SRC_FUNCTIONS
/* Sum of the terms of function f, as TimeFunction.value_at (rate: rate_at) adds them. */
static double function_sum(const double *real, int f, double t, int rate) {
    double total = 0.0;
    int k;
    for (k = SRC_FIRST_TERM[f]; k < SRC_FIRST_TERM[f + 1]; k++) {
        const double *p = real + SRC_TERM_VR[k];
        if (rate) total += tf_rate(SRC_TERM_KIND[k], p, SRC_TERM_KNOTS[k], t, SRC_TIME_EPS);
        else total += tf_value(SRC_TERM_KIND[k], p, SRC_TERM_KNOTS[k], t, SRC_TIME_EPS);
    }
    return total;
}
#endif

const char *block_evaluate(BlockCore *core) {
    double *v = core->real, *y = core->real + VR_OUTPUT, t = core->time;
    int o;
#if SRC_KIND == SRC_FUNCTIONS
    int f;
    for (o = 0; o < N_OUTPUT; o++)
        if (SRC_COPY[o] >= 0) y[o] = v[VR_INPUT + SRC_COPY[o]];
    for (f = 0; f < SRC_N_FUNCTIONS; f++) {
        int has_terms = SRC_FIRST_TERM[f + 1] > SRC_FIRST_TERM[f];
        if (SRC_ADD && has_terms) y[SRC_TARGET[f]] += function_sum(v, f, t, 0);
        else if (!SRC_ADD) y[SRC_TARGET[f]] = function_sum(v, f, t, 0);
        if (SRC_RATE_TARGET[f] >= 0) y[SRC_RATE_TARGET[f]] = function_sum(v, f, t, 1);
    }
    for (o = 0; o < N_OUTPUT; o++)
        if (SRC_ALIAS[o] >= 0) y[o] = y[SRC_ALIAS[o]];
#elif SRC_KIND == SRC_CONSTANT
    (void)t;
    for (o = 0; o < N_OUTPUT; o++) y[o] = v[SRC_VR_VALUE + o];
#elif SRC_KIND == SRC_FORMATION
    int r, row = 0;
    for (r = 0; r < SRC_N_ROWS; r++)
        if (t >= v[SRC_VR_TIME + r] - SRC_TIME_EPS) row = r;
    for (o = 0; o < N_OUTPUT; o++) y[o] = v[SRC_VR_TABLE + row * SRC_N_COLUMNS + o];
#endif
    return NULL;
}

const char *block_start(BlockCore *core, double t0) {
    const char *problem;
    if ((problem = check_values(core)) || (problem = check_terms(core))) return problem;
    core->t0 = core->time = t0;
    return block_evaluate(core);
}

const char *block_advance(BlockCore *core, double t, double step) {
    double h = core->real[VR_H], end = t + step, n, k;
    if (!(step >= 0.0)) return "the communication step must be >= 0";
    if (fabs(t - core->time) > 1e-9 * fmax(1.0, fabs(core->time))) {
        snprintf(core->message, sizeof core->message,
                 "a step from t = %.17g, but the block is at t = %.17g", t, core->time);
        return core->message;
    }
    if (h > 0.0) {
        n = (end - core->t0) / h;
        k = nearbyint(n);
        if (fabs(n - k) > 1e-9 * fmax(1.0, fabs(k))) {
            snprintf(core->message, sizeof core->message,
                     "t + dt = %.17g is not on the grid t0 + k h (t0 = %.17g, h = %.17g); "
                     "set h = 0 to follow the importer's time", end, core->t0, h);
            return core->message;
        }
        end = core->t0 + k * h; /* the master's t_k = t0 + k * h */
    }
    core->time = end;
    return block_evaluate(core);
}
