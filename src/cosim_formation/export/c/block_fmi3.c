/*
 * FMI 3.0 Co-Simulation interface of a discrete block (block_core.h): the channel, the
 * motor mixer, the prediction block. A thin shell like block_fmi2.c: the life cycle,
 * variables and step are in block_shell.c, the logging and checks in shell_common.c.
 *
 * Value references: the Float64 variables are the block's Reals [0, BLOCK_N_REAL), the
 * Int32 variables its Integers shifted by BLOCK_N_REAL, and the independent variable
 * "time" comes last (VR_TIME).
 */
#include <stdlib.h>

#include "fmi3Functions.h"
#include "block_shell.h"

#define VR_INT32 BLOCK_N_REAL
#define VR_TIME (BLOCK_N_REAL + BLOCK_N_INTEGER)

typedef struct {
    Shell shell; /* first: an Instance * is a Shell * */
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback logger;
} Instance;

#define SHELL(c) ((Shell *)(c))
#define FAIL(c, ...) ((fmi3Status)shell_fail(SHELL(c), __VA_ARGS__))
#define STATUS(call) ((fmi3Status)(call))

static void emit(Shell *s, int status, const char *category, const char *message) {
    Instance *inst = (Instance *)s;
    if (inst->logger) inst->logger(inst->environment, (fmi3Status)status, category, message);
}

/* ---------------------------------------------------------------- life cycle */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance *inst;
    (void)resourcePath;
    (void)visible;
    (void)eventModeUsed;      /* no events: event mode is never needed */
    (void)earlyReturnAllowed; /* never returns early */
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    if (!instanceName || !instantiationToken) return NULL;
    inst = (Instance *)shell_alloc(sizeof(Instance), instanceName);
    if (!inst) return NULL;
    inst->environment = instanceEnvironment;
    inst->logger = logMessage;
    inst->shell.logging_on = loggingOn;
    inst->shell.emit = emit;
    return shell_check_token(SHELL(inst), "fmi3InstantiateCoSimulation", "instantiation token",
                             instantiationToken);
}

static fmi3Instance only_co_simulation(fmi3String name, fmi3InstanceEnvironment environment,
                                       fmi3LogMessageCallback logMessage) {
    (void)name;
    if (logMessage)
        logMessage(environment, fmi3Error, "logStatusError",
                   "fmi3Instantiate: this FMU has Co-Simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    return only_co_simulation(instanceName, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    return only_co_simulation(instanceName, instanceEnvironment, logMessage);
}

void fmi3FreeInstance(fmi3Instance instance) { shell_free(SHELL(instance)); }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                               size_t nCategories, const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    if (!instance) return fmi3Error;
    SHELL(instance)->logging_on = loggingOn;
    return fmi3OK;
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

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    return STATUS(block_exit_initialization(SHELL(instance), "fmi3ExitInitializationMode"));
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    return FAIL(instance, "fmi3EnterEventMode", "this FMU has no events");
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    return STATUS(block_terminate(SHELL(instance), "fmi3Terminate"));
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    return STATUS(block_reset(SHELL(instance), "fmi3Reset"));
}

/* ---------------------------------------------------------------- get and set */

#define COUNTS(instance, NAME)                                                             \
    if (nValues != nValueReferences)                                                       \
        return FAIL(instance, NAME, "%zu values for %zu scalar variables", nValues,        \
                    nValueReferences);

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    COUNTS(instance, "fmi3GetFloat64")
    return STATUS(block_get_reals(SHELL(instance), "fmi3GetFloat64", valueReferences,
                                  nValueReferences, values, VR_TIME));
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[],
                          size_t nValues) {
    COUNTS(instance, "fmi3SetFloat64")
    return STATUS(block_set_reals(SHELL(instance), "fmi3SetFloat64", valueReferences,
                                  nValueReferences, values, VR_TIME));
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues) {
    COUNTS(instance, "fmi3GetInt32")
    return STATUS(block_get_integers(SHELL(instance), "fmi3GetInt32", valueReferences,
                                     nValueReferences, values, VR_INT32));
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues) {
    COUNTS(instance, "fmi3SetInt32")
    return STATUS(block_set_integers(SHELL(instance), "fmi3SetInt32", valueReferences,
                                     nValueReferences, values, VR_INT32));
}

/* Accessors of the types this FMU has no variables of: only empty calls succeed. */
#define NO_VARIABLES_OF_TYPE(NAME, TYPE, CONST)                                            \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference valueReferences[],     \
                    size_t nValueReferences, CONST TYPE values[], size_t nValues) {        \
        (void)valueReferences;                                                             \
        (void)values;                                                                      \
        (void)nValues;                                                                     \
        if (!instance) return fmi3Error;                                                   \
        if (nValueReferences > 0)                                                          \
            return FAIL(instance, #NAME, "this FMU has no variables of this type");        \
        return fmi3OK;                                                                     \
    }

NO_VARIABLES_OF_TYPE(fmi3GetFloat32, fmi3Float32, )
NO_VARIABLES_OF_TYPE(fmi3GetInt8, fmi3Int8, )
NO_VARIABLES_OF_TYPE(fmi3GetUInt8, fmi3UInt8, )
NO_VARIABLES_OF_TYPE(fmi3GetInt16, fmi3Int16, )
NO_VARIABLES_OF_TYPE(fmi3GetUInt16, fmi3UInt16, )
NO_VARIABLES_OF_TYPE(fmi3GetUInt32, fmi3UInt32, )
NO_VARIABLES_OF_TYPE(fmi3GetInt64, fmi3Int64, )
NO_VARIABLES_OF_TYPE(fmi3GetUInt64, fmi3UInt64, )
NO_VARIABLES_OF_TYPE(fmi3GetBoolean, fmi3Boolean, )
NO_VARIABLES_OF_TYPE(fmi3GetString, fmi3String, )
NO_VARIABLES_OF_TYPE(fmi3SetFloat32, fmi3Float32, const)
NO_VARIABLES_OF_TYPE(fmi3SetInt8, fmi3Int8, const)
NO_VARIABLES_OF_TYPE(fmi3SetUInt8, fmi3UInt8, const)
NO_VARIABLES_OF_TYPE(fmi3SetInt16, fmi3Int16, const)
NO_VARIABLES_OF_TYPE(fmi3SetUInt16, fmi3UInt16, const)
NO_VARIABLES_OF_TYPE(fmi3SetUInt32, fmi3UInt32, const)
NO_VARIABLES_OF_TYPE(fmi3SetInt64, fmi3Int64, const)
NO_VARIABLES_OF_TYPE(fmi3SetUInt64, fmi3UInt64, const)
NO_VARIABLES_OF_TYPE(fmi3SetBoolean, fmi3Boolean, const)
NO_VARIABLES_OF_TYPE(fmi3SetString, fmi3String, const)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) {
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    if (!instance) return fmi3Error;
    if (nValueReferences > 0)
        return FAIL(instance, "fmi3GetBinary", "this FMU has no Binary variables");
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    if (!instance) return fmi3Error;
    if (nValueReferences > 0)
        return FAIL(instance, "fmi3SetBinary", "this FMU has no Binary variables");
    return fmi3OK;
}

/* ---------------------------------------------------------------- not provided */

#define NOT_PROVIDED(NAME, ...)                                                            \
    fmi3Status NAME(fmi3Instance instance, __VA_ARGS__) {                                  \
        return FAIL(instance, #NAME, "not provided by this FMU");                          \
    }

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
NOT_PROVIDED(fmi3GetIntervalDecimal, const fmi3ValueReference vr[], size_t n,
             fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
NOT_PROVIDED(fmi3GetIntervalFraction, const fmi3ValueReference vr[], size_t n,
             fmi3UInt64 counters[], fmi3UInt64 resolutions[],
             fmi3IntervalQualifier qualifiers[])
NOT_PROVIDED(fmi3GetShiftDecimal, const fmi3ValueReference vr[], size_t n,
             fmi3Float64 shifts[])
NOT_PROVIDED(fmi3GetShiftFraction, const fmi3ValueReference vr[], size_t n,
             fmi3UInt64 counters[], fmi3UInt64 resolutions[])
NOT_PROVIDED(fmi3SetIntervalDecimal, const fmi3ValueReference vr[], size_t n,
             const fmi3Float64 intervals[])
NOT_PROVIDED(fmi3SetIntervalFraction, const fmi3ValueReference vr[], size_t n,
             const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
NOT_PROVIDED(fmi3SetShiftDecimal, const fmi3ValueReference vr[], size_t n,
             const fmi3Float64 shifts[])
NOT_PROVIDED(fmi3SetShiftFraction, const fmi3ValueReference vr[], size_t n,
             const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
NOT_PROVIDED(fmi3ActivateModelPartition, fmi3ValueReference clockReference,
             fmi3Float64 activationTime)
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

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return FAIL(instance, "fmi3EnterConfigurationMode", "no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return FAIL(instance, "fmi3ExitConfigurationMode", "no structural parameters");
}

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
