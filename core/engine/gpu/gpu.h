/*
 * gpu.h -- the device engine: the time step of sim.c run on a GPU, behind
 * the same dust_sim API (private to core/).
 *
 * A dust_sim whose engine is not DUST_ENGINE_CPU keeps its CPU structure
 * (engine/layout.h) as a host mirror and a gpu_sim that holds the same
 * state on the device: particles, the half neighbour list with its contact
 * history, the per-slot outputs and the booked energies.  Steps run on the
 * device only; the mirror is refreshed (gpu_sim_download) when something on
 * the host reads the state -- an outcome check, a checkpoint, an energy
 * report -- and re-uploaded (gpu_sim_upload) when the host changed it.
 * Nothing is copied between host and device per step except one small
 * summary (the largest displacement since the last neighbour build and the
 * error flags) that decides whether the list is rebuilt.
 *
 * The step, pass by pass (engine.inc; every pass is one thread per particle
 * or per slot, so the same source runs on CUDA and, for the tests, on the
 * host):
 *   kick_drift    half kick, drift, displacement^2
 *   reduce_max    the largest displacement (exact: any order gives the same)
 *   [rebuild]     cell keys -> stable radix sort -> cell table (sorted
 *                 unique keys, binary search) -> per-particle neighbour
 *                 counts -> exclusive scan -> fill and sort each list by j ->
 *                 carry the history of every contact from its old slot
 *                 (binary search in the old list of i) -> reverse index by a
 *                 stable sort of (j, slot)
 *   contact_pass  steps 3-6 of docs/model.md §11 for each slot, compiled once
 *                 per combination of effects (an effect that is off has no
 *                 code in the kernel); per-slot forces, torques and booked
 *                 energies; integer counters by atomics (exact)
 *   book sums     the booked energies per block of SIM_BLOCK slots in slot
 *                 order, then the block sums in order: the CPU engine's
 *                 sums, bitwise; no floating-point atomics
 *   gather        each particle's slot forces in slot order (own slots, then
 *                 the reverse index) and the closing half kick
 *
 * Determinism: every floating-point sum has a fixed order that depends on
 * neither the launch configuration nor the scheduling, so a scene gives
 * bitwise the same result run after run on one device.  The gather and the
 * per-slot arithmetic are those of the CPU engine; on the host backend
 * (compiled by the same C compiler as sim.c) the trajectory is therefore
 * bitwise the CPU engine's, which the tests check.  On a CUDA device the
 * double-precision sin() of the Rodrigues rotation, used only beyond the
 * range of its series (|omega dt| >= 0.1 rad, vec3.h), may differ from the
 * C library's in the last bit (the build disables FMA contraction, and IEEE
 * division and square root are exact on both); until measured on a GPU,
 * trajectories are compared to a tolerance and outcomes statistically
 * (docs/gpu.md).
 *
 * Backends: GPU_BACKEND_HOST (engine_host.c, always built: the device
 * algorithms executed one "thread" after the other on the CPU -- a
 * reference for the device code and the CI check of its algorithms) and
 * GPU_BACKEND_CUDA (engine_cuda.cu, built when DUST_CUDA finds nvcc).
 */
#ifndef DUST_GPU_H
#define DUST_GPU_H
#include "dust.h"

struct dust_sim;

typedef enum gpu_backend { GPU_BACKEND_HOST = 0, GPU_BACKEND_CUDA = 1 } gpu_backend;

typedef struct gpu_sim gpu_sim;

/* Whether a backend can run here: 1 yes; 0 no, with the reason in err
 * ("built without CUDA", "no CUDA device visible: ..."). */
int gpu_backend_available(gpu_backend b, char *err, size_t errlen);

/* A short description of the device that runs the backend ("NVIDIA H100
 * 80GB HBM3, sm_90, 132 SMs"), or "host". */
const char *gpu_backend_device(gpu_backend b);

/* The device's measured peaks for a roofline: memory bandwidth (bytes/s)
 * and FP64 rate (flop/s).  -1 (and NaN) for the host backend or without a
 * device. */
int gpu_backend_peaks(gpu_backend b, double *bytes_per_s, double *flops_per_s);

/* Creates the device copy of the CPU simulation s (configuration, particles,
 * the neighbour list with its history, the bookkeeping).  s stays the host
 * mirror. */
dust_status gpu_sim_new(gpu_sim **out, gpu_backend b, const struct dust_sim *s, char *err, size_t errlen);
void gpu_sim_destroy(gpu_sim **g);

/* Replaces the device state with the host mirror's (after the host changed
 * velocities or spins, or imported a state). */
dust_status gpu_sim_upload(gpu_sim *g, const struct dust_sim *s, char *err, size_t errlen);

/* Advances nsteps steps on the device.  Errors as dust_sim_step; the step
 * count and time of the device state are those of the last good step. */
dust_status gpu_sim_step(gpu_sim *g, int64_t nsteps, char *err, size_t errlen);

/* Copies the device state into the host mirror s (reallocating its slot
 * arrays when the list changed size). */
dust_status gpu_sim_download(const gpu_sim *g, struct dust_sim *s, char *err, size_t errlen);

/* Steps taken so far by the device state. */
int64_t gpu_sim_steps(const gpu_sim *g);

/* The event counters of the device state as of its last step, from the
 * summary read back at every step (no transfer). */
void gpu_sim_counters(const gpu_sim *g, dust_counters *c);

/* The booked energies of the device state as of its last step (formed,
 * broken, inelastic, damping; the other terms 0), from the same summary. */
void gpu_sim_booked(const gpu_sim *g, dust_energy *e);

#endif
