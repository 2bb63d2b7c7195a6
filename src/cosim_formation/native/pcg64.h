/* numpy's default generator in plain C: SeedSequence(entropy) -> PCG64 -> random() doubles.
 *
 * The channel draws its loss numbers from numpy.random.default_rng(seed), the measurement
 * noise its normal numbers from the uniform doubles of default_rng([seed words, ...]);
 * this is the same generator, so that their C cores draw the numbers of the Python blocks.
 * Portable C99: the 128-bit LCG is kept as two 64-bit halves. */
#ifndef COSIM_PCG64_H
#define COSIM_PCG64_H

#include <stdint.h>

typedef struct {
    uint64_t hi, lo;
} pcg64_u128;

typedef struct {
    pcg64_u128 state;
    pcg64_u128 inc;
} pcg64;

/* Seed as numpy.random.SeedSequence(entropy) and PCG64 do (a pool of 4 32-bit words,
 * 4 64-bit state words: state = w0:w1, increment = w2:w3), for 1 to 4 entropy words
 * (numpy pads a shorter entropy with zero words, which this does too). */
void pcg64_seed_words(pcg64 *rng, const uint32_t *entropy, int n);

/* Seed as numpy.random.default_rng(seed) does, seed < 2**64 (its 32-bit words). */
void pcg64_seed(pcg64 *rng, uint64_t seed);

/* A 64-bit seed from the three parts an FMU's Integer (int32) parameters carry:
 * top * 2**62 + high * 2**31 + low (cosim_formation.native.core.seed_parts). */
uint64_t pcg64_join_seed(int top, int high, int low);

/* The next 64 random bits (advance the LCG, then the XSL-RR output). */
uint64_t pcg64_next64(pcg64 *rng);

/* The next double in [0, 1): (next64 >> 11) * 2**-53, as numpy's Generator.random(). */
double pcg64_next_double(pcg64 *rng);

#endif
