/* A whole scenario as one block core (native/block_core.h), stepped by the compiled loop.
 *
 * The scenario's diagram, derived from the built Diagram by cosim_formation.single, is in
 * the generated scenario_tables.h: the units (each distinct block-core configuration and
 * each plant model, compiled in a translation unit of its own with its symbols renamed
 * by a prefix), the instances of the blocks with a core (plants included: their model
 * code behind the same ABI, plant_core.c), the linear maps of the controllers, the ops
 * of the two phases in the master's order, which FMU variable sets which value, and the
 * buffer entries of the recorded signals. The step itself is loop.c's cl_run, the one
 * Jacobi step of the compiled loop: outputs in feedthrough order, the finite check, the
 * updates with the inputs held.
 *
 * This core's variables (block_config.h): Real parameters (the values that do not change
 * the structure), then Real outputs (the signals); Integer parameters (seeds, periods,
 * the relay policy). block_start builds a run: a new instance of every unit, its fixed
 * values, then the FMU's parameters into their targets; each controller's coefficients
 * from its gains; every core started at t0; the outputs at t0. block_advance goes on by
 * whole steps of h. The FMI 2.0 and 3.0 interfaces are the discrete blocks' (block_fmi2.c,
 * block_fmi3.c), so the FMU is plain FMI.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "block_core.h"

/* the loop's own symbols, kept apart from any other library's */
#define cl_run scenario_cl_run
#define cf_get scenario_cf_get
#define cf_step scenario_cf_step
#include "loop.c"

typedef void *(*sc_new_t)(void);
typedef void (*sc_free_t)(void *);
typedef double *(*sc_reals_t)(void *);
typedef int *(*sc_integers_t)(void *);
typedef const char *(*sc_start_t)(void *, double);

typedef struct { /* a unit: one configuration of a core, or one plant model */
    sc_new_t create;
    sc_free_t release;
    sc_reals_t reals;
    sc_integers_t integers;
    sc_start_t start;
    cl_evaluate_t evaluate;
    cl_advance_t advance;
} sc_unit;

/* the seven functions of a unit of prefix P */
#define SC_UNIT_FUNCTIONS(P)                                                               \
    void *P##block_new(void);                                                              \
    void P##block_free(void *core);                                                        \
    double *P##block_reals(void *core);                                                    \
    int *P##block_integers(void *core);                                                    \
    const char *P##block_start(void *core, double t0);                                     \
    const char *P##block_evaluate(void *core);                                             \
    const char *P##block_advance(void *core, double t, double step);
#define SC_UNIT(P)                                                                         \
    {P##block_new, P##block_free, P##block_reals, P##block_integers, P##block_start,       \
     P##block_evaluate, P##block_advance}

typedef struct { /* a block's core instance */
    int unit;
    int feedthrough;
    const char *block;
    int n_in;
    const int *in_buf, *in_vr;
    int n_out;
    const int *out_buf, *out_vr;
    int n_real; /* its values of parameters (and unconnected inputs) */
    const int *real_vr;
    const double *real_value;
    int n_integer;
    const int *integer_vr;
    const int *integer_value;
} sc_core_def;

typedef struct { /* a linear map y = D u + C x, x' = A x + B u (or x += h B u) */
    const char *block;
    int n_y;
    const int *y_dst;
    const int *y_start;        /* n_y + 1 */
    const int *y_operand;      /* a buffer index, or -1 - j: the state entry j */
    const double *y_coef;      /* a term's fixed coefficient (terms without gains) */
    const int *y_made;         /* per term: its combination's first entry, then the end */
    const double *made_factor; /* coefficient = sum of factor * gain, in order */
    const int *made_gain;
    int n_gain;
    const double *gain;        /* the gains' values (the defaults) */
    int n_x;
    const double *x_init;
    const int *x_start;
    const int *x_operand;
    const double *x_coef;
    int euler;
} sc_linear_def;

enum { SC_CORE_REAL = 1, SC_CORE_INTEGER = 2, SC_GAIN = 3 };

typedef struct { /* where an FMU parameter goes */
    int kind, index, reference;
} sc_target;

#include "scenario_tables.h"

#define SC_ALLOC(n) ((n) > 0 ? (n) : 1)

typedef struct {
    const double **y_src, **x_src;
    double *y_coef, *x, *x_next, *gain;
} sc_linear_run;

struct BlockCore {
    double real[SC_ALLOC(BLOCK_N_REAL)];
    int integer[SC_ALLOC(BLOCK_N_INTEGER)];
    int live;      /* a run's instances exist */
    double t0;
    double *buf;
    int64_t *limits;
    void *instance[SC_ALLOC(SC_N_CORES)];
    cl_core core[SC_ALLOC(SC_N_CORES)];
    sc_linear_run run[SC_ALLOC(SC_N_LINEAR)];
    cl_linear linear[SC_ALLOC(SC_N_LINEAR)];
    cl_ctx ctx;
    char message[512];
};

static void stop_run(BlockCore *core) {
    int i;
    for (i = 0; i < SC_N_CORES; i++) {
        if (core->instance[i]) sc_units[sc_cores[i].unit].release(core->instance[i]);
        core->instance[i] = NULL;
    }
    for (i = 0; i < SC_N_LINEAR; i++) {
        sc_linear_run *r = &core->run[i];
        free((void *)r->y_src);
        free((void *)r->x_src);
        free(r->y_coef);
        free(r->x);
        free(r->x_next);
        free(r->gain);
        memset(r, 0, sizeof *r);
    }
    free(core->buf);
    free(core->limits);
    core->buf = NULL;
    core->limits = NULL;
    core->live = 0;
}

BlockCore *block_new(void) {
    BlockCore *core = (BlockCore *)calloc(1, sizeof(BlockCore));
    if (!core) return NULL;
    memcpy(core->real, BLOCK_REAL_START, sizeof(double) * BLOCK_N_REAL);
    memcpy(core->integer, BLOCK_INTEGER_START, sizeof(int) * BLOCK_N_INTEGER);
    return core;
}

void block_free(BlockCore *core) {
    if (!core) return;
    stop_run(core);
    free(core);
}

double *block_reals(BlockCore *core) { return core->real; }

int *block_integers(BlockCore *core) { return core->integer; }

static const char *fail(BlockCore *core, const char *block, const char *what) {
    snprintf(core->message, sizeof core->message, "block '%s': %s", block, what);
    return core->message;
}

/* The pointer of a term's operand: a buffer entry or a state entry. */
static const double *operand(BlockCore *core, const double *state, int code) {
    return code >= 0 ? &core->buf[code] : &state[-1 - code];
}

static const char *make_linear(BlockCore *core, int i) {
    const sc_linear_def *d = &sc_linear[i];
    sc_linear_run *r = &core->run[i];
    cl_linear *l = &core->linear[i];
    int n_terms = d->y_start[d->n_y], n_xterms = d->n_x ? d->x_start[d->n_x] : 0, j;
    r->y_src = (const double **)calloc(SC_ALLOC(n_terms), sizeof(double *));
    r->x_src = (const double **)calloc(SC_ALLOC(n_xterms), sizeof(double *));
    r->y_coef = (double *)calloc(SC_ALLOC(n_terms), sizeof(double));
    r->x = (double *)calloc(SC_ALLOC(d->n_x), sizeof(double));
    r->x_next = (double *)calloc(SC_ALLOC(d->n_x), sizeof(double));
    r->gain = (double *)calloc(SC_ALLOC(d->n_gain), sizeof(double));
    if (!r->y_src || !r->x_src || !r->y_coef || !r->x || !r->x_next || !r->gain)
        return fail(core, d->block, "out of memory");
    memcpy(r->gain, d->gain, sizeof(double) * d->n_gain);
    memcpy(r->x, d->x_init, sizeof(double) * d->n_x);
    for (j = 0; j < n_terms; j++) r->y_src[j] = operand(core, r->x, d->y_operand[j]);
    for (j = 0; j < n_xterms; j++) r->x_src[j] = operand(core, r->x, d->x_operand[j]);
    l->n_y = d->n_y;
    l->y_dst = d->y_dst;
    l->y_start = d->y_start;
    l->y_src = r->y_src;
    l->y_coef = r->y_coef;
    l->n_x = d->n_x;
    l->x = r->x;
    l->x_next = r->x_next;
    l->x_start = d->x_start;
    l->x_src = r->x_src;
    l->x_coef = d->x_coef;
    l->euler = d->euler;
    return NULL;
}

/* Each term's coefficient: its fixed number, or its combination of the gains in order. */
static void linear_coefficients(BlockCore *core, int i) {
    const sc_linear_def *d = &sc_linear[i];
    sc_linear_run *r = &core->run[i];
    int j, m, n_terms = d->y_start[d->n_y];
    for (j = 0; j < n_terms; j++) {
        int first = d->y_made[j], last = d->y_made[j + 1];
        double s;
        if (first == last) {
            r->y_coef[j] = d->y_coef[j];
            continue;
        }
        s = d->made_factor[first] * r->gain[d->made_gain[first]];
        for (m = first + 1; m < last; m++) s += d->made_factor[m] * r->gain[d->made_gain[m]];
        r->y_coef[j] = s;
    }
}

static void write_outputs(BlockCore *core) {
    int s;
    for (s = 0; s < SC_N_SIGNALS; s++)
        core->real[BLOCK_VR_OUTPUT + s] = core->buf[sc_signal_buf[s]];
}

/* What the loop handed back: NULL for a finished call, else the message. */
static const char *loop_problem(BlockCore *core, int code) {
    cl_ctx *c = &core->ctx;
    double t = c->t0 + (double)c->k * c->h;
    char what[400];
    if (code == CL_DONE) return NULL;
    if (code == CL_CORE) {
        const char *block = c->failed_core < SC_N_CORES ? sc_cores[c->failed_core].block : "?";
        snprintf(what, sizeof what, "its core failed at t = %.10g s: %s", t,
                 c->message ? c->message : "(no message)");
        return fail(core, block, what);
    }
    if (code == CL_FLAG) {
        snprintf(core->message, sizeof core->message,
                 "signal %s is not finite at t = %.10g s", sc_buffer_names[c->flagged], t);
        return core->message;
    }
    snprintf(core->message, sizeof core->message, "the step loop stopped (code %d) at t = "
             "%.10g s", code, t);
    return core->message;
}

const char *block_start(BlockCore *core, double t0) {
    cl_ctx *c = &core->ctx;
    int i, j;
    stop_run(core);
    core->buf = (double *)malloc(sizeof(double) * SC_ALLOC(SC_N_BUF));
    core->limits = (int64_t *)malloc(sizeof(int64_t) * SC_ALLOC(SC_N_BUF));
    if (!core->buf || !core->limits) return "out of memory";
    for (i = 0; i < SC_N_BUF; i++) {
        double largest = 1.7976931348623157e308;
        core->buf[i] = NAN;
        memcpy(&core->limits[i], &largest, sizeof largest); /* finite: bits <= DBL_MAX's */
    }
    core->live = 1;
    for (i = 0; i < SC_N_CORES; i++) {
        const sc_core_def *d = &sc_cores[i];
        const sc_unit *u = &sc_units[d->unit];
        double *real;
        int *integer;
        if (!(core->instance[i] = u->create())) return fail(core, d->block, "out of memory");
        real = u->reals(core->instance[i]);
        integer = u->integers(core->instance[i]);
        for (j = 0; j < d->n_real; j++) real[d->real_vr[j]] = d->real_value[j];
        for (j = 0; j < d->n_integer; j++) integer[d->integer_vr[j]] = d->integer_value[j];
    }
    for (i = 0; i < SC_N_LINEAR; i++) {
        const char *problem = make_linear(core, i);
        if (problem) return problem;
    }
    /* the FMU's parameters into their targets */
    for (i = 0; i < SC_N_REAL_PARAMETERS; i++) {
        const sc_target *g = &sc_real_targets[i];
        double value = core->real[i];
        if (g->kind == SC_CORE_REAL)
            sc_units[sc_cores[g->index].unit].reals(core->instance[g->index])[g->reference] =
                value;
        else
            core->run[g->index].gain[g->reference] = value;
    }
    for (i = 0; i < SC_N_INTEGER_PARAMETERS; i++) {
        const sc_target *g = &sc_integer_targets[i];
        sc_units[sc_cores[g->index].unit].integers(core->instance[g->index])[g->reference] =
            core->integer[i];
    }
    for (i = 0; i < SC_N_LINEAR; i++) linear_coefficients(core, i);
    for (i = 0; i < SC_N_CORES; i++) {
        const sc_core_def *d = &sc_cores[i];
        const sc_unit *u = &sc_units[d->unit];
        cl_core *b = &core->core[i];
        const char *problem = u->start(core->instance[i], t0);
        if (problem) {
            char what[400];
            snprintf(what, sizeof what, "its core refused to start: %s", problem);
            return fail(core, d->block, what);
        }
        b->core = core->instance[i];
        b->real = u->reals(core->instance[i]);
        b->evaluate = u->evaluate;
        b->advance = u->advance;
        b->feedthrough = d->feedthrough;
        b->n_in = d->n_in;
        b->in_buf = d->in_buf;
        b->in_vr = d->in_vr;
        b->n_out = d->n_out;
        b->out_buf = d->out_buf;
        b->out_vr = d->out_vr;
    }
    memset(c, 0, sizeof *c);
    c->buf = core->buf;
    c->t0 = t0;
    c->h = SC_H;
    c->stage = CL_OUTPUT;
    c->n_out = SC_N_OUT_OPS;
    c->n_upd = SC_N_UPD_OPS;
    c->out = sc_out_ops;
    c->upd = sc_upd_ops;
    c->linear = core->linear;
    c->core = core->core;
    c->limits = core->limits;
    c->n_buf = SC_N_BUF;
    core->t0 = t0;
    /* the outputs at t0: the output phase of step 0 and its check, no update */
    {
        const char *problem = loop_problem(core, cl_run(c, 1));
        if (problem) return problem;
    }
    write_outputs(core);
    return NULL;
}

const char *block_evaluate(BlockCore *core) {
    (void)core; /* no inputs: the outputs change only in block_advance */
    return NULL;
}

const char *block_advance(BlockCore *core, double t, double step) {
    cl_ctx *c = &core->ctx;
    double n_real = step / SC_H, at;
    int64_t n = (int64_t)llround(n_real);
    int code;
    if (!core->live) return "the run is not started";
    if (!(step >= 0.0) || fabs(n_real - (double)n) > 1e-9 * fmax(1.0, n_real)) {
        snprintf(core->message, sizeof core->message, "the communication step %.17g s is not "
                 "a whole number of the scenario's steps of %.17g s", step, (double)SC_H);
        return core->message;
    }
    at = c->t0 + (double)c->k * c->h;
    if (fabs(t - at) > 1e-9 * fmax(1.0, fabs(at))) {
        snprintf(core->message, sizeof core->message, "step from t = %.17g s, but the "
                 "scenario is at t = %.17g s", t, at);
        return core->message;
    }
    if (n == 0) return NULL;
    c->k_last = c->k + n;
    do {
        code = cl_run(c, c->k_last + 1);
    } while (code == CL_CHUNK);
    {
        const char *problem = loop_problem(core, code);
        if (problem) return problem;
    }
    write_outputs(core);
    return NULL;
}
