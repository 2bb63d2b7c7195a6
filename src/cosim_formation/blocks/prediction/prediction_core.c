/* The delay-compensation prediction block as a discrete block (block_core.h): the
 * leader's present state and position from the sample each follower holds and its age,
 * cosim_formation.blocks.prediction.LeaderPrediction in plain C. Direct feedthrough, no
 * state. The generated block_config.h fixes the mode (PR_MODEL), the followers served
 * (PR_N_FOLLOWERS, PR_FOLLOWER_NAMES) and the layout:
 *
 *   parameters (model only): h (0), Phi_cl[i,j] (1 + 12 i + j), Gamma_cl[i,j]
 *     (145 + 3 i + j), 0-based i, j;
 *   inputs per follower f from PR_VR_INPUT + f PR_IN_STRIDE: the leader's state (12), its
 *     age, the leader's position (3), its age, and (model) the command [r, dr/dt] (6);
 *   outputs per follower from BLOCK_VR_OUTPUT + 15 f: xl_hat (12), yl_hat (3).
 *
 * "velocity": the positions (0, 2, 4) of the state plus age * the velocities (1, 3, 5);
 * the position plus its own age * the same velocities; the sums of
 * compensation.extrapolate, bit for bit.
 * "model": xl_hat = (M^N)[:12] [x, r, rho], N the state's age in whole steps of h, with
 * M the one-step matrix of compensation.LeaderPredictor: [[Phi_cl, Gamma_cl, 0],
 * [0, I, h I], [0, 0, I]]; M^N by numpy.linalg.matrix_power's binary decomposition (the
 * products summed in index order, where numpy's BLAS may sum otherwise); yl_hat the
 * positions of xl_hat. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "block_core.h"

#define NS 12          /* leader states */
#define NP 3           /* command entries r (and rho) */
#define NZ (NS + 2 * NP)
#define VR_H 0
#define VR_PHI 1
#define VR_GAMMA (VR_PHI + NS * NS)
#define IN_STATES 0
#define IN_STATES_AGE 12
#define IN_OUTPUTS 13
#define IN_OUTPUTS_AGE 16
#define IN_COMMAND 17
#define OUT_STRIDE 15
#define MAX_STEPS 1e9  /* ages beyond this many steps are refused */

#if BLOCK_N_REAL != BLOCK_VR_OUTPUT + OUT_STRIDE * PR_N_FOLLOWERS || \
    BLOCK_VR_OUTPUT != PR_VR_INPUT + PR_IN_STRIDE * PR_N_FOLLOWERS
#error "block_config.h does not have the prediction block's layout"
#endif

static const int POSITION[3] = {0, 2, 4};
static const int VELOCITY[3] = {1, 3, 5};

struct BlockCore {
    double real[BLOCK_N_REAL];
    int integer[1];
    double h;
    double M[NZ * NZ];
    long steps[PR_N_FOLLOWERS];             /* the N of rows[f]; -1: none yet */
    double rows[PR_N_FOLLOWERS][NS * NZ];   /* (M^N)[:12] */
    double work[3][NZ * NZ];
    char message[256];
};

BLOCK_CORE_IN_ARRAYS

static const char *fail(BlockCore *core, const char *format, const char *name, double a,
                        double b) {
    snprintf(core->message, sizeof core->message, format, name, a, b);
    return core->message;
}

const char *block_start(BlockCore *core, double t0) {
    int i, j, f;
    (void)t0;
    if (PR_MODEL) {
        double h = core->real[VR_H], *M = core->M;
        if (!(h > 0.0) || !isfinite(h)) return fail(core, "parameter %s must be > 0 and "
                                                    "finite, got %g", "h", h, 0.0);
        for (i = VR_PHI; i < VR_GAMMA + NS * NP; i++) {
            if (!isfinite(core->real[i]))
                return fail(core, "parameter %s must be finite, got %g", BLOCK_REAL_NAMES[i],
                            core->real[i], 0.0);
        }
        core->h = h;
        memset(M, 0, sizeof core->M);
        for (i = 0; i < NS; i++) {
            for (j = 0; j < NS; j++) M[i * NZ + j] = core->real[VR_PHI + NS * i + j];
            for (j = 0; j < NP; j++) M[i * NZ + NS + j] = core->real[VR_GAMMA + NP * i + j];
        }
        for (i = 0; i < NP; i++) {
            M[(NS + i) * NZ + NS + i] = 1.0;
            M[(NS + i) * NZ + NS + NP + i] = h;
            M[(NS + NP + i) * NZ + NS + NP + i] = 1.0;
        }
        for (f = 0; f < PR_N_FOLLOWERS; f++) core->steps[f] = -1;
    }
    return block_evaluate(core);
}

/* out = a b, NZ x NZ, each entry summed over k in order. */
static void matmul(const double *a, const double *b, double *out) {
    int i, j, k;
    for (i = 0; i < NZ; i++) {
        for (j = 0; j < NZ; j++) {
            double sum = 0.0;
            for (k = 0; k < NZ; k++) sum += a[i * NZ + k] * b[k * NZ + j];
            out[i * NZ + j] = sum;
        }
    }
}

/* rows = (M^n)[:NS], by numpy.linalg.matrix_power's decomposition of n (its special
 * cases n = 1 and 2, M and M M, are what the loop gives). */
static void power_rows(BlockCore *core, long n, double *rows) {
    double *z = core->work[0], *result = core->work[1], *tmp = core->work[2];
    int i, have_result = 0;
    if (n == 0) {
        memset(rows, 0, NS * NZ * sizeof(double));
        for (i = 0; i < NS; i++) rows[i * NZ + i] = 1.0;
        return;
    }
    if (n == 3) {  /* numpy's (M M) M, not the loop's M (M M) */
        matmul(core->M, core->M, tmp);
        matmul(tmp, core->M, result);
    } else {
        memcpy(z, core->M, sizeof core->M);  /* M^(2^j) for bit j of n */
        while (n > 0) {
            if (n % 2) {
                if (!have_result) {
                    memcpy(result, z, sizeof core->M);
                    have_result = 1;
                } else {
                    matmul(result, z, tmp);
                    memcpy(result, tmp, sizeof core->M);
                }
            }
            n /= 2;
            if (n > 0) {  /* numpy squares z only for a bit that follows */
                matmul(z, z, tmp);
                memcpy(z, tmp, sizeof core->M);
            }
        }
    }
    memcpy(rows, result, NS * NZ * sizeof(double));
}

/* compensation.LeaderPredictor.steps: the whole number of steps of an age, or -1. */
static long whole_steps(double age, double h) {
    double steps = nearbyint(age / h);
    if (!isfinite(steps) || steps < 0.0 || steps > MAX_STEPS) return -1;
    if (fabs(steps * h - age) > 1e-6 * h * (steps > 1.0 ? steps : 1.0)) return -1;
    return (long)steps;
}

static const char *predict_model(BlockCore *core, int f, const double *in, double *x) {
    double z[NZ];
    long n = whole_steps(in[IN_STATES_AGE], core->h);
    int i, k;
    if (n < 0)
        return fail(core, "%s: the age %.15g s of the leader's state is not a whole number "
                    ">= 0 of steps of %.15g s", PR_FOLLOWER_NAMES[f], in[IN_STATES_AGE],
                    core->h);
    if (core->steps[f] != n) {
        power_rows(core, n, core->rows[f]);
        core->steps[f] = n;
    }
    memcpy(z, in + IN_STATES, NS * sizeof(double));
    memcpy(z + NS, in + IN_COMMAND, 2 * NP * sizeof(double));
    for (i = 0; i < NS; i++) {
        double sum = 0.0;
        for (k = 0; k < NZ; k++) sum += core->rows[f][i * NZ + k] * z[k];
        x[i] = sum;
    }
    return NULL;
}

const char *block_evaluate(BlockCore *core) {
    int f, i;
    for (f = 0; f < PR_N_FOLLOWERS; f++) {
        const double *in = core->real + PR_VR_INPUT + PR_IN_STRIDE * f;
        double *x = core->real + BLOCK_VR_OUTPUT + OUT_STRIDE * f, *y = x + NS;
        if (PR_MODEL) {
            const char *problem = predict_model(core, f, in, x);
            if (problem) return problem;
            for (i = 0; i < 3; i++) y[i] = x[POSITION[i]];
        } else {
            double age = in[IN_STATES_AGE], output_age = in[IN_OUTPUTS_AGE];
            memcpy(x, in + IN_STATES, NS * sizeof(double));
            for (i = 0; i < 3; i++) {
                double v = in[IN_STATES + VELOCITY[i]];
                x[POSITION[i]] = in[IN_STATES + POSITION[i]] + v * age;
                y[i] = in[IN_OUTPUTS + i] + v * output_age;
            }
        }
    }
    return NULL;
}

BLOCK_ADVANCE_WITHOUT_STATE
