/*
 * FMI 2.0 Co-Simulation interface of the communication channel (channel_core.h).
 *
 * The channel is discrete: doStep(t, n h) runs n base steps of the channel with the inputs
 * held, and the outputs are those at t + n h. The parameters (value references below
 * CH_VR_INPUT, and every Integer) are fixed: they are read when initialization ends.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "channel_config.h"
#include "channel_core.h"

enum { INSTANTIATED = 1, INITIALIZATION = 2, STEPPING = 4, TERMINATED = 8, FAILED = 16 };

typedef struct {
    ChannelCore *core;
    fmi2CallbackFunctions callbacks;
    char *name;
    int phase;
    double t0;
    fmi2Boolean logging_on;
} Instance;

static fmi2Status fail(Instance *inst, const char *function, const char *format, ...) {
    char message[400];
    va_list args;
    if (!inst) return fmi2Error;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    if (inst->callbacks.logger)
        inst->callbacks.logger(inst->callbacks.componentEnvironment, inst->name, fmi2Error,
                               "logStatusError", "%s: %s", function, message);
    return fmi2Error;
}

static int allowed(Instance *inst, const char *function, int phases) {
    if (!inst) return 0;
    if (inst->phase & phases) return 1;
    fail(inst, function, "not allowed in the current phase");
    return 0;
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
    if (!functions || !instanceName) return NULL;
    if (fmuType != fmi2CoSimulation || !fmuGUID || strcmp(fmuGUID, CH_GUID) != 0) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                              "logStatusError",
                              "fmi2Instantiate: only Co-Simulation, with GUID %s", CH_GUID);
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->core = ch_new();
    inst->name = (char *)malloc(strlen(instanceName) + 1);
    if (!inst->core || !inst->name) {
        ch_free(inst->core);
        free(inst->name);
        free(inst);
        return NULL;
    }
    strcpy(inst->name, instanceName);
    inst->callbacks = *functions;
    inst->logging_on = loggingOn;
    inst->phase = INSTANTIATED;
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst) return;
    ch_free(inst->core);
    free(inst->name);
    free(inst);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Instance *inst = (Instance *)c;
    (void)nCategories;
    (void)categories;
    if (!inst) return fmi2Error;
    inst->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = (Instance *)c;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (!allowed(inst, "fmi2SetupExperiment", INSTANTIATED)) return fmi2Error;
    inst->t0 = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2EnterInitializationMode", INSTANTIATED)) return fmi2Error;
    inst->phase = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    const char *problem;
    if (!allowed(inst, "fmi2ExitInitializationMode", INITIALIZATION)) return fmi2Error;
    problem = ch_start(inst->core, inst->t0);
    if (problem) {
        inst->phase = FAILED;
        return fail(inst, "fmi2ExitInitializationMode", "%s", problem);
    }
    inst->phase = STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2Terminate", STEPPING | FAILED)) return fmi2Error;
    inst->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    ChannelCore *fresh;
    if (!inst) return fmi2Error;
    fresh = ch_new();
    if (!fresh) return fail(inst, "fmi2Reset", "out of memory");
    ch_free(inst->core);
    inst->core = fresh;
    inst->t0 = 0.0;
    inst->phase = INSTANTIATED;
    return fmi2OK;
}

/* ---------------------------------------------------------------- variables */

static int parameter_phase(Instance *inst) { return inst->phase & (INSTANTIATED | INITIALIZATION); }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (!allowed(inst, "fmi2GetReal", INITIALIZATION | STEPPING | TERMINATED | FAILED))
        return fmi2Error;
    /* In initialization mode the outputs are those at the start time, from the parameters
     * set so far (an importer propagates them before the first step); a bad parameter is
     * reported by fmi2ExitInitializationMode. */
    if (inst->phase == INITIALIZATION) (void)ch_start(inst->core, inst->t0);
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (fmi2ValueReference)ch_n_real())
            return fail(inst, "fmi2GetReal", "no Real variable has value reference %u", vr[i]);
        value[i] = ch_real(inst->core)[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (!allowed(inst, "fmi2SetReal", INSTANTIATED | INITIALIZATION | STEPPING)) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (fmi2ValueReference)CH_VR_OUTPUT)
            return fail(inst, "fmi2SetReal", "value reference %u is not a parameter or input",
                        vr[i]);
        if (vr[i] < (fmi2ValueReference)CH_VR_INPUT && !parameter_phase(inst))
            return fail(inst, "fmi2SetReal", "parameter %u is fixed after initialization", vr[i]);
        ch_real(inst->core)[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (!allowed(inst, "fmi2GetInteger", INITIALIZATION | STEPPING | TERMINATED | FAILED))
        return fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (fmi2ValueReference)ch_n_integer())
            return fail(inst, "fmi2GetInteger", "no Integer has value reference %u", vr[i]);
        value[i] = ch_integer(inst->core)[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (!inst) return fmi2Error;
    if (!parameter_phase(inst))
        return fail(inst, "fmi2SetInteger", "the Integer parameters are fixed after initialization");
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (fmi2ValueReference)ch_n_integer())
            return fail(inst, "fmi2SetInteger", "no Integer has value reference %u", vr[i]);
        ch_integer(inst->core)[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    (void)value;
    return nvr ? fail((Instance *)c, "fmi2GetBoolean", "no Boolean variables (%u)", vr[0]) : fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    (void)value;
    return nvr ? fail((Instance *)c, "fmi2SetBoolean", "no Boolean variables (%u)", vr[0]) : fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)value;
    return nvr ? fail((Instance *)c, "fmi2GetString", "no String variables (%u)", vr[0]) : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)value;
    return nvr ? fail((Instance *)c, "fmi2SetString", "no String variables (%u)", vr[0]) : fmi2OK;
}

/* ---------------------------------------------------------------- not supported */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    return fail((Instance *)c, "fmi2GetFMUstate", "not supported");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    (void)state;
    return fail((Instance *)c, "fmi2SetFMUstate", "not supported");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    return fail((Instance *)c, "fmi2FreeFMUstate", "not supported");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state; (void)size;
    return fail((Instance *)c, "fmi2SerializedFMUstateSize", "not supported");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    (void)state; (void)bytes; (void)size;
    return fail((Instance *)c, "fmi2SerializeFMUstate", "not supported");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    (void)state; (void)bytes; (void)size;
    return fail((Instance *)c, "fmi2DeSerializeFMUstate", "not supported");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return fail((Instance *)c, "fmi2GetDirectionalDerivative", "not supported");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return fail((Instance *)c, "fmi2SetRealInputDerivatives", "not supported");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return fail((Instance *)c, "fmi2GetRealOutputDerivatives", "not supported");
}

/* ---------------------------------------------------------------- stepping */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = (Instance *)c;
    const char *problem;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(inst, "fmi2DoStep", STEPPING)) return fmi2Error;
    problem = ch_advance(inst->core, currentCommunicationPoint, communicationStepSize);
    if (problem) return fail(inst, "fmi2DoStep", "%s (step %g)", problem, communicationStepSize);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return fail((Instance *)c, "fmi2CancelStep", "doStep never returns fmi2Pending");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    return fail((Instance *)c, "fmi2GetStatus", "doStep never returns fmi2Pending");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    (void)s; (void)value;
    return fail((Instance *)c, "fmi2GetRealStatus", "doStep never returns fmi2Pending");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    return fail((Instance *)c, "fmi2GetIntegerStatus", "doStep never returns fmi2Pending");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s; (void)value;
    return fail((Instance *)c, "fmi2GetBooleanStatus", "doStep never returns fmi2Pending");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    return fail((Instance *)c, "fmi2GetStringStatus", "doStep never returns fmi2Pending");
}
