/*
 * What a discrete block's model core provides to the generic FMI 2.0 and 3.0 interfaces
 * for discrete blocks (block_fmi2.c, block_fmi3.c, on block_shell.c).
 *
 * A discrete block has Real (and Integer) variables indexed by value reference, laid out
 * by its generated block_config.h:
 *   Real parameters [0, BLOCK_VR_INPUT), Real inputs [BLOCK_VR_INPUT, BLOCK_VR_OUTPUT),
 *   Real outputs [BLOCK_VR_OUTPUT, BLOCK_N_REAL); Integers [0, BLOCK_N_INTEGER) are all
 *   parameters. BLOCK_TOKEN is the GUID (FMI 2.0) or instantiation token (FMI 3.0);
 *   BLOCK_FEEDTHROUGH is 1 when the outputs are functions of the inputs of the same
 *   instant (recomputed by block_evaluate when an input changed), 0 when they change only
 *   in block_advance; BLOCK_REAL_NAMES[BLOCK_N_REAL] names the Real variables.
 * Every function that can fail returns NULL, or a message naming what is wrong.
 */
#ifndef COSIM_BLOCK_CORE_H
#define COSIM_BLOCK_CORE_H

#include "block_config.h"

typedef struct BlockCore BlockCore;

/* A new core with every variable at its start value; NULL when out of memory. */
BlockCore *block_new(void);
void block_free(BlockCore *core);

/* The variables, indexed by value reference. */
double *block_reals(BlockCore *core);
int *block_integers(BlockCore *core);

/* Read and check the parameters and start a run at t0 (s); the outputs are then those at
 * t0 (for a feedthrough block: of the current inputs). */
const char *block_start(BlockCore *core, double t0);
/* The outputs of the current inputs (feedthrough blocks; after block_start). */
const char *block_evaluate(BlockCore *core);
/* From the communication point t (s) by step (s): the outputs are then those at t + step. */
const char *block_advance(BlockCore *core, double t, double step);

/* The phases of an instance (the values of model_core.h, for shell_common.c). */
typedef enum {
    PHASE_INSTANTIATED = 1,
    PHASE_INITIALIZATION = 2,
    PHASE_RUNNING = 4,
    PHASE_TERMINATED = 8,
    PHASE_ERROR = 16
} Phase;

#define ALL_PHASES (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_RUNNING | \
                    PHASE_TERMINATED | PHASE_ERROR)
#define SETUP_PHASES (PHASE_INSTANTIATED | PHASE_INITIALIZATION)

/* What shell_common.c keeps of a discrete block's instance. */
typedef struct {
    BlockCore *block; /* NULL only while out of memory */
    int phase;        /* a Phase */
    int dirty;        /* an input changed since the outputs were evaluated */
    double t0, time;  /* start time and current communication point, s */
} ShellCore;

/* Back to the start values (a new block core), phase instantiated; 0 ok. */
int block_shell_reset(ShellCore *core);
void block_shell_release(ShellCore *core);

#endif
