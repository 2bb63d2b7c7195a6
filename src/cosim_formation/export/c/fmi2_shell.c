/*
 * Generic FMI 2.0 shell, Model Exchange and Co-Simulation in one binary, for an ODE model
 * x' = f(x, u, p), ya = g(x, u, p) whose code is generated per model (model_interface.h).
 *
 * Co-Simulation steps with the embedded adaptive Dormand-Prince 5(4) integrator
 * (dopri5.h); inputs are held constant over a communication step. Its relative and
 * absolute tolerance is the parameter "tolerance", or the tolerance given to
 * fmi2SetupExperiment when one is defined there.
 *
 * A thin shell: what does not depend on the FMI version is in model_core.c (variables,
 * evaluation, the step, FMU states) and shell_common.c (logging, checks, the functions
 * both APIs have), shared with the FMI 3.0 shell, and what it shares with the FMI 2.0 shell
 * of a discrete block is in fmi2_common.h. Here: the FMI 2.0 types and signatures.
 */
#include <stdlib.h>

#include "shell_common.h"
#include "fmi2_common.h"

/* ---------------------------------------------------------------- life cycle */

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuType; /* both Model Exchange and Co-Simulation */
    (void)fmuResourceLocation;
    (void)visible;
    return new_instance(instanceName, fmuGUID, functions, loggingOn);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance_, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)stopTimeDefined;
    (void)stopTime;
    return STATUS(shell_setup_experiment(SHELL(c), "fmi2SetupExperiment", toleranceDefined,
                                         tolerance_, startTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    if (!ALLOWED(c, "fmi2EnterInitializationMode", PHASE_INSTANTIATED)) return fmi2Error;
    return STATUS(shell_enter_initialization(SHELL(c), "fmi2EnterInitializationMode"));
}

/* ---------------------------------------------------------------- get and set */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    if (!ALLOWED(c, "fmi2GetReal", ALL_PHASES)) return fmi2Error;
    return STATUS(shell_get_reals(SHELL(c), "fmi2GetReal", vr, nvr, value, -1));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    if (!ALLOWED(c, "fmi2SetReal", SETUP_PHASES | PHASE_RUNNING)) return fmi2Error;
    return STATUS(shell_set_reals(SHELL(c), "fmi2SetReal", vr, nvr, value, -1));
}

/* No Integer variables (Boolean and String: fmi2_common.h). */
NO_VARIABLES_OF_TYPE(fmi2GetInteger, fmi2Integer, )
NO_VARIABLES_OF_TYPE(fmi2SetInteger, fmi2Integer, const)

/* ---------------------------------------------------------------- FMU state */

SHELL_STATE_FUNCTIONS(2, fmi2Component, FMUstate, DeSerialize)

/* ---------------------------------------------------------------- directional derivatives */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    return STATUS(shell_directional_derivative(SHELL(c), "fmi2GetDirectionalDerivative",
                                               vUnknown, nUnknown, vKnown, nKnown, dvKnown,
                                               dvUnknown));
}

/* ---------------------------------------------------------------- Co-Simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0) return fmi2OK;
    return FAIL(c, "fmi2SetRealInputDerivatives",
                "input derivatives are not supported (canInterpolateInputs=false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0) return fmi2OK;
    return FAIL(c, "fmi2GetRealOutputDerivatives",
                "output derivatives are not supported (maxOutputDerivativeOrder=0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!ALLOWED(c, "fmi2DoStep", PHASE_RUNNING)) return fmi2Error;
    return STATUS(shell_do_step(SHELL(c), "fmi2DoStep", currentCommunicationPoint,
                                communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return FAIL(c, "fmi2CancelStep", "doStep is never asynchronous here");
}

/* The status getters of what this FMU has no value of (doStep is never asynchronous). */
#define NO_STATUS(NAME, TYPE)                                                              \
    fmi2Status NAME(fmi2Component c, const fmi2StatusKind s, TYPE *value) {                \
        (void)c;                                                                           \
        (void)s;                                                                           \
        (void)value;                                                                       \
        return fmi2Discard;                                                                \
    }

NO_STATUS(fmi2GetStatus, fmi2Status)
NO_STATUS(fmi2GetIntegerStatus, fmi2Integer)
NO_STATUS(fmi2GetStringStatus, fmi2String)

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (!c || s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = SHELL(c)->core.s.time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (!c || s != fmi2Terminated) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

/* ---------------------------------------------------------------- Model Exchange */

SHELL_MODEL_EXCHANGE(2, fmi2Component, fmi2Real, GetDerivatives)

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    if (!ALLOWED(c, "fmi2NewDiscreteStates", PHASE_RUNNING)) return fmi2Error;
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}
