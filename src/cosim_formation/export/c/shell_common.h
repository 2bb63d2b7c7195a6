/*
 * What the FMI 2.0 and 3.0 shells (fmi2_shell.c, fmi3_shell.c) do alike, written once:
 * the instance's name, logging and error messages, the phase checks, instantiation, the
 * FMU-state functions, real variables, initialisation, partial derivatives and the
 * Model Exchange state vectors. A shell's Instance struct begins with a Shell, so a
 * pointer to it is a pointer to its Shell; a shell only maps its API's types and
 * signatures onto these functions.
 *
 * Statuses are those FMI 2.0 and 3.0 share: SHELL_OK (0) and SHELL_ERROR (3); a function
 * that returns SHELL_ERROR has logged why, naming the FMI function.
 *
 * Compiled with SHELL_BLOCK_CORE defined (block_shell.c does so), the shell serves a
 * discrete block (block_core.h) instead of an ODE model: only the logging, the checks and
 * the instances below are then compiled, with the block's ShellCore as `core`.
 */
#ifndef COSIM_SHELL_COMMON_H
#define COSIM_SHELL_COMMON_H

#include <stdarg.h>
#include <stddef.h>

#ifdef SHELL_BLOCK_CORE
#include "block_core.h"
#include "shell_phases.h"
/* What the shell keeps of a discrete block's instance. */
typedef struct {
    BlockCore *block; /* NULL only while out of memory */
    int phase;        /* a Phase */
    int dirty;        /* an input changed since the outputs were evaluated */
    double t0, time;  /* start time and current communication point, s */
} ShellCore;

/* Back to the start values (a new block core), phase instantiated; 0 ok. */
int block_shell_reset(ShellCore *core);
void block_shell_release(ShellCore *core);
#define SHELL_TOKEN BLOCK_TOKEN
#define SHELL_PHASE(s) ((s)->core.phase)
#else
#include "model_core.h"
typedef ModelCore ShellCore;
#define SHELL_TOKEN MODEL_GUID
#define SHELL_PHASE(s) ((s)->core.s.phase)
#endif

#define SHELL_OK 0
#define SHELL_ERROR 3

struct Shell;
/* Hands one formatted message to the importer's logger (status: an FMI status value). */
typedef void (*ShellEmit)(struct Shell *shell, int status, const char *category,
                          const char *message);

typedef struct Shell {
    ShellCore core;
    char *name;      /* the instance name, malloc'ed */
    int logging_on;  /* log messages of status OK too */
    ShellEmit emit;  /* NULL: no logger */
} Shell;

/* Log a message (an OK one only when logging is on). */
void shell_log(Shell *s, int status, const char *category, const char *format, ...);
/* Log "function: message" as an error; returns SHELL_ERROR (also when s is NULL). */
int shell_fail(Shell *s, const char *function, const char *format, ...);
/* Is a call of `function` allowed in the instance's phase? Logs when not. */
int shell_allowed(Shell *s, const char *function, int phases);

/* A zeroed instance of `size` bytes (a struct that begins with a Shell) named `name`;
 * NULL when out of memory or without a name. */
Shell *shell_alloc(size_t size, const char *name);
/* Check the GUID or instantiation token (`what` names it in the message), then reset the
 * model; on a mismatch the instance is freed and NULL returned. */
Shell *shell_check_token(Shell *s, const char *function, const char *what,
                         const char *token);
void shell_free(Shell *s);

/* Life cycle steps either kind of shell has (block_shell.c defines them for a block):
 * the end of initialization (a block reads and checks its parameters there: a bad one
 * fails with a message naming it), terminate, and reset to the start values. */
int shell_exit_initialization(Shell *s, const char *function);
int shell_terminate(Shell *s, const char *function);
int shell_reset(Shell *s, const char *function);

#ifndef SHELL_BLOCK_CORE

/* Life cycle. */
int shell_setup_experiment(Shell *s, const char *function, int tolerance_defined,
                           double tolerance, double start_time);
int shell_enter_initialization(Shell *s, const char *function);
int shell_set_time(Shell *s, const char *function, double time);

/* Real variables (the caller checks the phase); `time_vr` is the value reference of the
 * independent variable time (read from the instance's time, never set), or -1 if none. */
int shell_get_reals(Shell *s, const char *function, const unsigned vr[], size_t n,
                    double values[], long time_vr);
int shell_set_reals(Shell *s, const char *function, const unsigned vr[], size_t n,
                    const double values[], long time_vr);

/* FMU states (see core_save and core_serialize). */
int shell_get_state(Shell *s, const char *function, void **state);
int shell_set_state(Shell *s, const char *function, const void *state);
void shell_free_state(void **state);
int shell_serialize_state(Shell *s, const char *function, const void *state,
                          unsigned char bytes[], size_t size);
int shell_deserialize_state(Shell *s, const char *function, const unsigned char bytes[],
                            size_t size, void **state);

/* Partial derivatives: sensitivity = J seed (forward) or seed^T J (adjoint), with J the
 * Jacobian of the unknowns (derivatives, outputs) by the knowns (states, inputs). */
int shell_directional_derivative(Shell *s, const char *function, const unsigned unknowns[],
                                 size_t n_unknowns, const unsigned knowns[], size_t n_knowns,
                                 const double seed[], double sensitivity[]);
int shell_adjoint_derivative(Shell *s, const char *function, const unsigned unknowns[],
                             size_t n_unknowns, const unsigned knowns[], size_t n_knowns,
                             const double seed[], double sensitivity[]);

/* Model Exchange: the continuous states, their derivatives and nominals (n must be NX). */
int shell_set_states(Shell *s, const char *function, const double x[], size_t n);
int shell_get_states(Shell *s, const char *function, double x[], size_t n);
int shell_get_derivatives(Shell *s, const char *function, double dx[], size_t n);
int shell_get_nominals(Shell *s, const char *function, double nominals[], size_t n);
int shell_no_event_indicators(Shell *s, const char *function, size_t n);

/* Co-Simulation: one communication step. */
int shell_do_step(Shell *s, const char *function, double t, double h);

#endif /* SHELL_BLOCK_CORE */
#endif
