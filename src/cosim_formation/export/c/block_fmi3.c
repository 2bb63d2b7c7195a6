/*
 * FMI 3.0 Co-Simulation interface of a discrete block (block_core.h): any block kind's
 * core (the channel, mixer, sources, prediction, noise). A thin shell like block_fmi2.c:
 * the life cycle, variables and step are in block_shell.c, the logging and checks in
 * shell_common.c, what it shares with the ODE models' FMI 3.0 shell in fmi3_common.h.
 *
 * Value references: the Float64 variables are the block's Reals [0, BLOCK_N_REAL), the
 * Int32 variables its Integers shifted by BLOCK_N_REAL, and the independent variable
 * "time" comes last (VR_TIME).
 */
#include <stdlib.h>

#include "block_shell.h"
#include "fmi3_common.h"

#define VR_INT32 BLOCK_N_REAL
#define VR_TIME (BLOCK_N_REAL + BLOCK_N_INTEGER)

/* ---------------------------------------------------------------- life cycle */

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    return refuse(instanceEnvironment, logMessage,
                  "fmi3InstantiateModelExchange: this FMU has Co-Simulation only");
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (block_setup(SHELL(instance), "fmi3EnterInitializationMode", startTime))
        return fmi3Error;
    return STATUS(block_enter_initialization(SHELL(instance), "fmi3EnterInitializationMode"));
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    return FAIL(instance, "fmi3EnterEventMode", "this FMU has no events");
}

/* ---------------------------------------------------------------- get and set */

/* An accessor NAME of the values of type TYPE (CONST: for a setter) that checks their
 * count and hands them to FUNCTION of block_shell.h, with its last argument LAST. */
#define ACCESSOR(NAME, CONST, TYPE, FUNCTION, LAST)                                        \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference valueReferences[],     \
                    size_t nValueReferences, CONST TYPE values[], size_t nValues) {        \
        COUNTS(instance, #NAME)                                                            \
        return STATUS(FUNCTION(SHELL(instance), #NAME, valueReferences, nValueReferences,  \
                               values, LAST));                                             \
    }

ACCESSOR(fmi3GetFloat64, , fmi3Float64, block_get_reals, VR_TIME)
ACCESSOR(fmi3SetFloat64, const, fmi3Float64, block_set_reals, VR_TIME)
ACCESSOR(fmi3GetInt32, , fmi3Int32, block_get_integers, VR_INT32)
ACCESSOR(fmi3SetInt32, const, fmi3Int32, block_set_integers, VR_INT32)

/* ---------------------------------------------------------------- not provided */

#define NOT_PROVIDED(NAME, ...) FAILS(NAME, "not provided by this FMU", __VA_ARGS__)

NOT_PROVIDED(fmi3GetClock, const fmi3ValueReference vr[], size_t n, fmi3Clock values[])
NOT_PROVIDED(fmi3SetClock, const fmi3ValueReference vr[], size_t n, const fmi3Clock values[])
NOT_PROVIDED(fmi3GetNumberOfVariableDependencies, fmi3ValueReference valueReference,
             size_t *nDependencies)
NOT_PROVIDED(fmi3GetVariableDependencies, fmi3ValueReference dependent,
             size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
             size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
             size_t nDependencies)
NOT_PROVIDED(fmi3GetFMUState, fmi3FMUState *FMUState)
NOT_PROVIDED(fmi3SetFMUState, fmi3FMUState FMUState)
NOT_PROVIDED(fmi3FreeFMUState, fmi3FMUState *FMUState)
NOT_PROVIDED(fmi3SerializedFMUStateSize, fmi3FMUState FMUState, size_t *size)
NOT_PROVIDED(fmi3SerializeFMUState, fmi3FMUState FMUState, fmi3Byte serializedState[],
             size_t size)
NOT_PROVIDED(fmi3DeserializeFMUState, const fmi3Byte serializedState[], size_t size,
             fmi3FMUState *FMUState)
NOT_PROVIDED(fmi3GetDirectionalDerivative, const fmi3ValueReference unknowns[],
             size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
             const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
             size_t nSensitivity)
NOT_PROVIDED(fmi3GetAdjointDerivative, const fmi3ValueReference unknowns[],
             size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
             const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
             size_t nSensitivity)
NOT_PROVIDED(fmi3GetOutputDerivatives, const fmi3ValueReference valueReferences[],
             size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
             size_t nValues)
NOT_PROVIDED(fmi3SetTime, fmi3Float64 time)
NOT_PROVIDED(fmi3SetContinuousStates, const fmi3Float64 continuousStates[],
             size_t nContinuousStates)
NOT_PROVIDED(fmi3GetContinuousStateDerivatives, fmi3Float64 derivatives[],
             size_t nContinuousStates)
NOT_PROVIDED(fmi3GetEventIndicators, fmi3Float64 eventIndicators[], size_t nEventIndicators)
NOT_PROVIDED(fmi3GetContinuousStates, fmi3Float64 continuousStates[],
             size_t nContinuousStates)
NOT_PROVIDED(fmi3GetNominalsOfContinuousStates, fmi3Float64 nominals[],
             size_t nContinuousStates)
NOT_PROVIDED(fmi3CompletedIntegratorStep, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
             fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
NOT_PROVIDED(fmi3UpdateDiscreteStates, fmi3Boolean *discreteStatesNeedUpdate,
             fmi3Boolean *terminateSimulation,
             fmi3Boolean *nominalsOfContinuousStatesChanged,
             fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
             fmi3Float64 *nextEventTime)

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    return FAIL(instance, "fmi3EnterContinuousTimeMode", "Co-Simulation only");
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    return FAIL(instance, "fmi3EnterStepMode", "no event mode");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return FAIL(instance, "fmi3EvaluateDiscreteStates", "Co-Simulation only");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    if (!instance) return fmi3Error;
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    if (!instance) return fmi3Error;
    *nContinuousStates = 0;
    return fmi3OK;
}

/* ---------------------------------------------------------------- Co-Simulation */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    int status;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!instance) return fmi3Error;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    status = block_do_step(SHELL(instance), "fmi3DoStep", currentCommunicationPoint,
                           communicationStepSize);
    *lastSuccessfulTime = SHELL(instance)->core.time;
    return STATUS(status);
}
