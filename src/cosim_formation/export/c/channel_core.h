/* The communication channel as plain C: the model core of the channel FMU.
 *
 * Reproduces cosim_formation.blocks.channel.Channel step for step and bit for bit:
 * delays in whole base steps, down windows, seeded loss (numpy's PCG64, channel_pcg64.h),
 * send rates, the relay policies "newest", "shortest" and "none", and the age of every
 * held sample. The topology (nodes, streams, links, taps) and the layout of the variables
 * come from the generated channel_config.h; every other value is a parameter held in
 * real[] / integer[] (indexed by value reference) and read when the run starts. */
#ifndef CHANNEL_CORE_H
#define CHANNEL_CORE_H

#include <stdint.h>

typedef struct ChannelCore ChannelCore;

/* A new core with every variable at its start value; NULL when out of memory. */
ChannelCore *ch_new(void);
void ch_free(ChannelCore *core);

/* The variables, indexed by value reference. */
double *ch_real(ChannelCore *core);
int *ch_integer(ChannelCore *core);
int ch_n_real(void);
int ch_n_integer(void);

/* Read the parameters and start a run at t0 (s): every node holds the initial values
 * stamped t0, nothing is in flight, the generator is seeded, the outputs are written.
 * Returns NULL, or a message naming the bad parameter. */
const char *ch_start(ChannelCore *core, double t0);

/* Give the core the storage of stream j's ring before ch_start: ok (length, n_links)
 * bytes and rstamp (length, n_links, n_tracked) int64, kept by the caller and used in
 * place (NULL: the core allocates its own). ch_start refuses a length other than the
 * ring's (largest delay + 1) or a stream that shares another's ring. */
void ch_use_ring(ChannelCore *core, int j, unsigned char *ok, int64_t *rstamp, int length);

/* Advance from the communication point t (s) by step (s), a whole number of base steps:
 * each base step sends from the current inputs and delivers what arrives at its end.
 * The outputs are then those at t + step. Returns NULL, or a message. */
const char *ch_advance(ChannelCore *core, double t, double step);

/* Whether ch_start has run. */
int ch_started(const ChannelCore *core);

/* The counters of the Python channel (blocks/channel/exact.py), which a master that runs
 * the core in place of that channel keeps (the FMU counts nothing): per link and stream
 * (counts[(link * n_streams + stream) * CH_N_COUNTERS + counter]) sent, delivered, lost,
 * down, relayed; per tap and stream (relayed[tap * n_streams + stream]) the steps whose
 * held sample came through a relay. */
enum { CH_N_COUNTERS = 5, CH_SENT = 0, CH_DELIVERED = 1, CH_LOST = 2, CH_DOWN = 3,
       CH_RELAYED = 4 };
typedef struct {
    int64_t *counts;
    int64_t *relayed;
} ChCounters;

#endif
