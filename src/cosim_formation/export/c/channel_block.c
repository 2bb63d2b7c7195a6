/* The channel's model core (channel_core.h) as a discrete block (block_core.h), for the
 * FMI 2.0 and 3.0 interfaces of block_fmi2.c and block_fmi3.c. No direct feedthrough:
 * the outputs change only when the channel advances (every delay is >= 1 base step). */
#include <stddef.h>

#include "block_core.h"
#include "channel_config.h"
#include "channel_core.h"

#if BLOCK_N_REAL != CH_N_REAL || BLOCK_N_INTEGER != CH_N_INTEGER || \
    BLOCK_VR_INPUT != CH_VR_INPUT || BLOCK_VR_OUTPUT != CH_VR_OUTPUT || BLOCK_FEEDTHROUGH
#error "block_config.h does not have the channel's layout"
#endif

BlockCore *block_new(void) { return (BlockCore *)ch_new(); }
void block_free(BlockCore *core) { ch_free((ChannelCore *)core); }
double *block_reals(BlockCore *core) { return ch_real((ChannelCore *)core); }
int *block_integers(BlockCore *core) { return ch_integer((ChannelCore *)core); }

const char *block_start(BlockCore *core, double t0) {
    return ch_start((ChannelCore *)core, t0);
}

const char *block_evaluate(BlockCore *core) {
    (void)core;
    return NULL;
}

const char *block_advance(BlockCore *core, double t, double step) {
    return ch_advance((ChannelCore *)core, t, step);
}
