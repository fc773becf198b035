/*
 * rng.c -- deterministic random numbers for the set-up builders (docs/model.md
 * §14.3, §14.5, §15: extraction order and orientation of each aggregate).
 *
 * Generator: xoshiro256** (Blackman & Vigna 2018, "Scrambled linear
 * pseudorandom number generators", ACM TOMS 47, 2021), period 2^256 - 1:
 *
 *     result = rotl(s1 * 5, 7) * 9
 *     t = s1 << 17;  s2 ^= s0;  s3 ^= s1;  s1 ^= s2;  s0 ^= s3;  s2 ^= t;
 *     s3 = rotl(s3, 45)
 *
 * Seeding: the 256-bit state is filled from splitmix64 (Steele, Lea & Flood
 * 2014), the seeding recommended by the xoshiro authors.  The splitmix64
 * state starts at `seed`; one output is drawn, the scrambled stream id is
 * added to it, and four further outputs fill s[0..3].  Distinct (seed,
 * stream) pairs therefore give unrelated states, so aggregates A (stream 0)
 * and B (stream 1) of one run seed are independent (§14.5).
 *
 * Derived draws:
 *   dust_rng_uniform: the top 53 bits scaled by 2^-53, uniform on [0, 1) on
 *                     the grid k 2^-53.
 *   dust_rng_below:   uniform integer in [0, n) without modulo bias: draws
 *                     below 2^64 mod n are rejected (at most one draw in two
 *                     is rejected, on average far fewer), the rest reduced
 *                     mod n (OpenBSD arc4random_uniform).  n = 0 gives 0.
 *
 * Pure integer arithmetic: the sequences are identical on every platform.
 */
#include "dust.h"

#define RNG_GOLDEN 0x9E3779B97F4A7C15ULL

static uint64_t rng_rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

/* splitmix64 finaliser (a bijection of 64-bit words). */
static uint64_t rng_mix64(uint64_t z)
{
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

static uint64_t rng_splitmix_next(uint64_t *state)
{
    *state += RNG_GOLDEN;
    return rng_mix64(*state);
}

void dust_rng_seed(dust_rng *r, uint64_t seed, uint64_t stream)
{
    uint64_t sm = seed;
    sm = rng_splitmix_next(&sm) + rng_mix64(stream ^ 0xD1B54A32D192ED03ULL);
    for (int k = 0; k < 4; k++)
        r->s[k] = rng_splitmix_next(&sm);
    /* The all-zero state is the one fixed point of xoshiro; splitmix64 cannot
     * produce four zero outputs in a row, but guard the invariant anyway. */
    if ((r->s[0] | r->s[1] | r->s[2] | r->s[3]) == 0)
        r->s[0] = RNG_GOLDEN;
}

uint64_t dust_rng_next(dust_rng *r)
{
    uint64_t *s = r->s;
    const uint64_t result = rng_rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rng_rotl(s[3], 45);
    return result;
}

double dust_rng_uniform(dust_rng *r)
{
    return (double)(dust_rng_next(r) >> 11) * 0x1.0p-53;
}

uint64_t dust_rng_below(dust_rng *r, uint64_t n)
{
    if (n <= 1)
        return 0;
    /* 2^64 mod n, computed in 64-bit arithmetic as (2^64 - n) mod n. */
    const uint64_t threshold = (0 - n) % n;
    for (;;) {
        uint64_t x = dust_rng_next(r);
        if (x >= threshold)
            return x % n;
    }
}
