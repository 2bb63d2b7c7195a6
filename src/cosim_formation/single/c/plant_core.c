/* A plant's generated model code behind the block-core ABI (native/block_core.h).
 *
 * The same model core and integrator as the plant's FMU (export/c: model_core.c and
 * dopri5.c over the generated model code), so a step here is the FMU's doStep: the
 * variables are the model's, by the FMU's value references (states, derivatives, inputs,
 * parameters, the integrator tolerance, algebraic outputs); block_start is the end of
 * the FMU's initialization (the states computed from the parameters, the model
 * evaluated), block_advance its doStep with the inputs written into the variables.
 *
 * A plant unit of the scenario FMU (pN_plant.c, generated) defines the renames of every
 * function below and of model_core.c's, dopri5.c's and the model interface's, includes
 * its model's definitions (pN_model_defs.h), names its glue in PLANT_GLUE and includes
 * this file: each plant model lives in its own translation unit.
 */
#ifndef COSIM_BLOCK_CONFIG_H
#define COSIM_BLOCK_CONFIG_H /* a plant unit has no block_config.h of its own */
#endif
#include "block_core.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_core.c"
#include "dopri5.c"
#include PLANT_GLUE

struct BlockCore {
    ModelCore model;
    char message[400];
};

BlockCore *block_new(void) {
    BlockCore *core = (BlockCore *)calloc(1, sizeof(BlockCore));
    if (!core) return NULL;
    core_reset(&core->model);
    return core;
}

void block_free(BlockCore *core) { free(core); }

double *block_reals(BlockCore *core) { return core->model.s.v; }

int *block_integers(BlockCore *core) {
    (void)core; /* a plant has no integer variables */
    return NULL;
}

const char *block_start(BlockCore *core, double t0) {
    ModelCore *m = &core->model;
    const char *bad;
    if (core_apply_calculated_starts(m)) return "the start values failed";
    m->s.time = t0;
    m->s.h_next = 0.0;
    if (!(core_tolerance(m) > 0.0)) return "the tolerance must be > 0";
    m->s.dirty = 1;
    if (core_update(m)) return "the model evaluation failed";
    if ((bad = core_first_not_finite(m, 0, NV))) {
        snprintf(core->message, sizeof core->message, "%s is not finite", bad);
        return core->message;
    }
    m->s.phase = PHASE_RUNNING;
    return NULL;
}

const char *block_evaluate(BlockCore *core) {
    core->model.s.dirty = 1; /* the inputs were written into the variables */
    if (core_update(&core->model)) return "the model evaluation failed";
    return NULL;
}

const char *block_advance(BlockCore *core, double t, double step) {
    ModelCore *m = &core->model;
    m->s.dirty = 1;
    if (core_do_step(m, t, step, core->message, sizeof core->message)) return core->message;
    if (core_update(m)) return "the model evaluation failed"; /* algebraic outputs */
    return NULL;
}
