/* The FMI 3.0 proxy: every function of the FMI 3.0 interface, forwarded to the host
 * process of the isolated FMU (proxy.h, host.c).
 *
 * As the FMI 2.0 proxy: fmi3SetFloat64 on scalar inputs is kept and sent with the next
 * call, fmi3DoStep returns the float outputs with its status and fmi3GetFloat64 of them
 * is served from that copy. fmi3GetVersion answers here. Not forwarded: the importer's
 * intermediate-update callback (the host passes none; early return is then the FMU's own
 * choice) and Scheduled Execution (fmi3InstantiateScheduledExecution returns NULL).
 */
#include <stdbool.h>

#include "proxy.h"

typedef void (*log3_t)(void *, int, const char *, const char *);

static void deliver3(proxy *p, int status, const char *name, const char *category,
                     const char *message) {
    (void)name;
    ((log3_t)p->logger)(p->env, status, category, message);
}

EXPORT const char *fmi3GetVersion(void) { return "3.0"; }

static void *instantiate(uint32_t id, const char *name, const char *token, bool visible,
                         bool logging, int cs, bool event_mode, bool early,
                         const uint32_t required[], size_t n_required, void *env, log3_t log) {
    proxy *p = instantiating(id, name, (void *)log, env, deliver3);
    if (!p) return NULL;
    put_str(&p->req, name);
    put_str(&p->req, token);
    put_u32(&p->req, visible);
    put_u32(&p->req, logging);
    if (cs) {
        put_u32(&p->req, event_mode);
        put_u32(&p->req, early);
        put_u32(&p->req, (uint32_t)n_required);
        put(&p->req, required, n_required * 4);
    }
    return instantiated(p, name, "the host process failed");
}

EXPORT void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *res,
                                         bool visible, bool logging, bool event_mode,
                                         bool early, const uint32_t required[],
                                         size_t n_required, void *env, log3_t log,
                                         void *intermediate_update) {
    (void)res;
    (void)intermediate_update;
    return instantiate(F3_InstantiateCoSimulation, name, token, visible, logging, 1, event_mode,
                       early, required, n_required, env, log);
}

EXPORT void *fmi3InstantiateModelExchange(const char *name, const char *token,
                                          const char *res, bool visible, bool logging,
                                          void *env, log3_t log) {
    (void)res;
    return instantiate(F3_InstantiateModelExchange, name, token, visible, logging, 0, false, false,
                       NULL, 0, env, log);
}

EXPORT void *fmi3InstantiateScheduledExecution(const char *name, const char *token,
                                               const char *res, bool visible, bool logging,
                                               void *env, log3_t log, void *clock_update,
                                               void *lock, void *unlock) {
    (void)res; (void)visible; (void)logging; (void)clock_update; (void)lock; (void)unlock;
    (void)token;
    if (log) log(env, 3, "error", "an isolated FMU offers no Scheduled Execution");
    (void)name;
    return NULL;
}

EXPORT void fmi3FreeInstance(void *c) { close_proxy(c, F3_FreeInstance); }

SETUP_CALLS(3, EnterInitializationMode, bool)
EXPORT int fmi3ExitInitializationMode(void *c) {
    return exit_initialization(c, F3_ExitInitializationMode);
}
PLAIN(3, EnterEventMode)
PLAIN(3, Terminate)
PLAIN(3, Reset)
PLAIN(3, EnterConfigurationMode)
PLAIN(3, ExitConfigurationMode)
PLAIN(3, EvaluateDiscreteStates)
PLAIN(3, EnterContinuousTimeMode)
PLAIN(3, EnterStepMode)

/* --- typed values --------------------------------------------------------------------------- */
static int get_typed(void *c, int type, const uint32_t vr[], size_t nvr, void *values,
                     size_t count) {
    BEGIN((uint32_t)(F3_Get + type), 1);
    put_u32(B, (uint32_t)nvr);
    put(B, vr, nvr * 4);
    put_u64(B, count);
    return fetched(P, values, count * TYPE_SIZE[type]);
}

static int set_typed(void *c, int type, const uint32_t vr[], size_t nvr, const void *values,
                     size_t count) {
    BEGIN((uint32_t)(F3_Set + type), 0);
    put_u32(B, (uint32_t)nvr);
    put(B, vr, nvr * 4);
    put_u64(B, count);
    put(B, values, count * TYPE_SIZE[type]);
    return sent(P);
}

#define TYPED(NAME, CTYPE, TYPE)                                                                \
    EXPORT int fmi3Get##NAME(void *c, const uint32_t vr[], size_t nvr, CTYPE values[],          \
                             size_t count) {                                                    \
        return get_typed(c, TYPE, vr, nvr, values, count);                                      \
    }                                                                                           \
    EXPORT int fmi3Set##NAME(void *c, const uint32_t vr[], size_t nvr, const CTYPE values[],    \
                             size_t count) {                                                    \
        return set_typed(c, TYPE, vr, nvr, values, count);                                      \
    }

TYPED(Float32, float, T_FLOAT32)
TYPED(Int8, int8_t, T_INT8)
TYPED(UInt8, uint8_t, T_UINT8)
TYPED(Int16, int16_t, T_INT16)
TYPED(UInt16, uint16_t, T_UINT16)
TYPED(Int32, int32_t, T_INT32)
TYPED(UInt32, uint32_t, T_UINT32)
TYPED(Int64, int64_t, T_INT64)
TYPED(UInt64, uint64_t, T_UINT64)
TYPED(Boolean, bool, T_BOOLEAN)

EXPORT int fmi3GetFloat64(void *c, const uint32_t vr[], size_t nvr, double values[], size_t count) {
    ALIVE;
    if (count == nvr && from_cache(P, vr, nvr, values)) return 0;
    return get_typed(c, T_FLOAT64, vr, nvr, values, count);
}
EXPORT int fmi3SetFloat64(void *c, const uint32_t vr[], size_t nvr, const double values[],
                          size_t count) {
    ALIVE;
    if (count == nvr && keep_inputs(P, vr, nvr, values)) return 0;
    return set_typed(c, T_FLOAT64, vr, nvr, values, count);
}

EXPORT int fmi3GetString(void *c, const uint32_t vr[], size_t nvr, const char *values[],
                         size_t count) {
    BEGIN(F3_GetString, 1);
    put_u32(B, (uint32_t)nvr); put(B, vr, nvr * 4); put_u64(B, count);
    SEND;
    int s = status_of(P);
    for (size_t i = 0; i < count; i++) values[i] = get_str(R);
    return R->bad ? 3 : s;
}
EXPORT int fmi3SetString(void *c, const uint32_t vr[], size_t nvr, const char *const values[],
                         size_t count) {
    BEGIN(F3_SetString, 0);
    put_u32(B, (uint32_t)nvr); put(B, vr, nvr * 4); put_u64(B, count);
    for (size_t i = 0; i < count; i++) put_str(B, values[i]);
    return sent(P);
}
EXPORT int fmi3GetBinary(void *c, const uint32_t vr[], size_t nvr, size_t sizes[],
                         const uint8_t *values[], size_t count) {
    BEGIN(F3_GetBinary, 1);
    put_u32(B, (uint32_t)nvr); put(B, vr, nvr * 4); put_u64(B, count);
    SEND;
    int s = status_of(P);
    for (size_t i = 0; i < count; i++) {
        sizes[i] = (size_t)get_u64(R);
        values[i] = take(R, sizes[i]);  /* valid until the next call */
    }
    return R->bad ? 3 : s;
}
EXPORT int fmi3SetBinary(void *c, const uint32_t vr[], size_t nvr, const size_t sizes[],
                         const uint8_t *const values[], size_t count) {
    BEGIN(F3_SetBinary, 0);
    put_u32(B, (uint32_t)nvr); put(B, vr, nvr * 4); put_u64(B, count);
    for (size_t i = 0; i < count; i++) {
        put_u64(B, sizes[i]);
        put(B, values[i], sizes[i]);
    }
    return sent(P);
}
EXPORT int fmi3GetClock(void *c, const uint32_t vr[], size_t nvr, bool values[]) {
    BEGIN(F3_GetClock, 1);
    put_u32(B, (uint32_t)nvr); put(B, vr, nvr * 4);
    return fetched(P, values, nvr);
}
EXPORT int fmi3SetClock(void *c, const uint32_t vr[], size_t nvr, const bool values[]) {
    BEGIN(F3_SetClock, 0);
    put_u32(B, (uint32_t)nvr); put(B, vr, nvr * 4); put(B, values, nvr);
    return sent(P);
}

/* --- dependencies, state, derivatives --------------------------------------------------------- */
EXPORT int fmi3GetNumberOfVariableDependencies(void *c, uint32_t vr, size_t *n) {
    BEGIN(F3_GetNumberOfVariableDependencies, 1);
    put_u32(B, vr);
    SEND;
    int s = status_of(P);
    *n = (size_t)get_u64(R);
    return R->bad ? 3 : s;
}
EXPORT int fmi3GetVariableDependencies(void *c, uint32_t dependent, size_t element_dependent[],
                                       uint32_t independents[], size_t element_independent[],
                                       int kinds[], size_t n) {
    BEGIN(F3_GetVariableDependencies, 1);
    put_u32(B, dependent);
    put_u64(B, n);
    SEND;
    int s = status_of(P);
    for (size_t i = 0; i < n; i++) element_dependent[i] = (size_t)get_u64(R);
    get_into(R, independents, n * 4);
    for (size_t i = 0; i < n; i++) element_independent[i] = (size_t)get_u64(R);
    get_into(R, kinds, n * 4);
    return R->bad ? 3 : s;
}
STATE_FUNCTIONS(3, FMUState, Deserialize, uint8_t)
static int derivative(void *c, uint32_t id, const uint32_t unknowns[], size_t nu,
                      const uint32_t knowns[], size_t nk, const double seed[], size_t nseed,
                      double sensitivity[], size_t nsens) {
    BEGIN(id, 1);
    put_u32(B, (uint32_t)nu); put(B, unknowns, nu * 4);
    put_u32(B, (uint32_t)nk); put(B, knowns, nk * 4);
    put_u64(B, nseed); put(B, seed, nseed * 8);
    put_u64(B, nsens);
    return fetched(P, sensitivity, nsens * 8);
}
EXPORT int fmi3GetDirectionalDerivative(void *c, const uint32_t unknowns[], size_t nu,
                                        const uint32_t knowns[], size_t nk,
                                        const double seed[], size_t nseed,
                                        double sensitivity[], size_t nsens) {
    return derivative(c, F3_GetDirectionalDerivative, unknowns, nu, knowns, nk, seed, nseed,
                      sensitivity, nsens);
}
EXPORT int fmi3GetAdjointDerivative(void *c, const uint32_t unknowns[], size_t nu,
                                    const uint32_t knowns[], size_t nk, const double seed[],
                                    size_t nseed, double sensitivity[], size_t nsens) {
    return derivative(c, F3_GetAdjointDerivative, unknowns, nu, knowns, nk, seed, nseed,
                      sensitivity, nsens);
}

/* --- clocks ------------------------------------------------------------------------------------ */
/* the four getters of intervals and shifts: n values (decimals or counters), then the
 * resolutions of a fraction, then the qualifiers of an interval */
static int get_clock(void *c, uint32_t id, const uint32_t vr[], size_t n, void *values,
                     uint64_t resolutions[], int qualifiers[]) {
    BEGIN(id, 1);
    put_u32(B, (uint32_t)n); put(B, vr, n * 4);
    SEND;
    int s = status_of(P);
    get_into(R, values, n * 8);
    if (id == F3_GetIntervalFraction || id == F3_GetShiftFraction)
        get_into(R, resolutions, n * 8);
    if (id == F3_GetIntervalDecimal || id == F3_GetIntervalFraction)
        get_into(R, qualifiers, n * 4);
    return R->bad ? 3 : s;
}
EXPORT int fmi3GetIntervalDecimal(void *c, const uint32_t vr[], size_t n, double intervals[],
                                  int qualifiers[]) {
    return get_clock(c, F3_GetIntervalDecimal, vr, n, intervals, NULL, qualifiers);
}
EXPORT int fmi3GetIntervalFraction(void *c, const uint32_t vr[], size_t n, uint64_t counters[],
                                   uint64_t resolutions[], int qualifiers[]) {
    return get_clock(c, F3_GetIntervalFraction, vr, n, counters, resolutions, qualifiers);
}
EXPORT int fmi3GetShiftDecimal(void *c, const uint32_t vr[], size_t n, double shifts[]) {
    return get_clock(c, F3_GetShiftDecimal, vr, n, shifts, NULL, NULL);
}
EXPORT int fmi3GetShiftFraction(void *c, const uint32_t vr[], size_t n, uint64_t counters[],
                                uint64_t resolutions[]) {
    return get_clock(c, F3_GetShiftFraction, vr, n, counters, resolutions, NULL);
}
static int set_decimal(void *c, uint32_t id, const uint32_t vr[], size_t n, const double v[]) {
    BEGIN(id, 0);
    put_u32(B, (uint32_t)n); put(B, vr, n * 4); put(B, v, n * 8);
    return sent(P);
}
static int set_fraction(void *c, uint32_t id, const uint32_t vr[], size_t n, const uint64_t a[],
                        const uint64_t b[]) {
    BEGIN(id, 0);
    put_u32(B, (uint32_t)n); put(B, vr, n * 4); put(B, a, n * 8); put(B, b, n * 8);
    return sent(P);
}
EXPORT int fmi3SetIntervalDecimal(void *c, const uint32_t vr[], size_t n, const double v[]) {
    return set_decimal(c, F3_SetIntervalDecimal, vr, n, v);
}
EXPORT int fmi3SetShiftDecimal(void *c, const uint32_t vr[], size_t n, const double v[]) {
    return set_decimal(c, F3_SetShiftDecimal, vr, n, v);
}
EXPORT int fmi3SetIntervalFraction(void *c, const uint32_t vr[], size_t n, const uint64_t a[],
                                   const uint64_t b[]) {
    return set_fraction(c, F3_SetIntervalFraction, vr, n, a, b);
}
EXPORT int fmi3SetShiftFraction(void *c, const uint32_t vr[], size_t n, const uint64_t a[],
                                const uint64_t b[]) {
    return set_fraction(c, F3_SetShiftFraction, vr, n, a, b);
}
EXPORT int fmi3ActivateModelPartition(void *c, uint32_t clock, double when) {
    BEGIN(F3_ActivateModelPartition, 0);
    put_u32(B, clock); put_f64(B, when);
    return sent(P);
}

/* --- events and Model Exchange ------------------------------------------------------------------ */
EXPORT int fmi3UpdateDiscreteStates(void *c, bool *need, bool *terminate, bool *nominals,
                                    bool *values, bool *defined, double *next) {
    BEGIN(F3_UpdateDiscreteStates, 0);
    SEND;
    int s = status_of(P);
    bool a = get_u32(R), b = get_u32(R), d = get_u32(R), e = get_u32(R), f = get_u32(R);
    double g = get_f64(R);
    if (need) *need = a;
    if (terminate) *terminate = b;
    if (nominals) *nominals = d;
    if (values) *values = e;
    if (defined) *defined = f;
    if (next) *next = g;
    return R->bad ? 3 : s;
}
EXPORT int fmi3CompletedIntegratorStep(void *c, bool no_set, bool *enter, bool *terminate) {
    BEGIN(F3_CompletedIntegratorStep, 0);
    put_u32(B, no_set);
    SEND;
    int s = status_of(P);
    bool e = get_u32(R), t = get_u32(R);
    if (enter) *enter = e;
    if (terminate) *terminate = t;
    return R->bad ? 3 : s;
}
KEPT_CALLS(3, put_u64)
GET_ARRAY(3, GetContinuousStateDerivatives)
GET_ARRAY(3, GetEventIndicators)
GET_ARRAY(3, GetContinuousStates)
GET_ARRAY(3, GetNominalsOfContinuousStates)
static int count_call(void *c, uint32_t id, size_t *n) {
    BEGIN(id, 1);
    SEND;
    int s = status_of(P);
    *n = (size_t)get_u64(R);
    return R->bad ? 3 : s;
}
EXPORT int fmi3GetNumberOfEventIndicators(void *c, size_t *n) {
    return count_call(c, F3_GetNumberOfEventIndicators, n);
}
EXPORT int fmi3GetNumberOfContinuousStates(void *c, size_t *n) {
    return count_call(c, F3_GetNumberOfContinuousStates, n);
}

/* --- Co-Simulation ------------------------------------------------------------------------------- */
EXPORT int fmi3GetOutputDerivatives(void *c, const uint32_t vr[], size_t nvr,
                                    const int32_t orders[], double values[], size_t count) {
    BEGIN(F3_GetOutputDerivatives, 1);
    put_u32(B, (uint32_t)nvr); put(B, vr, nvr * 4); put(B, orders, nvr * 4); put_u64(B, count);
    return fetched(P, values, count * 8);
}
static void step_request(void *c, double t, double h, int no_set) {
    begin(P, F3_DoStep, 0);
    put_f64(B, t); put_f64(B, h); put_u32(B, (uint32_t)no_set);
}
EXPORT int fmi3DoStep(void *c, double t, double h, bool no_set, bool *event, bool *terminate,
                      bool *early, double *last) {
    ALIVE;
    if (do_step(c, t, h, no_set)) return 3;
    int s = status_of(P);
    bool a = get_u32(R), b = get_u32(R), d = get_u32(R);
    double l = get_f64(R);
    if (event) *event = a;
    if (terminate) *terminate = b;
    if (early) *early = d;
    if (last) *last = l;
    take_fill(P);
    return R->bad ? 3 : s;
}
