/* The FMI 3.0 twin of faulty2.c, written for the tests against the standard headers:
 * x' = u; level (Float64) and counter (Int32) start at 1 and go up by 1 at every whole
 * second; the doStep in which counter reaches stop_count sets terminateSimulation, with
 * lastSuccessfulTime at the end of the step (the step completed, status ok). From
 * fault_at on, doStep does what fault says instead of stepping (1 null dereference,
 * 2 abort, 3 loops for ever, 4 exit(3), 5 returns fmi3Error), after logging it.
 * Every 10 steps it logs "<n> steps done"; fmi3Terminate logs "terminated". Value references: 0 time, 1 u, 2 x, 3 level,
 * 4 fault_at, 5 stop_count, 6 counter, 7 fault. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include "fmi3Functions.h"

typedef struct {
    double u, x, level, fault_at, stop_count, t;
    int counter, fault, steps;
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
} Instance;

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    Instance *s = (Instance *)c;  /* says what it was given, for the isolation tests */
    char text[128];
    snprintf(text, sizeof text, "debug logging %s, %d categories, the last %s", on ? "on" : "off",
             (int)n, n ? cat[n - 1] : "-");
    if (s->log) s->log(s->env, fmi3OK, "info", text);
    return fmi3OK;
}

static void reset(Instance *s) {
    s->u = 0; s->x = 0; s->level = 1; s->fault_at = 1e300; s->stop_count = 1e300; s->t = 0;
    s->counter = 1; s->fault = 0; s->steps = 0;
}
static void say(Instance *s, fmi3Status status, const char *text) {
    if (s->log) s->log(s->env, status, "info", text);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res,
    fmi3Boolean visible, fmi3Boolean logging, fmi3Boolean eventMode, fmi3Boolean early,
    const fmi3ValueReference req[], size_t nreq, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback iu) {
    if (strcmp(token, "{faulty3-0000}") != 0) {
        if (log) log(env, fmi3Error, "error", "wrong instantiation token");
        return NULL;
    }
    Instance *s = calloc(1, sizeof(Instance));
    s->log = log; s->env = env;
    reset(s);
    return s;
}
void fmi3FreeInstance(fmi3Instance c) { free(c); }
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol,
    fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 stop) {
    Instance *s = c;
    s->t = t0; s->counter = 1 + (int)floor(t0 + 1e-9); s->level = s->counter; return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { say(c, fmi3OK, "terminated"); return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { reset(c); return fmi3OK; }

static double *ref(Instance *s, fmi3ValueReference vr) {
    switch (vr) { case 0: return &s->t; case 1: return &s->u; case 2: return &s->x;
                  case 3: return &s->level; case 4: return &s->fault_at;
                  case 5: return &s->stop_count; default: return NULL; }
}
fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 v[], size_t nv) {
    if (nv != nvr) return fmi3Error;
    for (size_t i = 0; i < nvr; i++) { double *p = ref(c, vr[i]); if (!p) return fmi3Error; v[i] = *p; }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 v[], size_t nv) {
    if (nv != nvr) return fmi3Error;
    for (size_t i = 0; i < nvr; i++) {
        double *p = ref(c, vr[i]);
        if (!p || vr[i] == 0 || vr[i] == 2 || vr[i] == 3) return fmi3Error;
        *p = v[i];
    }
    return fmi3OK;
}
fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 v[], size_t nv) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == 6) v[i] = s->counter; else if (vr[i] == 7) v[i] = s->fault; else return fmi3Error;
    }
    return fmi3OK;
}
fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 v[], size_t nv) {
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 7) return fmi3Error; ((Instance *)c)->fault = v[i]; }
    return fmi3OK;
}
fmi3Status fmi3EnterStepMode(fmi3Instance c) { return fmi3OK; }

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noset,
    fmi3Boolean *event, fmi3Boolean *terminate, fmi3Boolean *early, fmi3Float64 *last) {
    Instance *s = c;
    char text[96];
    *event = fmi3False; *early = fmi3False; *terminate = fmi3False; *last = t;
    if (s->fault && t + h > s->fault_at + 1e-12) {
        snprintf(text, sizeof text, "fault %d at t = %g", s->fault, t);
        say(s, fmi3Warning, text);
        switch (s->fault) {
        case 1: { volatile int *p = NULL; *p = 1; break; }
        case 2: abort();
        case 3: for (;;) { }
        case 4: exit(3);
        default: break;
        }
        return fmi3Error;
    }
    s->x += h * s->u; s->t = t + h; s->steps += 1;
    s->counter = 1 + (int)floor(s->t + 1e-9); s->level = s->counter;
    *last = s->t;
    if (s->steps % 10 == 0) {
        snprintf(text, sizeof text, "%d steps done", s->steps);
        say(s, fmi3OK, text);
    }
    if (s->counter >= s->stop_count) {
        snprintf(text, sizeof text, "counter reached %d at t = %g: the simulation ends", s->counter, s->t);
        say(s, fmi3OK, text);
        *terminate = fmi3True;
    }
    return fmi3OK;
}

typedef struct { double x, level, t; int counter, steps; } Saved;
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state) {
    Instance *s = c;
    Saved *v = *state ? (Saved *)*state : malloc(sizeof(Saved));
    v->x = s->x; v->level = s->level; v->t = s->t; v->counter = s->counter; v->steps = s->steps;
    *state = v; return fmi3OK;
}
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) {
    Instance *s = c; Saved *v = state;
    s->x = v->x; s->level = v->level; s->t = v->t; s->counter = v->counter; s->steps = v->steps;
    return fmi3OK;
}
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state) { free(*state); *state = NULL; return fmi3OK; }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size) { *size = sizeof(Saved); return fmi3OK; }
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte bytes[], size_t size) {
    if (size != sizeof(Saved)) return fmi3Error;
    memcpy(bytes, state, sizeof(Saved)); return fmi3OK;
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte bytes[], size_t size, fmi3FMUState *state) {
    if (size != sizeof(Saved)) return fmi3Error;
    Saved *v = malloc(sizeof(Saved)); memcpy(v, bytes, sizeof(Saved)); *state = v; return fmi3OK;
}
