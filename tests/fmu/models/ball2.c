/* A bouncing ball, FMI 2.0 Model Exchange only, written for the tests against the standard
 * headers: h' = v, v' = -g; the event indicator is h; at an impact (h <= 0 going down)
 * v = -e v and h = 0 (a state event, counted in bounces). At t_kick (a time event) v += dv.
 * Value references: Real 0 h, 1 der(h), 2 v, 3 der(v), 4 g, 5 e, 6 h0, 7 t_kick, 8 dv,
 * 9 u (an input added to v'); Integer 0 bounces. */
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

typedef struct {
    double time, h, v, g, e, h0, t_kick, dv, u;
    int bounces, kicked;
    fmi2CallbackFunctions cb;
    char name[64];
} Ball;

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return fmi2OK; }

static void defaults(Ball *b) {
    b->time = 0; b->g = 9.81; b->e = 0.7; b->h0 = 1.0; b->t_kick = 1e300; b->dv = 0; b->u = 0;
    b->h = b->h0; b->v = 0; b->bounces = 0; b->kicked = 0;
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean log) {
    if (type != fmi2ModelExchange || strcmp(guid, "{ball2-0000}") != 0) return NULL;
    Ball *b = calloc(1, sizeof(Ball));
    b->cb = *cb; strncpy(b->name, name, 63);
    defaults(b);
    return b;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real stop) { ((Ball *)c)->time = t0; return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { Ball *b = c; b->h = b->h0; b->v = 0; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { defaults(c); return fmi2OK; }

static double *ref(Ball *b, fmi2ValueReference vr) {
    switch (vr) { case 0: return &b->h; case 2: return &b->v; case 4: return &b->g;
                  case 5: return &b->e; case 6: return &b->h0; case 7: return &b->t_kick;
                  case 8: return &b->dv; case 9: return &b->u; default: return NULL; }
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Ball *b = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 1) { v[i] = b->v; continue; }
        if (vr[i] == 3) { v[i] = -b->g + b->u; continue; }
        double *p = ref(b, vr[i]); if (!p) return fmi2Error; v[i] = *p;
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Ball *b = c;
    for (size_t i = 0; i < n; i++) { double *p = ref(b, vr[i]); if (!p || vr[i] == 0 || vr[i] == 2) return fmi2Error; *p = v[i]; }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; v[i] = ((Ball *)c)->bounces; }
    return fmi2OK;
}
fmi2Status fmi2EnterEventMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Ball *b = c;
    info->newDiscreteStatesNeeded = fmi2False; info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False; info->valuesOfContinuousStatesChanged = fmi2False;
    if (b->h <= 0 && b->v < 0) {
        b->h = 0; b->v = -b->e * b->v; b->bounces += 1;
        info->valuesOfContinuousStatesChanged = fmi2True;
    }
    if (!b->kicked && b->time >= b->t_kick - 1e-12) {
        b->v += b->dv; b->kicked = 1; info->valuesOfContinuousStatesChanged = fmi2True;
    }
    info->nextEventTimeDefined = !b->kicked && b->t_kick < 1e299;
    info->nextEventTime = b->t_kick;
    return fmi2OK;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noset, fmi2Boolean *enter, fmi2Boolean *term) {
    *enter = fmi2False; *term = fmi2False; return fmi2OK;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Ball *)c)->time = t; return fmi2OK; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Ball *b = c; if (nx != 2) return fmi2Error; b->h = x[0]; b->v = x[1]; return fmi2OK;
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Ball *b = c; if (nx != 2) return fmi2Error; x[0] = b->h; x[1] = b->v; return fmi2OK;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Ball *b = c; if (nx != 2) return fmi2Error; dx[0] = b->v; dx[1] = -b->g + b->u; return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    if (nz != 1) return fmi2Error; z[0] = ((Ball *)c)->h; return fmi2OK;
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) x[i] = 1.0;
    return fmi2OK;
}
