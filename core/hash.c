/*
 * hash.c -- 64-bit FNV-1a (dust.h, dust_fnv1a): the identity hashes of a
 * state (engine/state.c), a particle set (aggregates/registry.c) and the
 * checkpoint's model and job identities (daemon/state/checkpoint.c).
 * Not cryptographic; it tells equal inputs from unequal ones.
 */
#include "dust.h"

uint64_t dust_fnv1a(uint64_t h, const void *data, size_t len)
{
    const unsigned char *p = data;
    for (size_t k = 0; k < len; k++) {
        h ^= p[k];
        h *= 0x100000001b3ull;
    }
    return h;
}
