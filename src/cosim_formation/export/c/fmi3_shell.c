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
 * variable "time". What does not depend on the FMI version (variables, evaluation, the
 * step, FMU states) is in model_core.c, shared with the FMI 2.0 shell.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "model_core.h"

#define VR_TIME NV

typedef enum { KIND_ME = 0, KIND_CS = 1 } Kind;

typedef struct {
    ModelCore core;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback logger;
    char *name;
    Kind kind;
    fmi3Boolean logging_on;
} Instance;

/* ---------------------------------------------------------------- logging and checks */

static void log_message(Instance *inst, fmi3Status status, const char *category,
                        const char *format, ...) {
    char message[512];
    va_list args;
    if (!inst->logger) return;
    if (status == fmi3OK && !inst->logging_on) return;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    inst->logger(inst->environment, status, category, message);
}

static fmi3Status fail(Instance *inst, const char *function, const char *format, ...) {
    char message[400];
    va_list args;
    if (!inst) return fmi3Error;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    log_message(inst, fmi3Error, "logStatusError", "%s: %s", function, message);
    return fmi3Error;
}

/* Is a call of this function allowed in the instance's phase? */
static int allowed(Instance *inst, const char *function, int phases) {
    if (!inst) return 0;
    if (inst->core.s.phase & phases) return 1;
    fail(inst, function, "not allowed in the current phase (%d)", inst->core.s.phase);
    return 0;
}

/* ---------------------------------------------------------------- life cycle */

const char *fmi3GetVersion(void) { return fmi3Version; }

static Instance *instantiate(fmi3String instanceName, fmi3String token, Kind kind,
                             fmi3Boolean loggingOn, fmi3InstanceEnvironment environment,
                             fmi3LogMessageCallback logger) {
    Instance *inst;
    if (!instanceName || !token) return NULL;
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->environment = environment;
    inst->logger = logger;
    inst->name = (char *)malloc(strlen(instanceName) + 1);
    if (!inst->name) {
        free(inst);
        return NULL;
    }
    strcpy(inst->name, instanceName);
    inst->kind = kind;
    inst->logging_on = loggingOn;
    if (strcmp(token, MODEL_GUID) != 0) {
        fail(inst, "fmi3Instantiate", "instantiation token %s does not match this FMU's %s",
             token, MODEL_GUID);
        free(inst->name);
        free(inst);
        return NULL;
    }
    core_reset(&inst->core);
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath;
    (void)visible;
    return instantiate(instanceName, instantiationToken, KIND_ME, loggingOn,
                       instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath;
    (void)visible;
    (void)eventModeUsed;      /* no events: event mode is never needed */
    (void)earlyReturnAllowed; /* never returns early */
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    return instantiate(instanceName, instantiationToken, KIND_CS, loggingOn,
                       instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU has no Scheduled Execution");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (!inst) return;
    free(inst->name);
    free(inst);
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                               size_t nCategories, const fmi3String categories[]) {
    Instance *inst = (Instance *)instance;
    (void)nCategories;
    (void)categories;
    if (!allowed(inst, "fmi3SetDebugLogging", ALL_PHASES)) return fmi3Error;
    inst->logging_on = loggingOn;
    return fmi3OK;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance_, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance *inst = (Instance *)instance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!allowed(inst, "fmi3EnterInitializationMode", PHASE_INSTANTIATED)) return fmi3Error;
    if (toleranceDefined && !(tolerance_ > 0.0))
        return fail(inst, "fmi3EnterInitializationMode", "tolerance must be > 0, got %g",
                    tolerance_);
    inst->core.s.tolerance_from_experiment = toleranceDefined ? 1 : 0;
    inst->core.s.experiment_tolerance = tolerance_;
    inst->core.s.time = startTime;
    if (core_apply_calculated_starts(&inst->core))
        return fail(inst, "fmi3EnterInitializationMode", "start values failed");
    inst->core.s.phase = PHASE_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    const char *bad;
    if (!allowed(inst, "fmi3ExitInitializationMode", PHASE_INITIALIZATION)) return fmi3Error;
    if (!(core_tolerance(&inst->core) > 0.0))
        return fail(inst, "fmi3ExitInitializationMode", "tolerance must be > 0, got %g",
                    core_tolerance(&inst->core));
    if (core_update(&inst->core))
        return fail(inst, "fmi3ExitInitializationMode", "model evaluation failed");
    if ((bad = core_first_not_finite(&inst->core, 0, NV)))
        return fail(inst, "fmi3ExitInitializationMode", "%s is not finite", bad);
    inst->core.s.phase = PHASE_RUNNING;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    return allowed((Instance *)instance, "fmi3EnterEventMode", PHASE_RUNNING) ? fmi3OK
                                                                              : fmi3Error;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3Terminate", PHASE_RUNNING | PHASE_ERROR)) return fmi3Error;
    inst->core.s.phase = PHASE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3Reset", ALL_PHASES)) return fmi3Error;
    core_reset(&inst->core);
    return fmi3OK;
}

/* ---------------------------------------------------------------- get and set */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    Instance *inst = (Instance *)instance;
    size_t i;
    if (!allowed(inst, "fmi3GetFloat64", ALL_PHASES)) return fmi3Error;
    if (nValues != nValueReferences)
        return fail(inst, "fmi3GetFloat64", "%zu values for %zu scalar variables", nValues,
                    nValueReferences);
    if (inst->core.s.phase & SETUP_PHASES) {
        if (core_apply_calculated_starts(&inst->core))
            return fail(inst, "fmi3GetFloat64", "start failed");
    }
    if (core_update(&inst->core))
        return fail(inst, "fmi3GetFloat64", "model evaluation failed");
    for (i = 0; i < nValueReferences; i++) {
        fmi3ValueReference vr = valueReferences[i];
        if (vr == VR_TIME) {
            values[i] = inst->core.s.time;
            continue;
        }
        if (vr >= NV) return fail(inst, "fmi3GetFloat64", "unknown value reference %u", vr);
        values[i] = inst->core.s.v[vr];
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[],
                          size_t nValues) {
    Instance *inst = (Instance *)instance;
    size_t i;
    long bad;
    int unknown;
    if (!allowed(inst, "fmi3SetFloat64", SETUP_PHASES | PHASE_RUNNING)) return fmi3Error;
    if (nValues != nValueReferences)
        return fail(inst, "fmi3SetFloat64", "%zu values for %zu scalar variables", nValues,
                    nValueReferences);
    for (i = 0; i < nValueReferences; i++) {
        if (valueReferences[i] == VR_TIME)
            return fail(inst, "fmi3SetFloat64", "the independent variable time cannot be set");
    }
    bad = core_set_reals(&inst->core, valueReferences, nValueReferences, values, &unknown);
    if (bad >= 0 && unknown)
        return fail(inst, "fmi3SetFloat64", "unknown value reference %u", valueReferences[bad]);
    if (bad >= 0)
        return fail(inst, "fmi3SetFloat64", "variable %s cannot be set in this phase",
                    MODEL_VARIABLE_NAMES[valueReferences[bad]]);
    return fmi3OK;
}

/* Accessors of the types this FMU has no variables of: only empty calls succeed. */
#define NO_VARIABLES_OF_TYPE(NAME, TYPE, CONST)                                            \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference valueReferences[],     \
                    size_t nValueReferences, CONST TYPE values[], size_t nValues) {        \
        Instance *inst = (Instance *)instance;                                             \
        (void)valueReferences;                                                             \
        (void)values;                                                                      \
        (void)nValues;                                                                     \
        if (!allowed(inst, #NAME, ALL_PHASES)) return fmi3Error;                           \
        if (nValueReferences > 0)                                                          \
            return fail(inst, #NAME, "this FMU has no variables of this type");            \
        return fmi3OK;                                                                     \
    }

NO_VARIABLES_OF_TYPE(fmi3GetFloat32, fmi3Float32, )
NO_VARIABLES_OF_TYPE(fmi3GetInt8, fmi3Int8, )
NO_VARIABLES_OF_TYPE(fmi3GetUInt8, fmi3UInt8, )
NO_VARIABLES_OF_TYPE(fmi3GetInt16, fmi3Int16, )
NO_VARIABLES_OF_TYPE(fmi3GetUInt16, fmi3UInt16, )
NO_VARIABLES_OF_TYPE(fmi3GetInt32, fmi3Int32, )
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
NO_VARIABLES_OF_TYPE(fmi3SetInt32, fmi3Int32, const)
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
    if (!allowed((Instance *)instance, "fmi3GetBinary", ALL_PHASES)) return fmi3Error;
    if (nValueReferences > 0)
        return fail((Instance *)instance, "fmi3GetBinary", "this FMU has no Binary variables");
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    if (!allowed((Instance *)instance, "fmi3SetBinary", ALL_PHASES)) return fmi3Error;
    if (nValueReferences > 0)
        return fail((Instance *)instance, "fmi3SetBinary", "this FMU has no Binary variables");
    return fmi3OK;
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    (void)valueReferences;
    (void)values;
    if (!allowed((Instance *)instance, "fmi3GetClock", ALL_PHASES)) return fmi3Error;
    if (nValueReferences > 0)
        return fail((Instance *)instance, "fmi3GetClock", "this FMU has no clocks");
    return fmi3OK;
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    (void)valueReferences;
    (void)values;
    if (!allowed((Instance *)instance, "fmi3SetClock", ALL_PHASES)) return fmi3Error;
    if (nValueReferences > 0)
        return fail((Instance *)instance, "fmi3SetClock", "this FMU has no clocks");
    return fmi3OK;
}

/* ---------------------------------------------------------------- dependencies */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference;
    (void)nDependencies;
    return fail((Instance *)instance, "fmi3GetNumberOfVariableDependencies",
                "not provided (providesPerElementDependencies=false); see ModelStructure");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return fail((Instance *)instance, "fmi3GetVariableDependencies",
                "not provided (providesPerElementDependencies=false); see ModelStructure");
}

/* ---------------------------------------------------------------- FMU state */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    Instance *inst = (Instance *)instance;
    CoreState *copy;
    if (!allowed(inst, "fmi3GetFMUState", ALL_PHASES)) return fmi3Error;
    if (!(copy = core_save(&inst->core, *FMUState)))
        return fail(inst, "fmi3GetFMUState", "out of memory");
    *FMUState = copy;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3SetFMUState", ALL_PHASES)) return fmi3Error;
    if (!FMUState) return fail(inst, "fmi3SetFMUState", "the FMU state is NULL");
    core_restore(&inst->core, FMUState);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    (void)instance;
    if (FMUState && *FMUState) {
        free(*FMUState);
        *FMUState = NULL;
    }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    (void)instance;
    (void)FMUState;
    *size = core_serialized_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3SerializeFMUState", ALL_PHASES)) return fmi3Error;
    if (!FMUState) return fail(inst, "fmi3SerializeFMUState", "the FMU state is NULL");
    if (size < core_serialized_size())
        return fail(inst, "fmi3SerializeFMUState", "buffer of %zu bytes is too small", size);
    core_serialize(FMUState, serializedState);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    Instance *inst = (Instance *)instance;
    CoreState *copy;
    int status;
    if (!allowed(inst, "fmi3DeserializeFMUState", ALL_PHASES)) return fmi3Error;
    status = core_deserialize(serializedState, size, *FMUState, &copy);
    if (status == -2) return fail(inst, "fmi3DeserializeFMUState", "out of memory");
    if (status != 0)
        return fail(inst, "fmi3DeserializeFMUState",
                    "the %zu bytes are not a state of this FMU (expected %zu)", size,
                    core_serialized_size());
    *FMUState = copy;
    return fmi3OK;
}

/* ---------------------------------------------------------------- partial derivatives */

/* Check the references and evaluate the Jacobian; 0 when all is well. */
static int prepare_jacobian(Instance *inst, const char *function,
                            const fmi3ValueReference unknowns[], size_t nUnknowns,
                            const fmi3ValueReference knowns[], size_t nKnowns) {
    size_t i;
    for (i = 0; i < nKnowns; i++) {
        if (core_jacobian_column(knowns[i]) < 0) {
            fail(inst, function, "value reference %u is not a state or an input", knowns[i]);
            return -1;
        }
    }
    for (i = 0; i < nUnknowns; i++) {
        if (core_jacobian_row(unknowns[i]) == -2) {
            fail(inst, function, "value reference %u is not a derivative or an output",
                 unknowns[i]);
            return -1;
        }
    }
    if (core_evaluate_jacobian(&inst->core)) {
        fail(inst, function, "Jacobian evaluation failed");
        return -1;
    }
    return 0;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                        const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    Instance *inst = (Instance *)instance;
    size_t i, j;
    if (!allowed(inst, "fmi3GetDirectionalDerivative", LIVE_PHASES)) return fmi3Error;
    if (nSeed != nKnowns || nSensitivity != nUnknowns)
        return fail(inst, "fmi3GetDirectionalDerivative", "sizes of seed or sensitivity");
    if (prepare_jacobian(inst, "fmi3GetDirectionalDerivative", unknowns, nUnknowns, knowns,
                         nKnowns))
        return fmi3Error;
    for (i = 0; i < nUnknowns; i++) {
        double sum = 0.0;
        for (j = 0; j < nKnowns; j++) sum += core_partial(&inst->core, unknowns[i], knowns[j]) * seed[j];
        sensitivity[i] = sum;
    }
    return fmi3OK;
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    Instance *inst = (Instance *)instance;
    size_t i, j;
    if (!allowed(inst, "fmi3GetAdjointDerivative", LIVE_PHASES)) return fmi3Error;
    if (nSeed != nUnknowns || nSensitivity != nKnowns)
        return fail(inst, "fmi3GetAdjointDerivative", "sizes of seed or sensitivity");
    if (prepare_jacobian(inst, "fmi3GetAdjointDerivative", unknowns, nUnknowns, knowns,
                         nKnowns))
        return fmi3Error;
    for (j = 0; j < nKnowns; j++) {
        double sum = 0.0;
        for (i = 0; i < nUnknowns; i++) sum += seed[i] * core_partial(&inst->core, unknowns[i], knowns[j]);
        sensitivity[j] = sum;
    }
    return fmi3OK;
}

/* ---------------------------------------------------------------- configuration and clocks */

#define NOT_PROVIDED(NAME, ...)                                                            \
    fmi3Status NAME(fmi3Instance instance, __VA_ARGS__) {                                  \
        return fail((Instance *)instance, #NAME, "this FMU has no clocks or "               \
                    "structural parameters");                                              \
    }

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return fail((Instance *)instance, "fmi3EnterConfigurationMode",
                "this FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return fail((Instance *)instance, "fmi3ExitConfigurationMode",
                "this FMU has no structural parameters");
}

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

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return allowed((Instance *)instance, "fmi3EvaluateDiscreteStates", LIVE_PHASES)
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
    if (!allowed((Instance *)instance, "fmi3UpdateDiscreteStates", PHASE_RUNNING))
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
    return allowed((Instance *)instance, "fmi3EnterStepMode", PHASE_RUNNING) ? fmi3OK
                                                                             : fmi3Error;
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
    return fail((Instance *)instance, "fmi3GetOutputDerivatives",
                "output derivatives are not supported (maxOutputDerivativeOrder=0)");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *inst = (Instance *)instance;
    char message[320];
    int status;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(inst, "fmi3DoStep", PHASE_RUNNING)) return fmi3Error;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = inst->core.s.time;
    if (inst->kind != KIND_CS)
        return fail(inst, "fmi3DoStep", "the instance is not a Co-Simulation instance");
    status = core_do_step(&inst->core, currentCommunicationPoint, communicationStepSize,
                          message, sizeof message);
    *lastSuccessfulTime = inst->core.s.time;
    if (status) return fail(inst, "fmi3DoStep", "%s", message);
    return fmi3OK;
}

/* ---------------------------------------------------------------- Model Exchange */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    return allowed((Instance *)instance, "fmi3EnterContinuousTimeMode", PHASE_RUNNING)
               ? fmi3OK
               : fmi3Error;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed((Instance *)instance, "fmi3CompletedIntegratorStep", PHASE_RUNNING))
        return fmi3Error;
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3SetTime", SETUP_PHASES | PHASE_RUNNING)) return fmi3Error;
    inst->core.s.time = time;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3SetContinuousStates", PHASE_RUNNING)) return fmi3Error;
    if (nContinuousStates != NX)
        return fail(inst, "fmi3SetContinuousStates", "expected %d states, got %zu", NX,
                    nContinuousStates);
    memcpy(inst->core.s.v + VR_X, continuousStates, NX * sizeof(double));
    inst->core.s.dirty = 1;
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3GetContinuousStateDerivatives", LIVE_PHASES)) return fmi3Error;
    if (nContinuousStates != NX)
        return fail(inst, "fmi3GetContinuousStateDerivatives", "expected %d states, got %zu",
                    NX, nContinuousStates);
    if (core_update(&inst->core))
        return fail(inst, "fmi3GetContinuousStateDerivatives", "model evaluation failed");
    memcpy(derivatives, inst->core.s.v + VR_DX, NX * sizeof(double));
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    Instance *inst = (Instance *)instance;
    (void)eventIndicators;
    if (!allowed(inst, "fmi3GetEventIndicators", LIVE_PHASES)) return fmi3Error;
    if (nEventIndicators != 0)
        return fail(inst, "fmi3GetEventIndicators", "this FMU has no event indicators");
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3GetContinuousStates", LIVE_PHASES)) return fmi3Error;
    if (nContinuousStates != NX)
        return fail(inst, "fmi3GetContinuousStates", "expected %d states, got %zu", NX,
                    nContinuousStates);
    memcpy(continuousStates, inst->core.s.v + VR_X, NX * sizeof(double));
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3GetNominalsOfContinuousStates", ALL_PHASES)) return fmi3Error;
    if (nContinuousStates != NX)
        return fail(inst, "fmi3GetNominalsOfContinuousStates", "expected %d states, got %zu",
                    NX, nContinuousStates);
    memcpy(nominals, MODEL_STATE_NOMINALS, NX * sizeof(double));
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    if (!allowed((Instance *)instance, "fmi3GetNumberOfEventIndicators", ALL_PHASES))
        return fmi3Error;
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    if (!allowed((Instance *)instance, "fmi3GetNumberOfContinuousStates", ALL_PHASES))
        return fmi3Error;
    *nContinuousStates = NX;
    return fmi3OK;
}
