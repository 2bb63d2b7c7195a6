/* A tiny FMI 2.0 Co-Simulation FMU for the tests: x' = u (exact over a step with u held),
 * y = k*u (direct feedthrough). doStep returns fmi2Error from fail_time on, fmi2Discard from
 * discard_time on. Value references: 0 u, 1 x, 2 y, 3 k, 4 x0, 5 fail_time, 6 discard_time,
 * 7 steps (Integer output), 8 tag (String parameter), 9 on (Boolean parameter). */
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef int fmi2Status;
#define EXPORT __attribute__((visibility("default")))

typedef struct {
    double u, x, k, x0, fail_time, discard_time, time, last_ok;
    int steps, on;
    char tag[64];
} Instance;

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String *cat) { return 0; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String res,
                                     const void *cb, fmi2Boolean visible, fmi2Boolean log) {
    Instance *s = calloc(1, sizeof(Instance));
    s->k = 2.0; s->fail_time = 1e300; s->discard_time = 1e300; s->on = 1;
    strcpy(s->tag, "none");
    return s;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                                      fmi2Boolean sd, fmi2Real stop) {
    ((Instance *)c)->time = t0; return 0;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *s = c; s->x = s->x0; return 0;
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return 0; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    Instance *s = c; s->u = 0; s->x = 0; s->k = 2.0; s->x0 = 0; s->steps = 0;
    s->fail_time = 1e300; s->discard_time = 1e300; return 0;
}

static double *real_ref(Instance *s, fmi2ValueReference vr) {
    switch (vr) {
    case 0: return &s->u; case 1: return &s->x; case 3: return &s->k; case 4: return &s->x0;
    case 5: return &s->fail_time; case 6: return &s->discard_time; default: return NULL;
    }
}
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Instance *s = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 2) { v[i] = s->k * s->u; continue; }
        double *p = real_ref(s, vr[i]);
        if (!p) return 3;
        v[i] = *p;
    }
    return 0;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Instance *s = c;
    for (size_t i = 0; i < n; i++) {
        double *p = real_ref(s, vr[i]);
        if (!p || vr[i] == 1) return 3;
        *p = v[i];
    }
    return 0;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 7) return 3; v[i] = ((Instance *)c)->steps; }
    return 0;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return 3; }
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 9) return 3; v[i] = ((Instance *)c)->on; }
    return 0;
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 9) return 3; ((Instance *)c)->on = v[i]; }
    return 0;
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 8) return 3; v[i] = ((Instance *)c)->tag; }
    return 0;
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 8) return 3;
        strncpy(((Instance *)c)->tag, v[i], 63);
    }
    return 0;
}
EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, void **state) {
    Instance *copy = malloc(sizeof(Instance)); memcpy(copy, c, sizeof(Instance)); *state = copy; return 0;
}
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, void *state) { memcpy(c, state, sizeof(Instance)); return 0; }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, void **state) { free(*state); *state = NULL; return 0; }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, void *state, size_t *size) { *size = sizeof(Instance); return 0; }
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, void *state, char *bytes, size_t size) { memcpy(bytes, state, size); return 0; }
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const char *bytes, size_t size, void **state) {
    Instance *copy = malloc(sizeof(Instance)); memcpy(copy, bytes, size); *state = copy; return 0;
}
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na,
    const fmi2ValueReference b[], size_t nb, const fmi2Real dv[], fmi2Real dz[]) { return 3; }
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
    const fmi2Integer o[], const fmi2Real v[]) { return 3; }
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
    const fmi2Integer o[], fmi2Real v[]) { return 3; }
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set) {
    Instance *s = c;
    if (t >= s->fail_time) return 3;
    if (t >= s->discard_time) { s->last_ok = t; return 2; }
    s->x += h * s->u;
    s->time = t + h;
    s->last_ok = s->time;
    s->steps += 1;
    return 0;
}
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return 3; }
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, int kind, fmi2Status *v) { return 3; }
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, int kind, fmi2Real *v) {
    if (kind != 2) return 3;
    *v = ((Instance *)c)->last_ok; return 0;
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, int kind, fmi2Integer *v) { return 3; }
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, int kind, fmi2Boolean *v) { return 3; }
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, int kind, fmi2String *v) { return 3; }
