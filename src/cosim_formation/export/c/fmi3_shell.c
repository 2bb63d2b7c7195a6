/*
 * Generic FMI 3.0 shell, Model Exchange and Co-Simulation in one binary, for an ODE model
 * x' = f(x, u, p), ya = g(x, u, p) whose code is generated per model (model_interface.h).
 * The same generated model code serves the FMI 2.0 shell (fmi2_shell.c).
 *
 * Co-Simulation steps with the embedded adaptive Dormand-Prince 5(4) integrator
 * (dopri5.h); inputs are held constant over a communication step. Its relative and
 * absolute tolerance is the parameter "tolerance", or the tolerance given to
 * fmi3EnterInitializationMode when one is defined there.
 *
 * Value references are those of model_defs.h, plus VR_TIME = NV for the independent
 * variable "time". A thin shell: what does not depend on the FMI version is in
 * model_core.c (variables, evaluation, the step, FMU states) and shell_common.c (logging,
 * checks, the functions both APIs have), shared with the FMI 2.0 shell, and what it
 * shares with the FMI 3.0 shell of a discrete block is in fmi3_common.h. Here: the FMI 3.0
 * types and signatures, and the functions FMI 2.0 does not have.
 */
#include <stdlib.h>

#include "shell_common.h"
#include "fmi3_common.h"

#define VR_TIME NV

/* ---------------------------------------------------------------- life cycle */

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath;
    (void)visible;
    return new_instance(instanceName, instantiationToken, "fmi3InstantiateModelExchange", 0,
                        loggingOn, instanceEnvironment, logMessage);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance_, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)stopTimeDefined;
    (void)stopTime;
    if (shell_setup_experiment(SHELL(instance), "fmi3EnterInitializationMode",
                               toleranceDefined, tolerance_, startTime))
        return fmi3Error;
    return STATUS(shell_enter_initialization(SHELL(instance), "fmi3EnterInitializationMode"));
}

/* ---------------------------------------------------------------- get and set */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    if (!ALLOWED(instance, "fmi3GetFloat64", ALL_PHASES)) return fmi3Error;
    COUNTS(instance, "fmi3GetFloat64")
    return STATUS(shell_get_reals(SHELL(instance), "fmi3GetFloat64", valueReferences,
                                  nValueReferences, values, VR_TIME));
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[],
                          size_t nValues) {
    if (!ALLOWED(instance, "fmi3SetFloat64", SETUP_PHASES | PHASE_RUNNING)) return fmi3Error;
    COUNTS(instance, "fmi3SetFloat64")
    return STATUS(shell_set_reals(SHELL(instance), "fmi3SetFloat64", valueReferences,
                                  nValueReferences, values, VR_TIME));
}

/* No Int32 variables (the other types neither shell has: fmi3_common.h). */
NO_VARIABLES_OF_TYPE(fmi3GetInt32, fmi3Int32, )
NO_VARIABLES_OF_TYPE(fmi3SetInt32, fmi3Int32, const)

NONE_OF(fmi3GetClock, "clocks", fmi3Clock values[])
NONE_OF(fmi3SetClock, "clocks", const fmi3Clock values[])

/* ---------------------------------------------------------------- dependencies */

#define PER_ELEMENT "not provided (providesPerElementDependencies=false); see ModelStructure"

FAILS(fmi3GetNumberOfVariableDependencies, PER_ELEMENT, fmi3ValueReference valueReference,
      size_t *nDependencies)
FAILS(fmi3GetVariableDependencies, PER_ELEMENT, fmi3ValueReference dependent,
      size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
      size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
      size_t nDependencies)

/* ---------------------------------------------------------------- FMU state */

SHELL_STATE_FUNCTIONS(3, fmi3Instance, FMUState, Deserialize)

/* ---------------------------------------------------------------- partial derivatives */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                        const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    if (!ALLOWED(instance, "fmi3GetDirectionalDerivative", LIVE_PHASES)) return fmi3Error;
    if (nSeed != nKnowns || nSensitivity != nUnknowns)
        return FAIL(instance, "fmi3GetDirectionalDerivative", "sizes of seed or sensitivity");
    return STATUS(shell_directional_derivative(SHELL(instance), "fmi3GetDirectionalDerivative",
                                               unknowns, nUnknowns, knowns, nKnowns, seed,
                                               sensitivity));
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    if (!ALLOWED(instance, "fmi3GetAdjointDerivative", LIVE_PHASES)) return fmi3Error;
    if (nSeed != nUnknowns || nSensitivity != nKnowns)
        return FAIL(instance, "fmi3GetAdjointDerivative", "sizes of seed or sensitivity");
    return STATUS(shell_adjoint_derivative(SHELL(instance), "fmi3GetAdjointDerivative",
                                           unknowns, nUnknowns, knowns, nKnowns, seed,
                                           sensitivity));
}

/* ---------------------------------------------------------------- events */

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return ALLOWED(instance, "fmi3EvaluateDiscreteStates", LIVE_PHASES)
               ? fmi3OK
               : fmi3Error;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance,
                                    fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    if (!ALLOWED(instance, "fmi3UpdateDiscreteStates", PHASE_RUNNING))
        return fmi3Error;
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}

/* ---------------------------------------------------------------- Co-Simulation */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    return ALLOWED(instance, "fmi3EnterStepMode", PHASE_RUNNING) ? fmi3OK : fmi3Error;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    (void)valueReferences;
    (void)orders;
    (void)values;
    (void)nValues;
    if (nValueReferences == 0) return fmi3OK;
    return FAIL(instance, "fmi3GetOutputDerivatives",
                "output derivatives are not supported (maxOutputDerivativeOrder=0)");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *inst = (Instance *)instance;
    int status;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!ALLOWED(inst, "fmi3DoStep", PHASE_RUNNING)) return fmi3Error;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = inst->shell.core.s.time;
    if (!inst->co_simulation)
        return FAIL(inst, "fmi3DoStep", "the instance is not a Co-Simulation instance");
    status = shell_do_step(SHELL(inst), "fmi3DoStep", currentCommunicationPoint,
                           communicationStepSize);
    *lastSuccessfulTime = inst->shell.core.s.time;
    return STATUS(status);
}

/* ---------------------------------------------------------------- Model Exchange */

SHELL_MODEL_EXCHANGE(3, fmi3Instance, fmi3Float64, GetContinuousStateDerivatives)

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    if (!ALLOWED(instance, "fmi3GetNumberOfEventIndicators", ALL_PHASES))
        return fmi3Error;
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    if (!ALLOWED(instance, "fmi3GetNumberOfContinuousStates", ALL_PHASES))
        return fmi3Error;
    *nContinuousStates = NX;
    return fmi3OK;
}
