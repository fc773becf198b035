/*
 * sim.h -- the engine's own entry points of sim.c beyond the public
 * dust_sim API (private to core/engine/: state.c and diagnostics.c use
 * them).  The layout they work on is layout.h.
 */
#ifndef DUST_ENGINE_SIM_H
#define DUST_ENGINE_SIM_H
#include "engine/layout.h"

/* The host mirror, brought up to date with the device state (a no-op for
 * the CPU engine).  Refreshing a cache is logically const. */
struct dust_sim *sim_host(const struct dust_sim *s);

/* Checks the configuration of sys and p, allocates the simulation and copies
 * the particle state (positions, velocities, spins, materials) of sys.  No
 * neighbour list or contact yet.  Shared by dust_sim_new and dust_sim_import. */
dust_status sim_create(struct dust_sim **out, const dust_system *sys, const dust_sim_params *p, char *err,
                       size_t errlen);

#endif
