/* numpy's default generator in plain C: SeedSequence(seed) -> PCG64 -> random() doubles.
 *
 * The communication channel draws its loss numbers from numpy.random.default_rng(seed);
 * this is the same generator, so that the channel FMU loses the same packets as the
 * Python channel. Portable C99: the 128-bit LCG is kept as two 64-bit halves. */
#ifndef CHANNEL_PCG64_H
#define CHANNEL_PCG64_H

#include <stdint.h>

typedef struct {
    uint64_t hi, lo;
} ch_u128;

typedef struct {
    ch_u128 state;
    ch_u128 inc;
} ch_pcg64;

/* Seed as numpy.random.default_rng(seed) does (SeedSequence entropy = the seed's 32-bit
 * words, pool of 4 words, 4 64-bit state words: state = w0:w1, increment = w2:w3).
 * seed < 2**64. */
void ch_pcg64_seed(ch_pcg64 *rng, uint64_t seed);

/* The next 64 random bits (advance the LCG, then the XSL-RR output). */
uint64_t ch_pcg64_next64(ch_pcg64 *rng);

/* The next double in [0, 1): (next64 >> 11) * 2**-53, as numpy's Generator.random(). */
double ch_pcg64_next_double(ch_pcg64 *rng);

#endif
