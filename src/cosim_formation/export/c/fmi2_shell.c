/*
 * Generic FMI 2.0 shell, Model Exchange and Co-Simulation in one binary, for an ODE model
 * x' = f(x, u, p), ya = g(x, u, p) whose code is generated per model (model_interface.h).
 *
 * Co-Simulation steps with the embedded adaptive Dormand-Prince 5(4) integrator
 * (dopri5.h); inputs are held constant over a communication step. Its relative and
 * absolute tolerance is the parameter "tolerance", or the tolerance given to
 * fmi2SetupExperiment when one is defined there.
 *
 * All values of an instance that define its future (variables, time, the integrator's next
 * step size, the phase) live in one plain struct, so that FMU states are copies of it and
 * serialisation is a byte copy with a header that checks the model and the size.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dopri5.h"
#include "fmi2Functions.h"
#include "model_defs.h"
#include "model_interface.h"

#define NYA_ALLOC (NYA > 0 ? NYA : 1)
#define NJ_ROWS (NX + NYA)
#define NJ_COLS (NX + NU)
#define MAX_STEPS_PER_DOSTEP 1000000L

typedef enum {
    PHASE_INSTANTIATED = 1,
    PHASE_INITIALIZATION = 2,
    PHASE_RUNNING = 4, /* CS: step complete; ME: event or continuous-time mode */
    PHASE_TERMINATED = 8,
    PHASE_ERROR = 16
} Phase;

/* Everything that defines the instance's future: an FMU state is a copy of this. */
typedef struct {
    double v[NV];       /* every real variable, indexed by value reference */
    double time;        /* current time, s */
    double h_next;      /* step size the integrator proposes next, s (0: not yet known) */
    int phase;          /* a Phase */
    int dirty;          /* derivatives and algebraic outputs need recomputing */
    int tolerance_from_experiment;
    double experiment_tolerance;
} InstanceState;

typedef struct {
    InstanceState s;
    fmi2CallbackFunctions callbacks;
    char *name;
    fmi2Type type;
    fmi2Boolean logging_on;
    double work[DOPRI5_WORK_SIZE(NX > 0 ? NX : 1)];
    double jac[NJ_ROWS * NJ_COLS];
    dopri5_counters counters;
} Instance;

/* Serialised state: this header, then the InstanceState bytes. */
typedef struct {
    char magic[8];
    char guid[40];
    size_t size;
} SerialHeader;

static const char SERIAL_MAGIC[8] = "CFSTATE";

/* ---------------------------------------------------------------- logging and checks */

static void log_message(Instance *inst, fmi2Status status, const char *category,
                        const char *format, ...) {
    char message[512];
    va_list args;
    if (!inst->callbacks.logger) return;
    if (status == fmi2OK && !inst->logging_on) return;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    inst->callbacks.logger(inst->callbacks.componentEnvironment, inst->name, status, category,
                           "%s", message);
}

static fmi2Status fail(Instance *inst, const char *function, const char *format, ...) {
    char message[400];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    log_message(inst, fmi2Error, "logStatusError", "%s: %s", function, message);
    return fmi2Error;
}

/* Is a call of this function allowed in the instance's phase? */
static int allowed(Instance *inst, const char *function, int phases) {
    if (!inst) return 0;
    if (inst->s.phase & phases) return 1;
    fail(inst, function, "not allowed in the current phase (%d)", inst->s.phase);
    return 0;
}

#define ALL_PHASES (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_RUNNING | \
                    PHASE_TERMINATED | PHASE_ERROR)
#define SETUP_PHASES (PHASE_INSTANTIATED | PHASE_INITIALIZATION)
#define LIVE_PHASES (PHASE_INITIALIZATION | PHASE_RUNNING | PHASE_TERMINATED)

/* ---------------------------------------------------------------- model evaluation */

static double *states(Instance *inst) { return inst->s.v + VR_X; }
static double *inputs(Instance *inst) { return inst->s.v + VR_U; }
static double *parameters(Instance *inst) { return inst->s.v + VR_P; }

static double tolerance(const Instance *inst) {
    return inst->s.tolerance_from_experiment ? inst->s.experiment_tolerance
                                             : inst->s.v[VR_TOL];
}

/* States whose start depends on parameters take it from the current parameters. */
static int apply_calculated_starts(Instance *inst) {
    double x_start[NX > 0 ? NX : 1];
    int i;
    if (model_start(parameters(inst), x_start) != 0) return -1;
    for (i = 0; i < NX; i++) {
        if (MODEL_STATE_START_CALCULATED[i]) inst->s.v[VR_X + i] = x_start[i];
    }
    inst->s.dirty = 1;
    return 0;
}

static int update(Instance *inst) {
    double ya[NYA_ALLOC];
    int i;
    if (!inst->s.dirty) return 0;
    if (model_derivatives(states(inst), inputs(inst), parameters(inst), inst->s.v + VR_DX))
        return -1;
    if (NYA > 0) {
        if (model_outputs(states(inst), inputs(inst), parameters(inst), ya)) return -1;
        for (i = 0; i < NYA; i++) inst->s.v[VR_YA + i] = ya[i];
    }
    inst->s.dirty = 0;
    return 0;
}

static int rhs(void *context, double t, const double *x, double *dx) {
    Instance *inst = (Instance *)context;
    (void)t;
    return model_derivatives(x, inputs(inst), parameters(inst), dx);
}

static const char *first_not_finite(Instance *inst, int first_vr, int count) {
    int i;
    for (i = 0; i < count; i++) {
        if (!isfinite(inst->s.v[first_vr + i])) return MODEL_VARIABLE_NAMES[first_vr + i];
    }
    return NULL;
}

/* ---------------------------------------------------------------- life cycle */

static void reset_state(Instance *inst) {
    memcpy(inst->s.v, MODEL_START_VALUES, sizeof inst->s.v);
    inst->s.time = 0.0;
    inst->s.h_next = 0.0;
    inst->s.phase = PHASE_INSTANTIATED;
    inst->s.tolerance_from_experiment = 0;
    inst->s.experiment_tolerance = 0.0;
    memset(&inst->counters, 0, sizeof inst->counters);
    apply_calculated_starts(inst);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    Instance *inst;
    (void)fmuResourceLocation;
    (void)visible;
    if (!instanceName || !fmuGUID) return NULL;
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    if (functions) inst->callbacks = *functions;
    inst->name = (char *)malloc(strlen(instanceName) + 1);
    if (!inst->name) {
        free(inst);
        return NULL;
    }
    strcpy(inst->name, instanceName);
    inst->type = fmuType;
    inst->logging_on = loggingOn;
    if (strcmp(fmuGUID, MODEL_GUID) != 0) {
        fail(inst, "fmi2Instantiate", "GUID %s does not match this FMU's %s", fmuGUID,
             MODEL_GUID);
        free(inst->name);
        free(inst);
        return NULL;
    }
    reset_state(inst);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst) return;
    free(inst->name);
    free(inst);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Instance *inst = (Instance *)c;
    (void)nCategories;
    (void)categories;
    if (!allowed(inst, "fmi2SetDebugLogging", ALL_PHASES)) return fmi2Error;
    inst->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance_, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = (Instance *)c;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!allowed(inst, "fmi2SetupExperiment", PHASE_INSTANTIATED)) return fmi2Error;
    if (toleranceDefined && !(tolerance_ > 0.0))
        return fail(inst, "fmi2SetupExperiment", "tolerance must be > 0, got %g", tolerance_);
    inst->s.tolerance_from_experiment = toleranceDefined ? 1 : 0;
    inst->s.experiment_tolerance = tolerance_;
    inst->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2EnterInitializationMode", PHASE_INSTANTIATED)) return fmi2Error;
    if (apply_calculated_starts(inst))
        return fail(inst, "fmi2EnterInitializationMode", "start values failed");
    inst->s.phase = PHASE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    const char *bad;
    if (!allowed(inst, "fmi2ExitInitializationMode", PHASE_INITIALIZATION)) return fmi2Error;
    if (!(tolerance(inst) > 0.0))
        return fail(inst, "fmi2ExitInitializationMode", "tolerance must be > 0, got %g",
                    tolerance(inst));
    if (update(inst)) return fail(inst, "fmi2ExitInitializationMode", "model evaluation failed");
    if ((bad = first_not_finite(inst, 0, NV)))
        return fail(inst, "fmi2ExitInitializationMode", "%s is not finite", bad);
    inst->s.phase = PHASE_RUNNING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2Terminate", PHASE_RUNNING | PHASE_ERROR)) return fmi2Error;
    inst->s.phase = PHASE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2Reset", ALL_PHASES)) return fmi2Error;
    reset_state(inst);
    return fmi2OK;
}

/* ---------------------------------------------------------------- get and set */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (!allowed(inst, "fmi2GetReal", ALL_PHASES)) return fmi2Error;
    if (inst->s.phase & (PHASE_INSTANTIATED | PHASE_INITIALIZATION)) {
        if (apply_calculated_starts(inst)) return fail(inst, "fmi2GetReal", "start failed");
    }
    if (update(inst)) return fail(inst, "fmi2GetReal", "model evaluation failed");
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= NV) return fail(inst, "fmi2GetReal", "unknown value reference %u", vr[i]);
        value[i] = inst->s.v[vr[i]];
    }
    return fmi2OK;
}

/* May the variable with value reference vr be set now? */
static int settable(Instance *inst, fmi2ValueReference vr) {
    int setup = (inst->s.phase & SETUP_PHASES) != 0;
    if (vr >= VR_U && vr < VR_U + NU) return 1;
    if (vr >= VR_P && vr <= VR_TOL) return setup;
    if (vr < VR_X + NX) return setup && !MODEL_STATE_START_CALCULATED[vr - VR_X];
    return 0;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    int parameter_changed = 0;
    if (!allowed(inst, "fmi2SetReal", SETUP_PHASES | PHASE_RUNNING)) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= NV) return fail(inst, "fmi2SetReal", "unknown value reference %u", vr[i]);
        if (!settable(inst, vr[i]))
            return fail(inst, "fmi2SetReal", "variable %s cannot be set in this phase",
                        MODEL_VARIABLE_NAMES[vr[i]]);
    }
    for (i = 0; i < nvr; i++) {
        inst->s.v[vr[i]] = value[i];
        if (vr[i] >= VR_P && vr[i] < VR_P + NP) parameter_changed = 1;
    }
    if (parameter_changed) apply_calculated_starts(inst);
    inst->s.dirty = 1;
    return fmi2OK;
}

#define NO_VARIABLES_OF_TYPE(NAME, TYPE, CONST)                                            \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,            \
                    CONST TYPE value[]) {                                                  \
        Instance *inst = (Instance *)c;                                                    \
        (void)vr;                                                                          \
        (void)value;                                                                       \
        if (!allowed(inst, #NAME, ALL_PHASES)) return fmi2Error;                           \
        if (nvr > 0) return fail(inst, #NAME, "this FMU has no variables of this type");   \
        return fmi2OK;                                                                     \
    }

NO_VARIABLES_OF_TYPE(fmi2GetInteger, fmi2Integer, )
NO_VARIABLES_OF_TYPE(fmi2GetBoolean, fmi2Boolean, )
NO_VARIABLES_OF_TYPE(fmi2GetString, fmi2String, )
NO_VARIABLES_OF_TYPE(fmi2SetInteger, fmi2Integer, const)
NO_VARIABLES_OF_TYPE(fmi2SetBoolean, fmi2Boolean, const)
NO_VARIABLES_OF_TYPE(fmi2SetString, fmi2String, const)

/* ---------------------------------------------------------------- FMU state */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Instance *inst = (Instance *)c;
    InstanceState *copy;
    if (!allowed(inst, "fmi2GetFMUstate", ALL_PHASES)) return fmi2Error;
    copy = *state ? (InstanceState *)*state : (InstanceState *)malloc(sizeof(InstanceState));
    if (!copy) return fail(inst, "fmi2GetFMUstate", "out of memory");
    *copy = inst->s;
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2SetFMUstate", ALL_PHASES)) return fmi2Error;
    if (!state) return fail(inst, "fmi2SetFMUstate", "the FMU state is NULL");
    inst->s = *(InstanceState *)state;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)c;
    if (state && *state) {
        free(*state);
        *state = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)c;
    (void)state;
    *size = sizeof(SerialHeader) + sizeof(InstanceState);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    Instance *inst = (Instance *)c;
    SerialHeader header;
    if (!allowed(inst, "fmi2SerializeFMUstate", ALL_PHASES)) return fmi2Error;
    if (!state) return fail(inst, "fmi2SerializeFMUstate", "the FMU state is NULL");
    if (size < sizeof header + sizeof(InstanceState))
        return fail(inst, "fmi2SerializeFMUstate", "buffer of %zu bytes is too small", size);
    memset(&header, 0, sizeof header);
    memcpy(header.magic, SERIAL_MAGIC, sizeof header.magic);
    strncpy(header.guid, MODEL_GUID, sizeof header.guid - 1);
    header.size = sizeof(InstanceState);
    memcpy(bytes, &header, sizeof header);
    memcpy(bytes + sizeof header, state, sizeof(InstanceState));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    Instance *inst = (Instance *)c;
    SerialHeader header;
    InstanceState *copy;
    if (!allowed(inst, "fmi2DeSerializeFMUstate", ALL_PHASES)) return fmi2Error;
    if (size != sizeof header + sizeof(InstanceState))
        return fail(inst, "fmi2DeSerializeFMUstate", "expected %zu bytes, got %zu",
                    sizeof header + sizeof(InstanceState), size);
    memcpy(&header, bytes, sizeof header);
    if (memcmp(header.magic, SERIAL_MAGIC, sizeof header.magic) != 0 ||
        strncmp(header.guid, MODEL_GUID, sizeof header.guid) != 0 ||
        header.size != sizeof(InstanceState))
        return fail(inst, "fmi2DeSerializeFMUstate", "the bytes are not a state of this FMU");
    copy = *state ? (InstanceState *)*state : (InstanceState *)malloc(sizeof(InstanceState));
    if (!copy) return fail(inst, "fmi2DeSerializeFMUstate", "out of memory");
    memcpy(copy, bytes + sizeof header, sizeof(InstanceState));
    *state = copy;
    return fmi2OK;
}

/* ---------------------------------------------------------------- directional derivatives */

/* Row of d[dx; ya]/d[x; u] for an unknown, -1 for a state (identity), -2 if not an unknown. */
static int jacobian_row(fmi2ValueReference vr) {
    if (vr >= VR_DX && vr < VR_DX + NX) return (int)(vr - VR_DX);
    if (NYA > 0 && vr >= VR_YA && vr < VR_YA + NYA) return NX + (int)(vr - VR_YA);
    if (vr < VR_X + NX) return -1;
    return -2;
}

static int jacobian_column(fmi2ValueReference vr) {
    if (vr < VR_X + NX) return (int)(vr - VR_X);
    if (vr >= VR_U && vr < VR_U + NU) return NX + (int)(vr - VR_U);
    return -1;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    Instance *inst = (Instance *)c;
    size_t i, j;
    if (!allowed(inst, "fmi2GetDirectionalDerivative", LIVE_PHASES)) return fmi2Error;
    for (j = 0; j < nKnown; j++) {
        if (jacobian_column(vKnown[j]) < 0)
            return fail(inst, "fmi2GetDirectionalDerivative",
                        "value reference %u is not a state or an input", vKnown[j]);
    }
    if (model_jacobian(states(inst), inputs(inst), parameters(inst), inst->jac))
        return fail(inst, "fmi2GetDirectionalDerivative", "Jacobian evaluation failed");
    for (i = 0; i < nUnknown; i++) {
        int row = jacobian_row(vUnknown[i]);
        double sum = 0.0;
        if (row == -2)
            return fail(inst, "fmi2GetDirectionalDerivative",
                        "value reference %u is not a derivative or an output", vUnknown[i]);
        for (j = 0; j < nKnown; j++) {
            if (row == -1)
                sum += vKnown[j] == vUnknown[i] ? dvKnown[j] : 0.0;
            else
                sum += inst->jac[jacobian_column(vKnown[j]) * NJ_ROWS + row] * dvKnown[j];
        }
        dvUnknown[i] = sum;
    }
    return fmi2OK;
}

/* ---------------------------------------------------------------- Co-Simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0) return fmi2OK;
    return fail((Instance *)c, "fmi2SetRealInputDerivatives",
                "input derivatives are not supported (canInterpolateInputs=false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0) return fmi2OK;
    return fail((Instance *)c, "fmi2GetRealOutputDerivatives",
                "output derivatives are not supported (maxOutputDerivativeOrder=0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = (Instance *)c;
    dopri5_options options;
    double t_end, t_reached, h;
    const char *bad;
    int status;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(inst, "fmi2DoStep", PHASE_RUNNING)) return fmi2Error;
    if (fabs(currentCommunicationPoint - inst->s.time) >
        1e-9 * fmax(1.0, fabs(inst->s.time)))
        return fail(inst, "fmi2DoStep", "step from t=%.17g but the FMU is at t=%.17g",
                    currentCommunicationPoint, inst->s.time);
    if (!(communicationStepSize >= 0.0))
        return fail(inst, "fmi2DoStep", "step size must be >= 0, got %g", communicationStepSize);
    if ((bad = first_not_finite(inst, VR_U, NU))) {
        inst->s.phase = PHASE_ERROR;
        return fail(inst, "fmi2DoStep", "input %s is not finite at t=%.17g", bad,
                    currentCommunicationPoint);
    }
    options.rtol = tolerance(inst);
    options.atol = tolerance(inst);
    options.max_steps = MAX_STEPS_PER_DOSTEP;
    t_end = currentCommunicationPoint + communicationStepSize;
    h = inst->s.h_next;
    status = dopri5_integrate(rhs, inst, NX, states(inst), currentCommunicationPoint, t_end, &h,
                              &options, inst->work, &inst->counters, &t_reached);
    inst->s.dirty = 1;
    if (status != DOPRI5_OK) {
        static const char *const reasons[] = {"", "the model evaluation failed",
                                              "the state became NaN or infinite",
                                              "the step size fell below round-off",
                                              "too many integration steps"};
        inst->s.time = t_reached;
        inst->s.phase = PHASE_ERROR;
        return fail(inst, "fmi2DoStep", "integration from t=%.17g failed at t=%.17g: %s",
                    currentCommunicationPoint, t_reached, reasons[status]);
    }
    inst->s.h_next = h;
    inst->s.time = t_end;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return fail((Instance *)c, "fmi2CancelStep", "doStep is never asynchronous here");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)c;
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *inst = (Instance *)c;
    if (!inst || s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = inst->s.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)c;
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (!c || s != fmi2Terminated) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)c;
    (void)s;
    (void)value;
    return fmi2Discard;
}

/* ---------------------------------------------------------------- Model Exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    return allowed((Instance *)c, "fmi2EnterEventMode", PHASE_RUNNING) ? fmi2OK : fmi2Error;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    if (!allowed((Instance *)c, "fmi2NewDiscreteStates", PHASE_RUNNING)) return fmi2Error;
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    return allowed((Instance *)c, "fmi2EnterContinuousTimeMode", PHASE_RUNNING) ? fmi2OK
                                                                                 : fmi2Error;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed((Instance *)c, "fmi2CompletedIntegratorStep", PHASE_RUNNING)) return fmi2Error;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2SetTime", SETUP_PHASES | PHASE_RUNNING)) return fmi2Error;
    inst->s.time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2SetContinuousStates", PHASE_RUNNING)) return fmi2Error;
    if (nx != NX) return fail(inst, "fmi2SetContinuousStates", "expected %d states, got %zu",
                              NX, nx);
    memcpy(states(inst), x, NX * sizeof(double));
    inst->s.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2GetDerivatives", LIVE_PHASES)) return fmi2Error;
    if (nx != NX) return fail(inst, "fmi2GetDerivatives", "expected %d states, got %zu", NX, nx);
    if (update(inst)) return fail(inst, "fmi2GetDerivatives", "model evaluation failed");
    memcpy(derivatives, inst->s.v + VR_DX, NX * sizeof(double));
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    Instance *inst = (Instance *)c;
    (void)eventIndicators;
    if (!allowed(inst, "fmi2GetEventIndicators", LIVE_PHASES)) return fmi2Error;
    if (ni != 0) return fail(inst, "fmi2GetEventIndicators", "this FMU has no event indicators");
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2GetContinuousStates", LIVE_PHASES)) return fmi2Error;
    if (nx != NX) return fail(inst, "fmi2GetContinuousStates", "expected %d states, got %zu",
                              NX, nx);
    memcpy(x, states(inst), NX * sizeof(double));
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2GetNominalsOfContinuousStates", ALL_PHASES)) return fmi2Error;
    if (nx != NX) return fail(inst, "fmi2GetNominalsOfContinuousStates",
                              "expected %d states, got %zu", NX, nx);
    memcpy(x_nominal, MODEL_STATE_NOMINALS, NX * sizeof(double));
    return fmi2OK;
}
