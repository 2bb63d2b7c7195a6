/* An FMI 2.0 Co-Simulation FMU of every FMI 2.0 type, written for the tests against the
 * standard headers: x' = u integrated with an internal step dt (a fine internal step makes
 * a long default experiment expensive), count = steps done (Integer), odd = count is odd
 * (Boolean), label = "step <count>" (String), mode = count % 3 + 1 (Enumeration),
 * ko = 3 * ki (Integer, direct feedthrough), bo = !bi (Boolean). From stop_at on, doStep
 * returns fmi2Discard with fmi2Terminated true: the FMU ends the simulation.
 * Value references: Real 0 u, 1 x, 2 dt, 3 stop_at; Integer 0 count, 1 mode, 2 ki, 3 ko;
 * Boolean 0 odd, 1 bi, 2 bo; String 0 label. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

#ifndef DT
#define DT 1e-3  /* the internal step's start value (the variants set their own) */
#endif
#ifndef STOP_AT
#define STOP_AT 1e300  /* stop_at's start value */
#endif

typedef struct {
    double u, x, dt, stop_at, time, last_ok;
    int count, ki, bi, terminated;
    char label[64];
    fmi2CallbackFunctions cb;
    char name[64];
} Instance;

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return fmi2OK; }

static void reset(Instance *s) {
    s->u = 0; s->x = 0; s->dt = DT; s->stop_at = STOP_AT; s->time = 0; s->last_ok = 0;
    s->count = 0; s->ki = 0; s->bi = 0; s->terminated = 0; strcpy(s->label, "step 0");
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean log) {
    if (strcmp(guid, "{types2-0000}") != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "error", "wrong GUID");
        return NULL;
    }
    Instance *s = calloc(1, sizeof(Instance));
    s->cb = *cb;
    strncpy(s->name, name, 63);
    reset(s);
    return s;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real stop) {
    ((Instance *)c)->time = t0; ((Instance *)c)->last_ok = t0; return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { reset(c); return fmi2OK; }

static double *real_ref(Instance *s, fmi2ValueReference vr) {
    switch (vr) { case 0: return &s->u; case 1: return &s->x; case 2: return &s->dt;
                  case 3: return &s->stop_at; default: return NULL; }
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) { double *p = real_ref(c, vr[i]); if (!p) return fmi2Error; v[i] = *p; }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Instance *s = c;
    for (size_t i = 0; i < n; i++) {
        double *p = real_ref(s, vr[i]);
        if (!p || vr[i] == 1) {
            s->cb.logger(s->cb.componentEnvironment, s->name, fmi2Error, "error", "x cannot be set");
            return fmi2Error;
        }
        *p = v[i];
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Instance *s = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) { case 0: v[i] = s->count; break; case 1: v[i] = s->count % 3 + 1; break;
                         case 2: v[i] = s->ki; break; case 3: v[i] = 3 * s->ki; break;
                         default: return fmi2Error; }
    }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 2) return fmi2Error; ((Instance *)c)->ki = v[i]; }
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    Instance *s = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) { case 0: v[i] = s->count % 2; break; case 1: v[i] = s->bi; break;
                         case 2: v[i] = !s->bi; break; default: return fmi2Error; }
    }
    return fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 1) return fmi2Error; ((Instance *)c)->bi = v[i]; }
    return fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; v[i] = ((Instance *)c)->label; }
    return fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return fmi2Error; }

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set) {
    Instance *s = c;
    if (t + h > s->stop_at + 1e-12) {
        s->terminated = 1; s->last_ok = t;
        s->cb.logger(s->cb.componentEnvironment, s->name, fmi2Discard, "info", "stop_at reached");
        return fmi2Discard;
    }
    long n = (long)(h / s->dt + 0.5); if (n < 1) n = 1;
    double dt = h / n;
    for (long i = 0; i < n; i++) s->x += dt * s->u;
    s->time = t + h; s->last_ok = s->time; s->count += 1;
    snprintf(s->label, sizeof s->label, "step %d", s->count);
    return fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real *v) {
    if (kind != fmi2LastSuccessfulTime) return fmi2Error;
    *v = ((Instance *)c)->last_ok; return fmi2OK;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Boolean *v) {
    if (kind != fmi2Terminated) return fmi2Error;
    *v = ((Instance *)c)->terminated; return fmi2OK;
}
