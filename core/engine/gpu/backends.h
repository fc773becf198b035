/*
 * backends.h -- the functions each backend of the device engine exports
 * (private to core/engine/gpu/; gpu.c dispatches to them, gpu.h explains them).
 *
 * Both backends are compiled from engine.inc: gpu_host_* by the C compiler
 * (engine_host.c), gpu_cuda_* by nvcc (engine_cuda.cu, only when the build
 * has CUDA).  Each has its own engine object type, so the two can never be
 * mixed up.
 */
#ifndef DUST_GPU_BACKENDS_H
#define DUST_GPU_BACKENDS_H
#include <stddef.h>
#include <stdint.h>

#include "dust.h"

#ifdef __cplusplus
extern "C" {
#endif

struct dust_sim;

#define GPU_BACKEND_DECLARE(P)                                                                                   \
    struct P##_impl;                                                                                             \
    dust_status P##_sim_new(struct P##_impl **out, const struct dust_sim *s, char *err, size_t errlen);          \
    dust_status P##_sim_upload(struct P##_impl *g, const struct dust_sim *s, char *err, size_t errlen);          \
    dust_status P##_sim_step(struct P##_impl *g, int64_t nsteps, char *err, size_t errlen);                      \
    dust_status P##_sim_download(struct P##_impl *g, struct dust_sim *s, char *err, size_t errlen);              \
    int64_t P##_sim_steps(const struct P##_impl *g);                                                             \
    void P##_sim_counters(const struct P##_impl *g, dust_counters *c);                                            \
    void P##_sim_booked(const struct P##_impl *g, dust_energy *e);                                               \
    void P##_sim_destroy(struct P##_impl **g);                                                                   \
    int P##_available(char *err, size_t errlen);                                                                 \
    const char *P##_device(void);

GPU_BACKEND_DECLARE(gpu_host)
GPU_BACKEND_DECLARE(gpu_cuda)

/* Measured device memory bandwidth (bytes/s, a device-to-device copy: read
 * plus write) and FP64 rate (flop/s, independent FMA chains); 0 or -1. */
int gpu_cuda_peaks(double *bytes_per_s, double *flops_per_s);

#ifdef __cplusplus
}
#endif
#endif
