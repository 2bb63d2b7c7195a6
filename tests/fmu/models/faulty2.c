/* An FMI 2.0 Co-Simulation FMU that fails on purpose, written for the tests against the
 * standard headers: x' = u, and a stair like the Modelica Reference FMUs' Stair: level
 * (Real) and counter (Integer) start at 1 and go up by 1 at every whole second; when
 * counter reaches stop_count (default 1e300: never), the doStep that reached it returns
 * fmi2Discard with fmi2Terminated true and fmi2LastSuccessfulTime at the end of the step
 * (the step completed). From fault_at on (the doStep from t with t + h > fault_at), the
 * doStep does what fault says instead of stepping: 1 dereferences a null pointer, 2
 * calls abort(), 3 loops for ever, 4 calls exit(3), 5 returns fmi2Error; it logs
 * "fault <n> at t = <t>" first. fmi2Terminate logs "terminated". A message logged by the
 * FMU carries a printf format ("%d steps done" with its count) to show it crosses whole.
 * Value references: Real 0 u, 1 x, 2 level, 3 fault_at, 4 stop_count; Integer 0 counter,
 * 1 fault. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include "fmi2Functions.h"

typedef struct {
    double u, x, level, fault_at, stop_count, time, last_ok;
    int counter, fault, terminated, steps;
    fmi2CallbackFunctions cb;
    char name[64];
} Instance;

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    Instance *s = (Instance *)c;  /* says what it was given, for the isolation tests */
    s->cb.logger(s->cb.componentEnvironment, s->name, fmi2OK, "info",
                 "debug logging %s, %d categories, the last %s", on ? "on" : "off", (int)n,
                 n ? cat[n - 1] : "-");
    return fmi2OK;
}

static void reset(Instance *s) {
    s->u = 0; s->x = 0; s->level = 1; s->fault_at = 1e300; s->stop_count = 1e300;
    s->time = 0; s->last_ok = 0; s->counter = 1; s->fault = 0; s->terminated = 0;
    s->steps = 0;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean log) {
    if (strcmp(guid, "{faulty2-0000}") != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "error", "wrong GUID %s", guid);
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
    Instance *s = c;
    s->time = t0; s->last_ok = t0; s->counter = 1 + (int)floor(t0 + 1e-9); s->level = s->counter;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *s = c;
    s->cb.logger(s->cb.componentEnvironment, s->name, fmi2OK, "info", "terminated");
    return fmi2OK;
}
fmi2Status fmi2Reset(fmi2Component c) { reset(c); return fmi2OK; }

static double *real_ref(Instance *s, fmi2ValueReference vr) {
    switch (vr) { case 0: return &s->u; case 1: return &s->x; case 2: return &s->level;
                  case 3: return &s->fault_at; case 4: return &s->stop_count; default: return NULL; }
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) { double *p = real_ref(c, vr[i]); if (!p) return fmi2Error; v[i] = *p; }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) {
        double *p = real_ref(c, vr[i]);
        if (!p || vr[i] == 1 || vr[i] == 2) return fmi2Error;
        *p = v[i];
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Instance *s = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = s->counter; else if (vr[i] == 1) v[i] = s->fault; else return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 1) return fmi2Error; ((Instance *)c)->fault = v[i]; }
    return fmi2OK;
}

static void fault(Instance *s, double t) {
    s->cb.logger(s->cb.componentEnvironment, s->name, fmi2Warning, "info",
                 "fault %d at t = %g", s->fault, t);
    switch (s->fault) {
    case 1: { volatile int *p = NULL; *p = 1; break; }
    case 2: abort();
    case 3: for (;;) { }
    case 4: exit(3);
    default: break;
    }
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set) {
    Instance *s = c;
    if (s->fault && t + h > s->fault_at + 1e-12) {
        fault(s, t);
        return fmi2Error;
    }
    s->x += h * s->u;
    s->time = t + h; s->last_ok = s->time; s->steps += 1;
    s->counter = 1 + (int)floor(s->time + 1e-9); s->level = s->counter;
    if (s->steps % 10 == 0)
        s->cb.logger(s->cb.componentEnvironment, s->name, fmi2OK, "info", "%d steps done", s->steps);
    if (s->counter >= s->stop_count) {
        s->terminated = 1;
        s->cb.logger(s->cb.componentEnvironment, s->name, fmi2Discard, "info",
                     "counter reached %d at t = %g: the simulation ends", s->counter, s->time);
        return fmi2Discard;
    }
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

typedef struct { double x, level, time, last_ok; int counter, steps; } Saved;
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Instance *s = c;
    Saved *v = *state ? (Saved *)*state : malloc(sizeof(Saved));
    v->x = s->x; v->level = s->level; v->time = s->time; v->last_ok = s->last_ok;
    v->counter = s->counter; v->steps = s->steps;
    *state = v; return fmi2OK;
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    Instance *s = c; Saved *v = state;
    s->x = v->x; s->level = v->level; s->time = v->time; s->last_ok = v->last_ok;
    s->counter = v->counter; s->steps = v->steps; return fmi2OK;
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) { free(*state); *state = NULL; return fmi2OK; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) { *size = sizeof(Saved); return fmi2OK; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    if (size != sizeof(Saved)) return fmi2Error;
    memcpy(bytes, state, sizeof(Saved)); return fmi2OK;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    if (size != sizeof(Saved)) return fmi2Error;
    Saved *v = malloc(sizeof(Saved)); memcpy(v, bytes, sizeof(Saved)); *state = v; return fmi2OK;
}
