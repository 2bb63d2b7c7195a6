/*
 * FMI 2.0 Co-Simulation interface of a discrete block (block_core.h): any block kind's
 * core (the channel, mixer, sources, prediction, noise). A thin shell: the life cycle,
 * variables and step are in block_shell.c, the logging and checks in shell_common.c, what
 * it shares with the ODE models' FMI 2.0 shell in fmi2_common.h; here the FMI 2.0 types
 * and signatures. The parameters are read when initialization ends.
 */
#include <stdlib.h>

#include "block_shell.h"
#include "fmi2_common.h"

/* ---------------------------------------------------------------- life cycle */

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    if (!instanceName || !fmuGUID || !functions) return NULL;
    if (fmuType != fmi2CoSimulation) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                              "logStatusError", "fmi2Instantiate: only Co-Simulation");
        return NULL;
    }
    return new_instance(instanceName, fmuGUID, functions, loggingOn);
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

/* ---------------------------------------------------------------- variables */

/* An accessor NAME of the values of type TYPE (CONST: for a setter) that hands them to
 * FUNCTION of block_shell.h, with its last argument LAST (no time variable; the Integers'
 * references from 0). */
#define ACCESSOR(NAME, CONST, TYPE, FUNCTION, LAST)                                        \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,            \
                    CONST TYPE value[]) {                                                  \
        return STATUS(FUNCTION(SHELL(c), #NAME, vr, nvr, value, LAST));                    \
    }

ACCESSOR(fmi2GetReal, , fmi2Real, block_get_reals, -1)
ACCESSOR(fmi2SetReal, const, fmi2Real, block_set_reals, -1)
ACCESSOR(fmi2GetInteger, , fmi2Integer, block_get_integers, 0)
ACCESSOR(fmi2SetInteger, const, fmi2Integer, block_set_integers, 0)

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
