/* The host process of an isolated FMU: loads the FMU's own binary and makes the FMI calls
 * that its proxy (proxy2.c, proxy3.c) sends through the channel (channel.h).
 *
 *   cosim-fmu-host CONFIG      with the shared memory on file descriptor 3
 *
 * CONFIG is the proxy folder's cosim-proxy.conf (written by cosim_formation.fmu.isolation):
 * "version" 2 or 3, "library" the FMU's binary, "resources" its resource location (a file
 * URI for FMI 2.0, a path for FMI 3.0), "outputs" the value references of the float
 * outputs read after each step, and, for a binary that needs the symbols of a Python
 * interpreter (pythonfmu's), "preload" (libpython) and "env" NAME=VALUE lines.
 *
 * One instance per process. The host serves requests until the proxy frees the instance
 * (then it exits 0) or goes away (its parent changes: it exits 0 too). Whatever
 * the FMU does to the process (a signal, exit(), a loop that never ends) is the proxy's
 * to see and report; the host catches nothing, and writes no core file.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <signal.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include "channel.h"

#define HOST_SPIN 0.0  /* s of spinning for the next request before sleeping (config: host_spin) */

typedef struct {
    ch_head *sh;
    pid_t parent;
    uint32_t seq;
    ch_buf in, out;
    size_t out_off;
    int version;
    void *lib;
    void *instance;
    void *fn[FN_COUNT];
    char *library, *resources, *preload;
    uint32_t *outputs;
    size_t n_outputs;
    double *values;
    double spin;
} host;

static host H;

/* --- the log: records into the shared log area, handed over when it is full ---------- */
static int wait_request(void) {
    int status = 0;
    int r = ch_wait(&H.sh->req, H.seq + 1, &H.sh->host_waiting, H.spin, -1.0, -H.parent,
                    &status);
    if (r != CH_OK) _exit(0);  /* the proxy is gone */
    H.seq += 1;
    return (int)H.sh->req_kind;
}

static void reply(uint32_t kind, uint32_t len) {
    H.sh->rep_kind = kind;
    H.sh->rep_len = len;
    ch_post(&H.sh->rep, H.seq, &H.sh->proxy_waiting);
}

static void add_log(int status, const char *instance, const char *category, const char *text) {
    ch_log head;
    size_t room = H.sh->log_cap - sizeof head - 3;
    size_t name = instance ? strlen(instance) : 0, cat = category ? strlen(category) : 0;
    size_t msg = text ? strlen(text) : 0;
    if (name > 255) name = 255;
    if (cat > 255) cat = 255;
    if (name + cat + msg > room) msg = room - name - cat;
    size_t size = sizeof head + name + cat + msg + 3;
    size = (size + 7) & ~(size_t)7;
    uint32_t at = __atomic_load_n(&H.sh->log_len, __ATOMIC_ACQUIRE);
    if (at + size > H.sh->log_cap) {
        reply(KIND_LOG, 0);
        (void)wait_request();  /* REQ_CONTINUE, the area emptied */
        at = 0;
    }
    unsigned char *p = CH_LOGS(H.sh) + at;
    head.status = status;
    head.name_len = (uint32_t)name;
    head.category_len = (uint32_t)cat;
    head.message_len = (uint32_t)msg;
    memcpy(p, &head, sizeof head);
    p += sizeof head;
    memcpy(p, instance ? instance : "", name); p[name] = 0; p += name + 1;
    memcpy(p, category ? category : "", cat); p[cat] = 0; p += cat + 1;
    memcpy(p, text ? text : "", msg); p[msg] = 0;
    __atomic_store_n(&H.sh->log_len, at + (uint32_t)size, __ATOMIC_RELEASE);
}

/* FMI 2.0's logger formats its message, as an importer's own logger does */
static void logger2(void *env, const char *instance, int status, const char *category,
                    const char *message, ...) {
    va_list args, again;
    (void)env;
    va_start(args, message);
    va_copy(again, args);
    int n = message ? vsnprintf(NULL, 0, message, args) : 0;
    char *text = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (text) {
        if (message) vsnprintf(text, (size_t)n + 1, message, again); else text[0] = 0;
        add_log(status, instance, category, text);
        free(text);
    }
    va_end(again);
    va_end(args);
}

static char *instance_name;

static void logger3(void *env, int status, const char *category, const char *message) {
    (void)env;
    add_log(status, instance_name, category, message);
}

typedef struct {
    void *logger, *allocate, *release, *step_finished, *env;
} callbacks2;

static callbacks2 CALLBACKS2 = {(void *)logger2, (void *)calloc, (void *)free, NULL, NULL};

/* --- calls ---------------------------------------------------------------------------- */
#define IN (&H.in)
#define OUT (&H.out)
#define FN(id, type) ((type)H.fn[id])
typedef int (*s_v)(void *);

/* the float outputs after a step or initialisation: a flag, then the values */
static void fill(void) {
    int s = 3;
    if (H.n_outputs) {
        if (H.version == 2 && H.fn[F2_GetReal])
            s = FN(F2_GetReal, int (*)(void *, const uint32_t *, size_t, double *))(
                H.instance, H.outputs, H.n_outputs, H.values);
        else if (H.version == 3 && H.fn[F3_Get + T_FLOAT64])
            s = FN(F3_Get + T_FLOAT64, int (*)(void *, const uint32_t *, size_t, double *, size_t))(
                H.instance, H.outputs, H.n_outputs, H.values, H.n_outputs);
    }
    put_u32(OUT, s == 0);
    if (s == 0) put(OUT, H.values, H.n_outputs * 8);
}

/* the float inputs the proxy kept: set first, one call (then the calls it kept) */
static int pending(void) {
    uint32_t n = get_u32(IN);
    if (!n) return 0;
    const uint32_t *vr = take(IN, (size_t)n * 4);
    const double *v = take(IN, (size_t)n * 8);
    if (!vr || !v) return 3;
    if (H.version == 2) {
        if (!H.fn[F2_SetReal]) return 3;
        return FN(F2_SetReal, int (*)(void *, const uint32_t *, size_t, const double *))(
            H.instance, vr, n, v);
    }
    if (!H.fn[F3_Set + T_FLOAT64]) return 3;
    return FN(F3_Set + T_FLOAT64, int (*)(void *, const uint32_t *, size_t, const double *, size_t))(
        H.instance, vr, n, v, n);
}

static const uint32_t *vrs(uint32_t *n) {
    *n = get_u32(IN);
    return take(IN, (size_t)*n * 4);
}

static const char **strings(size_t n) {
    const char **s = calloc(n ? n : 1, sizeof *s);
    for (size_t i = 0; s && i < n; i++) s[i] = get_str(IN);
    return s;
}

/* load the FMU's binary and bind its functions: 0, or 3 with why in the log (`none`: it
 * lacks the instantiate function `id`) */
static int load(const char *name, int id, const char *none) {
    H.lib = dlopen(H.library, RTLD_NOW | RTLD_LOCAL);
    if (!H.lib && H.preload) {
        /* e.g. pythonfmu's binary, which expects the interpreter's symbols in the process */
        if (dlopen(H.preload, RTLD_NOW | RTLD_GLOBAL)) H.lib = dlopen(H.library, RTLD_NOW | RTLD_LOCAL);
    }
    if (!H.lib) {
        add_log(3, name, "error", dlerror());
        return 3;
    }
    for (size_t i = 0; i < FN_COUNT; i++)
        if (FN_NAMES[i]) H.fn[i] = dlsym(H.lib, FN_NAMES[i]);
    if (!H.fn[id]) {
        add_log(3, name, "error", none);
        return 3;
    }
    return 0;
}

/* the reply of a call whose results are `n` bytes at `v`, which it frees: -1 (written) */
static int reply_with(int s, void *v, size_t n) {
    put_i32(OUT, s);
    put(OUT, v, n);
    free(v);
    return -1;
}

/* the FMU state calls, of one shape in both versions; `op` is the call's place after
 * Get(FMUstate): Get, Set, Free, SerializedSize, Serialize, Deserialize */
static int state_call(int id, int op) {
    void *c = H.instance, *state = NULL;
    size_t size = 0;
    int s;
    switch (op) {
    case 0: case 2:  /* Get, Free */
        state = (void *)(uintptr_t)get_u64(IN);
        s = FN(id, int (*)(void *, void **))(c, &state);
        break;
    case 1:  /* Set */
        return FN(id, int (*)(void *, void *))(c, (void *)(uintptr_t)get_u64(IN));
    case 3:  /* SerializedSize */
        s = FN(id, int (*)(void *, void *, size_t *))(c, (void *)(uintptr_t)get_u64(IN), &size);
        put_i32(OUT, s);
        put_u64(OUT, size);
        return -1;
    case 4: {  /* Serialize */
        state = (void *)(uintptr_t)get_u64(IN);
        size = (size_t)get_u64(IN);
        uint8_t *bytes = calloc(size ? size : 1, 1);
        s = FN(id, int (*)(void *, void *, uint8_t *, size_t))(c, state, bytes, size);
        return reply_with(s, bytes, size);
    }
    case 5: {  /* Deserialize */
        size = (size_t)get_u64(IN);
        const uint8_t *bytes = take(IN, size);
        s = FN(id, int (*)(void *, const uint8_t *, size_t, void **))(c, bytes, size, &state);
        break;
    }
    default:
        return 3;
    }
    put_i32(OUT, s);  /* Get, Free, Deserialize: the state */
    put_u64(OUT, (uint64_t)(uintptr_t)state);
    return -1;
}

/* the Model Exchange calls of both versions that move a count (FMI 2.0: 32 bits, 3.0: 64)
 * of doubles: set them (SetContinuousStates), or read them back (the states, their
 * derivatives and nominals, the event indicators) */
static int doubles_call(int id) {
    size_t count = id < F3_InstantiateCoSimulation ? get_u32(IN) : (size_t)get_u64(IN);
    if (id == F2_SetContinuousStates || id == F3_SetContinuousStates)
        return FN(id, int (*)(void *, const double *, size_t))(H.instance, take(IN, count * 8),
                                                               count);
    double *x = calloc(count ? count : 1, 8);
    int s = FN(id, int (*)(void *, double *, size_t))(H.instance, x, count);
    return reply_with(s, x, count * 8);
}

/* one FMI call, of the host's FMI version (the other's ids are refused): its status, or
 * -1 when it wrote the reply */
static int call(int id) {
    uint32_t n, m;
    const uint32_t *vr, *vk;
    int s;
    void *c = H.instance;
    if ((id >= F3_InstantiateCoSimulation) != (H.version == 3)) return 3;
    if (id != F2_Instantiate && id != F3_InstantiateCoSimulation &&
        id != F3_InstantiateModelExchange && !H.fn[id])
        return 3;  /* the FMU lacks the function */
    if (id >= F3_Get && id < F3_Get + T_TYPES) {
        size_t size = TYPE_SIZE[id - F3_Get];
        vr = vrs(&n);
        size_t count = (size_t)get_u64(IN);
        void *v = calloc(count ? count : 1, size);
        s = FN(id, int (*)(void *, const uint32_t *, size_t, void *, size_t))(c, vr, n, v, count);
        return reply_with(s, v, count * size);
    }
    if (id >= F3_Set && id < F3_Set + T_TYPES) {
        size_t size = TYPE_SIZE[id - F3_Set];
        vr = vrs(&n);
        size_t count = (size_t)get_u64(IN);
        const void *v = take(IN, count * size);
        return FN(id, int (*)(void *, const uint32_t *, size_t, const void *, size_t))(
            c, vr, n, v, count);
    }
    switch (id) {
    case F2_Instantiate: {
        const char *name = get_str(IN);
        int type = get_i32(IN);
        const char *guid = get_str(IN);
        int visible = get_i32(IN), logging = get_i32(IN);
        if (load(name, F2_Instantiate, "the FMU's binary has no fmi2Instantiate")) return 3;
        H.instance = FN(F2_Instantiate, void *(*)(const char *, int, const char *, const char *,
                                                 const callbacks2 *, int, int))(
            name, type, guid, H.resources, &CALLBACKS2, visible, logging);
        return H.instance ? 0 : 3;
    }
    case F2_FreeInstance: case F3_FreeInstance:
        FN(id, void (*)(void *))(c);
        H.instance = NULL;
        return 0;
    case F2_SetDebugLogging: case F3_SetDebugLogging: {  /* fmi2Boolean is an int */
        int on = get_i32(IN);
        n = get_u32(IN);
        const char **cat = strings(n);
        if (id == F2_SetDebugLogging)
            s = FN(id, int (*)(void *, int, size_t, const char *const *))(c, on, n, cat);
        else
            s = FN(id, int (*)(void *, bool, size_t, const char *const *))(c, on != 0, n, cat);
        free(cat);
        return s;
    }
    case F2_SetupExperiment: case F3_EnterInitializationMode: {  /* the same arguments */
        int td = get_i32(IN);
        double tol = get_f64(IN), start = get_f64(IN);
        int sd = get_i32(IN);
        double stop = get_f64(IN);
        if (id == F2_SetupExperiment)
            return FN(id, int (*)(void *, int, double, double, int, double))(c, td, tol, start, sd, stop);
        return FN(id, int (*)(void *, bool, double, double, bool, double))(c, td != 0, tol, start,
                                                                             sd != 0, stop);
    }
    case F2_ExitInitializationMode: case F3_ExitInitializationMode:
        s = FN(id, s_v)(c);
        put_i32(OUT, s);
        if (s <= 1) fill(); else put_u32(OUT, 0);
        return -1;  /* the reply is written */
    case F2_EnterInitializationMode: case F2_Terminate: case F2_Reset: case F2_EnterEventMode:
    case F2_EnterContinuousTimeMode: case F2_CancelStep: case F3_EnterEventMode:
    case F3_Terminate: case F3_Reset: case F3_EnterConfigurationMode:
    case F3_ExitConfigurationMode: case F3_EvaluateDiscreteStates:
    case F3_EnterContinuousTimeMode: case F3_EnterStepMode:
        return FN(id, s_v)(c);
    case F2_GetReal: case F2_GetInteger: case F2_GetBoolean: {
        vr = vrs(&n);
        size_t size = id == F2_GetReal ? 8 : 4;
        void *v = calloc(n ? n : 1, size);
        s = FN(id, int (*)(void *, const uint32_t *, size_t, void *))(c, vr, n, v);
        return reply_with(s, v, n * size);
    }
    case F2_GetString: case F3_GetString: {  /* FMI 3.0: the count of values besides */
        vr = vrs(&n);
        size_t count = id == F2_GetString ? n : (size_t)get_u64(IN);
        const char **v = calloc(count ? count : 1, sizeof *v);
        if (id == F2_GetString)
            s = FN(id, int (*)(void *, const uint32_t *, size_t, const char **))(c, vr, n, v);
        else
            s = FN(id, int (*)(void *, const uint32_t *, size_t, const char **, size_t))(
                c, vr, n, v, count);
        put_i32(OUT, s);
        for (size_t i = 0; i < count; i++) put_str(OUT, s <= 1 ? v[i] : NULL);
        free(v);
        return -1;
    }
    case F2_SetReal: case F2_SetInteger: case F2_SetBoolean: {
        vr = vrs(&n);
        const void *v = take(IN, (size_t)n * (id == F2_SetReal ? 8 : 4));
        return FN(id, int (*)(void *, const uint32_t *, size_t, const void *))(c, vr, n, v);
    }
    case F2_SetString: case F3_SetString: {
        vr = vrs(&n);
        size_t count = id == F2_SetString ? n : (size_t)get_u64(IN);
        const char **v = strings(count);
        if (id == F2_SetString)
            s = FN(id, int (*)(void *, const uint32_t *, size_t, const char *const *))(c, vr, n, v);
        else
            s = FN(id, int (*)(void *, const uint32_t *, size_t, const char *const *, size_t))(
                c, vr, n, v, count);
        free(v);
        return s;
    }
    case F2_GetFMUstate: case F2_SetFMUstate: case F2_FreeFMUstate:
    case F2_SerializedFMUstateSize: case F2_SerializeFMUstate: case F2_DeSerializeFMUstate:
        return state_call(id, id - F2_GetFMUstate);
    case F3_GetFMUState: case F3_SetFMUState: case F3_FreeFMUState:
    case F3_SerializedFMUStateSize: case F3_SerializeFMUState: case F3_DeserializeFMUState:
        return state_call(id, id - F3_GetFMUState);
    case F2_GetDirectionalDerivative: {
        vr = vrs(&n);
        vk = vrs(&m);
        const double *dk = take(IN, (size_t)m * 8);
        double *du = calloc(n ? n : 1, 8);
        s = FN(id, int (*)(void *, const uint32_t *, size_t, const uint32_t *, size_t,
                           const double *, double *))(c, vr, n, vk, m, dk, du);
        return reply_with(s, du, (size_t)n * 8);
    }
    case F2_NewDiscreteStates: {
        struct { int need, terminate, nominals, values, defined; double next; } info = {0};
        s = FN(id, int (*)(void *, void *))(c, &info);
        put_i32(OUT, s);
        put_i32(OUT, info.need); put_i32(OUT, info.terminate); put_i32(OUT, info.nominals);
        put_i32(OUT, info.values); put_i32(OUT, info.defined); put_f64(OUT, info.next);
        return -1;
    }
    case F2_CompletedIntegratorStep: {
        int no_set = get_i32(IN), enter = 0, terminate = 0;
        s = FN(id, int (*)(void *, int, int *, int *))(c, no_set, &enter, &terminate);
        put_i32(OUT, s);
        put_i32(OUT, enter);
        put_i32(OUT, terminate);
        return -1;
    }
    case F2_SetTime: case F3_SetTime:
        return FN(id, int (*)(void *, double))(c, get_f64(IN));
    case F2_SetContinuousStates: case F2_GetDerivatives: case F2_GetEventIndicators:
    case F2_GetContinuousStates: case F2_GetNominalsOfContinuousStates:
    case F3_SetContinuousStates: case F3_GetContinuousStateDerivatives:
    case F3_GetEventIndicators: case F3_GetContinuousStates:
    case F3_GetNominalsOfContinuousStates:
        return doubles_call(id);
    case F2_SetRealInputDerivatives: {
        vr = vrs(&n);
        const int32_t *order = take(IN, (size_t)n * 4);
        const double *v = take(IN, (size_t)n * 8);
        return FN(id, int (*)(void *, const uint32_t *, size_t, const int32_t *, const double *))(
            c, vr, n, order, v);
    }
    case F2_GetRealOutputDerivatives: case F3_GetOutputDerivatives: {
        vr = vrs(&n);
        const int32_t *order = take(IN, (size_t)n * 4);
        size_t count = id == F2_GetRealOutputDerivatives ? n : (size_t)get_u64(IN);
        double *v = calloc(count ? count : 1, 8);
        if (id == F2_GetRealOutputDerivatives)
            s = FN(id, int (*)(void *, const uint32_t *, size_t, const int32_t *, double *))(
                c, vr, n, order, v);
        else
            s = FN(id, int (*)(void *, const uint32_t *, size_t, const int32_t *, double *,
                               size_t))(c, vr, n, order, v, count);
        return reply_with(s, v, count * 8);
    }
    case F2_DoStep: {
        double t = get_f64(IN), h = get_f64(IN);
        int no_set = get_i32(IN);
        s = FN(id, int (*)(void *, double, double, int))(c, t, h, no_set);
        put_i32(OUT, s);
        if (s <= 1) fill(); else put_u32(OUT, 0);
        return -1;
    }
    case F2_GetStatus: case F2_GetIntegerStatus: case F2_GetBooleanStatus: {
        int kind = get_i32(IN), v = 0;
        s = FN(id, int (*)(void *, int, int *))(c, kind, &v);
        put_i32(OUT, s);
        put_i32(OUT, v);
        return -1;
    }
    case F2_GetRealStatus: {
        int kind = get_i32(IN);
        double v = 0;
        s = FN(id, int (*)(void *, int, double *))(c, kind, &v);
        put_i32(OUT, s);
        put_f64(OUT, v);
        return -1;
    }
    case F2_GetStringStatus: {
        int kind = get_i32(IN);
        const char *v = NULL;
        s = FN(id, int (*)(void *, int, const char **))(c, kind, &v);
        put_i32(OUT, s);
        put_str(OUT, v);
        return -1;
    }
    case F3_InstantiateCoSimulation: case F3_InstantiateModelExchange: {
        const char *name = get_str(IN), *token = get_str(IN);
        bool visible = get_u32(IN), logging = get_u32(IN), event_mode = false, early = false;
        const uint32_t *required = NULL;
        n = 0;
        if (id == F3_InstantiateCoSimulation) {
            event_mode = get_u32(IN);
            early = get_u32(IN);
            required = vrs(&n);
        }
        instance_name = name ? strdup(name) : NULL;
        if (load(name, id, "the FMU's binary has no such instantiate function")) return 3;
        if (id == F3_InstantiateCoSimulation)
            H.instance = FN(id, void *(*)(const char *, const char *, const char *, bool, bool,
                                          bool, bool, const uint32_t *, size_t, void *, void *,
                                          void *))(
                name, token, H.resources, visible, logging, event_mode, early, required, n, NULL,
                (void *)logger3, NULL);
        else
            H.instance = FN(id, void *(*)(const char *, const char *, const char *, bool, bool,
                                          void *, void *))(
                name, token, H.resources, visible, logging, NULL, (void *)logger3);
        return H.instance ? 0 : 3;
    }
    case F3_GetBinary: {
        vr = vrs(&n);
        size_t count = (size_t)get_u64(IN);
        size_t *sizes = calloc(count ? count : 1, sizeof *sizes);
        const uint8_t **v = calloc(count ? count : 1, sizeof *v);
        s = FN(id, int (*)(void *, const uint32_t *, size_t, size_t *, const uint8_t **, size_t))(
            c, vr, n, sizes, v, count);
        put_i32(OUT, s);
        for (size_t i = 0; i < count; i++) {
            size_t size = s <= 1 && v[i] ? sizes[i] : 0;
            put_u64(OUT, size);
            put(OUT, v[i], size);
        }
        free(sizes);
        free(v);
        return -1;
    }
    case F3_SetBinary: {
        vr = vrs(&n);
        size_t count = (size_t)get_u64(IN);
        size_t *sizes = calloc(count ? count : 1, sizeof *sizes);
        const uint8_t **v = calloc(count ? count : 1, sizeof *v);
        for (size_t i = 0; i < count; i++) {
            sizes[i] = (size_t)get_u64(IN);
            v[i] = take(IN, sizes[i]);
        }
        s = FN(id, int (*)(void *, const uint32_t *, size_t, const size_t *,
                           const uint8_t *const *, size_t))(c, vr, n, sizes, v, count);
        free(sizes);
        free(v);
        return s;
    }
    case F3_GetClock: {
        vr = vrs(&n);
        bool *v = calloc(n ? n : 1, 1);
        s = FN(id, int (*)(void *, const uint32_t *, size_t, bool *))(c, vr, n, v);
        return reply_with(s, v, n);
    }
    case F3_SetClock: {
        vr = vrs(&n);
        const bool *v = take(IN, n);
        return FN(id, int (*)(void *, const uint32_t *, size_t, const bool *))(c, vr, n, v);
    }
    case F3_GetNumberOfVariableDependencies: {
        uint32_t dependent = get_u32(IN);
        size_t count = 0;
        s = FN(id, int (*)(void *, uint32_t, size_t *))(c, dependent, &count);
        put_i32(OUT, s);
        put_u64(OUT, count);
        return -1;
    }
    case F3_GetVariableDependencies: {
        uint32_t dependent = get_u32(IN);
        size_t count = (size_t)get_u64(IN), k = count ? count : 1;
        size_t *ed = calloc(k, sizeof *ed), *ei = calloc(k, sizeof *ei);
        uint32_t *ind = calloc(k, 4);
        int32_t *kinds = calloc(k, 4);
        s = FN(id, int (*)(void *, uint32_t, size_t *, uint32_t *, size_t *, int32_t *, size_t))(
            c, dependent, ed, ind, ei, kinds, count);
        put_i32(OUT, s);
        for (size_t i = 0; i < count; i++) put_u64(OUT, ed[i]);
        put(OUT, ind, count * 4);
        for (size_t i = 0; i < count; i++) put_u64(OUT, ei[i]);
        put(OUT, kinds, count * 4);
        free(ed); free(ei); free(ind); free(kinds);
        return -1;
    }
    case F3_GetDirectionalDerivative: case F3_GetAdjointDerivative: {
        vr = vrs(&n);
        vk = vrs(&m);
        size_t nseed = (size_t)get_u64(IN);
        const double *seed = take(IN, nseed * 8);
        size_t nsens = (size_t)get_u64(IN);
        double *sens = calloc(nsens ? nsens : 1, 8);
        s = FN(id, int (*)(void *, const uint32_t *, size_t, const uint32_t *, size_t,
                           const double *, size_t, double *, size_t))(
            c, vr, n, vk, m, seed, nseed, sens, nsens);
        return reply_with(s, sens, nsens * 8);
    }
    case F3_GetIntervalDecimal: case F3_GetIntervalFraction: case F3_GetShiftDecimal:
    case F3_GetShiftFraction: {
        /* n values (decimals or counters), the resolutions of a fraction, the qualifiers
         * of an interval */
        int fraction = id == F3_GetIntervalFraction || id == F3_GetShiftFraction;
        int interval = id == F3_GetIntervalDecimal || id == F3_GetIntervalFraction;
        vr = vrs(&n);
        void *v = calloc(n ? n : 1, 8);
        uint64_t *b = calloc(n ? n : 1, 8);
        int32_t *q = calloc(n ? n : 1, 4);
        if (id == F3_GetIntervalDecimal)
            s = FN(id, int (*)(void *, const uint32_t *, size_t, void *, int32_t *))(
                c, vr, n, v, q);
        else if (id == F3_GetIntervalFraction)
            s = FN(id, int (*)(void *, const uint32_t *, size_t, void *, uint64_t *, int32_t *))(
                c, vr, n, v, b, q);
        else if (id == F3_GetShiftDecimal)
            s = FN(id, int (*)(void *, const uint32_t *, size_t, void *))(c, vr, n, v);
        else
            s = FN(id, int (*)(void *, const uint32_t *, size_t, void *, uint64_t *))(
                c, vr, n, v, b);
        put_i32(OUT, s);
        put(OUT, v, (size_t)n * 8);
        if (fraction) put(OUT, b, (size_t)n * 8);
        if (interval) put(OUT, q, (size_t)n * 4);
        free(v); free(b); free(q);
        return -1;
    }
    case F3_SetIntervalDecimal: case F3_SetShiftDecimal: {
        vr = vrs(&n);
        const double *v = take(IN, (size_t)n * 8);
        return FN(id, int (*)(void *, const uint32_t *, size_t, const double *))(c, vr, n, v);
    }
    case F3_SetIntervalFraction: case F3_SetShiftFraction: {
        vr = vrs(&n);
        const uint64_t *a = take(IN, (size_t)n * 8), *b = take(IN, (size_t)n * 8);
        return FN(id, int (*)(void *, const uint32_t *, size_t, const uint64_t *, const uint64_t *))(
            c, vr, n, a, b);
    }
    case F3_UpdateDiscreteStates: {
        bool need = false, terminate = false, nominals = false, values = false, defined = false;
        double next = 0;
        s = FN(id, int (*)(void *, bool *, bool *, bool *, bool *, bool *, double *))(
            c, &need, &terminate, &nominals, &values, &defined, &next);
        put_i32(OUT, s);
        put_u32(OUT, need); put_u32(OUT, terminate); put_u32(OUT, nominals);
        put_u32(OUT, values); put_u32(OUT, defined); put_f64(OUT, next);
        return -1;
    }
    case F3_CompletedIntegratorStep: {
        bool no_set = get_u32(IN), enter = false, terminate = false;
        s = FN(id, int (*)(void *, bool, bool *, bool *))(c, no_set, &enter, &terminate);
        put_i32(OUT, s);
        put_u32(OUT, enter);
        put_u32(OUT, terminate);
        return -1;
    }
    case F3_GetNumberOfEventIndicators: case F3_GetNumberOfContinuousStates: {
        size_t count = 0;
        s = FN(id, int (*)(void *, size_t *))(c, &count);
        put_i32(OUT, s);
        put_u64(OUT, count);
        return -1;
    }
    case F3_DoStep: {
        double t = get_f64(IN), h = get_f64(IN);
        bool no_set = get_u32(IN), event = false, terminate = false, early = false;
        double last = t;
        s = FN(id, int (*)(void *, double, double, bool, bool *, bool *, bool *, double *))(
            c, t, h, no_set, &event, &terminate, &early, &last);
        put_i32(OUT, s);
        put_u32(OUT, event); put_u32(OUT, terminate); put_u32(OUT, early); put_f64(OUT, last);
        if (s <= 1) fill(); else put_u32(OUT, 0);
        return -1;
    }
    case F3_ActivateModelPartition: {
        uint32_t clock = get_u32(IN);
        double when = get_f64(IN);
        return FN(id, int (*)(void *, uint32_t, double))(c, clock, when);
    }
    default:
        return 3;
    }
}

/* --- serving ---------------------------------------------------------------------------- */
static void send_piece(void) {
    size_t left = H.out.len - H.out_off, piece = left < H.sh->data_cap ? left : H.sh->data_cap;
    memcpy(CH_DATA(H.sh), H.out.p + H.out_off, piece);
    H.out_off += piece;
    reply(H.out_off < H.out.len ? KIND_MORE : KIND_DONE, (uint32_t)piece);
}

static void serve(void) {
    for (;;) {
        int kind = wait_request();
        uint32_t len = H.sh->req_len;
        if (kind == REQ_MORE) {
            send_piece();
            continue;
        }
        if (kind == REQ_PING) {
            reply(KIND_DONE, 0);
            continue;
        }
        put(&H.in, CH_DATA(H.sh), len);
        if (kind == REQ_CHUNK) {
            reply(KIND_DONE, 0);
            continue;
        }
        buf_reset(&H.out);
        H.out_off = 0;
        H.in.at = 0;
        int s = pending();
        uint32_t later = get_u32(&H.in);  /* the calls the proxy kept: each a status only */
        for (uint32_t i = 0; i < later && s <= 1 && !H.in.bad; i++) {
            int kept = (int)get_u32(&H.in);
            if (kept != F2_SetTime && kept != F2_SetContinuousStates && kept != F3_SetTime &&
                kept != F3_SetContinuousStates) { s = 3; break; }
            s = call(kept);
        }
        int id = (int)get_u32(&H.in);
        int freed = id == F2_FreeInstance || id == F3_FreeInstance;
        if (s <= 1 && !H.in.bad) {
            int r = call(id);
            if (r >= 0) put_i32(&H.out, r);
        } else {
            put_i32(&H.out, s > 1 ? s : 3);
        }
        if (H.out.bad) { buf_reset(&H.out); put_i32(&H.out, 4); }
        buf_reset(&H.in);
        send_piece();
        if (freed) {
            /* the proxy may still ask for the rest of a long reply: there is none */
            _exit(0);
        }
    }
}

/* --- configuration ------------------------------------------------------------------------ */
static char *config_value(char *line, const char *key) {
    size_t n = strlen(key);
    if (strncmp(line, key, n) != 0 || line[n] != ' ') return NULL;
    return line + n + 1;
}

static void read_config(const char *path) {
    FILE *f = fopen(path, "r");
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    if (!f) _exit(2);
    while ((len = getline(&line, &cap, f)) > 0) {
        char *v;
        if (line[len - 1] == '\n') line[len - 1] = 0;
        if ((v = config_value(line, "version"))) H.version = atoi(v);
        else if ((v = config_value(line, "library"))) H.library = strdup(v);
        else if ((v = config_value(line, "resources"))) H.resources = strdup(v);
        else if ((v = config_value(line, "preload"))) H.preload = strdup(v);
        else if ((v = config_value(line, "host_spin"))) H.spin = strtod(v, NULL);
        else if ((v = config_value(line, "env"))) {
            char *eq = strchr(v, '=');
            if (eq) { *eq = 0; setenv(v, eq + 1, 1); }
        } else if ((v = config_value(line, "outputs"))) {
            H.outputs = vr_list(v, &H.n_outputs);
            H.values = calloc(H.n_outputs ? H.n_outputs : 1, 8);
        }
    }
    free(line);
    fclose(f);
}

int main(int argc, char **argv) {
    struct rlimit no_core = {0, 0};
    if (argc != 2) return 2;
    setrlimit(RLIMIT_CORE, &no_core);  /* a crashing FMU leaves no core file behind */
    H.spin = HOST_SPIN;
    read_config(argv[1]);
    if (!H.library || (H.version != 2 && H.version != 3)) return 2;
    H.sh = mmap(NULL, CH_SIZE, PROT_READ | PROT_WRITE, MAP_SHARED, 3, 0);
    if (H.sh == MAP_FAILED || H.sh->magic != CH_MAGIC) return 2;
    close(3);
    H.parent = getppid();
    serve();
    return 0;
}
