/* The flight metrics as a block core (native/block_core.h), advanced at every step:
 * cosim_formation.metrics.observer.FlightMetrics.step in plain C, the same arithmetic in
 * the same order, so that both give the same numbers bit for bit.
 *
 * Inputs at each step t_k: every vehicle's measured position (x, y, z: 3 per vehicle;
 * the leader, then the followers), every vehicle's true position (the plant's, 3 per
 * vehicle, in the order of the pairs), each follower's desired separation (3) and the
 * ages of the leader's states and outputs it holds (2). block_advance(t, h) takes them as
 * the sample at t (it reads, it does not move time: the core is an observer's). The
 * outputs are running accumulators, read when the run ends:
 *   per follower f (MT_F_STRIDE each): count of samples from the settle time on, the sum
 *   of |e|^2 over them, the largest |e| over them (e = p_f - p_leader - d_f), the last e
 *   (3), the sum and largest of each age over every sample, and the samples counted;
 *   the closest approach: smallest squared distance between the true positions of two
 *   vehicles (the positions are finite: the run's finite check comes first), its pair (two
 *   indices, first before second) and time: ties go to the earliest step, then to the
 *   first pair in (first, second) order; then the time of the last step seen;
 *   per watched window w (a down window of a link from the leader to a follower): the
 *   first time in (start, end) at which the follower's output age grew by less than the
 *   step (a newer sample came in through a relay), NAN when none.
 * Parameters: settle time, step h, then per window its follower's index, start, end. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "block_core.h"

#define VR_SETTLE 0
#define VR_H 1
#define VR_WINDOW 2
#define VR_POSITION BLOCK_VR_INPUT
#define VR_TRUE (VR_POSITION + 3 * MT_N_VEHICLES)
#define VR_SEPARATION (VR_TRUE + 3 * MT_N_VEHICLES)
#define VR_AGE (VR_SEPARATION + 3 * MT_N_FOLLOWERS)
#define F_COUNT 0
#define F_SUM2 1
#define F_MAX 2
#define F_FINAL 3
#define F_AGE_SUM 6   /* states, outputs */
#define F_AGE_MAX 8
#define F_SAMPLES 10
#define MT_F_STRIDE 11
#define VR_CLOSEST (BLOCK_VR_OUTPUT + MT_F_STRIDE * MT_N_FOLLOWERS)
#define VR_RELAY (VR_CLOSEST + 5)
#define TIME_EPS 1e-9

#if BLOCK_N_REAL != VR_RELAY + MT_N_WINDOWS || BLOCK_VR_OUTPUT != VR_AGE + 2 * MT_N_FOLLOWERS
#error "block_config.h does not have the metrics' layout"
#endif

struct BlockCore {
    double real[BLOCK_N_REAL];
    int integer[1];
    double last_age[MT_N_FOLLOWERS + 1]; /* the output age of the step before (NAN: none) */
    int order[MT_N_VEHICLES + 1];        /* the vehicles by x (kept from step to step) */
};

BLOCK_CORE_IN_ARRAYS

/* Insertion sort of the order by (x, index): the vehicles move little in a step, so the
 * order of the step before is almost sorted and this costs about one pass. */
static void sort_by_x(BlockCore *core) {
    const double *p = core->real + VR_TRUE;
    int i, j;
    for (i = 1; i < MT_N_VEHICLES; i++) {
        int v = core->order[i];
        double x = p[3 * v];
        for (j = i; j > 0; j--) {
            int u = core->order[j - 1];
            double xu = p[3 * u];
            if (xu < x || (xu == x && u < v) || x != x || xu != xu) break;
            core->order[j] = u;
        }
        core->order[j] = v;
    }
}

static void reset(BlockCore *core) {
    int i;
    for (i = BLOCK_VR_OUTPUT; i < BLOCK_N_REAL; i++) core->real[i] = 0.0;
    core->real[VR_CLOSEST] = HUGE_VAL;
    for (i = 0; i < 4; i++) core->real[VR_CLOSEST + 1 + i] = NAN;
    for (i = 0; i < MT_N_WINDOWS; i++) core->real[VR_RELAY + i] = NAN;
    for (i = 0; i < MT_N_FOLLOWERS; i++) core->last_age[i] = NAN;
    for (i = 0; i < MT_N_VEHICLES; i++) core->order[i] = i;
}

const char *block_start(BlockCore *core, double t0) {
    (void)t0;
    reset(core);
    return NULL;
}

const char *block_evaluate(BlockCore *core) {
    (void)core;
    return NULL;
}

/* The squared distance of vehicles a and b: ((dx dx + dy dy) + dz dz). */
static double distance2(const double *p, int a, int b) {
    double dx = p[3 * a] - p[3 * b], dy = p[3 * a + 1] - p[3 * b + 1];
    double dz = p[3 * a + 2] - p[3 * b + 2];
    return (dx * dx + dy * dy) + dz * dz;
}

static void closest(BlockCore *core, double t) {
    const double *p = core->real + VR_TRUE;
    double *best = core->real + VR_CLOSEST;
    double d2min = HUGE_VAL;
    int i, j, amin = -1, bmin = -1;
    if (MT_N_VEHICLES < 2) return;
    sort_by_x(core);
    /* sweep in x: a pair further apart in x than the best distance cannot be closer
     * (fl(a + b) >= a for b >= 0, so d2 >= dx^2); ties are kept by <= */
    for (i = 0; i < MT_N_VEHICLES; i++) {
        int u = core->order[i];
        for (j = i + 1; j < MT_N_VEHICLES; j++) {
            int v = core->order[j];
            double dx = p[3 * v] - p[3 * u], d2;
            int a, b;
            if (dx * dx > d2min) break;
            a = u < v ? u : v;
            b = u < v ? v : u;
            d2 = distance2(p, a, b);
            if (d2 < d2min || (d2 == d2min && (a < amin || (a == amin && b < bmin)))) {
                d2min = d2;
                amin = a;
                bmin = b;
            }
        }
    }
    if (amin >= 0 && d2min < best[0]) {  /* a strictly smaller one: the earliest step wins */
        best[0] = d2min;
        best[1] = amin;
        best[2] = bmin;
        best[3] = t;
    }
}

const char *block_advance(BlockCore *core, double t, double step) {
    const double *p = core->real + VR_POSITION, *sep = core->real + VR_SEPARATION;
    const double *age = core->real + VR_AGE, *win = core->real + VR_WINDOW;
    double settle = core->real[VR_SETTLE], h = core->real[VR_H];
    int f, w, e;
    (void)step;
    for (f = 0; f < MT_N_FOLLOWERS; f++) {
        double *m = core->real + BLOCK_VR_OUTPUT + MT_F_STRIDE * f, s = 0.0, norm;
        const double *pf = p + 3 * (f + 1);
        for (e = 0; e < 3; e++) m[F_FINAL + e] = (pf[e] - p[e]) - sep[3 * f + e];
        s = (m[F_FINAL] * m[F_FINAL] + m[F_FINAL + 1] * m[F_FINAL + 1])
            + m[F_FINAL + 2] * m[F_FINAL + 2];
        if (t >= settle - TIME_EPS) {
            norm = sqrt(s);
            m[F_COUNT] += 1.0;
            m[F_SUM2] += s;
            if (!(norm <= m[F_MAX])) m[F_MAX] = norm;
        }
        for (e = 0; e < 2; e++) {
            double a = age[2 * f + e];
            m[F_AGE_SUM + e] += a;
            if (m[F_SAMPLES] == 0.0 || !(a <= m[F_AGE_MAX + e])) m[F_AGE_MAX + e] = a;
        }
        m[F_SAMPLES] += 1.0;
    }
    closest(core, t);
    core->real[VR_CLOSEST + 4] = t;
    for (w = 0; w < MT_N_WINDOWS; w++) {
        int f = (int)win[3 * w];
        double start = win[3 * w + 1], end = win[3 * w + 2], last = core->last_age[f];
        double now = age[2 * f + 1];
        if (isnan(core->real[VR_RELAY + w]) && !isnan(last) && t > start + TIME_EPS
            && t < end - TIME_EPS && now < last + h - TIME_EPS)
            core->real[VR_RELAY + w] = t;
    }
    for (f = 0; f < MT_N_FOLLOWERS; f++) core->last_age[f] = age[2 * f + 1];
    return NULL;
}
