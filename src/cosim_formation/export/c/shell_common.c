/* The parts of the FMI 2.0 and 3.0 shells that do not depend on the version: see
 * shell_common.h. */
#include "shell_common.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- logging and checks */

static void shell_vlog(Shell *s, int status, const char *category, const char *format,
                       va_list args) {
    char message[512];
    if (!s->emit) return;
    if (status == SHELL_OK && !s->logging_on) return;
    vsnprintf(message, sizeof message, format, args);
    s->emit(s, status, category, message);
}

void shell_log(Shell *s, int status, const char *category, const char *format, ...) {
    va_list args;
    va_start(args, format);
    shell_vlog(s, status, category, format, args);
    va_end(args);
}

int shell_fail(Shell *s, const char *function, const char *format, ...) {
    char message[400];
    va_list args;
    if (!s) return SHELL_ERROR;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    shell_log(s, SHELL_ERROR, "logStatusError", "%s: %s", function, message);
    return SHELL_ERROR;
}

int shell_allowed(Shell *s, const char *function, int phases) {
    if (!s) return 0;
    if (SHELL_PHASE(s) & phases) return 1;
    shell_fail(s, function, "not allowed in the current phase (%d)", SHELL_PHASE(s));
    return 0;
}

/* ---------------------------------------------------------------- instances */

Shell *shell_alloc(size_t size, const char *name) {
    Shell *s;
    if (!name) return NULL;
    s = (Shell *)calloc(1, size);
    if (!s) return NULL;
    s->name = (char *)malloc(strlen(name) + 1);
    if (!s->name) {
        free(s);
        return NULL;
    }
    strcpy(s->name, name);
    return s;
}

Shell *shell_check_token(Shell *s, const char *function, const char *what,
                         const char *token) {
    if (!s) return NULL;
    if (!token || strcmp(token, SHELL_TOKEN) != 0) {
        shell_fail(s, function, "%s %s does not match this FMU's %s", what,
                   token ? token : "(null)", SHELL_TOKEN);
        shell_free(s);
        return NULL;
    }
#ifdef SHELL_BLOCK_CORE
    if (block_shell_reset(&s->core)) {
        shell_fail(s, function, "out of memory");
        shell_free(s);
        return NULL;
    }
#else
    core_reset(&s->core);
#endif
    return s;
}

void shell_free(Shell *s) {
    if (!s) return;
#ifdef SHELL_BLOCK_CORE
    block_shell_release(&s->core);
#endif
    free(s->name);
    free(s);
}

int shell_terminate(Shell *s, const char *function) {
    if (!shell_allowed(s, function, PHASE_RUNNING | PHASE_ERROR)) return SHELL_ERROR;
    SHELL_PHASE(s) = PHASE_TERMINATED;
    return SHELL_OK;
}

#ifndef SHELL_BLOCK_CORE

/* ---------------------------------------------------------------- life cycle */

int shell_setup_experiment(Shell *s, const char *function, int tolerance_defined,
                           double tolerance, double start_time) {
    if (!shell_allowed(s, function, PHASE_INSTANTIATED)) return SHELL_ERROR;
    if (tolerance_defined && !(tolerance > 0.0))
        return shell_fail(s, function, "tolerance must be > 0, got %g", tolerance);
    s->core.s.tolerance_from_experiment = tolerance_defined ? 1 : 0;
    s->core.s.experiment_tolerance = tolerance;
    s->core.s.time = start_time;
    return SHELL_OK;
}

int shell_enter_initialization(Shell *s, const char *function) {
    if (core_apply_calculated_starts(&s->core))
        return shell_fail(s, function, "start values failed");
    s->core.s.phase = PHASE_INITIALIZATION;
    return SHELL_OK;
}

int shell_exit_initialization(Shell *s, const char *function) {
    const char *bad;
    if (!shell_allowed(s, function, PHASE_INITIALIZATION)) return SHELL_ERROR;
    if (!(core_tolerance(&s->core) > 0.0))
        return shell_fail(s, function, "tolerance must be > 0, got %g",
                          core_tolerance(&s->core));
    if (core_update(&s->core)) return shell_fail(s, function, "model evaluation failed");
    if ((bad = core_first_not_finite(&s->core, 0, NV)))
        return shell_fail(s, function, "%s is not finite", bad);
    s->core.s.phase = PHASE_RUNNING;
    return SHELL_OK;
}

int shell_reset(Shell *s, const char *function) {
    if (!shell_allowed(s, function, ALL_PHASES)) return SHELL_ERROR;
    core_reset(&s->core);
    return SHELL_OK;
}

int shell_set_time(Shell *s, const char *function, double time) {
    if (!shell_allowed(s, function, SETUP_PHASES | PHASE_RUNNING)) return SHELL_ERROR;
    s->core.s.time = time;
    return SHELL_OK;
}

/* ---------------------------------------------------------------- real variables */

int shell_get_reals(Shell *s, const char *function, const unsigned vr[], size_t n,
                    double values[], long time_vr) {
    size_t i;
    if (s->core.s.phase & SETUP_PHASES) {
        if (core_apply_calculated_starts(&s->core))
            return shell_fail(s, function, "start failed");
    }
    if (core_update(&s->core)) return shell_fail(s, function, "model evaluation failed");
    for (i = 0; i < n; i++) {
        if (time_vr >= 0 && vr[i] == (unsigned)time_vr) {
            values[i] = s->core.s.time;
            continue;
        }
        if (vr[i] >= NV) return shell_fail(s, function, "unknown value reference %u", vr[i]);
        values[i] = s->core.s.v[vr[i]];
    }
    return SHELL_OK;
}

int shell_set_reals(Shell *s, const char *function, const unsigned vr[], size_t n,
                    const double values[], long time_vr) {
    size_t i;
    long bad;
    int unknown;
    if (time_vr >= 0) {
        for (i = 0; i < n; i++) {
            if (vr[i] == (unsigned)time_vr)
                return shell_fail(s, function, "the independent variable time cannot be set");
        }
    }
    bad = core_set_reals(&s->core, vr, n, values, &unknown);
    if (bad >= 0 && unknown) return shell_fail(s, function, "unknown value reference %u", vr[bad]);
    if (bad >= 0)
        return shell_fail(s, function, "variable %s cannot be set in this phase",
                          MODEL_VARIABLE_NAMES[vr[bad]]);
    return SHELL_OK;
}

/* ---------------------------------------------------------------- FMU state */

int shell_get_state(Shell *s, const char *function, void **state) {
    CoreState *copy;
    if (!shell_allowed(s, function, ALL_PHASES)) return SHELL_ERROR;
    if (!(copy = core_save(&s->core, *state))) return shell_fail(s, function, "out of memory");
    *state = copy;
    return SHELL_OK;
}

int shell_set_state(Shell *s, const char *function, const void *state) {
    if (!shell_allowed(s, function, ALL_PHASES)) return SHELL_ERROR;
    if (!state) return shell_fail(s, function, "the FMU state is NULL");
    core_restore(&s->core, state);
    return SHELL_OK;
}

void shell_free_state(void **state) {
    if (state && *state) {
        free(*state);
        *state = NULL;
    }
}

int shell_serialize_state(Shell *s, const char *function, const void *state,
                          unsigned char bytes[], size_t size) {
    if (!shell_allowed(s, function, ALL_PHASES)) return SHELL_ERROR;
    if (!state) return shell_fail(s, function, "the FMU state is NULL");
    if (size < core_serialized_size())
        return shell_fail(s, function, "buffer of %zu bytes is too small", size);
    core_serialize(state, bytes);
    return SHELL_OK;
}

int shell_deserialize_state(Shell *s, const char *function, const unsigned char bytes[],
                            size_t size, void **state) {
    CoreState *copy;
    int status;
    if (!shell_allowed(s, function, ALL_PHASES)) return SHELL_ERROR;
    status = core_deserialize(bytes, size, *state, &copy);
    if (status == -2) return shell_fail(s, function, "out of memory");
    if (status != 0)
        return shell_fail(s, function, "the %zu bytes are not a state of this FMU (expected %zu)",
                          size, core_serialized_size());
    *state = copy;
    return SHELL_OK;
}

/* ---------------------------------------------------------------- partial derivatives */

/* Check the references and evaluate the Jacobian. */
static int prepare_jacobian(Shell *s, const char *function, const unsigned unknowns[],
                            size_t n_unknowns, const unsigned knowns[], size_t n_knowns) {
    size_t i;
    if (!shell_allowed(s, function, LIVE_PHASES)) return SHELL_ERROR;
    for (i = 0; i < n_knowns; i++) {
        if (core_jacobian_column(knowns[i]) < 0)
            return shell_fail(s, function, "value reference %u is not a state or an input",
                              knowns[i]);
    }
    for (i = 0; i < n_unknowns; i++) {
        if (core_jacobian_row(unknowns[i]) == -2)
            return shell_fail(s, function, "value reference %u is not a derivative or an output",
                              unknowns[i]);
    }
    if (core_evaluate_jacobian(&s->core))
        return shell_fail(s, function, "Jacobian evaluation failed");
    return SHELL_OK;
}

int shell_directional_derivative(Shell *s, const char *function, const unsigned unknowns[],
                                 size_t n_unknowns, const unsigned knowns[], size_t n_knowns,
                                 const double seed[], double sensitivity[]) {
    size_t i, j;
    if (prepare_jacobian(s, function, unknowns, n_unknowns, knowns, n_knowns))
        return SHELL_ERROR;
    for (i = 0; i < n_unknowns; i++) {
        double sum = 0.0;
        for (j = 0; j < n_knowns; j++)
            sum += core_partial(&s->core, unknowns[i], knowns[j]) * seed[j];
        sensitivity[i] = sum;
    }
    return SHELL_OK;
}

int shell_adjoint_derivative(Shell *s, const char *function, const unsigned unknowns[],
                             size_t n_unknowns, const unsigned knowns[], size_t n_knowns,
                             const double seed[], double sensitivity[]) {
    size_t i, j;
    if (prepare_jacobian(s, function, unknowns, n_unknowns, knowns, n_knowns))
        return SHELL_ERROR;
    for (j = 0; j < n_knowns; j++) {
        double sum = 0.0;
        for (i = 0; i < n_unknowns; i++)
            sum += seed[i] * core_partial(&s->core, unknowns[i], knowns[j]);
        sensitivity[j] = sum;
    }
    return SHELL_OK;
}

/* ---------------------------------------------------------------- Model Exchange */

static int states_count(Shell *s, const char *function, size_t n) {
    if (n != NX) return shell_fail(s, function, "expected %d states, got %zu", NX, n);
    return SHELL_OK;
}

int shell_set_states(Shell *s, const char *function, const double x[], size_t n) {
    if (!shell_allowed(s, function, PHASE_RUNNING) || states_count(s, function, n))
        return SHELL_ERROR;
    memcpy(s->core.s.v + VR_X, x, NX * sizeof(double));
    s->core.s.dirty = 1;
    return SHELL_OK;
}

int shell_get_states(Shell *s, const char *function, double x[], size_t n) {
    if (!shell_allowed(s, function, LIVE_PHASES) || states_count(s, function, n))
        return SHELL_ERROR;
    memcpy(x, s->core.s.v + VR_X, NX * sizeof(double));
    return SHELL_OK;
}

int shell_get_derivatives(Shell *s, const char *function, double dx[], size_t n) {
    if (!shell_allowed(s, function, LIVE_PHASES) || states_count(s, function, n))
        return SHELL_ERROR;
    if (core_update(&s->core)) return shell_fail(s, function, "model evaluation failed");
    memcpy(dx, s->core.s.v + VR_DX, NX * sizeof(double));
    return SHELL_OK;
}

int shell_get_nominals(Shell *s, const char *function, double nominals[], size_t n) {
    if (!shell_allowed(s, function, ALL_PHASES) || states_count(s, function, n))
        return SHELL_ERROR;
    memcpy(nominals, MODEL_STATE_NOMINALS, NX * sizeof(double));
    return SHELL_OK;
}

int shell_no_event_indicators(Shell *s, const char *function, size_t n) {
    if (!shell_allowed(s, function, LIVE_PHASES)) return SHELL_ERROR;
    if (n != 0) return shell_fail(s, function, "this FMU has no event indicators");
    return SHELL_OK;
}

/* ---------------------------------------------------------------- Co-Simulation */

int shell_do_step(Shell *s, const char *function, double t, double h) {
    char message[320];
    if (core_do_step(&s->core, t, h, message, sizeof message))
        return shell_fail(s, function, "%s", message);
    return SHELL_OK;
}

#endif /* SHELL_BLOCK_CORE */
