/* What the FMI 2.0 and 3.0 proxies share (included by proxy2.c and proxy3.c): the host
 * process, the round trip, the FMU's log, the float inputs kept for the next call, the
 * float outputs kept from the last step, and the record of a host that died.
 *
 * Besides the float inputs, the calls that return nothing but a status and only set
 * something (fmi2SetTime, fmi2SetContinuousStates and their FMI 3.0 twins, which a Model
 * Exchange integration makes before every evaluation) are kept and sent with the next
 * call: an error of theirs is that call's status.
 *
 * A proxy FMU is a folder with the isolated FMU's modelDescription.xml and this library
 * as its binary, beside it cosim-proxy.conf (cosim_formation.fmu.isolation writes both):
 * "host" the host program, "timeout" the time limit of one call (s), "spin" how long it
 * spins for a reply before it sleeps (s; the host's "host_spin" for a request), "inputs" the value
 * references of the float inputs it may keep until the next call, "outputs" those of the
 * float outputs the host reads after each step, "feedthrough" those of them that depend
 * on an input (and so cannot be served once an input changed). Each instance starts a
 * host process of its own (posix_spawn, in a process group of its own so that a terminal's
 * Ctrl-C reaches the master only, with the default signal dispositions).
 *
 * What the master can ask besides the FMI functions (ctypes):
 *   int cosim_proxy_failure(instance, &code, call, ncall, text, ntext)
 *       0 when the host is alive; 1 it was killed by signal `code`; 2 it exited with
 *       status `code`; 3 it did not answer within the time limit (killed); 4 it could not
 *       be started or spoke out of turn. `call` is the FMI function that was running.
 *       instance NULL: the last failed instantiation of the calling thread.
 *   void cosim_proxy_next_timeout(seconds)             the time limit of one call of the
 *                                                      next instance this thread makes
 *   long cosim_proxy_pid(instance)                     the host's process id
 *   double cosim_proxy_ping(instance, n)               n empty round trips: seconds
 *   int cosim_proxy_step_post(instance, t, h)          post the doStep from t over h and
 *       return at once (0; -1: not posted): the next doStep of the same t and h, through
 *       the FMI function, takes its reply. The compiled loop posts the steps of all its
 *       isolated FMUs first, so that their hosts step at the same time.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "channel.h"

#define EXPORT __attribute__((visibility("default")))
#define PROXY_SPIN 0.0  /* s of spinning for a reply before sleeping (config: spin) */
#define FREE_WAIT 5.0      /* s a freed host has to exit before it is killed */

extern char **environ;

enum { FAIL_NONE = 0, FAIL_SIGNAL = 1, FAIL_EXIT = 2, FAIL_TIMEOUT = 3, FAIL_START = 4 };

typedef struct proxy proxy;
struct proxy {
    pid_t pid;
    ch_head *sh;
    uint32_t seq;
    int wstatus;          /* -1 until the host was reaped */
    int dead;
    int freed;            /* the host freed the FMU's instance: it exits by itself */
    int flight;           /* 1: a step posted, its reply to take; 2: taken already */
    double flight_t, flight_h;
    double timeout;
    double spin;          /* s of spinning for a reply before sleeping */
    int fail_kind, fail_code;
    char fail_call[48], fail_text[256];
    const char *current;  /* the FMI function being called */
    const char *called;   /* the FMI function of the request begun last */
    ch_buf req, rep;
    /* the float inputs kept for the next call */
    uint32_t *pend_vr;
    double *pend_v;
    size_t n_pend, cap_pend;
    /* calls that return only a status (set the time, the continuous states), kept too */
    ch_buf later;
    uint32_t n_later;
    /* what the configuration says */
    char *host;
    uint32_t *in_vr, *out_vr;
    unsigned char *out_feed;
    size_t n_in, n_out;
    double *cache;
    int fresh;            /* cache holds the outputs of the last step */
    int inputs_changed;   /* an input was set since: feedthrough outputs are stale */
    /* the importer's log callback (FMI 2.0: its callbacks; FMI 3.0: logMessage, env) */
    void (*deliver)(proxy *, int, const char *, const char *, const char *);
    void *logger, *env;
};

static __thread double next_timeout;  /* the limit of the next instance's calls (0: its config's) */
static __thread int last_kind;
static __thread int last_code;
static __thread char last_call[48], last_text[256];

/* --- configuration -------------------------------------------------------------------- */
static int config_path(char *out, size_t n) {
    Dl_info info;
    if (!dladdr((void *)&config_path, &info) || !info.dli_fname) return -1;
    const char *slash = strrchr(info.dli_fname, '/');
    size_t dir = slash ? (size_t)(slash - info.dli_fname) : 0;
    if (dir + 20 > n) return -1;
    memcpy(out, info.dli_fname, dir);
    strcpy(out + dir, dir ? "/cosim-proxy.conf" : "cosim-proxy.conf");
    return 0;
}

static int read_config(proxy *p, const char *path) {
    FILE *f = fopen(path, "r");
    char *line = NULL, *feed = NULL;
    size_t cap = 0, n_feed = 0;
    ssize_t len;
    if (!f) return -1;
    p->timeout = 60.0;
    p->spin = PROXY_SPIN;
    while ((len = getline(&line, &cap, f)) > 0) {
        if (line[len - 1] == '\n') line[len - 1] = 0;
        if (!strncmp(line, "host ", 5)) p->host = strdup(line + 5);
        else if (!strncmp(line, "spin ", 5)) p->spin = strtod(line + 5, NULL);
        else if (!strncmp(line, "timeout ", 8)) p->timeout = strtod(line + 8, NULL);
        else if (!strncmp(line, "inputs ", 7)) p->in_vr = vr_list(line + 7, &p->n_in);
        else if (!strncmp(line, "outputs ", 8)) p->out_vr = vr_list(line + 8, &p->n_out);
        else if (!strncmp(line, "feedthrough ", 12)) feed = strdup(line + 12);
    }
    free(line);
    fclose(f);
    p->out_feed = calloc(p->n_out ? p->n_out : 1, 1);
    p->cache = calloc(p->n_out ? p->n_out : 1, 8);
    if (feed) {
        uint32_t *fv = vr_list(feed, &n_feed);
        for (size_t i = 0; fv && i < n_feed; i++)
            for (size_t j = 0; j < p->n_out; j++)
                if (p->out_vr[j] == fv[i]) p->out_feed[j] = 1;
        free(fv);
        free(feed);
    }
    return p->host ? 0 : -1;
}

/* --- failures ------------------------------------------------------------------------- */
static void set_failure(proxy *p, int kind, int code, const char *text) {
    p->dead = 1;
    p->fail_kind = kind;
    p->fail_code = code;
    snprintf(p->fail_call, sizeof p->fail_call, "%s", p->current ? p->current : "");
    snprintf(p->fail_text, sizeof p->fail_text, "%s", text ? text : "");
    last_kind = kind;
    last_code = code;
    memcpy(last_call, p->fail_call, sizeof last_call);
    memcpy(last_text, p->fail_text, sizeof last_text);
}

#define UNKNOWN_STATUS (-2)  /* the host was reaped by another part of the program */

/* reap the host: wait up to `patience` s, then kill it; its wait status */
static int reap(proxy *p, double patience) {
    int status = 0;
    if (p->wstatus >= 0 || p->wstatus == UNKNOWN_STATUS || p->pid <= 0) return p->wstatus;
    double start = ch_now();
    for (;;) {
        pid_t r = waitpid(p->pid, &status, WNOHANG);
        if (r == p->pid) break;
        if (r < 0 && errno != EINTR) { status = UNKNOWN_STATUS; break; }
        if (ch_now() - start > patience) {
            kill(p->pid, SIGKILL);
            while (waitpid(p->pid, &status, 0) < 0 && errno == EINTR) {}
            break;
        }
        struct timespec ms = {0, 1000000};
        nanosleep(&ms, NULL);
    }
    p->wstatus = status;
    return status;
}

static void deliver_logs(proxy *p);

static int host_gone(proxy *p, int why) {
    if (why == CH_TIMEOUT) {
        kill(p->pid, SIGKILL);
        reap(p, 10.0);
        char text[96];
        snprintf(text, sizeof text, "no answer within %g s", p->timeout);
        set_failure(p, FAIL_TIMEOUT, 0, text);
    } else {
        int status = reap(p, 2.0);
        if (status == UNKNOWN_STATUS)
            set_failure(p, FAIL_START, 0, "the host process ended (another part of the "
                                          "program took its exit status)");
        else if (WIFSIGNALED(status))
            set_failure(p, FAIL_SIGNAL, WTERMSIG(status), strsignal(WTERMSIG(status)));
        else if (WIFEXITED(status)) set_failure(p, FAIL_EXIT, WEXITSTATUS(status), "");
        else set_failure(p, FAIL_START, 0, "the host process ended");
    }
    deliver_logs(p);  /* its last messages */
    return -1;
}

/* --- the host process ------------------------------------------------------------------- */
static int make_shared_memory(void) {
#ifdef SYS_memfd_create
    int fd = (int)syscall(SYS_memfd_create, "cosim-fmu-channel", 1u /* MFD_CLOEXEC */);
    if (fd >= 0) return fd;
#endif
    const char *tmp = getenv("TMPDIR");
    char path[4096];
    snprintf(path, sizeof path, "%s/cosim-channel-XXXXXX", tmp && *tmp ? tmp : "/tmp");
    int fd2 = mkstemp(path);
    if (fd2 < 0) return -1;
    unlink(path);
    fcntl(fd2, F_SETFD, FD_CLOEXEC);
    return fd2;
}

static int start_host(proxy *p, const char *config) {
    int fd = -1, shm_fd = -1, r;
    posix_spawn_file_actions_t actions;
    posix_spawnattr_t attr;
    sigset_t mask, defaults;
    static const int reset[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE, SIGSEGV, SIGBUS,
                                SIGFPE, SIGILL, SIGABRT, SIGCHLD, SIGUSR1, SIGUSR2, SIGALRM};
    p->wstatus = -1;
    fd = make_shared_memory();
    if (fd < 0 || ftruncate(fd, (off_t)CH_SIZE) != 0) goto fail;
    p->sh = mmap(NULL, CH_SIZE, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    if (p->sh == MAP_FAILED) { p->sh = NULL; goto fail; }
    p->sh->magic = CH_MAGIC;
    p->sh->data_cap = CH_DATA_CAP;
    p->sh->log_cap = CH_LOG_CAP;
    /* above 3, so that the child's dup2 to 3 never finds its source there */
    shm_fd = fcntl(fd, F_DUPFD_CLOEXEC, 10);
    if (shm_fd < 0) goto fail;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, shm_fd, 3);
    posix_spawnattr_init(&attr);
    sigemptyset(&mask);
    sigemptyset(&defaults);
    for (size_t i = 0; i < sizeof reset / sizeof *reset; i++) sigaddset(&defaults, reset[i]);
    posix_spawnattr_setsigmask(&attr, &mask);
    posix_spawnattr_setsigdefault(&attr, &defaults);
    posix_spawnattr_setpgroup(&attr, 0);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK |
                                    POSIX_SPAWN_SETSIGDEF);
    char *argv[] = {p->host, (char *)config, NULL};
    r = posix_spawn(&p->pid, p->host, &actions, &attr, argv, environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
    if (r != 0) { errno = r; goto fail; }
    close(shm_fd);
    close(fd);
    return 0;
fail: {
        char text[256];
        snprintf(text, sizeof text, "the host process %s could not be started: %s",
                 p->host ? p->host : "?", strerror(errno));
        if (shm_fd >= 0) close(shm_fd);
        if (fd >= 0) close(fd);
        p->pid = 0;
        set_failure(p, FAIL_START, 0, text);
        return -1;
    }
}

/* --- round trips ----------------------------------------------------------------------- */
static void post_request(proxy *p, uint32_t kind, uint32_t len) {
    p->sh->req_kind = kind;
    p->sh->req_len = len;
    p->seq += 1;
    ch_post(&p->sh->req, p->seq, &p->sh->host_waiting);
}

/* wait for the reply to the request posted last; a full log area is emptied on the way */
static int await_reply(proxy *p) {
    for (;;) {
        int r = ch_wait(&p->sh->rep, p->seq, &p->sh->proxy_waiting, p->spin, p->timeout,
                        p->pid, &p->wstatus);
        if (r != CH_OK) return host_gone(p, r);
        if (p->sh->rep_kind != KIND_LOG) return 0;
        deliver_logs(p);  /* the host's log area was full: it goes on */
        post_request(p, REQ_CONTINUE, 0);
    }
}

static int round_trip(proxy *p, uint32_t kind, uint32_t len) {
    post_request(p, kind, len);
    return await_reply(p);
}

static void deliver_logs(proxy *p) {
    if (!p->sh) return;
    uint32_t n = __atomic_load_n(&p->sh->log_len, __ATOMIC_ACQUIRE), at = 0;
    const unsigned char *logs = CH_LOGS(p->sh);
    while (at + sizeof(ch_log) <= n) {
        ch_log head;
        memcpy(&head, logs + at, sizeof head);
        size_t size = sizeof head + head.name_len + head.category_len + head.message_len + 3;
        size = (size + 7) & ~(size_t)7;
        if (at + size > n) break;
        const char *name = (const char *)logs + at + sizeof head;
        const char *category = name + head.name_len + 1;
        const char *message = category + head.category_len + 1;
        if (p->deliver && p->logger) p->deliver(p, head.status, name, category, message);
        at += (uint32_t)size;
    }
    __atomic_store_n(&p->sh->log_len, 0, __ATOMIC_RELEASE);
}

/* start a request: the kept float inputs, then the function; `keeps` 0: the call may
 * change the outputs, the kept ones are no longer served */
static ch_buf *begin(proxy *p, uint32_t id, int keeps) {
    ch_buf *b = &p->req;
    buf_reset(b);
    put_u32(b, (uint32_t)p->n_pend);
    put(b, p->pend_vr, p->n_pend * 4);
    put(b, p->pend_v, p->n_pend * 8);
    p->n_pend = 0;
    put_u32(b, p->n_later);
    put(b, p->later.p, p->later.len);
    p->n_later = 0;
    buf_reset(&p->later);
    put_u32(b, id);
    p->called = FN_NAMES[id];
    if (!keeps) p->fresh = 0;
    return b;
}

/* the reply, all its pieces, into p->rep; then the FMU's messages */
static int receive(proxy *p) {
    unsigned char *data = CH_DATA(p->sh);
    buf_reset(&p->rep);
    for (;;) {
        put(&p->rep, data, p->sh->rep_len);
        if (p->sh->rep_kind != KIND_MORE) break;
        if (round_trip(p, REQ_MORE, 0)) return -1;
    }
    deliver_logs(p);
    p->rep.at = 0;
    if (p->rep.bad) {
        set_failure(p, FAIL_START, 0, "out of memory for a reply");
        return -1;
    }
    return 0;
}

static int finish_flight(proxy *p);

/* send the request, receive the reply into p->rep: 0, or -1 (the host is gone) */
static int transport(proxy *p) {
    if (p->flight) (void)finish_flight(p);  /* a step posted and never asked for */
    p->current = p->called;
    if (p->dead) return -1;
    if (p->req.bad) {
        set_failure(p, FAIL_START, 0, "out of memory for a request");
        return -1;
    }
    size_t off = 0, n = p->req.len, cap = p->sh->data_cap;
    unsigned char *data = CH_DATA(p->sh);
    while (n - off > cap) {
        memcpy(data, p->req.p + off, cap);
        if (round_trip(p, REQ_CHUNK, (uint32_t)cap)) return -1;
        off += cap;
    }
    memcpy(data, p->req.p + off, n - off);
    if (round_trip(p, REQ_CALL, (uint32_t)(n - off))) return -1;
    return receive(p);
}

/* post the request without waiting for its reply (a step of the compiled loop, so that
 * the hosts of one Jacobi step work at the same time): 0, or -1 (the host is gone) */
static int post_flight(proxy *p, double t, double h) {
    p->current = p->called;
    if (p->dead) return -1;
    p->flight_t = t;
    p->flight_h = h;
    if (p->req.bad || p->req.len > p->sh->data_cap) {  /* too long for one piece: now */
        if (transport(p)) return -1;
        p->flight = 2;
        return 0;
    }
    memcpy(CH_DATA(p->sh), p->req.p, p->req.len);
    post_request(p, REQ_CALL, (uint32_t)p->req.len);
    p->flight = 1;
    return 0;
}

/* the reply of the posted request, into p->rep: 0, or -1 (the host is gone) */
static int finish_flight(proxy *p) {
    int flight = p->flight;
    p->flight = 0;
    if (flight == 2) return 0;
    if (await_reply(p)) return -1;
    return receive(p);
}

/* the status that starts every reply (error when the host is gone or the reply short) */
static int status_of(proxy *p) {
    int s = get_i32(&p->rep);
    return p->rep.bad ? 3 : s;
}

/* the float outputs the host read after a step or initialisation */
static void take_fill(proxy *p) {
    uint32_t filled = get_u32(&p->rep);
    if (filled && p->n_out) {
        get_into(&p->rep, p->cache, p->n_out * 8);
        p->fresh = !p->rep.bad;
        p->inputs_changed = 0;
    } else {
        p->fresh = 0;
    }
}

static int from_cache(proxy *p, const uint32_t *vr, size_t n, double *out) {
    if (!p->fresh) return 0;
    size_t j = 0;
    for (size_t i = 0; i < n; i++) {
        size_t k;
        for (k = 0; k < p->n_out; k++, j++) {
            if (j >= p->n_out) j = 0;
            if (p->out_vr[j] == vr[i]) break;
        }
        if (k == p->n_out || (p->inputs_changed && p->out_feed[j])) return 0;
        out[i] = p->cache[j];
        j++;
    }
    return 1;
}

static int is_input(proxy *p, uint32_t vr) {
    for (size_t i = 0; i < p->n_in; i++)
        if (p->in_vr[i] == vr) return 1;
    return 0;
}

/* keep float inputs for the next call: 1, or 0 when some reference is no input */
static int keep_inputs(proxy *p, const uint32_t *vr, size_t n, const double *v) {
    if (p->dead) return 1;
    for (size_t i = 0; i < n; i++)
        if (!is_input(p, vr[i])) return 0;
    if (p->n_pend + n > p->cap_pend) {
        size_t cap = p->cap_pend ? p->cap_pend : 16;
        while (cap < p->n_pend + n) cap *= 2;
        uint32_t *a = realloc(p->pend_vr, cap * 4);
        if (!a) return 0;
        p->pend_vr = a;
        double *b = realloc(p->pend_v, cap * 8);
        if (!b) return 0;
        p->pend_v = b;
        p->cap_pend = cap;
    }
    memcpy(p->pend_vr + p->n_pend, vr, n * 4);
    memcpy(p->pend_v + p->n_pend, v, n * 8);
    p->n_pend += n;
    p->inputs_changed = 1;
    return 1;
}

/* keep a call that returns only a status for the next request: its id, then (the
 * caller's) arguments; it may change the outputs */
static ch_buf *keep_call(proxy *p, uint32_t id) {
    p->n_later += 1;
    put_u32(&p->later, id);
    p->fresh = 0;
    return &p->later;
}

static void free_proxy(proxy *p) {
    if (!p) return;
    if (p->pid > 0 && p->wstatus == -1) {
        if (!p->freed) kill(p->pid, SIGKILL);  /* no instance to free: it has nothing to do */
        reap(p, FREE_WAIT);
    }
    if (p->sh) munmap(p->sh, CH_SIZE);
    buf_free(&p->req);
    buf_free(&p->rep);
    buf_free(&p->later);
    free(p->pend_vr); free(p->pend_v); free(p->host); free(p->in_vr); free(p->out_vr);
    free(p->out_feed); free(p->cache);
    free(p);
}

/* free: the host frees the FMU's instance and exits */
static void close_proxy(proxy *p, uint32_t id) {
    if (!p) return;
    if (!p->dead) {
        begin(p, id, 0);
        p->freed = transport(p) == 0;
    }
    free_proxy(p);
}

/* --- the calls of the same shape in FMI 2.0 and 3.0 (proxy2.c, proxy3.c) ------------------ */
#define P ((proxy *)c)
#define ALIVE do { if (!c || P->dead) return 3; } while (0)
#define SEND do { if (transport(P)) return 3; } while (0)
#define B (&P->req)
#define R (&P->rep)
/* a call's start: refuse a missing or dead instance, then begin the request of `id` */
#define BEGIN(id, keeps) do { ALIVE; begin(P, id, keeps); } while (0)

/* send the request: the reply's status */
static int sent(proxy *p) { return transport(p) ? 3 : status_of(p); }

/* send the request: the reply's status, then its `n` bytes of results copied to `out` */
static int fetched(proxy *p, void *out, size_t n) {
    if (transport(p)) return 3;
    int s = status_of(p);
    get_into(&p->rep, out, n);
    return p->rep.bad ? 3 : s;
}

/* the failure of instantiating, to the FMU's logger (the instance does not exist) */
static void say(proxy *p, const char *name, const char *what) {
    char text[400];
    if (!p->logger) return;
    snprintf(text, sizeof text, "%s: %s", what, p->fail_text);
    p->deliver(p, 3, name, "error", text);
}

/* a new instance's proxy, its host started and the instantiate request `id` begun, with
 * the importer's log callback; NULL when the host cannot start (said to the logger) */
static proxy *instantiating(uint32_t id, const char *name, void *logger, void *env,
                            void (*deliver)(proxy *, int, const char *, const char *,
                                            const char *)) {
    char path[4096];
    last_kind = 0;
    last_text[0] = 0;
    proxy *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    p->wstatus = -1;
    p->current = id < F3_InstantiateCoSimulation ? "fmi2Instantiate" : "fmi3Instantiate";
    p->logger = logger;
    p->env = env;
    p->deliver = deliver;
    if (config_path(path, sizeof path) || read_config(p, path)) {
        set_failure(p, FAIL_START, 0, "the proxy's cosim-proxy.conf cannot be read");
    } else {
        if (next_timeout > 0) p->timeout = next_timeout;
        next_timeout = 0;
        start_host(p, path);
    }
    if (p->dead) {
        say(p, name, FN_NAMES[id]);
        free_proxy(p);
        return NULL;
    }
    begin(p, id, 0);
    return p;
}

/* the instance once the request is answered with ok (NULL: freed, the failure of a host
 * that went away said to the logger as `what`) */
static void *instantiated(proxy *p, const char *name, const char *what) {
    if (transport(p) || status_of(p) != 0) {
        if (p->dead) say(p, name, what);
        free_proxy(p);
        return NULL;
    }
    return p;
}

/* a call with no arguments and no results but its status */
static int plain(void *c, uint32_t id) {
    BEGIN(id, 0);
    return sent(P);
}

/* the FMI functions (fmi2 or fmi3, V) named NAME that have only that shape */
#define PLAIN(V, NAME)                                                                       \
    EXPORT int fmi##V##NAME(void *c) { return plain(c, F##V##_##NAME); }

/* ExitInitializationMode: the reply brings the outputs' first values */
static int exit_initialization(void *c, uint32_t id) {
    BEGIN(id, 0);
    SEND;
    int s = status_of(P);
    take_fill(P);
    return s;
}

/* FMU states are the host's pointers, handed back and forth as they are: Get and Free */
static int state_call(void *c, uint32_t id, void **state) {
    BEGIN(id, 1);
    put_u64(B, (uint64_t)(uintptr_t)*state);
    SEND;
    int s = status_of(P);
    uint64_t v = get_u64(R);
    if (!R->bad) *state = (void *)(uintptr_t)v;
    return R->bad ? 3 : s;
}

static int set_state(void *c, uint32_t id, void *state) {
    BEGIN(id, 0);
    put_u64(B, (uint64_t)(uintptr_t)state);
    return sent(P);
}

static int state_size(void *c, uint32_t id, void *state, size_t *size) {
    BEGIN(id, 1);
    put_u64(B, (uint64_t)(uintptr_t)state);
    SEND;
    int s = status_of(P);
    *size = (size_t)get_u64(R);
    return R->bad ? 3 : s;
}

static int serialize(void *c, uint32_t id, void *state, void *bytes, size_t size) {
    BEGIN(id, 1);
    put_u64(B, (uint64_t)(uintptr_t)state);
    put_u64(B, size);
    return fetched(P, bytes, size);
}

static int deserialize(void *c, uint32_t id, const void *bytes, size_t size, void **state) {
    BEGIN(id, 1);
    put_u64(B, size);
    put(B, bytes, size);
    SEND;
    int s = status_of(P);
    uint64_t v = get_u64(R);
    if (!R->bad) *state = (void *)(uintptr_t)v;
    return R->bad ? 3 : s;
}

/* the FMU state functions of FMI version V, whose names spell the state STATE and
 * deserialize DESERIALIZE, BYTE their bytes' type */
#define STATE_FUNCTIONS(V, STATE, DESERIALIZE, BYTE)                                         \
    EXPORT int fmi##V##Get##STATE(void *c, void **state) {                                   \
        return state_call(c, F##V##_Get##STATE, state);                                      \
    }                                                                                        \
    EXPORT int fmi##V##Free##STATE(void *c, void **state) {                                  \
        return state_call(c, F##V##_Free##STATE, state);                                     \
    }                                                                                        \
    EXPORT int fmi##V##Set##STATE(void *c, void *state) {                                    \
        return set_state(c, F##V##_Set##STATE, state);                                       \
    }                                                                                        \
    EXPORT int fmi##V##Serialized##STATE##Size(void *c, void *state, size_t *size) {         \
        return state_size(c, F##V##_Serialized##STATE##Size, state, size);                   \
    }                                                                                        \
    EXPORT int fmi##V##Serialize##STATE(void *c, void *state, BYTE bytes[], size_t size) {   \
        return serialize(c, F##V##_Serialize##STATE, state, bytes, size);                    \
    }                                                                                        \
    EXPORT int fmi##V##DESERIALIZE##STATE(void *c, const BYTE bytes[], size_t size,          \
                                          void **state) {                                    \
        return deserialize(c, F##V##_##DESERIALIZE##STATE, bytes, size, state);              \
    }

/* fmiVSetDebugLogging and fmiVEXPERIMENT, which sets the experiment up (fmi2SetupExperiment,
 * fmi3EnterInitializationMode); BOOL is the version's boolean, sent as 32 bits */
#define SETUP_CALLS(V, EXPERIMENT, BOOL)                                                     \
    EXPORT int fmi##V##SetDebugLogging(void *c, BOOL on, size_t n,                           \
                                       const char *const categories[]) {                     \
        BEGIN(F##V##_SetDebugLogging, 1);                                                    \
        put_u32(B, (uint32_t)on);                                                            \
        put_u32(B, (uint32_t)n);                                                             \
        for (size_t i = 0; i < n; i++) put_str(B, categories[i]);                            \
        return sent(P);                                                                      \
    }                                                                                        \
    EXPORT int fmi##V##EXPERIMENT(void *c, BOOL tol_defined, double tol, double start,       \
                                  BOOL stop_defined, double stop) {                          \
        BEGIN(F##V##_##EXPERIMENT, 0);                                                       \
        put_u32(B, (uint32_t)tol_defined); put_f64(B, tol); put_f64(B, start);               \
        put_u32(B, (uint32_t)stop_defined); put_f64(B, stop);                                \
        return sent(P);                                                                      \
    }

/* fmiVSetTime and fmiVSetContinuousStates, kept for the next call (which reports their
 * status); PUT_COUNT writes the count of states (FMI 2.0: 32 bits, 3.0: 64) */
#define KEPT_CALLS(V, PUT_COUNT)                                                             \
    EXPORT int fmi##V##SetTime(void *c, double time) {                                       \
        ALIVE;                                                                               \
        put_f64(keep_call(P, F##V##_SetTime), time);                                         \
        return 0;                                                                            \
    }                                                                                        \
    EXPORT int fmi##V##SetContinuousStates(void *c, const double x[], size_t n) {            \
        ALIVE;                                                                               \
        ch_buf *b = keep_call(P, F##V##_SetContinuousStates);                                \
        PUT_COUNT(b, n);                                                                     \
        put(b, x, n * 8);                                                                    \
        return 0;                                                                            \
    }

/* the doStep request of each version (proxy2.c, proxy3.c) */
static void step_request(void *c, double t, double h, int no_set);

/* a doStep from t over h, its reply into p->rep: the one of the step posted before
 * (cosim_proxy_step_post) when it is of the same t and h; 0, or -1 (the host is gone) */
static int do_step(void *c, double t, double h, int no_set) {
    if (no_set && P->flight && P->flight_t == t && P->flight_h == h) return finish_flight(P);
    step_request(c, t, h, no_set);
    return transport(P);
}

/* the Model Exchange getters of n doubles (the count: FMI 2.0 32 bits, 3.0 64) */
static int get_array(void *c, uint32_t id, double x[], size_t n) {
    BEGIN(id, 1);
    if (id < F3_InstantiateCoSimulation) put_u32(B, (uint32_t)n); else put_u64(B, n);
    return fetched(P, x, n * 8);
}
#define GET_ARRAY(V, NAME)                                                                   \
    EXPORT int fmi##V##NAME(void *c, double x[], size_t n) {                                 \
        return get_array(c, F##V##_##NAME, x, n);                                            \
    }

/* --- what the master may ask -------------------------------------------------------------- */
EXPORT int cosim_proxy_failure(void *instance, int *code, char *call, size_t ncall,
                               char *text, size_t ntext) {
    proxy *p = instance;
    int kind = p ? p->fail_kind : last_kind;
    if (code) *code = p ? p->fail_code : last_code;
    if (call && ncall) snprintf(call, ncall, "%s", p ? p->fail_call : last_call);
    if (text && ntext) snprintf(text, ntext, "%s", p ? p->fail_text : last_text);
    return kind;
}

EXPORT void cosim_proxy_next_timeout(double seconds) { next_timeout = seconds; }

EXPORT long cosim_proxy_pid(void *instance) {
    proxy *p = instance;
    return p ? (long)p->pid : 0;
}

EXPORT int cosim_proxy_step_post(void *c, double t, double h) {
    if (!c || P->dead || P->flight) return -1;
    step_request(c, t, h, 1);
    return post_flight(P, t, h);
}

EXPORT double cosim_proxy_ping(void *instance, long n) {
    proxy *p = instance;
    if (!p || p->dead) return -1.0;
    double start = ch_now();
    for (long i = 0; i < n; i++) {
        p->current = "ping";
        CH_DATA(p->sh)[0] = 0;
        if (round_trip(p, REQ_PING, 0)) return -1.0;
    }
    return ch_now() - start;
}
