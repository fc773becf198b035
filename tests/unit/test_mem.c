/*
 * test_mem.c -- the engine's large-array allocator (core/engine/mem.h):
 * small arrays from the heap, large ones 2 MiB-aligned, zeroed on request,
 * overflowing sizes refused, zero sizes a pointer free() takes.  Whether the
 * kernel grants huge pages is its own choice (the transparent_hugepage
 * setting) and is not asserted; that placement changes no bit is what every
 * state-hash test of the engine shows.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "engine/mem.h"
#include "testlib.h"

static int all_zero(const unsigned char *p, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (p[i])
            return 0;
    return 1;
}

TEST(small_and_large_arrays)
{
    size_t sizes[] = {1, 4096, ENGINE_HUGE_MIN - 8, ENGINE_HUGE_MIN, ENGINE_HUGE_MIN + 12345, (size_t)40 << 20};
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        size_t n = sizes[k];
        unsigned char *z = engine_alloc(n, 1);
        CHECK(z != NULL);
        if (!z)
            continue;
        CHECK(all_zero(z, n));
        if (n >= ENGINE_HUGE_MIN)
            CHECK((uintptr_t)z % ((size_t)2 << 20) == 0);
        memset(z, 0xab, n); /* the whole of it is writable */
        CHECK(z[n - 1] == 0xab);
        free(z);
        unsigned char *u = engine_alloc(n, 0);
        CHECK(u != NULL);
        if (u)
            u[n - 1] = 1;
        free(u);
    }
}

TEST(element_counts)
{
    double *d = engine_calloc((size_t)3 << 20, sizeof(double)); /* 24 MiB */
    CHECK(d != NULL);
    if (d) {
        CHECK(d[0] == 0.0 && d[((size_t)3 << 20) - 1] == 0.0);
        free(d);
    }
    CHECK(engine_calloc(SIZE_MAX / 4, 8) == NULL); /* n * size overflows */
    CHECK(engine_malloc(SIZE_MAX / 2, 4) == NULL);
    CHECK(engine_alloc(SIZE_MAX - 4096, 0) == NULL); /* no room to round up */
    void *e = engine_calloc(0, 8);                     /* a zero size: a pointer free() takes */
    CHECK(e != NULL);
    free(e);
}

int main(void)
{
    RUN(small_and_large_arrays);
    RUN(element_counts);
    return test_summary();
}
