/* A bouncing ball, FMI 3.0 Model Exchange only, written for the tests against the standard
 * headers: h' = v, v' = -g; the event indicator is h; at an impact v = -e v, h = 0 (a state
 * event). After max_bounces impacts the FMU asks to end the simulation.
 * Value references: 0 time, 1 h, 2 der(h), 3 v, 4 der(v), 5 g, 6 e (Float64);
 * 7 bounces, 8 max_bounces (Int32). */
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"

typedef struct { double time, h, v, g, e; int bounces, max_bounces; } Ball;

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) { return fmi3OK; }

static void defaults(Ball *b) { memset(b, 0, sizeof *b); b->h = 1; b->g = 9.81; b->e = 0.7; b->max_bounces = 1000; }
fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res,
    fmi3Boolean visible, fmi3Boolean logging, fmi3InstanceEnvironment env, fmi3LogMessageCallback log) {
    if (strcmp(token, "{ball3-0000}") != 0) return NULL;
    Ball *b = calloc(1, sizeof(Ball)); defaults(b); return b;
}
void fmi3FreeInstance(fmi3Instance c) { free(c); }
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol, fmi3Float64 t0,
                                       fmi3Boolean sd, fmi3Float64 stop) { ((Ball *)c)->time = t0; return fmi3OK; }
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { defaults(c); return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 v[], size_t nv) {
    Ball *b = c;
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) { case 0: v[i] = b->time; break; case 1: v[i] = b->h; break; case 2: v[i] = b->v; break;
                         case 3: v[i] = b->v; break; case 4: v[i] = -b->g; break; case 5: v[i] = b->g; break;
                         case 6: v[i] = b->e; break; default: return fmi3Error; }
    }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 v[], size_t nv) {
    Ball *b = c;
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) { case 1: b->h = v[i]; break; case 3: b->v = v[i]; break; case 5: b->g = v[i]; break;
                         case 6: b->e = v[i]; break; default: return fmi3Error; }
    }
    return fmi3OK;
}
fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 v[], size_t nv) {
    Ball *b = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == 7) v[i] = b->bounces; else if (vr[i] == 8) v[i] = b->max_bounces; else return fmi3Error;
    }
    return fmi3OK;
}
fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 v[], size_t nv) {
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 8) return fmi3Error; ((Ball *)c)->max_bounces = v[i]; }
    return fmi3OK;
}
fmi3Status fmi3EnterEventMode(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *need, fmi3Boolean *term,
    fmi3Boolean *nominals, fmi3Boolean *values, fmi3Boolean *next_defined, fmi3Float64 *next) {
    Ball *b = c;
    *need = fmi3False; *term = fmi3False; *nominals = fmi3False; *values = fmi3False;
    *next_defined = fmi3False; *next = 0;
    if (b->h <= 0 && b->v < 0) { b->h = 0; b->v = -b->e * b->v; b->bounces += 1; *values = fmi3True; }
    *term = b->bounces >= b->max_bounces;
    return fmi3OK;
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noset, fmi3Boolean *enter, fmi3Boolean *term) {
    *enter = fmi3False; *term = fmi3False; return fmi3OK;
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { ((Ball *)c)->time = t; return fmi3OK; }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) {
    Ball *b = c; if (nx != 2) return fmi3Error; b->h = x[0]; b->v = x[1]; return fmi3OK;
}
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    Ball *b = c; if (nx != 2) return fmi3Error; x[0] = b->h; x[1] = b->v; return fmi3OK;
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) {
    Ball *b = c; if (nx != 2) return fmi3Error; dx[0] = b->v; dx[1] = -b->g; return fmi3OK;
}
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz) {
    if (nz != 1) return fmi3Error; z[0] = ((Ball *)c)->h; return fmi3OK;
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) x[i] = 1.0;
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) { *n = 1; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) { *n = 2; return fmi3OK; }
