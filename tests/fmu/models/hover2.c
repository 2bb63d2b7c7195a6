/* A plant FMU of another tool, for the tests: the paper's eq. (2), a quadcopter
 * linearised about hover, as an FMI 2.0 Co-Simulation FMU written against the standard
 * headers. Over a step the inputs are held and the chains of integrators are integrated
 * exactly (polynomials in h). It fails on purpose like faulty2.c: from fault_at on, the
 * doStep does what fault says (1 null dereference, 2 abort(), 3 an endless loop,
 * 4 exit(3), 5 fmi2Error), after logging it.
 * Value references: 0..3 u1..u4; 4..15 x vx y vy z vz psi dpsi theta dtheta phi dphi;
 * 16 m, 17 g, 18 x0, 19 y0, 20 z0, 21 fault_at; Integer 0 fault. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

typedef struct {
    double u[4], s[12], m, g, x0, y0, z0, fault_at;
    int fault;
    fmi2CallbackFunctions cb;
    char name[64];
} Plant;

enum { X, VX, Y, VY, Z, VZ, PSI, DPSI, THETA, DTHETA, PHI, DPHI };

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return fmi2OK; }

static void reset(Plant *p) {
    memset(p->u, 0, sizeof p->u); memset(p->s, 0, sizeof p->s);
    p->m = 0.64; p->g = 9.81; p->x0 = p->y0 = p->z0 = 0; p->fault_at = 1e300; p->fault = 0;
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean log) {
    if (strcmp(guid, "{hover2-0000}") != 0) return NULL;
    Plant *p = calloc(1, sizeof(Plant));
    p->cb = *cb;
    strncpy(p->name, name, 63);
    reset(p);
    return p;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real stop) { return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Plant *p = c;
    p->s[X] = p->x0; p->s[Y] = p->y0; p->s[Z] = p->z0;
    return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { reset(c); return fmi2OK; }

static double *ref(Plant *p, fmi2ValueReference vr) {
    if (vr < 4) return &p->u[vr];
    if (vr < 16) return &p->s[vr - 4];
    switch (vr) { case 16: return &p->m; case 17: return &p->g; case 18: return &p->x0;
                  case 19: return &p->y0; case 20: return &p->z0; case 21: return &p->fault_at; }
    return NULL;
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) { double *q = ref(c, vr[i]); if (!q) return fmi2Error; v[i] = *q; }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) {
        double *q = ref(c, vr[i]);
        if (!q || (vr[i] >= 4 && vr[i] < 16)) return fmi2Error;
        *q = v[i];
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; v[i] = ((Plant *)c)->fault; }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; ((Plant *)c)->fault = v[i]; }
    return fmi2OK;
}

/* a chain p' = v, v' = k * a, a' = b, b' = w with w held: exact over h */
static void chain4(double *p, double *v, double *a, double *b, double k, double w, double h) {
    double h2 = h * h / 2, h3 = h2 * h / 3, h4 = h3 * h / 4;
    double p1 = *p + *v * h + k * (*a * h2 + *b * h3 + w * h4);
    double v1 = *v + k * (*a * h + *b * h2 + w * h3);
    double a1 = *a + *b * h + w * h2;
    *b += w * h; *a = a1; *v = v1; *p = p1;
}
static void chain2(double *p, double *v, double w, double h) {
    *p += *v * h + w * h * h / 2; *v += w * h;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set) {
    Plant *p = c;
    if (p->fault && t + h > p->fault_at + 1e-12) {
        p->cb.logger(p->cb.componentEnvironment, p->name, fmi2Warning, "info",
                     "fault %d at t = %g", p->fault, t);
        switch (p->fault) {
        case 1: { volatile int *q = NULL; *q = 1; break; }
        case 2: abort();
        case 3: for (;;) { }
        case 4: exit(3);
        default: break;
        }
        return fmi2Error;
    }
    double *s = p->s;
    chain4(&s[X], &s[VX], &s[THETA], &s[DTHETA], -p->g, p->u[2], h);
    chain4(&s[Y], &s[VY], &s[PHI], &s[DPHI], p->g, p->u[3], h);
    chain2(&s[Z], &s[VZ], p->u[0] / p->m, h);
    chain2(&s[PSI], &s[DPSI], p->u[1], h);
    return fmi2OK;
}
