/*
 * What the FMI 3.0 shell of an ODE model (fmi3_shell.c) and that of a discrete block
 * (block_fmi3.c) write alike, written once: the instance and its logger, instantiation
 * (Co-Simulation; Scheduled Execution refused), the life-cycle calls both forward to
 * shell_common.h's functions, and the accessors of the variable types and clocks neither
 * has. Each of the two includes this file once, after shell_common.h (or block_shell.h),
 * which give Shell, the phases and the shell_* functions used here.
 */
#ifndef COSIM_FMI3_COMMON_H
#define COSIM_FMI3_COMMON_H

#include "fmi3Functions.h"

typedef struct {
    Shell shell; /* first: an Instance * is a Shell * */
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback logger;
    int co_simulation; /* 1: instantiated for Co-Simulation, 0: for Model Exchange */
} Instance;

#define FAIL(c, ...) ((fmi3Status)shell_fail(SHELL(c), __VA_ARGS__))
#define STATUS(call) ((fmi3Status)(call))

/* A function NAME that always fails with MESSAGE; its parameters after the instance are
 * __VA_ARGS__. */
#define FAILS(NAME, MESSAGE, ...)                                                          \
    fmi3Status NAME(fmi3Instance instance, __VA_ARGS__) {                                  \
        return FAIL(instance, #NAME, MESSAGE);                                             \
    }

/* An accessor of variables the FMU has none of (WHAT names them in the message): only
 * empty calls succeed; its parameters after the value references are __VA_ARGS__. */
#define NONE_OF(NAME, WHAT, ...)                                                           \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference valueReferences[],     \
                    size_t nValueReferences, __VA_ARGS__) {                                \
        (void)valueReferences;                                                             \
        if (!ALLOWED(instance, #NAME, ALL_PHASES)) return fmi3Error;                       \
        if (nValueReferences > 0)                                                          \
            return FAIL(instance, #NAME, "this FMU has no " WHAT);                         \
        return fmi3OK;                                                                     \
    }

/* In an accessor: fail unless there are as many values as value references. */
#define COUNTS(instance, NAME)                                                             \
    if (nValues != nValueReferences)                                                       \
        return FAIL(instance, NAME, "%zu values for %zu scalar variables", nValues,        \
                    nValueReferences);

static void emit(Shell *s, int status, const char *category, const char *message) {
    Instance *inst = (Instance *)s;
    if (inst->logger) inst->logger(inst->environment, (fmi3Status)status, category, message);
}

/* A new instance named `name` logging through `logger` (NULL: no logger), once its
 * token is checked (`function` names the call in the message); NULL without a name or
 * token, out of memory or on a wrong token. */
static fmi3Instance new_instance(fmi3String name, fmi3String token, const char *function,
                                 int co_simulation, fmi3Boolean loggingOn,
                                 fmi3InstanceEnvironment environment,
                                 fmi3LogMessageCallback logger) {
    Instance *inst;
    if (!name || !token) return NULL;
    inst = (Instance *)shell_alloc(sizeof(Instance), name);
    if (!inst) return NULL;
    inst->environment = environment;
    inst->logger = logger;
    inst->co_simulation = co_simulation;
    inst->shell.logging_on = loggingOn;
    inst->shell.emit = emit;
    return shell_check_token(SHELL(inst), function, "instantiation token", token);
}

/* Log through `logger` (if any) why an instance is not made; returns NULL. */
static fmi3Instance refuse(fmi3InstanceEnvironment environment, fmi3LogMessageCallback logger,
                           const char *message) {
    if (logger) logger(environment, fmi3Error, "logStatusError", message);
    return NULL;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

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
    return new_instance(instanceName, instantiationToken, "fmi3InstantiateCoSimulation", 1,
                        loggingOn, instanceEnvironment, logMessage);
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
    return refuse(instanceEnvironment, logMessage,
                  "fmi3InstantiateScheduledExecution: this FMU has no Scheduled Execution");
}

SHELL_LIFE_CYCLE(3, fmi3Instance)

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return FAIL(instance, "fmi3EnterConfigurationMode",
                "this FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return FAIL(instance, "fmi3ExitConfigurationMode",
                "this FMU has no structural parameters");
}

/* ---------------------------------------------------------------- variables it has not */

/* Accessors of the types the FMU has no variables of. */
#define NO_VARIABLES_OF_TYPE(NAME, TYPE, CONST)                                            \
    NONE_OF(NAME, "variables of this type", CONST TYPE values[], size_t nValues)

/* Neither has these types (Float64: both; Int32: the blocks only). */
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

NONE_OF(fmi3GetBinary, "Binary variables", size_t valueSizes[], fmi3Binary values[],
        size_t nValues)
NONE_OF(fmi3SetBinary, "Binary variables", const size_t valueSizes[],
        const fmi3Binary values[], size_t nValues)

/* ---------------------------------------------------------------- clocks it has not */

#define NO_CLOCKS(NAME, ...) FAILS(NAME, "this FMU has no clocks", __VA_ARGS__)

NO_CLOCKS(fmi3GetIntervalDecimal, const fmi3ValueReference vr[], size_t n,
          fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
NO_CLOCKS(fmi3GetIntervalFraction, const fmi3ValueReference vr[], size_t n,
          fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
NO_CLOCKS(fmi3GetShiftDecimal, const fmi3ValueReference vr[], size_t n, fmi3Float64 shifts[])
NO_CLOCKS(fmi3GetShiftFraction, const fmi3ValueReference vr[], size_t n,
          fmi3UInt64 counters[], fmi3UInt64 resolutions[])
NO_CLOCKS(fmi3SetIntervalDecimal, const fmi3ValueReference vr[], size_t n,
          const fmi3Float64 intervals[])
NO_CLOCKS(fmi3SetIntervalFraction, const fmi3ValueReference vr[], size_t n,
          const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
NO_CLOCKS(fmi3SetShiftDecimal, const fmi3ValueReference vr[], size_t n,
          const fmi3Float64 shifts[])
NO_CLOCKS(fmi3SetShiftFraction, const fmi3ValueReference vr[], size_t n,
          const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
NO_CLOCKS(fmi3ActivateModelPartition, fmi3ValueReference clockReference,
          fmi3Float64 activationTime)

#endif
