/* The version-independent part of a discrete block's FMI interfaces; see block_shell.h.
 * shell_common.c is compiled here, for a discrete block. */
#include "block_shell.h"

#include "shell_common.c"

int block_shell_reset(ShellCore *core) {
    BlockCore *fresh = block_new();
    if (!fresh) return -1;
    block_free(core->block);
    core->block = fresh;
    core->phase = PHASE_INSTANTIATED;
    core->dirty = 1;
    core->t0 = core->time = 0.0;
    return 0;
}

void block_shell_release(ShellCore *core) {
    block_free(core->block);
    core->block = NULL;
}

/* ---------------------------------------------------------------- life cycle */

int block_setup(Shell *s, const char *function, double start_time) {
    if (!shell_allowed(s, function, PHASE_INSTANTIATED)) return SHELL_ERROR;
    s->core.t0 = s->core.time = start_time;
    return SHELL_OK;
}

int block_enter_initialization(Shell *s, const char *function) {
    if (!shell_allowed(s, function, PHASE_INSTANTIATED)) return SHELL_ERROR;
    s->core.phase = PHASE_INITIALIZATION;
    return SHELL_OK;
}

int shell_exit_initialization(Shell *s, const char *function) {
    const char *problem;
    if (!shell_allowed(s, function, PHASE_INITIALIZATION)) return SHELL_ERROR;
    problem = block_start(s->core.block, s->core.t0);
    if (problem) {
        s->core.phase = PHASE_ERROR;
        return shell_fail(s, function, "%s", problem);
    }
    s->core.dirty = 0;
    s->core.time = s->core.t0;
    s->core.phase = PHASE_RUNNING;
    return SHELL_OK;
}

int shell_reset(Shell *s, const char *function) {
    if (!s) return SHELL_ERROR;
    if (block_shell_reset(&s->core)) return shell_fail(s, function, "out of memory");
    return SHELL_OK;
}

/* ---------------------------------------------------------------- variables */

/* A feedthrough block's outputs of the current inputs; while initializing, every block's
 * outputs at the start time, of the current parameters (an importer such as ECOS passes
 * them on before the first step). */
static int evaluate(Shell *s, const char *function) {
    const char *problem = NULL;
    if (s->core.phase == PHASE_INITIALIZATION) {
        problem = block_start(s->core.block, s->core.t0);
    } else if (!BLOCK_FEEDTHROUGH || !s->core.dirty || !(s->core.phase & PHASE_RUNNING)) {
        return SHELL_OK;
    }
    if (!problem && BLOCK_FEEDTHROUGH) problem = block_evaluate(s->core.block);
    if (problem) return shell_fail(s, function, "%s", problem);
    s->core.dirty = 0;
    return SHELL_OK;
}

int block_get_reals(Shell *s, const char *function, const unsigned vr[], size_t n,
                    double values[], long time_vr) {
    size_t i;
    const double *real;
    if (!shell_allowed(s, function, LIVE_BLOCK_PHASES)) return SHELL_ERROR;
    for (i = 0; i < n; i++) {
        if (vr[i] >= BLOCK_N_REAL && !(time_vr >= 0 && vr[i] == (unsigned)time_vr))
            return shell_fail(s, function, "no real variable has value reference %u", vr[i]);
    }
    if (evaluate(s, function)) return SHELL_ERROR;
    real = block_reals(s->core.block);
    for (i = 0; i < n; i++)
        values[i] = (time_vr >= 0 && vr[i] == (unsigned)time_vr) ? s->core.time : real[vr[i]];
    return SHELL_OK;
}

int block_set_reals(Shell *s, const char *function, const unsigned vr[], size_t n,
                    const double values[], long time_vr) {
    size_t i;
    double *real;
    int setup;
    if (!shell_allowed(s, function, SETUP_PHASES | PHASE_RUNNING)) return SHELL_ERROR;
    setup = (s->core.phase & SETUP_PHASES) != 0;
    for (i = 0; i < n; i++) {
        if (time_vr >= 0 && vr[i] == (unsigned)time_vr)
            return shell_fail(s, function, "the independent variable time cannot be set");
        if (vr[i] >= BLOCK_N_REAL)
            return shell_fail(s, function, "no real variable has value reference %u", vr[i]);
        if (vr[i] >= BLOCK_VR_OUTPUT)
            return shell_fail(s, function, "%s is an output", BLOCK_REAL_NAMES[vr[i]]);
        if (vr[i] < BLOCK_VR_INPUT && !setup)
            return shell_fail(s, function, "parameter %s is fixed after initialization",
                              BLOCK_REAL_NAMES[vr[i]]);
    }
    real = block_reals(s->core.block);
    for (i = 0; i < n; i++) real[vr[i]] = values[i];
    s->core.dirty = 1;
    return SHELL_OK;
}

int block_get_integers(Shell *s, const char *function, const unsigned vr[], size_t n,
                       int values[], unsigned first) {
    size_t i;
    if (!shell_allowed(s, function, LIVE_BLOCK_PHASES)) return SHELL_ERROR;
    for (i = 0; i < n; i++) {
        if (vr[i] < first || vr[i] - first >= BLOCK_N_INTEGER)
            return shell_fail(s, function, "no integer variable has value reference %u",
                              vr[i]);
        values[i] = block_integers(s->core.block)[vr[i] - first];
    }
    return SHELL_OK;
}

int block_set_integers(Shell *s, const char *function, const unsigned vr[], size_t n,
                       const int values[], unsigned first) {
    size_t i;
    if (!shell_allowed(s, function, ALL_PHASES)) return SHELL_ERROR;
    if (!(s->core.phase & SETUP_PHASES))
        return shell_fail(s, function, "the integer parameters are fixed after initialization");
    for (i = 0; i < n; i++) {
        if (vr[i] < first || vr[i] - first >= BLOCK_N_INTEGER)
            return shell_fail(s, function, "no integer variable has value reference %u",
                              vr[i]);
    }
    for (i = 0; i < n; i++) block_integers(s->core.block)[vr[i] - first] = values[i];
    s->core.dirty = 1;
    return SHELL_OK;
}

/* ---------------------------------------------------------------- stepping */

int block_do_step(Shell *s, const char *function, double t, double h) {
    const char *problem;
    if (!shell_allowed(s, function, PHASE_RUNNING)) return SHELL_ERROR;
    if (evaluate(s, function)) return SHELL_ERROR;
    problem = block_advance(s->core.block, t, h);
    if (problem) return shell_fail(s, function, "%s (step %g)", problem, h);
    s->core.time = t + h;
    return SHELL_OK;
}
