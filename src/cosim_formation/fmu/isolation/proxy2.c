/* The FMI 2.0 proxy: every function of the FMI 2.0 interface, forwarded to the host
 * process of the isolated FMU (proxy.h, host.c).
 *
 * One round trip per step: fmi2SetReal on inputs is kept here and sent with the next
 * call; fmi2DoStep returns the float outputs with its status, and fmi2GetReal of them is
 * served from that copy until a call may have changed them (an output that depends on
 * an input is fetched again once an input was set). fmi2GetTypesPlatform and
 * fmi2GetVersion answer here. When the host is gone every call returns fmi2Error
 * (cosim_proxy_failure says why), and fmi2FreeInstance frees what is left here.
 */
#include <stdarg.h>

#include "proxy.h"

typedef void (*logger2_t)(void *, const char *, int, const char *, const char *, ...);
typedef struct {
    logger2_t logger;
    void *allocate, *release, *step_finished;
    void *env;
} callbacks2;
typedef struct {
    int need, terminate, nominals, values, defined;
    double next;
} event_info2;

static void deliver2(proxy *p, int status, const char *name, const char *category,
                     const char *message) {
    ((logger2_t)p->logger)(p->env, name, status, category, "%s", message);
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT void *fmi2Instantiate(const char *name, int type, const char *guid, const char *res,
                             const callbacks2 *functions, int visible, int logging) {
    (void)res;  /* the host passes the isolated FMU's own resources */
    proxy *p = instantiating(F2_Instantiate, name, functions ? (void *)functions->logger : NULL,
                             functions ? functions->env : NULL, deliver2);
    if (!p) return NULL;
    put_str(&p->req, name);
    put_i32(&p->req, type);
    put_str(&p->req, guid);
    put_i32(&p->req, visible);
    put_i32(&p->req, logging);
    return instantiated(p, name, "fmi2Instantiate: the host process failed");
}

EXPORT void fmi2FreeInstance(void *c) { close_proxy(c, F2_FreeInstance); }

SETUP_CALLS(2, SetupExperiment, int)
PLAIN(2, EnterInitializationMode)
EXPORT int fmi2ExitInitializationMode(void *c) {
    return exit_initialization(c, F2_ExitInitializationMode);
}
PLAIN(2, Terminate)
PLAIN(2, Reset)

static int get_values(void *c, uint32_t id, const unsigned vr[], size_t n, void *values,
                      size_t size) {
    BEGIN(id, 1);
    put_u32(B, (uint32_t)n);
    put(B, vr, n * 4);
    return fetched(P, values, n * size);
}

static int set_values(void *c, uint32_t id, const unsigned vr[], size_t n, const void *values,
                      size_t size) {
    BEGIN(id, 0);
    put_u32(B, (uint32_t)n);
    put(B, vr, n * 4);
    put(B, values, n * size);
    return sent(P);
}

EXPORT int fmi2GetReal(void *c, const unsigned vr[], size_t n, double values[]) {
    ALIVE;
    if (from_cache(P, vr, n, values)) return 0;
    return get_values(c, F2_GetReal, vr, n, values, 8);
}
EXPORT int fmi2GetInteger(void *c, const unsigned vr[], size_t n, int values[]) {
    return get_values(c, F2_GetInteger, vr, n, values, 4);
}
EXPORT int fmi2GetBoolean(void *c, const unsigned vr[], size_t n, int values[]) {
    return get_values(c, F2_GetBoolean, vr, n, values, 4);
}
EXPORT int fmi2GetString(void *c, const unsigned vr[], size_t n, const char *values[]) {
    BEGIN(F2_GetString, 1);
    put_u32(B, (uint32_t)n);
    put(B, vr, n * 4);
    SEND;
    int s = status_of(P);
    for (size_t i = 0; i < n; i++) values[i] = get_str(R);  /* valid until the next call */
    return R->bad ? 3 : s;
}
EXPORT int fmi2SetReal(void *c, const unsigned vr[], size_t n, const double values[]) {
    ALIVE;
    if (keep_inputs(P, vr, n, values)) return 0;
    return set_values(c, F2_SetReal, vr, n, values, 8);
}
EXPORT int fmi2SetInteger(void *c, const unsigned vr[], size_t n, const int values[]) {
    return set_values(c, F2_SetInteger, vr, n, values, 4);
}
EXPORT int fmi2SetBoolean(void *c, const unsigned vr[], size_t n, const int values[]) {
    return set_values(c, F2_SetBoolean, vr, n, values, 4);
}
EXPORT int fmi2SetString(void *c, const unsigned vr[], size_t n, const char *const values[]) {
    BEGIN(F2_SetString, 0);
    put_u32(B, (uint32_t)n);
    put(B, vr, n * 4);
    for (size_t i = 0; i < n; i++) put_str(B, values[i]);
    return sent(P);
}

STATE_FUNCTIONS(2, FMUstate, DeSerialize, char)
EXPORT int fmi2GetDirectionalDerivative(void *c, const unsigned unknown[], size_t nu,
                                        const unsigned known[], size_t nk,
                                        const double dv_known[], double dv_unknown[]) {
    BEGIN(F2_GetDirectionalDerivative, 1);
    put_u32(B, (uint32_t)nu); put(B, unknown, nu * 4);
    put_u32(B, (uint32_t)nk); put(B, known, nk * 4);
    put(B, dv_known, nk * 8);
    return fetched(P, dv_unknown, nu * 8);
}

/* --- Model Exchange ----------------------------------------------------------------------- */
PLAIN(2, EnterEventMode)
EXPORT int fmi2NewDiscreteStates(void *c, event_info2 *info) {
    BEGIN(F2_NewDiscreteStates, 0);
    SEND;
    int s = status_of(P);
    info->need = get_i32(R); info->terminate = get_i32(R); info->nominals = get_i32(R);
    info->values = get_i32(R); info->defined = get_i32(R); info->next = get_f64(R);
    return R->bad ? 3 : s;
}
PLAIN(2, EnterContinuousTimeMode)
EXPORT int fmi2CompletedIntegratorStep(void *c, int no_set, int *enter, int *terminate) {
    BEGIN(F2_CompletedIntegratorStep, 0);
    put_i32(B, no_set);
    SEND;
    int s = status_of(P);
    int e = get_i32(R), t = get_i32(R);
    if (enter) *enter = e;
    if (terminate) *terminate = t;
    return R->bad ? 3 : s;
}
KEPT_CALLS(2, put_u32)
GET_ARRAY(2, GetDerivatives)
GET_ARRAY(2, GetEventIndicators)
GET_ARRAY(2, GetContinuousStates)
GET_ARRAY(2, GetNominalsOfContinuousStates)

/* --- Co-Simulation -------------------------------------------------------------------------- */
EXPORT int fmi2SetRealInputDerivatives(void *c, const unsigned vr[], size_t n, const int order[],
                                       const double values[]) {
    BEGIN(F2_SetRealInputDerivatives, 0);
    put_u32(B, (uint32_t)n); put(B, vr, n * 4); put(B, order, n * 4); put(B, values, n * 8);
    return sent(P);
}
EXPORT int fmi2GetRealOutputDerivatives(void *c, const unsigned vr[], size_t n,
                                        const int order[], double values[]) {
    BEGIN(F2_GetRealOutputDerivatives, 1);
    put_u32(B, (uint32_t)n); put(B, vr, n * 4); put(B, order, n * 4);
    return fetched(P, values, n * 8);
}
static void step_request(void *c, double t, double h, int no_set) {
    begin(P, F2_DoStep, 0);
    put_f64(B, t); put_f64(B, h); put_i32(B, no_set);
}
EXPORT int fmi2DoStep(void *c, double t, double h, int no_set) {
    ALIVE;
    if (do_step(c, t, h, no_set)) return 3;
    int s = status_of(P);
    take_fill(P);
    return s;
}
PLAIN(2, CancelStep)

static int status_call(void *c, uint32_t id, int kind) {
    BEGIN(id, 1);
    put_i32(B, kind);
    return sent(P);
}
/* fmi2Get<KIND>Status: the value, of C type TYPE, read by GET */
#define STATUS(KIND, TYPE, GET)                                                              \
    EXPORT int fmi2Get##KIND##Status(void *c, int kind, TYPE *value) {                       \
        int s = status_call(c, F2_Get##KIND##Status, kind);                                  \
        if (c && !P->dead) *value = GET(R);                                                  \
        return s;                                                                            \
    }
STATUS(, int, get_i32)
STATUS(Real, double, get_f64)
STATUS(Integer, int, get_i32)
STATUS(Boolean, int, get_i32)
STATUS(String, const char *, get_str)
