/* The channel between a proxy FMU (proxy*.c, loaded by the master) and the host process
 * of an isolated FMU (host.c): one shared memory area (Linux).
 *
 * The shared memory holds a header, a data area (a request, then its reply, in the same
 * bytes) and a log area (the FMU's messages, written by the host as they come). A round
 * trip: the proxy writes the request, publishes req = n; the host waits for it, answers
 * into the data area and publishes rep = n. Each side may first spin on the other's
 * counter for a while, yielding its core between two looks (spin; none by default: on a
 * machine with fewer cores than busy processes it gains little, see docs/performance.md),
 * then sleeps on it (a futex),
 * saying so in its *_waiting flag; the side that publishes wakes the other only when it
 * sleeps (both the flag and the counter are sequentially consistent: one of the two sides
 * always sees the other's store). A sleeping side wakes every few milliseconds to see
 * whether the other is still there: the proxy asks waitpid() about the host, the host
 * looks whether its parent changed.
 *
 * A request or reply larger than the data area goes in pieces (REQ_CHUNK ... REQ_CALL;
 * KIND_MORE ... KIND_DONE); a log area that fills during a call is handed over
 * (KIND_LOG, answered by REQ_CONTINUE) and the call goes on. REQ_PING is an empty round
 * trip (to measure one).
 *
 * Messages are flat: 32-bit and 64-bit integers, doubles and strings (a 32-bit length,
 * 0xffffffff for NULL, then the bytes and a NUL) in the machine's own byte order, both
 * ends being the same machine. A request starts with the float inputs the proxy kept
 * (count, value references, values: set before the call), then the calls it kept (count,
 * then each one's id and arguments: made before the call, the first failing one's status
 * is the reply's), then the function's id and its arguments; a reply starts with the FMI
 * status.
 */
#ifndef COSIM_CHANNEL_H
#define COSIM_CHANNEL_H

#include <errno.h>
#include <sched.h>
#include <linux/futex.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define CH_MAGIC 0x31484343u
#define CH_DATA_CAP (1u << 20)   /* bytes of the data area */
#define CH_LOG_CAP (1u << 16)    /* bytes of the log area */
#define CH_NULL 0xffffffffu      /* the length of a NULL string */

enum { REQ_CALL = 1, REQ_CHUNK = 2, REQ_MORE = 3, REQ_CONTINUE = 4, REQ_PING = 5 };
enum { KIND_DONE = 0, KIND_LOG = 1, KIND_MORE = 2 };
enum { CH_OK = 0, CH_EOF = 1, CH_TIMEOUT = 2 };

/* the functions a request names (FMI 2.0 and 3.0; the host calls the FMU's own): their
 * names without "fmi2" / "fmi3", each list numbered from a start of its own */
#define FMI2_FUNCTIONS(X)                                                                    \
    X(Instantiate) X(FreeInstance) X(SetDebugLogging) X(SetupExperiment)                     \
    X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate) X(Reset)               \
    X(GetReal) X(GetInteger) X(GetBoolean) X(GetString)                                      \
    X(SetReal) X(SetInteger) X(SetBoolean) X(SetString)                                      \
    X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize)                  \
    X(SerializeFMUstate) X(DeSerializeFMUstate) X(GetDirectionalDerivative)                  \
    X(EnterEventMode) X(NewDiscreteStates) X(EnterContinuousTimeMode)                        \
    X(CompletedIntegratorStep) X(SetTime) X(SetContinuousStates) X(GetDerivatives)           \
    X(GetEventIndicators) X(GetContinuousStates) X(GetNominalsOfContinuousStates)            \
    X(SetRealInputDerivatives) X(GetRealOutputDerivatives) X(DoStep) X(CancelStep)           \
    X(GetStatus) X(GetRealStatus) X(GetIntegerStatus) X(GetBooleanStatus)                    \
    X(GetStringStatus)
#define FMI3_FUNCTIONS(X)                                                                    \
    X(InstantiateCoSimulation) X(InstantiateModelExchange) X(FreeInstance)                   \
    X(SetDebugLogging) X(EnterInitializationMode) X(ExitInitializationMode)                  \
    X(EnterEventMode) X(Terminate) X(Reset)
/* after the typed getters and setters: F3_Get + type, F3_Set + type (types below) */
#define FMI3_MORE_FUNCTIONS(X)                                                               \
    X(GetString) X(SetString) X(GetBinary) X(SetBinary) X(GetClock) X(SetClock)              \
    X(GetNumberOfVariableDependencies) X(GetVariableDependencies)                            \
    X(GetFMUState) X(SetFMUState) X(FreeFMUState) X(SerializedFMUStateSize)                  \
    X(SerializeFMUState) X(DeserializeFMUState) X(GetDirectionalDerivative)                  \
    X(GetAdjointDerivative) X(EnterConfigurationMode) X(ExitConfigurationMode)               \
    X(GetIntervalDecimal) X(GetIntervalFraction) X(GetShiftDecimal) X(GetShiftFraction)      \
    X(SetIntervalDecimal) X(SetIntervalFraction) X(SetShiftDecimal) X(SetShiftFraction)      \
    X(EvaluateDiscreteStates) X(UpdateDiscreteStates) X(EnterContinuousTimeMode)             \
    X(CompletedIntegratorStep) X(SetTime) X(SetContinuousStates)                             \
    X(GetContinuousStateDerivatives) X(GetEventIndicators) X(GetContinuousStates)            \
    X(GetNominalsOfContinuousStates) X(GetNumberOfEventIndicators)                           \
    X(GetNumberOfContinuousStates) X(EnterStepMode) X(GetOutputDerivatives) X(DoStep)        \
    X(ActivateModelPartition)
#define F2_ID(name) F2_##name,
#define F3_ID(name) F3_##name,
enum { F2_START = 9, FMI2_FUNCTIONS(F2_ID) F3_START = 99, FMI3_FUNCTIONS(F3_ID)
       F3_Get = 120, F3_Set = 140, F3_MORE_START = 159, FMI3_MORE_FUNCTIONS(F3_ID) };

/* the FMI 3.0 value types of the typed getters and setters: name, id T_*, size */
#define FMI3_TYPES(X)                                                                        \
    X(Float32, FLOAT32, 4) X(Float64, FLOAT64, 8) X(Int8, INT8, 1) X(UInt8, UINT8, 1)        \
    X(Int16, INT16, 2) X(UInt16, UINT16, 2) X(Int32, INT32, 4) X(UInt32, UINT32, 4)          \
    X(Int64, INT64, 8) X(UInt64, UINT64, 8) X(Boolean, BOOLEAN, 1)
#define T_ID(name, id, size) T_##id,
#define T_SIZE(name, id, size) size,
enum { FMI3_TYPES(T_ID) T_TYPES };
static const size_t TYPE_SIZE[T_TYPES] = {FMI3_TYPES(T_SIZE)};

/* the FMI name of each function id (NULL: none) */
#define FN_COUNT (F3_ActivateModelPartition + 1)
#define F2_NAME(name) [F2_##name] = "fmi2" #name,
#define F3_NAME(name) [F3_##name] = "fmi3" #name,
#define F3_TYPED_NAMES(name, id, size)                                                       \
    [F3_Get + T_##id] = "fmi3Get" #name, [F3_Set + T_##id] = "fmi3Set" #name,
static const char *const FN_NAMES[FN_COUNT] = {
    FMI2_FUNCTIONS(F2_NAME) FMI3_FUNCTIONS(F3_NAME) FMI3_TYPES(F3_TYPED_NAMES)
    FMI3_MORE_FUNCTIONS(F3_NAME)};

typedef struct {
    uint32_t magic, data_cap, log_cap, pad0;
    uint32_t req, rep;                  /* the counters of requests and replies (futexes) */
    uint32_t host_waiting, proxy_waiting;
    uint32_t req_kind, req_len;         /* REQ_*, bytes in the data area */
    uint32_t rep_kind, rep_len;         /* KIND_*, bytes in the data area */
    uint32_t log_len;                   /* bytes of log records in the log area */
    uint32_t pad1;
    uint64_t pad2[3];
} ch_head;

#define CH_DATA(h) ((unsigned char *)(h) + sizeof(ch_head))
#define CH_LOGS(h) (CH_DATA(h) + (h)->data_cap)
#define CH_SIZE (sizeof(ch_head) + CH_DATA_CAP + CH_LOG_CAP)

/* --- a growable message ------------------------------------------------------------- */
typedef struct {
    unsigned char *p;
    size_t len, cap, at;  /* bytes written, allocated; the read position */
    int bad;              /* a read past the end, or out of memory */
} ch_buf;

static int buf_reserve(ch_buf *b, size_t more) {
    if (b->len + more <= b->cap) return 0;
    size_t cap = b->cap ? b->cap : 256;
    while (cap < b->len + more) cap *= 2;
    unsigned char *p = realloc(b->p, cap);
    if (!p) { b->bad = 1; return -1; }
    b->p = p;
    b->cap = cap;
    return 0;
}
static void buf_reset(ch_buf *b) { b->len = 0; b->at = 0; b->bad = 0; }
static void buf_free(ch_buf *b) { free(b->p); b->p = NULL; b->len = b->cap = b->at = 0; }
static void put(ch_buf *b, const void *v, size_t n) {
    if (n == 0 || buf_reserve(b, n)) return;
    memcpy(b->p + b->len, v, n);
    b->len += n;
}
static void put_u32(ch_buf *b, uint32_t v) { put(b, &v, 4); }
static void put_i32(ch_buf *b, int32_t v) { put(b, &v, 4); }
static void put_u64(ch_buf *b, uint64_t v) { put(b, &v, 8); }
static void put_f64(ch_buf *b, double v) { put(b, &v, 8); }
static void put_str(ch_buf *b, const char *s) {
    if (!s) { put_u32(b, CH_NULL); return; }
    size_t n = strlen(s);
    put_u32(b, (uint32_t)n);
    put(b, s, n + 1);
}
static const void *take(ch_buf *b, size_t n) {
    if (b->bad || b->at + n > b->len) { b->bad = 1; return NULL; }
    const void *p = b->p + b->at;
    b->at += n;
    return p;
}
static uint32_t get_u32(ch_buf *b) { uint32_t v = 0; const void *p = take(b, 4); if (p) memcpy(&v, p, 4); return v; }
static int32_t get_i32(ch_buf *b) { int32_t v = 0; const void *p = take(b, 4); if (p) memcpy(&v, p, 4); return v; }
static uint64_t get_u64(ch_buf *b) { uint64_t v = 0; const void *p = take(b, 8); if (p) memcpy(&v, p, 8); return v; }
static double get_f64(ch_buf *b) { double v = 0; const void *p = take(b, 8); if (p) memcpy(&v, p, 8); return v; }
static const char *get_str(ch_buf *b) {
    uint32_t n = get_u32(b);
    if (n == CH_NULL) return NULL;
    const char *s = take(b, (size_t)n + 1);
    return s && s[n] == '\0' ? s : NULL;
}
/* copy n bytes out (into out, when not NULL) */
static void get_into(ch_buf *b, void *out, size_t n) {
    const void *p = take(b, n);
    if (p && out && n) memcpy(out, p, n);
}

/* --- waiting and waking ---------------------------------------------------------------- */
static double ch_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

#define CH_SLICE 0.02      /* s between two looks of the proxy at whether its host is there */
#define CH_HOST_SLICE 0.25  /* s between two looks of the host at whether its proxy is there */

/* publish *seq = value; wake the peer when it sleeps */
static void ch_post(uint32_t *seq, uint32_t value, uint32_t *peer_waiting) {
    __atomic_store_n(seq, value, __ATOMIC_SEQ_CST);
    if (__atomic_load_n(peer_waiting, __ATOMIC_SEQ_CST))
        syscall(SYS_futex, seq, FUTEX_WAKE, 1, NULL, NULL, 0);
}

/* whether the other side is gone: the host (pid > 0, its wait status in *wstatus), or
 * the host's parent, the proxy's process (pid < 0: -(its process id)) */
static int ch_gone(pid_t pid, int *wstatus) {
    if (pid > 0) {
        pid_t r = waitpid(pid, wstatus, WNOHANG);
        if (r == pid) return 1;
        /* reaped by another part of the program, or SIGCHLD ignored: is it there? */
        return r < 0 && errno == ECHILD && kill(pid, 0) != 0;
    }
    return getppid() != -pid;
}

/* wait until *seq == value: spin for `spin` s (yielding the core: the other side may be
 * waiting for it), then sleep on the futex. CH_OK; CH_EOF
 * when the other side is gone (ch_gone); CH_TIMEOUT after `timeout` s (< 0: never). */
static int ch_wait(uint32_t *seq, uint32_t value, uint32_t *waiting, double spin,
                   double timeout, pid_t pid, int *wstatus) {
    if (__atomic_load_n(seq, __ATOMIC_ACQUIRE) == value) return CH_OK;
    double start = ch_now();
    if (spin > 0) {
        for (unsigned i = 1;; i++) {
            if (__atomic_load_n(seq, __ATOMIC_ACQUIRE) == value) return CH_OK;
            if ((i & 7u) == 0 && ch_now() - start >= spin) break;
            sched_yield();
        }
    }
    for (;;) {
        double slice = pid > 0 ? CH_SLICE : CH_HOST_SLICE;
        __atomic_store_n(waiting, 1, __ATOMIC_SEQ_CST);
        uint32_t seen = __atomic_load_n(seq, __ATOMIC_SEQ_CST);
        if (seen == value) {
            __atomic_store_n(waiting, 0, __ATOMIC_SEQ_CST);
            return CH_OK;
        }
        if (timeout >= 0) {
            double left = timeout - (ch_now() - start);
            if (left <= 0) {
                __atomic_store_n(waiting, 0, __ATOMIC_SEQ_CST);
                return CH_TIMEOUT;
            }
            if (left < slice) slice = left;
        }
        struct timespec ts;
        ts.tv_sec = (time_t)slice;
        ts.tv_nsec = (long)((slice - (double)ts.tv_sec) * 1e9);
        long r = syscall(SYS_futex, seq, FUTEX_WAIT, seen, &ts, NULL, 0);
        int slept = r == -1 && errno == ETIMEDOUT;
        __atomic_store_n(waiting, 0, __ATOMIC_SEQ_CST);
        if (__atomic_load_n(seq, __ATOMIC_SEQ_CST) == value) return CH_OK;
        if (slept && ch_gone(pid, wstatus))
            return __atomic_load_n(seq, __ATOMIC_SEQ_CST) == value ? CH_OK : CH_EOF;
    }
}

/* a log record in the log area: status, then the lengths of the instance name, the
 * category and the message, then the three texts, each with a NUL */
typedef struct {
    int32_t status;
    uint32_t name_len, category_len, message_len;
} ch_log;

/* the value references of a configuration line ("12 13 40"), in order (NULL: no memory;
 * the count is how many were read) */
static inline uint32_t *vr_list(const char *v, size_t *count) {
    size_t k = 0, room = 16;
    uint32_t *list = malloc(room * 4);
    char *end;
    while (list) {
        unsigned long vr = strtoul(v, &end, 10);
        if (end == v) break;
        if (k == room) {
            uint32_t *more = realloc(list, (room *= 2) * 4);
            if (!more) break;
            list = more;
        }
        list[k++] = (uint32_t)vr;
        v = end;
    }
    *count = k;
    return list;
}

#endif
