/*
 * The block-core ABI: what a block's C core provides, to the generic FMI 2.0 and 3.0
 * interfaces of the discrete blocks (export/c: block_fmi2.c, block_fmi3.c, on
 * block_shell.c) and to the compiled step loop (loop/loop.c), which call the same file.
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

/* A loop's library gives each core its configuration inline, in its translation unit, with
 * the ABI renamed by a prefix (cosim_formation.native.core.unit_source); an FMU has one
 * core and its block_config.h. */
#ifndef COSIM_BLOCK_CONFIG_H
#include "block_config.h"
#endif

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

/* The four functions above for a core whose struct BlockCore holds its variables in
 * members `double real[BLOCK_N_REAL]` and `int integer[]` (a new core: calloc'ed, the
 * reals at BLOCK_REAL_START): such a core writes BLOCK_CORE_IN_ARRAYS once, after its
 * struct, with <stdlib.h> and <string.h> included. */
#define BLOCK_CORE_IN_ARRAYS                                                               \
    BlockCore *block_new(void) {                                                           \
        BlockCore *core = (BlockCore *)calloc(1, sizeof(BlockCore));                       \
        if (!core) return NULL;                                                            \
        memcpy(core->real, BLOCK_REAL_START, sizeof core->real);                           \
        memcpy(core->integer, BLOCK_INTEGER_START, sizeof core->integer);                  \
        return core;                                                                       \
    }                                                                                      \
    void block_free(BlockCore *core) { free(core); }                                       \
    double *block_reals(BlockCore *core) { return core->real; }                            \
    int *block_integers(BlockCore *core) { return core->integer; }

/* block_advance of a block without state (its outputs are functions of its inputs
 * alone): it only checks the step. */
#define BLOCK_ADVANCE_WITHOUT_STATE                                                        \
    const char *block_advance(BlockCore *core, double t, double step) {                    \
        (void)core;                                                                        \
        (void)t;                                                                           \
        if (!(step >= 0.0)) return "the communication step must be >= 0";                  \
        return NULL;                                                                       \
    }

#endif
