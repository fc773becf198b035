/*
 * engine_host.c -- the host backend of the device engine: engine.inc with
 * every kernel run as a loop over its thread indices, in order, on the CPU.
 *
 * It exists so that the device algorithms (the neighbour build with sorts,
 * scans and binary searches, the history carried across rebuilds, the
 * per-slot bookings and their chunked reductions, the fixed-order gather)
 * are built and tested everywhere, also where no GPU is: compiled by the C
 * compiler with the flags of the CPU engine, it must reproduce the CPU
 * engine's trajectory bit for bit (tests/gpu).  It is not a fast engine.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define GPU_SYM(name) gpu_host_##name
#define GPU_DEVFN static inline
#define GPU_KERNEL(name) static void name(int64_t tid, const gdev *d)
#define GPU_LAUNCH(g, name, count)                                                                               \
    do {                                                                                                         \
        int64_t n_ = (count);                                                                                    \
        for (int64_t t_ = 0; t_ < n_; t_++)                                                                      \
            name(t_, &(g)->d);                                                                                   \
    } while (0)
#define GPU_ATOMIC_ADD(p, v) (*(p) += (v))
#define GPU_ATOMIC_MIN(p, v)                                                                                     \
    do {                                                                                                         \
        long long v_ = (v);                                                                                      \
        if (v_ < *(p))                                                                                           \
            *(p) = v_;                                                                                           \
    } while (0)

#include "engine/gpu/engine.inc"

static int dev_alloc(void **p, size_t bytes)
{
    *p = calloc(1, bytes ? bytes : 1);
    return *p ? 0 : -1;
}
static void dev_free(void *p) { free(p); }
static int dev_h2d(void *dst, const void *src, size_t bytes)
{
    memcpy(dst, src, bytes);
    return 0;
}
static int dev_d2h(void *dst, const void *src, size_t bytes)
{
    memcpy(dst, src, bytes);
    return 0;
}
static int dev_sync(gpu_sim *g)
{
    (void)g;
    return 0;
}
static const char *dev_error(void) { return "host backend"; }

/* Stable LSD radix sort of (key, value) pairs on the low `bits` bits of the
 * keys, 16 bits per pass (the contract of cub::DeviceRadixSort::SortPairs). */
static int dev_sort_pairs(gpu_sim *g, const uint64_t *kin, uint64_t *kout, const int32_t *vin, int32_t *vout,
                          int64_t n, int bits)
{
    (void)g;
    uint64_t *ka = (uint64_t *)malloc(((size_t)n + 1) * sizeof *ka), *kb = (uint64_t *)malloc(((size_t)n + 1) * sizeof *kb);
    int32_t *va = (int32_t *)malloc(((size_t)n + 1) * sizeof *va), *vb = (int32_t *)malloc(((size_t)n + 1) * sizeof *vb);
    size_t *count = (size_t *)malloc(65536 * sizeof *count);
    if (!ka || !kb || !va || !vb || !count) {
        free(ka);
        free(kb);
        free(va);
        free(vb);
        free(count);
        return -1;
    }
    memcpy(ka, kin, (size_t)n * sizeof *ka);
    memcpy(va, vin, (size_t)n * sizeof *va);
    for (int shift = 0; shift < bits; shift += 16) {
        memset(count, 0, 65536 * sizeof *count);
        for (int64_t i = 0; i < n; i++)
            count[(ka[i] >> shift) & 0xFFFF]++;
        size_t sum = 0;
        for (size_t b = 0; b < 65536; b++) {
            size_t c = count[b];
            count[b] = sum;
            sum += c;
        }
        for (int64_t i = 0; i < n; i++) {
            size_t p = count[(ka[i] >> shift) & 0xFFFF]++;
            kb[p] = ka[i];
            vb[p] = va[i];
        }
        uint64_t *kt = ka;
        ka = kb;
        kb = kt;
        int32_t *vt = va;
        va = vb;
        vb = vt;
    }
    memcpy(kout, ka, (size_t)n * sizeof *ka);
    memcpy(vout, va, (size_t)n * sizeof *va);
    free(ka);
    free(kb);
    free(va);
    free(vb);
    free(count);
    return 0;
}

/* Exclusive prefix sum of n int32 values. */
static int dev_scan(gpu_sim *g, const int32_t *in, int32_t *out, int64_t n)
{
    (void)g;
    int32_t s = 0;
    for (int64_t i = 0; i < n; i++) {
        int32_t v = in[i];
        out[i] = s;
        s += v;
    }
    return 0;
}

int gpu_host_available(char *err, size_t errlen)
{
    (void)err;
    (void)errlen;
    return 1;
}

const char *gpu_host_device(void) { return "host (device algorithms run serially on the CPU)"; }
