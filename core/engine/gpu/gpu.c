/*
 * gpu.c -- dispatch of the device engine to its backends (gpu.h).
 *
 * The CUDA backend exists only in builds with DUST_HAVE_CUDA (CMake option
 * DUST_CUDA); without it, asking for it is refused with that reason.
 */
#include "engine/gpu/gpu.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "engine/gpu/backends.h"

struct gpu_sim {
    gpu_backend backend;
    struct gpu_host_impl *host;
    struct gpu_cuda_impl *cuda;
};

#define SET_ERR(...)                                                                                             \
    do {                                                                                                         \
        if (err && errlen)                                                                                       \
            snprintf(err, errlen, __VA_ARGS__);                                                                  \
    } while (0)

int gpu_backend_available(gpu_backend b, char *err, size_t errlen)
{
    if (b == GPU_BACKEND_HOST)
        return gpu_host_available(err, errlen);
#ifdef DUST_HAVE_CUDA
    if (b == GPU_BACKEND_CUDA)
        return gpu_cuda_available(err, errlen);
#else
    if (b == GPU_BACKEND_CUDA) {
        SET_ERR("this build of dustdem has no CUDA engine (configure with -DDUST_CUDA=ON where nvcc is installed)");
        return 0;
    }
#endif
    SET_ERR("unknown device backend %d", (int)b);
    return 0;
}

const char *gpu_backend_device(gpu_backend b)
{
    if (b == GPU_BACKEND_HOST)
        return gpu_host_device();
#ifdef DUST_HAVE_CUDA
    if (b == GPU_BACKEND_CUDA)
        return gpu_cuda_device();
#endif
    return "none";
}

int gpu_backend_peaks(gpu_backend b, double *bytes_per_s, double *flops_per_s)
{
    *bytes_per_s = *flops_per_s = NAN;
#ifdef DUST_HAVE_CUDA
    if (b == GPU_BACKEND_CUDA && gpu_cuda_available(NULL, 0))
        return gpu_cuda_peaks(bytes_per_s, flops_per_s);
#endif
    (void)b;
    return -1;
}

dust_status gpu_sim_new(gpu_sim **out, gpu_backend b, const struct dust_sim *s, char *err, size_t errlen)
{
    *out = NULL;
    if (!gpu_backend_available(b, err, errlen))
        return DUST_EUNSUPPORTED;
    gpu_sim *g = calloc(1, sizeof *g);
    if (!g)
        return DUST_ENOMEM;
    g->backend = b;
    dust_status st = DUST_EINTERNAL;
    if (b == GPU_BACKEND_HOST)
        st = gpu_host_sim_new(&g->host, s, err, errlen);
#ifdef DUST_HAVE_CUDA
    else if (b == GPU_BACKEND_CUDA)
        st = gpu_cuda_sim_new(&g->cuda, s, err, errlen);
#endif
    if (st) {
        free(g);
        return st;
    }
    *out = g;
    return DUST_OK;
}

void gpu_sim_destroy(gpu_sim **gp)
{
    if (!gp || !*gp)
        return;
    gpu_sim *g = *gp;
    if (g->host)
        gpu_host_sim_destroy(&g->host);
#ifdef DUST_HAVE_CUDA
    if (g->cuda)
        gpu_cuda_sim_destroy(&g->cuda);
#endif
    free(g);
    *gp = NULL;
}

dust_status gpu_sim_upload(gpu_sim *g, const struct dust_sim *s, char *err, size_t errlen)
{
#ifdef DUST_HAVE_CUDA
    if (g->cuda)
        return gpu_cuda_sim_upload(g->cuda, s, err, errlen);
#endif
    return gpu_host_sim_upload(g->host, s, err, errlen);
}

dust_status gpu_sim_step(gpu_sim *g, int64_t nsteps, char *err, size_t errlen)
{
#ifdef DUST_HAVE_CUDA
    if (g->cuda)
        return gpu_cuda_sim_step(g->cuda, nsteps, err, errlen);
#endif
    return gpu_host_sim_step(g->host, nsteps, err, errlen);
}

dust_status gpu_sim_download(const gpu_sim *g, struct dust_sim *s, char *err, size_t errlen)
{
#ifdef DUST_HAVE_CUDA
    if (g->cuda)
        return gpu_cuda_sim_download(g->cuda, s, err, errlen);
#endif
    return gpu_host_sim_download(g->host, s, err, errlen);
}

int64_t gpu_sim_steps(const gpu_sim *g)
{
#ifdef DUST_HAVE_CUDA
    if (g->cuda)
        return gpu_cuda_sim_steps(g->cuda);
#endif
    return gpu_host_sim_steps(g->host);
}

void gpu_sim_counters(const gpu_sim *g, dust_counters *c)
{
#ifdef DUST_HAVE_CUDA
    if (g->cuda) {
        gpu_cuda_sim_counters(g->cuda, c);
        return;
    }
#endif
    gpu_host_sim_counters(g->host, c);
}

void gpu_sim_booked(const gpu_sim *g, dust_energy *e)
{
#ifdef DUST_HAVE_CUDA
    if (g->cuda) {
        gpu_cuda_sim_booked(g->cuda, e);
        return;
    }
#endif
    gpu_host_sim_booked(g->host, e);
}
