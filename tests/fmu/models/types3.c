/* An FMI 3.0 Co-Simulation FMU of every FMI 3.0 type and of arrays, written for the tests
 * against the standard headers. After k steps (t = t0 + k*h):
 * x' = u (Float64), f32 = (float)t, i8 = (int8)(50k), u8 = (uint8)(100k), i16 = -1000k,
 * u16 = 1000k, i32 = -100000k, u32 = (uint32)(3e9 * k), i64 = 1e12 k - 3,
 * u64 = 2^64 - 1 - k, b = k odd, s = "step k, \"q\"", bin = {k, 0xab, 0x00},
 * e = k % 3 + 1, a[i][j] = 10 i + j + t (2x3), v[i] = (i + 1) x (n elements, n a
 * structural parameter), ko = 2 ki (Int32 feedthrough), bo = !bi. From stop_at on, doStep
 * sets terminateSimulation (the step itself completes). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"

#define NMAX 16
typedef struct {
    double u, x, t, stop_at;
    long long k;
    unsigned long long n;
    int ki, bi;
    char s[64];
    unsigned char bin[3];
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
} Instance;

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) { return fmi3OK; }

static void label(Instance *s) {
    snprintf(s->s, sizeof s->s, "step %lld, \"q\"", s->k);
    s->bin[0] = (unsigned char)s->k; s->bin[1] = 0xab; s->bin[2] = 0;
}
static void reset(Instance *s) {
    s->u = 0; s->x = 0; s->t = 0; s->stop_at = 1e300; s->k = 0; s->n = 3; s->ki = 0; s->bi = 0;
    label(s);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res,
    fmi3Boolean visible, fmi3Boolean logging, fmi3Boolean eventMode, fmi3Boolean early,
    const fmi3ValueReference req[], size_t nreq, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback iu) {
    if (strcmp(token, "{types3-0000}") != 0) {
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
    ((Instance *)c)->t = t0; return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { reset(c); return fmi3OK; }

#define BAD(s, msg) do { if ((s)->log) (s)->log((s)->env, fmi3Error, "error", msg); return fmi3Error; } while (0)

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 v[], size_t nv) {
    Instance *s = c; size_t j = 0;
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
        case 0: v[j++] = s->t; break;
        case 1: v[j++] = s->u; break;
        case 2: v[j++] = s->x; break;
        case 16: for (int a = 0; a < 2; a++) for (int b = 0; b < 3; b++) v[j++] = 10 * a + b + s->t; break;
        case 18: for (unsigned long long a = 0; a < s->n; a++) v[j++] = (a + 1) * s->x; break;
        case 23: v[j++] = s->stop_at; break;
        default: BAD(s, "no Float64 with this value reference");
        }
    }
    return j == nv ? fmi3OK : fmi3Error;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 v[], size_t nv) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == 1) s->u = v[i]; else if (vr[i] == 23) s->stop_at = v[i];
        else BAD(s, "this Float64 cannot be set");
    }
    return fmi3OK;
}
#define GETTER(T, CT, VR, EXPR) \
fmi3Status fmi3Get##T(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, CT v[], size_t nv) { \
    Instance *s = c; \
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != VR) BAD(s, "no " #T " with this value reference"); v[i] = (CT)(EXPR); } \
    return fmi3OK; }
GETTER(Float32, fmi3Float32, 3, s->t)
GETTER(Int8, fmi3Int8, 4, 50 * s->k)
GETTER(UInt8, fmi3UInt8, 5, 100 * s->k)
GETTER(Int16, fmi3Int16, 6, -1000 * s->k)
GETTER(UInt16, fmi3UInt16, 7, 1000 * s->k)
GETTER(UInt32, fmi3UInt32, 9, 3000000000ULL * (unsigned long long)s->k)
fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 v[], size_t nv) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == 8) v[i] = (fmi3Int32)(-100000 * s->k);
        else if (vr[i] == 19) v[i] = s->ki;
        else if (vr[i] == 20) v[i] = 2 * s->ki;
        else BAD(s, "no Int32 with this value reference");
    }
    return fmi3OK;
}
fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 v[], size_t nv) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 19) BAD(s, "this Int32 cannot be set"); s->ki = v[i]; }
    return fmi3OK;
}
fmi3Status fmi3GetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int64 v[], size_t nv) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == 10) v[i] = 1000000000000LL * s->k - 3;
        else if (vr[i] == 15) v[i] = s->k % 3 + 1;   /* the enumeration */
        else BAD(s, "no Int64 with this value reference");
    }
    return fmi3OK;
}
fmi3Status fmi3GetUInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 v[], size_t nv) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == 11) v[i] = 18446744073709551615ULL - (unsigned long long)s->k;
        else if (vr[i] == 17) v[i] = s->n;
        else BAD(s, "no UInt64 with this value reference");
    }
    return fmi3OK;
}
fmi3Status fmi3SetUInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 v[], size_t nv) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != 17 || v[i] < 1 || v[i] > NMAX) BAD(s, "n must be 1..16");
        s->n = v[i];
    }
    return fmi3OK;
}
fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean v[], size_t nv) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == 12) v[i] = s->k % 2; else if (vr[i] == 21) v[i] = s->bi;
        else if (vr[i] == 22) v[i] = !s->bi; else BAD(s, "no Boolean with this value reference");
    }
    return fmi3OK;
}
fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean v[], size_t nv) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 21) BAD(s, "this Boolean cannot be set"); s->bi = v[i]; }
    return fmi3OK;
}
fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String v[], size_t nv) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 13) BAD(s, "no String with this value reference"); v[i] = s->s; }
    return fmi3OK;
}
fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t sizes[],
                         fmi3Binary v[], size_t nv) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != 14) BAD(s, "no Binary with this value reference");
        v[i] = s->bin; sizes[i] = 3;
    }
    return fmi3OK;
}
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noset,
    fmi3Boolean *event, fmi3Boolean *terminate, fmi3Boolean *early, fmi3Float64 *last) {
    Instance *s = c;
    s->x += h * s->u; s->t = t + h; s->k += 1; label(s);
    *event = fmi3False; *early = fmi3False; *last = s->t;
    *terminate = s->t >= s->stop_at - 1e-12;
    if (*terminate && s->log) s->log(s->env, fmi3OK, "info", "stop_at reached");
    return fmi3OK;
}
