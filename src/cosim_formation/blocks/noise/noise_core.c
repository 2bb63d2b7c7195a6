/* Measurement noise as a block core (native/block_core.h): seeded Gaussian white noise and
 * a constant bias on the x, y, z entries of a vehicle's measured state.
 *
 * cosim_formation.blocks.noise.block.MeasurementNoise in plain C, bit for bit:
 *   x_out = x_in, then x_out[p_i] = (x_in[p_i] + bias_i) + sigma_i z_i for the positions
 *   p = (0, 2, 4); y_out = those positions. Direct feedthrough.
 * The normal numbers z come from numpy's PCG64 (native/pcg64.h) seeded with the entropy
 * words [seed & 0xffffffff, seed >> 32, stream, 1], one per axis and step, each by
 * Box-Muller from two of the generator's doubles u1, u2 in [0, 1):
 *   z = sqrt(-2 log(1 - u1)) cos(2 pi u2)
 * (1 - u1 lies in (0, 1], so the logarithm is finite). The sample of the start time is
 * drawn by block_start, that of every later grid point t0 + k h by block_advance: the
 * sample at t_k is the k-th, however the importer steps.
 * Reals: h (0), sigma[1..3] (1..3), bias[1..3] (4..6), x_in[1..12] (7..18), x_out[1..12]
 * (19..30), y_out[1..3] (31..33). Integers: seed (0), seed_high (1), seed_top (2),
 * stream (3). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "block_core.h"
#include "pcg64.h"

#define VR_H 0
#define VR_SIGMA 1
#define VR_BIAS 4
#define VR_X_IN 7
#define VR_X_OUT 19
#define VR_Y_OUT 31
#define VI_SEED 0
#define VI_SEED_HIGH 1
#define VI_SEED_TOP 2
#define VI_STREAM 3
#define TWO_PI 6.283185307179586 /* the double nearest 2 pi, Python's 2 * math.pi */

#if BLOCK_N_REAL != 34 || BLOCK_N_INTEGER != 4 || BLOCK_VR_INPUT != VR_X_IN || \
    BLOCK_VR_OUTPUT != VR_X_OUT
#error "block_config.h does not have the noise block's layout"
#endif

static const int POSITION[3] = {0, 2, 4};

struct BlockCore {
    double real[BLOCK_N_REAL];
    int integer[BLOCK_N_INTEGER];
    pcg64 rng;
    double z[3];       /* the normal numbers of the current grid point */
    double t0, time;   /* start time and the block's time, s */
    char message[256];
};

BLOCK_CORE_IN_ARRAYS

static double normal(pcg64 *rng) {
    double u1 = pcg64_next_double(rng), u2 = pcg64_next_double(rng);
    return sqrt(-2.0 * log(1.0 - u1)) * cos(TWO_PI * u2);
}

static void draw(BlockCore *core) {
    int i;
    for (i = 0; i < 3; i++) core->z[i] = normal(&core->rng);
}

static const char *bad(BlockCore *core, const char *name, double value, const char *why) {
    snprintf(core->message, sizeof core->message, "parameter %s = %.17g %s", name, value, why);
    return core->message;
}

const char *block_evaluate(BlockCore *core) {
    const double *in = core->real + VR_X_IN, *sigma = core->real + VR_SIGMA;
    const double *bias = core->real + VR_BIAS;
    double *x = core->real + VR_X_OUT, *y = core->real + VR_Y_OUT;
    int i;
    memcpy(x, in, 12 * sizeof(double));
    for (i = 0; i < 3; i++) {
        x[POSITION[i]] = (in[POSITION[i]] + bias[i]) + sigma[i] * core->z[i];
        y[i] = x[POSITION[i]];
    }
    return NULL;
}

const char *block_start(BlockCore *core, double t0) {
    double h = core->real[VR_H];
    const int *n = core->integer;
    uint32_t entropy[4];
    uint64_t seed;
    int i;
    if (!(h >= 0.0) || !isfinite(h)) return bad(core, "h", h, "must be finite and >= 0");
    for (i = 0; i < 3; i++) {
        double s = core->real[VR_SIGMA + i], b = core->real[VR_BIAS + i];
        if (!(s >= 0.0) || !isfinite(s))
            return bad(core, BLOCK_REAL_NAMES[VR_SIGMA + i], s, "must be finite and >= 0");
        if (!isfinite(b)) return bad(core, BLOCK_REAL_NAMES[VR_BIAS + i], b, "must be finite");
    }
    if (n[VI_SEED] < 0 || n[VI_SEED_HIGH] < 0 || n[VI_SEED_TOP] < 0 || n[VI_SEED_TOP] > 3)
        return "seed and seed_high must be >= 0 and seed_top 0, 1, 2 or 3";
    if (n[VI_STREAM] < 0) return "stream must be >= 0";
    seed = pcg64_join_seed(n[VI_SEED_TOP], n[VI_SEED_HIGH], n[VI_SEED]);
    entropy[0] = (uint32_t)(seed & 0xffffffffu);
    entropy[1] = (uint32_t)(seed >> 32);
    entropy[2] = (uint32_t)n[VI_STREAM];
    entropy[3] = 1u;
    pcg64_seed_words(&core->rng, entropy, 4);
    draw(core);
    core->t0 = core->time = t0;
    return block_evaluate(core);
}

const char *block_advance(BlockCore *core, double t, double step) {
    double h = core->real[VR_H], end = t + step, n, k;
    long q, steps = 1;
    if (!(step >= 0.0)) return "the communication step must be >= 0";
    if (fabs(t - core->time) > 1e-9 * fmax(1.0, fabs(core->time))) {
        snprintf(core->message, sizeof core->message,
                 "a step from t = %.17g, but the block is at t = %.17g", t, core->time);
        return core->message;
    }
    if (h > 0.0) { /* one sample per grid point passed: the master's t_k = t0 + k h */
        n = (end - core->t0) / h;
        k = nearbyint(n);
        if (fabs(n - k) > 1e-9 * fmax(1.0, fabs(k))) {
            snprintf(core->message, sizeof core->message,
                     "t + dt = %.17g is not on the grid t0 + k h (t0 = %.17g, h = %.17g); "
                     "set h = 0 to draw once per step", end, core->t0, h);
            return core->message;
        }
        steps = (long)k - (long)nearbyint((core->time - core->t0) / h);
        end = core->t0 + k * h;
    }
    for (q = 0; q < steps; q++) draw(core);
    core->time = end;
    return block_evaluate(core);
}
