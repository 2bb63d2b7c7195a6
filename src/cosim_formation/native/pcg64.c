/* numpy's SeedSequence + PCG64 + random(); see pcg64.h. */
#include "pcg64.h"

/* SeedSequence constants (numpy/random/bit_generator.pyx) */
#define INIT_A 0x43b0d7e5u
#define MULT_A 0x931e8875u
#define INIT_B 0x8b51f9ddu
#define MULT_B 0x58f38dedu
#define MIX_MULT_L 0xca01f9ddu
#define MIX_MULT_R 0x4973f715u
#define XSHIFT 16
#define POOL 4

/* PCG's default 128-bit multiplier */
static const pcg64_u128 MULTIPLIER = {2549297995355413924ULL, 4865540595714422341ULL};

/* numpy's hashmix (mult MULT_A) and the same hash of generate_state (MULT_B) */
static uint32_t hashmix(uint32_t value, uint32_t *hash_const, uint32_t mult) {
    value ^= *hash_const;
    *hash_const *= mult;
    value *= *hash_const;
    value ^= value >> XSHIFT;
    return value;
}

static uint32_t mix(uint32_t x, uint32_t y) {
    uint32_t result = MIX_MULT_L * x - MIX_MULT_R * y;
    result ^= result >> XSHIFT;
    return result;
}

static pcg64_u128 add128(pcg64_u128 a, pcg64_u128 b) {
    pcg64_u128 r;
    r.lo = a.lo + b.lo;
    r.hi = a.hi + b.hi + (r.lo < a.lo ? 1u : 0u);
    return r;
}

static uint64_t mulhi64(uint64_t a, uint64_t b) {
    uint64_t a_lo = a & 0xffffffffu, a_hi = a >> 32, b_lo = b & 0xffffffffu, b_hi = b >> 32;
    uint64_t p0 = a_lo * b_lo, p1 = a_lo * b_hi, p2 = a_hi * b_lo, p3 = a_hi * b_hi;
    uint64_t mid = (p0 >> 32) + (p1 & 0xffffffffu) + (p2 & 0xffffffffu);
    return p3 + (p1 >> 32) + (p2 >> 32) + (mid >> 32);
}

static pcg64_u128 mul128(pcg64_u128 a, pcg64_u128 b) {
    pcg64_u128 r;
    r.lo = a.lo * b.lo;
    r.hi = mulhi64(a.lo, b.lo) + a.hi * b.lo + a.lo * b.hi;
    return r;
}

static void step(pcg64 *rng) {
    rng->state = add128(mul128(rng->state, MULTIPLIER), rng->inc);
}

void pcg64_seed_words(pcg64 *rng, const uint32_t *entropy, int n) {
    uint32_t pool[POOL], words[2 * POOL];
    uint32_t hash_const = INIT_A;
    int i, src, dst;
    pcg64_u128 initstate, initseq;
    /* a missing entropy word hashes as a zero word, as numpy runs the hash over the pool */
    for (i = 0; i < POOL; i++)
        pool[i] = hashmix(i < n ? entropy[i] : 0u, &hash_const, MULT_A);
    for (src = 0; src < POOL; src++)
        for (dst = 0; dst < POOL; dst++)
            if (src != dst)
                pool[dst] = mix(pool[dst], hashmix(pool[src], &hash_const, MULT_A));
    hash_const = INIT_B;
    for (i = 0; i < 2 * POOL; i++) words[i] = hashmix(pool[i % POOL], &hash_const, MULT_B);
    /* generate_state(4, uint64): little-endian pairs of 32-bit words */
    initstate.hi = (uint64_t)words[0] | ((uint64_t)words[1] << 32);
    initstate.lo = (uint64_t)words[2] | ((uint64_t)words[3] << 32);
    initseq.hi = (uint64_t)words[4] | ((uint64_t)words[5] << 32);
    initseq.lo = (uint64_t)words[6] | ((uint64_t)words[7] << 32);
    rng->state.hi = 0;
    rng->state.lo = 0;
    rng->inc.hi = (initseq.hi << 1) | (initseq.lo >> 63);
    rng->inc.lo = (initseq.lo << 1) | 1u;
    step(rng);
    rng->state = add128(rng->state, initstate);
    step(rng);
}

void pcg64_seed(pcg64 *rng, uint64_t seed) {
    uint32_t entropy[2];
    entropy[0] = (uint32_t)(seed & 0xffffffffu);
    entropy[1] = (uint32_t)(seed >> 32);
    pcg64_seed_words(rng, entropy, 2);
}

uint64_t pcg64_join_seed(int top, int high, int low) {
    return ((uint64_t)(unsigned)top << 62) + ((uint64_t)(unsigned)high << 31)
           + (uint64_t)(unsigned)low;
}

uint64_t pcg64_next64(pcg64 *rng) {
    uint64_t x;
    unsigned rot;
    step(rng);
    x = rng->state.hi ^ rng->state.lo;
    rot = (unsigned)(rng->state.hi >> 58);
    return (x >> rot) | (x << ((64u - rot) & 63u));
}

double pcg64_next_double(pcg64 *rng) {
    return (double)(pcg64_next64(rng) >> 11) * (1.0 / 9007199254740992.0);
}
