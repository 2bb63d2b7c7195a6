/*
 * What the FMI 2.0 shell of an ODE model (fmi2_shell.c) and that of a discrete block
 * (block_fmi2.c) write alike, written once: the instance and its logger, instantiation,
 * the life-cycle calls both forward to shell_common.h's functions, and the accessors of
 * the variable types neither has. Each of the two includes this file once, after
 * shell_common.h (or block_shell.h), which give Shell, the phases and the shell_*
 * functions used here.
 */
#ifndef COSIM_FMI2_COMMON_H
#define COSIM_FMI2_COMMON_H

#include "fmi2Functions.h"

typedef struct {
    Shell shell; /* first: an Instance * is a Shell * */
    fmi2CallbackFunctions callbacks;
} Instance;

#define FAIL(c, ...) ((fmi2Status)shell_fail(SHELL(c), __VA_ARGS__))
#define STATUS(call) ((fmi2Status)(call))

static void emit(Shell *s, int status, const char *category, const char *message) {
    Instance *inst = (Instance *)s;
    if (!inst->callbacks.logger) return;
    inst->callbacks.logger(inst->callbacks.componentEnvironment, s->name, (fmi2Status)status,
                           category, "%s", message);
}

/* A new instance named `name` that logs through `functions` (NULL: no logger), once its
 * GUID is checked; NULL without a name or GUID, out of memory or on a wrong GUID. */
static fmi2Component new_instance(fmi2String name, fmi2String guid,
                                  const fmi2CallbackFunctions *functions,
                                  fmi2Boolean loggingOn) {
    Instance *inst;
    if (!name || !guid) return NULL;
    inst = (Instance *)shell_alloc(sizeof(Instance), name);
    if (!inst) return NULL;
    if (functions) inst->callbacks = *functions;
    inst->shell.logging_on = loggingOn;
    inst->shell.emit = emit;
    return shell_check_token(SHELL(inst), "fmi2Instantiate", "GUID", guid);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

SHELL_LIFE_CYCLE(2, fmi2Component)

/* Accessors of the types the FMU has no variables of: only empty calls succeed. */
#define NO_VARIABLES_OF_TYPE(NAME, TYPE, CONST)                                            \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,            \
                    CONST TYPE value[]) {                                                  \
        (void)vr;                                                                          \
        (void)value;                                                                       \
        if (!ALLOWED(c, #NAME, ALL_PHASES)) return fmi2Error;                              \
        if (nvr > 0) return FAIL(c, #NAME, "this FMU has no variables of this type");      \
        return fmi2OK;                                                                     \
    }

NO_VARIABLES_OF_TYPE(fmi2GetBoolean, fmi2Boolean, )
NO_VARIABLES_OF_TYPE(fmi2GetString, fmi2String, )
NO_VARIABLES_OF_TYPE(fmi2SetBoolean, fmi2Boolean, const)
NO_VARIABLES_OF_TYPE(fmi2SetString, fmi2String, const)

#endif
