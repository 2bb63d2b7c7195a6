/*
 * What the FMI 2.0 and 3.0 interfaces of a discrete block (block_fmi2.c, block_fmi3.c) do
 * alike: shell_common.c compiled for a discrete block (block_core.h), and the life cycle,
 * variables and step on top of it. Statuses and logging as in shell_common.h.
 *
 * Time semantics: the instance's time is the start time until initialization ends, then
 * the last communication point reached. A feedthrough block's outputs are always those of
 * the inputs last set (evaluated when they are read after a change), so that after
 * doStep to t_k and setting the inputs of t_k they are the block's outputs at t_k.
 */
#ifndef COSIM_BLOCK_SHELL_H
#define COSIM_BLOCK_SHELL_H

#define SHELL_BLOCK_CORE 1
#include "shell_common.h"

#define LIVE_BLOCK_PHASES (PHASE_INITIALIZATION | PHASE_RUNNING | PHASE_TERMINATED | \
                           PHASE_ERROR)

int block_setup(Shell *s, const char *function, double start_time);
int block_enter_initialization(Shell *s, const char *function);
/* Reads and checks the parameters: a bad one fails here with a message naming it. */
int block_exit_initialization(Shell *s, const char *function);
int block_terminate(Shell *s, const char *function);
int block_reset(Shell *s, const char *function);

/* Reals by value reference; `time_vr` (or -1) is the reference of the variable time. */
int block_get_reals(Shell *s, const char *function, const unsigned vr[], size_t n,
                    double values[], long time_vr);
int block_set_reals(Shell *s, const char *function, const unsigned vr[], size_t n,
                    const double values[], long time_vr);
/* Integers by value reference minus `first` (the reference of the first Integer). */
int block_get_integers(Shell *s, const char *function, const unsigned vr[], size_t n,
                       int values[], unsigned first);
int block_set_integers(Shell *s, const char *function, const unsigned vr[], size_t n,
                       const int values[], unsigned first);

int block_do_step(Shell *s, const char *function, double t, double h);

#endif
