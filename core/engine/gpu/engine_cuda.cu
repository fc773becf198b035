/*
 * engine_cuda.cu -- the CUDA backend of the device engine: engine.inc with
 * every kernel a __global__ function of one thread per particle or slot
 * (256 per block), sorts and scans from CUB (stable LSD radix sort,
 * integer prefix sums: both exact and deterministic), plain cudaMalloc
 * memory, the default stream.
 *
 * Built only when CMake finds nvcc (DUST_CUDA=AUTO/ON), for the
 * architectures in CMAKE_CUDA_ARCHITECTURES (default 90, the H100).  Double
 * precision throughout; compiled with -fmad=false so that a*b + c is
 * rounded twice as on the CPU (sim.c is built with -ffp-contract=off).
 */
#include <cuda_runtime.h>

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GPU_THREADS 256

#define GPU_SYM(name) gpu_cuda_##name
#define GPU_DEVFN static __device__ __forceinline__
#define GPU_KERNEL(name)                                                                                         \
    static __device__ __forceinline__ void name##_body(int64_t tid, const gdev *d);                              \
    static __global__ void name(int64_t count_, gdev dv_)                                                        \
    {                                                                                                            \
        int64_t t_ = (int64_t)blockIdx.x * blockDim.x + threadIdx.x;                                             \
        if (t_ < count_)                                                                                         \
            name##_body(t_, &dv_);                                                                               \
    }                                                                                                            \
    static __device__ __forceinline__ void name##_body(int64_t tid, const gdev *d)
#define GPU_LAUNCH(g, name, count)                                                                               \
    do {                                                                                                         \
        int64_t n_ = (count);                                                                                    \
        if (n_ > 0)                                                                                              \
            name<<<(unsigned)((n_ + GPU_THREADS - 1) / GPU_THREADS), GPU_THREADS>>>(n_, (g)->d);                 \
    } while (0)
#define GPU_ATOMIC_ADD(p, v) atomicAdd((unsigned long long *)(p), (unsigned long long)(v))
#define GPU_ATOMIC_MIN(p, v) atomicMin((long long *)(p), (long long)(v))

#include "engine/gpu/engine.inc"

static cudaError_t last_error = cudaSuccess;

static int dev_ok(cudaError_t e)
{
    if (e != cudaSuccess) {
        last_error = e;
        return -1;
    }
    return 0;
}

static int dev_alloc(void **p, size_t bytes)
{
    *p = NULL;
    if (dev_ok(cudaMalloc(p, bytes ? bytes : 1)))
        return -1;
    return dev_ok(cudaMemset(*p, 0, bytes ? bytes : 1));
}
static void dev_free(void *p)
{
    if (p)
        cudaFree(p);
}
static int dev_h2d(void *dst, const void *src, size_t bytes)
{
    return dev_ok(cudaMemcpy(dst, src, bytes, cudaMemcpyHostToDevice));
}
static int dev_d2h(void *dst, const void *src, size_t bytes)
{
    return dev_ok(cudaMemcpy(dst, src, bytes, cudaMemcpyDeviceToHost));
}
static int dev_sync(gpu_sim *g)
{
    (void)g;
    if (dev_ok(cudaGetLastError()))
        return -1;
    return dev_ok(cudaDeviceSynchronize());
}
static const char *dev_error(void) { return cudaGetErrorString(last_error); }

/* Grows the CUB temporary storage to at least bytes. */
static int sort_tmp(gpu_sim *g, size_t bytes)
{
    if (bytes <= g->sort_tmp_bytes)
        return 0;
    dev_free(g->sort_tmp);
    g->sort_tmp = NULL;
    g->sort_tmp_bytes = 0;
    if (dev_ok(cudaMalloc(&g->sort_tmp, bytes)))
        return -1;
    g->sort_tmp_bytes = bytes;
    return 0;
}

static int dev_sort_pairs(gpu_sim *g, const uint64_t *kin, uint64_t *kout, const int32_t *vin, int32_t *vout,
                          int64_t n, int bits)
{
    size_t bytes = 0;
    if (n <= 0)
        return 0;
    if (dev_ok(cub::DeviceRadixSort::SortPairs(NULL, bytes, kin, kout, vin, vout, (int)n, 0, bits)))
        return -1;
    if (sort_tmp(g, bytes))
        return -1;
    bytes = g->sort_tmp_bytes;
    return dev_ok(cub::DeviceRadixSort::SortPairs(g->sort_tmp, bytes, kin, kout, vin, vout, (int)n, 0, bits));
}

static int dev_scan(gpu_sim *g, const int32_t *in, int32_t *out, int64_t n)
{
    size_t bytes = 0;
    if (n <= 0)
        return 0;
    if (dev_ok(cub::DeviceScan::ExclusiveSum(NULL, bytes, in, out, (int)n)))
        return -1;
    if (sort_tmp(g, bytes))
        return -1;
    bytes = g->sort_tmp_bytes;
    return dev_ok(cub::DeviceScan::ExclusiveSum(g->sort_tmp, bytes, in, out, (int)n));
}

static char device_text[640];

int gpu_cuda_available(char *err, size_t errlen)
{
    int count = 0;
    cudaError_t e = cudaGetDeviceCount(&count);
    if (e != cudaSuccess || count < 1) {
        if (err && errlen)
            snprintf(err, errlen, "no CUDA device visible (%s)",
                     e != cudaSuccess ? cudaGetErrorString(e) : "0 devices");
        return 0;
    }
    return 1;
}

const char *gpu_cuda_device(void)
{
    int dev = 0;
    cudaDeviceProp p;
    if (cudaGetDevice(&dev) != cudaSuccess || cudaGetDeviceProperties(&p, dev) != cudaSuccess)
        return "CUDA device (properties unavailable)";
    snprintf(device_text, sizeof device_text, "%s, sm_%d%d, %d SMs, %.1f GiB", p.name, p.major, p.minor,
             p.multiProcessorCount, (double)p.totalGlobalMem / (1024.0 * 1024.0 * 1024.0));
    return device_text;
}

/* ------------------------------------------------------------ peaks (roofline) */

/* 8 independent chains of explicit FMAs per thread: the FP64 peak. */
static __global__ void peak_fma(double *out, int iters, double a, double b)
{
    double x[8];
    for (int k = 0; k < 8; k++)
        x[k] = (double)(threadIdx.x + k);
    for (int i = 0; i < iters; i++)
        for (int k = 0; k < 8; k++)
            x[k] = __fma_rn(x[k], a, b);
    double s = 0.0;
    for (int k = 0; k < 8; k++)
        s += x[k];
    if (s == 12345.678) /* never: keeps the work alive */
        out[0] = s;
}

int gpu_cuda_peaks(double *bytes_per_s, double *flops_per_s)
{
    *bytes_per_s = *flops_per_s = NAN;
    size_t bytes = (size_t)1 << 30;
    void *a = NULL, *b = NULL;
    double *out = NULL;
    cudaEvent_t e0, e1;
    if (cudaMalloc(&a, bytes) != cudaSuccess || cudaMalloc(&b, bytes) != cudaSuccess ||
        cudaMalloc((void **)&out, sizeof(double)) != cudaSuccess) {
        cudaFree(a);
        cudaFree(b);
        cudaFree(out);
        return -1;
    }
    cudaEventCreate(&e0);
    cudaEventCreate(&e1);
    cudaMemset(a, 1, bytes);
    float best = 1e30f;
    for (int r = 0; r < 5; r++) {
        cudaEventRecord(e0);
        cudaMemcpy(b, a, bytes, cudaMemcpyDeviceToDevice);
        cudaEventRecord(e1);
        cudaEventSynchronize(e1);
        float ms = 0.0f;
        cudaEventElapsedTime(&ms, e0, e1);
        if (ms < best)
            best = ms;
    }
    *bytes_per_s = 2.0 * (double)bytes / (1e-3 * best); /* read + write */
    int dev = 0;
    cudaDeviceProp p;
    cudaGetDevice(&dev);
    cudaGetDeviceProperties(&p, dev);
    int blocks = p.multiProcessorCount * 8, threads = 256, iters = 4096;
    best = 1e30f;
    for (int r = 0; r < 3; r++) {
        cudaEventRecord(e0);
        peak_fma<<<blocks, threads>>>(out, iters, 0.999999, 1e-7);
        cudaEventRecord(e1);
        cudaEventSynchronize(e1);
        float ms = 0.0f;
        cudaEventElapsedTime(&ms, e0, e1);
        if (ms < best)
            best = ms;
    }
    *flops_per_s = 2.0 * 8.0 * (double)iters * (double)blocks * (double)threads / (1e-3 * best);
    cudaEventDestroy(e0);
    cudaEventDestroy(e1);
    cudaFree(a);
    cudaFree(b);
    cudaFree(out);
    return cudaGetLastError() == cudaSuccess ? 0 : -1;
}
