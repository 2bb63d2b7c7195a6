/*
 * Generic FMI 2.0 shell, Model Exchange and Co-Simulation in one binary, for an ODE model
 * x' = f(x, u, p), ya = g(x, u, p) whose code is generated per model (model_interface.h).
 *
 * Co-Simulation steps with the embedded adaptive Dormand-Prince 5(4) integrator
 * (dopri5.h); inputs are held constant over a communication step. Its relative and
 * absolute tolerance is the parameter "tolerance", or the tolerance given to
 * fmi2SetupExperiment when one is defined there.
 *
 * What does not depend on the FMI version (variables, evaluation, the step, FMU states) is
 * in model_core.c, shared with the FMI 3.0 shell.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model_core.h"

typedef struct {
    ModelCore core;
    fmi2CallbackFunctions callbacks;
    char *name;
    fmi2Type type;
    fmi2Boolean logging_on;
} Instance;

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
    if (!inst) return fmi2Error;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    log_message(inst, fmi2Error, "logStatusError", "%s: %s", function, message);
    return fmi2Error;
}

/* Is a call of this function allowed in the instance's phase? */
static int allowed(Instance *inst, const char *function, int phases) {
    if (!inst) return 0;
    if (inst->core.s.phase & phases) return 1;
    fail(inst, function, "not allowed in the current phase (%d)", inst->core.s.phase);
    return 0;
}

/* ---------------------------------------------------------------- life cycle */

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
    core_reset(&inst->core);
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
    inst->core.s.tolerance_from_experiment = toleranceDefined ? 1 : 0;
    inst->core.s.experiment_tolerance = tolerance_;
    inst->core.s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2EnterInitializationMode", PHASE_INSTANTIATED)) return fmi2Error;
    if (core_apply_calculated_starts(&inst->core))
        return fail(inst, "fmi2EnterInitializationMode", "start values failed");
    inst->core.s.phase = PHASE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    const char *bad;
    if (!allowed(inst, "fmi2ExitInitializationMode", PHASE_INITIALIZATION)) return fmi2Error;
    if (!(core_tolerance(&inst->core) > 0.0))
        return fail(inst, "fmi2ExitInitializationMode", "tolerance must be > 0, got %g",
                    core_tolerance(&inst->core));
    if (core_update(&inst->core))
        return fail(inst, "fmi2ExitInitializationMode", "model evaluation failed");
    if ((bad = core_first_not_finite(&inst->core, 0, NV)))
        return fail(inst, "fmi2ExitInitializationMode", "%s is not finite", bad);
    inst->core.s.phase = PHASE_RUNNING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2Terminate", PHASE_RUNNING | PHASE_ERROR)) return fmi2Error;
    inst->core.s.phase = PHASE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2Reset", ALL_PHASES)) return fmi2Error;
    core_reset(&inst->core);
    return fmi2OK;
}

/* ---------------------------------------------------------------- get and set */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (!allowed(inst, "fmi2GetReal", ALL_PHASES)) return fmi2Error;
    if (inst->core.s.phase & SETUP_PHASES) {
        if (core_apply_calculated_starts(&inst->core))
            return fail(inst, "fmi2GetReal", "start failed");
    }
    if (core_update(&inst->core)) return fail(inst, "fmi2GetReal", "model evaluation failed");
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= NV) return fail(inst, "fmi2GetReal", "unknown value reference %u", vr[i]);
        value[i] = inst->core.s.v[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    long bad;
    int unknown;
    if (!allowed(inst, "fmi2SetReal", SETUP_PHASES | PHASE_RUNNING)) return fmi2Error;
    bad = core_set_reals(&inst->core, vr, nvr, value, &unknown);
    if (bad >= 0 && unknown)
        return fail(inst, "fmi2SetReal", "unknown value reference %u", vr[bad]);
    if (bad >= 0)
        return fail(inst, "fmi2SetReal", "variable %s cannot be set in this phase",
                    MODEL_VARIABLE_NAMES[vr[bad]]);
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
    CoreState *copy;
    if (!allowed(inst, "fmi2GetFMUstate", ALL_PHASES)) return fmi2Error;
    if (!(copy = core_save(&inst->core, *state)))
        return fail(inst, "fmi2GetFMUstate", "out of memory");
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2SetFMUstate", ALL_PHASES)) return fmi2Error;
    if (!state) return fail(inst, "fmi2SetFMUstate", "the FMU state is NULL");
    core_restore(&inst->core, state);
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
    *size = core_serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2SerializeFMUstate", ALL_PHASES)) return fmi2Error;
    if (!state) return fail(inst, "fmi2SerializeFMUstate", "the FMU state is NULL");
    if (size < core_serialized_size())
        return fail(inst, "fmi2SerializeFMUstate", "buffer of %zu bytes is too small", size);
    core_serialize(state, (unsigned char *)bytes);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    Instance *inst = (Instance *)c;
    CoreState *copy;
    int status;
    if (!allowed(inst, "fmi2DeSerializeFMUstate", ALL_PHASES)) return fmi2Error;
    status = core_deserialize((const unsigned char *)bytes, size, *state, &copy);
    if (status == -2) return fail(inst, "fmi2DeSerializeFMUstate", "out of memory");
    if (status != 0)
        return fail(inst, "fmi2DeSerializeFMUstate",
                    "the %zu bytes are not a state of this FMU (expected %zu)", size,
                    core_serialized_size());
    *state = copy;
    return fmi2OK;
}

/* ---------------------------------------------------------------- directional derivatives */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    Instance *inst = (Instance *)c;
    size_t i, j;
    if (!allowed(inst, "fmi2GetDirectionalDerivative", LIVE_PHASES)) return fmi2Error;
    for (j = 0; j < nKnown; j++) {
        if (core_jacobian_column(vKnown[j]) < 0)
            return fail(inst, "fmi2GetDirectionalDerivative",
                        "value reference %u is not a state or an input", vKnown[j]);
    }
    for (i = 0; i < nUnknown; i++) {
        if (core_jacobian_row(vUnknown[i]) == -2)
            return fail(inst, "fmi2GetDirectionalDerivative",
                        "value reference %u is not a derivative or an output", vUnknown[i]);
    }
    if (core_evaluate_jacobian(&inst->core))
        return fail(inst, "fmi2GetDirectionalDerivative", "Jacobian evaluation failed");
    for (i = 0; i < nUnknown; i++) {
        double sum = 0.0;
        for (j = 0; j < nKnown; j++)
            sum += core_partial(&inst->core, vUnknown[i], vKnown[j]) * dvKnown[j];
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
    char message[320];
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(inst, "fmi2DoStep", PHASE_RUNNING)) return fmi2Error;
    if (core_do_step(&inst->core, currentCommunicationPoint, communicationStepSize, message,
                     sizeof message))
        return fail(inst, "fmi2DoStep", "%s", message);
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
    *value = inst->core.s.time;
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
    inst->core.s.time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2SetContinuousStates", PHASE_RUNNING)) return fmi2Error;
    if (nx != NX) return fail(inst, "fmi2SetContinuousStates", "expected %d states, got %zu",
                              NX, nx);
    memcpy(inst->core.s.v + VR_X, x, NX * sizeof(double));
    inst->core.s.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2GetDerivatives", LIVE_PHASES)) return fmi2Error;
    if (nx != NX) return fail(inst, "fmi2GetDerivatives", "expected %d states, got %zu", NX, nx);
    if (core_update(&inst->core))
        return fail(inst, "fmi2GetDerivatives", "model evaluation failed");
    memcpy(derivatives, inst->core.s.v + VR_DX, NX * sizeof(double));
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
    memcpy(x, inst->core.s.v + VR_X, NX * sizeof(double));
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
