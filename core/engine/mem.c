/*
 * mem.c -- the engine's large arrays on huge pages (mem.h).
 */
#define _DEFAULT_SOURCE /* madvise, MADV_HUGEPAGE */
#include "engine/mem.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#define HUGE_PAGE ((size_t)2 << 20)

void *engine_alloc(size_t bytes, int zero)
{
    if (bytes < ENGINE_HUGE_MIN) /* 0 bytes: a unique pointer, as malloc(1) */
        return zero ? calloc(1, bytes ? bytes : 1) : malloc(bytes ? bytes : 1);
    if (bytes > SIZE_MAX - HUGE_PAGE)
        return NULL;
    size_t len = (bytes + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE;
    void *p = aligned_alloc(HUGE_PAGE, len);
    if (p == NULL)
        return NULL;
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    const char *want = getenv("DUST_HUGEPAGES"); /* "0": no advice (bench/hugepages.sh compares) */
    if (want == NULL || strcmp(want, "0") != 0)
        (void)madvise(p, len, MADV_HUGEPAGE); /* advice: refused, the memory is ordinary */
#endif
    if (zero)
        memset(p, 0, bytes);
    return p;
}

void *engine_calloc(size_t n, size_t size)
{
    if (size != 0 && n > SIZE_MAX / size)
        return NULL;
    return engine_alloc(n * size, 1);
}

void *engine_malloc(size_t n, size_t size)
{
    if (size != 0 && n > SIZE_MAX / size)
        return NULL;
    return engine_alloc(n * size, 0);
}
