/* A quadcopter plant in its own names and the aerospace sign convention, FMI 2.0 Model
 * Exchange only, written for the tests against the standard headers. Pitch and roll are of
 * opposite sign to the paper's theta and phi; north is in cm; alt = z + 10 m.
 * States (value references 0..11): north_cm, v_north, east, v_east, alt, v_up, yaw,
 * yaw_rate, pitch, pitch_rate, roll, roll_rate; their derivatives 12..23; inputs 24 thrust
 * (N, the deviation from hover thrust), 25 yaw_acc, 26 pitch_acc, 27 roll_acc (rad/s^2);
 * parameters 28 mass, 29 grav, 30 north0_cm, 31 east0, 32 alt0. With a = thrust/mass + grav:
 * v_north' = a sin(pitch), v_east' = -a cos(pitch) sin(roll), v_up' = a cos(pitch) cos(roll)
 * - grav, north_cm' = 100 v_north. Compiled with -DSTOP_AT=T it asks to end the simulation
 * at its first integrator step at or after T. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

#define NX 12
#ifndef STOP_AT
#define STOP_AT 1e300  /* from this time on the FMU asks to end the simulation */
#endif
typedef struct { double time, x[NX], u[4], p[5]; } Aero;

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return fmi2OK; }

static void defaults(Aero *a) {
    memset(a, 0, sizeof *a);
    a->p[0] = 1.0; a->p[1] = 9.81; a->p[4] = 10.0; a->x[4] = 10.0;
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean log) {
    if (type != fmi2ModelExchange || strcmp(guid, "{aero2-0000}") != 0) return NULL;
    Aero *a = calloc(1, sizeof(Aero)); defaults(a); return a;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real stop) { ((Aero *)c)->time = t0; return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Aero *a = c;
    for (int i = 0; i < NX; i++) a->x[i] = 0;
    a->x[0] = a->p[2]; a->x[2] = a->p[3]; a->x[4] = a->p[4];
    return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { defaults(c); return fmi2OK; }

static void derivatives(const Aero *s, double dx[NX]) {
    const double *x = s->x;
    double acc = s->u[0] / s->p[0] + s->p[1];
    dx[0] = 100.0 * x[1];
    dx[1] = acc * sin(x[8]);
    dx[2] = x[3];
    dx[3] = -acc * cos(x[8]) * sin(x[10]);
    dx[4] = x[5];
    dx[5] = acc * cos(x[8]) * cos(x[10]) - s->p[1];
    dx[6] = x[7]; dx[7] = s->u[1];
    dx[8] = x[9]; dx[9] = s->u[2];
    dx[10] = x[11]; dx[11] = s->u[3];
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Aero *a = c; double dx[NX]; derivatives(a, dx);
    for (size_t i = 0; i < n; i++) {
        unsigned r = vr[i];
        if (r < 12) v[i] = a->x[r]; else if (r < 24) v[i] = dx[r - 12];
        else if (r < 28) v[i] = a->u[r - 24]; else if (r < 33) v[i] = a->p[r - 28];
        else return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Aero *a = c;
    for (size_t i = 0; i < n; i++) {
        unsigned r = vr[i];
        if (r >= 24 && r < 28) a->u[r - 24] = v[i]; else if (r >= 28 && r < 33) a->p[r - 28] = v[i];
        else return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2EnterEventMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    memset(info, 0, sizeof *info); return fmi2OK;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noset, fmi2Boolean *enter, fmi2Boolean *term) {
    *enter = fmi2False; *term = ((Aero *)c)->time >= STOP_AT; return fmi2OK;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Aero *)c)->time = t; return fmi2OK; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    if (nx != NX) return fmi2Error; memcpy(((Aero *)c)->x, x, sizeof(double) * NX); return fmi2OK;
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    if (nx != NX) return fmi2Error; memcpy(x, ((Aero *)c)->x, sizeof(double) * NX); return fmi2OK;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    if (nx != NX) return fmi2Error; derivatives(c, dx); return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) { return nz == 0 ? fmi2OK : fmi2Error; }
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) x[i] = 1.0;
    return fmi2OK;
}
