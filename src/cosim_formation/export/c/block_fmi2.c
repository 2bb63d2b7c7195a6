/*
 * FMI 2.0 Co-Simulation interface of a discrete block (block_core.h): the channel, the
 * motor mixer, the prediction block. A thin shell: the life cycle, variables and step
 * are in block_shell.c, the logging and checks in shell_common.c; here the FMI 2.0 types
 * and signatures. The parameters are read when initialization ends.
 */
#include <stdlib.h>

#include "fmi2Functions.h"
#include "block_shell.h"

typedef struct {
    Shell shell; /* first: an Instance * is a Shell * */
    fmi2CallbackFunctions callbacks;
} Instance;

#define SHELL(c) ((Shell *)(c))
#define FAIL(c, ...) ((fmi2Status)shell_fail(SHELL(c), __VA_ARGS__))
#define STATUS(call) ((fmi2Status)(call))

static void emit(Shell *s, int status, const char *category, const char *message) {
    Instance *inst = (Instance *)s;
    if (!inst->callbacks.logger) return;
    inst->callbacks.logger(inst->callbacks.componentEnvironment, s->name, (fmi2Status)status,
                           category, "%s", message);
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
    if (!instanceName || !fmuGUID || !functions) return NULL;
    if (fmuType != fmi2CoSimulation) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                              "logStatusError", "fmi2Instantiate: only Co-Simulation");
        return NULL;
    }
    inst = (Instance *)shell_alloc(sizeof(Instance), instanceName);
    if (!inst) return NULL;
    inst->callbacks = *functions;
    inst->shell.logging_on = loggingOn;
    inst->shell.emit = emit;
    return shell_check_token(SHELL(inst), "fmi2Instantiate", "GUID", fmuGUID);
}

void fmi2FreeInstance(fmi2Component c) { shell_free(SHELL(c)); }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    if (!c) return fmi2Error;
    SHELL(c)->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    return STATUS(block_setup(SHELL(c), "fmi2SetupExperiment", startTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return STATUS(block_enter_initialization(SHELL(c), "fmi2EnterInitializationMode"));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return STATUS(block_exit_initialization(SHELL(c), "fmi2ExitInitializationMode"));
}

fmi2Status fmi2Terminate(fmi2Component c) {
    return STATUS(block_terminate(SHELL(c), "fmi2Terminate"));
}

fmi2Status fmi2Reset(fmi2Component c) { return STATUS(block_reset(SHELL(c), "fmi2Reset")); }

/* ---------------------------------------------------------------- variables */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    return STATUS(block_get_reals(SHELL(c), "fmi2GetReal", vr, nvr, value, -1));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    return STATUS(block_set_reals(SHELL(c), "fmi2SetReal", vr, nvr, value, -1));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    return STATUS(block_get_integers(SHELL(c), "fmi2GetInteger", vr, nvr, value, 0));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    return STATUS(block_set_integers(SHELL(c), "fmi2SetInteger", vr, nvr, value, 0));
}

#define NO_VARIABLES_OF_TYPE(NAME, TYPE, CONST)                                            \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,            \
                    CONST TYPE value[]) {                                                  \
        (void)value;                                                                       \
        if (!c) return fmi2Error;                                                          \
        if (nvr > 0) return FAIL(c, #NAME, "no variables of this type (%u)", vr[0]);       \
        return fmi2OK;                                                                     \
    }

NO_VARIABLES_OF_TYPE(fmi2GetBoolean, fmi2Boolean, )
NO_VARIABLES_OF_TYPE(fmi2GetString, fmi2String, )
NO_VARIABLES_OF_TYPE(fmi2SetBoolean, fmi2Boolean, const)
NO_VARIABLES_OF_TYPE(fmi2SetString, fmi2String, const)

/* ---------------------------------------------------------------- not supported */

#define NOT_SUPPORTED(NAME, ...)                                                           \
    fmi2Status NAME(fmi2Component c, __VA_ARGS__) {                                        \
        return FAIL(c, #NAME, "not supported");                                            \
    }

NOT_SUPPORTED(fmi2GetFMUstate, fmi2FMUstate *state)
NOT_SUPPORTED(fmi2SetFMUstate, fmi2FMUstate state)
NOT_SUPPORTED(fmi2FreeFMUstate, fmi2FMUstate *state)
NOT_SUPPORTED(fmi2SerializedFMUstateSize, fmi2FMUstate state, size_t *size)
NOT_SUPPORTED(fmi2SerializeFMUstate, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
NOT_SUPPORTED(fmi2DeSerializeFMUstate, const fmi2Byte bytes[], size_t size,
              fmi2FMUstate *state)
NOT_SUPPORTED(fmi2GetDirectionalDerivative, const fmi2ValueReference vUnknown[],
              size_t nUnknown, const fmi2ValueReference vKnown[], size_t nKnown,
              const fmi2Real dvKnown[], fmi2Real dvUnknown[])
NOT_SUPPORTED(fmi2SetRealInputDerivatives, const fmi2ValueReference vr[], size_t nvr,
              const fmi2Integer order[], const fmi2Real value[])
NOT_SUPPORTED(fmi2GetRealOutputDerivatives, const fmi2ValueReference vr[], size_t nvr,
              const fmi2Integer order[], fmi2Real value[])

/* ---------------------------------------------------------------- stepping */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    return STATUS(block_do_step(SHELL(c), "fmi2DoStep", currentCommunicationPoint,
                                communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return FAIL(c, "fmi2CancelStep", "doStep never returns fmi2Pending");
}

#define NO_STATUS(NAME, TYPE)                                                              \
    fmi2Status NAME(fmi2Component c, const fmi2StatusKind s, TYPE *value) {                \
        (void)s;                                                                           \
        (void)value;                                                                       \
        return FAIL(c, #NAME, "doStep never returns fmi2Pending");                         \
    }

NO_STATUS(fmi2GetStatus, fmi2Status)
NO_STATUS(fmi2GetRealStatus, fmi2Real)
NO_STATUS(fmi2GetIntegerStatus, fmi2Integer)
NO_STATUS(fmi2GetBooleanStatus, fmi2Boolean)
NO_STATUS(fmi2GetStringStatus, fmi2String)
