/*
 * mem.h -- memory for the engine's large arrays (particles, slots).
 *
 * An array of ENGINE_HUGE_MIN bytes or more is placed on 2 MiB-aligned
 * memory and the kernel is asked to back it with transparent huge pages
 * (Linux madvise(MADV_HUGEPAGE); elsewhere, or when the kernel declines, the
 * advice is without effect and the array is ordinary memory).  The contact
 * pass streams about twenty per-slot arrays and reads the particles of each
 * slot's pair; at R_agg/r1 = 70 that is about 200 MB, far beyond the reach
 * of the TLB with 4 KiB pages, and huge pages cut its misses
 * (docs/performance.md, "Huge pages").  The environment variable
 * DUST_HUGEPAGES=0 withholds the advice (the arrays stay 2 MiB-aligned), for
 * comparing the two.  Placement changes no value: every result is the same
 * bits either way.  Release with free().
 */
#ifndef DUST_ENGINE_MEM_H
#define DUST_ENGINE_MEM_H
#include <stddef.h>

/* Arrays below this size stay on the ordinary heap. */
#define ENGINE_HUGE_MIN ((size_t)4 << 20)

/* bytes of memory (zeroed when zero != 0; 0 bytes: a pointer free() takes),
 * or NULL when out of memory. */
void *engine_alloc(size_t bytes, int zero);

/* n elements of size bytes each, zeroed; NULL on overflow or out of memory. */
void *engine_calloc(size_t n, size_t size);

/* n elements of size bytes each, not initialised; NULL on overflow. */
void *engine_malloc(size_t n, size_t size);

#endif
