/* The compiled step loop (cosim_formation.loop): many master steps per call.
 *
 * Appended to the FMU stepping helper (fmu/stepper/stepper.c: cf_unit, cf_get, cf_step)
 * and, when the diagram has a channel, to the channel FMU's model core (channel_core.c
 * with the diagram's channel_config.h), into one self-contained C file.
 *
 * A step k, at t = t0 + k h, is the master's Jacobi step, in stages:
 *   OUTPUT  the output ops due at k, in the master's feedthrough order;
 *   CHECK   every signal finite and |x_i| <= bound_i (the finite check and the envelope);
 *   PYOBS   return to Python when an observer kept in Python is due at k;
 *   RECORD  one row of the recorded signals, when due;
 *   UPDATE  the update ops due at k (inputs held at t_k), then k + 1.
 * cl_run returns at the first stage that needs Python (c->k, c->stage say where it is) and
 * resumes from there: it never repeats or skips a stage. Within a phase, an op of a block
 * without a kernel (OP_PYTHON) returns CL_PYTHON with c->op at it: Python calls the block
 * and advances c->op, and the phase goes on from the next op.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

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
    CL_CHUNK = 1,     /* k reached k_end: Python refills the time table */
    CL_PAUSE = 2,     /* Python observers due at k (outputs done, checks passed) */
    CL_FLAG = 3,      /* the check found a signal not finite or out of bounds at k */
    CL_ROWS = 4,      /* the recorder's chunk is full */
    CL_FMU = 5,       /* an FMU call failed (c->failed_unit, c->failed_function, c->status) */
    CL_CHANNEL = 6,   /* the channel core failed (c->message) */
    CL_PYTHON = 7     /* a block without a kernel is due: Python calls it (op c->op) */
};
enum { OP_FMU = 1, OP_SOURCE = 2, OP_LINEAR = 3, OP_MIXER = 4, OP_CHANNEL = 5, OP_PYTHON = 6 };

typedef struct {
    int kind, index, period;
    double h;               /* the block's own step (period * h), update ops */
} cl_op;

typedef struct {            /* y = C x + D u (+ table column); x' = A x + B u, or x + h B u */
    int n_y;
    const int *y_dst;       /* buffer index of each output */
    const int *y_start;     /* terms of output i: y_start[i] .. y_start[i + 1] - 1 */
    const double *const *y_src; /* term operand: a buffer entry or a state entry */
    const double *const *y_src2; /* NULL, or each term's second factor (products) */
    const double *y_coef;
    const int *y_column;    /* time-table column added to output i, or -1 */
    int n_x;
    double *x, *x_next;     /* the state (the block's own array) and scratch */
    const int *x_start;
    const double *const *x_src;
    const double *x_coef;
    int euler;              /* 1: x_i += (sum of terms) * h */
} cl_linear;

typedef struct {            /* paper eq. (22), in MotorMixer.output's order */
    int u[4], pwm[4];
    double hover;
} cl_mixer;

typedef struct {            /* buffer[dst[j]] = table[row][column[j]] */
    int n;
    const int *dst, *column;
} cl_source;

typedef struct {
    double *buf;
    double t0, h;
    int64_t k, k_last;
    int stage;
    int op;                 /* the next op of the phase (after a block called in Python) */
    int n_out, n_upd;
    const cl_op *out, *upd;
    cf_unit *units;
    const cl_linear *linear;
    const cl_mixer *mixer;
    const cl_source *source;
    const double *table;    /* time table: column j, step k at table[j * rows + k - k_table] */
    int64_t k_table;
    int64_t table_rows;
    void *channel;          /* ChannelCore*, or NULL */
    int ch_n_in, ch_n_out;
    const int *ch_in_buf, *ch_in_vr, *ch_out_buf, *ch_out_vr;
    int64_t *ch_counts, *ch_relayed;
    int64_t ch_last_k;      /* the last step the channel was advanced from (-1: none) */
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
    int64_t flagged;        /* the buffer entry the check flagged */
    const char *message;
} cl_ctx;

#ifdef CL_CHANNEL_CORE
/* The channel kernel: update (send from the inputs at k, deliver at k + m), then the
 * outputs at k + m are in the core's variables (written by the output op). */
static int channel_update(cl_ctx *c, int64_t k, int64_t m) {
    ChannelCore *core = (ChannelCore *)c->channel;
    double *real = ch_real(core);
    int64_t q;
    ChCounters counters;
    int i;
    for (i = 0; i < c->ch_n_in; i++) real[c->ch_in_vr[i]] = c->buf[c->ch_in_buf[i]];
    counters.counts = c->ch_counts;
    counters.relayed = c->ch_relayed;
    /* the core's own step, counting as the Python channel does (channel_core.h) */
    for (q = 0; q < m; q++) update(core, k + q, &counters);
    c->ch_last_k = k + m - 1;
    output(core, k + m);
    return 0;
}

static void channel_output(cl_ctx *c) {
    const double *real = ch_real((ChannelCore *)c->channel);
    int i;
    for (i = 0; i < c->ch_n_out; i++) c->buf[c->ch_out_buf[i]] = real[c->ch_out_vr[i]];
}

/* The state of stream j, copied into arrays laid out as the Python channel's group of
 * streams (size g values per origin, stream j at columns offset .. offset + size - 1):
 * held (n, nt, g), rvalue (L, n_relayed, g), samples (nt, L, g); and each unless NULL:
 * stamp, via, accept (n, nt); L = cl_channel_length(core, j). The ring's flags and stamps
 * are not copied: the core steps the arrays given by cl_channel_use_ring. */
int cl_channel_length(void *core, int j) { return ((ChannelCore *)core)->stream[j].length; }

void cl_channel_copy(void *core, int j, int g, int offset, double *held, int64_t *stamp,
                     int64_t *via, int64_t *accept, double *rvalue, double *samples) {
    const ChStream *s = &((ChannelCore *)core)->stream[j];
    size_t nt = (size_t)CH_N_NODES * CH_N_TRACKED, L = (size_t)s->length;
    size_t a, size = (size_t)s->size;
    size_t values = L * (size_t)((ChannelCore *)core)->n_relayed;
    for (a = 0; a < nt; a++)
        memcpy(held + a * (size_t)g + (size_t)offset, s->held + a * size, size * sizeof(double));
    for (a = 0; a < values; a++)
        memcpy(rvalue + a * (size_t)g + (size_t)offset, s->rvalue + a * size,
               size * sizeof(double));
    for (a = 0; a < (size_t)CH_N_TRACKED * L; a++)
        memcpy(samples + a * (size_t)g + (size_t)offset, s->samples + a * size,
               size * sizeof(double));
    if (stamp != NULL) memcpy(stamp, s->stamp, nt * sizeof(int64_t));
    if (via != NULL) memcpy(via, s->via, nt * sizeof(int64_t));
    if (accept != NULL) memcpy(accept, s->accept, nt * sizeof(int64_t));
}

void cl_channel_use_ring(void *core, int j, unsigned char *ok, int64_t *rstamp, int length) {
    ch_use_ring((ChannelCore *)core, j, ok, rstamp, length);
}

/* The loss generator: state (high, low 64 bits), increment (high, low). */
void cl_channel_rng(void *core, uint64_t *out) {
    const ch_pcg64 *rng = &((ChannelCore *)core)->rng;
    out[0] = rng->state.hi; out[1] = rng->state.lo; out[2] = rng->inc.hi; out[3] = rng->inc.lo;
}

void *cl_channel_new(void) { return ch_new(); }
void cl_channel_free(void *core) { ch_free((ChannelCore *)core); }
double *cl_channel_real(void *core) { return ch_real((ChannelCore *)core); }
int *cl_channel_integer(void *core) { return ch_integer((ChannelCore *)core); }
const char *cl_channel_start(void *core, double t0) { return ch_start((ChannelCore *)core, t0); }
#else
static int channel_update(cl_ctx *c, int64_t k, int64_t m) { (void)c; (void)k; (void)m; return 1; }
static void channel_output(cl_ctx *c) { (void)c; }
#endif

static double term_sum(const double *const *src, const double *coef, int start, int stop) {
    /* in the order of the terms, from the first one (no 0.0 + first: keeps -0.0) */
    double s;
    int i;
    if (start >= stop) return 0.0;
    s = coef[start] * *src[start];
    for (i = start + 1; i < stop; i++) s += coef[i] * *src[i];
    return s;
}

static double product_sum(const double *const *src, const double *const *src2,
                          const double *coef, int start, int stop) {
    /* terms (coef * a) * b, in order, from the first one */
    double s;
    int i;
    if (start >= stop) return 0.0;
    s = coef[start] * *src[start] * *src2[start];
    for (i = start + 1; i < stop; i++) s += coef[i] * *src[i] * *src2[i];
    return s;
}

static void linear_output(cl_ctx *c, const cl_linear *l, const double *row) {
    int i;
    for (i = 0; i < l->n_y; i++) {
        double y = l->y_src2 == NULL
            ? term_sum(l->y_src, l->y_coef, l->y_start[i], l->y_start[i + 1])
            : product_sum(l->y_src, l->y_src2, l->y_coef, l->y_start[i], l->y_start[i + 1]);
        if (l->y_column[i] >= 0) y += row[(int64_t)l->y_column[i] * c->table_rows];
        c->buf[l->y_dst[i]] = y;
    }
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

static void mixer_output(double *buf, const cl_mixer *m) {
    double u0 = buf[m->u[0]], u1 = buf[m->u[1]], u2 = buf[m->u[2]], u3 = buf[m->u[3]];
    double h = m->hover;
    buf[m->pwm[0]] = ((u0 + u2) + u1) + h;
    buf[m->pwm[1]] = (u0 + (-u1 - u3)) + h;
    buf[m->pwm[2]] = ((u0 - u2) + u1) + h;
    buf[m->pwm[3]] = (u0 + (u3 - u1)) + h;
}

static int fmu_get(cl_ctx *c, int i) {
    size_t failed = 0;
    int function = 0, s = cf_get(&c->units[i], 1, &failed, &function);
    if (s) { c->failed_unit = (size_t)i; c->failed_function = function; c->status = s; }
    return s;
}

static int fmu_step(cl_ctx *c, int i, double t, double h) {
    size_t failed = 0;
    int function = 0, s = cf_step(&c->units[i], 1, t, h, &failed, &function);
    if (s || function) { c->failed_unit = (size_t)i; c->failed_function = function; c->status = s; }
    return s || function;
}

static int outputs(cl_ctx *c, int64_t k) {
    const double *row = c->table + (k - c->k_table);  /* column j at row[j * table_rows] */
    int n;
    for (n = c->op; n < c->n_out; n++) {
        const cl_op *op = &c->out[n];
        if (op->period > 1 && k % op->period) continue;
        switch (op->kind) {
        case OP_FMU:
            if (fmu_get(c, op->index)) return CL_FMU;
            break;
        case OP_SOURCE: {
            const cl_source *s = &c->source[op->index];
            int j;
            for (j = 0; j < s->n; j++)
                c->buf[s->dst[j]] = row[(int64_t)s->column[j] * c->table_rows];
            break;
        }
        case OP_LINEAR:
            linear_output(c, &c->linear[op->index], row);
            break;
        case OP_MIXER:
            mixer_output(c->buf, &c->mixer[op->index]);
            break;
        case OP_CHANNEL:
            channel_output(c);
            break;
        case OP_PYTHON:
            c->op = n;
            return CL_PYTHON;
        }
    }
    c->op = 0;
    return 0;
}

static int updates(cl_ctx *c, int64_t k, double t) {
    int n;
    for (n = c->op; n < c->n_upd; n++) {
        const cl_op *op = &c->upd[n];
        if (op->period > 1 && k % op->period) continue;
        switch (op->kind) {
        case OP_FMU:
            if (fmu_step(c, op->index, t, op->h)) return CL_FMU;
            break;
        case OP_LINEAR:
            linear_update(&c->linear[op->index], op->h);
            break;
        case OP_CHANNEL:
            if (channel_update(c, k, op->period)) return CL_CHANNEL;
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
            if ((s = outputs(c, k)) != 0) return s;
            c->stage = CL_CHECK;
            /* fall through */
        case CL_CHECK:
            if (c->limits != NULL && (c->flagged = check(c)) >= 0) return CL_FLAG;
            c->stage = CL_PYOBS;
            /* fall through */
        case CL_PYOBS:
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
            if ((s = updates(c, k, t)) != 0) return s;
            c->k = k + 1;
            c->stage = CL_OUTPUT;
            if (c->k >= k_end) return CL_CHUNK;
        }
    }
}
