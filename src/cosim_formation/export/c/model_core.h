/*
 * The part of an FMU instance that does not depend on the FMI version: the model's
 * variables, its phase, its evaluation and its Co-Simulation step. The FMI 2.0 and 3.0
 * shells (fmi2_shell.c, fmi3_shell.c) wrap it in their own API, logging and checks.
 *
 * Everything that defines an instance's future (variables, time, the integrator's next
 * step size, the phase) lives in one plain struct, CoreState: an FMU state is a copy of
 * it, and its serialisation is a byte copy behind a header that checks model and size.
 */
#ifndef COSIM_MODEL_CORE_H
#define COSIM_MODEL_CORE_H

#include <stddef.h>

#include "dopri5.h"
#include "model_defs.h"

#define NYA_ALLOC (NYA > 0 ? NYA : 1)
#define NJ_ROWS (NX + NYA)
#define NJ_COLS (NX + NU)

typedef enum {
    PHASE_INSTANTIATED = 1,
    PHASE_INITIALIZATION = 2,
    PHASE_RUNNING = 4, /* CS: stepping; ME: event or continuous-time mode */
    PHASE_TERMINATED = 8,
    PHASE_ERROR = 16
} Phase;

#define ALL_PHASES (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_RUNNING | \
                    PHASE_TERMINATED | PHASE_ERROR)
#define SETUP_PHASES (PHASE_INSTANTIATED | PHASE_INITIALIZATION)
#define LIVE_PHASES (PHASE_INITIALIZATION | PHASE_RUNNING | PHASE_TERMINATED)

typedef struct {
    double v[NV];       /* every real variable, indexed by value reference */
    double time;        /* current time, s */
    double h_next;      /* step size the integrator proposes next, s (0: not yet known) */
    int phase;          /* a Phase */
    int dirty;          /* derivatives and algebraic outputs need recomputing */
    int tolerance_from_experiment;
    double experiment_tolerance;
} CoreState;

typedef struct {
    CoreState s;
    double work[DOPRI5_WORK_SIZE(NX > 0 ? NX : 1)];
    double jac[NJ_ROWS * NJ_COLS];
    dopri5_counters counters;
} ModelCore;

/* Back to the start values of the default parameters, phase instantiated. */
void core_reset(ModelCore *c);
/* States whose start depends on parameters take it from the current parameters; 0 ok. */
int core_apply_calculated_starts(ModelCore *c);
/* Recompute derivatives and algebraic outputs if anything changed; 0 ok. */
int core_update(ModelCore *c);
/* The integrator tolerance in force: the experiment's if one was given, else "tolerance". */
double core_tolerance(const ModelCore *c);
/* Name of the first variable in [first_vr, first_vr + count) that is not finite, or NULL. */
const char *core_first_not_finite(const ModelCore *c, int first_vr, int count);

/* Check and set real variables. Returns -1 when all were set; else the index i of the
 * first reference that is unknown (*unknown = 1) or cannot be set now (*unknown = 0),
 * and nothing is set. */
long core_set_reals(ModelCore *c, const unsigned vr[], size_t n, const double values[],
                    int *unknown);

/* Row of d[dx; ya]/d[x; u] for an unknown: -1 for a state (identity), -2 if none. */
int core_jacobian_row(unsigned vr);
/* Column for a known: a state or an input; -1 if neither. */
int core_jacobian_column(unsigned vr);
/* Evaluate the Jacobian at the current point into c->jac; 0 ok. */
int core_evaluate_jacobian(ModelCore *c);
/* d(unknown)/d(known) from the last evaluated Jacobian (references already checked). */
double core_partial(const ModelCore *c, unsigned unknown, unsigned known);

/* Integrate from t to t + h with the inputs held. Returns 0, or non-zero with a message
 * in `message` (the phase is then PHASE_ERROR where the instance cannot go on). */
int core_do_step(ModelCore *c, double t, double h, char *message, size_t size);

/* FMU states: a malloc'ed copy of c->s (into `existing` when given), and its restore. */
CoreState *core_save(const ModelCore *c, void *existing);
void core_restore(ModelCore *c, const void *state);
/* Serialised size, serialisation and its check; core_deserialize returns 0 when the bytes
 * are a state of this model, copying it into a malloc'ed state (or `existing`). */
size_t core_serialized_size(void);
void core_serialize(const void *state, unsigned char *bytes);
int core_deserialize(const unsigned char *bytes, size_t size, void *existing, CoreState **out);

#endif
