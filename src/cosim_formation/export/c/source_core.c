/*
 * The model core of the source FMUs (command generator, command stream, constant,
 * formation geometry, input and output disturbances): the interface of model_core.h, so
 * that the generic FMI 2.0 and 3.0 shells (fmi2_shell.c, fmi3_shell.c on shell_common.c)
 * wrap it unchanged, with no continuous state (NX = 0) and no integrator.
 *
 * The generated model_defs.h fixes the sizes and the layout (see
 * cosim_formation.export.source_fmus): the parameters [VR_P, VR_P + NP) with the step
 * grid h at VR_H, the start time t0 (a local variable) at VR_T0, the inputs
 * [VR_U, VR_U + SRC_N_INPUTS) and the outputs [VR_YA, VR_YA + NYA) (NU, at least 1,
 * only sizes model_core.h's Jacobian array); SRC_KIND says which block:
 *
 *   SRC_FUNCTIONS  outputs from sums of time-function terms (timefn_core.h): output
 *                  SRC_COPY[o] >= 0 first copies that input; function f then writes
 *                  (SRC_ADD 0) or adds (SRC_ADD 1, only when it has terms) its value to
 *                  output SRC_TARGET[f], and its rate to SRC_RATE_TARGET[f] (>= 0);
 *                  last, output o with SRC_ALIAS[o] >= 0 repeats that output;
 *   SRC_CONSTANT   output i is parameter SRC_VR_VALUE + i;
 *   SRC_FORMATION  SRC_N_ROWS rows: times at SRC_VR_TIME, row r's SRC_N_COLUMNS values
 *                  at SRC_VR_TABLE + r * SRC_N_COLUMNS; the outputs are the last row
 *                  whose time has come (row 0 before the first).
 *
 * Time: the outputs are those at the instance's time, evaluated when read after
 * anything changed (an input, a parameter, the time), so an output read after an input
 * was set shows the new input (direct feedthrough). After doStep(t, dt) the time is
 * t0 + k h, k = round((t + dt - t0) / h), the master's t_k; h = 0: t + dt.
 *
 * Parameters are checked whenever the outputs are evaluated in a setup phase, so at
 * ExitInitializationMode at the latest: a bad one is logged with its name, and the call
 * fails. The core logs through the Shell it is the first member of (shell_common.h).
 * Times may be +inf (SRC_INF_ALLOWED): never; every other variable must be finite.
 */
#include "model_core.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "shell_common.h"
#include "timefn_core.h"

#define DIRTY_OUTPUTS 1
#define DIRTY_PARAMETERS 2
#define DIRTY_ALL (DIRTY_OUTPUTS | DIRTY_PARAMETERS)

/* Serialised state: this header, then the CoreState bytes. */
typedef struct {
    char magic[8];
    char guid[40];
    size_t size;
} SerialHeader;

static const char SERIAL_MAGIC[8] = "CFSOURC";

static int report(ModelCore *c, const char *format, const char *name, double value,
                  const char *why) {
    shell_log((Shell *)c, SHELL_ERROR, "logStatusError", format, name, value, why);
    return -1;
}

/* ---------------------------------------------------------------- parameters */

static int check_functions(ModelCore *c) {
#if SRC_KIND == SRC_FUNCTIONS
    int k, bad;
    const char *why;
    for (k = 0; k < SRC_N_TERMS; k++) {
        const double *p = c->s.v + SRC_TERM_VR[k];
        if ((why = tf_check(SRC_TERM_KIND[k], p, SRC_TERM_KNOTS[k], &bad)))
            return report(c, "parameter %s = %.17g %s", MODEL_VARIABLE_NAMES[SRC_TERM_VR[k] + bad],
                          p[bad], why);
    }
#else
    (void)c;
#endif
    return 0;
}

static int check_formation(ModelCore *c) {
#if SRC_KIND == SRC_FORMATION
    const double *time = c->s.v + SRC_VR_TIME;
    int r;
    for (r = 0; r < SRC_N_ROWS; r++) {
        int vr = SRC_VR_TIME + r;
        if (isnan(time[r]) || time[r] == -HUGE_VAL)
            return report(c, "parameter %s = %.17g %s", MODEL_VARIABLE_NAMES[vr], time[r],
                          "must be a time (finite, or +inf: an unused row)");
        if (r > 0 && !(time[r] > time[r - 1]) && !(isinf(time[r]) && isinf(time[r - 1])))
            return report(c, "parameter %s = %.17g %s", MODEL_VARIABLE_NAMES[vr], time[r],
                          "must be after the row before it (the rows after an unused one "
                          "are unused too)");
    }
#else
    (void)c;
#endif
    return 0;
}

static int check(ModelCore *c) {
    int vr;
    double h = c->s.v[VR_H];
    if (!(h >= 0.0) || !isfinite(h))
        return report(c, "parameter %s = %.17g %s", MODEL_VARIABLE_NAMES[VR_H], h,
                      "must be finite and >= 0 (0: the importer's time)");
    for (vr = VR_P; vr < VR_P + NP; vr++) {
        if (core_first_not_finite(c, vr, 1))
            return report(c, "parameter %s = %.17g %s", MODEL_VARIABLE_NAMES[vr], c->s.v[vr],
                          SRC_INF_ALLOWED[vr] ? "must be a time (finite, or +inf: never)"
                                              : "must be finite");
    }
    if (check_functions(c) || check_formation(c)) return -1;
    return 0;
}

/* ---------------------------------------------------------------- evaluation */

#if SRC_KIND == SRC_FUNCTIONS
/* Sum of the terms of function f, as TimeFunction.value_at (rate: rate_at) adds them. */
static double function_sum(const double *v, int f, double t, int rate) {
    double total = 0.0;
    int k;
    for (k = SRC_FIRST_TERM[f]; k < SRC_FIRST_TERM[f + 1]; k++) {
        const double *p = v + SRC_TERM_VR[k];
        if (rate) total += tf_rate(SRC_TERM_KIND[k], p, SRC_TERM_KNOTS[k], t, SRC_TIME_EPS);
        else total += tf_value(SRC_TERM_KIND[k], p, SRC_TERM_KNOTS[k], t, SRC_TIME_EPS);
    }
    return total;
}
#endif

static void evaluate(ModelCore *c) {
    double *v = c->s.v, *y = c->s.v + VR_YA, t = c->s.time;
    int o;
#if SRC_KIND == SRC_FUNCTIONS
    int f;
    for (o = 0; o < NYA; o++)
        if (SRC_COPY[o] >= 0) y[o] = v[VR_U + SRC_COPY[o]];
    for (f = 0; f < SRC_N_FUNCTIONS; f++) {
        int has_terms = SRC_FIRST_TERM[f + 1] > SRC_FIRST_TERM[f];
        if (SRC_ADD && has_terms) y[SRC_TARGET[f]] += function_sum(v, f, t, 0);
        else if (!SRC_ADD) y[SRC_TARGET[f]] = function_sum(v, f, t, 0);
        if (SRC_RATE_TARGET[f] >= 0) y[SRC_RATE_TARGET[f]] = function_sum(v, f, t, 1);
    }
    for (o = 0; o < NYA; o++)
        if (SRC_ALIAS[o] >= 0) y[o] = y[SRC_ALIAS[o]];
#elif SRC_KIND == SRC_CONSTANT
    (void)t;
    for (o = 0; o < NYA; o++) y[o] = v[SRC_VR_VALUE + o];
#elif SRC_KIND == SRC_FORMATION
    int r, row = 0;
    for (r = 0; r < SRC_N_ROWS; r++)
        if (t >= v[SRC_VR_TIME + r] - SRC_TIME_EPS) row = r;
    for (o = 0; o < NYA; o++) y[o] = v[SRC_VR_TABLE + row * SRC_N_COLUMNS + o];
#endif
}

/* ---------------------------------------------------------------- model_core.h */

void core_reset(ModelCore *c) {
    memcpy(c->s.v, MODEL_START_VALUES, sizeof c->s.v);
    c->s.time = 0.0;
    c->s.h_next = 0.0;
    c->s.phase = PHASE_INSTANTIATED;
    c->s.tolerance_from_experiment = 0;
    c->s.experiment_tolerance = 0.0;
    c->s.dirty = DIRTY_ALL;
}

int core_apply_calculated_starts(ModelCore *c) {
    c->s.dirty = DIRTY_ALL; /* no state starts; the parameters are checked again */
    return 0;
}

int core_update(ModelCore *c) {
    if (!c->s.dirty) return 0;
    if (c->s.phase & SETUP_PHASES) c->s.v[VR_T0] = c->s.time;
    if ((c->s.dirty & DIRTY_PARAMETERS) && check(c)) return -1;
    evaluate(c);
    c->s.dirty = 0;
    return 0;
}

double core_tolerance(const ModelCore *c) {
    /* no integrator: a tolerance is accepted and not used */
    return c->s.tolerance_from_experiment ? c->s.experiment_tolerance : 1.0;
}

const char *core_first_not_finite(const ModelCore *c, int first_vr, int count) {
    int i;
    for (i = first_vr; i < first_vr + count; i++) {
        double x = c->s.v[i];
        if (isnan(x) || (isinf(x) && !(SRC_INF_ALLOWED[i] && x > 0.0)))
            return MODEL_VARIABLE_NAMES[i];
    }
    return NULL;
}

long core_set_reals(ModelCore *c, const unsigned vr[], size_t n, const double values[],
                    int *unknown) {
    size_t i;
    int setup = (c->s.phase & SETUP_PHASES) != 0;
    for (i = 0; i < n; i++) {
        int input = vr[i] >= VR_U && vr[i] < VR_U + SRC_N_INPUTS;
        int parameter = vr[i] >= VR_P && vr[i] < VR_P + NP;
        *unknown = vr[i] >= NV;
        if (*unknown || !(input || (parameter && setup))) return (long)i;
    }
    for (i = 0; i < n; i++) {
        c->s.v[vr[i]] = values[i];
        if (vr[i] >= VR_P && vr[i] < VR_P + NP) c->s.dirty |= DIRTY_PARAMETERS;
    }
    c->s.dirty |= DIRTY_OUTPUTS;
    return -1;
}

/* Partial derivatives: an output copies at most one input (SRC_DEPENDS), with slope 1. */
int core_jacobian_row(unsigned vr) {
    if (vr >= VR_YA && vr < VR_YA + NYA) return (int)(vr - VR_YA);
    return -2;
}

int core_jacobian_column(unsigned vr) {
    if (vr >= VR_U && vr < VR_U + SRC_N_INPUTS) return (int)(vr - VR_U);
    return -1;
}

int core_evaluate_jacobian(ModelCore *c) {
    (void)c;
    return 0;
}

double core_partial(const ModelCore *c, unsigned unknown, unsigned known) {
    (void)c;
    return SRC_DEPENDS[core_jacobian_row(unknown)] == core_jacobian_column(known) ? 1.0 : 0.0;
}

int core_do_step(ModelCore *c, double t, double h, char *message, size_t size) {
    double grid = c->s.v[VR_H], t0 = c->s.v[VR_T0], end = t + h, n, k;
    if (fabs(t - c->s.time) > 1e-9 * fmax(1.0, fabs(c->s.time))) {
        snprintf(message, size, "step from t=%.17g but the FMU is at t=%.17g", t, c->s.time);
        return -1;
    }
    if (!(h >= 0.0)) {
        snprintf(message, size, "step size must be >= 0, got %g", h);
        return -1;
    }
    if (grid > 0.0) {
        n = (end - t0) / grid;
        k = nearbyint(n);
        if (fabs(n - k) > 1e-9 * fmax(1.0, fabs(k))) {
            snprintf(message, size, "t + dt = %.17g is not on the grid t0 + k h (t0 = %.17g, "
                     "h = %.17g); set h = 0 to follow the importer's time", end, t0, grid);
            return -1;
        }
        end = t0 + k * grid; /* the master's t_k = t0 + k * h */
    }
    c->s.time = end;
    c->s.dirty |= DIRTY_OUTPUTS;
    return 0;
}

CoreState *core_save(const ModelCore *c, void *existing) {
    CoreState *copy = existing ? (CoreState *)existing : (CoreState *)malloc(sizeof(CoreState));
    if (copy) *copy = c->s;
    return copy;
}

void core_restore(ModelCore *c, const void *state) {
    c->s = *(const CoreState *)state;
    c->s.dirty |= DIRTY_OUTPUTS;
}

size_t core_serialized_size(void) { return sizeof(SerialHeader) + sizeof(CoreState); }

void core_serialize(const void *state, unsigned char *bytes) {
    SerialHeader header;
    memset(&header, 0, sizeof header);
    memcpy(header.magic, SERIAL_MAGIC, sizeof header.magic);
    strncpy(header.guid, MODEL_GUID, sizeof header.guid - 1);
    header.size = sizeof(CoreState);
    memcpy(bytes, &header, sizeof header);
    memcpy(bytes + sizeof header, state, sizeof(CoreState));
}

int core_deserialize(const unsigned char *bytes, size_t size, void *existing, CoreState **out) {
    SerialHeader header;
    CoreState *copy;
    if (size != core_serialized_size()) return -1;
    memcpy(&header, bytes, sizeof header);
    if (memcmp(header.magic, SERIAL_MAGIC, sizeof header.magic) != 0 ||
        strncmp(header.guid, MODEL_GUID, sizeof header.guid) != 0 ||
        header.size != sizeof(CoreState))
        return -1;
    copy = existing ? (CoreState *)existing : (CoreState *)malloc(sizeof(CoreState));
    if (!copy) return -2;
    memcpy(copy, bytes + sizeof header, sizeof(CoreState));
    *out = copy;
    return 0;
}
