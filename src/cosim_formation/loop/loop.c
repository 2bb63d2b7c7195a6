/* The compiled step loop (cosim_formation.loop): many master steps per call.
 *
 * One library per set of block cores: this file, the FMI calls (fmu_calls.c: cf_unit,
 * cf_get, cf_step) and every block core of the diagram, each core compiled in a unit of
 * its own with its symbols renamed by a prefix (cosim_formation.native.core); the loop
 * reaches a core through the pointers of its cl_core.
 *
 * The ops of a phase are the blocks' C forms: OP_FMU an FMU unit (its FMI functions),
 * OP_LINEAR a linear map over the buffer (the controllers), OP_CORE a block core (the
 * block-core ABI of native/block_core.h: inputs into its variables, block_evaluate /
 * block_advance, outputs out of them), OP_PYTHON a block called from Python.
 *
 * A step k, at t = t0 + k h, is the master's Jacobi step, in stages:
 *   OUTPUT  the output ops due at k, in the master's feedthrough order;
 *   CHECK   every signal finite and |x_i| <= bound_i (the finite check and the envelope);
 *   PYOBS   the observers whose step is a block core (watchers: advanced at t, as their
 *           step reads the signals), then return to Python when an observer kept in
 *           Python is due at k;
 *   RECORD  one row of the recorded signals, when due;
 *   UPDATE  the update ops due at k (inputs held at t_k), then k + 1.
 * cl_run returns at the first stage that needs Python (c->k, c->stage say where it is) and
 * resumes from there: it never repeats or skips a stage. Within a phase, an op of a block
 * without a kernel (OP_PYTHON) returns CL_PYTHON with c->op at it: Python calls the block
 * and advances c->op, and the phase goes on from the next op. A failed FMU call returns
 * CL_FMU with c->op at its op too, so that a doStep that ended the run after completing
 * its step lets the step go on (Python advances c->op and sets k_last to k + 1).
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "fmu_calls.c"

/* the sums are taken in the order written: no reassociation (never -ffast-math) and no
 * fused multiply-add (a*b + c rounded twice, as numpy does), whatever the target */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("O3", "fp-contract=off")
#elif defined(__clang__)
#pragma clang fp contract(off)
#endif

enum { CL_OUTPUT = 0, CL_CHECK = 1, CL_PYOBS = 2, CL_RECORD = 3, CL_UPDATE = 4 };
enum {
    CL_DONE = 0,      /* the last step's observers and row are done: the run is over */
    CL_CHUNK = 1,     /* k reached k_end (Python asked to get back there) */
    CL_PAUSE = 2,     /* Python observers due at k (outputs done, checks passed) */
    CL_FLAG = 3,      /* the check found a signal not finite or out of bounds at k */
    CL_ROWS = 4,      /* the recorder's chunk is full */
    CL_FMU = 5,       /* an FMU call failed (c->failed_unit, c->failed_function, c->status) */
    CL_CORE = 6,      /* a block core failed (c->failed_core, c->message) */
    CL_PYTHON = 7     /* a block without a kernel is due: Python calls it (op c->op) */
};
enum { OP_FMU = 1, OP_LINEAR = 2, OP_CORE = 3, OP_PYTHON = 4 };

typedef struct {
    int kind, index, period;
    double h;               /* the block's own step (period * h), update ops */
} cl_op;

typedef struct {            /* y = C x + D u; x' = A x + B u, or x + h B u */
    int n_y;
    const int *y_dst;       /* buffer index of each output */
    const int *y_start;     /* terms of output i: y_start[i] .. y_start[i + 1] - 1 */
    const double *const *y_src; /* term operand: a buffer entry or a state entry */
    const double *y_coef;
    int n_x;
    double *x, *x_next;     /* the state (the block's own array) and scratch */
    const int *x_start;
    const double *const *x_src;
    const double *x_coef;
    int euler;              /* 1: x_i += (sum of terms) * h */
} cl_linear;

typedef const char *(*cl_evaluate_t)(void *core);
typedef const char *(*cl_advance_t)(void *core, double t, double step);

typedef struct {            /* a block core (block_core.h), an instance started by Python */
    void *core;
    double *real;           /* block_reals(core): its variables by value reference */
    cl_evaluate_t evaluate;
    cl_advance_t advance;
    int feedthrough;        /* evaluate the outputs of the inputs of the same step */
    int n_in;
    const int *in_buf, *in_vr;   /* buffer index and variable of each input element */
    int n_out;
    const int *out_buf, *out_vr; /* and of each output element */
} cl_core;

typedef struct {
    double *buf;
    double t0, h;
    int64_t k, k_last;
    int stage;
    int op;                 /* the next op of the phase (after a block called in Python) */
    int n_out, n_upd;
    int n_post;             /* units whose steps are posted first (isolated FMUs) */
    const cl_op *out, *upd;
    cf_unit *units;
    const cl_linear *linear;
    const cl_core *core;
    int n_watch;
    const cl_core *watch;   /* the watchers' cores (advanced in PYOBS) */
    const int64_t *watch_period;
    const int64_t *limits;  /* per buffer entry, or NULL: no check (see check()) */
    int64_t n_buf;
    int n_obs;
    const int64_t *obs_period;
    int64_t rec_every;      /* 0: nothing recorded */
    int rec_n;
    const int64_t *rec_index;
    double *rec_row;
    int64_t rec_free, rec_written;
    size_t failed_unit;
    int failed_function, status;
    int failed_core;        /* the cl_core that failed (-1 - i: watcher i), with its message */
    int64_t flagged;        /* the buffer entry the check flagged */
    const char *message;
} cl_ctx;

static double term_sum(const double *const *src, const double *coef, int start, int stop) {
    /* in the order of the terms, from the first one (no 0.0 + first: keeps -0.0) */
    double s;
    int i;
    if (start >= stop) return 0.0;
    s = coef[start] * *src[start];
    for (i = start + 1; i < stop; i++) s += coef[i] * *src[i];
    return s;
}

static void linear_output(cl_ctx *c, const cl_linear *l) {
    int i;
    for (i = 0; i < l->n_y; i++)
        c->buf[l->y_dst[i]] = term_sum(l->y_src, l->y_coef, l->y_start[i], l->y_start[i + 1]);
}

static void linear_update(const cl_linear *l, double h) {
    int i;
    for (i = 0; i < l->n_x; i++)
        l->x_next[i] = term_sum(l->x_src, l->x_coef, l->x_start[i], l->x_start[i + 1]);
    if (l->euler)
        for (i = 0; i < l->n_x; i++) l->x[i] += l->x_next[i] * h;
    else
        for (i = 0; i < l->n_x; i++) l->x[i] = l->x_next[i];
}

static void core_inputs(cl_ctx *c, const cl_core *b) {
    int i;
    for (i = 0; i < b->n_in; i++) b->real[b->in_vr[i]] = c->buf[b->in_buf[i]];
}

static int core_output(cl_ctx *c, int index) {
    const cl_core *b = &c->core[index];
    int i;
    if (b->feedthrough) {
        core_inputs(c, b);
        if ((c->message = b->evaluate(b->core)) != NULL) {
            c->failed_core = index;
            return CL_CORE;
        }
    }
    for (i = 0; i < b->n_out; i++) c->buf[b->out_buf[i]] = b->real[b->out_vr[i]];
    return 0;
}

static int core_update(cl_ctx *c, int index, double t, double h) {
    const cl_core *b = &c->core[index];
    core_inputs(c, b);  /* the inputs held at t (Jacobi) */
    if ((c->message = b->advance(b->core, t, h)) != NULL) {
        c->failed_core = index;
        return CL_CORE;
    }
    return 0;
}

static int watchers(cl_ctx *c, int64_t k, double t) {
    int i;
    for (i = 0; i < c->n_watch; i++) {
        const cl_core *b = &c->watch[i];
        if (k % c->watch_period[i]) continue;
        core_inputs(c, b);
        if ((c->message = b->advance(b->core, t, c->h)) != NULL) {
            c->failed_core = -1 - i;
            return CL_CORE;
        }
    }
    return 0;
}

/* The ops of a phase due at k, from op c->op on: the outputs, or (update) the updates
 * over the step from t, with the isolated FMUs' steps posted first when the phase starts. */
static int phase(cl_ctx *c, int64_t k, double t, int update) {
    const cl_op *ops = update ? c->upd : c->out;
    int n, s, function, count = update ? c->n_upd : c->n_out;
    if (update && c->op == 0 && c->n_post) {
        for (n = 0; n < count; n++) {
            const cl_op *op = &ops[n];
            if (op->kind != OP_FMU || (op->period > 1 && k % op->period)) continue;
            cf_post(&c->units[op->index], t, op->h);
        }
    }
    for (n = c->op; n < count; n++) {
        const cl_op *op = &ops[n];
        if (op->period > 1 && k % op->period) continue;
        switch (op->kind) {
        case OP_FMU:
            function = 0;
            s = update ? cf_step(&c->units[op->index], t, op->h, &function)
                       : cf_get(&c->units[op->index], &function);
            if (s || function) {  /* a doStep that asked to end the run: function only */
                c->failed_unit = (size_t)op->index;
                c->failed_function = function;
                c->status = s;
                c->op = n;
                return CL_FMU;
            }
            break;
        case OP_LINEAR:
            if (update) linear_update(&c->linear[op->index], op->h);
            else linear_output(c, &c->linear[op->index]);
            break;
        case OP_CORE:
            s = update ? core_update(c, op->index, t, op->h) : core_output(c, op->index);
            if (s != 0) { c->op = n; return s; }
            break;
        case OP_PYTHON:
            c->op = n;
            return CL_PYTHON;
        }
    }
    c->op = 0;
    return 0;
}

/* |x| as the bits of a double, compared as an integer: for |x| and a bound b >= 0,
 * |x| <= b exactly when bits(|x|) <= bits(b), and NaN and infinity lie above the largest
 * finite double. Python gives limit = bits(min(b, DBL_MAX)) (-1 for a bound that is
 * negative or NaN: nothing passes it), so "finite and |x| <= b" is bits(|x|) <= limit. */
static int64_t check(const cl_ctx *c) {
    const int64_t *limit = c->limits;
    const double *x = c->buf;
    int64_t i, n = c->n_buf;
    int bad = 0;
    for (i = 0; i < n; i++) {
        uint64_t bits;
        memcpy(&bits, &x[i], sizeof bits);
        bad |= (int64_t)(bits & 0x7fffffffffffffffULL) > limit[i];
    }
    if (!bad) return -1;
    for (i = 0; i < n; i++) {
        uint64_t bits;
        memcpy(&bits, &x[i], sizeof bits);
        if ((int64_t)(bits & 0x7fffffffffffffffULL) > limit[i]) return i;
    }
    return -1;
}

int cl_run(cl_ctx *c, int64_t k_end) {
    for (;;) {
        int64_t k = c->k;
        double t = c->t0 + (double)k * c->h;
        int s, i;
        switch (c->stage) {
        case CL_OUTPUT:
            if ((s = phase(c, k, t, 0)) != 0) return s;
            c->stage = CL_CHECK;
            /* fall through */
        case CL_CHECK:
            if (c->limits != NULL && (c->flagged = check(c)) >= 0) return CL_FLAG;
            c->stage = CL_PYOBS;
            /* fall through */
        case CL_PYOBS:
            if ((s = watchers(c, k, t)) != 0) return s;
            c->stage = CL_RECORD;
            for (i = 0; i < c->n_obs; i++)
                if (k % c->obs_period[i] == 0) return CL_PAUSE;
            /* fall through */
        case CL_RECORD:
            if (c->rec_every > 0 && k % c->rec_every == 0) {
                if (c->rec_free == 0) return CL_ROWS;
                for (i = 0; i < c->rec_n; i++) c->rec_row[i] = c->buf[c->rec_index[i]];
                c->rec_row += c->rec_n;
                c->rec_free -= 1;
                c->rec_written += 1;
            }
            c->stage = CL_UPDATE;
            /* fall through */
        case CL_UPDATE:
            if (k >= c->k_last) return CL_DONE;
            if ((s = phase(c, k, t, 1)) != 0) return s;
            c->k = k + 1;
            c->stage = CL_OUTPUT;
            if (c->k >= k_end) return CL_CHUNK;
        }
    }
}
