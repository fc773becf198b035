/*
 * hostdev.h -- DUST_HD marks a pure kernel function (vec3.h, the effect headers) as
 * callable from both the host and a CUDA device.  It is empty in every C
 * build; nvcc (the CUDA engine, core/engine/gpu/) sees __host__ __device__, so the
 * device runs the very same equations as the CPU engine.
 *
 * Room core/ (LAYERS): the bottom of core/, it includes nothing of the
 * project; every room of core/ may use it.
 */
#ifndef DUST_HD_H
#define DUST_HD_H
#if defined(__CUDACC__)
#define DUST_HD __host__ __device__
#else
#define DUST_HD
#endif
#endif
