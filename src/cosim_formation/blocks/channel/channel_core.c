/* The communication channel as a block core (native/block_core.h): the channel FMU's
 * model and the compiled loop's channel.
 *
 * Reproduces cosim_formation.blocks.channel.Channel step for step and bit for bit:
 * delays in whole base steps, down windows, seeded loss (numpy's PCG64, native/pcg64.h),
 * send rates, the relay policies "newest", "shortest" and "none", and the age of every
 * held sample. The topology (nodes, streams, links, taps) and the layout of the variables
 * come from the generated configuration (blocks/channel/spec.py); every other value is a
 * parameter held in real[] / integer[] (indexed by value reference) and read when the run
 * starts. No direct feedthrough: the outputs change only when the channel advances (every
 * delay is >= 1 base step).
 *
 * Per stream (a stream's delays, rings and held samples are independent of the others):
 *   held[node][origin][size], stamp[node][origin] (base step of the sample), via[node][origin]
 *   (the node it came from, -1 before any), accept[node][origin] (shortest: the previous hop
 *   on the least-delay path), samples[origin][L][size] (each tracked origin's own samples of
 *   the last L steps, step k in row k % L), and a ring of in-flight packets indexed by
 *   arrival step with length L = max delay + 1: ok[slot][link], rstamp[slot][link][origin]
 *   and, for the relayed pairs only (a link that may carry an origin other than its
 *   sender), rvalue[slot][pair][size]. A direct packet's value is samples[origin][stamp % L]:
 *   values are not copied per link, so the rings cost 1 + 8 n_tracked bytes per link and
 *   slot (blocks/channel/state.py).
 * One base step k (cosim_formation.blocks.channel.Channel.update):
 *   1. link i sends when k % period_i == 0; when any link sends, one uniform number is drawn
 *      per link, in link order (the same draws as numpy's Generator.random(out=...));
 *   2. a sending link is blocked when down at t0 + k h, lost when its number < loss;
 *   3. shortest: the routes are recomputed when the set of up links changed;
 *   4. each stream: the senders' own inputs become their held samples (stamp k) and their
 *      samples of step k, every link puts the sender's held stamps (and relayed values)
 *      into slot (k + D_i) % L;
 *   5. each stream: the packets of slot (k + 1) % L arrive unless their link is down at
 *      t0 + (k + 1) h; taken link by link, a sample replaces the receiver's when newer (a
 *      tie goes to the direct link from the origin).
 * The outputs at step k are the taps' held samples and their ages (k - stamp) h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "block_core.h"
#include "pcg64.h"

#if BLOCK_FEEDTHROUGH || BLOCK_VR_INPUT != CH_VR_INPUT || BLOCK_VR_OUTPUT != CH_VR_OUTPUT
#error "block_config.h does not have the channel's layout"
#endif

/* The counters of the Python channel (blocks/channel/exact.py), which a loop that runs the
 * core in place of that channel keeps (ch_count_into; the FMU counts nothing): per link
 * and stream (counts[(link * n_streams + stream) * CH_N_COUNTERS + counter]) sent,
 * delivered, lost, down, relayed; per tap and stream (relayed[tap * n_streams + stream])
 * the steps whose held sample came through a relay. */
enum { CH_N_COUNTERS = 5, CH_SENT = 0, CH_DELIVERED = 1, CH_LOST = 2, CH_DOWN = 3,
       CH_RELAYED = 4 };
typedef struct {
    int64_t *counts;
    int64_t *relayed;
} ChCounters;

#define TIME_EPS 1e-9
#define RELAY_NEWEST 0
#define RELAY_SHORTEST 1
#define RELAY_NONE 2

typedef struct {
    int size, offset, length;
    int lead;        /* the first stream with the same delays: its ring is this one's */
    int last;        /* no later stream shares this ring: its delivery clears the flags */
    int owns_ring;   /* ok and rstamp were allocated here (not a lead's, not given) */
    int steps[CH_N_LINKS];
    double *held;
    int64_t *stamp, *via, *accept;
    unsigned char *ok;
    int64_t *rstamp;
    double *rvalue, *samples;
} ChStream;

struct BlockCore {
    double real[BLOCK_N_REAL];
    int integer[BLOCK_N_INTEGER];
    int started;
    int64_t last_k;  /* the last step advanced from (-1: none) */
    ChCounters counters;  /* counts.counts NULL: nothing is counted */
    double t0, h;
    int relay;
    int period[CH_N_LINKS];
    double loss[CH_N_LINKS], uniform[CH_N_LINKS];
    unsigned char down[CH_N_LINKS], down_next[CH_N_LINKS], routed_down[CH_N_LINKS];
    unsigned char ok[CH_N_LINKS];
    int routed;
    int n_relayed;
    int *pair; /* pair[link * CH_N_TRACKED + o]: index of a relayed pair, -1 otherwise */
    unsigned char *given_ok[CH_N_STREAMS];  /* ring storage given by ch_use_ring, or NULL */
    int64_t *given_rstamp[CH_N_STREAMS];
    int given_length[CH_N_STREAMS];
    pcg64 rng;
    ChStream stream[CH_N_STREAMS];
    char message[256];
};

double *block_reals(BlockCore *core) { return core->real; }
int *block_integers(BlockCore *core) { return core->integer; }

static void release(BlockCore *core) {
    int j;
    for (j = 0; j < CH_N_STREAMS; j++) {
        ChStream *s = &core->stream[j];
        if (s->owns_ring) { free(s->ok); free(s->rstamp); }
        s->owns_ring = 0;
        free(s->held); free(s->stamp); free(s->via); free(s->accept);
        free(s->rvalue); free(s->samples);
        s->held = NULL; s->stamp = s->via = s->accept = s->rstamp = NULL;
        s->ok = NULL; s->rvalue = s->samples = NULL;
    }
    free(core->pair);
    core->pair = NULL;
    core->started = 0;
}

BlockCore *block_new(void) {
    BlockCore *core = (BlockCore *)calloc(1, sizeof(BlockCore));
    if (core == NULL) return NULL;
    memcpy(core->real, BLOCK_REAL_START, sizeof(core->real));
    memcpy(core->integer, BLOCK_INTEGER_START, sizeof(core->integer));
    core->last_k = -1;
    return core;
}

void block_free(BlockCore *core) {
    if (core == NULL) return;
    release(core);
    free(core);
}

/* cosim_formation.blocks.channel.delay_steps: whole steps, exact within 1e-9, else up. */
static int delay_steps(double delay, double h) {
    double n = delay / h, whole = nearbyint(n);
    double steps = fabs(n - whole) <= 1e-9 * (n > 1.0 ? n : 1.0) ? whole : ceil(n);
    return steps < 1.0 ? 1 : (int)steps;
}

static const char *fail(BlockCore *core, const char *what, const char *name) {
    snprintf(core->message, sizeof(core->message), "%s%s", what, name);
    return core->message;
}

static const char *read_parameters(BlockCore *core) {
    int i, j, w;
    double h = core->real[CH_VR_H];
    if (!(h > 0.0) || !isfinite(h)) return fail(core, "h must be > 0 and finite", "");
    core->h = h;
    core->relay = core->integer[CH_VI_RELAY];
    if (core->relay < 0 || core->relay > 2)
        return fail(core, "relay must be 0 (newest), 1 (shortest) or 2 (none)", "");
    if (core->integer[CH_VI_SEED] < 0 || core->integer[CH_VI_SEED_HIGH] < 0)
        return fail(core, "seed and seed_high must be >= 0", "");
    if (core->integer[CH_VI_SEED_TOP] < 0 || core->integer[CH_VI_SEED_TOP] > 3)
        return fail(core, "seed_top must be 0, 1, 2 or 3 (bits 62 and 63 of the seed)", "");
    for (i = 0; i < CH_N_LINKS; i++) {
        const double *p = core->real + CH_VR_LINK + i * CH_LINK_STRIDE;
        core->period[i] = core->integer[CH_VI_PERIOD + i];
        if (core->period[i] < 1) return fail(core, "period must be >= 1 on link ", ch_link_name[i]);
        core->loss[i] = p[CH_N_STREAMS];
        if (!(core->loss[i] >= 0.0 && core->loss[i] <= 1.0))
            return fail(core, "loss must be in [0, 1] on link ", ch_link_name[i]);
        for (j = 0; j < CH_N_STREAMS; j++) {
            if (!(p[j] >= 0.0) || !isfinite(p[j]))
                return fail(core, "delays must be >= 0 and finite on link ", ch_link_name[i]);
            core->stream[j].steps[i] = delay_steps(p[j], h);
        }
        for (w = 0; w < CH_N_WINDOWS; w++)
            if (isnan(p[CH_N_STREAMS + 1 + w]) || isnan(p[CH_N_STREAMS + 1 + CH_N_WINDOWS + w]))
                return fail(core, "down windows must not be NaN on link ", ch_link_name[i]);
    }
    return NULL;
}

/* Allocate stream j's arrays; its ring is its lead's, the one given, or its own. */
static int allocate(BlockCore *core, int j) {
    ChStream *s = &core->stream[j];
    size_t nt = (size_t)CH_N_NODES * CH_N_TRACKED, L = (size_t)s->length;
    int n_relayed = core->n_relayed;
    s->held = (double *)calloc(nt * (size_t)s->size + 1, sizeof(double));
    s->stamp = (int64_t *)calloc(nt + 1, sizeof(int64_t));
    s->via = (int64_t *)calloc(nt + 1, sizeof(int64_t));
    s->accept = (int64_t *)calloc(nt + 1, sizeof(int64_t));
    if (s->lead != j) {
        s->ok = core->stream[s->lead].ok;
        s->rstamp = core->stream[s->lead].rstamp;
    } else if (core->given_ok[j] != NULL) {
        s->ok = core->given_ok[j];
        s->rstamp = core->given_rstamp[j];
        memset(s->ok, 0, L * CH_N_LINKS);
    } else {
        s->ok = (unsigned char *)calloc(L * CH_N_LINKS + 1, 1);
        s->rstamp = (int64_t *)malloc((L * CH_N_LINKS * CH_N_TRACKED + 1) * sizeof(int64_t));
        s->owns_ring = 1;
    }
    s->rvalue = (double *)calloc(L * (size_t)n_relayed * (size_t)s->size + 1, sizeof(double));
    s->samples = (double *)calloc((size_t)CH_N_TRACKED * L * (size_t)s->size + 1,
                                  sizeof(double));
    if (!(s->held && s->stamp && s->via && s->accept && s->ok && s->rstamp && s->rvalue
          && s->samples)) return 0;
    if (s->lead == j) {
        size_t i, n = L * CH_N_LINKS * CH_N_TRACKED;
        for (i = 0; i < n; i++) s->rstamp[i] = -1;
    }
    return 1;
}

/* Streams with the same delays on every link travel in the same packets: they share the
 * ring of the first of them (the Python channel's groups, layout.py _same_delays). */
static void group_streams(BlockCore *core) {
    int j, a;
    for (j = 0; j < CH_N_STREAMS; j++) {
        ChStream *s = &core->stream[j];
        s->lead = j;
        for (a = 0; a < j; a++)
            if (memcmp(core->stream[a].steps, s->steps, sizeof(s->steps)) == 0) {
                s->lead = core->stream[a].lead;
                break;
            }
    }
    for (j = 0; j < CH_N_STREAMS; j++) {
        core->stream[j].last = 1;
        for (a = j + 1; a < CH_N_STREAMS; a++)
            if (core->stream[a].lead == core->stream[j].lead) core->stream[j].last = 0;
    }
}

/* Give the core the storage of stream j's ring before block_start: ok (length, n_links)
 * bytes and rstamp (length, n_links, n_tracked) int64, kept by the caller and used in
 * place (NULL: the core allocates its own). block_start refuses a length other than the
 * ring's (largest delay + 1) or a stream that shares another's ring. */
void ch_use_ring(BlockCore *core, int j, unsigned char *ok, int64_t *rstamp, int length) {
    core->given_ok[j] = ok;
    core->given_rstamp[j] = ok != NULL ? rstamp : NULL;
    core->given_length[j] = length;
}

/* The relayed pairs (link, origin): the link may carry the origin, which is neither its
 * sender nor its receiver (and the relay policy is not "none"), numbered in link-major
 * order as ChannelLayout.relayed_link / relayed_origin. Returns 0 when out of memory. */
static int number_pairs(BlockCore *core) {
    int i, o, p = 0;
    core->pair = (int *)malloc(((size_t)CH_N_LINKS * CH_N_TRACKED + 1) * sizeof(int));
    if (core->pair == NULL) return 0;
    for (i = 0; i < CH_N_LINKS; i++)
        for (o = 0; o < CH_N_TRACKED; o++) {
            int origin = ch_tracked[o];
            int relayed = core->relay != RELAY_NONE && origin != ch_sender[i]
                          && origin != ch_receiver[i];
            core->pair[(size_t)i * CH_N_TRACKED + o] = relayed ? p++ : -1;
        }
    core->n_relayed = p;
    return 1;
}

static void output(BlockCore *core, int64_t k) {
    int t, j, e;
    for (t = 0; t < CH_N_TAPS; t++) {
        int r = ch_tap_receiver[t], o = ch_tap_tracked[t];
        for (j = 0; j < CH_N_STREAMS; j++) {
            ChStream *s = &core->stream[j];
            const double *held = s->held + ((size_t)r * CH_N_TRACKED + o) * s->size;
            double *out = core->real + CH_VR_OUTPUT + t * CH_TOTAL_SIZE + s->offset;
            for (e = 0; e < s->size; e++) out[e] = held[e];
            core->real[CH_VR_AGE + t * CH_N_STREAMS + j] =
                (double)(k - s->stamp[r * CH_N_TRACKED + o]) * core->h;
        }
    }
}

/* Read the parameters and start a run at t0 (s): every node holds the initial values
 * stamped t0, nothing is in flight, the generator is seeded, the outputs are written.
 * Returns NULL, or a message naming the bad parameter. */
const char *block_start(BlockCore *core, double t0) {
    const char *problem;
    int i, j, n, o;
    uint64_t seed;
    release(core);
    if ((problem = read_parameters(core)) != NULL) return problem;
    core->t0 = t0;
    group_streams(core);
    for (j = 0; j < CH_N_STREAMS; j++) {
        ChStream *s = &core->stream[j];
        s->length = 1;
        for (i = 0; i < CH_N_LINKS; i++)
            if (s->steps[i] + 1 > s->length) s->length = s->steps[i] + 1;
        if (core->given_ok[j] != NULL && (s->lead != j || core->given_length[j] != s->length)) {
            snprintf(core->message, sizeof(core->message),
                     "the ring given for stream %d has %d slots; it needs %d and no other "
                     "stream's", j, core->given_length[j], s->length);
            return core->message;
        }
    }
    if (!number_pairs(core)) { release(core); return fail(core, "out of memory", ""); }
    for (j = 0; j < CH_N_STREAMS; j++) {
        ChStream *s = &core->stream[j];
        s->size = ch_stream_size[j];
        s->offset = ch_stream_offset[j];
        if (!allocate(core, j)) {
            release(core);
            return fail(core, "out of memory", "");
        }
        for (n = 0; n < CH_N_NODES; n++)
            for (o = 0; o < CH_N_TRACKED; o++) {
                memcpy(s->held + ((size_t)n * CH_N_TRACKED + o) * s->size,
                       core->real + CH_VR_INITIAL + o * CH_TOTAL_SIZE + s->offset,
                       (size_t)s->size * sizeof(double));
                s->stamp[n * CH_N_TRACKED + o] = 0;
                s->via[n * CH_N_TRACKED + o] = -1;
                s->accept[n * CH_N_TRACKED + o] = -1;
            }
    }
    seed = pcg64_join_seed(core->integer[CH_VI_SEED_TOP], core->integer[CH_VI_SEED_HIGH],
                           core->integer[CH_VI_SEED]);
    pcg64_seed(&core->rng, seed);
    memset(core->uniform, 0, sizeof(core->uniform));
    core->routed = 0;
    core->last_k = -1;
    core->started = 1;
    output(core, 0);
    return NULL;
}

/* Which links are down at t (s): a window [start, end) is on when
 * t >= start - eps and not t >= end - eps. */
static void links_down(const BlockCore *core, double t, unsigned char *down) {
    int i, w;
    for (i = 0; i < CH_N_LINKS; i++) {
        const double *p = core->real + CH_VR_LINK + i * CH_LINK_STRIDE + CH_N_STREAMS + 1;
        down[i] = 0;
        for (w = 0; w < CH_N_WINDOWS; w++)
            if (t >= p[w] - TIME_EPS && !(t >= p[CH_N_WINDOWS + w] - TIME_EPS)) down[i] = 1;
    }
}

/* Dijkstra from origin over the up links: each node's previous hop (-1: origin or
 * unreachable); nodes are settled in order of (distance, index), ties go to the direct
 * link from the origin (_least_delay_predecessors). */
static void least_delay(const BlockCore *core, const ChStream *s, int origin, int o) {
    int64_t dist[CH_N_NODES];
    int pred[CH_N_NODES], seen[CH_N_NODES], done[CH_N_NODES], n, i;
    for (n = 0; n < CH_N_NODES; n++) { dist[n] = 0; pred[n] = -1; seen[n] = 0; done[n] = 0; }
    seen[origin] = 1;
    for (;;) {
        int u = -1;
        for (n = 0; n < CH_N_NODES; n++)
            if (seen[n] && !done[n] && (u < 0 || dist[n] < dist[u])) u = n;
        if (u < 0) break;
        done[u] = 1;
        for (i = 0; i < CH_N_LINKS; i++) {
            int v = ch_receiver[i];
            int64_t nd;
            if (core->down[i] || ch_sender[i] != u || v == origin) continue;
            nd = dist[u] + s->steps[i];
            /* weights >= 1: a settled node is never improved, and the tie rule needs
             * u == origin, which is settled first */
            if (!seen[v] || nd < dist[v] || (nd == dist[v] && u == origin && pred[v] != origin)) {
                seen[v] = 1;
                dist[v] = nd;
                pred[v] = u;
            }
        }
    }
    for (n = 0; n < CH_N_NODES; n++) s->accept[n * CH_N_TRACKED + o] = pred[n];
}

static void route(BlockCore *core) {
    int j, o;
    if (core->routed && memcmp(core->routed_down, core->down, sizeof(core->down)) == 0) return;
    memcpy(core->routed_down, core->down, sizeof(core->down));
    core->routed = 1;
    for (j = 0; j < CH_N_STREAMS; j++)
        for (o = 0; o < CH_N_TRACKED; o++) least_delay(core, &core->stream[j], ch_tracked[o], o);
}

static void send(BlockCore *core, int j, int64_t k) {
    ChStream *s = &core->stream[j];
    int p, i, o, e, shortest = core->relay == RELAY_SHORTEST, lead = s->lead == j;
    size_t size = (size_t)s->size, row = (size_t)(k % s->length);
    for (p = 0; p < CH_N_OWN; p++) {
        int node = ch_own_node[p], ot = ch_own_tracked[p];
        const double *in = core->real + CH_VR_INPUT + ch_own_input[p] * CH_TOTAL_SIZE + s->offset;
        memcpy(s->held + ((size_t)node * CH_N_TRACKED + ot) * size, in, size * sizeof(double));
        memcpy(s->samples + ((size_t)ot * s->length + row) * size, in, size * sizeof(double));
        s->stamp[node * CH_N_TRACKED + ot] = k;
        s->via[node * CH_N_TRACKED + ot] = node;
    }
    for (i = 0; i < CH_N_LINKS; i++) {
        int S = ch_sender[i], R = ch_receiver[i];
        int slot = (int)((k % s->length + s->steps[i]) % s->length);
        if (lead) s->ok[slot * CH_N_LINKS + i] = core->ok[i];
        for (o = 0; o < CH_N_TRACKED; o++) {
            int origin = ch_tracked[o], pair = core->pair[(size_t)i * CH_N_TRACKED + o];
            size_t at = ((size_t)slot * CH_N_LINKS + i) * CH_N_TRACKED + o;
            int carry;
            if (!lead && pair < 0) continue;  /* nothing of this pair is the stream's own */
            carry = origin != R && (core->relay != RELAY_NONE || origin == S)
                    && s->via[S * CH_N_TRACKED + o] >= 0 && core->ok[i];
            if (shortest) carry = carry && s->accept[R * CH_N_TRACKED + o] == S;
            /* a stream sharing its lead's ring has the lead's stamps (same delays) */
            if (lead) s->rstamp[at] = carry ? s->stamp[S * CH_N_TRACKED + o] : -1;
            if (pair >= 0) {
                double *value = s->rvalue + ((size_t)slot * core->n_relayed + pair) * size;
                const double *held = s->held + ((size_t)S * CH_N_TRACKED + o) * size;
                for (e = 0; e < s->size; e++) value[e] = carry ? held[e] : 0.0;
            }
        }
    }
}

/* Deliver what arrives at step k on stream j; count into `counts` unless NULL. */
static void deliver(BlockCore *core, int j, int64_t k, int64_t *counts) {
    ChStream *s = &core->stream[j];
    int i, o, any = 0, shortest = core->relay == RELAY_SHORTEST;
    int m = (int)(k % s->length);
    unsigned char *arrived = s->ok + (size_t)m * CH_N_LINKS;
    for (i = 0; i < CH_N_LINKS; i++) any |= arrived[i];
    if (!any) return;
    for (i = 0; i < CH_N_LINKS; i++) {
        int S = ch_sender[i], R = ch_receiver[i], delivered = arrived[i] && !core->down_next[i];
        int64_t *count = counts ? counts + ((size_t)i * CH_N_STREAMS + j) * CH_N_COUNTERS
                                : NULL;
        if (count && arrived[i]) count[core->down_next[i] ? CH_DOWN : CH_DELIVERED] += 1;
        if (s->last) arrived[i] = 0;  /* the ring's last stream has taken the packet */
        if (!delivered) continue;
        for (o = 0; o < CH_N_TRACKED; o++) {
            size_t at = ((size_t)m * CH_N_LINKS + i) * CH_N_TRACKED + o;
            int64_t fresh = s->rstamp[at], cur = s->stamp[R * CH_N_TRACKED + o];
            int64_t came = s->via[R * CH_N_TRACKED + o];
            int direct = ch_tracked[o] == S, take;
            const double *value;
            if (fresh < 0) continue;
            take = fresh > cur || (fresh == cur && direct && came != S);
            if (shortest) take = take && s->accept[R * CH_N_TRACKED + o] == S;
            if (!take) continue;
            s->stamp[R * CH_N_TRACKED + o] = fresh;
            s->via[R * CH_N_TRACKED + o] = S;
            value = direct
                ? s->samples + ((size_t)o * s->length + (size_t)(fresh % s->length)) * s->size
                : s->rvalue + ((size_t)m * core->n_relayed
                               + core->pair[(size_t)i * CH_N_TRACKED + o]) * s->size;
            memcpy(s->held + ((size_t)R * CH_N_TRACKED + o) * s->size, value,
                   (size_t)s->size * sizeof(double));
            if (count && !direct) count[CH_RELAYED] += 1;
        }
    }
}

/* Per tap and stream, one more step whose held sample came through a relay. */
static void count_relayed(const BlockCore *core, int64_t *relayed) {
    int t, j;
    for (t = 0; t < CH_N_TAPS; t++) {
        int r = ch_tap_receiver[t], o = ch_tap_tracked[t];
        for (j = 0; j < CH_N_STREAMS; j++) {
            int64_t via = core->stream[j].via[r * CH_N_TRACKED + o];
            if (via >= 0 && via != ch_tracked[o]) relayed[t * CH_N_STREAMS + j] += 1;
        }
    }
}

/* One base step from k: draw, send from the inputs, deliver at k + 1; count into `c`
 * (the Python channel's counters) unless it is NULL, as the FMU's steps do. */
static void update(BlockCore *core, int64_t k, const ChCounters *c) {
    int i, j, sending_any = 0;
    unsigned char sending[CH_N_LINKS];
    if (c) count_relayed(core, c->relayed);
    for (i = 0; i < CH_N_LINKS; i++) {
        sending[i] = (k % core->period[i]) == 0;
        sending_any |= sending[i];
    }
    if (sending_any)
        for (i = 0; i < CH_N_LINKS; i++) core->uniform[i] = pcg64_next_double(&core->rng);
    links_down(core, core->t0 + (double)k * core->h, core->down);
    for (i = 0; i < CH_N_LINKS; i++) {
        int lost = sending[i] && !core->down[i] && core->uniform[i] < core->loss[i];
        if (c)
            for (j = 0; j < CH_N_STREAMS; j++) {
                int64_t *count = c->counts + ((size_t)i * CH_N_STREAMS + j) * CH_N_COUNTERS;
                count[CH_SENT] += sending[i];
                count[CH_DOWN] += sending[i] && core->down[i];
                count[CH_LOST] += lost;
            }
        core->ok[i] = sending[i] && !core->down[i] && !lost;
    }
    if (core->relay == RELAY_SHORTEST) route(core);
    for (j = 0; j < CH_N_STREAMS; j++) send(core, j, k);
    links_down(core, core->t0 + (double)(k + 1) * core->h, core->down_next);
    for (j = 0; j < CH_N_STREAMS; j++) deliver(core, j, k + 1, c ? c->counts : NULL);
}

const char *block_evaluate(BlockCore *core) {
    (void)core; /* no feedthrough: the outputs are those written by the last step */
    return NULL;
}

/* Advance from the communication point t (s) by step (s), a whole number of base steps:
 * each base step sends from the current inputs and delivers what arrives at its end.
 * The outputs are then those at t + step. Returns NULL, or a message. */
const char *block_advance(BlockCore *core, double t, double step) {
    double h = core->h, n = step / h, whole = nearbyint(n);
    int64_t k, m, q;
    const ChCounters *c = core->counters.counts != NULL ? &core->counters : NULL;
    if (!core->started) return fail(core, "the run has not started", "");
    if (!(whole >= 1.0) || fabs(n - whole) > 1e-9 * whole)
        return fail(core, "the communication step must be a whole number (>= 1) of h", "");
    k = (int64_t)nearbyint((t - core->t0) / h);
    m = (int64_t)whole;
    for (q = 0; q < m; q++) update(core, k + q, c);
    core->last_k = k + m - 1;
    output(core, k + m);
    return NULL;
}

/* ---------------------------------------------------------------- for a loop */

/* Count into the Python channel's counters (see ChCounters) from now on; NULL: stop. */
void ch_count_into(BlockCore *core, int64_t *counts, int64_t *relayed) {
    core->counters.counts = counts;
    core->counters.relayed = relayed;
}

/* The last step the core advanced from (-1: none). */
int64_t ch_last_step(const BlockCore *core) { return core->last_k; }

/* The ring length of stream j (largest delay + 1; after block_start). */
int ch_stream_length(const BlockCore *core, int j) { return core->stream[j].length; }

/* The state of stream j, copied into arrays laid out as the Python channel's group of
 * streams (size g values per origin, stream j at columns offset .. offset + size - 1):
 * held (n, nt, g), rvalue (L, n_relayed, g), samples (nt, L, g); and each unless NULL:
 * stamp, via, accept (n, nt); L = ch_stream_length(core, j). The ring's flags and stamps
 * are not copied: the core steps the arrays given by ch_use_ring. */
void ch_copy_stream(const BlockCore *core, int j, int g, int offset, double *held,
                    int64_t *stamp, int64_t *via, int64_t *accept, double *rvalue,
                    double *samples) {
    const ChStream *s = &core->stream[j];
    size_t nt = (size_t)CH_N_NODES * CH_N_TRACKED, L = (size_t)s->length;
    size_t a, size = (size_t)s->size;
    size_t values = L * (size_t)core->n_relayed;
    for (a = 0; a < nt; a++)
        memcpy(held + a * (size_t)g + (size_t)offset, s->held + a * size, size * sizeof(double));
    for (a = 0; a < values; a++)
        memcpy(rvalue + a * (size_t)g + (size_t)offset, s->rvalue + a * size,
               size * sizeof(double));
    for (a = 0; a < (size_t)CH_N_TRACKED * L; a++)
        memcpy(samples + a * (size_t)g + (size_t)offset, s->samples + a * size,
               size * sizeof(double));
    if (stamp != NULL) memcpy(stamp, s->stamp, nt * sizeof(int64_t));
    if (via != NULL) memcpy(via, s->via, nt * sizeof(int64_t));
    if (accept != NULL) memcpy(accept, s->accept, nt * sizeof(int64_t));
}

/* The loss generator: state (high, low 64 bits), increment (high, low). */
void ch_rng_state(const BlockCore *core, uint64_t *out) {
    const pcg64 *rng = &core->rng;
    out[0] = rng->state.hi; out[1] = rng->state.lo; out[2] = rng->inc.hi; out[3] = rng->inc.lo;
}
