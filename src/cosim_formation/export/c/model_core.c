/* The FMI-version-independent part of an FMU instance; see model_core.h. */
#include "model_core.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_interface.h"

#define MAX_STEPS_PER_DOSTEP 1000000L

/* Serialised state: this header, then the CoreState bytes. */
typedef struct {
    char magic[8];
    char guid[40];
    size_t size;
} SerialHeader;

static const char SERIAL_MAGIC[8] = "CFSTATE";

static double *states(ModelCore *c) { return c->s.v + VR_X; }
static double *inputs(ModelCore *c) { return c->s.v + VR_U; }
static double *parameters(ModelCore *c) { return c->s.v + VR_P; }

void core_reset(ModelCore *c) {
    memcpy(c->s.v, MODEL_START_VALUES, sizeof c->s.v);
    c->s.time = 0.0;
    c->s.h_next = 0.0;
    c->s.phase = PHASE_INSTANTIATED;
    c->s.tolerance_from_experiment = 0;
    c->s.experiment_tolerance = 0.0;
    memset(&c->counters, 0, sizeof c->counters);
    core_apply_calculated_starts(c);
}

int core_apply_calculated_starts(ModelCore *c) {
    double x_start[NX > 0 ? NX : 1];
    int i;
    if (model_start(parameters(c), x_start) != 0) return -1;
    for (i = 0; i < NX; i++) {
        if (MODEL_STATE_START_CALCULATED[i]) c->s.v[VR_X + i] = x_start[i];
    }
    c->s.dirty = 1;
    return 0;
}

int core_update(ModelCore *c) {
    double ya[NYA_ALLOC];
    int i;
    if (!c->s.dirty) return 0;
    if (model_derivatives(states(c), inputs(c), parameters(c), c->s.v + VR_DX)) return -1;
    if (NYA > 0) {
        if (model_outputs(states(c), inputs(c), parameters(c), ya)) return -1;
        for (i = 0; i < NYA; i++) c->s.v[VR_YA + i] = ya[i];
    }
    c->s.dirty = 0;
    return 0;
}

double core_tolerance(const ModelCore *c) {
    return c->s.tolerance_from_experiment ? c->s.experiment_tolerance : c->s.v[VR_TOL];
}

const char *core_first_not_finite(const ModelCore *c, int first_vr, int count) {
    int i;
    for (i = 0; i < count; i++) {
        if (!isfinite(c->s.v[first_vr + i])) return MODEL_VARIABLE_NAMES[first_vr + i];
    }
    return NULL;
}

/* Inputs any time; parameters and exact state starts before initialisation ends. */
static int settable(const ModelCore *c, unsigned vr) {
    int setup = (c->s.phase & SETUP_PHASES) != 0;
    if (vr >= VR_U && vr < VR_U + NU) return 1;
    if (vr >= VR_P && vr <= VR_TOL) return setup;
    if (vr < VR_X + NX) return setup && !MODEL_STATE_START_CALCULATED[vr - VR_X];
    return 0;
}

long core_set_reals(ModelCore *c, const unsigned vr[], size_t n, const double values[],
                    int *unknown) {
    size_t i;
    int parameter_changed = 0;
    for (i = 0; i < n; i++) {
        *unknown = vr[i] >= NV;
        if (*unknown || !settable(c, vr[i])) return (long)i;
    }
    for (i = 0; i < n; i++) {
        c->s.v[vr[i]] = values[i];
        if (vr[i] >= VR_P && vr[i] < VR_P + NP) parameter_changed = 1;
    }
    if (parameter_changed) core_apply_calculated_starts(c);
    c->s.dirty = 1;
    return -1;
}

int core_jacobian_row(unsigned vr) {
    if (vr >= VR_DX && vr < VR_DX + NX) return (int)(vr - VR_DX);
    if (NYA > 0 && vr >= VR_YA && vr < VR_YA + NYA) return NX + (int)(vr - VR_YA);
    if (vr < VR_X + NX) return -1;
    return -2;
}

int core_jacobian_column(unsigned vr) {
    if (vr < VR_X + NX) return (int)(vr - VR_X);
    if (vr >= VR_U && vr < VR_U + NU) return NX + (int)(vr - VR_U);
    return -1;
}

int core_evaluate_jacobian(ModelCore *c) {
    return model_jacobian(states(c), inputs(c), parameters(c), c->jac);
}

double core_partial(const ModelCore *c, unsigned unknown, unsigned known) {
    int row = core_jacobian_row(unknown);
    if (row == -1) return unknown == known ? 1.0 : 0.0;
    return c->jac[core_jacobian_column(known) * NJ_ROWS + row];
}

static int rhs(void *context, double t, const double *x, double *dx) {
    ModelCore *c = (ModelCore *)context;
    (void)t;
    return model_derivatives(x, inputs(c), parameters(c), dx);
}

int core_do_step(ModelCore *c, double t, double h, char *message, size_t size) {
    static const char *const reasons[] = {"", "the model evaluation failed",
                                          "the state became NaN or infinite",
                                          "the step size fell below round-off",
                                          "too many integration steps"};
    dopri5_options options;
    double t_reached, h_next = c->s.h_next;
    const char *bad;
    int status;
    if (fabs(t - c->s.time) > 1e-9 * fmax(1.0, fabs(c->s.time))) {
        snprintf(message, size, "step from t=%.17g but the FMU is at t=%.17g", t, c->s.time);
        return -1;
    }
    if (!(h >= 0.0)) {
        snprintf(message, size, "step size must be >= 0, got %g", h);
        return -1;
    }
    if ((bad = core_first_not_finite(c, VR_U, NU))) {
        c->s.phase = PHASE_ERROR;
        snprintf(message, size, "input %s is not finite at t=%.17g", bad, t);
        return -1;
    }
    options.rtol = core_tolerance(c);
    options.atol = core_tolerance(c);
    options.max_steps = MAX_STEPS_PER_DOSTEP;
    status = dopri5_integrate(rhs, c, NX, states(c), t, t + h, &h_next, &options, c->work,
                              &c->counters, &t_reached);
    c->s.dirty = 1;
    if (status != DOPRI5_OK) {
        c->s.time = t_reached;
        c->s.phase = PHASE_ERROR;
        snprintf(message, size, "integration from t=%.17g failed at t=%.17g: %s", t,
                 t_reached, reasons[status]);
        return -1;
    }
    c->s.h_next = h_next;
    c->s.time = t + h;
    return 0;
}

CoreState *core_save(const ModelCore *c, void *existing) {
    CoreState *copy = existing ? (CoreState *)existing : (CoreState *)malloc(sizeof(CoreState));
    if (copy) *copy = c->s;
    return copy;
}

void core_restore(ModelCore *c, const void *state) { c->s = *(const CoreState *)state; }

size_t core_serialized_size(void) { return sizeof(SerialHeader) + sizeof(CoreState); }

void core_serialize(const void *state, unsigned char *bytes) {
    SerialHeader header;
    memset(&header, 0, sizeof header);
    memcpy(header.magic, SERIAL_MAGIC, sizeof header.magic);
    strncpy(header.guid, MODEL_GUID, sizeof header.guid - 1);
    header.size = sizeof(CoreState);
    memcpy(bytes, &header, sizeof header);
    memcpy(bytes + sizeof header, state, sizeof(CoreState));
}

int core_deserialize(const unsigned char *bytes, size_t size, void *existing, CoreState **out) {
    SerialHeader header;
    CoreState *copy;
    if (size != core_serialized_size()) return -1;
    memcpy(&header, bytes, sizeof header);
    if (memcmp(header.magic, SERIAL_MAGIC, sizeof header.magic) != 0 ||
        strncmp(header.guid, MODEL_GUID, sizeof header.guid) != 0 ||
        header.size != sizeof(CoreState))
        return -1;
    copy = existing ? (CoreState *)existing : (CoreState *)malloc(sizeof(CoreState));
    if (!copy) return -2;
    memcpy(copy, bytes + sizeof header, sizeof(CoreState));
    *out = copy;
    return 0;
}
