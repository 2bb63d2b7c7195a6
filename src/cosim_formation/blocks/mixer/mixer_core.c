/* The PWM motor mixer of paper eq. (22) as a discrete block (block_core.h).
 *
 * With the hover thrust m g and U = [u1, u2, u3, u4]:
 *   PWM_M1 = ((u1 + u3) + u2) + m g        PWM_M2 = (u1 + (-u2 - u4)) + m g
 *   PWM_M3 = ((u1 - u3) + u2) + m g        PWM_M4 = (u1 + (u4 - u2)) + m g
 * the sums in the order of cosim_formation.blocks.mixer.block.pwm, so that both give the
 * same bits. Direct feedthrough, no state.
 * Reals: mass (0), g (1), U[1..4] (2..5), pwm[1..4] (6..9). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "block_core.h"

#define VR_MASS 0
#define VR_G 1
#define VR_U 2
#define VR_PWM 6

#if BLOCK_N_REAL != 10 || BLOCK_VR_INPUT != VR_U || BLOCK_VR_OUTPUT != VR_PWM
#error "block_config.h does not have the mixer's layout"
#endif

struct BlockCore {
    double real[BLOCK_N_REAL];
    int integer[1];
    double hover; /* m g, N */
};

BLOCK_CORE_IN_ARRAYS

const char *block_start(BlockCore *core, double t0) {
    double mass = core->real[VR_MASS], g = core->real[VR_G];
    (void)t0;
    if (!(mass > 0.0) || !isfinite(mass)) return "parameter mass must be > 0 and finite";
    if (!(g > 0.0) || !isfinite(g)) return "parameter g must be > 0 and finite";
    core->hover = mass * g;
    return block_evaluate(core);
}

const char *block_evaluate(BlockCore *core) {
    const double *u = core->real + VR_U;
    double *pwm = core->real + VR_PWM, h = core->hover;
    pwm[0] = ((u[0] + u[2]) + u[1]) + h;
    pwm[1] = (u[0] + (-u[1] - u[3])) + h;
    pwm[2] = ((u[0] - u[2]) + u[1]) + h;
    pwm[3] = (u[0] + (u[3] - u[1])) + h;
    return NULL;
}

BLOCK_ADVANCE_WITHOUT_STATE
